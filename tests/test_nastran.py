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
    return (
        a
        * b**3
        / 3
        * (1 - 192 / np.pi**5 * b / a * np.sum(np.tanh(n * np.pi * a / (2 * b)) / n**5))
    )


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
                bredt = (
                    2 * t1 * t2 * (b - t2) ** 2 * (h - t1) ** 2 / (b * t2 + h * t1 - t2**2 - t1**2)
                )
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
    assert (
        status == 0
        and tomllib.loads(out)["structure"] == tomllib.loads(target.read_text())["structure"]
    )


def test_every_structure_command_takes_the_deck(decks, run_json, tmp_path):
    folder, _ = decks
    toml = tmp_path / "frame.toml"
    run_json("import", str(folder / "large.bdf"), "--toml", str(toml))
    from_deck = run_json("modes", str(folder / "large.bdf"), "--count", "6")
    from_toml = run_json("modes", str(toml), "--count", "6")
    assert from_deck["modes"] == from_toml["modes"]
    exact = run_json("exact", str(folder / "free.dat"), "--count", "6")
    hz = [[m["frequency_hz"] for m in d["modes"]] for d in (exact, from_toml)]
    np.testing.assert_allclose(*hz, rtol=1e-12)


# Sections --------------------------------------------------------------------------------
@pytest.mark.parametrize("p", PBARLS, ids=[p["type"] for p in PBARLS])
def test_pbarl_sections_against_quadrature_and_closed_forms(p):
    area, i1, i2, j = pbarl_section(p["type"], p["dim"])
    want = _section(p["pid"])
    np.testing.assert_allclose([area, i1, i2], want[:3], rtol=1e-13)  # quadrature is exact here
    np.testing.assert_allclose(j, want[3], rtol=1e-12)


def test_rectangle_torsion_matches_timoshenko_goodiers_table():
    """J = k·a·b³ (a ≥ b); k from Timoshenko & Goodier's table for the rectangle (§109),
    given to three digits; k → 1/3 for a thin strip."""
    table = {1.0: 0.141, 1.5: 0.196, 2.0: 0.229, 2.5: 0.249, 3.0: 0.263, 4.0: 0.281,
             5.0: 0.291, 10.0: 0.312}  # fmt: skip
    for ratio, k in table.items():
        assert rectangle_torsion(ratio, 1.0) / ratio == pytest.approx(k, abs=6e-4), ratio
        assert rectangle_torsion(1.0, ratio) == rectangle_torsion(ratio, 1.0)  # either way round
    assert rectangle_torsion(1000.0, 1.0) / 1000.0 == pytest.approx(1 / 3, rel=1e-3)


def test_a_thin_box_is_bredts_tube():
    """Bredt's J → the closed thin tube's 4A²t/perimeter as the walls thin."""
    b, h, t = 0.1, 0.06, 1e-5
    j = pbarl_section("BOX", [b, h, t, t])[3]
    assert j == pytest.approx(4 * (b * h) ** 2 * t / (2 * (b + h)), rel=1e-3)


def test_pbarl_dimensions_are_checked():
    for kind, dims, word in (("TUBE", [0.01, 0.02], "DIM2"), ("BOX", [0.04, 0.03, 0.02, 0.003],
                             "walls meet"), ("ROD", [0.0], "DIM1")):  # fmt: skip
        with pytest.raises(ValueError, match=word):
            pbarl_section(kind, dims)


# Formats ---------------------------------------------------------------------------------
CANTILEVER = """\
$ a cantilever of two bars along x, v = z: a chain, one member "7..8"
GRID,1,,0.,0.,0.
GRID,2,,1.,0.,0.
GRID,3,,2.,0.,0.
CBAR,7,1,1,2,0.,0.,1.
CBAR,8,1,2,3,0.,0.,1.
PBAR,1,1,1.-4,1.-8,2.-8,3.-8
MAT1,1,7.+10,,.33,2700.
SPC1,1,123456,1
"""


def _deck(text_: str, **options):
    return read_nastran(text_, "deck.bdf", **options).structure


