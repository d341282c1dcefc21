"""Torque-converter characteristics: the seed paper's minimal-data models and measured tables.

Public classes (one interface):

- ``QuadraticConverter(eta1, i1, k0, absorption="paper", c_cpl=0.95)``: paper eq. (10), (13), (15).
- ``CubicConverter(eta1, i1, kh0, k0, absorption="paper", c_cpl=0.95)``: paper eq. (11), (14), (16)
  with the erratum of docs/design.md corrected (see ``converter_formulas.efficiency_cubic``).
- ``TabulatedConverter``: speed ratio -> torque ratio and -> absorption, from arrays or CSV in any
  capacity convention of ``docs/design.md`` (section 5).

Methods ``efficiency(i)``, ``torque_ratio(i)``, ``absorption(i)`` (``K = omega^2/M_impeller`` in SI)
take and return numpy arrays; they describe the drive characteristic on ``0 <= i <= 1``
(arguments below 0 hold the stall values, above 1 the coupling-point values).
``torques(omega_p, omega_t)`` gives impeller and turbine torques in every operating region
(drive, overrun, counter-rotation; see ``converter_formulas.converter_torques``).

Absorption variants of eq. (18): ``"paper"`` as printed, ``K = K0 + e^i/(1-i)``, which gives
``K(0) = K0 + 1``; ``"paper_normalised"``, ``K = K0 - 1 + e^i/(1-i)``, which gives ``K(0) = K0``
as the paper claims. The default is ``"paper"``: it is the formula behind the paper's Figure 6 and
reproduces the FMTV data (docs/design.md); the +1 offset is 2-7 % of K0 for heavy converters.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from tcenv import units
from tcenv.physics import converter_formulas as cf
from tcenv.physics.interpolation import LINEAR, MonotoneCurve
from tcenv.physics.jit import elementwise

_DUMMY_TABLE = np.array([0.0, 1.0])
_DUMMY_TABLE.setflags(write=False)


class ConverterParams(NamedTuple):
    """Everything ``converter_formulas.converter_torques`` needs, in its argument order."""

    kind: int
    eta1: float
    i1: float
    kh0: float
    c_cpl: float
    absorption: int
    k0: float
    tab_kh_i: np.ndarray
    tab_kh: np.ndarray
    tab_kh_d: np.ndarray
    kh_mode: int
    tab_k_i: np.ndarray
    tab_invk: np.ndarray
    tab_invk_d: np.ndarray
    k_mode: int


def _require(ok: bool, name: str, value: float, allowed: str) -> None:
    if not ok:
        raise ValueError(f"{name} = {value!r} is out of range: allowed {allowed}")


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r} is out of range: allowed a finite number")
    return v


class Converter:
    """Common face of every converter characteristic (do not instantiate directly)."""

    name: str = "converter"

    @property
    def params(self) -> ConverterParams:
        """Kernel parameters (for ``converter_formulas.converter_torques`` and the simulator)."""
        raise NotImplementedError

    def torque_ratio(self, i: ArrayLike) -> np.ndarray:
        """Torque ratio ``Kh = M_turbine/M_impeller`` at speed ratio ``i``."""
        p = self.params
        return elementwise(
            lambda x: cf.torque_ratio_at(
                x, p.kind, p.eta1, p.i1, p.kh0, p.c_cpl, p.tab_kh_i, p.tab_kh, p.tab_kh_d, p.kh_mode
            ),
            i,
        )

    def efficiency(self, i: ArrayLike) -> np.ndarray:
        """Efficiency ``eta = Kh * i`` (eq. 3; output over input power), 0 at stall."""
        ic = np.clip(np.asarray(i, dtype=float), 0.0, 1.0)
        return self.torque_ratio(ic) * ic

    def inverse_absorption(self, i: ArrayLike) -> np.ndarray:
        """``1/K(i) = M_impeller/omega_impeller^2`` in SI; finite everywhere, 0 at i = 1 for the models."""
        p = self.params
        return elementwise(
            lambda x: cf.inverse_absorption_at(
                x, p.absorption, p.k0, p.tab_k_i, p.tab_invk, p.tab_invk_d, p.k_mode
            ),
            i,
        )

    def absorption(self, i: ArrayLike) -> np.ndarray:
        """Absorption coefficient ``K = omega_impeller^2/M_impeller`` in SI (eq. 17); inf where no torque."""
        inv = self.inverse_absorption(i)
        with np.errstate(divide="ignore"):
            return np.where(inv > 0.0, 1.0 / np.where(inv > 0.0, inv, 1.0), np.inf)

    def torques(self, omega_p: ArrayLike, omega_t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Impeller load and turbine torque ``(M_p, M_t)`` in N*m for speeds in rad/s (broadcast)."""
        p = self.params
        wp, wt = np.broadcast_arrays(np.asarray(omega_p, dtype=float), np.asarray(omega_t, dtype=float))
        m_p = np.empty(wp.shape)
        m_t = np.empty(wp.shape)
        fp, ft = m_p.reshape(-1), m_t.reshape(-1)
        for k, (a, b) in enumerate(zip(wp.reshape(-1), wt.reshape(-1), strict=True)):
            fp[k], ft[k] = cf.converter_torques(float(a), float(b), *p)
        return m_p, m_t

    @property
    def stall_torque_ratio(self) -> float:
        """Torque ratio at i = 0."""
        return float(self.torque_ratio(0.0))

    @property
    def stall_absorption(self) -> float:
        """Absorption coefficient K at i = 0 (SI)."""
        return float(self.absorption(0.0))

    def coupling_point(self) -> float:
        """Speed ratio where the torque ratio first falls to 1 (stator freewheels), by bisection."""
        lo, hi = 0.0, 1.0
        if float(self.torque_ratio(hi)) > 1.0:
            return 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if float(self.torque_ratio(mid)) > 1.0:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


