"""Steady-state analysis: engine-converter matching, tractive characteristics and the sensitivity study."""
