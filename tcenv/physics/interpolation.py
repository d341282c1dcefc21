"""Monotone (shape-preserving) interpolation of tabulated curves.

Two modes, both clamped to the end values outside the table:

- ``LINEAR`` (0): piecewise linear, for tables whose source says "linear between" points.
- ``PCHIP`` (1): piecewise cubic Hermite with Fritsch-Carlson slopes (the algorithm of
  ``scipy.interpolate.PchipInterpolator``): C1, never overshoots the data, keeps monotone
  stretches monotone.

The slopes are computed once with numpy (``pchip_slopes``); the evaluation ``interp`` is a plain
scalar function with a hand-written binary search so that numba kernels can inline it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from tcenv.physics.jit import elementwise, jitable_inline

LINEAR = 0
PCHIP = 1
MODES = {"linear": LINEAR, "pchip": PCHIP}


def pchip_slopes(xs: ArrayLike, ys: ArrayLike) -> np.ndarray:
    """Knot derivatives of the Fritsch-Carlson monotone cubic through ``(xs, ys)``.

    Interior knots: zero where the neighbouring secants differ in sign (or one is zero), else the
    weighted harmonic mean of the secants. End knots: the three-point one-sided estimate, set to
    zero if its sign differs from the end secant and limited to three times that secant where the
    data turn (Fritsch & Carlson 1980; Moler, Numerical Computing with MATLAB, ch. 3).
    """
    x = np.asarray(xs, dtype=float)
    y = np.asarray(ys, dtype=float)
    n = x.size
    if n < 2:
        raise ValueError(f"a table needs at least 2 points, got {n}")
    h = np.diff(x)
    m = np.diff(y) / h
    d = np.zeros(n)
    if n == 2:
        d[:] = m[0]
        return d
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    same_sign = (np.sign(m[:-1]) * np.sign(m[1:])) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / m[:-1] + w2 / m[1:])
    d[1:-1] = np.where(same_sign, harmonic, 0.0)
    d[0] = _end_slope(h[0], h[1], m[0], m[1])
    d[-1] = _end_slope(h[-1], h[-2], m[-1], m[-2])
    return d


def _end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return float(d)


@jitable_inline
def interp(x: float, xs: np.ndarray, ys: np.ndarray, ds: np.ndarray, mode: int) -> float:
    """Value of the tabulated curve at ``x`` (clamped to the end values outside the table).

    ``mode`` is ``LINEAR`` (0) or ``PCHIP`` (1); ``ds`` are the knot slopes (ignored when linear).
    """
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        # written as selects, not branches: the compiled search then has no branch to mispredict
        mid = (lo + hi) >> 1
        right = xs[mid] <= x
        lo = mid if right else lo
        hi = hi if right else mid
    h = xs[hi] - xs[lo]
    t = (x - xs[lo]) / h
    if mode == 0:
        return ys[lo] + t * (ys[hi] - ys[lo])
    t2 = t * t
    t3 = t2 * t
    h00 = 2.0 * t3 - 3.0 * t2 + 1.0
    h10 = t3 - 2.0 * t2 + t
    h01 = -2.0 * t3 + 3.0 * t2
    h11 = t3 - t2
    return h00 * ys[lo] + h10 * h * ds[lo] + h01 * ys[hi] + h11 * h * ds[hi]


class MonotoneCurve:
    """A tabulated curve ``y(x)`` with monotone interpolation; call it with floats or arrays.

    Args:
        xs: strictly increasing abscissae.
        ys: ordinates, same length, finite.
        mode: ``"pchip"`` (default) or ``"linear"``.
        name: used in error messages.
    """

    def __init__(self, xs: ArrayLike, ys: ArrayLike, mode: str = "pchip", name: str = "curve") -> None:
        x = np.ascontiguousarray(xs, dtype=float)
        y = np.ascontiguousarray(ys, dtype=float)
        if x.ndim != 1 or y.shape != x.shape:
            raise ValueError(f"{name}: x and y must be 1-D arrays of equal length, got {x.shape} and {y.shape}")
        if x.size < 2:
            raise ValueError(f"{name}: needs at least 2 points, got {x.size}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError(f"{name}: table values must be finite")
        if np.any(np.diff(x) <= 0.0):
            raise ValueError(f"{name}: x must be strictly increasing")
        if mode not in MODES:
            raise ValueError(f"{name}: interpolation mode must be one of {sorted(MODES)}, got {mode!r}")
        self.name = name
        self.mode_name = mode
        self.mode = MODES[mode]
        self.xs = x
        self.ys = y
        self.ds = pchip_slopes(x, y) if self.mode == PCHIP else np.zeros_like(x)
        x.setflags(write=False)
        y.setflags(write=False)
        self.ds.setflags(write=False)

    def __call__(self, x: ArrayLike) -> np.ndarray:
        return elementwise(lambda v: interp(v, self.xs, self.ys, self.ds, self.mode), x)

    def scaled(self, factor: float) -> MonotoneCurve:
        """The same curve with every ordinate multiplied by ``factor``."""
        return MonotoneCurve(self.xs, self.ys * factor, self.mode_name, self.name)

    def __repr__(self) -> str:
        return f"MonotoneCurve({self.name!r}, {self.xs.size} points, {self.mode_name})"
