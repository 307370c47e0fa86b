"""The campaign's results on disk: one Parquet file per finished chunk, then one file.

Each chunk's results are written as ``parts/part-NNNNNN.parquet`` (pyarrow) the moment the
chunk finishes, through a temporary name and an atomic rename, so an interrupted run
leaves only whole chunks. ``study.json`` records what the campaign is (a fingerprint of
the design, the parameters, the method, the seed and the chunking): ``--resume`` reads
the finished parts of the same study and computes only the others; another study's
folder is refused. When every chunk is in, the parts are concatenated in sample order into
``samples.parquet`` and removed.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

STUDY = "study.json"
PARTS = "parts"
SAMPLES = "samples.parquet"


def fingerprint(description: dict) -> str:
    """A stable hash of a campaign's description (its JSON with sorted keys)."""
    text = json.dumps(description, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def prepare(folder: Path, description: dict, resume: bool, force: bool) -> set[int]:
    """Make ``folder`` ready; returns the chunk indices already finished (on ``resume``).

    Raises
    ------
    ValueError
        ``resume`` on another study's folder, or a folder holding a campaign without
        ``resume`` or ``force``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    study = folder / STUDY
    key = fingerprint(description)
    if study.exists():
        try:
            recorded = json.loads(study.read_text("utf-8")).get("fingerprint")
        except (OSError, ValueError):
            recorded = None
        if resume and recorded != key:
            raise ValueError(
                f"resume: {folder} holds a different study (its design, parameters, method, "
                "seed or chunking differ); use another folder"
            )
        if not resume and not force:
            raise FileExistsError(17, "exists", str(study))
        if not resume:
            for part in (folder / PARTS).glob("part-*.parquet"):
                part.unlink()
            (folder / SAMPLES).unlink(missing_ok=True)
    elif resume:
        raise ValueError(f"resume: {folder} holds no campaign to resume")
    record = {"fingerprint": key, "description": description}
    study.write_text(json.dumps(record, indent=1, default=str) + "\n", "utf-8")
    (folder / PARTS).mkdir(exist_ok=True)
    return {int(p.stem.split("-")[1]) for p in (folder / PARTS).glob("part-*.parquet")}


def write_part(folder: Path, index: int, columns: dict[str, np.ndarray]) -> Path:
    """Write one chunk's results atomically; returns the part's path."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({k: np.asarray(v) for k, v in columns.items()})
    target = folder / PARTS / f"part-{index:06d}.parquet"
    temporary = target.with_suffix(".tmp")
    pq.write_table(table, temporary)
    os.replace(temporary, target)
    return target


def consolidate(folder: Path) -> Path:
    """All parts in sample order as ``samples.parquet``; the parts are removed after."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = sorted((folder / PARTS).glob("part-*.parquet"))
    table = pa.concat_tables([pq.read_table(p) for p in parts])
    table = table.sort_by("sample")
    target = folder / SAMPLES
    temporary = target.with_suffix(".tmp")
    pq.write_table(table, temporary)
    os.replace(temporary, target)
    for part in parts:
        part.unlink()
    return target


def read_samples(folder: Path):
    """The campaign's table (pyarrow), from ``samples.parquet`` or the finished parts."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if (folder / SAMPLES).exists():
        return pq.read_table(folder / SAMPLES)
    parts = sorted((folder / PARTS).glob("part-*.parquet"))
    return pa.concat_tables([pq.read_table(p) for p in parts]).sort_by("sample")
