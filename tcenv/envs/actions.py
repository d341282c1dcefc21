"""Action spaces and their decoding into simulator commands ``[gear 1..6, lock-up 0/1, throttle 0..1]``.

Also the one home of the joint action (one index per combination of the components,
``EnvConfig.action_shape = "joint"``), of the relative gear action (down / hold / up from the current
target gear), which the Stable-Baselines3 adapter and the imitation warm start use, and of the relative
lock-up action (release / hold / engage from the current lock-up command), of the engage offsets
(``EnvConfig.lockup_engage_offsets_s``: the absolute lock-up component's engaged values, each taking effect
a number of command periods into the control period, ``lockup_delays``) and of the upshift offsets
(``EnvConfig.upshift_offsets_s``: the relative gear component's up values likewise, ``upshift_delays``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from tcenv.config.fields import ConfigError
from tcenv.envs.config import EnvConfig
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Readout

GEAR_DOWN, GEAR_HOLD, GEAR_UP = 0, 1, 2  # relative gear actions
N_RELATIVE = 3
LOCKUP_RELEASE, LOCKUP_HOLD, LOCKUP_ENGAGE = 0, 1, 2  # relative lock-up actions
N_LOCKUP_ABSOLUTE = 2  # released, engaged


# continuous relative components: below -1/3 is down (release), above +1/3 up (engage), else hold
RELATIVE_THRESHOLD = 1.0 / 3.0


def gear_choices(gear_action: str, upshift_offsets: int = 1) -> int:
    """How many values the discrete gear component has: 6 gears, or down / hold / up.

    ``upshift_offsets``: how many up values the relative component has (``EnvConfig.upshift_offsets_s``).
    """
    return N_RELATIVE - 1 + int(upshift_offsets) if gear_action == "relative" else N_GEARS


def lockup_choices(lockup_action: str, engage_offsets: int = 1) -> int:
    """How many values the discrete lock-up component has: released / engaged, or release / hold / engage.

    ``engage_offsets``: how many engaged values the absolute component has (``EnvConfig.lockup_engage_offsets_s``).
    """
    return N_RELATIVE if lockup_action == "relative" else N_LOCKUP_ABSOLUTE - 1 + int(engage_offsets)


def action_nvec(throttle_levels: int, gear_action: str = "absolute", lockup_action: str = "absolute",
                engage_offsets: int = 1, upshift_offsets: int = 1) -> tuple[int, int, int]:
    """The sizes of the discrete components: (gear, lock-up, throttle level)."""
    return (gear_choices(gear_action, upshift_offsets), lockup_choices(lockup_action, engage_offsets),
            int(throttle_levels))


def config_nvec(config: EnvConfig) -> tuple[int, int, int]:
    """``action_nvec`` of an env config."""
    return action_nvec(config.throttle_levels, config.gear_action, config.lockup_action,
                       len(config.lockup_engage_offsets_s), len(config.upshift_offsets_s))


def action_space(continuous: bool, throttle_levels: int, gear_action: str = "absolute",
                 lockup_action: str = "absolute", action_shape: str = "factored", engage_offsets: int = 1,
                 upshift_offsets: int = 1) -> spaces.Space:
    """``MultiDiscrete([6 or 3, 2 or 3, K])`` (gear, lock-up, throttle level) or ``Box(-1, 1, (3,))``.

    ``action_shape="joint"``: ``Discrete(G * C * K)``, one index per combination (``joint_to_factored``).
    ``engage_offsets``: the absolute lock-up component's engaged values (C = 1 + engage_offsets).
    ``upshift_offsets``: the relative gear component's up values (G = 2 + upshift_offsets).
    """
    if continuous:
        if action_shape == "joint":
            raise ConfigError("env.action_shape = 'joint' needs a discrete id: the Continuous ids act in a Box "
                              "(allowed: 'factored')")
        if engage_offsets != 1:
            raise ConfigError("env.lockup_engage_offsets_s needs a discrete id: the Continuous ids act in a Box "
                              "(allowed: [0.0])")
        if upshift_offsets != 1:
            raise ConfigError("env.upshift_offsets_s needs a discrete id: the Continuous ids act in a Box "
                              "(allowed: [0.0])")
        return spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    nvec = action_nvec(throttle_levels, gear_action, lockup_action, engage_offsets, upshift_offsets)
    if action_shape == "joint":
        return spaces.Discrete(math.prod(nvec))
    return spaces.MultiDiscrete(list(nvec))


def joint_to_factored(index: Any, nvec: tuple[int, int, int]) -> np.ndarray:
    """Joint indices (N,) -> factored actions (N, 3): ``index = (gear * C + lock-up) * K + throttle level``.

    Raises ``ValueError`` naming the action and ``Discrete(G * C * K)`` for a value that is not an index.
    """
    a = np.asarray(index)
    n = math.prod(nvec)
    if a.ndim == 2 and a.shape[1] == 1:
        a = a[:, 0]
    if a.ndim > 1 or not np.issubdtype(a.dtype, np.number):
        raise ValueError(f"actions of shape {a.shape} ({a.dtype}): allowed one integer per env in Discrete({n})")
    a = a.reshape(-1)
    if not np.issubdtype(a.dtype, np.integer):
        with np.errstate(invalid="ignore"):
            whole = bool(np.isfinite(a).all()) and bool(np.all(a == np.floor(a)))
        if not whole:
            raise ValueError(f"action {a.tolist()} is not integer: allowed Discrete({n})")
    ai = a.astype(np.int64)
    if np.any(ai < 0) or np.any(ai >= n):
        raise ValueError(f"action {a.tolist()} is outside Discrete({n})")
    return np.column_stack(np.unravel_index(ai, nvec)).astype(np.int64)


def factored_to_joint(actions: np.ndarray, nvec: tuple[int, int, int]) -> np.ndarray:
    """Factored actions (N, 3) -> joint indices (N,), the inverse of ``joint_to_factored``."""
    a = np.asarray(actions, dtype=np.int64).reshape(-1, 3)
    return np.ravel_multi_index((a[:, 0], a[:, 1], a[:, 2]), nvec).astype(np.int64)


def relative_to_absolute_gear(relative: np.ndarray, current_gear: np.ndarray) -> np.ndarray:
    """Relative gear actions (0 down, 1 hold, 2 up) -> gears 1..6 from ``current_gear``.

    A step past an end holds.
    """
    return np.clip(np.asarray(current_gear) + np.asarray(relative) - 1, 1, N_GEARS)


def absolute_to_relative_gear(gear: np.ndarray, current_gear: np.ndarray) -> np.ndarray:
    """Gears 1..6 -> the relative action that moves towards them from ``current_gear`` (0, 1 or 2)."""
    return np.clip(np.asarray(gear) - np.asarray(current_gear) + 1, GEAR_DOWN, GEAR_UP)


def relative_to_absolute(actions: np.ndarray, current_gear: np.ndarray) -> np.ndarray:
    """``[down/hold/up, lock-up, throttle level]`` rows -> ``[gear index 0..5, lock-up, throttle level]``."""
    a = np.asarray(actions).reshape(-1, 3).astype(np.int64)
    gear = relative_to_absolute_gear(a[:, 0], current_gear)
    return np.column_stack([gear - 1, a[:, 1], a[:, 2]])


def relative_to_absolute_lockup(relative: np.ndarray, current_lockup: np.ndarray) -> np.ndarray:
    """Relative lock-up actions (0 release, 1 hold, 2 engage) -> lock-up commands 0/1 from ``current_lockup``."""
    return np.clip(np.asarray(current_lockup) + np.asarray(relative) - 1, 0, 1)


def absolute_to_relative_lockup(lockup: np.ndarray, current_lockup: np.ndarray) -> np.ndarray:
    """Lock-up commands 0/1 -> the relative action that gives them from ``current_lockup`` (0, 1 or 2)."""
    return np.asarray(lockup) - np.asarray(current_lockup) + 1


def _space_text(continuous: bool, throttle_levels: int, gear_action: str = "absolute",
                lockup_action: str = "absolute", engage_offsets: int = 1, upshift_offsets: int = 1) -> str:
    if continuous:
        return "Box(-1, 1, (3,)), finite"
    return (f"MultiDiscrete([{gear_choices(gear_action, upshift_offsets)}, "
            f"{lockup_choices(lockup_action, engage_offsets)}, {throttle_levels}]), integers")


def decode_actions(actions: np.ndarray, continuous: bool, throttle_levels: int, gear_action: str = "absolute",
                   target_gear: np.ndarray | None = None, lockup_action: str = "absolute",
                   lockup_command: np.ndarray | None = None, action_shape: str = "factored",
                   engage_offsets: int = 1, upshift_offsets: int = 1) -> np.ndarray:
    """Actions (N, 3) of the action space -> commands ``[gear 1..6, lock-up 0/1, throttle 0..1]`` (N, 3).

    ``action_shape="joint"``: actions (N,) of ``Discrete(G * C * K)``, decoded as their factored triples.
    ``engage_offsets``: the absolute lock-up component's engaged values; each is the command 1 (when it takes
    effect is ``lockup_delays``'s). ``upshift_offsets``: the relative gear component's up values; each is up
    (when it takes effect is ``upshift_delays``'s).

    ``gear_action="relative"``: the gear component is down / hold / up from ``target_gear`` (N,), in
    the continuous space ``a0 < -1/3`` / between / ``a0 > 1/3``. ``lockup_action="relative"``: the
    lock-up component is release / hold / engage from ``lockup_command`` (N,), the latest command, in
    the continuous space likewise with ``a1``. Raises ``ValueError`` naming the action and the space for
    a wrong shape, NaN, or (discrete) a value that is not an integer of the space. Continuous actions
    outside [-1, 1] are clipped to the box.
    """
    if action_shape == "joint":
        actions = joint_to_factored(actions, action_nvec(throttle_levels, gear_action, lockup_action, engage_offsets,
                                                         upshift_offsets))
    commands = _decode_absolute(actions, continuous, throttle_levels, gear_action, lockup_action, engage_offsets,
                                upshift_offsets)
    if gear_action == "relative":
        commands[:, 0] = relative_to_absolute_gear(commands[:, 0], np.asarray(target_gear))
    if lockup_action == "relative":
        commands[:, 1] = relative_to_absolute_lockup(commands[:, 1], np.asarray(lockup_command))
    return commands


def decode_for_readout(actions: np.ndarray, continuous: bool, config: EnvConfig, readout: Readout) -> np.ndarray:
    """``decode_actions`` for a policy that drives the simulator outside an env (the bench).

    Its relative components step from the readout's latest commands, as the env's do from the
    simulator's: the gear it heads for (``pending_gear``) and the lock-up command.
    """
    return decode_actions(actions, continuous, config.throttle_levels, config.gear_action, readout.pending_gear,
                          config.lockup_action, readout.lockup_command, config.action_shape,
                          len(config.lockup_engage_offsets_s), len(config.upshift_offsets_s))


def lockup_delay_periods(config: EnvConfig) -> np.ndarray:
    """Per value of the absolute lock-up component, the command periods before it takes effect (int array).

    Released from the period's start, then engaged from each of ``config.lockup_engage_offsets_s``; until
    then the previous lock-up command stays.
    """
    return np.array([0, *_periods(config.lockup_engage_offsets_s, config)], dtype=np.int64)


def upshift_delay_periods(config: EnvConfig) -> np.ndarray:
    """Per value of the relative gear component, the command periods before it takes effect (int array).

    Down and hold from the period's start, then up from each of ``config.upshift_offsets_s``; until then the
    previous gear command (the gear the simulator heads for) stays.
    """
    return np.array([0, 0, *_periods(config.upshift_offsets_s, config)], dtype=np.int64)


def _periods(offsets_s: tuple[float, ...], config: EnvConfig) -> list[int]:
    period = config.command_period_s or config.control_period_s
    return [round(t / period) for t in offsets_s]


def _component_values(actions: np.ndarray, config: EnvConfig, column: int) -> np.ndarray:
    """(N,) one component's values of valid discrete actions of the config's space."""
    a = np.asarray(actions)
    if config.action_shape == "joint":
        return joint_to_factored(a, config_nvec(config))[:, column]
    return a.reshape(-1, 3)[:, column].astype(np.int64)


def lockup_delays(actions: np.ndarray, config: EnvConfig) -> np.ndarray | None:
    """(N,) command periods before each action's lock-up command takes effect; None with one engage offset.

    ``actions``: valid discrete actions of the config's space (decoded by ``decode_actions`` first, which
    names a bad one).
    """
    if len(config.lockup_engage_offsets_s) == 1:
        return None
    return lockup_delay_periods(config)[_component_values(actions, config, 1)]


def upshift_delays(actions: np.ndarray, config: EnvConfig) -> np.ndarray | None:
    """(N,) command periods before each action's gear command takes effect; None with one upshift offset.

    ``actions`` as ``lockup_delays``'s.
    """
    if len(config.upshift_offsets_s) == 1:
        return None
    return upshift_delay_periods(config)[_component_values(actions, config, 0)]


def command_delays(actions: np.ndarray, config: EnvConfig) -> np.ndarray | None:
    """(N, 2) command periods before each action's gear and lock-up commands take effect; None: none has offsets.

    The simulator gets the previous command of a component until its delay has passed (``upshift_delays``,
    ``lockup_delays``; a component without offsets has no delay).
    """
    gear, lockup = upshift_delays(actions, config), lockup_delays(actions, config)
    if gear is None and lockup is None:
        return None
    n = len(gear if gear is not None else lockup)  # type: ignore[arg-type]
    none = np.zeros(n, dtype=np.int64)
    return np.column_stack([none if gear is None else gear, none if lockup is None else lockup])


def _relative_from_box(a0: np.ndarray) -> np.ndarray:
    return np.where(a0 < -RELATIVE_THRESHOLD, GEAR_DOWN, np.where(a0 > RELATIVE_THRESHOLD, GEAR_UP, GEAR_HOLD))


def _relative_from_box_one(a: float) -> float:
    return float(GEAR_DOWN if a < -RELATIVE_THRESHOLD else GEAR_UP if a > RELATIVE_THRESHOLD else GEAR_HOLD)


def _decode_absolute(actions: np.ndarray, continuous: bool, throttle_levels: int, gear_action: str,
                     lockup_action: str, engage_offsets: int = 1, upshift_offsets: int = 1) -> np.ndarray:
    """Commands with the gear and lock-up columns still the action's (0/1/2 where relative)."""
    relative = gear_action == "relative"
    n_gear = gear_choices(gear_action, upshift_offsets)
    n_lockup = lockup_choices(lockup_action, engage_offsets)
    # its text only for an error message
    space = (continuous, throttle_levels, gear_action, lockup_action, engage_offsets, upshift_offsets)
    a = np.asarray(actions)
    if a.ndim != 2 or a.shape[1] != 3 or not np.issubdtype(a.dtype, np.number):
        raise ValueError(f"actions of shape {a.shape} ({a.dtype}): allowed one row of 3 numbers per env, "
                         f"each in {_space_text(*space)}")
    if continuous:
        af = a.astype(np.float64)
        if not np.isfinite(af).all():
            raise ValueError(f"action {a.tolist()} contains NaN or infinity: allowed {_space_text(*space)}")
        af = np.clip(af, -1.0, 1.0)
        if relative:
            gear = _relative_from_box(af[:, 0]).astype(np.float64)
        else:
            gear = np.clip(np.floor((af[:, 0] + 1.0) * (N_GEARS / 2.0)), 0, N_GEARS - 1) + 1.0
        if lockup_action == "relative":
            lockup = _relative_from_box(af[:, 1]).astype(np.float64)
        else:
            lockup = (af[:, 1] > 0.0).astype(np.float64)
        return np.column_stack([gear, lockup, (af[:, 2] + 1.0) * 0.5])
    if not np.issubdtype(a.dtype, np.integer):
        with np.errstate(invalid="ignore"):
            whole = np.isfinite(a).all() and bool(np.all(a == np.floor(a)))
        if not whole:
            raise ValueError(f"action {a.tolist()} is not integer: allowed {_space_text(*space)}")
    ai = a.astype(np.int64)
    if np.any(ai < 0) or np.any(ai >= np.array([n_gear, n_lockup, throttle_levels])):
        raise ValueError(f"action {a.tolist()} is outside MultiDiscrete([{n_gear}, {n_lockup}, {throttle_levels}])")
    # a relative up value from 2 on is up, whichever its offset
    gear_col = np.minimum(ai[:, 0], GEAR_UP).astype(np.float64) if relative else ai[:, 0] + 1.0
    # an absolute lock-up value from 1 up is engaged, whichever its offset
    lockup_col = ai[:, 1] if lockup_action == "relative" else np.minimum(ai[:, 1], 1)
    return np.column_stack([gear_col, lockup_col.astype(np.float64), ai[:, 2] / (throttle_levels - 1.0)])


