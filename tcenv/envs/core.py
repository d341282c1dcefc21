"""The batched engine behind the single and the vector environments.

``AccelerationCore`` owns a ``Simulator`` of N vehicles and does, for all of them at once, what an
environment step needs: decode actions into commands, advance one control period, build the
observation, the reward and the info. ``AccelerationEnv`` is the core with N = 1;
``AccelerationVectorEnv`` is the core with N = num_envs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from tcenv.analysis.tractive import TopSpeed
from tcenv.config.fields import ConfigError
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.envs.config import EnvConfig
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator
from tcenv.units import RPM_TO_RAD_S, grade_percent_to_angle

V_REF = 30.0  # m/s, speed scale of the observation
A_REF = 5.0  # m/s^2, acceleration scale

#: (name, unit, low, high) of each observation entry, in order (normalised values)
OBSERVATION = (
    ("speed", "v / 30 m/s", 0.0, 2.0),
    ("engine_speed", "omega_e / omega_rated", 0.0, 1.5),
    ("turbine_speed", "omega_t / omega_rated", -0.5, 1.5),
    ("speed_ratio", "omega_t / omega_e", -1.0, 2.0),
    ("gear", "(gear - 1) / 5", 0.0, 1.0),
    ("target_gear", "(oncoming gear - 1) / 5", 0.0, 1.0),
    ("shifting", "1 while a shift is in progress", 0.0, 1.0),
    ("lockup_command", "0 / 1", 0.0, 1.0),
    ("lockup_fraction", "lock-up capacity fraction", 0.0, 1.0),
    ("lockup_stuck", "1 if engine and turbine turn together", 0.0, 1.0),
    ("grade", "grade % / 100", -0.3, 1.0),
    ("target_speed", "v_target / 30 m/s", 0.0, 2.0),
    ("time", "t / time budget", 0.0, 1.0),
    ("acceleration", "a / 5 m/s^2", -2.0, 2.0),
    ("rolling_coefficient", "f / 0.5", 0.0, 1.0),
    ("adhesion", "phi / 1.5", 0.0, 1.0),
    ("mass", "m / preset mass / 5", 0.0, 1.0),
    ("speed_to_target", "v / v_target", 0.0, 1.5),
)
OBS_LOW = np.array([o[2] for o in OBSERVATION], dtype=np.float32)
OBS_HIGH = np.array([o[3] for o in OBSERVATION], dtype=np.float32)
_LOW64 = OBS_LOW.astype(np.float64)
_HIGH64 = OBS_HIGH.astype(np.float64)


def observation_space() -> spaces.Box:
    return spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)


def decode_actions(actions: np.ndarray, continuous: bool, throttle_levels: int) -> np.ndarray:
    """Actions (N, 3) -> commands [gear 1..6, lock-up 0/1, throttle 0..1] (N, 3)."""
    a = np.asarray(actions)
    if continuous:
        af = np.clip(a.astype(np.float64), -1.0, 1.0)
        gear = np.clip(np.floor((af[:, 0] + 1.0) * 3.0), 0, 5) + 1.0
        return np.column_stack([gear, (af[:, 1] > 0.0).astype(np.float64), (af[:, 2] + 1.0) * 0.5])
    ai = a.astype(np.int64)
    if np.any(ai < 0) or np.any(ai >= np.array([6, 2, throttle_levels])):
        raise ValueError(f"action {a.tolist()} is outside MultiDiscrete([6, 2, {throttle_levels}])")
    return np.column_stack([ai[:, 0] + 1.0, ai[:, 1].astype(np.float64), ai[:, 2] / (throttle_levels - 1.0)])


def build_observation(sim: Simulator, omega_rated: float, budget_s: float, preset_mass: float) -> np.ndarray:
    """The (N, 18) float32 observation of every vehicle of ``sim`` (table: ``OBSERVATION``)."""
    S, I, X, P = sim.S, sim.I, sim.X, sim.P
    r = P[L.P_R]
    w_e = S[:, L.S_WE]
    shifting = I[:, L.I_GB] > 0
    target_gear = np.where(shifting, I[:, L.I_GB], I[:, L.I_GA])
    obs = np.empty((sim.n, len(OBSERVATION)), dtype=np.float64)
    obs[:, 0] = S[:, L.S_WV] * r / V_REF
    obs[:, 1] = w_e / omega_rated
    obs[:, 2] = S[:, L.S_WT] / omega_rated
    obs[:, 3] = S[:, L.S_WT] / np.maximum(w_e, 1.0)
    obs[:, 4] = (I[:, L.I_GA] - 1) / 5.0
    obs[:, 5] = (target_gear - 1) / 5.0
    obs[:, 6] = shifting
    obs[:, 7] = I[:, L.I_LU_CMD]
    obs[:, 8] = S[:, L.S_LUF]
    obs[:, 9] = (I[:, L.I_STUCK + L.L_LU] == 1) & (S[:, L.S_LUF] > 0.0)
    obs[:, 10] = np.tan(X[:, L.X_ALPHA])
    obs[:, 11] = X[:, L.X_VTARGET] / V_REF
    obs[:, 12] = S[:, L.S_T] / budget_s
    obs[:, 13] = S[:, L.S_ACC] / A_REF
    obs[:, 14] = X[:, L.X_FROLL] / 0.5
    obs[:, 15] = X[:, L.X_PHI] / 1.5
    obs[:, 16] = X[:, L.X_MASS] / preset_mass / 5.0
    # the target speed itself is an entry too, but how close the vehicle is to it decides the last lock-up
    obs[:, 17] = obs[:, 0] / np.maximum(obs[:, 11], 1e-3)
    return np.clip(obs, OBS_LOW, OBS_HIGH).astype(np.float32)


class AccelerationCore:
    """N vehicles, their episodes and the environment's faces of them (see the module docstring)."""

    def __init__(self, config: EnvConfig, n: int, continuous: bool) -> None:
        self.config = config
        self.n = n
        self.continuous = continuous
        self.sim = Simulator(config.preset, n=n, substep_s=config.substep_s)
        self.dt = config.control_period_s
        self.budget = config.time_budget_s
        self.k = config.throttle_levels
        d = self.sim.driveline
        self.omega_rated = d.engine.omega_rated
        self.preset_mass = d.body.mass
        self.suite = load_suite(config.suite).scenarios if config.suite else None
        for where, soil in [("env.scenario.soil", config.scenario.soil),
                            *(("env.random_soils", s) for s in config.random_soils),
                            *((f"suite {config.suite}", sc.soil) for sc in (self.suite or []))]:
            if soil not in d.soils:
                raise ConfigError(f"{where}: soil {soil!r} is unknown: allowed one of {sorted(d.soils)}")
        self.steps = np.zeros(n, dtype=np.int64)
        self.commands = np.zeros((n, 3))
        self.prev_phi = np.zeros(n)
        self.ratios = d.gearbox.ratios * d.gearbox.final_drive
        self.w_max = self.sim.P[L.P_W_MAX]
        self._top: TopSpeed | None = None

    # --- spaces ---------------------------------------------------------------------------------

    def action_space(self) -> spaces.Space:
        if self.continuous:
            return spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        return spaces.MultiDiscrete([6, 2, self.k])

    # --- scenarios ------------------------------------------------------------------------------

    def pick_scenario(self, rng: np.random.Generator, options: Mapping[str, Any] | None) -> Scenario:
        """The scenario of a new episode: from ``options["scenario"]`` (a Scenario, mapping or suite
        name), else the suite, else randomised ranges, else the configured scenario."""
        if options and "scenario" in options:
            s = options["scenario"]
            if isinstance(s, Scenario):
                return s
            if isinstance(s, str):
                pool: list[Scenario] = list(self.suite or [])
                for sc in pool:
                    if sc.name == s:
                        return sc
                raise ConfigError(f"scenario {s!r} is not in the env's suite: allowed {[x.name for x in pool]}")
            return Scenario.from_mapping(s)
        if options:
            unknown = set(options) - {"scenario"}
            if unknown:
                raise ConfigError(f"unknown reset option(s) {sorted(unknown)}: allowed 'scenario'")
        c = self.config
        if self.suite:
            return self.suite[int(rng.integers(len(self.suite)))]
        if not c.randomize:
            return c.scenario
        (s_lo, s_hi), (t_lo, t_hi) = c.random_start_speed_kmh, c.random_target_speed_kmh
        for _ in range(1000):
            grade = float(rng.uniform(*c.random_grade_pct))
            soil = str(c.random_soils[int(rng.integers(len(c.random_soils)))])
            payload = float(rng.uniform(*c.random_payload_kg))
            top = t_hi
            if c.random_target_top_speed_fraction is not None:
                top = min(t_hi, c.random_target_top_speed_fraction * self._top_speed_kmh(grade, soil, payload))
            start_hi = min(s_hi, top - 10.0)
            if top < t_lo or start_hi < s_lo:
                continue  # no reachable target with these conditions: draw them again
            start = float(rng.uniform(s_lo, start_hi))
            if c.random_standing_start_probability and rng.random() < c.random_standing_start_probability:
                start = 0.0
            target = float(rng.uniform(max(t_lo, start + 10.0), top))
            return Scenario(name="random", grade_pct=grade, soil=soil, payload_kg=payload, start_speed_kmh=start,
                            start_gear=self._start_gear(start), target_speed_kmh=target, time_limit_s=self.budget)
        raise ConfigError("env.random_*: 1000 draws of grade, soil and payload gave no target the vehicle can reach "
                          f"(random_target_speed_kmh = {list(c.random_target_speed_kmh)}, "
                          f"random_target_top_speed_fraction = {c.random_target_top_speed_fraction})")

    def _top_speed_kmh(self, grade_pct: float, soil: str, payload_kg: float) -> float:
        """Highest steady full-throttle speed of the drawn conditions (km/h)."""
        if self._top is None:
            self._top = TopSpeed(self.sim.driveline)
        d, sl = self.sim.driveline, self.sim.driveline.soil(soil)
        alpha = float(grade_percent_to_angle(grade_pct))
        return 3.6 * self._top(d.body.mass + payload_kg, alpha, sl.rolling_coefficient, sl.adhesion)

    def _start_gear(self, v_kmh: float) -> int:
        """The highest gear that keeps the engine above 1200 rpm at a rolling start (1 at rest)."""
        if v_kmh <= 0.0:
            return 1
        w_w = v_kmh / 3.6 / self.sim.driveline.body.wheel_radius
        ok = [g for g in range(1, 7) if 1200 * RPM_TO_RAD_S <= self.ratios[g - 1] * w_w <= 0.95 * self.w_max]
        return max(ok) if ok else 1

    def reset_rows(self, idx: Sequence[int] | np.ndarray, scenarios: Sequence[Scenario]) -> None:
        self.sim.reset(list(scenarios), indices=np.asarray(idx))
        self.steps[idx] = 0
        self.commands[idx] = np.column_stack([[s.start_gear for s in scenarios], np.zeros(len(scenarios)),
                                              np.zeros(len(scenarios))])
        self.prev_phi[idx] = self.potential()[idx]

    # --- stepping -------------------------------------------------------------------------------

    def decode(self, actions: np.ndarray) -> np.ndarray:
        """Actions (N, 3) of the action space -> commands [gear, lock-up, throttle] (N, 3)."""
        return decode_actions(actions, self.continuous, self.k)

    def advance(self, commands: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One control period; returns (reward, terminated, r_time, r_stall, r_shaping)."""
        S = self.sim.S
        t0 = S[:, L.S_T].copy()
        self.commands[:] = commands
        self.sim.advance_valid(np.ascontiguousarray(commands, dtype=np.float64), self.dt)
        self.steps += 1
        reached = np.isfinite(S[:, L.S_T_TARGET])
        stalled = self.sim.I[:, L.I_STALLED] == 1
        t_end = np.where(reached, S[:, L.S_T_TARGET], S[:, L.S_T])
        r_time = -(t_end - t0)
        r_stall = np.where(stalled & ~reached, -(self.budget - S[:, L.S_T]), 0.0)
        terminated = reached | stalled
        r_shape = np.zeros(self.n)
        if self.config.shaping:
            phi = np.where(terminated, 0.0, self.potential())
            r_shape = self.config.shaping_gamma * phi - self.prev_phi
            self.prev_phi = phi
        return r_time + r_stall + r_shape, terminated, r_time, r_stall, r_shape

    def potential(self) -> np.ndarray:
        """Phi(s) = -(v_target - v)/a_ref (s): minus a rough time still needed."""
        v = self.sim.S[:, L.S_WV] * self.sim.P[L.P_R]
        return -np.maximum(self.sim.X[:, L.X_VTARGET] - v, 0.0) / self.config.shaping_accel_m_s2

    def truncated(self) -> np.ndarray:
        return self.steps >= self.config.max_episode_steps

    # --- one vehicle, in Python floats (numpy calls cost more than the arithmetic at N = 1) ------

    def step_one(self, action: Any) -> tuple[np.ndarray, float, bool, bool, float, float, float]:
        """``advance`` + ``observation`` for N = 1; returns (obs, reward, terminated, truncated, terms...)."""
        a = action.tolist() if isinstance(action, np.ndarray) else list(action)
        U = self.sim.U
        if self.continuous:
            a0, a1, a2 = (min(max(float(v), -1.0), 1.0) for v in a)
            U[0, 0] = min(max(int((a0 + 1.0) * 3.0), 0), 5) + 1.0
            U[0, 1] = 1.0 if a1 > 0.0 else 0.0
            U[0, 2] = (a2 + 1.0) * 0.5
        else:
            g, lu, th = int(a[0]), int(a[1]), int(a[2])
            if not (0 <= g < 6 and 0 <= lu < 2 and 0 <= th < self.k) or len(a) != 3:
                raise ValueError(f"action {a} is outside MultiDiscrete([6, 2, {self.k}])")
            U[0, 0] = g + 1.0
            U[0, 1] = float(lu)
            U[0, 2] = th / (self.k - 1.0)
        self.commands[0] = U[0]
        S = self.sim.S
        t0 = float(S[0, L.S_T])
        self.sim.advance_valid(U, self.dt)
        self.steps[0] += 1
        row = S[0].tolist()
        t_target = row[L.S_T_TARGET]
        reached = t_target == t_target  # not NaN
        stalled = self.sim.I[0, L.I_STALLED] == 1
        r_time = -((t_target if reached else row[L.S_T]) - t0)
        r_stall = -(self.budget - row[L.S_T]) if (stalled and not reached) else 0.0
        terminated = bool(reached or stalled)
        r_shape = 0.0
        if self.config.shaping:
            phi = 0.0 if terminated else float(self.potential()[0])
            r_shape = self.config.shaping_gamma * phi - float(self.prev_phi[0])
            self.prev_phi[0] = phi
        truncated = (not terminated) and self.steps[0] >= self.config.max_episode_steps
        return self.observation_one(row), r_time + r_stall + r_shape, terminated, bool(truncated), r_time, r_stall, \
            r_shape

    def observation_one(self, row: list[float] | None = None) -> np.ndarray:
        """The observation of vehicle 0 (same values as ``observation()[0]``)."""
        S, I, X, P = self.sim.S, self.sim.I, self.sim.X, self.sim.P
        s = S[0].tolist() if row is None else row
        i = I[0].tolist()
        x = X[0].tolist()
        w_e = s[L.S_WE]
        shifting = i[L.I_GB] > 0
        target_gear = i[L.I_GB] if shifting else i[L.I_GA]
        vals = (
            s[L.S_WV] * P[L.P_R] / V_REF, w_e / self.omega_rated, s[L.S_WT] / self.omega_rated,
            s[L.S_WT] / max(w_e, 1.0), (i[L.I_GA] - 1) / 5.0, (target_gear - 1) / 5.0, float(shifting),
            float(i[L.I_LU_CMD]), s[L.S_LUF], float(i[L.I_STUCK + L.L_LU] == 1 and s[L.S_LUF] > 0.0),
            math.tan(x[L.X_ALPHA]), x[L.X_VTARGET] / V_REF, s[L.S_T] / self.budget, s[L.S_ACC] / A_REF,
            x[L.X_FROLL] / 0.5, x[L.X_PHI] / 1.5, x[L.X_MASS] / self.preset_mass / 5.0,
            (s[L.S_WV] * P[L.P_R] / V_REF) / max(x[L.X_VTARGET] / V_REF, 1e-3),
        )
        return np.minimum(np.maximum(np.array(vals), _LOW64), _HIGH64).astype(np.float32)

    # --- faces ----------------------------------------------------------------------------------

    def observation(self) -> np.ndarray:
        return build_observation(self.sim, self.omega_rated, self.budget, self.preset_mass)

    def info_arrays(self) -> dict[str, np.ndarray]:
        """Physical readouts of every vehicle (fresh arrays)."""
        S, I, P = self.sim.S, self.sim.I, self.sim.P
        r = P[L.P_R]
        return {
            "time_s": S[:, L.S_T].copy(),
            "speed_kmh": S[:, L.S_WV] * r * 3.6,
            "engine_rpm": S[:, L.S_WE] / RPM_TO_RAD_S,
            "turbine_rpm": S[:, L.S_WT] / RPM_TO_RAD_S,
            "gear": I[:, L.I_GA].copy(),
            "shifting": I[:, L.I_GB] > 0,
            "lockup_fraction": S[:, L.S_LUF].copy(),
            "throttle": self.commands[:, 2].copy(),
            "engine_torque_nm": S[:, L.S_M_ENG].copy(),
            "turbine_torque_nm": S[:, L.S_M_T].copy(),
            "tractive_force_n": S[:, L.S_F_TRACT].copy(),
            "fuel_kg": S[:, L.S_FUEL].copy(),
            "shifts": I[:, L.I_SHIFTS].copy(),
            "rejected_shifts": I[:, L.I_REJECTED].copy(),
            "queued_shifts": I[:, L.I_QUEUED].copy(),
            "stalled": I[:, L.I_STALLED] == 1,
            "is_success": np.isfinite(S[:, L.S_T_TARGET]),
            "target_time_s": S[:, L.S_T_TARGET].copy(),
            "energy_residual": self.sim.energy_residual(),
        }

    def action_masks(self) -> np.ndarray:
        """(N, 6 + 2 + K) booleans for MaskablePPO: gears that would over-speed the engine are invalid."""
        w_w = self.sim.S[:, L.S_WW]
        gear_ok = self.ratios[None, :] * w_w[:, None] <= self.w_max
        current = self.sim.I[:, L.I_GA]
        gear_ok[np.arange(self.n), current - 1] = True  # holding the current gear is always allowed
        return np.concatenate([gear_ok, np.ones((self.n, 2 + self.k), dtype=bool)], axis=1)
