"""Readers of external model formats, each turning a file into the validated description a
TOML gives (:class:`waveabsorb.structure.description.Structure`).

:mod:`waveabsorb.io.nastran` reads NASTRAN bulk data itself (``bulk``: the line and field
formats; ``cards``, ``geometry``, ``sections``: the cards). It imports nothing above the
structure layer.
"""

DECK_SUFFIXES = (".bdf", ".dat", ".nas")
"""File names read as NASTRAN decks (any case): the one test of what a file is."""


def is_deck(path) -> bool:
    """Whether ``path`` names a NASTRAN bulk data deck (by its suffix)."""
    from pathlib import PurePath

    return PurePath(str(path)).suffix.lower() in DECK_SUFFIXES