def _absorption_code(absorption: str) -> int:
    if absorption not in cf.ABSORPTION_VARIANTS:
        raise ValueError(
            f"absorption = {absorption!r} is not a known variant: allowed one of "
            f"{sorted(cf.ABSORPTION_VARIANTS)}"
        )
    return cf.ABSORPTION_VARIANTS[absorption]


def _check_common(eta1: float, i1: float, k0: float, c_cpl: float, absorption: str) -> None:
    _require(0.0 < i1 < 1.0, "i1", i1, "0 < i1 < 1")
    _require(0.0 < eta1 < 1.0, "eta1", eta1, "0 < eta1 < 1")
    _require(0.0 < c_cpl <= 1.0, "c_cpl", c_cpl, "0 < c_cpl <= 1")
    _require(
        eta1 > c_cpl * i1,
        "eta1",
        eta1,
        f"eta1 > c_cpl*i1 = {c_cpl * i1:.4g} (else the coupling line hides the converter branch)",
    )
    _require(k0 > 0.0, "k0", k0, "k0 > 0 (stall absorption coefficient, SI)")


class _ModelConverter(Converter):
    _kind: int

    def __init__(self, eta1: float, i1: float, kh0: float, k0: float, absorption: str, c_cpl: float) -> None:
        eta1 = _finite("eta1", eta1)
        i1 = _finite("i1", i1)
        kh0 = _finite("kh0", kh0)
        k0 = _finite("k0", k0)
        c_cpl = _finite("c_cpl", c_cpl)
        code = _absorption_code(absorption)
        _check_common(eta1, i1, k0, c_cpl, absorption)
        self.eta1, self.i1, self.kh0, self.k0, self.c_cpl = eta1, i1, kh0, k0, c_cpl
        self.absorption_variant = absorption
        self._params = ConverterParams(
            self._kind, eta1, i1, kh0, c_cpl, code, k0,
            _DUMMY_TABLE, _DUMMY_TABLE, _DUMMY_TABLE, LINEAR,
            _DUMMY_TABLE, _DUMMY_TABLE, _DUMMY_TABLE, LINEAR,
        )

    @property
    def params(self) -> ConverterParams:
        return self._params

    def branch_efficiency(self, i: ArrayLike) -> np.ndarray:
        """Efficiency of the converter branch alone (without the coupling line)."""
        raise NotImplementedError

    def coupling_crossing(self) -> float:
        """Speed ratio above ``i1`` where the converter branch meets the coupling line ``c_cpl*i``."""
        lo, hi = self.i1, 1.0
        if float(self.branch_efficiency(hi)) >= self.c_cpl * hi:
            return 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if float(self.branch_efficiency(mid)) > self.c_cpl * mid:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


