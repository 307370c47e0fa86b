"""Test and FE modes from files → a validated
:class:`~waveabsorb.modal.description.ModalDescription`.

* Universal File Format dataset 55 (data at nodes, analysis type 2: real normal modes), one
  dataset per mode, read with ``pyuff`` (the field's reader of UFF; the format's fixed
  columns and its several record layouts are what a library should own). Inputs and
  outputs are points ``NODE:DIR`` (``DIR`` one of x, y, z, rx, ry, rz, the dataset's
  responses r1 … r6); a shape is divided by √(modal mass) where the dataset gives one (a
  modal mass of 0, "unknown", leaves it as given: taken as unit-modal-mass). Damping: the
  viscous ratio.
* A CSV of one input and one output: header ``frequency_hz,damping_ratio,residue``, one mode
  a row, the residue r = c·b of the output per input (its unit: output unit / input unit /
  s²); split as b = √|r|, c = sign(r)·√|r| (any split is the same plant).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from waveabsorb._checks import decode_input, read_input_bytes
from waveabsorb.modal.description import MAX_MODES, ModalDescription, Mode

MODAL_SUFFIXES = (".unv", ".uff", ".csv")
"""File names read as modal models by ``waveabsorb import`` (any case)."""
MAX_MODAL_FILE_BYTES = 64 << 20
"""Largest modes file read (64 MiB): 200 modes of a 10,000-node FE model in UFF are ~40 MB."""
DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")
CSV_COLUMNS = ("frequency_hz", "damping_ratio", "residue")


def is_modal_file(path) -> bool:
    """Whether ``path`` names a modes file (by its suffix)."""
    from pathlib import PurePath

    return PurePath(str(path)).suffix.lower() in MODAL_SUFFIXES


def parse_point(text: str, what: str) -> tuple[int, int]:
    """``"NODE:DIR"`` → (node number, response index 0 … 5)."""
    node, sep, direction = str(text).partition(":")
    if not sep or direction not in DIRECTIONS or not node.strip().lstrip("-").isdigit():
        raise ValueError(
            f"{what} {text!r} must be NODE:DIR with DIR one of {', '.join(DIRECTIONS)} (e.g. 12:z)"
        )
    return int(node), DIRECTIONS.index(direction)


def _stem(source: str) -> str:
    name = Path(source).stem if source != "standard input" else "modal"
    return name if name and name.isprintable() and len(name) <= 200 else "modal"


def read_uff_modes(
    path,
    inputs: tuple[str, ...],
    outputs: tuple[str, ...],
    *,
    input_unit: str = "N",
    output_unit: str = "m",
    name: str | None = None,
) -> ModalDescription:
    """The modal model of a UFF file's dataset-55 normal modes (module docstring).

    Parameters
    ----------
    path
        The ``.unv``/``.uff`` file.
    inputs, outputs
        Points ``NODE:DIR``, one per actuator and sensor (they name the signals).
    input_unit, output_unit
        As for :class:`~waveabsorb.modal.description.ModalDescription`.
    name
        The model's name (default: the file's stem).

    Raises
    ------
    ValueError
        An unreadable file, a dataset of another type, complex modes, a point the modes do
        not have (one line naming the file, the dataset or the point).
    """
    data, source = read_input_bytes(path, MAX_MODAL_FILE_BYTES, "UFF file")
    datasets = _uff_sets(data, source)
    points_in = [parse_point(p, "input") for p in inputs]
    points_out = [parse_point(p, "output") for p in outputs]
    modes = []
    for k, ds in enumerate(datasets):
        kind = ds.get("type")
        if kind != 55:
            raise ValueError(
                f"{source}: dataset {k + 1} is UFF dataset {kind} "
                f"({_UFF_NAMES.get(kind, 'not modes')}); a modal model is read from "
                "dataset 55 (data at nodes: normal modes)"
            )
        if ds.get("analysis_type") != 2:
            raise ValueError(
                f"{source}: dataset {k + 1} has analysis type {ds.get('analysis_type')} "
                "(2 is real normal modes; complex modes are not supported)"
            )
        nodes = [int(n) for n in np.atleast_1d(ds.get("node_nums", []))]
        mass = float(ds.get("modal_m") or 0.0)
        if not math.isfinite(mass) or mass < 0:  # only 0 means "unknown"; else a bad record
            raise ValueError(
                f"{source}: dataset {k + 1} has modal mass {mass:g} (a positive mass, or 0 "
                "for shapes already scaled to unit modal mass)"
            )
        scale = 1.0 / math.sqrt(mass) if mass > 0 else 1.0

        def value(point, mode=ds, where=k, nodes=nodes, scale=scale):
            node, direction = point
            key = f"r{direction + 1}"
            if node not in nodes or key not in mode:
                raise ValueError(
                    f"{source}: mode {mode.get('mode_n', where + 1)} (dataset {where + 1}) has "
                    f"no response {DIRECTIONS[direction]} at node {node}"
                )
            entry = np.atleast_1d(mode[key])[nodes.index(node)]
            if np.iscomplexobj(entry) and np.imag(entry) != 0:
                raise ValueError(f"{source}: dataset {where + 1} has a complex shape")
            return float(np.real(entry)) * scale

        mode = Mode(
            frequency_hz=float(ds.get("freq", math.nan)),
            damping_ratio=float(ds.get("modal_damp_vis") or 0.0),
            input_gains=tuple(value(p) for p in points_in),
            output_gains=tuple(value(p) for p in points_out),
        )
        # checked here, so a bad number names the file's dataset, not a TOML key it lacks
        modes.append(mode.check(f"{source}: dataset {k + 1}", len(inputs), len(outputs)))
    return ModalDescription(
        name=name or _stem(source),
        inputs=tuple(inputs),
        outputs=tuple(outputs),
        modes=tuple(modes),
        input_unit=input_unit,
        output_unit=output_unit,
        source=f"UFF dataset 55, {source}",
    )


UFF_DIRECTIONS = {1: "x", 2: "y", 3: "z", 4: "rx", 5: "ry", 6: "rz"}
"""UFF 58's direction codes (negative: the opposite sense, written ``-z``)."""


