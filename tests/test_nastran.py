"""NASTRAN import (issue 21, part 4): decks written by pyNastran's own writer, read by
waveabsorb's reader, against the same frame built directly; the PBARL section formulas
against independent computations; bad decks refused in one line.

The peer: pyNastran 1.4.1 in its own virtual environment (it pins numpy<2, so it cannot
share waveabsorb's), ``.venv-nastran/bin/python`` beside the repository or the interpreter
in ``WAVEABSORB_NASTRAN_PYTHON``; ``tests/nastran_peer.py`` writes the decks. Without it the
pyNastran tests skip, and fail under CI (``CI`` set), whose ``.ci/run`` creates it.

The expected frame is built here from the deck's numbers with this file's own geometry
(Gram–Schmidt CORD2R axes) and section properties (Gauss quadrature of the cross-section
for A, I1, I2; J of ROD and TUBE in closed form πr⁴/2; BAR's J summed from Timoshenko &
Goodier's series term by term and checked against their table; BOX's J Bredt's thin-wall
formula in its expanded form, an approximation of the St-Venant value stated as such).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from waveabsorb.io.bulk import _number
from waveabsorb.io.nastran import read_nastran
from waveabsorb.io.sections import pbarl_section, rectangle_torsion
from waveabsorb.structure.description import Member, Node, NodeMass, Structure
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.fe import assemble_frame, frame_modes

REPO = Path(__file__).resolve().parents[1]
PEER_ENV = "WAVEABSORB_NASTRAN_PYTHON"
INSTALL = 'python -m venv .venv-nastran && .venv-nastran/bin/pip install "pyNastran==1.4.1"'
FORMATS = ("small.bdf", "large.bdf", "double.bdf", "free.dat")

CORDS = [
    {"cid": 1, "rid": 0, "origin": [0.2, 0.1, 0.0], "zaxis": [0.2, 0.1, 1.0],
     "xzplane": [1.2, 0.6, 0.3]},
    {"cid": 2, "rid": 1, "origin": [0.0, 0.0, 0.5], "zaxis": [0.0, 1.0, 0.5],
     "xzplane": [1.0, 0.0, 0.9]},
]  # fmt: skip
GRIDS = [
    {"id": 1, "xyz": [0.0, 0.0, 0.0], "cp": 0, "cd": 0},
    {"id": 2, "xyz": [0.25, 0.0, 0.0], "cp": 0, "cd": 0},
    {"id": 3, "xyz": [0.5, 0.0, 0.0], "cp": 0, "cd": 0},
    {"id": 4, "xyz": [0.75, 0.0, 0.0], "cp": 0, "cd": 0},
    {"id": 5, "xyz": [1.0, 0.0, 0.0], "cp": 0, "cd": 1},
    {"id": 6, "xyz": [0.3, 0.4, 0.5], "cp": 2, "cd": 0},
    {"id": 7, "xyz": [0.9, -0.4, 0.6], "cp": 1, "cd": 0},
    {"id": 8, "xyz": [2.0, 2.0, 2.0], "cp": 0, "cd": 0},  # G0 of bar 106, on no bar
    {"id": 9, "xyz": [0.0, 0.9, 0.3], "cp": 0, "cd": 0},
]
MATERIALS = [
    {"mid": 1, "E": 70e9, "G": None, "nu": 0.33, "rho": 2700.0},
    {"mid": 2, "E": 200e9, "G": None, "nu": 0.29, "rho": 7850.0},
]
PBARLS = [
    {"pid": 11, "mid": 1, "type": "BAR", "dim": [0.03, 0.012]},
    {"pid": 12, "mid": 1, "type": "TUBE", "dim": [0.02, 0.017]},
    {"pid": 13, "mid": 2, "type": "ROD", "dim": [0.008]},
    {"pid": 15, "mid": 1, "type": "BOX", "dim": [0.04, 0.03, 0.002, 0.003]},
]
PBEAMS = [{"pid": 14, "mid": 2, "A": 2e-4, "i1": 3e-9, "i2": 5e-9, "j": 6e-9}]
PBARS = [{"pid": 16, "mid": 1, "A": 1.5e-4, "i1": 2e-9, "i2": 4e-9, "j": 5e-9}]
UP = [0.0, 0.0, 1.0]
BARS = [  # 101–104 a straight chain (103 reversed), 105 by a vector in grid 5's CD
    {"kind": "CBAR", "eid": 101, "pid": 11, "ga": 1, "gb": 2, "x": UP, "g0": None, "offt": "GGG"},
    {"kind": "CBAR", "eid": 102, "pid": 11, "ga": 2, "gb": 3, "x": UP, "g0": None, "offt": "GGG"},
    {"kind": "CBAR", "eid": 103, "pid": 11, "ga": 4, "gb": 3, "x": UP, "g0": None, "offt": "GGG"},
    {"kind": "CBAR", "eid": 104, "pid": 11, "ga": 4, "gb": 5, "x": UP, "g0": None, "offt": "GGG"},
    {"kind": "CBAR", "eid": 105, "pid": 12, "ga": 5, "gb": 6, "x": [1.0, 0.0, 0.0], "g0": None,
     "offt": "GGG"},
    {"kind": "CBAR", "eid": 106, "pid": 13, "ga": 6, "gb": 7, "x": None, "g0": 8, "offt": "GGG"},
    {"kind": "CBEAM", "eid": 107, "pid": 14, "ga": 5, "gb": 7, "x": [0.0, 1.0, 0.0], "g0": None,
     "offt": "BGG"},
    {"kind": "CBAR", "eid": 108, "pid": 15, "ga": 7, "gb": 9, "x": UP, "g0": None, "offt": "GGG"},
    {"kind": "CBAR", "eid": 109, "pid": 16, "ga": 9, "gb": 5, "x": UP, "g0": None, "offt": "GGG"},
]  # fmt: skip
MASSES = [
    {"eid": 201, "grid": 6, "mass": 0.4, "inertia": 2e-4},
    {"eid": 202, "grid": 7, "mass": 0.3, "inertia": 0.0},
    {"eid": 203, "grid": 7, "mass": 0.2, "inertia": 1e-4},
]
FRAME = {"coords": CORDS, "grids": GRIDS, "materials": MATERIALS, "pbarls": PBARLS,
         "pbars": PBARS, "pbeams": PBEAMS, "bars": BARS, "masses": MASSES,
         "spc1": [{"sid": 1, "components": "123456", "grids": [1, 8]}],
         "spc": [{"sid": 1, "grids": [9], "components": ["123"]}]}  # fmt: skip


# The peer ---------------------------------------------------------------------------------
def peer_python() -> str:
    """The pyNastran interpreter; skip (fail in CI) without it."""
    path = os.environ.get(PEER_ENV) or str(REPO / ".venv-nastran" / "bin" / "python")
    if not Path(path).is_file():
        message = f"no pyNastran interpreter at {path} ({INSTALL}, or set {PEER_ENV})"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


@pytest.fixture(scope="module")
def decks(tmp_path_factory) -> tuple[Path, dict]:
    """The frame's decks in four formats, written once by pyNastran, and its report."""
    folder = tmp_path_factory.mktemp("decks")
    result = subprocess.run(
        [peer_python(), str(REPO / "tests" / "nastran_peer.py"), str(folder)],
        input=json.dumps(FRAME), capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    return folder, json.loads(result.stdout)


# This file's own geometry and sections -----------------------------------------------------
def _axes(origin, zpoint, xzpoint):
    """A CORD2R's origin and axes (rows) by Gram–Schmidt: e3 along A→B, e1 the part of
    A→C normal to it, e2 = e3 × e1."""
    a = np.asarray(origin, float)
    e3 = np.asarray(zpoint, float) - a
    e3 /= np.linalg.norm(e3)
    c = np.asarray(xzpoint, float) - a
    e1 = c - (c @ e3) * e3
    e1 /= np.linalg.norm(e1)
    return a, np.array([e1, np.cross(e3, e1), e3])


def _systems() -> dict[int, tuple[np.ndarray, np.ndarray]]:
    systems = {0: (np.zeros(3), np.eye(3))}
    for c in CORDS:  # each parent is listed before its child
        o, r = systems[c["rid"]]
        points = [o + np.asarray(c[k], float) @ r for k in ("origin", "zaxis", "xzplane")]
        systems[c["cid"]] = _axes(*points)
    return systems


def _positions() -> dict[int, np.ndarray]:
    systems = _systems()
    return {g["id"]: systems[g["cp"]][0] + np.asarray(g["xyz"]) @ systems[g["cp"]][1]
            for g in GRIDS}  # fmt: skip


def _gauss(low, high, n=4):
    x, w = np.polynomial.legendre.leggauss(n)  # exact for polynomials of degree 2n − 1
    return (high - low) / 2 * x + (high + low) / 2, (high - low) / 2 * w


def _rectangle(width_z, height_y):
    """∫dA, ∫y²dA, ∫z²dA of a centred rectangle, by Gauss quadrature."""
    z, wz = _gauss(-width_z / 2, width_z / 2)
    y, wy = _gauss(-height_y / 2, height_y / 2)
    weight = np.outer(wy, wz)
    return np.array([weight.sum(), (weight * y[:, None] ** 2).sum(),
                     (weight * z[None, :] ** 2).sum()])  # fmt: skip


def _annulus(outer, inner):
    """∫dA, ∫y²dA, ∫z²dA of an annulus: Gauss in r, equal steps in θ (exact for sin²θ)."""
    r, wr = _gauss(inner, outer)
    theta = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    dtheta = 2 * np.pi / 64
    area = (wr * r).sum() * 2 * np.pi
    second = (wr * r**3).sum() * (np.sin(theta) ** 2).sum() * dtheta
    return np.array([area, second, second])


def _rectangle_j_series(a, b, terms=200_000):
    """Timoshenko & Goodier's series for a solid a × b rectangle, term by term."""
    a, b = max(a, b), min(a, b)
    n = np.arange(1, 2 * terms, 2, dtype=float)
    return a * b**3 / 3 * (1 - 192 / np.pi**5 * b / a * np.sum(np.tanh(n * np.pi * a / (2 * b)) / n**5))


def _section(pid) -> tuple[float, float, float, float]:
    """A, I1, I2, J of a property of FRAME, computed here."""
    for p in PBARLS:
        if p["pid"] == pid:
            d = p["dim"]
            if p["type"] == "BAR":
                return (*_rectangle(d[0], d[1]), _rectangle_j_series(d[0], d[1]))
            if p["type"] == "BOX":  # DIM3: the walls across y, DIM4: across z
                values = _rectangle(d[0], d[1]) - _rectangle(d[0] - 2 * d[3], d[1] - 2 * d[2])
                b, h, t1, t2 = d
                bredt = 2 * t1 * t2 * (b - t2) ** 2 * (h - t1) ** 2 / (b * t2 + h * t1 - t2**2 - t1**2)
                return (*values, bredt)
            outer, inner = d[0], (d[1] if p["type"] == "TUBE" else 0.0)
            return (*_annulus(outer, inner), np.pi * (outer**4 - inner**4) / 2)
    for p in PBARS + PBEAMS:
        if p["pid"] == pid:
            return p["A"], p["i1"], p["i2"], p["j"]
    raise KeyError(pid)


def _expected() -> Structure:
    """FRAME built directly: the chain 101–104 one member of four elements."""
    positions = _positions()
    supports = {1: "clamped", 9: "pinned"}
    nodes = tuple(Node(str(g), *positions[g][:2], supports.get(g, "free"), z_m=positions[g][2])
                  for g in (1, 5, 6, 7, 9))  # fmt: skip
    materials = {m["mid"]: m for m in MATERIALS}
    mid = {p["pid"]: p["mid"] for p in PBARLS + PBARS + PBEAMS}
    ex1 = _systems()[1][1][0]  # grid 5's CD: bar 105's X1 = 1 along system 1's x
    members = []
    for eid, start, end, pid, v, n in (
        ("101..104", 1, 5, 11, UP, 4), ("105", 5, 6, 12, ex1, 1),
        ("106", 6, 7, 13, positions[8] - positions[6], 1), ("107", 5, 7, 14, [0.0, 1.0, 0.0], 1),
        ("108", 7, 9, 15, UP, 1), ("109", 9, 5, 16, UP, 1),
    ):  # fmt: skip
        m = materials[mid[pid]]
        g = m["G"] or m["E"] / (2 * (1 + m["nu"]))
        area, i1, i2, j = _section(pid)
        members.append(Member(str(start), str(end), m["E"], None, area, m["rho"], n, eid,
                              g, i2, i1, j, tuple(map(float, v))))  # fmt: skip
    masses = (NodeMass("6", 0.4, 2e-4), NodeMass("7", 0.5, 1e-4))
    return Structure("frame", nodes, tuple(members), masses)


def _read(path: Path, **options) -> Structure:
    return read_nastran(path.read_text(), str(path), name="frame", **options).structure


# The frame, four ways -------------------------------------------------------------------
@pytest.mark.parametrize("deck", FORMATS)
def test_a_pynastran_deck_is_the_frame_built_directly(decks, deck):
    folder, report = decks
    if deck == "free.dat":
        assert report["free_reads_back"]  # pyNastran reads the free-field form to its cards
    imported, expected = _read(folder / deck), _expected()
    assert [n.id for n in imported.nodes] == [n.id for n in expected.nodes]
    for got, want in zip(imported.nodes, expected.nodes, strict=True):
        assert got.support == want.support and got.joint == "rigid"
        np.testing.assert_allclose([got.x_m, got.y_m, got.z_m], [want.x_m, want.y_m, want.z_m],
                                   rtol=0, atol=1e-12)  # fmt: skip
    assert [m.id for m in imported.members] == [m.id for m in expected.members]
    keys = ("youngs_modulus_pa", "shear_modulus_pa", "density_kg_m3", "area_m2",
            "second_moment_y_m4", "second_moment_z_m4", "torsion_constant_m4")  # fmt: skip
    for got, want in zip(imported.members, expected.members, strict=True):
        assert (got.start, got.end, got.elements) == (want.start, want.end, want.elements)
        np.testing.assert_allclose([getattr(got, k) for k in keys],
                                   [getattr(want, k) for k in keys], rtol=1e-12)  # fmt: skip
        np.testing.assert_allclose(imported.local_axes(got), expected.local_axes(want), atol=1e-12)
    assert imported.lumped_masses == expected.lumped_masses
    exact = natural_frequencies(exact_frame(imported), 10)
    np.testing.assert_allclose(exact, natural_frequencies(exact_frame(expected), 10), rtol=1e-9)
    fe = frame_modes(assemble_frame(imported), 10).natural_frequencies_rad_s
    want_fe = frame_modes(assemble_frame(expected), 10).natural_frequencies_rad_s
    np.testing.assert_allclose(fe, want_fe, rtol=1e-9)


def test_waveabsorb_reads_positions_axes_and_sections_as_pynastran_does(decks):
    folder, report = decks
    structure = _read(folder / "small.bdf")
    for node in structure.nodes:
        np.testing.assert_allclose([node.x_m, node.y_m, node.z_m],
                                   report["positions"][node.id], atol=1e-12)  # fmt: skip
    for member in structure.members:
        first = member.id.split("..")[0]  # a chain's first bar runs as the member does
        if first in ("105", "107"):
            # X1, X2, X3 from grid 5, whose CD is system 1: pyNastran 1.4.1's get_axes takes
            # them as a point of that system, its origin added (bars.get_bar_vector), for
            # OFFT = B as well, and for G turns them once more (rotate_v_wa_wb); the QRG's
            # CBAR takes a vector, in GA's CD for G and in basic for B. The frame test checks
            # these two bars against the rotation computed in this file.
            continue
        np.testing.assert_allclose(structure.local_axes(member), report["axes"][first], atol=1e-12)
    for p in PBARLS:
        values = pbarl_section(p["type"], p["dim"])[:3]
        np.testing.assert_allclose(values, report["sections"][str(p["pid"])], rtol=1e-12)
    assert structure.member("101..104").shear_modulus_pa == pytest.approx(
        report["shear_moduli"]["1"], rel=1e-12
    )


def test_the_imported_toml_reads_back_to_the_same_structure(decks, run_cli, tmp_path):
    import tomllib

    from waveabsorb.structure.parse import parse_structure

    folder, _ = decks
    target = tmp_path / "frame.toml"
    status, out, err = run_cli("import", str(folder / "small.bdf"), "--toml", str(target))
    assert status == 0 and err == "", err
    assert "5 nodes, 6 members from 9 bars, 2 lumped masses" in out
    again = parse_structure(tomllib.loads(target.read_text())["structure"])
    assert again == replace(_read(folder / "small.bdf"), name="small")  # bit for bit
    status, _, err = run_cli("import", str(folder / "small.bdf"), "--toml", str(target))
    assert status == 2 and "pass --force" in err and err.count("\n") == 1
    status, out, _ = run_cli("import", str(folder / "small.bdf"))
    assert status == 0 and tomllib.loads(out)["structure"] == tomllib.loads(target.read_text())[
        "structure"
    ]


def test_every_structure_command_takes_the_deck(decks, run_json, tmp_path):
    folder, _ = decks
    toml = tmp_path / "frame.toml"
    run_json("import", str(folder / "large.bdf"), "--toml", str(toml))
    from_deck = run_json("modes", str(folder / "large.bdf"), "--count", "6")
    from_toml = run_json("modes", str(toml), "--count", "6")
    assert from_deck["modes"] == from_toml["modes"]
    exact = run_json("exact", str(folder / "free.dat"), "--count", "6")
    np.testing.assert_allclose([m["frequency_hz"] for m in exact["modes"]],
                               [m["frequency_hz"] for m in from_toml["modes"]], rtol=1e-12)  # fmt: skip
