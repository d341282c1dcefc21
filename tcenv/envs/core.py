"""The batched engine behind the single and the vector environments.

``AccelerationCore`` owns a ``Simulator`` of N vehicles and does, for all of them at once, what an
environment step needs: decode actions into commands, advance one control period, build the
observation, the reward and the info. ``AccelerationEnv`` is the core with N = 1;
``AccelerationVectorEnv`` is the core with N = num_envs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces

from tcenv.analysis.time_to_go import EnvelopeTimeToGo, lookup, lookup_one
from tcenv.analysis.tractive import SteepestGrade, TopSpeed, TractiveCurve, tractive_curves
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.fields import ConfigError
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.envs.actions import (
    action_space,
    command_delays,
    decode_action_one,
    decode_actions,
    lockup_delay_periods,
    upshift_delay_periods,
)
from tcenv.envs.config import TARGET_ABOVE_START_KMH, EnvConfig
from tcenv.envs.info import InfoReader
from tcenv.envs.masks import action_masks
from tcenv.envs.observation import ObservationBuilder
from tcenv.envs.tractive_features import TRACTIVE_CURVE_POINTS
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator
from tcenv.units import KMH_TO_M_S, M_S_TO_KMH, RPM_TO_RAD_S, angle_to_grade_percent, grade_percent_to_angle

ROLLING_START_MIN_RPM = 1200.0  # the start gear of a random rolling start keeps the engine above this
ROLLING_START_MAX_FRACTION = 0.95  # ... and below this fraction of the over-speed limit


class RewardTerms(NamedTuple):
    """The reward's terms per vehicle (arrays, or floats for one vehicle); ``info`` carries each.

    In seconds as below, or with ``reward_scale = "envelope"`` over the episode's envelope time (1).
    """

    time: Any  # minus the time this step took towards the target (s)
    stall: Any  # minus the unused time budget, once, when the engine stalls (s)
    shaping: Any  # gamma * Phi(s') - Phi(s), potential-based (0 without shaping)

    @property
    def total(self) -> Any:
        return self.time + self.stall + self.shaping

    def info(self) -> dict[str, Any]:
        """The terms under their ``info`` keys."""
        return {"reward_time": self.time, "reward_stall": self.stall, "reward_shaping": self.shaping}


class StepOutcome(NamedTuple):
    """What one control period gives every vehicle."""

    reward: np.ndarray
    terminated: np.ndarray
    terms: RewardTerms


class AccelerationCore:
    """N vehicles, their episodes and the environment's faces of them (see the module docstring)."""

    def __init__(self, config: EnvConfig, n: int, continuous: bool, version: int = 0,
                 vehicle: DrivelineConfig | None = None, curves: list[TractiveCurve] | None = None,
                 draw_scales: tuple[float, float] = (1.0, 1.0)) -> None:
        """``vehicle``: the vehicle driven (default ``config.preset``); ``curves``: its tractive curves where known.

        ``draw_scales``: what its random draws' speeds and payloads are multiplied by (``random_follow_vehicle``:
        its top speed and mass over the centre preset's, from ``tcenv.envs.fleet``; 1 and 1 otherwise).
        """
        self.config = config
        self.n = n
        self.continuous = continuous
        self.version = version
        self.sim = Simulator(vehicle if vehicle is not None else config.preset, n=n, substep_s=config.substep_s,
                             protections=config.sim_protections, integrator=config.integrator)
        self.dt = config.control_period_s
        # the command goes to the simulator once per command period (the whole control period where None)
        self.submissions = config.submissions_per_period
        self.dt_submission = self.dt / self.submissions
        self.budget = config.time_budget_s
        self.k = config.throttle_levels
        self.speed_scale, self.payload_scale = draw_scales
        self.engage_offsets = len(config.lockup_engage_offsets_s)
        self.upshift_offsets = len(config.upshift_offsets_s)
        # per lock-up (gear) value, the command periods before it takes effect (None: all from the period's start)
        self.delay_periods = lockup_delay_periods(config).tolist() if self.engage_offsets > 1 else None
        self.gear_delay_periods = upshift_delay_periods(config).tolist() if self.upshift_offsets > 1 else None
        d = self.sim.driveline
        self.omega_rated = d.engine.omega_rated
        self.max_steps = config.max_episode_steps
        # v0's single env reports target_time_s None before the target; v1 keeps NaN (one type)
        self.info = InfoReader(self.sim, config.info, legacy_none=version == 0)
        # every readout, whatever the info level: what the dashboard shows
        self.readouts = InfoReader(self.sim, "full", legacy_none=version == 0)
        # vehicle 0 in Python values, for the single env (numpy's scalar calls cost more than its arithmetic):
        # S[0] and I[0] after the last step (None until the first), its steps and potential
        self.last_row: list[float] | None = None
        self.last_irow: list[int] | None = None
        self.steps_one = 0
        self.prev_phi_one = 0.0
        self.suite = load_suite(config.suite).scenarios if config.suite else None
        for where, soil in [("env.scenario.soil", config.scenario.soil),
                            *(("env.random_soils", s) for s in config.random_soils),
                            *((f"suite {config.suite}", sc.soil) for sc in (self.suite or []))]:
            if soil not in d.soils:
                raise ConfigError(f"{where}: soil {soil!r} is unknown: allowed one of {sorted(d.soils)}")
        self.steps = np.zeros(n, dtype=np.int64)
        self.commands = np.zeros((n, 3))
        self.prev_phi = np.zeros(n)
        self.ratios = d.gearbox.overall_ratios
        self.w_max = self.sim.P[L.P_W_MAX]
        self._curves: list[TractiveCurve] | None = curves
        self._top: TopSpeed | None = None
        self._steepest: SteepestGrade | None = None
        self.observer = ObservationBuilder.for_config(d, config, n, curves=self._tractive_curves()
                                                      if config.observation_features == "tractive" else None)
        # the time-to-go table of each vehicle's episode (built at its reset) for the envelope potential and
        # the envelope reward scale: the tractive features' own tables where the observation has them (the
        # same curves and grid)
        self._envelope_potential = config.shaping and config.shaping_potential == "envelope"
        self._envelope_scale = config.reward_scale == "envelope"
        envelope = self._envelope_potential or self._envelope_scale
        shared = self.observer.tractive if envelope else None
        self.time_to_go = (shared.time_to_go if shared is not None else
                           EnvelopeTimeToGo(d, curves=self._tractive_curves()) if envelope else None)
        self._own_ttg = envelope and shared is None
        self.ttg_tables = (shared.ttg_tables if shared is not None else
                           np.zeros((n, self.time_to_go.points if self.time_to_go else 0)))
        # what each vehicle's reward terms are multiplied by in its episode (1/s with the envelope scale)
        self.reward_scale = np.ones(n)
        self.reward_scale_one = 1.0

    # --- spaces ---------------------------------------------------------------------------------

    def action_space(self) -> spaces.Space:
        return action_space(self.continuous, self.k, self.config.gear_action, self.config.lockup_action,
                            self.config.action_shape, self.engage_offsets, self.upshift_offsets)

    # --- scenarios ------------------------------------------------------------------------------

    def pick_scenario(self, rng: np.random.Generator, options: Mapping[str, Any] | None) -> Scenario:
        """The scenario of a new episode.

        From ``options["scenario"]`` (a Scenario, mapping or suite name), else the suite, else
        randomised ranges, else the configured scenario.
        """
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
        # v0 and v1 (probability 0) draw nothing here, so that their scenario sequences stay as they were
        if c.random_target_first_probability and rng.random() < c.random_target_first_probability:
            return self._draw_target_first(rng)
        (s_lo, s_hi), (t_lo, t_hi), margin, (p_lo, p_hi) = self._draw_ranges()
        for _ in range(1000):
            grade = float(rng.uniform(*c.random_grade_pct))
            soil = str(c.random_soils[int(rng.integers(len(c.random_soils)))])
            payload = float(rng.uniform(p_lo, p_hi))
            top = t_hi
            if c.random_target_top_speed_fraction is not None:
                top = min(t_hi, c.random_target_top_speed_fraction * self._top_speed_kmh(grade, soil, payload))
            start_hi = min(s_hi, top - margin)
            if top < t_lo or start_hi < s_lo:
                continue  # no reachable target with these conditions: draw them again
            start = float(rng.uniform(s_lo, start_hi))
            if c.random_standing_start_probability and rng.random() < c.random_standing_start_probability:
                start = 0.0
            target = self._draw_target(rng, max(t_lo, start + margin), top)
            return Scenario(name="random", grade_pct=grade, soil=soil, payload_kg=payload, start_speed_kmh=start,
                            start_gear=self._start_gear(start), target_speed_kmh=target, time_limit_s=self.budget)
        raise ConfigError("env.random_*: 1000 draws of grade, soil and payload gave no target the vehicle can reach "
                          f"(random_target_speed_kmh = {list(c.random_target_speed_kmh)}, "
                          f"random_target_top_speed_fraction = {c.random_target_top_speed_fraction})")

    def _draw_target_first(self, rng: np.random.Generator) -> Scenario:
        """A random scenario whose target is drawn first, uniformly, and the grade below what can reach it.

        Soil and payload, then the target, then the grade uniformly up to the steepest on which full
        throttle holds ``target / random_target_top_speed_fraction`` (``SteepestGrade``), then the start;
        conditions that cannot reach the target at the lowest grade are drawn again.
        """
        c = self.config
        g_lo, g_hi = c.random_grade_pct
        (s_lo, s_hi), (t_lo, t_hi), margin, (p_lo, p_hi) = self._draw_ranges()
        fraction = c.random_target_top_speed_fraction or 1.0
        if self._steepest is None:
            self._steepest = SteepestGrade(self.sim.driveline, curves=self._tractive_curves())
        d = self.sim.driveline
        for _ in range(1000):
            soil = str(c.random_soils[int(rng.integers(len(c.random_soils)))])
            payload = float(rng.uniform(p_lo, p_hi))
            target = self._draw_target(rng, max(t_lo, s_lo + margin), t_hi)
            sl = d.soil(soil)
            alpha = self._steepest(d.body.mass + payload, target * KMH_TO_M_S / fraction, sl.rolling_coefficient,
                                   sl.adhesion)
            hi = min(g_hi, float(angle_to_grade_percent(alpha))) if np.isfinite(alpha) else -np.inf
            if hi < g_lo:
                continue  # not even the lowest grade lets these conditions reach the target: draw again
            grade = float(rng.uniform(g_lo, hi))
            start = float(rng.uniform(s_lo, min(s_hi, target - margin)))
            if c.random_standing_start_probability and rng.random() < c.random_standing_start_probability:
                start = 0.0
            return Scenario(name="random", grade_pct=grade, soil=soil, payload_kg=payload, start_speed_kmh=start,
                            start_gear=self._start_gear(start), target_speed_kmh=target, time_limit_s=self.budget)
        raise ConfigError("env.random_*: 1000 draws of soil, payload and target gave none the vehicle can reach "
                          f"on a grade of at least {g_lo} % "
                          f"(random_target_speed_kmh = {list(c.random_target_speed_kmh)})")

    def _draw_target(self, rng: np.random.Generator, lo_kmh: float, hi_kmh: float) -> float:
        """A random target between ``lo_kmh`` and ``hi_kmh`` (km/h, both > 0), by ``random_target_distribution``.

        "uniform" takes one ``rng.uniform`` draw, as every version did before the option, so that their
        scenario sequences stay as they were.
        """
        if self.config.random_target_distribution == "log-uniform":
            return float(np.exp(rng.uniform(np.log(lo_kmh), np.log(hi_kmh))))
        return float(rng.uniform(lo_kmh, hi_kmh))

    def _draw_ranges(self) -> tuple[tuple[float, float], tuple[float, float], float, tuple[float, float]]:
        """The random draws' start and target speed ranges (km/h), their margin (km/h) and payload range (kg).

        The config's, times ``draw_scales`` (1 and 1 unless ``random_follow_vehicle`` gave others).
        """
        c, k, m = self.config, self.speed_scale, self.payload_scale
        (s_lo, s_hi), (t_lo, t_hi), (p_lo, p_hi) = (c.random_start_speed_kmh, c.random_target_speed_kmh,
                                                    c.random_payload_kg)
        return (s_lo * k, s_hi * k), (t_lo * k, t_hi * k), TARGET_ABOVE_START_KMH * k, (p_lo * m, p_hi * m)

    def _tractive_curves(self) -> list[TractiveCurve]:
        """The driveline's full-throttle wheel-force curves, computed once for the three users below.

        ``TopSpeed``, ``SteepestGrade`` and ``EnvelopeTimeToGo`` use their wheel forces (flat, no adhesion limit).
        """
        if self._curves is None:
            self._curves = tractive_curves(self.sim.driveline, n=TRACTIVE_CURVE_POINTS)
        return self._curves

    def _top_speed_kmh(self, grade_pct: float, soil: str, payload_kg: float) -> float:
        """Highest steady full-throttle speed of the drawn conditions (km/h)."""
        if self._top is None:
            self._top = TopSpeed(self.sim.driveline, curves=self._tractive_curves())
        d, sl = self.sim.driveline, self.sim.driveline.soil(soil)
        alpha = float(grade_percent_to_angle(grade_pct))
        return M_S_TO_KMH * self._top(d.body.mass + payload_kg, alpha, sl.rolling_coefficient, sl.adhesion)

    def _start_gear(self, v_kmh: float) -> int:
        """The highest gear that keeps the engine above ``ROLLING_START_MIN_RPM`` at a rolling start (1 at rest).

        Below ``ROLLING_START_MAX_FRACTION`` of the over-speed limit in any case.
        """
        if v_kmh <= 0.0:
            return 1
        w_w = v_kmh / M_S_TO_KMH / self.sim.driveline.body.wheel_radius
        lo, hi = ROLLING_START_MIN_RPM * RPM_TO_RAD_S, ROLLING_START_MAX_FRACTION * self.w_max
        ok = [g for g in range(1, N_GEARS + 1) if lo <= self.ratios[g - 1] * w_w <= hi]
        if ok:
            return max(ok)
        # no gear between the two: the lowest one below the over-speed bound (at a low speed 1st gear; a
        # drawn vehicle's wide 1st-2nd step can put 1st above the bound and 2nd below the minimum)
        below = [g for g in range(1, N_GEARS + 1) if self.ratios[g - 1] * w_w <= hi]
        return min(below) if below else N_GEARS

    def reset_rows(self, idx: Sequence[int] | np.ndarray, scenarios: Sequence[Scenario]) -> None:
        self.sim.reset(list(scenarios), indices=np.asarray(idx))
        self.steps[idx] = 0
        self.observer.reset_rows(self.sim, np.asarray(idx))  # before the potential: it may read their tables
        if self._own_ttg and self.time_to_go is not None:
            X = self.sim.X[idx]
            self.ttg_tables[idx] = self.time_to_go.tables(X[:, L.X_MASS], X[:, L.X_ALPHA], X[:, L.X_FROLL],
                                                          X[:, L.X_PHI], X[:, L.X_VTARGET])
        self.commands[idx] = np.column_stack([[s.start_gear for s in scenarios], np.zeros(len(scenarios)),
                                              np.zeros(len(scenarios))])
        self.prev_phi[idx] = self.potential()[idx]
        if self._envelope_scale:
            self.reward_scale[idx] = 1.0 / self.envelope_time(idx)
        if self.n == 1:
            self.last_row = self.last_irow = None
            self.steps_one = 0
            self.prev_phi_one = float(self.prev_phi[0])
            self.reward_scale_one = float(self.reward_scale[0])

    def envelope_time(self, idx: Sequence[int] | np.ndarray) -> np.ndarray:
        """The envelope's time (s) from vehicles ``idx``'s speeds now to their targets, within [control period, budget].

        At their reset, ``reward_scale = "envelope"``'s unit of their episodes' rewards: the floor keeps a start
        at the target from dividing by zero, the budget is the longest an episode can count.
        """
        v = self.sim.S[idx, L.S_WV] * self.sim.P[L.P_R]
        t = lookup(self.ttg_tables[idx], v, self.sim.X[idx, L.X_VTARGET])
        return np.clip(t, self.dt, self.budget)

    # --- stepping -------------------------------------------------------------------------------

    def decode(self, actions: np.ndarray) -> np.ndarray:
        """Actions (N, 3) of the action space -> commands [gear, lock-up, throttle] (N, 3)."""
        return decode_actions(actions, self.continuous, self.k, self.config.gear_action, self.target_gear(),
                              self.config.lockup_action, self.sim.I[:, L.I_LU_CMD], self.config.action_shape,
                              self.engage_offsets, self.upshift_offsets)

    def command_delays(self, actions: np.ndarray) -> np.ndarray | None:
        """(N, 2) command periods before each action's gear and lock-up commands take effect, for ``advance``.

        None: every command from the period's start (``tcenv.envs.actions.command_delays``).
        """
        return command_delays(actions, self.config)

    def target_gear(self) -> np.ndarray:
        """The gear each vehicle is heading for: the latest gear command not refused (relative actions step from it)."""
        return self.sim.I[:, L.I_PENDING]

    def advance(self, commands: np.ndarray, delays: np.ndarray | None = None) -> StepOutcome:
        """One control period of every vehicle.

        ``delays`` (N, 2): the command periods during which each vehicle's previous gear and lock-up commands
        stay before the new ones (the method ``command_delays``'s; None: none).
        """
        S = self.sim.S
        t0 = S[:, L.S_T].copy()
        self.commands[:] = commands
        u = np.ascontiguousarray(commands, dtype=np.float64)
        if delays is not None and np.any(delays > 0):
            new = u[:, :2].copy()
            # the gear the simulator heads for (what a hold sends) and the lock-up command
            previous = np.column_stack([self.sim.I[:, L.I_PENDING], self.sim.I[:, L.I_LU_CMD]]).astype(np.float64)
            for j in range(self.submissions):
                u[:, :2] = np.where(j < delays, previous, new)
                self.sim.advance_valid(u, self.dt_submission)
        else:
            for _ in range(self.submissions):
                self.sim.advance_valid(u, self.dt_submission)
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
        if self._envelope_scale:
            k = self.reward_scale
            r_time, r_stall, r_shape = r_time * k, r_stall * k, r_shape * k
        terms = RewardTerms(r_time, r_stall, r_shape)
        return StepOutcome(terms.total, terminated, terms)

    def potential(self) -> np.ndarray:
        """Phi(s) (s): minus the time still needed, estimated from the speed gap.

        ``"speed"``: ``-(v_target - v)/a_ref``, a rough estimate; ``"envelope"``: ``-T(v)`` along the
        tractive envelope of the episode (``tcenv.analysis.time_to_go``).
        """
        v = self.sim.S[:, L.S_WV] * self.sim.P[L.P_R]
        v_target = self.sim.X[:, L.X_VTARGET]
        if self._envelope_potential:
            return -lookup(self.ttg_tables, v, v_target)
        return -np.maximum(v_target - v, 0.0) / self.config.shaping_accel_m_s2

    def potential_one(self, row: list[float]) -> float:
        """``potential()[0]`` from vehicle 0's state row ``S[0]`` as a list, in Python floats."""
        v = row[L.S_WV] * float(self.sim.P[L.P_R])
        v_target = float(self.sim.X[0, L.X_VTARGET])
        if self._envelope_potential:
            return -lookup_one(self.ttg_tables[0], v, v_target)
        return -max(v_target - v, 0.0) / self.config.shaping_accel_m_s2

    def truncated(self) -> np.ndarray:
        return self.steps >= self.config.max_episode_steps

    # --- one vehicle, in Python floats (numpy calls cost more than the arithmetic at N = 1) ------

    def step_one(self, action: Any) -> tuple[np.ndarray, float, bool, bool, RewardTerms]:
        """``advance`` + ``observation`` for N = 1; returns (obs, reward, terminated, truncated, terms).

        The same values as the batched path, in Python floats: vehicle 0's state rows are read as lists
        once per step and kept for the info of the same step.
        """
        sim = self.sim
        U = sim.U
        before = sim.I[0].tolist() if self.last_irow is None else self.last_irow
        lockup_action = self.config.lockup_action
        gear_value, value = decode_action_one(action, self.continuous, self.k, U[0], self.config.gear_action,
                                              before[L.I_PENDING], lockup_action,
                                              before[L.I_LU_CMD] if lockup_action == "relative" else 0,
                                              self.config.action_shape, self.engage_offsets, self.upshift_offsets)
        self.commands[0] = U[0]
        t0 = float(sim.S[0, L.S_T]) if self.last_row is None else self.last_row[L.S_T]
        delay = 0 if self.delay_periods is None else int(self.delay_periods[value])
        gear_delay = 0 if self.gear_delay_periods is None else int(self.gear_delay_periods[gear_value])
        if delay or gear_delay:
            new_gear, new_lockup = float(U[0, 0]), float(U[0, 1])
            for j in range(self.submissions):
                U[0, 0] = float(before[L.I_PENDING]) if j < gear_delay else new_gear
                U[0, 1] = float(before[L.I_LU_CMD]) if j < delay else new_lockup
                sim.advance_valid(U, self.dt_submission)
        else:
            for _ in range(self.submissions):
                sim.advance_valid(U, self.dt_submission)
        steps = self.steps_one + 1
        self.steps_one = steps
        self.steps[0] = steps
        row = sim.S[0].tolist()
        irow = sim.I[0].tolist()
        t_target = row[L.S_T_TARGET]
        reached = t_target == t_target  # not NaN
        stalled = irow[L.I_STALLED] == 1
        r_time = -((t_target if reached else row[L.S_T]) - t0)
        r_stall = -(self.budget - row[L.S_T]) if (stalled and not reached) else 0.0
        terminated = reached or stalled
        r_shape = 0.0
        if self.config.shaping:
            phi = 0.0 if terminated else self.potential_one(row)
            r_shape = self.config.shaping_gamma * phi - self.prev_phi_one
            self.prev_phi_one = phi
            self.prev_phi[0] = phi
        if self._envelope_scale:
            k = self.reward_scale_one
            r_time, r_stall, r_shape = r_time * k, r_stall * k, r_shape * k
        truncated = (not terminated) and steps >= self.max_steps
        terms = RewardTerms(r_time, r_stall, r_shape)
        self.last_row, self.last_irow = row, irow  # for the info of the same step
        return self.observer.one(sim), terms.total, terminated, truncated, terms

    def observation_one(self) -> np.ndarray:
        """The observation of vehicle 0 (same values as ``observation()[0]``)."""
        return self.observer.one(self.sim)

    # --- faces ----------------------------------------------------------------------------------

    def observation(self) -> np.ndarray:
        return self.observer.build(self.sim)

    def info_arrays(self) -> dict[str, np.ndarray]:
        """Readouts of every vehicle in the units of ``tcenv.envs.info.INFO`` (fresh arrays)."""
        return self.info.arrays(self.commands)

    def info_one(self, row: list[float] | None = None) -> dict[str, Any]:
        """Readouts of vehicle 0 as Python scalars (``row``: ``S[0]`` as a list after the last step, if at hand)."""
        return self.info.one(self.commands, row, self.last_irow if row is not None else None)

    def action_masks(self) -> np.ndarray:
        """(N, G + C + K) booleans for MaskablePPO, (N, G * C * K) joint (``tcenv.envs.masks.action_masks``)."""
        return action_masks(self.sim, self.k, self.config.gear_action, self.config.lockup_action,
                            self.config.action_shape, self.engage_offsets, self.upshift_offsets)