def _uff_point(node, direction) -> str:
    code = int(direction)
    name = UFF_DIRECTIONS.get(abs(code), str(abs(code)))
    return f"{int(node)}:{'-' if code < 0 else ''}{name}"


def read_uff_frf(
    path, input_point: str | None = None, output_point: str | None = None
) -> tuple[np.ndarray, np.ndarray, str, str]:
    """A frequency response function of a UFF file (dataset 58, function type 4, FRF), read
    with pyuff: ``(frequency_hz, response, input point, output point)``.

    ``input_point``/``output_point`` (``NODE:DIR``, the reference and response points)
    choose one FRF among several; a file of one FRF needs neither.

    Raises
    ------
    ValueError
        No FRF in the file, a dataset that is not one, an abscissa that is not frequency
        in Hz, several FRFs and no choice, or a choice the file does not hold.
    """
    data, source = read_input_bytes(path, MAX_MODAL_FILE_BYTES, "UFF file")
    frfs = []
    for k, ds in enumerate(_uff_sets(data, source)):
        if ds.get("type") != 58:
            raise ValueError(
                f"{source}: dataset {k + 1} is UFF dataset {ds.get('type')} "
                f"({_UFF_NAMES.get(ds.get('type'), 'not an FRF')}); frf reads dataset 58 "
                "(function at nodes) of function type 4 (an FRF)"
            )
        if ds.get("func_type") != 4:
            raise ValueError(
                f"{source}: dataset {k + 1} has function type {ds.get('func_type')} (4 is a "
                "frequency response function)"
            )
        if ds.get("abscissa_spec_data_type", 18) != 18:
            raise ValueError(
                f"{source}: dataset {k + 1}'s abscissa is not frequency (specific data type "
                f"{ds.get('abscissa_spec_data_type')}; 18 is)"
            )
        frfs.append((_uff_point(ds["ref_node"], ds["ref_dir"]),
                     _uff_point(ds["rsp_node"], ds["rsp_dir"]), ds))  # fmt: skip
    chosen = [
        (ref, rsp, ds) for ref, rsp, ds in frfs
        if input_point in (None, ref) and output_point in (None, rsp)
    ]  # fmt: skip
    held = ", ".join(f"{rsp}/{ref}" for ref, rsp, _ in frfs)
    if not chosen:
        raise ValueError(f"{source}: no FRF from --input {input_point} to --output "
                         f"{output_point} (the file holds {held})")  # fmt: skip
    if len(chosen) > 1:
        raise ValueError(f"{source}: {len(chosen)} FRFs ({held}): choose one with --input "
                         "and --output (reference and response points, NODE:DIR)")  # fmt: skip
    ref, rsp, ds = chosen[0]
    frequency = np.asarray(ds.get("x"), dtype=float)
    response = np.asarray(ds.get("data"), dtype=complex)
    if frequency.shape != response.shape or frequency.ndim != 1:
        raise ValueError(f"{source}: the FRF's abscissa and values differ in length")
    return frequency, response, ref, rsp


