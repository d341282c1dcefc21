"""The single-vehicle acceleration environments ``tcenv/Acceleration-v0`` to ``-v5`` and their ``Continuous`` twins."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from tcenv.config.driveline import DrivelineConfig
from tcenv.config.fields import ConfigError
from tcenv.envs.config import EnvConfig, env_config
from tcenv.envs.core import AccelerationCore, RewardTerms
from tcenv.envs.fleet import Fleet
from tcenv.envs.observation import config_observation_space


class AccelerationEnv(gym.Env[np.ndarray, np.ndarray]):
    """Reach a target speed as fast as possible, commanding gear, lock-up clutch and throttle.

    ## Description

    A heavy off-road vehicle (the seed paper's 14 t 6x6 by default: 195 kW Diesel, hydrodynamic torque
    converter with lock-up clutch, 6-speed powershift planetary gearbox) must reach a target speed as
    fast as possible. The agent commands, every control period (0.1 s; 0.5 s from v3), the target gear,
    the lock-up clutch and the throttle; a compiled time-domain simulator integrates engine, turbine, wheels and
    vehicle with friction clutches, clutch-to-clutch shifts, tyre adhesion and a hill holder (v0, v1:
    sub-steps of 5 ms; v2, v3: Heun's method with each sub-step as long as an error tolerance allows, up
    to 0.1 s, stick/slip events located as in v1).

    ## Action Space

    ``MultiDiscrete([G, C, K])``: gear, lock-up, throttle level (0..K-1 -> throttle 0..1 in K steps;
    ``throttle_levels`` K, 11 up to v2, 2 from v3). The lock-up component depends on ``lockup_action``:
    ``"absolute"`` (every version's default), C = 2: 0 released, 1 engaged; ``"relative"`` (opt-in),
    C = 3: 0 release, 1 hold, 2 engage from the latest lock-up command. The gear component depends on
    ``gear_action``: ``"absolute"`` (v0's default), G = 6, index 0..5 -> gears 1..6; ``"relative"`` (v1's
    and v2's default), G = 3: 0 down, 1 hold, 2 up from the current target gear (the latest gear command
    not refused; a step past 1st or 6th holds). A gear command starts a shift to that gear; commands during
    a shift are held until it ends; a downshift that would over-speed the engine is refused, and with
    the protections on so is an upshift that would put the gearbox input below the minimum speed
    (``action_masks()`` marks both invalid). The ``Continuous`` ids have ``Box(-1, 1, (3,), float32)``:
    gear from ``a0`` (absolute: six equal bins; relative: down below -1/3, up above +1/3, else hold),
    lock-up engaged when ``a1 > 0`` (relative: release below -1/3, engage above +1/3, else hold),
    throttle ``(a2 + 1)/2``. ``action_shape="joint"`` (opt-in, discrete ids) gives ``Discrete(G * C * K)``
    instead, one index per combination, ``index = (gear * C + lock-up) * K + throttle level`` in the
    components above (``tcenv.envs.actions.joint_to_factored``; ``action_masks()`` then has G * C * K
    entries). ``lockup_engage_offsets_s`` (opt-in; discrete ids, absolute lock-up, a command period) gives
    the lock-up component C = 1 + its length: 0 released, then 1, 2, ... engaged from each offset into the
    control period (0.0, 0.1, ... s), the previous lock-up command holding until then, so that a 0.5 s
    policy closes the clutch on the 0.1 s grid. ``upshift_offsets_s`` (opt-in; discrete ids, relative gear,
    a command period) likewise gives the gear component G = 2 + its length: 0 down, 1 hold, then 2, 3, ...
    up from each offset, the gear the simulator heads for commanded until then, so that a 0.5 s policy
    times an upshift on the 0.1 s grid (``action_masks()`` marks each up value as up). NaN, infinity, a
    wrong shape or (discrete) a value that is not an integer of the space raise ``ValueError`` naming the
    action and the space.

    ## Transmission controller protections

    ``protections=True`` (v1's and v2's default; off in v0) adds what a production TCU does, in the simulator,
    so that ``tcenv bench --protections`` applies the same rules: the lock-up clutch is released, or
    not engaged, while the turbine turns slower than the preset's ``clutches.min_engine_speed_rpm``
    (1000 rpm: a held lock-up drags the engine to the turbine speed), and an upshift whose gearbox input
    would turn slower than that is refused. ``info`` counts them (``overridden_lockup``: control periods
    with an overridden lock-up command; ``rejected_shifts``: refused gear commands). With them, no
    command sequence stalls the engine on a scenario whose full-throttle 1st-gear converter force
    holds the vehicle on its grade (``tcenv.analysis.tractive.holds_on_grade``; tested with named
    adversarial sequences and 10^5 random steps).
    ``upshift_at_governor=True`` (opt-in, every version off; ``tcenv bench --upshift-at-governor``) lets
    that upshift through while the lock-up is open and the gearbox input turns at or above the engine's rated
    speed: the gear is at its top, the open converter keeps the engine off the lug, and without it a vehicle
    whose ratio step exceeds rated over minimum speed (a hauler's 1st to 2nd) is held at the governor.

    ## Observation Space

    ``Box(low, high, (18,), float32)`` (v0-v2), ``(26,)`` in v3 (``observation_features = "tractive"``:
    entries 18-25, ``tcenv.envs.tractive_features``), ``(32,)`` in v4 (``observation_context = True``:
    entries 26-31, the vehicle context, ``tcenv.envs.vehicle_context``; ``(26,)`` with it hidden), ``(33,)``
    in v5 (``observation_lockup_reach = True``: entry 32, the lock-up reach, ``tcenv.envs.lockup_reach``;
    after the rest but the opt-in gear time, so ``(27,)`` with the context hidden), all entries normalised and
    clipped to finite bounds.
    The steady accelerations are at full throttle at the current speed, on the episode's grade and soil
    with its mass and the tyres' adhesion; "target gear" is the gear the vehicle heads for (the relative
    gear action steps from it); a gear and mode with no force at that speed counts with zero wheel force:

    | Num | Observation | Unit / normalisation | Min | Max |
    |-----|-------------|----------------------|-----|-----|
    | 0 | vehicle speed | v / 30 m/s | 0 | 2 |
    | 1 | engine (impeller) speed | omega_e / omega_rated | 0 | 1.5 |
    | 2 | turbine speed | omega_t / omega_rated | -0.5 | 1.5 |
    | 3 | converter speed ratio | omega_t / omega_e | -1 | 2 |
    | 4 | engaged gear | (gear - 1) / 5 | 0 | 1 |
    | 5 | target gear (oncoming during a shift) | (gear - 1) / 5 | 0 | 1 |
    | 6 | shift in progress | 0 / 1 | 0 | 1 |
    | 7 | lock-up command | 0 / 1 | 0 | 1 |
    | 8 | lock-up capacity fraction | - | 0 | 1 |
    | 9 | lock-up stuck (engine = turbine) | 0 / 1 | 0 | 1 |
    | 10 | road grade | % / 100 | -0.3 | 1 |
    | 11 | target speed | v_target / 30 m/s | 0 | 2 |
    | 12 | time | t / time budget | 0 | 1 |
    | 13 | vehicle acceleration | a / 5 m/s^2 | -2 | 2 |
    | 14 | rolling-resistance coefficient | f / 0.5 | 0 | 1 |
    | 15 | adhesion coefficient | phi / 1.5 | 0 | 1 |
    | 16 | vehicle mass | m / preset mass / 5 | 0 | 1 |
    | 17 | speed relative to the target | v / v_target | 0 | 1.5 |
    | 18 | steady acceleration, target gear, converter | a / 5 m/s^2 | -2 | 2 |
    | 19 | steady acceleration, target gear, locked | a / 5 m/s^2 | -2 | 2 |
    | 20 | steady acceleration, next gear up, converter | a / 5 m/s^2 | -2 | 2 |
    | 21 | steady acceleration, next gear up, locked | a / 5 m/s^2 | -2 | 2 |
    | 22 | steady acceleration, next gear down, converter | a / 5 m/s^2 | -2 | 2 |
    | 23 | steady acceleration, next gear down, locked | a / 5 m/s^2 | -2 | 2 |
    | 24 | steady acceleration, best gear and mode | a / 5 m/s^2 | -2 | 2 |
    | 25 | envelope's time from v to the target | T / 10 s | 0 | 6 |
    | 26 | rated power per vehicle mass | P / m / 20 W/kg | 0 | 3 |
    | 27 | converter stall speed at full throttle | omega_stall / omega_rated | 0 | 1.5 |
    | 28 | converter stall torque ratio | Kh(0) / 3 | 0 | 2 |
    | 29 | ratio spread, 1st / 6th gear | spread / 10 | 0 | 2 |
    | 30 | speed at rated engine speed, target gear, locked | v / 30 m/s | 0 | 3 |
    | 31 | speed at rated engine speed, next gear up, locked | v / 30 m/s | 0 | 3 |
    | 32 | share of the speed gap a lock-up would leave | (v_target - v - dv) / (v_target - v) | -1 | 2 |
    | 33 | time until the target gear's speed at rated engine speed, at its steady acceleration | T / 1 s | 0 | 10 |

    "preset mass" (entry 16) is the kerb mass of the vehicle driven; the mass of entries 16 and 26
    includes the scenario's payload. Entry 32's ``dv`` is the vehicle speed the engine's momentum would
    add if the lock-up closed now (angular momentum conserved across the clutch, in the engaged gear,
    with the episode's mass; ``tcenv.physics.vehicle.lockup_speed_gain``): 1 with the clutch closed, 0 where
    the engine's inertia alone would just carry the vehicle to the target, below 0 past it. Opt-in,
    ``lockup_reach_engagement``: ``dv`` also counts the speed gained while the clutch engages, entry 19's
    acceleration over the lock-up's engagement time (``tcenv.envs.lockup_reach``). Opt-in,
    ``observation_speed_scale = "vehicle"``: entries 0, 11, 30 and 31 divide by the vehicle's own speed at
    rated engine speed in top gear, locked, in place of 30 m/s (paper-14t: 28.3 m/s; a 120 t hauler: 4.7 m/s). Opt-in,
    ``observation_gear_time`` (with the tractive features): entry 33, after every other (so 34 entries in
    v5 and v6), the time the target gear has left, ``(v_end - v) / a`` with ``v_end`` entry 30's speed and ``a``
    the better of entries 18 and 19 (0 at or past ``v_end``, the bound 10 where ``a <= 0``;
    ``tcenv.envs.gear_time``): whether an upshift can wait for the next decision.

    ## Rewards

    ``-dt`` per control period (the last one only up to the moment the target is reached, located
    within a sub-step), so the return is minus the acceleration time. An engine stall ends the episode
    with an extra penalty equal to the unused time budget, so a stalled episode returns ``-time_budget``,
    the same as running out of time: stalling never pays. Optional potential-based shaping
    (``shaping=True``): ``gamma*Phi(s') - Phi(s)`` with ``Phi = -(v_target - v)/a_ref`` and ``Phi = 0``
    at episode end, which leaves the optimal policy unchanged. On in v1 and v2 with ``shaping_gamma = 1``: the
    terms then sum to ``-Phi(s0)`` in the undiscounted return, the task's measure, and standing still earns
    nothing (with 0.99 each step would earn ``0.01 * gap / a_ref``, more than the time penalty for speed
    gaps above 10 m/s, and PPO learnt to idle). Opt-in, ``shaping_potential = "envelope"``: ``Phi = -T(v)``,
    the time the tractive envelope of the episode's grade, soil and mass needs from the speed ``v`` to the
    target (``tcenv.analysis.time_to_go``), so that a step's reward ``-dt + T(v) - T(v')`` is minus the
    time it lost against that envelope. Opt-in, ``reward_scale = "envelope"``: every term of an episode
    divided by the envelope's time from its start to the target (s), so that the return is minus the
    acceleration time in units of that time and every scenario's relative loss weighs alike, as the
    benchmark's mean per-scenario gap counts it (one positive constant per episode: each episode's best
    policy is unchanged). ``info`` carries the terms (``reward_time``, ``reward_stall``, ``reward_shaping``),
    scaled alike.

    ## Info

    ``info = "full"`` (v0's default): every readout of ``tcenv.envs.info.INFO`` and the energy residual,
    recomputed each step, and the scenario's name. ``"thin"`` (v1's and v2's default): time, speed, gear, the
    counts, the outcome (``is_success``, ``target_time_s``, ``stalled``) and the reward terms, all numbers.
    Each value keeps one type for the whole episode from v1 on (``target_time_s`` is +inf before the target;
    v0 gives None there). ``"none"`` (opt-in): an empty info, for batched readers that turn every key into a
    tensor each step (TorchRL's ``GymWrapper``); the vector env's same-step ``final_obs`` stays.

    ## Vehicles

    One vehicle, ``preset``, up to v3. In v4 and v5 (``vehicles = "train"``) each episode drives one of the
    256 vehicles of the vehicle set ``train`` (``tcenv/vehicle_sets/train.toml``: 10-20 t, 145-265 kW,
    converters, ratio spreads, final drives, tyres and clutch times drawn around ``preset``;
    ``tcenv.analysis.vehicle_draw``), picked uniformly by the env's generator before the scenario, or
    ``reset(options={"vehicle": k})``; ``env.unwrapped.vehicle`` is its ``DrivelineConfig``. The sets
    ``interpolation`` and ``extrapolation`` are test vehicles inside and outside the training ranges.
    Gymnasium's ``gym.make_vec(..., vectorization_mode="sync")`` (the default for v4 and v5) is their vector env.

    ## Starting State

    The scenario's start (rest by default: engine at idle, 1st gear, converter working, hill holder
    on; a rolling start puts the engine at the full-throttle converter match of the start gear). The
    scenario is the configured one, a sample of the ``random_*`` ranges (``randomize=True``; the target
    is drawn below ``random_target_top_speed_fraction`` = 95 % of the vehicle's steady top speed on the
    drawn grade and soil, so that it can be reached, and ``random_standing_start_probability`` of the
    episodes start at rest; ``random_target_first_probability`` of them, opt-in, draw the target first and
    then a grade that can reach it; each target uniform in its range, or, opt-in, ``random_target_distribution =
    "log-uniform"``, uniform in its logarithm), a sample of a suite (``suite=...``), or
    ``reset(options={"scenario": Scenario | mapping | name})``.

    ## Episode End

    Terminated when the vehicle reaches the target speed or the engine stalls; truncated by
    ``TimeLimit`` after ``max_episode_steps = 600`` steps (120 from v3: the default 60 s budget); the env also
    truncates itself when a configured ``time_budget_s`` runs out.

    ## Arguments

    ``gym.make("tcenv/Acceleration-v2", config=EnvConfig(...) | mapping, render_mode=None | "rgb_array",
    preset="paper-14t")``; ``preset`` is a shortcut for ``config={"preset": ...}``. A mapping overrides
    the version's defaults (``tcenv.envs.config.DEFAULTS_BY_VERSION``); an ``EnvConfig`` is taken whole. See
    ``tcenv.envs.config.EnvConfig`` for every field (unknown keys raise).

    ## Version History

    * v6 (tcenv 0.18): v5 with the joint action (``action_shape = "joint"``): ``Discrete(12)``, one index
      per combination of v5's relative gear, lock-up and two throttle levels, ``(gear * 2 + lock-up) * 2 +
      throttle``; ``action_masks()`` has 12 entries. Same dynamics, numerics, commands, observation, reward,
      shaping, vehicles and scenario draws as v5 (a joint index steps as its components do in v5, tested).
      No ``AccelerationContinuous-v6``: the Box of the continuous ids is v5's.
    * v5 (tcenv 0.17): v4 with the lock-up reach in the observation (entry 32,
      ``observation_lockup_reach``), the cue of the finish-line lock-up on short climbs. Same dynamics,
      numerics, actions, reward, shaping, vehicles and scenario draws as v4.
    * v4 (tcenv 0.16): v3 on many vehicles: each episode's vehicle drawn from the set ``train``
      (``vehicles``), and the vehicle context in the observation (entries 26-31, ``observation_context``).
      Same dynamics, numerics, actions, reward, shaping and scenario draws (on the episode's vehicle) as v3.
    * v3 (tcenv 0.15): v2 made cheaper to learn: a control period of 0.5 s (``control_period_s``; 120
      steps in the 60 s budget), within which the command goes to the simulator every 0.1 s
      (``command_period_s``, as the benchmark drives a policy that holds its command), the 8 tractive
      features in the observation (entries 18-25), two throttle levels (``throttle_levels = 2``: off and
      full), and half the random episodes drawn target first (``random_target_first_probability = 0.5``:
      targets uniform over 12-80 km/h, then a grade that can reach them). Same dynamics, numerics,
      protections, reward and shaping as v2.
    * v2 (tcenv 0.13): v1 integrated by the adaptive integrator (``integrator = "adaptive"``): the same
      MDP, spaces, defaults, rewards and scenarios; about five times fewer sub-steps. Times to the target
      differ from v1's by the two integrators' errors, which are of the same size against an exact
      reference (scipy's DOP853 with located events; docs/results.md).
    * v1 (tcenv 0.4): TCU protections on, relative gear actions, thin info with one type per value,
      randomised scenarios by default (grades 0-40 %, road and soft soil, payload 0-8 t, rolling starts
      to 30 km/h, half the episodes at rest, targets 12-80 km/h that the vehicle can reach), shaping on
      with ``shaping_gamma = 1``. Same observation, control period and reward.
    * v0: initial version (tcenv 0.2: randomised targets stay below the reachable top speed, optional
      standing starts, observation 17: speed / target speed). Kept as it was.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    continuous = False

    def __init__(self, config: EnvConfig | Mapping[str, Any] | None = None, render_mode: str | None = None,
                 preset: str | None = None, version: int = 0) -> None:
        cfg = env_config(config, version)
        if preset is not None:
            cfg = cfg.replace(preset=preset)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: allowed None or one of {self.metadata['render_modes']}")
        self.config = cfg
        self.render_mode = render_mode
        self.version = version
        # with a vehicle set, each episode's vehicle has its own core (built when first driven)
        self.fleet = Fleet(cfg, self.continuous, version) if cfg.vehicles is not None else None
        self.vehicle_index = 0
        self.core = self.fleet.core(0) if self.fleet is not None else AccelerationCore(cfg, 1, self.continuous,
                                                                                         version)
        self.action_space = self.core.action_space()
        self.observation_space = config_observation_space(cfg)
        self.scenario = cfg.scenario

    @property
    def vehicle(self) -> DrivelineConfig:
        """The vehicle of the current episode."""
        return self.core.sim.config

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options and "vehicle" in options:
            if self.fleet is None:
                raise ConfigError("reset option 'vehicle' needs a vehicle set (env.vehicles)")
            options = dict(options)
            self.vehicle_index = int(options.pop("vehicle"))
            self.core = self.fleet.core(self.vehicle_index)
        elif self.fleet is not None:
            self.vehicle_index = int(self.np_random.integers(len(self.fleet)))
            self.core = self.fleet.core(self.vehicle_index)
        self.scenario = self.core.pick_scenario(self.np_random, options)
        self.core.reset_rows([0], [self.scenario])
        return self.core.observation_one(), self._info(RewardTerms(0.0, 0.0, 0.0))

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, terms = self.core.step_one(action)
        # TimeLimit (max_episode_steps = 600, the default budget) truncates; the env also truncates at
        # its own time_budget_s so that a configured budget and its stall penalty always agree
        return obs, reward, terminated, truncated, self._info(terms, self.core.last_row)

    def _info(self, terms: RewardTerms, row: list[float] | None = None) -> dict[str, Any]:
        info = self.core.info_one(row)
        if not self.core.info.empty:
            info.update(terms.info())
        if self.core.info.full:  # a string: batched readers (TorchRL's) cannot stack it, so not in the thin info
            info["scenario"] = self.scenario.name
        return info

    def action_masks(self) -> np.ndarray:
        """Valid actions for MaskablePPO: a flat boolean array of length 6 + 2 + K."""
        return self.core.action_masks()[0]

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from tcenv.envs.dashboard import render_dashboard

        frame = self.core.readouts.one(self.core.commands)
        return render_dashboard(frame, self.scenario, self.core.sim.driveline.engine.omega_rated)


class AccelerationContinuousEnv(AccelerationEnv):  # noqa: D101 (its docstring is AccelerationEnv's, assigned below)
    __doc__ = AccelerationEnv.__doc__
    continuous = True
