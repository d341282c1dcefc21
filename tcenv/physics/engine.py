"""Diesel engine: full-load curve (Leiderman polynomial or table), governors, friction, fuel.

Torques (N*m) at crankshaft speed ``omega`` (rad/s):

- fuelled torque at full fuel ``M_f(omega)``: the torque combustion gives before friction;
- friction/motoring torque ``M_fr(omega) >= 0`` (a table, linear between points, 0 at 0 rad/s);
- effective full-load torque ``M_e = M_f - M_fr``, the catalogue curve.

Full-load curve, ``kind`` LEIDERMAN: ``P(n) = Pmax*(a*x + b*x^2 - c*x^3)``, ``x = n/nP``, with
``a + b - c = 1`` so that ``P(nP) = Pmax`` (S. R. Leiderman's formula for catalogue minima).
Above the rated speed an all-speed governor reduces the fuelled torque linearly to zero at a
cut-off speed chosen so that the effective torque is zero at high idle. ``kind`` TABLE: the
fuelled torque is a measured map (negative values, a map's fuel cut-off end, read as zero fuel).

Throttle ``u`` in [0, 1] scales the fuelled torque; an idle governor raises the fuel fraction
below idle speed: ``f = max(u, clip((omega_idle - omega)/band, 0, 1))``; ``M = f*M_f - M_fr``.
So closed throttle brakes the engine by ``M_fr`` above idle. Fuel mass flow is the fuelled
(indicated) power over indicated efficiency times the lower heating value.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from tcenv.physics.interpolation import LINEAR, MODES, MonotoneCurve, interp
from tcenv.physics.jit import elementwise, jitable, jitable_flat
from tcenv.units import G_PER_KG, J_PER_KWH

LEIDERMAN = 0
TABLE = 1

#: Named Leiderman coefficient sets (a, b, c); each has a + b - c = 1.
LEIDERMAN_COEFFICIENTS: dict[str, tuple[float, float, float]] = {
    # docs/design.md: direct-injection Diesel.
    "di-diesel": (0.53, 1.56, 1.09),
    # Textbook values of the Leiderman formula (e.g. Wong-style vehicle texts, Russian literature).
    "di-diesel-classic": (0.5, 1.5, 1.0),
    "prechamber-diesel": (0.6, 1.4, 1.0),
    "swirl-chamber-diesel": (0.7, 1.3, 1.0),
    "spark-ignition": (1.0, 1.0, 1.0),
}


@jitable_flat
def friction_torque(omega, fr_w, fr_m):
    """Friction/motoring torque (N*m, >= 0) at ``omega`` (rad/s) from its table (linear)."""
    return interp(max(omega, 0.0), fr_w, fr_m, fr_m, LINEAR)


@jitable
def leiderman_torque(omega, p_max, omega_rated, a, b, c):
    """Effective torque of Leiderman's curve, ``P/omega`` written without the division.

    ``M = Pmax/omega_P * (a + b*x - c*x^2)``, ``x = omega/omega_P``.
    """
    x = omega / omega_rated
    return p_max / omega_rated * (a + b * x - c * x * x)


@jitable_flat
def fuelled_full_torque(
    omega, kind, p_max, omega_rated, a, b, c, omega_cutoff, tab_w, tab_m, tab_d, tab_mode, fr_w, fr_m
):
    """Fuelled torque at full fuel (N*m) at ``omega`` (rad/s); see the module docstring."""
    return _fuelled_full_torque(omega, friction_torque(omega, fr_w, fr_m), kind, p_max, omega_rated, a, b, c,
                                omega_cutoff, tab_w, tab_m, tab_d, tab_mode, fr_w, fr_m)


@jitable_flat
def _fuelled_full_torque(
    omega, friction, kind, p_max, omega_rated, a, b, c, omega_cutoff, tab_w, tab_m, tab_d, tab_mode, fr_w, fr_m
):
    """``fuelled_full_torque`` given ``friction = friction_torque(omega)``, which its callers need too."""
    w = max(omega, 0.0)
    if kind == LEIDERMAN:
        if w <= omega_rated:
            return leiderman_torque(w, p_max, omega_rated, a, b, c) + friction
        m_rated = leiderman_torque(omega_rated, p_max, omega_rated, a, b, c) + friction_torque(
            omega_rated, fr_w, fr_m
        )
        return max(m_rated * (omega_cutoff - w) / (omega_cutoff - omega_rated), 0.0)
    return max(interp(w, tab_w, tab_m, tab_d, tab_mode), 0.0)


@jitable
def fuel_fraction(omega, throttle, omega_idle, idle_band):
    """Fuel fraction: the throttle, raised by the proportional idle governor below idle speed."""
    gov = (omega_idle - omega) / idle_band
    gov = min(max(gov, 0.0), 1.0)
    return max(throttle, gov)


@jitable_flat
def engine_torques(
    omega, throttle, kind, p_max, omega_rated, a, b, c, omega_cutoff, tab_w, tab_m, tab_d, tab_mode,
    fr_w, fr_m, omega_idle, idle_band,
):
    """``(M_net, M_fuelled)`` in N*m at ``omega`` (rad/s) and ``throttle`` in [0, 1]."""
    f = fuel_fraction(omega, throttle, omega_idle, idle_band)
    friction = friction_torque(omega, fr_w, fr_m)
    m_f = f * _fuelled_full_torque(
        omega, friction, kind, p_max, omega_rated, a, b, c, omega_cutoff, tab_w, tab_m, tab_d, tab_mode, fr_w, fr_m
    )
    return m_f - friction, m_f


@jitable
def fuel_mass_rate(m_fuelled, omega, eta_indicated, lhv_j_per_kg):
    """Fuel mass flow in kg/s: fuelled (indicated) power / (indicated efficiency * heating value)."""
    return max(m_fuelled * omega, 0.0) / (eta_indicated * lhv_j_per_kg)


class EngineParams(NamedTuple):
    """The arguments of ``engine_torques`` after ``omega, throttle``, in order."""

    kind: int
    p_max: float
    omega_rated: float
    a: float
    b: float
    c: float
    omega_cutoff: float
    tab_w: np.ndarray
    tab_m: np.ndarray
    tab_d: np.ndarray
    tab_mode: int
    fr_w: np.ndarray
    fr_m: np.ndarray
    omega_idle: float
    idle_band: float


def _check(ok: bool, name: str, value: object, allowed: str) -> None:
    if not ok:
        raise ValueError(f"{name} = {value!r} is out of range: allowed {allowed}")


_DUMMY = np.array([0.0, 1.0])
_DUMMY.setflags(write=False)


class DieselEngine:
    """A Diesel engine (all speeds in rad/s, torques in N*m, power in W).

    Build with ``DieselEngine.leiderman(...)`` or ``DieselEngine.from_table(...)``.

    Common arguments:
        friction_speed: speeds (rad/s) of the friction table, starting at 0.
        friction_torque: friction torque magnitudes (N*m, >= 0) at those speeds.
        omega_idle: idle governor set speed; idle_band: governor droop band (rad/s).
        omega_stall: below this the engine dies (a simulator ends the run).
        inertia: crankshaft + flywheel + impeller inertia (kg*m^2).
        eta_indicated: indicated efficiency for the fuel flow; lhv: lower heating value (J/kg).
    """

    def __init__(
        self,
        kind: int,
        *,
        p_max: float,
        omega_rated: float,
        abc: tuple[float, float, float],
        omega_high_idle: float,
        table: MonotoneCurve | None,
        friction_speed: ArrayLike,
        friction_torque: ArrayLike,
        omega_idle: float,
        idle_band: float,
        omega_stall: float,
        inertia: float,
        eta_indicated: float,
        lhv: float,
        name: str = "engine",
    ) -> None:
        fw = np.ascontiguousarray(friction_speed, dtype=float)
        fm = np.ascontiguousarray(friction_torque, dtype=float)
        if fw.ndim != 1 or fw.shape != fm.shape or fw.size < 2:
            raise ValueError("friction_speed and friction_torque must be 1-D of equal length >= 2")
        _check(bool(np.all(np.diff(fw) > 0)), "friction_speed", fw.tolist(), "strictly increasing")
        _check(bool(fw[0] == 0.0), "friction_speed[0]", float(fw[0]), "0 (the table starts at rest)")
        _check(bool(np.all(fm >= 0) and np.all(np.isfinite(fm))), "friction_torque", fm.tolist(),
               "finite values >= 0")
        _check(omega_rated > 0, "omega_rated", omega_rated, "> 0 rad/s")
        _check(omega_high_idle > omega_rated, "omega_high_idle", omega_high_idle,
               f"> omega_rated = {omega_rated:.4g} rad/s")
        _check(0 < omega_stall < omega_idle < omega_rated, "omega_idle", omega_idle,
               f"omega_stall = {omega_stall:.4g} < omega_idle < omega_rated = {omega_rated:.4g} rad/s")
        _check(idle_band > 0, "idle_band", idle_band, "> 0 rad/s")
        _check(inertia > 0, "inertia", inertia, "> 0 kg*m^2")
        _check(0 < eta_indicated < 1, "eta_indicated", eta_indicated, "0 < eta_indicated < 1")
        _check(lhv > 0, "lhv", lhv, "> 0 J/kg")
        self.kind = kind
        self.name = name
        self.p_max = float(p_max)
        self.omega_rated = float(omega_rated)
        self.abc = tuple(float(v) for v in abc)
        self.omega_high_idle = float(omega_high_idle)
        self.omega_idle = float(omega_idle)
        self.idle_band = float(idle_band)
        self.omega_stall = float(omega_stall)
        self.inertia = float(inertia)
        self.eta_indicated = float(eta_indicated)
        self.lhv = float(lhv)
        self.table = table
        fw.setflags(write=False)
        fm.setflags(write=False)
        a, b, c = self.abc
        if kind == LEIDERMAN:
            f_hi = float(friction_torque_at(fw, fm, omega_high_idle))
            f_r = float(leiderman_torque(omega_rated, p_max, omega_rated, a, b, c)) + float(
                friction_torque_at(fw, fm, omega_rated)
            )
            _check(f_r > f_hi, "friction_torque", fm.tolist(),
                   "below the rated fuelled torque at high idle (else no governor line)")
            omega_cutoff = (omega_high_idle * f_r - f_hi * omega_rated) / (f_r - f_hi)
            tw, tm, td, mode = _DUMMY, _DUMMY, _DUMMY, LINEAR
        else:
            assert table is not None
            omega_cutoff = 0.0
            tw, tm, td, mode = table.xs, table.ys, table.ds, table.mode
        self.params = EngineParams(kind, self.p_max, self.omega_rated, a, b, c, float(omega_cutoff),
                                   tw, tm, td, mode, fw, fm, self.omega_idle, self.idle_band)

    # --- constructors -------------------------------------------------------------------------

    @classmethod
    def leiderman(
        cls,
        p_max: float,
        omega_rated: float,
        omega_high_idle: float,
        coefficients: str | tuple[float, float, float] = "di-diesel",
        **common: float | ArrayLike | str,
    ) -> DieselEngine:
        """Engine from catalogue minima: rated power ``p_max`` (W) at ``omega_rated`` (rad/s).

        ``coefficients`` names a set in ``LEIDERMAN_COEFFICIENTS`` (default ``"di-diesel"``) or
        gives ``(a, b, c)`` with ``a + b - c = 1``.
        """
        if isinstance(coefficients, str):
            if coefficients not in LEIDERMAN_COEFFICIENTS:
                raise ValueError(
                    f"coefficients = {coefficients!r} is unknown: allowed one of {sorted(LEIDERMAN_COEFFICIENTS)} "
                    "or a tuple (a, b, c)"
                )
            abc = LEIDERMAN_COEFFICIENTS[coefficients]
        else:
            abc = tuple(float(v) for v in coefficients)  # type: ignore[assignment]
            if len(abc) != 3:
                raise ValueError(f"coefficients must be (a, b, c), got {coefficients!r}")
        a, b, c = abc
        _check(abs(a + b - c - 1.0) < 1e-9, "coefficients", abc, "a + b - c = 1 (so that P(nP) = Pmax)")
        _check(p_max > 0, "p_max", p_max, "> 0 W")
        _check(min(a, b, c) > 0, "coefficients", abc, "a, b, c > 0")
        return cls(LEIDERMAN, p_max=p_max, omega_rated=omega_rated, abc=abc, omega_high_idle=omega_high_idle,
                   table=None, **common)  # type: ignore[arg-type]

    @classmethod
    def from_table(
        cls,
        speed: ArrayLike,
        fuelled_torque: ArrayLike,
        interpolation: str = "linear",
        **common: float | ArrayLike | str,
    ) -> DieselEngine:
        """Engine from a measured full-load map of fuelled torque (N*m) vs speed (rad/s).

        ``fuelled_torque`` is the map before friction (as in Chrono's engine maps, where the
        effective torque is map + losses map); values <= 0 are read as zero fuel. The rated point
        is the speed of maximum effective power; high idle where effective full-load torque is 0.
        """
        if interpolation not in MODES:
            raise ValueError(f"interpolation = {interpolation!r}: allowed one of {sorted(MODES)}")
        curve = MonotoneCurve(speed, fuelled_torque, interpolation, "engine full-load map")
        fw = np.asarray(common["friction_speed"], dtype=float)
        fm = np.asarray(common["friction_torque"], dtype=float)
        grid = np.linspace(curve.xs[0], curve.xs[-1], 4001)
        m_e = np.maximum(curve(grid), 0.0) - friction_torque_at(fw, fm, grid)
        k = int(np.argmax(m_e * grid))
        omega_rated = float(grid[k])
        after = np.nonzero((grid > omega_rated) & (m_e <= 0.0))[0]
        omega_hi = float(grid[after[0]]) if after.size else float(grid[-1])
        return cls(TABLE, p_max=float(m_e[k] * grid[k]), omega_rated=omega_rated, abc=(0.0, 0.0, 0.0),
                   omega_high_idle=omega_hi, table=curve, **common)  # type: ignore[arg-type]

    # --- characteristics ----------------------------------------------------------------------

    def fuelled_full_load_torque(self, omega: ArrayLike) -> np.ndarray:
        """Fuelled torque at full fuel (before friction), N*m."""
        p = self.params
        return elementwise(lambda w: fuelled_full_torque(w, *p[:13]), omega)

    def friction_torque(self, omega: ArrayLike) -> np.ndarray:
        """Friction/motoring torque magnitude, N*m (>= 0)."""
        return friction_torque_at(self.params.fr_w, self.params.fr_m, omega)

    def full_load_torque(self, omega: ArrayLike) -> np.ndarray:
        """Effective full-load torque ``M_e`` (the catalogue curve incl. governor line), N*m."""
        p = self.params
        return elementwise(lambda w: engine_torques(w, 1.0, *p)[0], omega)

    def full_load_power(self, omega: ArrayLike) -> np.ndarray:
        """Effective full-load power, W."""
        return self.full_load_torque(omega) * np.asarray(omega, dtype=float)

    def torque(self, omega: ArrayLike, throttle: ArrayLike) -> np.ndarray:
        """Net crankshaft torque (N*m) at speed (rad/s) and throttle in [0, 1], idle governor included."""
        p = self.params
        w, u = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(throttle, dtype=float))
        out = np.empty(w.shape)
        o = out.reshape(-1)
        for k, (wv, uv) in enumerate(zip(w.reshape(-1), u.reshape(-1), strict=True)):
            o[k] = engine_torques(float(wv), float(uv), *p)[0]
        return out

    def fuel_rate(self, omega: ArrayLike, throttle: ArrayLike) -> np.ndarray:
        """Fuel mass flow in kg/s."""
        p = self.params
        w, u = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(throttle, dtype=float))
        out = np.empty(w.shape)
        o = out.reshape(-1)
        for k, (wv, uv) in enumerate(zip(w.reshape(-1), u.reshape(-1), strict=True)):
            m_f = engine_torques(float(wv), float(uv), *p)[1]
            o[k] = fuel_mass_rate(m_f, float(wv), self.eta_indicated, self.lhv)
        return out

    def bsfc_g_per_kwh(self, omega: ArrayLike, throttle: ArrayLike = 1.0) -> np.ndarray:
        """Brake-specific fuel consumption in g/kWh (inf where no effective power)."""
        w = np.asarray(omega, dtype=float)
        p_e = self.torque(w, throttle) * w
        with np.errstate(divide="ignore", invalid="ignore"):
            g_per_kwh = self.fuel_rate(w, throttle) * (G_PER_KG * J_PER_KWH) / np.where(p_e > 0, p_e, 1.0)
            return np.where(p_e > 0, g_per_kwh, np.inf)

    def max_torque(self) -> tuple[float, float]:
        """``(omega, M_e)`` of the full-load torque peak."""
        grid = np.linspace(self.omega_idle, self.omega_rated, 2001)
        m = self.full_load_torque(grid)
        k = int(np.argmax(m))
        return float(grid[k]), float(m[k])

    def __repr__(self) -> str:
        kind = "Leiderman" if self.kind == LEIDERMAN else "table"
        return (f"DieselEngine({self.name!r}, {kind}, {self.p_max / 1e3:.1f} kW at "
                f"{self.omega_rated * 30 / math.pi:.0f} rpm)")


def friction_torque_at(fr_w: np.ndarray, fr_m: np.ndarray, omega: ArrayLike) -> np.ndarray:
    """Vectorised ``friction_torque`` over an array of speeds (rad/s)."""
    return elementwise(lambda w: friction_torque(w, fr_w, fr_m), omega)
