"""Reference integrator: the simulator's dynamics under scipy's ``solve_ivp`` with exact events.

It replays a command history (one row per control period, e.g. ``RunResult.commands`` of a
fixed-step run) on one vehicle. The dynamics are the kernel's own (``kernel.solve_row``: the same
formulas and the same link rules); what differs is the integration: an adaptive high-order method
(DOP853 by default, ``rtol = 1e-9``) that stops exactly at every event — a slip reaching zero, a
stuck link reaching its capacity, a capacity ramp reaching its end, a stall — instead of the fixed
sub-step with crossings located by linear interpolation. Agreement between the two on the time to
a target speed measures the fixed-step error (tests/sim/test_energy_and_reference.py).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.sim import kernel as K
from tcenv.sim import layout as L
from tcenv.sim.params import Protections
from tcenv.sim.simulator import Simulator
from tcenv.sim.substep import EPS_SLIP

EV_SLIP, EV_OVERLOAD, EV_RAMP, EV_STALL, EV_PROTECT = 0, 1, 2, 3, 4


@dataclasses.dataclass
class ReferenceResult:
    """Outcome of ``reference_run``.

    Time to the target speed (s, NaN if not reached), whether the engine stalled, the event log
    ``[(t, kind, detail)]`` and the final state ``(w_e, w_t, w_w, w_v)``.
    """

    target_time: float
    stalled: bool
    events: list[tuple[float, str, int]]
    final_speeds: tuple[float, float, float, float]
    n_rhs: int


def reference_run(
    preset: str | DrivelineConfig,
    scenario: Scenario,
    commands: np.ndarray,
    control_period_s: float = 0.1,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    method: str = "DOP853",
    lockup_at_start: bool = False,
    protections: Protections = False,
) -> ReferenceResult:
    """Integrate ``scenario`` under ``commands`` (T x 3: gear, lock-up, throttle) with scipy.

    ``protections``: the TCU's, as the simulator has them (``Simulator(protections=True)``, or
    ``"governor"``): an upshift that would put the gearbox input below the minimum speed is refused (under
    "governor" not while the lock-up is open and the gearbox input at or above the rated speed), and the
    lock-up clutch is released while the turbine turns slower than that speed (here exactly when it crosses
    it; the simulator at the start of the sub-step after).
    """
    sim = Simulator(preset, n=1, protections=protections)
    protect = bool(protections)
    w_min = float(sim.P[L.P_W_MIN])
    sim.reset(scenario, lockup=lockup_at_start)
    P, T, X = sim.P, sim.T, sim.X[0].copy()
    Irow = sim.I[0].copy()
    s = sim.S[0]
    y = np.array([s[L.S_WE], s[L.S_WT], s[L.S_WW], s[L.S_WV], s[L.S_LUF], s[L.S_AF], s[L.S_BF]])
    r = P[L.P_R]
    v_target = X[L.X_VTARGET]
    out = np.zeros(14)
    t = 0.0
    events_log: list[tuple[float, str, int]] = []
    target_time = float("nan")
    n_rhs = 0
    Srow = sim.S[0]

    def lockup_command(w_t: float) -> int:
        """The lock-up command the clutch gets (the TCU's protection applied)."""
        cmd = int(Irow[L.I_LU_CMD])
        return 0 if cmd == 1 and protect and w_t < w_min else cmd

    def rates(luf: float, af: float, bf: float, lu_cmd: int) -> tuple[float, float, float]:
        g_b = Irow[L.I_GB]
        if lu_cmd == 1:
            dl = 1.0 / P[L.P_LU_TON] if luf < 1.0 else 0.0
        else:
            dl = -1.0 / P[L.P_LU_TOFF] if luf > 0.0 else 0.0
        if g_b > 0:
            da = -1.0 / P[L.P_SH_T] if af > 0.0 else 0.0
            db = 1.0 / P[L.P_SH_T] if bf < 1.0 else 0.0
        else:
            da = 1.0 / P[L.P_SH_T] if af < 1.0 else 0.0
            db = 0.0
        return dl, da, db

    for k in range(commands.shape[0]):
        u = commands[k]
        t_end = (k + 1) * control_period_s
        target = int(u[0])
        Irow[L.I_PENDING] = target
        Irow[L.I_LU_CMD] = int(u[1])
        thr = float(u[2])
        guard = 0
        forced: int | None = None  # the lock-up command just after a protection event (the turbine at w_min)
        # a link released at its capacity this instant: its slip is still zero, but it must not stick again
        # (the kernel releases it again at its next sub-step, when its demand is past the capacity)
        just_released: set[int] = set()
        while t < t_end - 1e-12 and guard < 10000:
            guard += 1
            # what start_shift reads: the wheel speed, and for the "governor" rules the turbine speed and lock-up
            Srow[L.S_WW], Srow[L.S_BF], Srow[L.S_WT], Srow[L.S_LUF] = y[2], y[6], y[1], y[4]
            K.start_shift_row(Srow, Irow, P)
            y[6] = Srow[L.S_BF]
            g_a, g_b = int(Irow[L.I_GA]), int(Irow[L.I_GB])
            luf, af, bf = y[4], y[5], y[6]
            if luf <= 0.0:
                Irow[L.I_STUCK + L.L_LU] = 0
            if g_b > 0 and af <= 0.0 and Irow[L.I_STUCK + L.L_A] == 1:
                Irow[L.I_STUCK + L.L_A] = 0
                Irow[L.I_A_RELEASED] = 1
            sl = K.slips_row(y[0], y[1], y[2], y[3], g_a, g_b, P)
            for link in range(5):
                if Irow[L.I_STUCK + link] == 0:
                    if sl[link] > EPS_SLIP:
                        Irow[L.I_DIR + link] = 1
                    elif sl[link] < -EPS_SLIP:
                        Irow[L.I_DIR + link] = -1
            for link in range(5):
                if link in just_released:
                    continue
                if Irow[L.I_STUCK + link] == 0 and abs(sl[link]) <= 1e-7 and K.may_stick_row(link, luf, af, Irow):
                    if link == L.L_B and Irow[L.I_STUCK + L.L_A] == 1:
                        continue
                    if link == L.L_HO and y[3] > 1e-7:
                        continue
                    Irow[L.I_STUCK + link] = 1
            K.settle_row(y[0], y[1], y[2], y[3], luf, af, bf, thr, Irow, X, P, T)
            if g_b > 0 and Irow[L.I_STUCK + L.L_B] == 1 and af <= 0.0:
                Irow[L.I_GA] = g_b
                Irow[L.I_GB] = 0
                Irow[L.I_STUCK + L.L_A] = 1
                Irow[L.I_DIR + L.L_A] = Irow[L.I_DIR + L.L_B]
                Irow[L.I_STUCK + L.L_B] = 0
                Irow[L.I_SHIFTS] += 1
                Irow[L.I_A_RELEASED] = 0
                y[5], y[6] = bf, 0.0
                events_log.append((t, "shift_done", g_b))
                continue
            mode = Irow.copy()
            lu_eff = lockup_command(y[1]) if forced is None else forced
            forced = None
            just_released = set()

            def rhs(_t: float, yy: np.ndarray, mode: np.ndarray = mode, thr: float = thr,
                    lu_eff: int = lu_eff) -> np.ndarray:
                nonlocal n_rhs
                n_rhs += 1
                K.solve_row(yy[0], yy[1], yy[2], yy[3], yy[4], yy[5], yy[6], thr, mode, X, P, T, out)
                dl, da, db = rates(yy[4], yy[5], yy[6], lu_eff)
                return np.array([out[0], out[1], out[2], out[3], dl, da, db])

            evs: list[Callable[..., float]] = []
            tags: list[tuple[int, int]] = []
            # slips of slipping links that may stick, crossing zero against their direction
            for link in range(5):
                if mode[L.I_STUCK + link] == 1:
                    continue
                if not K.may_stick_row(link, luf, af, mode) and not (link == L.L_B and g_b > 0):
                    continue
                d = float(mode[L.I_DIR + link])

                def ev(_t: float, yy: np.ndarray, link: int = link, d: float = d, g_a: int = g_a,
                       g_b: int = g_b) -> float:
                    return float(K.slips_row(yy[0], yy[1], yy[2], yy[3], g_a, g_b, P)[link]) * d
                ev.terminal = True  # type: ignore[attr-defined]
                ev.direction = -1  # type: ignore[attr-defined]
                if ev(t, y) > 1e-9:
                    evs.append(ev)
                    tags.append((EV_SLIP, link))
            # stuck links reaching their capacity
            for link in range(5):
                if mode[L.I_STUCK + link] == 0:
                    continue

                def ev_o(_t: float, yy: np.ndarray, link: int = link, mode: np.ndarray = mode,
                         thr: float = thr) -> float:
                    K.solve_row(yy[0], yy[1], yy[2], yy[3], yy[4], yy[5], yy[6], thr, mode, X, P, T, out)
                    m, cap = out[4 + link], out[9 + link]
                    demand = max(m, 0.0) if link == L.L_HO else abs(m)
                    return float(cap - demand)
                ev_o.terminal = True  # type: ignore[attr-defined]
                ev_o.direction = -1  # type: ignore[attr-defined]
                if ev_o(t, y) > 1e-9:
                    evs.append(ev_o)
                    tags.append((EV_OVERLOAD, link))
            # the protection releasing (or letting engage) the lock-up as the turbine crosses the minimum speed
            if protect and Irow[L.I_LU_CMD] == 1:

                def ev_p(_t: float, yy: np.ndarray) -> float:
                    return float(yy[1] - w_min)
                ev_p.terminal = True  # type: ignore[attr-defined]
                ev_p.direction = -1 if lu_eff == 1 else 1  # type: ignore[attr-defined]
                if abs(ev_p(t, y)) > 1e-9:
                    evs.append(ev_p)
                    tags.append((EV_PROTECT, 1 - lu_eff))
            # capacity ramps reaching their ends
            dl, da, db = rates(luf, af, bf, lu_eff)
            for idx, rate in ((4, dl), (5, da), (6, db)):
                if rate == 0.0:
                    continue
                end = 1.0 if rate > 0 else 0.0

                def ev_r(_t: float, yy: np.ndarray, idx: int = idx, end: float = end) -> float:
                    return float(yy[idx] - end)
                ev_r.terminal = True  # type: ignore[attr-defined]
                evs.append(ev_r)
                tags.append((EV_RAMP, idx))

            def ev_s(_t: float, yy: np.ndarray) -> float:
                return float(yy[0] - P[L.P_E_WSTALL])
            ev_s.terminal = True  # type: ignore[attr-defined]
            ev_s.direction = -1  # type: ignore[attr-defined]
            evs.append(ev_s)
            tags.append((EV_STALL, 0))

            def ev_t(_t: float, yy: np.ndarray) -> float:
                return float(yy[3] * r - v_target)
            ev_t.direction = 1  # type: ignore[attr-defined]
            evs.append(ev_t)

            sol = solve_ivp(rhs, (t, t_end), y, method=method, rtol=rtol, atol=atol, events=evs, dense_output=False)
            if np.isnan(target_time) and sol.t_events[-1].size:
                target_time = float(sol.t_events[-1][0])
            t = float(sol.t[-1])
            y = sol.y[:, -1].copy()
            if sol.status != 1:
                continue
            # which terminal event fired first
            fired = [(float(te[0]), j) for j, te in enumerate(sol.t_events[:-1]) if te.size]
            _, j = min(fired)
            kind, detail = tags[j]
            y = sol.y_events[j][0].copy()
            if kind == EV_SLIP:
                Irow[L.I_STUCK + detail] = 1  # tested by settle_row at the top of the loop
                if detail == L.L_HO:
                    y[3] = 0.0  # the event leaves ~1e-12 rad/s; the holder stops the vehicle exactly
                events_log.append((t, "stick", detail))
            elif kind == EV_OVERLOAD:
                K.solve_row(y[0], y[1], y[2], y[3], y[4], y[5], y[6], thr, Irow, X, P, T, out)
                Irow[L.I_STUCK + detail] = 0
                Irow[L.I_DIR + detail] = 1 if out[4 + detail] >= 0.0 else -1
                if detail == L.L_A and Irow[L.I_GB] > 0:
                    Irow[L.I_A_RELEASED] = 1
                just_released.add(detail)
                events_log.append((t, "release", detail))
            elif kind == EV_RAMP:
                y[detail] = round(y[detail])
                events_log.append((t, "ramp_end", detail))
            elif kind == EV_PROTECT:
                forced = detail  # the lock-up command from now on (the turbine sits at w_min: no comparison)
                events_log.append((t, "protection", detail))
            else:
                events_log.append((t, "stall", 0))
                return ReferenceResult(target_time, True, events_log, tuple(y[:4]), n_rhs)
        if not np.isnan(target_time):
            break
    return ReferenceResult(target_time, False, events_log, tuple(y[:4]), n_rhs)