_UFF_NAMES = {58: "a function at nodes, e.g. an FRF", 15: "nodes", 82: "trace lines",
              151: "a header", 164: "units", 2411: "nodes", 2412: "elements"}  # fmt: skip


def _uff_sets(data: bytes, source: str) -> list[dict]:
    """The datasets of a UFF file, read by pyuff from a private copy of its bytes."""
    import tempfile

    try:
        import pyuff
    except ImportError:  # pragma: no cover - pyuff is a dependency
        raise ValueError("reading UFF files needs pyuff (pip install pyuff)") from None
    # pyuff drops a dataset that has no closing "    -1" line: a file cut short (a copy or a
    # download interrupted) would read as fewer modes, silently.
    lines = [line.strip() for line in data.removeprefix(b"\xef\xbb\xbf").splitlines()]
    lines = [line for line in lines if line]
    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder) / "modes.uff"
        copy.write_bytes(data)
        try:
            sets = pyuff.UFF(str(copy)).read_sets()
        except Exception as exc:  # pyuff raises anything on a malformed file
            raise ValueError(f"{source}: not a readable UFF file ({type(exc).__name__})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    if not sets:
        raise ValueError(f"{source}: no UFF dataset in the file")
    if lines[-1] != b"-1" or sum(line == b"-1" for line in lines) % 2:
        raise ValueError(f"{source}: truncated (its last dataset has no closing -1 line)")
    if len(sets) > MAX_MODES:
        raise ValueError(f"{source}: {len(sets):,} datasets (at most {MAX_MODES:,} modes)")
    return sets


def read_modal_csv(
    path,
    *,
    input_unit: str = "N",
    output_unit: str = "m",
    name: str | None = None,
    inputs: tuple[str, ...] = ("actuator",),
    outputs: tuple[str, ...] = ("sensor",),
) -> ModalDescription:
    """The single-input, single-output modal model of a CSV of modes (module docstring).

    Raises
    ------
    ValueError
        A missing column, a non-number, a mode the model refuses (one line naming the row).
    """
    data, source = read_input_bytes(path, MAX_MODAL_FILE_BYTES, "modes CSV")
    text, _ = decode_input(data, source)
    if len(inputs) != 1 or len(outputs) != 1:
        raise ValueError("a modes CSV has one input and one output (a residue a row)")
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if r and any(cell.strip() for cell in r)]
    if not rows:
        raise ValueError(f"{source}: empty (a header {','.join(CSV_COLUMNS)} and a row a mode)")
    header = [cell.strip() for cell in rows[0]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"{source}: the header has no column {missing[0]!r} "
                         f"(it needs {', '.join(CSV_COLUMNS)})")  # fmt: skip
    twice = next((c for c in CSV_COLUMNS if header.count(c) > 1), None)
    if twice is not None:  # which of the two is meant cannot be told: refused, not guessed
        raise ValueError(f"{source}: the header names column {twice!r} twice")
    if len(rows) == 1:  # said here: the model's own message would name [[modal.modes]]
        raise ValueError(f"{source}: a header and no mode (one row a mode after it)")
    if len(rows) - 1 > MAX_MODES:
        raise ValueError(f"{source}: {len(rows) - 1:,} modes (at most {MAX_MODES:,})")
    where = [header.index(c) for c in CSV_COLUMNS]
    modes = []
    for line, row in enumerate(rows[1:], start=2):
        try:
            f, zeta, residue = (float(row[i]) for i in where)
        except (ValueError, IndexError):
            raise ValueError(f"{source}: row {line} must give three numbers "
                             f"({', '.join(CSV_COLUMNS)})") from None  # fmt: skip
        if not math.isfinite(residue):
            raise ValueError(f"{source}: row {line}: residue must be finite (got {residue!r})")
        gain = math.sqrt(abs(residue))
        mode = Mode(f, zeta, (gain,), (math.copysign(gain, residue),))
        modes.append(mode.check(f"{source}: row {line}", 1, 1))
    return ModalDescription(
        name=name or _stem(source),
        inputs=inputs,
        outputs=outputs,
        modes=tuple(modes),
        input_unit=input_unit,
        output_unit=output_unit,
        source=f"modes CSV {source}",
    )
