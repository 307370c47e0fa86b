"""A structure's modal model (issue 22, part 5): its FE modes at its controlled joints, each
joint with the κ of its own scattering design, closed by ``loop --pairs`` at those κ — the
structure's own FE closed loop (:func:`waveabsorb.structure.closed_loop.fe_closed_loop`,
assembled another way: the structure layer's modal loop matrix from the joints' controllers)."""

from __future__ import annotations

import tomllib
from dataclasses import replace

import numpy as np
import pytest

import waveabsorb as wa
from waveabsorb.loop.pairs import pair_loop
from waveabsorb.modal.parse import parse_modal
from waveabsorb.structure.closed_loop import fe_closed_loop
from waveabsorb.structure.control import APPROXIMATION_ORDER, design_controllers
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.modal_export import structure_modal_model
from waveabsorb.structure.placement_fe import band_of
from waveabsorb.structure.presets import structure_preset


@pytest.mark.parametrize("name", ["lframe", "truss10"])
def test_structure_modal_model_reproduces_its_fe_closed_loop(name):
    structure = structure_preset(name)
    model = structure_modal_model(structure)
    band = band_of(natural_frequencies(exact_frame(structure), 10))
    controllers = design_controllers(structure, band, rational=True)
    assert model.kappa_nm_s05_per_rad == tuple(c.gain for c in controllers)
    reference, _ = fe_closed_loop(structure, controllers)
    settings = wa.LoopSettings(law="sqrt", dt=None, approximation="oustaloup",
                               order=APPROXIMATION_ORDER,
                               band_rad_s=(band[0] / 10, band[1] * 10))  # fmt: skip
    ours = pair_loop(model, settings, len(structure.actuators)).analysis.poles
    assert ours.size == reference.size
    for pole in reference:
        assert np.min(np.abs(ours - pole)) <= 1e-9 * max(1.0, abs(pole))


def test_modes_modal_out_on_a_structure(tmp_path, run_cli):
    path = tmp_path / "truss.toml"
    status, _, err = run_cli("modes", "preset:truss10", "--modal-out", str(path))
    assert status == 0, err
    written = parse_modal(tomllib.loads(path.read_text())["modal"])
    assert written == structure_modal_model(structure_preset("truss10"))
    assert written.inputs == ("T10/T9-T10", "T5/T4-T5") and written.wave_medium is None
    status, _, err = run_cli("modes", "preset:truss10", "--modal-out", str(path))
    assert status == 2 and "exists" in err


def test_structures_a_modal_model_cannot_hold_are_refused():
    truss = structure_preset("truss10")
    force = replace(truss, actuators=(replace(truss.actuators[0], kind="force"),))
    with pytest.raises(ValueError, match="is a force actuator"):
        structure_modal_model(force)
    with pytest.raises(ValueError, match="has no actuators"):
        structure_modal_model(replace(truss, actuators=()))


@pytest.mark.parametrize(
    ("kappas", "message"),
    [([1.0], r"kappa_nm_s05_per_rad has 1 value\(s\) for 2 inputs"),
     ([1.0, -2.0], "must be positive"), ([1.0, float("nan")], "must be finite")],
)  # fmt: skip
def test_per_input_kappa_is_checked(kappas, message):
    from waveabsorb.modal.description import ModalDescription, Mode

    with pytest.raises(ValueError, match=message):
        ModalDescription("m", ("a", "b"), ("s", "t"), (Mode(1.0, 0.0, (1.0, 1.0), (1.0, 1.0)),),
                         kappa_nm_s05_per_rad=kappas)  # fmt: skip


def test_two_pairs_designed_together_against_alone():
    """Issue 22's part 4 on a planar structure: a 4-bay truss's modal model (two moment
    joints, each at its own κ), the pairs' gain factors chosen alone and together over a set
    (frequencies ±10 %, damping 0.001–0.01). The reported least damping in the band of modes
    1–4 is recomputed here from each member's loop built by ``pair_loop`` with the chosen
    factors folded into the joints' κ (another assembly), and the joint choice is no worse
    than the independent one."""
    from waveabsorb.robust.modal_parameters import perturbed
    from waveabsorb.robust.pairs_design import design_pair_gains
    from waveabsorb.structure.presets import truss10

    structure = truss10(elements=1, bays=4)
    model = structure_modal_model(structure)
    band = band_of(natural_frequencies(exact_frame(structure), 10))
    settings = wa.LoopSettings(law="sqrt", dt=None, order=APPROXIMATION_ORDER,
                               band_rad_s=(band[0] / 10, band[1] * 10))  # fmt: skip
    vary = ("frequency_scale=0.9:1.1", "damping_ratio[all]=0.001:0.01")
    design = design_pair_gains(model, settings, 2, vary, modes=4)
    assert design.models == 5

    def recomputed(factors) -> float:
        least = np.inf
        for scale in (1.0, 0.9, 1.1):
            for zeta in (0.0,) if scale == 1.0 else (0.001, 0.01):
                member = perturbed(model, ("frequency_scale", "damping_ratio[all]"),
                                   (scale, zeta))  # fmt: skip
                kappas = tuple(k * f for k, f in zip(model.kappa_nm_s05_per_rad, factors,
                                                     strict=True))  # fmt: skip
                poles = pair_loop(replace(member, kappa_nm_s05_per_rad=kappas), settings,
                                  2).analysis.poles  # fmt: skip
                assert np.all(poles.real < 0)
                elastic = member.natural_frequencies_rad_s
                edge = np.sqrt(elastic[3] * elastic[4])
                inside = (poles.imag > 1e-9 * np.abs(poles)) & (np.abs(poles) <= edge)
                least = min(least, np.min(-poles.real[inside] / np.abs(poles[inside])))
        return float(least)

    np.testing.assert_allclose(recomputed(design.joint_factors), design.joint_damping,
                               rtol=1e-9)  # fmt: skip
    np.testing.assert_allclose(recomputed(design.independent_factors),
                               design.independent_damping, rtol=1e-9)  # fmt: skip
    np.testing.assert_allclose(recomputed((1.0, 1.0)), design.wave_damping, rtol=1e-9)
    assert design.joint_damping >= design.independent_damping


def test_design_pairs_on_the_command_line(tmp_path, run_cli):
    import json

    from tests.test_modal_model import TWO_PAIRS
    from waveabsorb.modal.parse import modal_toml

    path = tmp_path / "two.toml"
    path.write_text(modal_toml(TWO_PAIRS))
    args = ["design", str(path), "--vary", "frequency_scale=0.9:1.1", "--target-modes", "2",
            "--maxiter", "3"]  # fmt: skip
    status, out, err = run_cli(*args, "--pairs", "2", "--json")
    assert status == 0, err
    document = json.loads(out)
    assert document["models"] == 3 and len(document["joint_factors"]) == 2
    assert document["joint_damping"] >= document["independent_damping"]
    for extra, message in (
        (["--pairs", "2", "--fit-order", "3"], "--fit-order would be ignored"),
        (["--pairs", "3"], "pairs must be an integer in 1..2"),
    ):
        status, out, err = run_cli(*args, *extra)
        assert status == 2 and out == "" and err.count("\n") == 1 and message in err, err
    status, _, err = run_cli("design", str(path), "--pairs", "2")
    assert status == 2 and "give --vary" in err
