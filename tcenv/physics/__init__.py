"""Physics of the driveline: pure numpy / plain-float formulas, no gymnasium.

Submodules: ``converter`` (torque converter models), ``engine`` (Diesel engine), ``gearbox``,
``vehicle`` (resistances, adhesion, inertia), ``interpolation`` (monotone tables).
"""
