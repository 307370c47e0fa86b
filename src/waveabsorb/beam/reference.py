"""The thesis' beam as a reference: is a beam the built-in FSS beam?

BEAM.M (Appendix A) hard-codes numbers that belong to one beam, the Flexible Spacecraft
Simulator beam it builds (``presets/fss.toml``): its ``kh``, its Appendix B frequencies. A
comparison with them means something only for that beam. The name decides nothing (any
beam may be called ``"fss"``, and the FSS beam may be renamed): the properties do.
"""

from __future__ import annotations

import functools
import tomllib
from importlib import resources

import numpy as np

from waveabsorb.beam.description import Beam

PRESET_PACKAGE = "waveabsorb.presets"
"""Where the FSS preset file lies. Read here as data (the text the config layer reads too),
so that the beam layer and ``waveabsorb.config`` cannot disagree on what the FSS beam is."""
MATCH_RTOL = 1e-9
"""Relative tolerance on every number: the same beam typed another way (EI as E × I with the
factors moved, ρA as density × area) agrees to a few ulps (~1e-16); 1e-9 accepts any such
rewriting and is far below any change of a property that moves a frequency."""


@functools.cache
def fss_beam() -> Beam:
    """The built-in FSS beam, read from the preset file (cached; a frozen, immutable Beam)."""
    text = resources.files(PRESET_PACKAGE).joinpath("fss.toml").read_text("utf-8")
    return Beam.model_validate(tomllib.loads(text)["beam"])


def _close(a, b) -> bool:
    x = np.atleast_1d(np.asarray(a, dtype=float))
    y = np.atleast_1d(np.asarray(b, dtype=float))
    if x.size != y.size and 1 not in (x.size, y.size):
        return False
    return bool(np.allclose(x, y, rtol=MATCH_RTOL, atol=0.0))


def _lumped(beam: Beam) -> list[tuple[int, float, float]]:
    return sorted((m.node, m.mass_kg, m.rotary_inertia_kg_m2) for m in beam.lumped_masses)


def _patch(beam: Beam) -> tuple[int, int, float, float] | None:
    p = beam.patch
    if p is None:
        return None
    return (p.start_node, p.end_node, p.sensor_gain_rad_per_v, p.actuator_gain_nm_per_v)


def is_fss_beam(beam: Beam) -> bool:
    """Whether ``beam`` is the built-in FSS beam, whatever its name.

    Every property of the description is compared with the preset's, as the mechanics sees
    it: EI and ρA (however they were given), the element lengths, the end conditions, hub
    and root springs, the lumped masses (in any order), the modal damping (one value, or a
    list of that value) and the patch (nodes and gains), each to :data:`MATCH_RTOL`.

    Parameters
    ----------
    beam
        The beam.

    Returns
    -------
    bool

    Examples
    --------
    >>> import waveabsorb as wa
    >>> from waveabsorb.beam.reference import is_fss_beam
    >>> is_fss_beam(wa.fss()), is_fss_beam(wa.fss().model_copy(update={"name": "mine"}))
    (True, True)
    >>> is_fss_beam(wa.fss().model_copy(update={"youngs_modulus_pa": 70e9}))
    False
    """
    ref = fss_beam()
    if (beam.root, beam.tip, beam.n_elements) != (ref.root, ref.tip, ref.n_elements):
        return False
    if (beam.hub_inertia_kg_m2 is None) != (ref.hub_inertia_kg_m2 is None):
        return False
    lumped, lumped_ref = _lumped(beam), _lumped(ref)
    patch, patch_ref = _patch(beam), _patch(ref)
    if [m[0] for m in lumped] != [m[0] for m in lumped_ref] or (patch is None) != (
        patch_ref is None
    ):
        return False
    if patch is not None and patch[:2] != patch_ref[:2]:
        return False
    numbers = [
        (beam.flexural_rigidity_n_m2, ref.flexural_rigidity_n_m2),
        (beam.linear_density_kg_m, ref.linear_density_kg_m),
        (beam.lengths_m, ref.lengths_m),
        (beam.root_springs, ref.root_springs),
        (beam.damping_ratio, ref.damping_ratio),
        ([m[1:] for m in lumped], [m[1:] for m in lumped_ref]),
    ]
    if beam.hub_inertia_kg_m2 is not None:
        numbers.append(
            ((beam.hub_inertia_kg_m2, beam.hub_radius_m), (ref.hub_inertia_kg_m2, ref.hub_radius_m))
        )
    if patch is not None:
        numbers.append((patch[2:], patch_ref[2:]))
    return all(_close(a, b) for a, b in numbers)
