"""The observation: tables of entries (name, unit, scale, bounds) and their builder.

Each entry is a physical quantity ``q`` in its unit, normalised as ``(q - offset) / scale`` and
clipped to ``[low, high]``. A scale is a number or the name of a reference of the env
(``omega_rated``, ``time_budget``, ``v_ref``: the speeds' scale, ``V_REF_M_S``, or where
``EnvConfig.observation_speed_scale = "vehicle"`` the vehicle's own, ``speed_reference``).
``OBSERVATION`` is v0-v2's 18 entries; v3 appends the 8 tractive features of ``TRACTIVE_OBSERVATION``
(``EnvConfig.observation_features = "tractive"``), v4 the 6 of the vehicle context,
``CONTEXT_OBSERVATION`` (``EnvConfig.observation_context``), v5 the lock-up reach,
``LOCKUP_REACH_OBSERVATION`` (``EnvConfig.observation_lockup_reach``), and an opt-in entry after every other,
the gear time, ``GEAR_TIME_OBSERVATION`` (``EnvConfig.observation_gear_time``). One compiled loop
(``_observe``) builds the 18 for every vehicle of a simulator (the vector env) or for vehicle 0 (the
single env, where numpy's calls per entry would cost more than the arithmetic), so the two are equal bit
for bit by construction; the env docstring's table is tested against the tables.
"""

from __future__ import annotations

import math
import sys
from typing import NamedTuple

import numpy as np
from gymnasium import spaces
from numba import njit

from tcenv.analysis.tractive import TractiveCurve, tractive_curves
from tcenv.envs.config import SPEED_SCALES, EnvConfig
from tcenv.envs.gear_time import GearTime
from tcenv.envs.lockup_reach import LockupReach
from tcenv.envs.tractive_features import TRACTIVE_CURVE_POINTS, TractiveFeatures
from tcenv.envs.vehicle_context import VehicleContext, rated_gear_speeds
from tcenv.physics.driveline import Driveline
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import compile_cache
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator

V_REF_M_S = 30.0  # speed scale of the observation (``observation_speed_scale = "fixed"``)
A_REF_M_S2 = 5.0  # acceleration scale
F_REF = 0.5  # rolling-resistance coefficient scale
PHI_REF = 1.5  # adhesion coefficient scale
MASS_REF = 5.0  # mass scale, in multiples of the preset's mass
T_REF_S = 10.0  # time-to-go scale
POWER_TO_MASS_REF_W_KG = 20.0  # power-per-mass scale (W/kg; paper-14t: 13.9)
KH_REF = 3.0  # stall-torque-ratio scale
SPREAD_REF = 10.0  # ratio-spread scale
GEAR_TIME_REF_S = 1.0  # gear-time scale (s)
SPEED_TO_TARGET_FLOOR = 1e-3  # normalised target speed below which speed/target is taken against this


class ObservationEntry(NamedTuple):
    """One observation entry: ``(quantity - offset) / scale``, clipped to ``[low, high]``."""

    name: str
    description: str  # the quantity, as the env docstring's table names it
    normalisation: str  # the normalisation with the quantity's unit, as the table writes it
    scale: float | str  # a number, or the name of an env reference (``omega_rated``, ``time_budget``, ``v_ref``)
    low: float
    high: float
    offset: float = 0.0


