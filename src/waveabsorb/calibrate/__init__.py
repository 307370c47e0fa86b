"""Calibration: fit the beam model to measured modes (after the experiment and robust layers)."""
