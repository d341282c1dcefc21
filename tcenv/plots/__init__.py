"""Figures drawn headless with matplotlib: characteristics, benchmark, learning curve and run traces."""