class QuadraticConverter(_ModelConverter):
    """The paper's 2nd-order minimal-data model (eq. 10, 13, 15) with absorption eq. (17), (18).

    Args:
        eta1: peak efficiency, 0 < eta1 < 1 (paper: 0.84..0.88).
        i1: speed ratio of the peak, 0 < i1 < 1 (paper: 0.80..0.86).
        k0: stall absorption coefficient K0 = omega^2/M at i = 0, SI, > 0.
        absorption: ``"paper"`` (default) or ``"paper_normalised"``, see the module docstring.
        c_cpl: slope of the coupling line, eq. (12), default 0.95; needs ``eta1 > c_cpl*i1``.

    The model cannot honour a catalogue stall torque ratio: ``Kh(0) = 2*eta1/i1``.
    """

    _kind = cf.QUADRATIC
    name = "quadratic"

    def __init__(
        self, eta1: float, i1: float, k0: float, absorption: str = "paper", c_cpl: float = 0.95
    ) -> None:
        eta1_f, i1_f = _finite("eta1", eta1), _finite("i1", i1)
        # the 2nd-order model's stall torque ratio follows from eta1 and i1 (eq. 15 at i = 0)
        super().__init__(eta1_f, i1_f, 2.0 * eta1_f / i1_f if i1_f else 0.0, k0, absorption, c_cpl)

    def branch_efficiency(self, i: ArrayLike) -> np.ndarray:
        return np.asarray(cf.efficiency_quadratic(np.asarray(i, dtype=float), self.eta1, self.i1))

    def __repr__(self) -> str:
        return (f"QuadraticConverter(eta1={self.eta1}, i1={self.i1}, k0={self.k0}, "
                f"absorption={self.absorption_variant!r}, c_cpl={self.c_cpl})")