def test_nastran_numbers():
    for text_, value in (("1.-3", 1e-3), ("7.+10", 7e10), (".5", 0.5), ("1.2D+3", 1200.0),
                         ("-.5-2", -0.005), ("1.E3", 1000.0), ("1E3", 1000.0), ("+2.", 2.0),
                         ("12", 12), ("-3", -3)):  # fmt: skip
        assert _number(text_) == value and type(_number(text_)) is type(value), text_
    for bad in ("1.2.3", "E3", "1.-", "1..", "ABC", "1.0E+3X", "1. 0"):
        assert _number(bad) is None, bad


def test_the_cantilever_in_every_field_format_is_one_member_with_the_closed_form_stiffness():
    """Small field with tabs and explicit +markers, large field, free field: one structure.
    The FE tip flexibility along global z is L³/(3EI1) (plane 1: local y = global z) and
    along y L³/(3EI2), as CBAR orders them."""
    small = """\
BEGIN BULK
GRID    1               0.      0.      0.
GRID\t2\t\t1.\t0.\t0.
GRID    3               2.      0.      0.
CBAR    7       1       1       2       0.      0.      1.              +B7
+B7     0       0
CBAR    8       1       2       3       0.      0.      1.
PBAR    1       1       1.-4    1.-8    2.-8    3.-8                    +P1
+P1
+P1x    0.      0.
MAT1    1       7.+10           .33     2700.
SPC1    1       123456  1
ENDDATA
GRID    99      ignored after ENDDATA
"""
    large = """\
GRID*                  1                              0.              0.
*                     0.
GRID*                  2                              1.              0.
*                     0.
GRID*                  3                              2.              0.
*                     0.
CBAR*                  7               1               1               2
*                     0.              0.              1.
CBAR*                  8               1               2               3
*                     0.              0.              1.
PBAR*                  1               1           1.E-4           1.E-8
*                  2.E-8           3.E-8
MAT1*                  1          7.E+10                             .33
*                  2700.
SPC1           1  123456       1
"""
    one = _deck(CANTILEVER)
    assert [m.id for m in one.members] == ["7..8"] and one.members[0].elements == 2
    assert _deck(small) == one and _deck(large) == one
    fe = assemble_frame(one)
    from scipy.sparse.linalg import spsolve

    tip = fe.joints.node_dofs[1]
    for axis, second in ((2, 1e-8), (1, 2e-8)):
        load = np.zeros(fe.n_dof)
        load[tip[axis]] = 1.0
        deflection = spsolve(fe.stiffness.tocsc(), load)[tip[axis]]
        assert deflection == pytest.approx(2.0**3 / (3 * 7e10 * second), rel=1e-10)


# Bad input -------------------------------------------------------------------------------
def _write(tmp_path, text_, name="deck.bdf") -> str:
    path = tmp_path / name
    path.write_text(text_)
    return str(path)


def _one_line_error(run_cli, *args) -> str:
    status, out, err = run_cli(*args)
    assert status == 2 and out == "" and err.count("\n") == 1, (status, out, err)
    return err


def test_unsupported_cards_are_named_and_refused_or_listed_as_ignored(run_cli, tmp_path):
    deck = _write(tmp_path, CANTILEVER + "EIGRL,10,,,6\nPARAM,POST,-1\nPARAM,GRDPNT,0\n")
    err = _one_line_error(run_cli, "modes", deck)
    assert "unsupported cards: EIGRL (line 10), PARAM (2 cards, first line 11)" in err
    assert "--ignore-unsupported" in err
    status, out, err = run_cli("modes", deck, "--ignore-unsupported", "--json", "--count", "2")
    assert status == 0 and json.loads(out)["modes"], err
    assert err == f"waveabsorb: warning: {deck}: ignored unsupported cards: EIGRL (1), PARAM (2)\n"
    status, out, err = run_cli("import", deck, "--ignore-unsupported")
    assert status == 0 and "# ignored: EIGRL, PARAM" in out and err.count("\n") == 1


def test_rods_are_refused_with_the_reason(run_cli, tmp_path):
    deck = _write(tmp_path, CANTILEVER + "CROD,9,2,1,3\nPROD,2,1,1.-4\n")
    err = _one_line_error(run_cli, "import", deck)
    assert "CROD (line 10; not supported yet: waveabsorb members carry bending" in err


