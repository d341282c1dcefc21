"""tcenv: a Gymnasium environment of a heavy off-road driveline with a hydrodynamic torque converter.

Layers: ``tcenv.physics`` (formulas, numpy), ``tcenv.analysis`` (steady state), ``tcenv.config``
(validated presets and suites), ``tcenv.sim`` (the batched simulator), ``tcenv.envs`` (Gymnasium
environments, registered on import: ``gym.make("tcenv/Acceleration-v0")``), faces for people in
``tcenv.cli``.
"""

from tcenv.envs.registration import register_envs

__version__ = "0.32.0"

register_envs()