class CubicConverter(_ModelConverter):
    """The paper's 3rd-order minimal-data model (eq. 11, 14, 16, erratum corrected), absorption eq. (17, 18).

    Args:
        eta1: peak efficiency, 0 < eta1 < 1.
        i1: speed ratio of the peak, 0 < i1 < 1.
        kh0: stall torque ratio; ``eta1/i1 < kh0 < 3*eta1/i1`` (else ``i1`` is no maximum of eta), and
            small enough that the efficiency stays at most 1 up to ``i = 1``.
        k0: stall absorption coefficient, SI, > 0.
        absorption: ``"paper"`` (default) or ``"paper_normalised"``.
        c_cpl: slope of the coupling line (default 0.95); needs ``eta1 > c_cpl*i1``.
    """

    _kind = cf.CUBIC
    name = "cubic"

    def __init__(
        self, eta1: float, i1: float, kh0: float, k0: float, absorption: str = "paper", c_cpl: float = 0.95
    ) -> None:
        eta1_f, i1_f, kh0_f = _finite("eta1", eta1), _finite("i1", i1), _finite("kh0", kh0)
        super().__init__(eta1_f, i1_f, kh0_f, k0, absorption, c_cpl)
        lo, hi = eta1_f / i1_f, 3.0 * eta1_f / i1_f
        # past i1 the cubic falls to a minimum and rises again; it must not pass 1 before i = 1 (a converter
        # that creates power). eta_c(1) is linear in kh0, so the largest kh0 follows from two evaluations:
        eta_at_1 = float(cf.efficiency_cubic(1.0, eta1_f, i1_f, 0.0))
        per_kh0 = float(cf.efficiency_cubic(1.0, eta1_f, i1_f, 1.0)) - eta_at_1
        power_cap = (1.0 - eta_at_1) / per_kh0 if per_kh0 > 0.0 else np.inf
        if power_cap < hi:
            _require(lo < kh0_f <= power_cap, "kh0", kh0, f"eta1/i1 = {lo:.4g} < kh0 <= {power_cap:.4g} "
                     "(the efficiency must stay at most 1 up to i = 1)")
        _require(lo < kh0_f < hi, "kh0", kh0, f"eta1/i1 = {lo:.4g} < kh0 < 3*eta1/i1 = {hi:.4g}")

    def branch_efficiency(self, i: ArrayLike) -> np.ndarray:
        return np.asarray(cf.efficiency_cubic(np.asarray(i, dtype=float), self.eta1, self.i1, self.kh0))

    def __repr__(self) -> str:
        return (f"CubicConverter(eta1={self.eta1}, i1={self.i1}, kh0={self.kh0}, k0={self.k0}, "
                f"absorption={self.absorption_variant!r}, c_cpl={self.c_cpl})")


CAPACITY_CONVENTIONS = ("k", "capacity_factor", "sae_k_factor", "lambda", "mp1000")

# CSV column name -> (convention, multiplier applied to the column before conversion)
_COLUMN_CONVENTIONS = {
    "k": ("k", 1.0),
    "absorption_k": ("k", 1.0),
    "capacity_factor": ("capacity_factor", 1.0),
    "sae_k_factor": ("sae_k_factor", 1.0),
    "lambda": ("lambda", 1.0),
    "lambda_e6": ("lambda", 1e-6),
    "mp1000": ("mp1000", 1.0),
    "mp1000_nm": ("mp1000", 1.0),
}


def capacity_to_k(
    values: ArrayLike,
    convention: str,
    diameter_m: float | None = None,
    density_kg_m3: float | None = None,
    gravity_m_s2: float | None = None,
) -> np.ndarray:
    """Convert a capacity column in ``convention`` to ``K = omega^2/M`` (SI).

    ``convention`` is one of ``"k"``, ``"capacity_factor"``, ``"sae_k_factor"``, ``"lambda"``
    (needs ``diameter_m``, ``density_kg_m3``, ``gravity_m_s2``), ``"mp1000"``.
    """
    v = np.asarray(values, dtype=float)
    if convention == "k":
        return v.copy()
    if convention == "capacity_factor":
        return units.capacity_factor_to_k(v)
    if convention == "sae_k_factor":
        return units.sae_k_factor_to_k(v)
    if convention == "mp1000":
        return units.mp1000_to_k(v)
    if convention == "lambda":
        missing = [n for n, x in (("diameter_m", diameter_m), ("density_kg_m3", density_kg_m3),
                                  ("gravity_m_s2", gravity_m_s2)) if x is None]
        if missing:
            raise ValueError(f"the lambda convention needs {', '.join(missing)}")
        assert diameter_m is not None and density_kg_m3 is not None and gravity_m_s2 is not None
        for n, x in (("diameter_m", diameter_m), ("density_kg_m3", density_kg_m3), ("gravity_m_s2", gravity_m_s2)):
            _require(x > 0.0, n, x, f"{n} > 0")
        return units.lambda_to_k(v, diameter_m, density_kg_m3, gravity_m_s2)
    raise ValueError(f"convention = {convention!r} is unknown: allowed one of {list(CAPACITY_CONVENTIONS)}")


