"""Fit the paper's minimal-data converter models to a measured characteristic, with their errors.

The paper's procedure (section 2 and 3): from a catalogue take the peak efficiency ``eta1`` and its
speed ratio ``i1`` (on the converter branch, where the torque ratio exceeds 1), the stall torque
ratio ``Kh0`` and the stall absorption coefficient ``K0``; build the 2nd- and 3rd-order models from
them. ``K0`` is taken as the table's ``K(0)`` for both absorption variants, as a catalogue gives it;
with ``"paper"`` (as printed) the model's ``K(0)`` is then ``K0 + 1``, which the errors show.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tcenv.physics.converter import Converter, CubicConverter, QuadraticConverter


@dataclasses.dataclass(frozen=True)
class MinimalData:
    """Catalogue minima of a converter: eta1, i1, kh0 (dimensionless), k0 (SI)."""

    eta1: float
    i1: float
    kh0: float
    k0: float


def minimal_data(table: Converter, resolution: int = 20001) -> MinimalData:
    """Read ``eta1, i1`` (efficiency peak where torque ratio > 1), ``kh0`` and ``k0`` (at i = 0) off ``table``."""
    i = np.linspace(0.0, 1.0, resolution)
    kh = table.torque_ratio(i)
    branch = kh > 1.0
    if not np.any(branch[1:]):
        raise ValueError(f"{table.name}: no converter branch (torque ratio > 1) to fit")
    eta = np.where(branch, kh * i, -np.inf)
    k = int(np.argmax(eta))
    return MinimalData(float(eta[k]), float(i[k]), float(kh[0]), float(table.absorption(0.0)))


def fit_models(table: Converter, absorption: str = "paper", c_cpl: float = 0.95) -> tuple[QuadraticConverter,
                                                                                              CubicConverter]:
    """The 2nd- and 3rd-order models built from ``table``'s minimal data."""
    md = minimal_data(table)
    return (QuadraticConverter(md.eta1, md.i1, md.k0, absorption, c_cpl),
            CubicConverter(md.eta1, md.i1, md.kh0, md.k0, absorption, c_cpl))


@dataclasses.dataclass(frozen=True)
class ModelErrors:
    """Errors of a model against a table at the speed ratios ``i``.

    ``efficiency_abs``: model - table efficiency (fraction, not %); ``torque_ratio_rel`` and
    ``absorption_rel``: (model - table)/table; NaN where the table value is 0 or infinite.
    """

    i: np.ndarray
    efficiency_abs: np.ndarray
    torque_ratio_rel: np.ndarray
    absorption_rel: np.ndarray


def model_errors(model: Converter, table: Converter, i: np.ndarray) -> ModelErrors:
    """Errors of ``model`` against ``table`` at speed ratios ``i``."""
    i = np.asarray(i, dtype=float)
    kh_t, kh_m = table.torque_ratio(i), model.torque_ratio(i)
    k_t, k_m = table.absorption(i), model.absorption(i)
    with np.errstate(invalid="ignore", divide="ignore"):
        kh_rel = np.where(kh_t > 0, kh_m / kh_t - 1.0, np.nan)
        k_rel = np.where(np.isfinite(k_t) & np.isfinite(k_m), k_m / k_t - 1.0, np.nan)
    return ModelErrors(i, model.efficiency(i) - table.efficiency(i), kh_rel, k_rel)
