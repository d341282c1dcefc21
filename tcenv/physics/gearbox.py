"""Powershift gearbox and final drive: ratios and mesh efficiency by direction of power flow.

Ratios are input speed over output speed (``omega_in = ratio * omega_out``), so a ratio > 1
multiplies torque. The overall ratio of gear ``g`` is ``ig[g] * i0``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tcenv.physics.jit import jitable

N_GEARS = 6  # forward gears of the 6-speed powershift gearbox (the simulator, spaces and policies assume it)


@jitable
def efficiency_factor(m_in, omega_in, efficiency):
    """Factor between ratio-scaled input torque and output torque of a gear stage.

    Power flowing in -> out (``m_in*omega_in >= 0``): ``eta``; flowing back (engine braking):
    ``1/eta``. Either way the stage dissipates ``(1 - factor) * M_in * omega_in >= 0``.
    """
    if m_in * omega_in >= 0.0:
        return efficiency
    return 1.0 / efficiency


@jitable
def gear_output_torque(m_in, omega_in, ratio, efficiency):
    """Output torque (N*m) of a gear stage for input torque ``m_in`` at input speed ``omega_in``.

    ``M_out = M_in * ratio * efficiency_factor``.
    """
    return m_in * ratio * efficiency_factor(m_in, omega_in, efficiency)


class Gearbox:
    """Forward ratios with their efficiencies, and the final drive.

    Args:
        ratios: forward gear ratios (input/output), first gear first, each > 0, decreasing.
        efficiencies: mesh efficiency of each gear (0 < eta <= 1).
        final_drive: final drive ratio i0 (> 0, includes hub reductions).
        final_drive_efficiency: its efficiency (0 < eta <= 1).
    """

    def __init__(
        self,
        ratios: Sequence[float],
        efficiencies: Sequence[float],
        final_drive: float,
        final_drive_efficiency: float,
    ) -> None:
        r = np.asarray(ratios, dtype=float)
        e = np.asarray(efficiencies, dtype=float)
        if r.ndim != 1 or r.size < 1:
            raise ValueError("ratios must be a non-empty list")
        if e.shape != r.shape:
            raise ValueError(f"efficiencies needs one value per gear ({r.size}), got {e.size}")
        if np.any(~np.isfinite(r)) or np.any(r <= 0):
            raise ValueError(f"ratios = {r.tolist()} is out of range: allowed each > 0")
        if np.any(np.diff(r) >= 0):
            raise ValueError(f"ratios = {r.tolist()} is out of range: allowed strictly decreasing (1st gear first)")
        if np.any(~np.isfinite(e)) or np.any(e <= 0) or np.any(e > 1):
            raise ValueError(f"efficiencies = {e.tolist()} is out of range: allowed 0 < eta <= 1")
        if not (final_drive > 0):
            raise ValueError(f"final_drive = {final_drive!r} is out of range: allowed > 0")
        if not (0 < final_drive_efficiency <= 1):
            raise ValueError(
                f"final_drive_efficiency = {final_drive_efficiency!r} is out of range: allowed 0 < eta <= 1"
            )
        r.setflags(write=False)
        e.setflags(write=False)
        self.ratios = r
        self.efficiencies = e
        self.final_drive = float(final_drive)
        self.final_drive_efficiency = float(final_drive_efficiency)

    @property
    def n_gears(self) -> int:
        return int(self.ratios.size)

    @property
    def overall_ratios(self) -> np.ndarray:
        """``ig*i0`` of every gear, 1st first (gearbox input speed per wheel speed)."""
        return self.ratios * self.final_drive

    def overall_ratio(self, gear: int) -> float:
        """``ig*i0`` of gear ``gear`` (1-based)."""
        return float(self.overall_ratios[self._index(gear)])

    def overall_efficiency(self, gear: int) -> float:
        """Mesh efficiency of gear ``gear`` (1-based) times that of the final drive."""
        return float(self.efficiencies[self._index(gear)] * self.final_drive_efficiency)

    def _index(self, gear: int) -> int:
        if not 1 <= gear <= self.n_gears:
            raise ValueError(f"gear = {gear!r} is out of range: allowed 1..{self.n_gears}")
        return gear - 1