def test_a_free_free_deck_is_refused_by_the_structure_commands(run_cli, tmp_path):
    deck = _write(tmp_path, CANTILEVER.replace("SPC1,1,123456,1\n", ""))
    assert run_cli("import", deck)[0] == 0  # a free-free frame is a frame
    err = _one_line_error(run_cli, "modes", deck)
    assert "structure 'deck' is not supported: its supports leave 6 rigid-body motion(s)" in err


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("CBAR,8,1,2,3,0.,0.,1.", "CBAR,8,1,2,3,1.,0.,0."),
         "CBAR 8: the orientation vector [1.0, 0.0, 0.0] (basic) is parallel to the bar from "
         "grid 2 to grid 3"),
        (("CBAR,8,1,2,3", "CBAR,8,5,2,3"), "CBAR 8 PID (field 3): property 5 is not defined"),
        (("PBAR,1,1,", "PBAR,1,4,"), "PBAR 1 MID (field 3): material 4 is not defined by a MAT1"),
        (("CBAR,8,1,2,3", "CBAR,8,1,2,33"), "CBAR 8 GB (field 5): grid 33 is not defined"),
        (("GRID,2,,1.,", "GRID,2,,1.x,"), "GRID 2 X1 (field 4): '1.X' is not a real number"),
        (("GRID,2,,1.,", "GRID,2,,1,"), "GRID 2 X1 (field 4): '1' is an integer where a real"),
        (("SPC1,1,123456,1", "SPC1,1,1236,1"),
         "grid 1 is constrained in components 1236: waveabsorb supports 123456 (clamped), 123 "
         "(pinned) or none"),
        (("CBAR,8,1,2,3,0.,0.,1.", "CBAR,8,1,2,3,0.,0.,1.\n,1"),
         "CBAR 8 PA (continuation 1 field 2): pin flags"),
        (("MAT1,1,7.+10,,.33,", "MAT1,1,7.+10,,,"), "MAT1 1 G (field 4): G and NU are both blank"),
        (("PBAR,1,1,1.-4,1.-8,2.-8,3.-8", "PBAR,1,1,1.-4,1.-8,2.-8,3.-8,.1"),
         "PBAR 1 NSM (field 8): 0.1: non-structural mass is not supported"),
        (("PBAR,1,1,1.-4,1.-8,2.-8,3.-8", "PBAR,1,1,1.-4,1.-8,2.-8"),
         "PBAR 1 J (field 7): blank (0): a 3-D member needs A, I1, I2 and J > 0"),
        (("SPC1,1,123456,1", "SPC1,1,123456,1\nCONM2,5,3,,1.\n,1.,,1.,,,2."),
         "CONM2 5 I11 (continuation 1 field 2): I11, I22, I33 = 1, 1, 2"),
        (("SPC1,1,123456,1", "SPC1,1,123456,1\nCONM2,5,3,,1.,0.1"),
         "CONM2 5 X1 (field 6): an offset mass centre is not supported"),
        (("SPC1,1,123456,1", "SPC1,1,123456,1\nPARAM,WTMASS,.00259"),
         "PARAM WTMASS V1 (field 3): WTMASS must be 1.0"),
        (("SPC1,1,123456,1", "SPC1,1,123456,1\nINCLUDE 'more.bdf'"), "INCLUDE is not supported"),
        (("SPC1,1,123456,1", "SPC1,1,123456,1\nSPC1,2,123,3"),
         "SPC sets [1, 2]: waveabsorb cannot tell which one"),
        (("CBAR,8,1,2,3,0.,0.,1.", "CBAR,8,1,2,3,0.,0.,1.\n+Q,1"),
         "a continuation line with no card before it"),
    ],
)  # fmt: skip
def test_a_bad_deck_is_one_line_naming_the_card_and_the_field(run_cli, tmp_path, change, message):
    old, new = change
    assert old in CANTILEVER
    deck = _write(tmp_path, CANTILEVER.replace(old, new, 1))
    if "+Q" in new:  # an explicit continuation whose marker nothing before it carries
        deck = _write(tmp_path, "+Q,1\n" + CANTILEVER)
    err = _one_line_error(run_cli, "import", deck)
    assert message in err, err


