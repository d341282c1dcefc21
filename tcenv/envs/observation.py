"""The observation: one table of entries (name, unit, scale, bounds) and its two builders.

Each entry is a physical quantity ``q`` in its unit, normalised as ``(q - offset) / scale`` and
clipped to ``[low, high]``. A scale is a number or the name of a reference of the env
(``omega_rated``, ``time_budget``). The batched builder (``build_observation``, every vehicle of a
simulator) and the single env's (``observation_one``, vehicle 0 read as Python floats, where slicing
numpy columns would cost more than the arithmetic) read the same table and normalise with the same
array operations, so their values are equal bit for bit (tested); the env docstring's table is
tested against it too.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from gymnasium import spaces

from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator

V_REF_M_S = 30.0  # speed scale of the observation
A_REF_M_S2 = 5.0  # acceleration scale
F_REF = 0.5  # rolling-resistance coefficient scale
PHI_REF = 1.5  # adhesion coefficient scale
MASS_REF = 5.0  # mass scale, in multiples of the preset's mass
SPEED_TO_TARGET_FLOOR = 1e-3  # normalised target speed below which speed/target is taken against this


class ObservationEntry(NamedTuple):
    """One observation entry: ``(quantity - offset) / scale``, clipped to ``[low, high]``."""

    name: str
    description: str  # the quantity, as the env docstring's table names it
    normalisation: str  # the normalisation with the quantity's unit, as the table writes it
    scale: float | str  # a number, or the name of an env reference (``omega_rated``, ``time_budget``)
    low: float
    high: float
    offset: float = 0.0


_E = ObservationEntry
#: the observation, in order; quantities in SI (speeds m/s and rad/s, acceleration m/s^2, mass kg, time s)
OBSERVATION: tuple[ObservationEntry, ...] = (
    _E("speed", "vehicle speed", "v / 30 m/s", V_REF_M_S, 0.0, 2.0),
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
    _E("target_speed", "target speed", "v_target / 30 m/s", V_REF_M_S, 0.0, 2.0),
    _E("time", "time", "t / time budget", "time_budget", 0.0, 1.0),
    _E("acceleration", "vehicle acceleration", "a / 5 m/s^2", A_REF_M_S2, -2.0, 2.0),
    _E("rolling_coefficient", "rolling-resistance coefficient", "f / 0.5", F_REF, 0.0, 1.0),
    _E("adhesion", "adhesion coefficient", "phi / 1.5", PHI_REF, 0.0, 1.0),
    _E("mass", "vehicle mass", "m / preset mass / 5", MASS_REF, 0.0, 1.0),
    # the target speed itself is an entry too, but how close the vehicle is to it decides the last lock-up
    _E("speed_to_target", "speed relative to the target", "v / v_target", 1.0, 0.0, 1.5),
)
N_OBS = len(OBSERVATION)
OBS_LOW = np.array([o.low for o in OBSERVATION], dtype=np.float32)
OBS_HIGH = np.array([o.high for o in OBSERVATION], dtype=np.float32)
_LOW64 = OBS_LOW.astype(np.float64)
_HIGH64 = OBS_HIGH.astype(np.float64)
_OFFSET = np.array([o.offset for o in OBSERVATION])
_NAMES = [o.name for o in OBSERVATION]
_I_SPEED, _I_TARGET, _I_RATIO = (_NAMES.index(n) for n in ("speed", "target_speed", "speed_to_target"))


def observation_space() -> spaces.Box:
    """``Box(OBS_LOW, OBS_HIGH, (18,), float32)``."""
    return spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)


def observation_scales(omega_rated: float, time_budget_s: float) -> np.ndarray:
    """The divisor of every entry, with the env's references filled in."""
    refs = {"omega_rated": omega_rated, "time_budget": time_budget_s}
    return np.array([refs[o.scale] if isinstance(o.scale, str) else o.scale for o in OBSERVATION])


def build_observation(sim: Simulator, scales: np.ndarray) -> np.ndarray:
    """The (N, 18) float32 observation of every vehicle of ``sim`` (table: ``OBSERVATION``)."""
    S, I, X, P = sim.S, sim.I, sim.X, sim.P
    w_e = S[:, L.S_WE]
    shifting = I[:, L.I_GB] > 0
    q = np.empty((sim.n, N_OBS), dtype=np.float64)
    q[:, 0] = S[:, L.S_WV] * P[L.P_R]
    q[:, 1] = w_e
    q[:, 2] = S[:, L.S_WT]
    q[:, 3] = S[:, L.S_WT] / np.maximum(w_e, 1.0)
    q[:, 4] = I[:, L.I_GA]
    q[:, 5] = np.where(shifting, I[:, L.I_GB], I[:, L.I_GA])
    q[:, 6] = shifting
    q[:, 7] = I[:, L.I_LU_CMD]
    q[:, 8] = S[:, L.S_LUF]
    q[:, 9] = (I[:, L.I_STUCK + L.L_LU] == 1) & (S[:, L.S_LUF] > 0.0)
    q[:, 10] = np.tan(X[:, L.X_ALPHA])
    q[:, 11] = X[:, L.X_VTARGET]
    q[:, 12] = S[:, L.S_T]
    q[:, 13] = S[:, L.S_ACC]
    q[:, 14] = X[:, L.X_FROLL]
    q[:, 15] = X[:, L.X_PHI]
    q[:, 16] = X[:, L.X_MASS] / sim.driveline.body.mass
    obs = (q - _OFFSET) / scales
    obs[:, _I_RATIO] = obs[:, _I_SPEED] / np.maximum(obs[:, _I_TARGET], SPEED_TO_TARGET_FLOOR)
    return np.clip(obs, OBS_LOW, OBS_HIGH).astype(np.float32)


def observation_one(sim: Simulator, scales: np.ndarray, row: list[float] | None = None) -> np.ndarray:
    """The observation of vehicle 0 (equal to ``build_observation(sim, ...)[0]``); ``row``: ``S[0]`` as a list."""
    s = sim.S[0].tolist() if row is None else row
    i = sim.I[0].tolist()
    x = sim.X[0].tolist()
    w_e = s[L.S_WE]
    shifting = i[L.I_GB] > 0
    q = (
        s[L.S_WV] * sim.P[L.P_R], w_e, s[L.S_WT], s[L.S_WT] / max(w_e, 1.0), float(i[L.I_GA]),
        float(i[L.I_GB] if shifting else i[L.I_GA]), float(shifting), float(i[L.I_LU_CMD]), s[L.S_LUF],
        float(i[L.I_STUCK + L.L_LU] == 1 and s[L.S_LUF] > 0.0), math.tan(x[L.X_ALPHA]), x[L.X_VTARGET], s[L.S_T],
        s[L.S_ACC], x[L.X_FROLL], x[L.X_PHI], x[L.X_MASS] / sim.driveline.body.mass, 0.0,
    )
    obs = (np.array(q) - _OFFSET) / scales
    obs[_I_RATIO] = obs[_I_SPEED] / max(obs[_I_TARGET], SPEED_TO_TARGET_FLOOR)
    return np.minimum(np.maximum(obs, _LOW64), _HIGH64).astype(np.float32)