def decode_action_one(action: Any, continuous: bool, throttle_levels: int, out: np.ndarray,
                      gear_action: str = "absolute", target_gear: int = 1, lockup_action: str = "absolute",
                      lockup_command: int = 0, action_shape: str = "factored", engage_offsets: int = 1,
                      upshift_offsets: int = 1) -> tuple[int, int]:
    """``decode_actions`` for one action in Python floats, written into the command row ``out``.

    Returns the discrete gear and lock-up components' values (what ``upshift_delay_periods`` and
    ``lockup_delay_periods`` index; 0 and 0 for a Box action).
    """
    if action_shape == "joint":
        action = _joint_one(action, action_nvec(throttle_levels, gear_action, lockup_action, engage_offsets,
                                                upshift_offsets))
    gear, lockup, throttle = _decode_one(action, continuous, throttle_levels, gear_action, lockup_action,
                                         engage_offsets, upshift_offsets)
    values = (0 if continuous or gear_action != "relative" else int(gear), 0 if continuous else int(lockup))
    if gear_action == "relative":
        step = min(int(gear), GEAR_UP) - 1  # an up value of a later offset is up
        gear = float(min(max(target_gear + step, 1), N_GEARS))
    if lockup_action == "relative":
        lockup = float(min(max(lockup_command + int(lockup) - 1, 0), 1))
    elif lockup > 1.0:  # an engaged value of a later offset
        lockup = 1.0
    out[:] = (gear, lockup, throttle)  # one numpy call: at N = 1 each costs more than the arithmetic
    return values


