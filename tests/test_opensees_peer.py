"""A peer in the tests: OpenSees (OpenSeesPy) builds waveabsorb's FE model of a 3-D frame
element for element, and its eigenvalues ω² equal waveabsorb's to 1e-6 relative.

The frame is the tripod of ``tests/test_structure3d.py``: three non-coplanar members from a
clamped base to a rigid joint, a fourth on to a tip with a mass of 0.3 kg and 1e-4 kg·m²,
16 elements per member, sections with I_y ≠ I_z (a swapped bending plane would show).
OpenSees gets one ``elasticBeamColumn`` (``-cMass``) per waveabsorb element, its interior
nodes at the same positions, ``vecxz`` = x × v for waveabsorb's (NASTRAN CBAR) orientation
v, and solves with its default ``eigen`` (ARPACK on a banded K, RCM numbering).

Which terms differ, and how they are matched (:mod:`tests.references.opensees` has the
reading of OpenSees' ``ElasticBeam3d::getMass``): the stiffness and the axial and bending
masses are the same matrices in both; the torsional inertia is ρJ in OpenSees (J the
torsion constant) and ρI_p in waveabsorb (I_p = I_y + I_z). For the box section
(J = I_y + I_z) OpenSees gets the section as it is; for the tube section of the tests
(J = 3e-8 m⁴, I_p = 7e-8 m⁴) it gets J′ = I_p and G′ = GJ/I_p, the same GJ with waveabsorb's
torsional inertia. Neither side drops a term: waveabsorb's ``torsional_inertia=False`` is not
used for the match, only to show that the comparison sees that term.

openseespy (and Debian's libblas3 and liblapack3, which its Linux wheel loads) is in the
``test`` extra and in ``.ci/run``: without it the test skips, and fails in CI (``CI`` set),
as :func:`tests.chip.tool` does for the toolchains.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from tests.references.opensees import build
from tests.test_structure3d import BOX, TUBE, _tripod
from waveabsorb.structure.fe import assemble_frame, frame_modes
from waveabsorb.structure.space_fe import assemble_space_frame

MODES = 20
RTOL = 1e-6
"""Same mesh, same matrices: only the two eigensolvers' rounding (about 1e-11 measured)
separates the eigenvalues, far below this."""
SEEN = 1e-2
"""A torsional inertia off by I_p/J = 7/3, or left out, moves some of the first 20
eigenvalues by 17–20 % (measured): a comparison blind to the term would see less than this."""


@pytest.fixture(scope="module")
def ops():
    """``openseespy.opensees``; skip (fail in CI) without it."""
    try:
        import openseespy.opensees as module
    except (ImportError, RuntimeError) as error:  # RuntimeError: the wheel's libraries
        message = (
            f"openseespy does not import ({error}): pip install openseespy; "
            "apt-get install libblas3 liblapack3"
        )
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    yield module
    module.wipe()


def _opensees_eigenvalues(ops, structure, match_torsion: bool) -> np.ndarray:
    build(ops, structure, match_torsion=match_torsion)
    return np.array(ops.eigen(MODES))


def _eigenvalues(fe) -> np.ndarray:
    return frame_modes(fe, MODES).natural_frequencies_rad_s ** 2


@pytest.mark.parametrize("section, match_torsion", [(BOX, False), (TUBE, True)],
                         ids=["box-section-as-is", "tube-J-and-G-rescaled"])  # fmt: skip
def test_opensees_has_the_eigenvalues_of_the_fe_model(ops, section, match_torsion):
    structure = _tripod("rigid", section=section)
    ours = _eigenvalues(assemble_frame(structure))
    theirs = _opensees_eigenvalues(ops, structure, match_torsion)
    np.testing.assert_allclose(theirs, ours, rtol=RTOL)


def test_the_comparison_sees_the_torsional_inertia(ops):
    """OpenSees holds a torsional inertia, and it is ρJ: with the tube's own G and J its
    eigenvalues leave waveabsorb's (ρI_p), and waveabsorb without any torsional inertia
    leaves OpenSees' matched model."""
    structure = _tripod("rigid", section=TUBE)
    own = _opensees_eigenvalues(ops, structure, match_torsion=False)
    assert np.max(np.abs(own / _eigenvalues(assemble_frame(structure)) - 1.0)) > SEEN
    matched = _opensees_eigenvalues(ops, structure, match_torsion=True)
    none = _eigenvalues(assemble_space_frame(structure, torsional_inertia=False))
    assert np.max(np.abs(matched / none - 1.0)) > SEEN
