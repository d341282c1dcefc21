"""Configuration of the acceleration environments (a validated frozen dataclass)."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping
from typing import Any, ClassVar

from tcenv.config.fields import Config, ConfigError, choice, flag, integer, number, numbers, text
from tcenv.config.scenario import Scenario
from tcenv.sim.params import Protections


def _default_scenario() -> Scenario:
    return Scenario(name="flat-0-60", target_speed_kmh=60.0)


#: ``EnvConfig.reward_scale``'s settings: rewards in seconds (every version's) or per episode over its envelope time
REWARD_SCALES = ("seconds", "envelope")
#: ``EnvConfig.observation_speed_scale``'s settings: speeds over 30 m/s (every version's) or over the vehicle's own
SPEED_SCALES = ("fixed", "vehicle")
#: ``EnvConfig.random_target_distribution``'s settings: a random target uniform in its range (every version's), or
#: log-uniform, so that each doubling of the target weighs alike and the short climbs are drawn more often
TARGET_DISTRIBUTIONS = ("uniform", "log-uniform")
#: the least a random target lies above its episode's start speed, km/h (scaled with the vehicle's top speed
#: where ``random_follow_vehicle``)
TARGET_ABOVE_START_KMH = 10.0
#: the fields of offsets into the control period (s), tuples here and lists in a mapping
OFFSET_FIELDS = ("lockup_engage_offsets_s", "upshift_offsets_s")


@dataclasses.dataclass(frozen=True)
class EnvConfig(Config):
    """Arguments of ``tcenv/Acceleration-v0`` and ``tcenv/AccelerationContinuous-v0``.

    Attributes:
        preset: preset name or TOML path of the vehicle.
        control_period_s: time between agent decisions (one env step).
        command_period_s: the transmission controller's period within a control period: the action's command
            goes to the simulator again every ``command_period_s``, so that a command refused by the
            protections (an upshift at too low a speed, the lock-up below the minimum speed) is taken as soon
            as it is allowed, as the benchmark's 0.1 s periods take a policy's held command (v3's 0.1 s);
            None (v0-v2): once per control period. The control period is a whole number of them.
        substep_s: integration sub-step of the simulator (the adaptive integrator's first).
        integrator: ``"fixed"`` (v0's and v1's: sub-steps of ``substep_s``, tcenv 0.12.0's numerics bit for
            bit) or ``"adaptive"`` (v2's: Heun's method with each sub-step as long as the simulator's error
            tolerance allows; ``tcenv.sim.kernel``). Same dynamics; the times differ by the integration
            error, which is of the same size for both against an exact reference (docs/results.md).
        throttle_levels: K, the number of throttle levels of the discrete action (0 .. 1 in K steps).
        time_budget_s: episode length; truncation after ``time_budget_s / control_period_s`` steps,
            and a stall is penalised with the budget it leaves unused.
        scenario: the scenario of every episode unless randomised or picked in ``reset(options=...)``.
        randomize: sample a scenario per episode from the ``random_*`` ranges (uniform).
        random_grade_pct, random_payload_kg, random_start_speed_kmh, random_target_speed_kmh:
            ``[low, high]`` ranges; random_soils: soils to choose from. The target is drawn at least
            10 km/h above the start speed.
        random_target_top_speed_fraction: a drawn target stays below this fraction of the vehicle's
            highest steady speed on the drawn grade and soil (so that every random episode can reach
            its target; grade, soil and payload are drawn again until it can); None: no such limit.
        random_target_first_probability: the share of random episodes drawn target first (0 in v0 and v1): soil,
            payload and a target uniform in ``random_target_speed_kmh``, then the grade uniform up to the
            steepest on which full throttle holds ``target / random_target_top_speed_fraction``. The others
            draw grade, soil and payload first and a target below that fraction of their top speed, which
            makes most targets low (a steep grade caps them; v1's median is 17 km/h, 3.5 % above 50 km/h);
            drawn target first, the targets spread over their range as the suites' do, the grades mostly low.
        random_target_distribution: ``"uniform"`` (every version's: a random target uniform over its range, km/h)
            or ``"log-uniform"`` (opt-in: uniform in the target's logarithm, so that 12-24 km/h is drawn as often
            as 24-48 km/h; the short climbs, where the benchmark's per-scenario gap is largest, make more of the
            episodes). Both draws use it, target first or not; the other draws are unchanged.
        random_standing_start_probability: the share of random episodes that start at rest, whatever
            ``random_start_speed_kmh`` says (the suites mostly start at rest, a measure-zero point of a range).
        random_follow_vehicle: where the env drives many vehicles (``vehicles``), scale each vehicle's
            random draws to it: the start and target speed ranges and the 10 km/h margin between start and
            target by its top speed over the centre preset's (flat road, no payload), the payload range by
            its mass over the centre's. The centre's own draws are unchanged, and a 120 t hauler with a top
            speed of 19 km/h draws targets of 2-15 km/h, not 12-80 km/h it cannot reach. Off: every vehicle
            draws from the ranges as given (v4-v6).
        suite: a named scenario suite to sample episodes from (overrides scenario and randomize).
        shaping: add potential-based shaping ``gamma*Phi(s') - Phi(s)`` with
            ``Phi = -(v_target - v)/shaping_accel_m_s2`` (an estimate of the time still needed, s);
            ``Phi = 0`` at episode end, so the optimal policy does not change (Ng et al. 1999).
        shaping_potential: ``"speed"`` (v0's and v1's ``Phi`` above) or ``"envelope"`` (opt-in):
            ``Phi = -T(v)``, the time still needed from speed ``v`` to the target along the tractive
            envelope's acceleration of the episode's grade, soil and mass
            (``tcenv.analysis.time_to_go``), so that a step's shaped reward is minus the time it lost
            against that envelope.
        shaping_gamma: the discount the shaping assumes: 1 keeps the undiscounted return's ranking of
            policies exactly (v1's default), the agent's gamma its discounted return's.
        shaping_accel_m_s2: the acceleration that converts the speed gap into seconds (``"speed"`` only).
        reward_scale: ``"seconds"`` (every version's: each reward term in seconds) or ``"envelope"`` (opt-in):
            every term of an episode divided by the time the tractive envelope needs from its start speed to
            its target (``tcenv.analysis.time_to_go``, s; kept between one control period and the time
            budget), so that the return counts in units of that time and a 2 s climb's relative loss weighs
            what a 60 s run's does, as the benchmark's mean per-scenario gap counts them. One positive
            constant per episode: each episode's best policy is unchanged.
        protections: the transmission controller's protections (``tcenv.sim.simulator.Simulator``):
            no lock-up while the turbine turns slower than the preset's ``clutches.min_engine_speed_rpm``,
            no upshift that would put the gearbox input below it.
        upshift_at_governor: (opt-in; needs ``protections``) that upshift goes through while the lock-up is
            open and the gearbox input turns at or above the engine's rated speed: the current gear is at its
            top, the engine on its governor line, and the open converter keeps the engine off the lug (the
            simulator's "governor" rules, ``sim_protections``). Without it a vehicle whose ratio step exceeds
            rated over minimum speed (a hauler's 1st to 2nd) is held in the gear at the governor
            (docs/results.md, 0.27.0).
        gear_action: ``"absolute"`` (the gear component picks gear 1..6) or ``"relative"`` (down / hold /
            up from the current target gear; a step past an end holds).
        lockup_action: ``"absolute"`` (v0's and v1's: the lock-up component is the command, released /
            engaged) or ``"relative"`` (opt-in: release / hold / engage from the latest lock-up command,
            so that one action closes the clutch for good and holding it needs no action at all).
        action_shape: ``"factored"`` (every version's: ``MultiDiscrete([G, C, K])``, one component each for
            gear, lock-up and throttle) or ``"joint"`` (opt-in, discrete ids only: ``Discrete(G * C * K)``,
            one index per combination, so that a policy's distribution can favour a combination, such as an
            upshift with the lock-up released, over its parts; ``tcenv.envs.actions.joint_to_factored``).
        lockup_engage_offsets_s: when within the control period an engage command takes effect (s): the
            absolute lock-up component's values are released, then engaged from each of these offsets (every
            version's ``(0.0,)``: released / engaged, from the period's start). Until its offset the previous
            lock-up command stays, so a policy of a 0.5 s period can close the clutch on the command period's
            0.1 s grid, where the finish-line lock-up of a short climb pays (``scripts/period_floor.py``).
            Opt-in, discrete ids with the absolute lock-up action only; ascending from 0, each a whole number
            of command periods below the control period (``tcenv.envs.actions.lockup_delay_periods``).
        upshift_offsets_s: when within the control period an upshift command takes effect (s): the relative
            gear component's values are down, hold, then up from each of these offsets (every version's
            ``(0.0,)``: down / hold / up, from the period's start). Until its offset the previous gear command
            stays, so a policy of a 0.5 s period can time an upshift on the command period's 0.1 s grid, as
            a hauler whose gears last about one control period needs (docs/results.md, 0.30.0). Opt-in,
            discrete ids with the relative gear action only; the same grid as ``lockup_engage_offsets_s``
            (``tcenv.envs.actions.upshift_delay_periods``).
        observation_features: ``"basic"`` (v0-v2: the 18 entries of ``tcenv.envs.observation.OBSERVATION``)
            or ``"tractive"`` (v3's: those and 8 tractive features, ``TRACTIVE_OBSERVATION``: the steady
            full-throttle accelerations of the target gear and its neighbours with the converter and
            locked, the envelope's, and the envelope's time to go; ``tcenv.envs.tractive_features``).
        vehicles: a vehicle set (``tcenv.config.vehicle_sets``: ``"train"``, v4's; or a TOML path) drawn around
            ``preset``: each episode drives one of its vehicles, picked uniformly (or named in
            ``reset(options={"vehicle": k})``); None (v0-v3): ``preset`` itself.
        observation_context: append the vehicle context (``tcenv.envs.vehicle_context``, 6 entries of
            ``CONTEXT_OBSERVATION``) to the observation (v4's default; False hides it, CARL's hidden context).
        observation_speed_scale: ``"fixed"`` (every version's: the observation's speeds, the vehicle's, the
            target's and the context's gear speeds, over 30 m/s) or ``"vehicle"`` (opt-in: over the vehicle's
            own speed at rated engine speed in top gear, locked; ``tcenv.envs.observation.speed_reference``),
            so that a policy of many vehicles sees a 17 km/h hauler's speeds on the scale a 100 km/h truck
            sees its own.
        observation_lockup_reach: append the lock-up reach (``tcenv.envs.lockup_reach``, 1 entry of
            ``LOCKUP_REACH_OBSERVATION``): the share of the speed gap to the target that closing the
            lock-up would leave, from the engine's momentum (the cue of the finish-line lock-up).
        observation_gear_time: append the gear time (``tcenv.envs.gear_time``, 1 entry of
            ``GEAR_TIME_OBSERVATION``, after every other; opt-in, needs the tractive features): how long the
            target gear has left at its steady full-throttle acceleration, the cue of an upshift that cannot
            wait for the next decision on a vehicle whose gears last about one control period.
        lockup_reach_engagement: the lock-up reach also counts what the vehicle gains while the clutch engages:
            the target gear's steady locked acceleration (the tractive feature) over the lock-up's engagement
            time ``lockup_engage_s`` (opt-in; needs ``observation_lockup_reach`` and the tractive features).
        info: ``"full"`` (every readout and the energy residual, recomputed each step), ``"thin"``
            (the episode's outcome, the counts and the reward terms; see ``tcenv.envs.info.INFO``) or
            ``"none"`` (an empty info; the vector env's same-step ``final_obs`` stays).
    """

    section: ClassVar[str] = "env"
    preset: str = text("paper-14t", optional=False)
    control_period_s: float = number(0.1, lo=0.01, hi=1.0, unit="s")
    command_period_s: float | None = number(None, lo=0.01, hi=1.0, unit="s", optional=True)
    substep_s: float = number(0.005, lo=1e-4, hi=0.01, unit="s")
    integrator: str = choice("fixed", ("fixed", "adaptive"))
    throttle_levels: int = integer(11, lo=2, hi=101)
    time_budget_s: float = number(60.0, lo=1.0, hi=600.0, unit="s")
    scenario: Scenario = dataclasses.field(default_factory=_default_scenario)
    randomize: bool = flag(False)
    random_grade_pct: tuple[float, float] = numbers((0.0, 20.0), lo=-30.0, hi=100.0, min_len=2, max_len=2)
    random_soils: tuple[str, ...] = ("road", "soft")
    random_payload_kg: tuple[float, float] = numbers((0.0, 6000.0), lo=0.0, hi=100000.0, min_len=2, max_len=2)
    random_start_speed_kmh: tuple[float, float] = numbers((0.0, 0.0), lo=0.0, hi=150.0, min_len=2, max_len=2)
    random_target_speed_kmh: tuple[float, float] = numbers((20.0, 60.0), lo=1.0, hi=200.0, min_len=2,
                                                           max_len=2)
    random_target_top_speed_fraction: float | None = number(0.95, lo=0.1, hi=1.0, optional=True)
    random_target_first_probability: float = number(0.0, lo=0.0, hi=1.0)
    random_target_distribution: str = choice("uniform", TARGET_DISTRIBUTIONS)
    random_standing_start_probability: float = number(0.0, lo=0.0, hi=1.0)
    random_follow_vehicle: bool = flag(False)
    suite: str | None = text(None)
    shaping: bool = flag(False)
    shaping_potential: str = choice("speed", ("speed", "envelope"))
    shaping_gamma: float = number(1.0, lo=0.0, hi=1.0)
    shaping_accel_m_s2: float = number(1.0, lo=0.01, hi=20.0, unit="m/s^2")
    reward_scale: str = choice("seconds", REWARD_SCALES)
    protections: bool = flag(False)
    upshift_at_governor: bool = flag(False)
    gear_action: str = choice("absolute", ("absolute", "relative"))
    lockup_action: str = choice("absolute", ("absolute", "relative"))
    action_shape: str = choice("factored", ("factored", "joint"))
    lockup_engage_offsets_s: tuple[float, ...] = numbers((0.0,), lo=0.0, hi=1.0, min_len=1, max_len=10, unit="s")
    upshift_offsets_s: tuple[float, ...] = numbers((0.0,), lo=0.0, hi=1.0, min_len=1, max_len=10, unit="s")
    observation_features: str = choice("basic", ("basic", "tractive"))
    vehicles: str | None = text(None)
    observation_context: bool = flag(False)
    observation_speed_scale: str = choice("fixed", SPEED_SCALES)
    observation_lockup_reach: bool = flag(False)
    lockup_reach_engagement: bool = flag(False)
    observation_gear_time: bool = flag(False)
    info: str = choice("full", ("full", "thin", "none"))

    def check(self) -> None:
        if self.random_follow_vehicle and self.vehicles is None:
            raise ConfigError(f"{self.key('random_follow_vehicle')} = True needs {self.key('vehicles')}: a vehicle set "
                              "whose vehicles the draws follow (one vehicle draws from the ranges as given)")
        for name in ("random_grade_pct", "random_payload_kg", "random_start_speed_kmh", "random_target_speed_kmh"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ConfigError(f"{self.key(name)} = [{lo}, {hi}] is out of range: allowed low <= high")
        # a draw's start stays 10 km/h below its target (the start range's top is cut per draw), so only
        # the start range's low end must leave that room
        if self.random_start_speed_kmh[0] + TARGET_ABOVE_START_KMH > self.random_target_speed_kmh[1]:
            raise ConfigError(f"{self.key('random_start_speed_kmh')} = {list(self.random_start_speed_kmh)} is out "
                              f"of range: allowed a low end at least {TARGET_ABOVE_START_KMH:g} km/h below "
                              f"random_target_speed_kmh's high end {self.random_target_speed_kmh[1]}")
        if not isinstance(self.scenario, Scenario):
            raise ConfigError(f"{self.key('scenario')} must be a Scenario or a mapping")
        if not self.random_soils or not all(isinstance(s, str) for s in self.random_soils):
            raise ConfigError(f"{self.key('random_soils')} must be a non-empty list of soil names")
        steps = self.time_budget_s / self.control_period_s
        if abs(steps - round(steps)) > 1e-9:
            raise ConfigError(f"{self.key('time_budget_s')} must be a whole number of control periods")
        if self.upshift_at_governor and not self.protections:
            raise ConfigError(f"{self.key('upshift_at_governor')} = True needs protections = True (it lifts one of "
                              "their refusals)")
        if self.lockup_reach_engagement and not (self.observation_lockup_reach
                                                 and self.observation_features == "tractive"):
            raise ConfigError(f"{self.key('lockup_reach_engagement')} = True needs observation_lockup_reach = True "
                              f"and observation_features = 'tractive' (its acceleration is a tractive feature)")
        if self.observation_gear_time and self.observation_features != "tractive":
            raise ConfigError(f"{self.key('observation_gear_time')} = True needs observation_features = 'tractive' "
                              f"(its accelerations are tractive features): allowed with {self.observation_features!r}"
                              " only False")
        if self.command_period_s is not None:
            k = self.control_period_s / self.command_period_s
            if abs(k - round(k)) > 1e-9 or round(k) < 1:
                raise ConfigError(f"{self.key('command_period_s')} = {self.command_period_s} is out of range: allowed "
                                  f"a whole fraction of control_period_s = {self.control_period_s}")
        self._check_offsets("lockup_engage_offsets_s", "lockup_action", "absolute")
        self._check_offsets("upshift_offsets_s", "gear_action", "relative")

    def _check_offsets(self, name: str, action: str, needed: str) -> None:
        """Offsets inside the control period on the command period's grid; more than one needs ``action = needed``."""
        offsets = getattr(self, name)
        key = self.key(name)
        if offsets[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(offsets)):
            raise ConfigError(f"{key} = {list(offsets)} is out of range: allowed strictly ascending offsets from 0.0")
        if len(offsets) == 1:
            return
        if getattr(self, action) != needed:
            raise ConfigError(f"{key} = {list(offsets)} needs {action} = {needed!r} (allowed with "
                              f"{getattr(self, action)!r}: [0.0])")
        if self.command_period_s is None:
            raise ConfigError(f"{key} = {list(offsets)} needs a command_period_s (allowed without one: [0.0])")
        for t in offsets:
            k = t / self.command_period_s
            if abs(k - round(k)) > 1e-9 or t >= self.control_period_s - 1e-9:
                raise ConfigError(f"{key} = {list(offsets)} is out of range: allowed whole multiples of "
                                  f"command_period_s = {self.command_period_s} below control_period_s = "
                                  f"{self.control_period_s}")

    @property
    def sim_protections(self) -> Protections:
        """The simulator's rules (``tcenv.sim.simulator.Simulator``'s ``protections``) of this config."""
        return "governor" if self.upshift_at_governor else self.protections

    @property
    def submissions_per_period(self) -> int:
        """How many times a control period's command goes to the simulator (``command_period_s``)."""
        return 1 if self.command_period_s is None else round(self.control_period_s / self.command_period_s)

    @property
    def max_episode_steps(self) -> int:
        return round(self.time_budget_s / self.control_period_s)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | EnvConfig | None, prefix: str | None = None) -> EnvConfig:
        if isinstance(mapping, EnvConfig):
            return mapping
        data = dict(mapping or {})
        if "scenario" in data and not isinstance(data["scenario"], Scenario):
            data["scenario"] = Scenario.from_mapping(data["scenario"])
        if "random_soils" in data:
            data["random_soils"] = tuple(data["random_soils"])
        for name in OFFSET_FIELDS:
            if isinstance(data.get(name), list):
                data[name] = tuple(data[name])
        return super().from_mapping(data, prefix)  # type: ignore[return-value]

    def to_mapping(self) -> dict[str, Any]:
        out = super().to_mapping()
        out["scenario"] = self.scenario.to_mapping()
        out["random_soils"] = list(self.random_soils)
        for name in OFFSET_FIELDS:
            out[name] = list(getattr(self, name))
        return out


#: what ``tcenv/Acceleration-v1`` (and its continuous twin) changes from v0's defaults; a user's config
#: overrides each. The training distribution of the shipped policy: grades to 40 %, both soils, payloads,
#: rolling and standing starts, targets the vehicle can reach (docs/results.md has what was measured).
V1_DEFAULTS: dict[str, Any] = {
    "protections": True,
    "gear_action": "relative",
    "info": "thin",
    "randomize": True,
    "random_grade_pct": (0.0, 40.0),
    "random_soils": ("road", "soft"),
    "random_payload_kg": (0.0, 8000.0),
    "random_start_speed_kmh": (0.0, 30.0),
    "random_target_speed_kmh": (12.0, 80.0),
    "random_standing_start_probability": 0.5,
    "shaping": True,
    # gamma_F = 1: the shaping telescopes to -Phi(s0) in the undiscounted return, the task's own measure, and
    # standing still earns nothing. With gamma_F = 0.99 each step earned (1 - 0.99) * gap / a_ref, more than
    # the 0.1 s time penalty for gaps above 10 m/s: two of three PPO seeds settled on idling (docs/results.md)
    "shaping_gamma": 1.0,
}
#: ``tcenv/Acceleration-v2``: v1 integrated by the adaptive integrator (about 5x fewer sub-steps)
V2_DEFAULTS: dict[str, Any] = {**V1_DEFAULTS, "integrator": "adaptive"}
#: ``tcenv/Acceleration-v3``: v2 made cheaper to learn (docs/results.md, 0.15.0): a control period of 0.5 s
#: (longer than the lock-up's 0.3 s engagement and a shift's 0.3 s ramp, so that one action's effect shows
#: in its own step: at 0.1 s a random lock-up command never stays long enough to close the clutch; the
#: command goes to the simulator every 0.1 s, as the benchmark drives a policy's held command), the
#: tractive features in the observation, two throttle levels (off, full: every search and rule-based policy
#: drives full throttle, and with eleven a random policy's throttle averages 0.5), and half the random
#: episodes drawn target first (targets uniform over 12-80 km/h as the suites' are; v1's median is 17 km/h)
V3_DEFAULTS: dict[str, Any] = {**V2_DEFAULTS, "control_period_s": 0.5, "command_period_s": 0.1,
                               "observation_features": "tractive",
                               "throttle_levels": 2, "random_target_first_probability": 0.5}
#: ``tcenv/Acceleration-v4``: v3 on many vehicles (docs/results.md, 0.16.0): each episode drives one of the
#: ``train`` set's 256 vehicles drawn around the preset, and the observation carries the vehicle context
V4_DEFAULTS: dict[str, Any] = {**V3_DEFAULTS, "vehicles": "train", "observation_context": True}
#: ``tcenv/Acceleration-v5``: v4 with the lock-up reach in the observation (docs/results.md, 0.17.0): the
#: share of the speed gap that the engine's momentum would cover if the lock-up closed now, the cue of the
#: finish-line lock-up on short climbs that the learners of v1-v4 rarely found
V5_DEFAULTS: dict[str, Any] = {**V4_DEFAULTS, "observation_lockup_reach": True}
#: ``tcenv/Acceleration-v6``: v5 with the joint action (docs/results.md, 0.18.0): one index per combination of
#: gear, lock-up and throttle (``Discrete(12)``), so that an upshift with the lock-up released is one choice
#: of the policy's distribution, not two independent ones that the learners of v3-v5 never combined
V6_DEFAULTS: dict[str, Any] = {**V5_DEFAULTS, "action_shape": "joint"}
DEFAULTS_BY_VERSION: dict[int, dict[str, Any]] = {0: {}, 1: V1_DEFAULTS, 2: V2_DEFAULTS, 3: V3_DEFAULTS,
                                                  4: V4_DEFAULTS, 5: V5_DEFAULTS, 6: V6_DEFAULTS}


def env_config(config: EnvConfig | Mapping[str, Any] | None, version: int = 0) -> EnvConfig:
    """The configuration of env version ``version`` with ``config`` on top of its defaults.

    An ``EnvConfig`` is taken as it is (it names every field); a mapping overrides the version's defaults.
    """
    if version not in DEFAULTS_BY_VERSION:
        raise ConfigError(f"env version {version!r} is unknown: allowed one of {sorted(DEFAULTS_BY_VERSION)}")
    if isinstance(config, EnvConfig):
        return config
    return EnvConfig.from_mapping({**DEFAULTS_BY_VERSION[version], **dict(config or {})})
