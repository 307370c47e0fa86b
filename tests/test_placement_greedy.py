"""Greedy placement and the FE-modal evaluator (issue 21): the greedy against the exhaustive
search on one evaluator, the evaluator against the FE closed loop of ``closed_loop`` (an
independent path: its own design call, its own modes, its own matching), the command line's
new options and its refusals. Small structures only: every test takes seconds."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from waveabsorb.structure.closed_loop import (
    assigned,
    closed_loop,
    fe_closed_loop,
    modal_loop_matrix,
)
from waveabsorb.structure.control import design_controllers
from waveabsorb.structure.fe import assemble_frame
from waveabsorb.structure.placement_fe import candidate_actuator, modal_placement
from waveabsorb.structure.placement_search import SCORE_TIE, better, evaluation_count
from waveabsorb.structure.presets import structure_preset, truss3d, truss10
from waveabsorb.structure.study import MAX_PLACEMENTS, placement_sets, placement_study

TRUSS = ("T2", "T4", "T6", "T8", "T10", "B5", "B8", "B10")


@pytest.fixture(scope="module")
def truss():
    return structure_preset("truss10")


def test_greedy_never_beats_the_exhaustive_optimum_and_starts_from_the_best_single(truss):
    common = dict(count=5, model="fe", modes=20)
    seen = []
    greedy = placement_study(
        truss, TRUSS, 3, method="greedy", progress=lambda *a: seen.append(a), **common
    )
    exhaustive = placement_study(truss, TRUSS, 3, method="exhaustive", **common)
    singles = placement_study(truss, TRUSS, 1, method="exhaustive", **common)
    assert len(exhaustive) == 56 and [len(p.nodes) for p in greedy] == [3, 2, 1]
    # The greedy's set is one of the exhaustive's: the same damping, so it cannot score more.
    same = next(p for p in exhaustive if set(p.nodes) == set(greedy[0].nodes))
    np.testing.assert_allclose(same.damping, greedy[0].damping, rtol=1e-9)  # other order
    assert exhaustive[0].score >= greedy[0].score - SCORE_TIE  # (rounding: another order)
    # Step 1 of the greedy is the exhaustive one-joint study, whose best is a clear winner.
    assert singles[0].score - singles[1].score > SCORE_TIE
    assert greedy[-1].nodes == singles[0].nodes
    assert greedy[0].nodes[0] == singles[0].nodes[0]  # the chosen set keeps the pick order
    # Every evaluation is reported: 8 + 7 + 6, after a 0 that starts the clock.
    total = evaluation_count(8, 3, "greedy")
    assert total == 21 and seen == [(done, total, 1) for done in range(total + 1)]


def test_greedy_is_counted_not_bounded(truss):
    joints = [f"T{k}" for k in range(1, 11)] + [f"B{k}" for k in range(1, 11)]
    with pytest.raises(ValueError, match="1,140 placements"):
        placement_sets(truss, joints, 3)
    assert placement_sets(truss, joints, 3, method="greedy") == 20 + 19 + 18 < MAX_PLACEMENTS


def test_the_fe_model_is_not_held_to_the_exact_loops_size(monkeypatch):
    # minimast: 396 joint DOFs, its exact loop on the band; with that loop's work bound set
    # below it, the exact placement is refused before any work and the FE one runs.
    import waveabsorb.structure.exact_loop as exact_loop

    monkeypatch.setattr(exact_loop, "MAX_LOOP_BAND_WORK", 1e5)
    mast = structure_preset("minimast")
    nodes = ("N22_0", "N22_1", "N11_0", "N11_2")
    with pytest.raises(ValueError, match="396 joint DOFs"):
        placement_study(mast, nodes, 2, 3, kind="force", method="greedy")
    result = placement_study(mast, nodes, 2, 3, kind="force", method="greedy", model="fe")
    assert len(result) == 2 and result[0].score > 0.0


def _set_up(structure, nodes, kind, axis=None, count=5):
    """The evaluator with every FE mode kept, and the same set as a structure with its
    controllers designed by a call of its own (the evaluator's band)."""
    modal = modal_placement(structure, nodes, kind, count, assemble_frame(structure).n_dof, axis)
    trial = replace(
        structure, actuators=tuple(candidate_actuator(structure, n, kind, axis) for n in nodes)
    )
    controllers = design_controllers(trial, modal.band_rad_s, rational=True)
    # Each candidate's controller is designed from its own joint: alone or in the set, alike.
    assert [c.gain for c in controllers] == [c.gain for c in modal.controllers]
    return modal, trial, controllers


@pytest.mark.parametrize(
    ("nodes", "kind"),
    [
        (("T10", "T5"), "moment"),
        # mode 3 damped to ζ = 0.21: the designed loop's poles matched to jωₙ directly (no
        # continuation) give it another mode's pole
        (("T10",), "force"),
    ],
)
def test_the_modal_evaluator_with_every_mode_is_the_fe_closed_loop(nodes, kind):
    modal, trial, controllers = _set_up(truss10(elements=2), nodes, kind)
    loop = closed_loop(trial, controllers, 5, fe=True)
    ours = modal.damping(range(len(nodes)))
    np.testing.assert_allclose(ours, loop.fe_damping, rtol=0.0, atol=1e-9)
    assert np.all(ours > 0.0)
    # Without the continuation: the designed loop's eigenvalues assigned to jωₙ directly.
    eigenvalues = np.linalg.eigvals(modal_loop_matrix(
        modal.omega_rad_s, modal.inputs, modal.outputs, modal.controllers))  # fmt: skip
    upper = eigenvalues[eigenvalues.imag >= 0.0]
    direct = upper[assigned(upper, 1j * modal.omega_rad_s[:5])]
    wrong = np.max(np.abs(-direct.real / np.abs(direct) - loop.fe_damping))
    assert (wrong > 1e-3) == (kind == "force"), wrong


@pytest.mark.parametrize(
    ("nodes", "kind", "axis"),
    [(("N3_0", "N2_1"), "moment", (1.0, 1.0, 0.0)), (("N3_1", "N1_2"), "force", None)],
)
def test_bending_twins_get_a_pole_each(nodes, kind, axis):
    # A 3-bay space truss: modes 2–3 and 4–5 are bending twins. ``closed_loop`` matches
    # each exact pole to its nearest FE eigenvalue, and where the FE shift of a pair (0.3
    # rad/s here) exceeds the split of its poles it gives one FE pole to both twins (its
    # moment loop's modes 4 and 5). The evaluator gives each twin its own; which twin is
    # called first is arbitrary, so the pairs are compared sorted, to the FE model's error
    # (2 elements a member: up to 11 % on the damping; the twins' ζ differ 20…10⁵-fold).
    structure = truss3d(3, elements=2)
    modal, trial, controllers = _set_up(structure, nodes, kind, axis)
    poles = modal.poles([0, 1])
    eigenvalues, _ = fe_closed_loop(trial, controllers)  # the same loop, built on its own
    gap = np.min(np.abs(poles[:, None] - eigenvalues[None, :]), axis=1)
    assert np.all(gap < 1e-9 * np.abs(poles))
    exact = closed_loop(trial, controllers, 5, fe=False).exact_damping
    ours = modal.damping([0, 1])
    for pair in ([0], [1, 2], [3, 4]):
        np.testing.assert_allclose(np.sort(ours[pair]), np.sort(exact[pair]), rtol=0.15, atol=1e-8)


def test_truncation_is_what_the_evaluator_says_it_is():
    # Fewer modes kept: the same scored modes, a different (truncated) plant; all kept: the
    # limit. The convergence is measured at size in benchmarks/bench_placement.py.
    structure = truss10(elements=2)
    full = assemble_frame(structure).n_dof
    scores = [
        modal_placement(structure, ("T10", "T5"), "moment", 5, modes).damping([0, 1])
        for modes in (5, 40, full)
    ]
    assert np.max(np.abs(scores[1] - scores[2])) < np.max(np.abs(scores[0] - scores[2]))


def test_leximin_breaks_ties_at_rounding_only():
    assert better(np.array([1e-15, 0.3]), np.array([2e-15, 0.2]))  # ζ_min tied: next decides
    assert not better(np.array([1e-15, 0.2]), np.array([2e-15, 0.3]))
    assert not better(np.array([1e-3, 0.0]), np.array([0.9, 0.0]))  # sorted: 0 = 0, 1e-3 < 0.9
    assert not better(np.array([0.1, 0.2]), np.array([0.2, 0.1]))  # equal: the earlier stays


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"method": "random"}, "method must be 'exhaustive' or 'greedy'"),
        ({"model": "modal"}, "model must be 'exact' or 'fe'"),
        ({"model": "fe", "modes": 2}, "modes must be an integer in 5..420"),
        ({"model": "fe", "modes": 10_000}, "modes must be an integer in 5..420"),
        ({"model": "fe", "modes": 7.5}, "modes must be an integer"),
        ({"modes": 20}, "modes applies to model = 'fe'"),
        ({"method": "greedy", "scheduler": "processes"}, "scheduler: the greedy search"),
    ],
)
def test_bad_arguments_are_named(truss, kwargs, fragment):
    with pytest.raises(ValueError, match=fragment.replace("(", r"\(")):
        placement_study(truss, ("T10", "T5"), 1, **kwargs)


