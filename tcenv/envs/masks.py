"""Action masks of the discrete action: which commands the simulator would carry out (MaskablePPO's ``action_masks()``).

One home for the env (``AccelerationEnv.action_masks``, the vector env's) and for a policy that drives the
simulator outside an env (``agents.rl.ppo.PPOPolicy`` with a MaskablePPO model): a masked policy must
choose among the same actions in both, or its greedy action differs between training and evaluation.
"""

from __future__ import annotations

import numpy as np

from tcenv.envs.actions import lockup_choices
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator


def action_masks(sim: Simulator, throttle_levels: int, gear_action: str, lockup_action: str = "absolute",
                 action_shape: str = "factored", engage_offsets: int = 1, upshift_offsets: int = 1) -> np.ndarray:
    """(N, G + C + K) booleans, a row per vehicle of ``sim``; (N, G * C * K) with ``action_shape="joint"``.

    G = 6 gears, or 3 relative gear actions (2 + ``upshift_offsets``: down, hold, then up from each offset of
    ``EnvConfig.upshift_offsets_s``, each valid where up is); C = 2 lock-up commands (1 + ``engage_offsets``:
    released, then engaged from each offset of ``EnvConfig.lockup_engage_offsets_s``), or 3 relative lock-up
    actions. A joint index is valid where each of its components is (``tcenv.envs.actions.joint_to_factored``'s
    order).

    Invalid: a gear that would over-speed the engine (downshifts) or, with the simulator's protections on,
    put the gearbox input below the minimum speed (upshifts; under the "governor" rules not while the lock-up
    is open and the gearbox input at or above the rated speed), as the simulator would refuse them; holding
    is always valid. Relative: down at 1st gear and up at 6th are invalid too (they hold), and the step is
    taken from the gear the simulator heads for (the latest command not refused). The lock-up and
    throttle components are always valid (a lock-up the protections withhold is overridden, not refused:
    the clutch closes as soon as the turbine is fast enough).
    """
    ratios = sim.driveline.gearbox.overall_ratios
    w_max = sim.P[L.P_W_MAX]
    w_min = sim.P[L.P_W_MIN] if sim.protections else 0.0
    n = sim.n
    w_in = ratios[None, :] * sim.S[:, L.S_WW][:, None]  # gearbox input speed in each gear, rad/s
    rows = np.arange(n)
    current = sim.I[:, L.I_GA]
    gears = np.arange(1, N_GEARS + 1)[None, :]
    over = (gears < current[:, None]) & (w_in > w_max)
    under = (gears > current[:, None]) & (w_in < w_min)
    if sim.protections == "governor":  # the refusal lifted where the kernel's start_shift lifts it
        on_governor = (sim.S[:, L.S_LUF] <= 0.0) & (sim.S[:, L.S_WT] >= sim.P[L.P_E_WR])
        under &= ~on_governor[:, None]
    gear_ok = ~(over | under)
    gear_ok[rows, current - 1] = True  # holding the current gear is always allowed
    if gear_action == "relative":
        target = sim.I[:, L.I_PENDING]
        down_ok = (target > 1) & gear_ok[rows, np.maximum(target - 2, 0)]
        up_ok = (target < N_GEARS) & gear_ok[rows, np.minimum(target, N_GEARS - 1)]
        gear_ok = np.column_stack([down_ok, np.ones(n, dtype=bool), *([up_ok] * upshift_offsets)])
    if action_shape == "joint":  # the lock-up and throttle components are always valid: a gear's block of C * K
        return np.repeat(gear_ok, lockup_choices(lockup_action, engage_offsets) * throttle_levels, axis=1)
    lockup_and_throttle = np.ones((n, lockup_choices(lockup_action, engage_offsets) + throttle_levels), dtype=bool)
    return np.concatenate([gear_ok, lockup_and_throttle], axis=1)
