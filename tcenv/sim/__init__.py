"""The time-domain simulator: compiled kernel, its array layout and parameters, runs and a reference integrator."""
