"""tcenv: a Gymnasium environment of a heavy off-road driveline with a hydrodynamic torque converter.

Layers: ``tcenv.physics`` (formulas, numpy), ``tcenv.analysis`` (steady state), ``tcenv.config``
(validated presets), faces for people in ``tcenv.cli``.
"""

__version__ = "0.1.0"