_E = ObservationEntry
#: the observation, in order; quantities in SI (speeds m/s and rad/s, acceleration m/s^2, mass kg, time s)
OBSERVATION: tuple[ObservationEntry, ...] = (
    _E("speed", "vehicle speed", "v / 30 m/s", "v_ref", 0.0, 2.0),
    _E("engine_speed", "engine (impeller) speed", "omega_e / omega_rated", "omega_rated", 0.0, 1.5),
    _E("turbine_speed", "turbine speed", "omega_t / omega_rated", "omega_rated", -0.5, 1.5),
    _E("speed_ratio", "converter speed ratio", "omega_t / omega_e", 1.0, -1.0, 2.0),
    _E("gear", "engaged gear", "(gear - 1) / 5", N_GEARS - 1.0, 0.0, 1.0, offset=1.0),
    _E("target_gear", "target gear (oncoming during a shift)", "(gear - 1) / 5", N_GEARS - 1.0, 0.0, 1.0, offset=1.0),
    _E("shifting", "shift in progress", "0 / 1", 1.0, 0.0, 1.0),
    _E("lockup_command", "lock-up command", "0 / 1", 1.0, 0.0, 1.0),
    _E("lockup_fraction", "lock-up capacity fraction", "-", 1.0, 0.0, 1.0),
    _E("lockup_stuck", "lock-up stuck (engine = turbine)", "0 / 1", 1.0, 0.0, 1.0),
    _E("grade", "road grade", "% / 100", 1.0, -0.3, 1.0),
    _E("target_speed", "target speed", "v_target / 30 m/s", "v_ref", 0.0, 2.0),
    _E("time", "time", "t / time budget", "time_budget", 0.0, 1.0),
    _E("acceleration", "vehicle acceleration", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("rolling_coefficient", "rolling-resistance coefficient", "f / 0.5", F_REF, 0.0, 1.0),
    _E("adhesion", "adhesion coefficient", "phi / 1.5", PHI_REF, 0.0, 1.0),
    _E("mass", "vehicle mass", "m / preset mass / 5", MASS_REF, 0.0, 1.0),
    # the target speed itself is an entry too, but how close the vehicle is to it decides the last lock-up
    _E("speed_to_target", "speed relative to the target", "v / v_target", 1.0, 0.0, 1.5),
)
#: v3's tractive features (``tcenv.envs.tractive_features``, in its order), after the entries above; the
#: steady accelerations are at full throttle, "target gear" is the gear the vehicle heads for
TRACTIVE_OBSERVATION: tuple[ObservationEntry, ...] = (
    _E("accel_converter", "steady acceleration, target gear, converter", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("accel_locked", "steady acceleration, target gear, locked", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("accel_up_converter", "steady acceleration, next gear up, converter", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("accel_up_locked", "steady acceleration, next gear up, locked", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("accel_down_converter", "steady acceleration, next gear down, converter", "a / 5 m/s^2", A_REF_M_S2,
       -2.0, 2.0),
    _E("accel_down_locked", "steady acceleration, next gear down, locked", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("accel_envelope", "steady acceleration, best gear and mode", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("time_to_go", "envelope's time from v to the target", "T / 10 s", T_REF_S, 0.0, 6.0),
)
#: v4's vehicle context (``tcenv.envs.vehicle_context``, in its order), after the entries above
#: (``EnvConfig.observation_context``); power per mass in W/kg (= kW/t)
CONTEXT_OBSERVATION: tuple[ObservationEntry, ...] = (
    _E("power_to_mass", "rated power per vehicle mass", "P / m / 20 W/kg", POWER_TO_MASS_REF_W_KG, 0.0, 3.0),
    _E("stall_speed", "converter stall speed at full throttle", "omega_stall / omega_rated", 1.0, 0.0, 1.5),
    _E("stall_torque_ratio", "converter stall torque ratio", "Kh(0) / 3", KH_REF, 0.0, 2.0),
    _E("ratio_spread", "ratio spread, 1st / 6th gear", "spread / 10", SPREAD_REF, 0.0, 2.0),
    _E("gear_speed", "speed at rated engine speed, target gear, locked", "v / 30 m/s", "v_ref", 0.0, 3.0),
    _E("gear_speed_up", "speed at rated engine speed, next gear up, locked", "v / 30 m/s", "v_ref", 0.0, 3.0),
)
#: v5's lock-up reach (``tcenv.envs.lockup_reach``), last (``EnvConfig.observation_lockup_reach``)
LOCKUP_REACH_OBSERVATION: tuple[ObservationEntry, ...] = (
    _E("lockup_reach", "share of the speed gap a lock-up would leave", "(v_target - v - dv) / (v_target - v)", 1.0,
       -1.0, 2.0),
)
#: the gear time (``tcenv.envs.gear_time``), opt-in, after every other entry (``EnvConfig.observation_gear_time``)
GEAR_TIME_OBSERVATION: tuple[ObservationEntry, ...] = (
    _E("gear_time", "time until the target gear's speed at rated engine speed, at its steady acceleration",
       "T / 1 s", GEAR_TIME_REF_S, 0.0, 10.0),
)
#: the observation of each ``EnvConfig.observation_features`` setting (without the context)
OBSERVATIONS: dict[str, tuple[ObservationEntry, ...]] = {
    "basic": OBSERVATION, "tractive": OBSERVATION + TRACTIVE_OBSERVATION}


def observation_entries(features: str = "basic", context: bool = False, lockup_reach: bool = False,
                        gear_time: bool = False) -> tuple[ObservationEntry, ...]:
    """The entries of an observation: ``OBSERVATIONS[features]``, the context's, the reach's, the gear time's.

    Each of the last three where its flag is set; the gear time needs the tractive features.
    """
    if features not in OBSERVATIONS:
        raise ValueError(f"observation features {features!r}: allowed one of {sorted(OBSERVATIONS)}")
    if gear_time and features != "tractive":
        raise ValueError("the gear time needs the tractive features (its accelerations are theirs)")
    return (OBSERVATIONS[features] + (CONTEXT_OBSERVATION if context else ())
            + (LOCKUP_REACH_OBSERVATION if lockup_reach else ()) + (GEAR_TIME_OBSERVATION if gear_time else ()))


def config_observation_entries(config: EnvConfig) -> tuple[ObservationEntry, ...]:
    """The entries of ``config``'s observation: ``observation_entries`` of its features, context, reach, gear time."""
    return observation_entries(config.observation_features, config.observation_context,
                               config.observation_lockup_reach, config.observation_gear_time)


N_OBS = len(OBSERVATION)
OBS_LOW = np.array([o.low for o in OBSERVATION], dtype=np.float32)
OBS_HIGH = np.array([o.high for o in OBSERVATION], dtype=np.float32)
_LOW64 = OBS_LOW.astype(np.float64)
_HIGH64 = OBS_HIGH.astype(np.float64)
_OFFSET = np.array([o.offset for o in OBSERVATION])
_NAMES = [o.name for o in OBSERVATION]
_I_SPEED, _I_TARGET, _I_RATIO = (_NAMES.index(n) for n in ("speed", "target_speed", "speed_to_target"))


def observation_space(features: str = "basic", context: bool = False, lockup_reach: bool = False,
                      gear_time: bool = False) -> spaces.Box:
    """``Box(low, high, (n,), float32)`` of ``observation_entries(features, context, lockup_reach, gear_time)``.

    18 entries basic, 26 tractive, 6 more with the context, 1 more with the lock-up reach, 1 with the gear time.
    """
    table = observation_entries(features, context, lockup_reach, gear_time)
    return spaces.Box(np.array([o.low for o in table], dtype=np.float32),
                      np.array([o.high for o in table], dtype=np.float32), dtype=np.float32)


def config_observation_space(config: EnvConfig) -> spaces.Box:
    """``observation_space`` of ``config``'s features, context, lock-up reach and gear time (the env's single space)."""
    return observation_space(config.observation_features, config.observation_context,
                             config.observation_lockup_reach, config.observation_gear_time)


def speed_reference(driveline: Driveline, speed_scale: str = "fixed") -> float:
    """The speeds' scale ``v_ref`` (m/s) of an observation (``EnvConfig.observation_speed_scale``).

    ``"fixed"``: ``V_REF_M_S`` for every vehicle. ``"vehicle"``: the vehicle's speed at its rated engine
    speed in top gear, locked (``rated_gear_speeds``' last), so that a 120 t hauler whose top gear ends at
    17 km/h sees its speeds, targets and gear speeds on the scale a truck of 100 km/h sees its own.
    """
    if speed_scale not in SPEED_SCALES:
        raise ValueError(f"observation speed scale {speed_scale!r}: allowed one of {list(SPEED_SCALES)}")
    return V_REF_M_S if speed_scale == "fixed" else float(rated_gear_speeds(driveline)[-1])


def _scale(entry: ObservationEntry, refs: dict[str, float]) -> float:
    return refs[entry.scale] if isinstance(entry.scale, str) else float(entry.scale)


def observation_scales(omega_rated: float, time_budget_s: float, v_ref_m_s: float = V_REF_M_S) -> np.ndarray:
    """The divisor of every entry of ``OBSERVATION``, with the env's references filled in."""
    refs = {"omega_rated": omega_rated, "time_budget": time_budget_s, "v_ref": v_ref_m_s}
    return np.array([_scale(o, refs) for o in OBSERVATION])


@njit(cache=True, error_model="numpy")
def _np_max(a, b):
    # np.maximum's (and np.clip's) choice, equal values and signed zeros included: a if a > b, NaN propagated
    return a if (a > b or a != a) else b


@njit(cache=True, error_model="numpy")
def _np_min(a, b):
    return a if (a < b or a != a) else b


@njit(cache=True, error_model="numpy")
def _observe(S, I, X, P, C, start, stop, out):
    """Rows ``start:stop`` of the observation into ``out`` (float32, one row per vehicle, from row 0).

    ``C``: ``observation_constants`` (scales, offsets, bounds and the preset's mass, one array: at N = 1
    numba's dispatch of each argument costs more than the loop).

    The table's entries in order, each ``(q - offset) / scale``, the speed-to-target entry from the
    normalised speed and target, then clipped to ``[low, high]``: numpy's operations one by one (this
    replaced the numpy expressions of 0.12.0, bit for bit; ``tests/sim/test_golden.py``).
    """
    scales, offset, low, high = C[_C_SCALE], C[_C_OFFSET], C[_C_LOW], C[_C_HIGH]
    body_mass = C[_C_MASS, 0]
    q = np.empty(N_OBS)
    for k in range(start, stop):
        w_e = S[k, L.S_WE]
        shifting = I[k, L.I_GB] > 0
        q[0] = S[k, L.S_WV] * P[L.P_R]
        q[1] = w_e
        q[2] = S[k, L.S_WT]
        q[3] = S[k, L.S_WT] / _np_max(w_e, 1.0)
        q[4] = I[k, L.I_GA]
        q[5] = I[k, L.I_GB] if shifting else I[k, L.I_GA]
        q[6] = 1.0 if shifting else 0.0
        q[7] = I[k, L.I_LU_CMD]
        q[8] = S[k, L.S_LUF]
        q[9] = 1.0 if (I[k, L.I_STUCK + L.L_LU] == 1 and S[k, L.S_LUF] > 0.0) else 0.0
        q[10] = math.tan(X[k, L.X_ALPHA])
        q[11] = X[k, L.X_VTARGET]
        q[12] = S[k, L.S_T]
        q[13] = S[k, L.S_ACC]
        q[14] = X[k, L.X_FROLL]
        q[15] = X[k, L.X_PHI]
        q[16] = X[k, L.X_MASS] / body_mass
        q[17] = 0.0
        for j in range(N_OBS):
            q[j] = (q[j] - offset[j]) / scales[j]
        q[_I_RATIO] = q[_I_SPEED] / _np_max(q[_I_TARGET], SPEED_TO_TARGET_FLOOR)
        for j in range(N_OBS):
            out[k - start, j] = np.float32(_np_min(_np_max(q[j], low[j]), high[j]))


_C_SCALE, _C_OFFSET, _C_LOW, _C_HIGH, _C_MASS = range(5)  # the rows of observation_constants


def observation_constants(scales: np.ndarray, body_mass_kg: float) -> np.ndarray:
    """``(5, 18)``: each entry's scale, offset, lower and upper bound, and (every column) the preset's mass (kg)."""
    return np.vstack([np.asarray(scales, dtype=float), _OFFSET, _LOW64, _HIGH64, np.full(N_OBS, float(body_mass_kg))])


def build_observation(sim: Simulator, scales: np.ndarray, constants: np.ndarray | None = None) -> np.ndarray:
    """The (N, 18) float32 observation of every vehicle of ``sim`` (table: ``OBSERVATION``).

    ``constants``: ``observation_constants(scales, ...)``, where the caller keeps them.
    """
    C = observation_constants(scales, sim.driveline.body.mass) if constants is None else constants
    out = np.empty((sim.n, N_OBS), dtype=np.float32)
    _observe(sim.S, sim.I, sim.X, sim.P, C, 0, sim.n, out)
    return out


_TR_SCALE = np.array([float(o.scale) for o in TRACTIVE_OBSERVATION])
_TR_LOW = np.array([o.low for o in TRACTIVE_OBSERVATION])
_TR_HIGH = np.array([o.high for o in TRACTIVE_OBSERVATION])
#: the column of the target gear's steady locked acceleration among the tractive features
_TR_ACCEL_LOCKED = [o.name for o in TRACTIVE_OBSERVATION].index("accel_locked")
_CX_LOW = np.array([o.low for o in CONTEXT_OBSERVATION])
_CX_HIGH = np.array([o.high for o in CONTEXT_OBSERVATION])
_LR_LOW, _LR_HIGH = LOCKUP_REACH_OBSERVATION[0].low, LOCKUP_REACH_OBSERVATION[0].high
_GT = GEAR_TIME_OBSERVATION[0]
#: the columns of the target gear's steady accelerations, converter and locked, among the tractive features
_TR_ACCEL_CONVERTER = [o.name for o in TRACTIVE_OBSERVATION].index("accel_converter")


class ObservationBuilder:
    """The observation of every vehicle of a simulator, for one ``observation_features`` setting.

    ``"basic"``: the 18 entries of ``OBSERVATION`` (``build_observation``); ``"tractive"``: those and the
    8 of ``TRACTIVE_OBSERVATION``, which need each vehicle's time-to-go table: ``reset_rows`` builds it
    when a vehicle's episode starts; ``context``: then the 6 of ``CONTEXT_OBSERVATION``;
    ``lockup_reach``: then the entry of ``LOCKUP_REACH_OBSERVATION``; ``gear_time``: then the entry of
    ``GEAR_TIME_OBSERVATION`` (with the tractive features). The env and a trained policy build theirs with
    one of these.
    """

    def __init__(self, driveline: Driveline, time_budget_s: float, features: str, n: int,
                 curves: list[TractiveCurve] | None = None, context: bool = False,
                 lockup_reach: bool = False, lockup_reach_engagement: bool = False,
                 speed_scale: str = "fixed", gear_time: bool = False) -> None:
        if lockup_reach_engagement and not (lockup_reach and features == "tractive"):
            raise ValueError("lockup_reach_engagement needs the lock-up reach and the tractive features")
        self.features = features
        self.reach_engagement = lockup_reach_engagement
        self.table = observation_entries(features, context, lockup_reach, gear_time)
        self.size = len(self.table)
        self.context = VehicleContext(driveline) if context else None
        self.reach = LockupReach(driveline) if lockup_reach else None
        self.gear_time = GearTime(driveline) if gear_time else None
        v_ref = speed_reference(driveline, speed_scale)
        self.scales = observation_scales(driveline.engine.omega_rated, time_budget_s, v_ref)
        self._context_scales = np.array([_scale(o, {"v_ref": v_ref}) for o in CONTEXT_OBSERVATION])
        self.constants = observation_constants(self.scales, driveline.body.mass)
        self.tractive = None
        if features == "tractive":
            self.tractive = TractiveFeatures(driveline, curves if curves is not None else
                                             tractive_curves(driveline, n=TRACTIVE_CURVE_POINTS), n)

    @classmethod
    def for_config(cls, driveline: Driveline, config: EnvConfig, n: int,
                   curves: list[TractiveCurve] | None = None) -> ObservationBuilder:
        """The builder of ``config``'s observation (its features, context, reach, speed scale and gear time)."""
        return cls(driveline, config.time_budget_s, config.observation_features, n, curves=curves,
                   context=config.observation_context, lockup_reach=config.observation_lockup_reach,
                   lockup_reach_engagement=config.lockup_reach_engagement,
                   speed_scale=config.observation_speed_scale, gear_time=config.observation_gear_time)

    def reset_rows(self, sim: Simulator, idx: np.ndarray) -> None:
        """Vehicles ``idx`` start an episode (their conditions ``sim.X[idx]`` are set)."""
        if self.tractive is not None:
            self.tractive.reset_rows(sim.X, np.asarray(idx))

    def build(self, sim: Simulator) -> np.ndarray:
        """``(sim.n, size)`` float32."""
        return self._rows(sim, 0, sim.n)

    def one(self, sim: Simulator) -> np.ndarray:
        """Vehicle 0's row (``build(sim)[0]``, without the other rows)."""
        return self._rows(sim, 0, 1)[0]

    def _rows(self, sim: Simulator, start: int, stop: int) -> np.ndarray:
        out = np.empty((stop - start, self.size), dtype=np.float32)
        _observe(sim.S, sim.I, sim.X, sim.P, self.constants, start, stop, out)
        tractive = None  # the tractive features unscaled (m/s^2, s), for the reach's engagement
        if self.tractive is not None:
            tractive = self.tractive.values(sim.S, sim.I, sim.X, sim.P, start, stop)
            out[:, N_OBS:N_OBS + len(TRACTIVE_OBSERVATION)] = np.clip(tractive / _TR_SCALE, _TR_LOW, _TR_HIGH)
        if self.context is not None:
            at = N_OBS + (len(TRACTIVE_OBSERVATION) if self.tractive is not None else 0)
            q = self.context.values(sim.I, sim.X, start, stop)
            out[:, at:at + len(CONTEXT_OBSERVATION)] = np.clip(q / self._context_scales, _CX_LOW, _CX_HIGH)
        if self.reach is not None:
            # with the engagement: the target gear's steady locked acceleration (the tractive feature, m/s^2)
            # over the simulator's own lock-up engagement time
            accel, engage_s = (tractive[:, _TR_ACCEL_LOCKED], float(sim.P[L.P_LU_TON])) \
                if self.reach_engagement and tractive is not None else (None, 0.0)
            at = self.size - 1 - (self.gear_time is not None)
            out[:, at] = np.clip(self.reach.values(sim.S, sim.I, sim.X, start, stop, accel, engage_s),
                                 _LR_LOW, _LR_HIGH)
        if self.gear_time is not None and tractive is not None:
            t = self.gear_time.values(sim.S, sim.I, tractive[:, _TR_ACCEL_CONVERTER], tractive[:, _TR_ACCEL_LOCKED],
                                      start, stop)
            out[:, -1] = np.clip(t / GEAR_TIME_REF_S, _GT.low, _GT.high)
        return out


# numba caches these keyed on this file alone; the layout's indices are compiled into them as constants
compile_cache.guard("observation", (_observe, _np_max, _np_min), (sys.modules[__name__], L))
