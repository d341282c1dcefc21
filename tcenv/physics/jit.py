"""Marks a physics formula as callable both from Python and from compiled (numba) kernels.

A formula is written once as a plain Python function of floats (and numpy arrays where it has no
branches). ``jitable`` leaves it a plain function when called from Python and lets numba inline it
into a ``@njit`` kernel, so the simulator and the steady-state analysis share one source.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np
from numba.extending import register_jitable

F = TypeVar("F", bound=Callable[..., object])


def jitable(func: F) -> F:
    """Register ``func`` for use inside numba kernels; returns it unchanged for Python callers."""
    return register_jitable(func)  # type: ignore[no-any-return]


def jitable_inline(func: F) -> F:
    """As ``jitable``, but inlined into the calling kernel at numba's IR level.

    For formulas that take table arrays: a compiled call with array arguments costs reference
    counting (atomic operations, ~40 ns per array) that inlining removes; scalar formulas are
    inlined by LLVM anyway and keep compile times short without this.
    """
    return register_jitable(inline="always")(func)  # type: ignore[no-any-return]


def elementwise(func: Callable[[float], float], x: object) -> np.ndarray:
    """Apply a scalar formula to every element of ``x`` (float or array); returns a float array.

    The analysis layer evaluates the branchy scalar formulas over grids with this; the hot loop
    of the simulator calls the same formulas compiled.
    """
    xa = np.asarray(x, dtype=float)
    out = np.empty(xa.shape)
    flat = out.reshape(-1)
    for k, v in enumerate(xa.reshape(-1)):
        flat[k] = func(float(v))
    return out
