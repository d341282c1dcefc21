"""The batched driveline simulator: N vehicles, fixed sub-step, one compiled kernel.

>>> sim = Simulator("paper-14t", n=2)
>>> sim.reset([Scenario(grade_pct=0), Scenario(grade_pct=20)])
>>> sim.advance(np.array([[1, 0, 1.0], [1, 0, 1.0]]), duration=0.1)   # gear, lock-up, throttle
>>> sim.readout().speed_kmh

Commands per control period (one row per vehicle): target gear 1..6, lock-up 0/1, throttle 0..1.
A gear command starts a clutch-to-clutch shift to that gear (skip shifts included). A command that
arrives while a shift is in progress is held and carried out when the shift ends (the latest one
wins; counted in ``queued``). A downshift that would drive the gearbox input above the preset's
``clutches.max_engine_speed_rpm`` is rejected (the gear stays; counted in ``rejected``). When the
engine falls below its stall speed the vehicle's run ends (``stalled``) and its state freezes.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from tcenv.analysis.matching import match_point
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.physics.driveline import kinetic_energy
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import kernel
from tcenv.sim import layout as L
from tcenv.sim.params import ADAPTIVE_MAX_SUBSTEP_S, ADAPTIVE_TOLERANCE, Protections, pack, protection_rules
from tcenv.units import KMH_TO_M_S, M_S_TO_KMH, RPM_TO_RAD_S, grade_percent_to_angle

# batches at least this large run on all cores (measured on 2 cores with scripts/bench_sim.py's workload: from
# N = 2 on the parallel kernel takes 0.64x the serial one's time, 0.50x from N = 16; at N = 1 it takes 1.16x
# for starting its threads; results are identical)
PARALLEL_FROM = 2


class CommandError(ValueError):
    """A command is NaN, out of range or of the wrong shape."""


@dataclasses.dataclass(frozen=True)
class Readout:
    """Physical readouts of N vehicles (arrays of length N), SI unless the name says otherwise."""

    time: np.ndarray
    speed: np.ndarray  # m/s
    engine_speed: np.ndarray  # rad/s
    turbine_speed: np.ndarray  # rad/s
    wheel_speed: np.ndarray  # rad/s
    gear: np.ndarray  # engaged gear (the offgoing one during a shift)
    target_gear: np.ndarray  # oncoming gear during a shift, else the engaged gear
    pending_gear: np.ndarray  # the latest gear command not refused (carried out when a running shift ends)
    shifting: np.ndarray  # bool
    lockup_command: np.ndarray  # 0/1
    lockup_fraction: np.ndarray  # capacity fraction 0..1
    lockup_stuck: np.ndarray  # bool: engine and turbine turn together
    throttle: np.ndarray
    engine_torque: np.ndarray  # N*m
    impeller_torque: np.ndarray
    turbine_torque: np.ndarray
    tractive_force: np.ndarray  # N, at the tyre contact
    acceleration: np.ndarray  # m/s^2
    distance: np.ndarray  # m
    fuel: np.ndarray  # kg
    fuel_rate: np.ndarray  # kg/s
    stalled: np.ndarray  # bool
    shifts: np.ndarray
    rejected: np.ndarray
    queued: np.ndarray
    overridden: np.ndarray  # control periods whose lock-up command the protections overrode
    target_time: np.ndarray  # s, NaN until the target speed is reached
    grade_pct: np.ndarray
    target_speed: np.ndarray  # m/s

    @property
    def speed_kmh(self) -> np.ndarray:
        return self.speed * M_S_TO_KMH

    @property
    def engine_rpm(self) -> np.ndarray:
        return self.engine_speed / RPM_TO_RAD_S

    @property
    def speed_ratio(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.engine_speed > 0, self.turbine_speed / np.maximum(self.engine_speed, 1e-9), 0.0)

    def row(self, k: int) -> Readout:
        """The readout of vehicle ``k`` alone (arrays of length 1)."""
        return Readout(**{f.name: getattr(self, f.name)[k:k + 1] for f in dataclasses.fields(self)})


class Conditions(NamedTuple):
    """What a vehicle drives against in its scenario, as the simulator holds it (SI)."""

    mass_kg: float  # total vehicle mass with payload
    slope_rad: float  # road slope angle
    rolling_coefficient: float  # rolling-resistance coefficient of the soil, scaled
    adhesion: float  # tyre adhesion coefficient of the soil, scaled


class Simulator:
    """N vehicles of one preset.

    Args:
        preset: preset name, TOML path or a ``DrivelineConfig``.
        n: number of vehicles.
        substep_s: fixed integration sub-step h (default 5 ms).
        parallel: run the kernel on all cores (default: when ``n >= PARALLEL_FROM``).
        protections: the transmission controller's protections (default off, as in ``v0``): the
            lock-up clutch is released, or not engaged, while the turbine turns slower than
            ``clutches.min_engine_speed_rpm``, and an upshift that would put the gearbox input below
            that speed is refused (counted in ``rejected``, overrides in ``overridden``). ``"governor"``:
            the same, except that the upshift goes through while the lock-up is open and the gearbox
            input turns at or above the engine's rated speed (``tcenv.sim.params.Protections``).
        integrator: ``"fixed"`` (default; sub-steps of ``substep_s``, the numerics of tcenv 0.12.0 and of
            ``v0``/``v1``, bit for bit) or ``"adaptive"`` (Heun's method with each sub-step as long as
            ``tolerance`` allows, up to ``max_substep_s``; see ``tcenv.sim.kernel``).
    """

    def __init__(self, preset: str | DrivelineConfig = "paper-14t", n: int = 1, substep_s: float = 0.005,
                 parallel: bool | None = None, protections: Protections = False, integrator: str = "fixed",
                 max_substep_s: float = ADAPTIVE_MAX_SUBSTEP_S, tolerance: float = ADAPTIVE_TOLERANCE) -> None:
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n = {n!r} is out of range: allowed an integer >= 1")
        self.config = preset if isinstance(preset, DrivelineConfig) else load_preset(preset)
        self.driveline = self.config.build()
        self.n = int(n)
        self.substep_s = float(substep_s)
        self.protections: Protections = protection_rules(protections)  # an unknown value raises, naming them
        self.integrator = integrator
        self.max_substep_s = float(max_substep_s)
        self.tolerance = float(tolerance)
        self.P, self.T = pack(self.driveline, self.config.clutches, self.substep_s, self.protections, integrator,
                              self.max_substep_s, self.tolerance)
        self._kernel = kernel.advance_parallel if (parallel if parallel is not None else n >= PARALLEL_FROM) \
            else kernel.advance_serial
        self.S = np.zeros((self.n, L.NS))
        self.I = np.zeros((self.n, L.NI), dtype=np.int64)
        self.X = np.zeros((self.n, L.NX))
        self.U = np.zeros((self.n, L.NU))
        self.scenarios: list[Scenario] = []
        self.reset()

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        state["_kernel"] = "parallel" if self._kernel is kernel.advance_parallel else "serial"
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        state["_kernel"] = kernel.advance_parallel if state["_kernel"] == "parallel" else kernel.advance_serial
        self.__dict__.update(state)

    # --- set-up ---------------------------------------------------------------------------------

    def reset(self, scenarios: Scenario | Sequence[Scenario] | None = None, lockup: bool = False,
              indices: Sequence[int] | np.ndarray | None = None) -> None:
        """Put vehicles (all, or ``indices``) at the start of their scenarios.

        ``scenarios``: one for all, or one per vehicle reset. A rolling start puts the engine where
        the full-throttle steady state of the start gear (converter working, or locked with
        ``lockup=True``) would be; the engine idles at a standing start.
        """
        idx = np.arange(self.n) if indices is None else np.asarray(indices, dtype=int)
        if scenarios is None:
            scen: list[Scenario] = [Scenario()] * idx.size
        elif isinstance(scenarios, Scenario):
            scen = [scenarios] * idx.size
        else:
            scen = list(scenarios)
            if len(scen) != idx.size:
                raise ValueError(f"scenarios has {len(scen)} entries for {idx.size} vehicles")
        if not self.scenarios:
            self.scenarios = [Scenario()] * self.n
        d = self.driveline
        r = d.body.wheel_radius
        for k, sc in zip(idx, scen, strict=True):
            soil = d.soil(sc.soil)
            self.scenarios[k] = sc
            x = self.X[k]
            x[L.X_MASS] = d.body.mass + sc.payload_kg
            x[L.X_ALPHA] = float(grade_percent_to_angle(sc.grade_pct))
            x[L.X_FROLL] = soil.rolling_coefficient * sc.rolling_scale
            x[L.X_PHI] = soil.adhesion * sc.adhesion_scale
            x[L.X_VTARGET] = sc.target_speed_kmh * KMH_TO_M_S
            s = self.S[k]
            s[:] = 0.0
            i = self.I[k]
            i[:] = 0
            v0 = sc.start_speed_kmh * KMH_TO_M_S
            w_w = v0 / r
            ratio = d.gearbox.overall_ratio(sc.start_gear)
            w_t = ratio * w_w
            eng = d.engine
            if lockup:
                w_e = w_t
            else:
                w_p = match_point(eng, d.converter, w_t) if v0 > 0 else float("nan")
                w_e = w_p if np.isfinite(w_p) else max(eng.omega_idle, w_t)
            if v0 > 0 and not (eng.omega_stall < w_e <= self.P[L.P_W_MAX]):
                raise ValueError(
                    f"start_gear = {sc.start_gear} puts the engine at {w_e / RPM_TO_RAD_S:.0f} rpm at "
                    f"{sc.start_speed_kmh} km/h: allowed a gear that keeps it between stall speed and "
                    f"{self.P[L.P_W_MAX] / RPM_TO_RAD_S:.0f} rpm")
            s[L.S_WE], s[L.S_WT], s[L.S_WW], s[L.S_WV] = w_e, w_t, w_w, w_w
            s[L.S_LUF] = 1.0 if lockup else 0.0
            s[L.S_AF] = 1.0
            s[L.S_T_TARGET] = np.nan
            s[L.S_H] = self.substep_s
            i[L.I_GA] = sc.start_gear
            i[L.I_PENDING] = sc.start_gear
            i[L.I_LU_CMD] = 1 if lockup else 0
            i[L.I_STUCK + L.L_A] = 1
            i[L.I_STUCK + L.L_TY] = 1
            i[L.I_STUCK + L.L_LU] = 1 if lockup else 0
            i[L.I_STUCK + L.L_HO] = 1 if v0 == 0 else 0
            i[L.I_DIR:L.I_DIR + L.N_LINKS] = 1
            self.U[k] = (sc.start_gear, 1.0 if lockup else 0.0, 0.0)
        self.S[idx, L.S_E0] = self.kinetic_energy()[idx]


    # --- stepping -------------------------------------------------------------------------------

    def validate_commands(self, commands: ArrayLike) -> np.ndarray:
        """Commands as an (N, 3) float array; raises ``CommandError`` naming what is wrong."""
        u = np.asarray(commands, dtype=float)
        if u.ndim == 1 and u.shape[0] == L.NU:
            u = np.broadcast_to(u, (self.n, L.NU))
        if u.shape != (self.n, L.NU):
            raise CommandError(f"commands must have shape ({self.n}, 3) [gear, lock-up, throttle], got {u.shape}")
        gear, lu, thr = u[:, L.U_GEAR], u[:, L.U_LOCKUP], u[:, L.U_THROTTLE]
        # one combined test on the fast path; the slow path says what is wrong
        ok = (gear >= 1.0) & (gear <= N_GEARS) & (gear == np.floor(gear)) & ((lu == 0.0) | (lu == 1.0)) \
            & (thr >= 0.0) & (thr <= 1.0)
        if not ok.all():
            if not np.all(np.isfinite(u)):
                raise CommandError("commands contain NaN or infinity")
            if np.any(gear != np.round(gear)) or np.any(gear < 1) or np.any(gear > N_GEARS):
                raise CommandError(f"gear = {gear.tolist()} is out of range: allowed integers 1..{N_GEARS}")
            if np.any((lu != 0.0) & (lu != 1.0)):
                raise CommandError(f"lock-up = {lu.tolist()} is out of range: allowed 0 or 1")
            raise CommandError(f"throttle = {thr.tolist()} is out of range: allowed 0 <= throttle <= 1")
        return u

    def advance(self, commands: ArrayLike, duration: float) -> None:
        """Apply ``commands`` (N x [gear, lock-up, throttle], or one row for all) for ``duration`` seconds."""
        if not 0.0 < duration <= 60.0:  # also false for NaN
            raise ValueError(f"duration = {duration!r} is out of range: allowed 0 < duration <= 60 s")
        self.U[:] = self.validate_commands(commands)
        self._kernel(self.S, self.I, self.U, self.X, self.P, self.T, float(duration))

    def advance_valid(self, commands: np.ndarray, duration: float) -> None:
        """``advance`` without the checks, for callers whose commands are valid by construction.

        Such as an environment decoding its own action space. ``commands``: float (N, 3), C-contiguous.
        """
        self._kernel(self.S, self.I, commands, self.X, self.P, self.T, duration)

    # --- readouts -------------------------------------------------------------------------------

    def conditions(self, k: int) -> Conditions:
        """The driving conditions of vehicle ``k`` (its scenario's mass, slope, soil)."""
        x = self.X[k]
        return Conditions(float(x[L.X_MASS]), float(x[L.X_ALPHA]), float(x[L.X_FROLL]), float(x[L.X_PHI]))

    def readout(self) -> Readout:
        """A snapshot (copies) of every vehicle's physical state."""
        S, I, r = self.S, self.I, self.P[L.P_R]
        shifting = I[:, L.I_GB] > 0
        return Readout(
            time=S[:, L.S_T].copy(), speed=S[:, L.S_WV] * r, engine_speed=S[:, L.S_WE].copy(),
            turbine_speed=S[:, L.S_WT].copy(), wheel_speed=S[:, L.S_WW].copy(), gear=I[:, L.I_GA].copy(),
            target_gear=np.where(shifting, I[:, L.I_GB], I[:, L.I_GA]), pending_gear=I[:, L.I_PENDING].copy(),
            shifting=shifting,
            lockup_command=I[:, L.I_LU_CMD].copy(), lockup_fraction=S[:, L.S_LUF].copy(),
            lockup_stuck=(I[:, L.I_STUCK + L.L_LU] == 1) & (S[:, L.S_LUF] > 0), throttle=S[:, L.S_THROTTLE].copy(),
            engine_torque=S[:, L.S_M_ENG].copy(), impeller_torque=S[:, L.S_M_P].copy(),
            turbine_torque=S[:, L.S_M_T].copy(), tractive_force=S[:, L.S_F_TRACT].copy(),
            acceleration=S[:, L.S_ACC].copy(), distance=S[:, L.S_DIST].copy(), fuel=S[:, L.S_FUEL].copy(),
            fuel_rate=S[:, L.S_FUEL_RATE].copy(), stalled=I[:, L.I_STALLED] == 1, shifts=I[:, L.I_SHIFTS].copy(),
            rejected=I[:, L.I_REJECTED].copy(), queued=I[:, L.I_QUEUED].copy(),
            overridden=I[:, L.I_OVERRIDDEN].copy(),
            target_time=S[:, L.S_T_TARGET].copy(),
            grade_pct=np.tan(self.X[:, L.X_ALPHA]) * 100.0, target_speed=self.X[:, L.X_VTARGET].copy(),
        )

    def kinetic_energy(self, state: np.ndarray | None = None) -> np.ndarray:
        """Kinetic energy of every vehicle's four nodes (J); of ``state`` (rows of ``S``) if given."""
        S, X, P = self.S if state is None else state, self.X, self.P
        ke: np.ndarray = kinetic_energy(P[L.P_J_E], P[L.P_J_T], P[L.P_J_W], P[L.P_R], X[:, L.X_MASS], S[:, L.S_WE],
                                        S[:, L.S_WT], S[:, L.S_WW], S[:, L.S_WV])
        return ke

    def energy_audit(self, state: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Energy terms (J) since reset and the residual of the balance ``engine work = dKE + PE + losses``.

        The residual is absolute (J) and relative to the engine work. ``state``: a copy of ``S`` taken
        earlier (each vehicle's row at the moment it finished, say) to audit instead of the current one.
        """
        S, X, P = self.S if state is None else state, self.X, self.P
        pe = X[:, L.X_MASS] * P[L.P_G] * np.sin(X[:, L.X_ALPHA]) * S[:, L.S_DIST]
        terms = {
            "engine_work": S[:, L.S_W_ENG].copy(),
            "kinetic": self.kinetic_energy(S) - S[:, L.S_E0],
            "potential": pe,
            "converter_loss": S[:, L.S_L_CONV].copy(),
            "lockup_loss": S[:, L.S_L_LU].copy(),
            "shift_clutch_loss": S[:, L.S_L_CLUTCH].copy(),
            "gear_loss": S[:, L.S_L_MESH].copy(),
            "tyre_slip_loss": S[:, L.S_L_TYRE].copy(),
            "rolling_loss": S[:, L.S_L_ROLL].copy(),
            "aero_loss": S[:, L.S_L_AERO].copy(),
        }
        out = terms["engine_work"] - sum(v for k, v in terms.items() if k != "engine_work")
        terms["residual"] = out
        terms["residual_relative"] = out / np.maximum(np.abs(terms["engine_work"]), 1.0)
        return terms

    def energy_residual(self) -> np.ndarray:
        """``energy_audit()["residual_relative"]`` in fewer operations (for per-step infos)."""
        S, X, P = self.S, self.X, self.P
        pe = X[:, L.X_MASS] * P[L.P_G] * np.sin(X[:, L.X_ALPHA]) * S[:, L.S_DIST]
        work = S[:, L.S_W_ENG]
        res = work - (self.kinetic_energy() - S[:, L.S_E0]) - pe - S[:, L.S_L_CONV:L.S_L_AERO + 1].sum(axis=1)
        return res / np.maximum(np.abs(work), 1.0)
