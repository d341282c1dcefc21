"""Run helper: drive N vehicles with a policy until each reaches its target, stalls or runs out of time."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.sim import layout as L
from tcenv.sim.params import Protections
from tcenv.sim.simulator import Readout, Simulator
from tcenv.units import M_S_TO_KMH

MILESTONES_KMH = (20.0, 40.0, 60.0)
TRACE_FIELDS = (
    "time", "speed", "engine_speed", "turbine_speed", "gear", "target_gear", "shifting", "lockup_command",
    "lockup_fraction", "lockup_stuck", "throttle", "engine_torque", "impeller_torque", "turbine_torque",
    "tractive_force", "acceleration", "distance", "fuel", "fuel_rate",
)


class SimPolicy(Protocol):
    """What ``accelerate`` drives a simulator with.

    ``act(readout) -> (N, 3)`` commands ``[gear 1..6, lock-up 0/1, throttle 0..1]``; ``reset(sim)``
    (optional) is called once before.
    """

    def act(self, readout: Readout) -> np.ndarray: ...


@dataclasses.dataclass
class RunResult:
    """Outcome of ``accelerate`` for N vehicles.

    Attributes:
        scenarios: the N scenarios.
        trace: per control period (rows 0..T, row 0 at reset) and vehicle, the ``TRACE_FIELDS``.
        commands: the commands applied in each period, shape (T, N, 3).
        target_time: seconds to the target speed (NaN where not reached), located within a sub-step.
        end_reason: ``"target"``, ``"stall"`` or ``"time_limit"`` per vehicle.
        milestone_times: {km/h: times (s)} for 20/40/60 km/h, NaN where not reached.
        energy: the energy audit (``Simulator.energy_audit``) at the end.
        shifts, fuel_kg, rejected, queued: per vehicle.
        end_index: per vehicle, the trace row at which its run ended (its state is frozen after it
            while others run; rows after it are not its run's).
    """

    scenarios: list[Scenario]
    trace: dict[str, np.ndarray]
    commands: np.ndarray
    target_time: np.ndarray
    end_reason: list[str]
    milestone_times: dict[float, np.ndarray]
    energy: dict[str, np.ndarray]
    shifts: np.ndarray
    fuel_kg: np.ndarray
    rejected: np.ndarray
    queued: np.ndarray
    end_index: np.ndarray

    @property
    def reached(self) -> np.ndarray:
        return np.isfinite(self.target_time)

    def summary(self, k: int = 0) -> dict[str, Any]:
        """JSON-ready numbers of vehicle ``k``."""
        def f(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return {
            "scenario": self.scenarios[k].to_mapping(),
            "end_reason": self.end_reason[k],
            "time_to_target_s": f(self.target_time[k]),
            **{f"time_0_{int(v)}_kmh_s": f(t[k]) for v, t in self.milestone_times.items()},
            "shifts": int(self.shifts[k]),
            "fuel_kg": float(self.fuel_kg[k]),
            "rejected_gear_commands": int(self.rejected[k]),
            "queued_gear_commands": int(self.queued[k]),
            "energy_j": {name: float(v[k]) for name, v in self.energy.items()},
        }


def _crossing_times(t: np.ndarray, v: np.ndarray, level: float) -> float:
    above = np.nonzero(v >= level)[0]
    if above.size == 0:
        return float("nan")
    j = int(above[0])
    if j == 0:
        return float(t[0])
    return float(t[j - 1] + (t[j] - t[j - 1]) * (level - v[j - 1]) / (v[j] - v[j - 1]))


def accelerate(
    policy: SimPolicy | Callable[[Readout], np.ndarray],
    scenarios: Scenario | Sequence[Scenario],
    preset: str | DrivelineConfig = "paper-14t",
    control_period_s: float = 0.1,
    substep_s: float = 0.005,
    lockup_at_start: bool = False,
    sim: Simulator | None = None,
    protections: Protections = False,
    integrator: str = "fixed",
) -> RunResult:
    """Run ``policy`` on every scenario (one vehicle each, batched) to its target, a stall or its time limit.

    ``policy`` is an object with ``act(readout)`` (and optionally ``reset(sim)``) or a plain callable.
    ``protections``, ``integrator``: the simulator's TCU protections and integrator (ignored when ``sim``
    is given: it has its own).
    """
    scen = [scenarios] if isinstance(scenarios, Scenario) else list(scenarios)
    n = len(scen)
    if sim is None:
        sim = Simulator(preset, n=n, substep_s=substep_s, protections=protections, integrator=integrator)
    elif sim.n != n:
        raise ValueError(f"sim has {sim.n} vehicles for {n} scenarios")
    sim.reset(scen, lockup=lockup_at_start)
    act = policy.act if hasattr(policy, "act") else policy
    if hasattr(policy, "reset"):
        policy.reset(sim)
    limit = np.array([s.time_limit_s for s in scen])
    rows: list[Readout] = [sim.readout()]
    cmds: list[np.ndarray] = []
    # a vehicle's outcome is read when it finishes, not when the batch does, and it is frozen from then on:
    # what it does or reports must not depend on which scenarios share its batch
    done_at = np.full(n, -1)
    state_at_end = sim.S.copy()  # each vehicle's float state when it finished, for its energy audit
    while True:
        ro = rows[-1]
        active = ~(ro.stalled | np.isfinite(ro.target_time) | (ro.time >= limit - 1e-9))
        newly = ~active & (done_at < 0)
        if np.any(newly):
            done_at[newly] = len(rows) - 1
            state_at_end[newly] = sim.S[newly]
            # its run is over: the kernel skips it from now on (nothing after its end row is read; a batch
            # of short and long runs costs no more than the runs alone)
            sim.I[newly, L.I_FROZEN] = 1
        if not np.any(active):
            break
        u = np.asarray(act(ro), dtype=float).reshape(n, 3)
        sim.advance(u, control_period_s)
        cmds.append(u.copy())
        rows.append(sim.readout())
    trace = {name: np.stack([getattr(r, name) for r in rows]) for name in TRACE_FIELDS}

    def at_end(name: str) -> np.ndarray:
        return np.array([getattr(rows[j], name)[k] for k, j in enumerate(done_at)])

    target_time, stalled = at_end("target_time"), at_end("stalled")
    reasons = ["target" if np.isfinite(target_time[k]) else "stall" if stalled[k] else "time_limit"
               for k in range(n)]
    t, v = trace["time"], trace["speed"] * M_S_TO_KMH
    milestones = {m: np.array([_crossing_times(t[:, k], v[:, k], m) for k in range(n)]) for m in MILESTONES_KMH}
    return RunResult(scen, trace, np.array(cmds).reshape(-1, n, 3), target_time, reasons, milestones,
                     sim.energy_audit(state_at_end),
                     at_end("shifts"), at_end("fuel"), at_end("rejected"), at_end("queued"), done_at.copy())


def replay(sim: Simulator, scenarios: Sequence[Scenario], commands: np.ndarray, control_period_s: float = 0.1,
           time_limits_s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Open-loop runs: vehicle ``k`` of ``sim`` gets ``commands[t, k]`` in period ``t`` (the last row held after).

    The loop of ``accelerate`` without readouts or traces: a vehicle is frozen when it reaches its target,
    stalls or reaches its time limit (its scenario's, or ``time_limits_s``), so commands replayed from a
    run of ``accelerate`` give that run's times to the bit. ``commands``: (T, N, 3) valid commands.
    Returns the target times (s, NaN where not reached) and each vehicle's speed at its end (m/s).
    """
    n = len(scenarios)
    if commands.ndim != 3 or commands.shape[1:] != (n, L.NU) or commands.shape[0] < 1:
        raise ValueError(f"commands must have shape (T >= 1, {n}, 3), got {commands.shape}")
    sim.reset(list(scenarios))
    limit = np.array([s.time_limit_s for s in scenarios]) if time_limits_s is None else np.asarray(time_limits_s)
    S, I = sim.S, sim.I
    period = 0
    while True:
        done = (I[:, L.I_STALLED] == 1) | np.isfinite(S[:, L.S_T_TARGET]) | (S[:, L.S_T] >= limit - 1e-9)
        I[done, L.I_FROZEN] = 1
        if done.all():
            break
        u = commands[min(period, commands.shape[0] - 1)]
        sim.advance_valid(np.ascontiguousarray(u, dtype=float), control_period_s)
        period += 1
    return S[:, L.S_T_TARGET].copy(), S[:, L.S_WV] * sim.P[L.P_R]
