"""Experiments: the paper's tables, parameter sweeps, and law comparisons.

Every run is simulated and scored in Rust (``ddmr._core.simulate_batch``),
many at a time with the GIL released; this package only lays out the
configurations and reports the figures.
"""