class TabulatedConverter(Converter):
    """A measured converter: torque ratio and absorption vs speed ratio, interpolated monotonically.

    Args:
        speed_ratio: strictly increasing speed ratios in [0, 1] (at least 2 points).
        torque_ratio: torque ratio at each speed ratio (> 0).
        absorption_k: absorption coefficient ``K = omega^2/M`` (SI, > 0) at each speed ratio, or at
            each of ``absorption_speed_ratio`` where the two curves have their own grids.
        absorption_speed_ratio: grid of ``absorption_k`` if it differs from ``speed_ratio``.
        torque_ratio_interpolation, absorption_interpolation: ``"pchip"`` (default) or ``"linear"``.
        zero_torque_at_coupling: a fluid coupling transmits no torque without slip; when the table
            reaches i = 1 with a finite K, ``1/K(1)`` is set to 0 so that the torque passes through
            zero at i = 1 and the overrun branch joins continuously (default True).
        name: a label for plots and errors.

    Absorption is interpolated in ``1/K`` (finite up to the coupling point).
    """

    def __init__(
        self,
        speed_ratio: ArrayLike,
        torque_ratio: ArrayLike,
        absorption_k: ArrayLike,
        torque_ratio_interpolation: str = "pchip",
        absorption_interpolation: str = "pchip",
        zero_torque_at_coupling: bool = True,
        name: str = "table",
        absorption_speed_ratio: ArrayLike | None = None,
    ) -> None:
        i = np.asarray(speed_ratio, dtype=float)
        kh = np.asarray(torque_ratio, dtype=float)
        k = np.asarray(absorption_k, dtype=float)
        ik = i if absorption_speed_ratio is None else np.asarray(absorption_speed_ratio, dtype=float)
        for label, grid, values in (("torque_ratio", i, kh), ("absorption_k", ik, k)):
            if grid.ndim != 1 or values.shape != grid.shape:
                raise ValueError(
                    f"{label} and its speed ratios must be 1-D of equal length, got {values.shape} and {grid.shape}"
                )
            if grid.size < 2:
                raise ValueError(f"{label} needs at least 2 points, got {grid.size}")
            if not np.all(np.isfinite(grid)) or np.any(grid < 0.0) or np.any(grid > 1.0):
                raise ValueError("speed_ratio is out of range: allowed 0 <= speed_ratio <= 1")
            if not np.all(np.isfinite(values)) or np.any(values <= 0.0):
                raise ValueError(f"{label} is out of range: allowed finite values > 0")
        inv_k = 1.0 / k
        if zero_torque_at_coupling and ik[-1] == 1.0:
            inv_k[-1] = 0.0
        self.name = name
        self.speed_ratio = i
        self.table_torque_ratio = kh
        self.absorption_speed_ratio = ik
        self.table_absorption = k
        self._kh = MonotoneCurve(i, kh, torque_ratio_interpolation, f"{name}.torque_ratio")
        self._invk = MonotoneCurve(ik, inv_k, absorption_interpolation, f"{name}.inverse_absorption")
        self._params = ConverterParams(
            cf.TABLE, 0.0, 0.0, 0.0, 1.0, cf.ABSORPTION_TABLE, 0.0,
            self._kh.xs, self._kh.ys, self._kh.ds, self._kh.mode,
            self._invk.xs, self._invk.ys, self._invk.ds, self._invk.mode,
        )

    @property
    def params(self) -> ConverterParams:
        return self._params

    def scaled(self, k_factor: float, name: str | None = None) -> TabulatedConverter:
        """The same converter with every K multiplied by ``k_factor`` (a size change: K ~ D^-5)."""
        _require(k_factor > 0.0, "k_factor", k_factor, "k_factor > 0")
        return TabulatedConverter(
            self.speed_ratio, self.table_torque_ratio, self.table_absorption * k_factor,
            self._kh.mode_name, self._invk.mode_name, True, name or f"{self.name} (K x {k_factor:.3g})",
            self.absorption_speed_ratio,
        )

    def __repr__(self) -> str:
        return f"TabulatedConverter({self.name!r}, {self.speed_ratio.size} torque-ratio points, " \
               f"{self.absorption_speed_ratio.size} absorption points)"

    @classmethod
    def from_csv(
        cls,
        path: str | Path,
        convention: str | None = None,
        capacity_column: str | None = None,
        torque_ratio_points: Sequence[Sequence[float]] | None = None,
        torque_ratio_interpolation: str = "pchip",
        absorption_interpolation: str = "pchip",
        diameter_m: float | None = None,
        density_kg_m3: float | None = None,
        gravity_m_s2: float | None = None,
        name: str | None = None,
    ) -> TabulatedConverter:
        """Read a converter table from CSV (lines starting with ``#`` are comments).

        Columns: ``speed_ratio``, optionally ``torque_ratio``, and one capacity column whose name
        gives its convention (``k``, ``capacity_factor``, ``sae_k_factor``, ``lambda``,
        ``lambda_e6`` (lambda*1e6), ``mp1000_nm``), or name it with ``capacity_column`` and
        ``convention``. Without a ``torque_ratio`` column pass ``torque_ratio_points`` as
        ``[[i, Kh], ...]`` (e.g. the three points of the Chrono FMTV file, linear between).
        """
        header, rows = read_csv_table(path)
        if "speed_ratio" not in header:
            raise ValueError(f"{path}: no 'speed_ratio' column (columns: {header})")
        if capacity_column is None:
            found = [c for c in header if c in _COLUMN_CONVENTIONS]
            if len(found) != 1:
                raise ValueError(
                    f"{path}: expected exactly one capacity column among {sorted(_COLUMN_CONVENTIONS)}, "
                    f"found {found}; name it with capacity_column= and convention="
                )
            capacity_column = found[0]
        if capacity_column not in header:
            raise ValueError(f"{path}: no column {capacity_column!r} (columns: {header})")
        conv, scale = _COLUMN_CONVENTIONS.get(capacity_column, (convention, 1.0))
        if convention is not None:
            conv = convention
        if conv is None:
            raise ValueError(f"{path}: give convention= for capacity column {capacity_column!r}")
        i = rows[:, header.index("speed_ratio")]
        k = capacity_to_k(rows[:, header.index(capacity_column)] * scale, conv,
                          diameter_m, density_kg_m3, gravity_m_s2)
        label = name or Path(path).stem
        if "torque_ratio" in header:
            kh = rows[:, header.index("torque_ratio")]
            return cls(i, kh, k, torque_ratio_interpolation, absorption_interpolation, True, label)
        if torque_ratio_points is None:
            raise ValueError(f"{path}: no 'torque_ratio' column; pass torque_ratio_points=")
        pts = np.asarray(torque_ratio_points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError("torque_ratio_points must be a list of [speed_ratio, torque_ratio] pairs")
        return cls(pts[:, 0], pts[:, 1], k, torque_ratio_interpolation, absorption_interpolation, True,
                   label, absorption_speed_ratio=i)


def read_csv_table(path: str | Path) -> tuple[list[str], np.ndarray]:
    """Read a numeric CSV with ``#`` comment lines; empty cells become NaN. Returns (header, rows)."""
    p = Path(path)
    with p.open(newline="") as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    reader = csv.reader(lines)
    header = [h.strip() for h in next(reader)]
    data = []
    for lineno, row in enumerate(reader, start=2):
        if len(row) != len(header):
            raise ValueError(f"{p}: data row {lineno} has {len(row)} fields, header has {len(header)}")
        try:
            data.append([float(c) if c.strip() else math.nan for c in row])
        except ValueError as exc:
            raise ValueError(f"{p}: data row {lineno}: {exc}") from None
    return header, np.asarray(data, dtype=float)
