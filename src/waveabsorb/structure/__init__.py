"""Frames and trusses: networks of members carrying bending and axial waves, with
wave-absorbing controllers at several joints (see docs/structures.md)."""
