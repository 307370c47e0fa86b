"""Figures and reports. matplotlib is imported only inside the drawing functions."""