def _joint_one(action: Any, nvec: tuple[int, int, int]) -> list[int]:
    """One joint index (an int, a 0-d or 1-element array) -> its factored triple, in Python ints.

    ``joint_to_factored``'s order, by hand: at N = 1 numpy's ``unravel_index`` costs more than the arithmetic.
    """
    n = math.prod(nvec)
    value = action.tolist() if isinstance(action, (np.ndarray, np.generic)) else action
    if isinstance(value, list):
        if len(value) != 1:
            raise ValueError(f"action {value!r}: allowed one integer in Discrete({n})")
        value = value[0]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            isinstance(value, int) or (math.isfinite(value) and value == int(value))):
        raise ValueError(f"action {value!r} is not integer: allowed Discrete({n})")
    i = int(value)
    if not 0 <= i < n:
        raise ValueError(f"action {i} is outside Discrete({n})")
    per_gear = nvec[1] * nvec[2]
    return [i // per_gear, (i % per_gear) // nvec[2], i % nvec[2]]


def _decode_one(action: Any, continuous: bool, throttle_levels: int, gear_action: str, lockup_action: str,
                engage_offsets: int = 1, upshift_offsets: int = 1) -> tuple[float, float, float]:
    """One action of the space as ``(gear or relative value, lock-up value or relative index, throttle)`` floats."""
    relative = gear_action == "relative"
    n_gear = gear_choices(gear_action, upshift_offsets)
    n_lockup = lockup_choices(lockup_action, engage_offsets)
    # its text only for an error message
    space = (continuous, throttle_levels, gear_action, lockup_action, engage_offsets, upshift_offsets)
    try:
        a = action.tolist() if isinstance(action, np.ndarray) else list(action)
    except TypeError:
        a = [action]
    if len(a) != 3:
        raise ValueError(f"action {a!r}: allowed 3 numbers in {_space_text(*space)}")
    if continuous or not (type(a[0]) is int and type(a[1]) is int and type(a[2]) is int):
        # the common case, an integer array's tolist(), needs none of these checks
        if not all(isinstance(v, (int, float)) for v in a):  # numpy scalars are int/float subclasses
            raise ValueError(f"action {a!r}: allowed 3 numbers in {_space_text(*space)}")
        if continuous:
            if not (math.isfinite(a[0]) and math.isfinite(a[1]) and math.isfinite(a[2])):
                raise ValueError(f"action {a} contains NaN or infinity: allowed {_space_text(*space)}")
            a0, a1, a2 = (min(max(float(v), -1.0), 1.0) for v in a)
            if relative:
                gear = _relative_from_box_one(a0)
            else:
                gear = min(max(int((a0 + 1.0) * (N_GEARS / 2.0)), 0), N_GEARS - 1) + 1.0
            lockup = _relative_from_box_one(a1) if lockup_action == "relative" else (1.0 if a1 > 0.0 else 0.0)
            return gear, lockup, (a2 + 1.0) * 0.5
        if not all(isinstance(v, int) or (math.isfinite(v) and v == int(v)) for v in a):
            raise ValueError(f"action {a} is not integer: allowed {_space_text(*space)}")
        a = [int(v) for v in a]
    g, lu, th = a
    if not (0 <= g < n_gear and 0 <= lu < n_lockup and 0 <= th < throttle_levels):
        raise ValueError(f"action {a} is outside MultiDiscrete([{n_gear}, {n_lockup}, {throttle_levels}])")
    return g + (0.0 if relative else 1.0), float(lu), th / (throttle_levels - 1.0)