def test_pbeam_takes_no_shear_flexibility_and_no_taper():
    beam = CANTILEVER.replace("CBAR,7,1", "CBEAM,7,1").replace("CBAR,8,1", "CBEAM,8,1")
    ok = beam.replace("PBAR,1,1,1.-4,1.-8,2.-8,3.-8",
                      "PBEAM,1,1,1.-4,1.-8,2.-8,,3.-8\n,,,,,,,,\n,0.,0.")  # fmt: skip
    assert _deck(ok).members == _deck(CANTILEVER).members
    default_k = ok.replace("\n,0.,0.", "")
    with pytest.raises(ValueError, match=r"PBEAM 1 K1 .*blank: a finite shear stiffness"):
        _deck(default_k)
    tapered = ok.replace("\n,0.,0.", "\n,NO,1.,2.-4\n,0.,0.")
    with pytest.raises(ValueError, match=r"PBEAM 1 A .*differs from end A's 0.0001: a tapered"):
        _deck(tapered)
    same = ok.replace("\n,0.,0.", "\n,YESA,1.\n,0.,0.")
    assert _deck(same).members == _deck(CANTILEVER).members


def test_mat1_takes_e_and_g_as_given_and_derives_the_third():
    given = _deck(CANTILEVER.replace("MAT1,1,7.+10,,.33,", "MAT1,1,7.+10,2.6+10,,"))
    assert given.members[0].shear_modulus_pa == 2.6e10
    derived = _deck(CANTILEVER.replace("MAT1,1,7.+10,,.33,", "MAT1,1,,2.6+10,.33,"))
    assert derived.members[0].youngs_modulus_pa == pytest.approx(2 * 1.33 * 2.6e10, rel=1e-15)


def test_grdset_and_permanent_constraints():
    deck = "GRDSET,,,,,,,123456\n" + CANTILEVER.replace("SPC1,1,123456,1\n", "").replace(
        "GRID,2,,1.,0.,0.", "GRID,2,,1.,0.,0.,,0"
    ).replace("GRID,3,,2.,0.,0.", "GRID,3,,2.,0.,0.,,0")
    # grid 2 gives its own PS, 0, which is no component list
    with pytest.raises(ValueError, match=r"GRID 2 PS .*'0' is not a component list"):
        _deck(deck)
    deck = "GRDSET,,,,,,,123\n" + CANTILEVER.replace("SPC1,1,123456,1", "SPC1,1,456,1")
    pinned = _deck(deck)  # GRDSET's PS reaches every grid with a blank PS, SPC1 adds to it
    assert [n.support for n in pinned.nodes] == ["clamped", "pinned", "pinned"]
    assert [m.id for m in pinned.members] == ["7", "8"]  # a pinned grid ends a chain


# Actuators layered on a deck -------------------------------------------------------------
def test_actuators_layered_on_a_deck_end_its_chains(run_cli, tmp_path):
    deck = _write(tmp_path, CANTILEVER)
    layer = _write(tmp_path, '[[structure.actuators]]\nnode = "2"\nmember = "7"\naxis = [0.0, '
                   '0.0, 1.0]\n', "actuators.toml")  # fmt: skip
    status, out, err = run_cli("import", deck, "--actuators-from", layer, "--json")
    assert status == 0, err
    document = json.loads(out)
    assert (document["members"], document["actuators"], document["bars"]) == (2, 1, 2)
    import tomllib

    table = tomllib.loads(document["toml"])["structure"]
    assert [m["id"] for m in table["members"]] == ["7", "8"]  # node 2 ends the chain
    assert table["actuators"] == [{"node": "2", "member": "7", "axis": [0.0, 0.0, 1.0]}]
    bad = _write(tmp_path, '[structure]\nname = "x"\n', "bad.toml")
    err = _one_line_error(run_cli, "modes", deck, "--actuators-from", bad)
    assert "an actuator layer holds only [[structure.actuators]] entries (found 'name')" in err
    err = _one_line_error(run_cli, "modes", "preset:lframe", "--actuators-from", layer)
    assert "--actuators-from applies to a NASTRAN deck" in err
    err = _one_line_error(run_cli, "simulate", deck)
    assert "a NASTRAN deck describes a structure" in err
