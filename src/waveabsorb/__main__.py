"""``python -m waveabsorb`` runs the command line."""

from waveabsorb.cli import entry_point

entry_point()
