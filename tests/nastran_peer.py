"""Run by the pyNastran interpreter (``.venv-nastran``), not by pytest: writes the decks of
``tests/test_nastran.py`` with pyNastran's own writer and reports how pyNastran reads them.

Standard input: the frame (JSON, see ``test_nastran.FRAME``); argument: the output folder.
Writes ``small.bdf`` (``write_bdf(size=8)``), ``large.bdf`` (``size=16``), ``double.bdf``
(``size=16, is_double=True``) and ``free.dat``: the same cards in free field, each field as
pyNastran's 16-character field writer formats it, every other card continued with explicit
``+`` markers, behind an executive and case control (``SPC = 1``); pyNastran reads
``free.dat`` back to the same cards (checked here). Standard output (JSON): pyNastran's
basic positions of the grids, each bar's element axes, each property's A, I1, I2 and each
material's G.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from pyNastran.bdf.bdf import BDF
from pyNastran.bdf.field_writer_16 import print_field_16


def build(frame: dict) -> BDF:
    model = BDF(debug=None)
    for c in frame["coords"]:
        model.add_cord2r(c["cid"], c["origin"], c["zaxis"], c["xzplane"], rid=c["rid"])
    for g in frame["grids"]:
        model.add_grid(g["id"], g["xyz"], cp=g["cp"], cd=g["cd"])
    for m in frame["materials"]:
        model.add_mat1(m["mid"], m["E"], m["G"], m["nu"], rho=m["rho"])
    for p in frame["pbarls"]:
        model.add_pbarl(p["pid"], p["mid"], p["type"], p["dim"])
    for p in frame["pbars"]:
        model.add_pbar(p["pid"], p["mid"], A=p["A"], i1=p["i1"], i2=p["i2"], j=p["j"])
    for p in frame["pbeams"]:
        model.add_pbeam(p["pid"], p["mid"], [0.0], ["YES"], [p["A"]], [p["i1"]], [p["i2"]],
                        [0.0], [p["j"]], k1=0.0, k2=0.0)  # fmt: skip
    for b in frame["bars"]:
        add = model.add_cbar if b["kind"] == "CBAR" else model.add_cbeam
        add(b["eid"], b["pid"], [b["ga"], b["gb"]], b["x"], b["g0"], offt=b["offt"])
    for m in frame["masses"]:
        i = m["inertia"]
        model.add_conm2(m["eid"], m["grid"], m["mass"], I=[i, 0.0, i, 0.0, 0.0, i])
    for s in frame["spc1"]:
        model.add_spc1(s["sid"], s["components"], s["grids"])
    for s in frame["spc"]:
        model.add_spc(s["sid"], s["grids"], s["components"], [0.0] * len(s["grids"]))
    return model


def cards(model: BDF):
    """Every card of the model, in the order the writer groups them."""
    yield from model.nodes.values()
    yield from model.elements.values()
    yield from model.properties.values()
    yield from model.materials.values()
    yield from model.masses.values()
    for group in model.spcs.values():
        yield from group
    yield from (c for cid, c in model.coords.items() if cid != 0)


def free_field(model: BDF) -> str:
    lines = ["SOL 103", "CEND", "SPC = 1", "BEGIN BULK"]
    for k, card in enumerate(cards(model)):
        fields = list(card.repr_fields())
        while fields and fields[-1] is None:
            fields.pop()
        name, data = fields[0], ["" if v is None else print_field_16(v).strip() for v in fields[1:]]
        rows = [data[i : i + 8] for i in range(0, max(len(data), 1), 8)]
        for r, row in enumerate(rows):
            first = name if r == 0 else (f"+C{k}" if k % 2 else "")
            marker = [f"+C{k}"] if k % 2 and r + 1 < len(rows) else []
            lines.append(",".join([first, *row, *([""] * (8 - len(row)) if marker else []),
                                   *marker]))  # fmt: skip
    return "\n".join([*lines, "ENDDATA", ""])


def same_cards(one: BDF, two: BDF) -> bool:
    return [c.repr_fields() for c in cards(one)] == [c.repr_fields() for c in cards(two)]


def main() -> None:
    frame = json.load(sys.stdin)
    folder = Path(sys.argv[1])
    model = build(frame)
    model.write_bdf(str(folder / "small.bdf"), size=8)
    model.write_bdf(str(folder / "large.bdf"), size=16)
    model.write_bdf(str(folder / "double.bdf"), size=16, is_double=True)
    (folder / "free.dat").write_text(free_field(model))
    again = BDF(debug=None)
    again.read_bdf(str(folder / "free.dat"), xref=False)
    model.cross_reference()
    report = {
        "free_reads_back": same_cards(model, again),
        "positions": {n: list(map(float, g.get_position())) for n, g in model.nodes.items()},
        "axes": {},
        "sections": {p: [q.Area(), q.I11(), q.I22()] for p, q in model.properties.items()},
        "shear_moduli": {m: q.g for m, q in model.materials.items()},
    }
    for eid, element in model.elements.items():
        _, (_, ihat, jhat, khat, _, _) = element.get_axes(model)
        report["axes"][eid] = [list(map(float, v)) for v in (ihat, jhat, khat)]
    json.dump(report, sys.stdout)


if __name__ == "__main__":
    main()