def _refused(status, out, err, *fragments):
    assert status == 2, (status, err)
    assert out == "" and err.startswith("waveabsorb: error: ") and err.count("\n") == 1, err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (("--search", "random"), ("--search", "'random'")),
        (("--model", "modal"), ("--model", "'modal'")),
        (("--model", "fe", "--modes", "0"), ("--modes must be an integer in 5..420",)),
        (("--model", "fe", "--modes", "many"), ("--modes", "'many'")),
        (("--modes", "20"), ("--modes applies to --model fe",)),
        (("--search", "greedy", "--scheduler", "processes"), ("--scheduler", "serially")),
    ],
)
def test_the_command_refuses_bad_values_in_one_line(run_cli, args, fragments):
    _refused(*run_cli("placement", "preset:truss10", "--candidates", "T10,T5", *args), *fragments)


def test_the_document_says_how_it_was_searched(run_json):
    args = ("placement", "preset:truss10", "--candidates", "T10,T5,B8", "--actuators", "2")
    greedy = run_json(*args, "--search", "greedy", "--model", "fe", "--modes", "12")
    assert (greedy["search"], greedy["model"], greedy["modes_kept"]) == ("greedy", "fe", 12)
    assert [len(p["nodes"]) for p in greedy["placements"]] == [2, 1]
    default = run_json(*args, "--count", "3")
    assert (default["search"], default["model"], default["modes_kept"]) == (
        "exhaustive",
        "exact",
        None,
    )
    assert len(default["placements"]) == 3 and default["modes"] == 3
    assert json.dumps(default)  # plain JSON
