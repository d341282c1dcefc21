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
    """Register ``func`` for use inside numba kernels; returns it unchanged for Python callers.

    Compiled without numba's reference counting (``_nrt=False``): a compiled function that takes
    arrays otherwise calls ``NRT_incref`` and ``NRT_decref``, external functions, for each of them on
    entry and exit, whatever the array. The kernel's helpers take table and state arrays in every
    sub-step, and these calls were half the cost of an engine torque (measured in 0.13.0: 72 ns with
    them, 34 ns without, for five table arrays). No jitable function allocates an array, which is
    what reference counting is for; the kernel's entry points own every array the helpers see.
    """
    return register_jitable(_nrt=False, forceinline=True)(func)  # type: ignore[no-any-return]


def jitable_flat(func: F) -> F:
    """As ``jitable``, and always inlined into its compiled callers by LLVM (``forceinline``).

    For the formulas that take table arrays: called, each passes its arrays' full descriptors on the
    stack (seven words each); inlined, the kernel keeps them in registers.
    """
    return register_jitable(_nrt=False, forceinline=True)(func)  # type: ignore[no-any-return]


def jitable_inline(func: F) -> F:
    """As ``jitable``, but inlined into the calling kernel at numba's IR level.

    For the small leaf formulas of the hot loop (a table lookup): inlined, the caller keeps the
    table's shape and data pointers in registers. numba's IR inlining is slow to compile when nested
    (0.13.0 measured minutes for a solve whose engine and converter were inlined), so only leaves.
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
