"""The campaign's results on disk: finished chunks as they come, then one file, all or nothing.

A folder holds at most one complete study and one unfinished one:

* ``study.json`` and ``samples.parquet`` (beside the figures): a complete study. They are
  written only when the whole study is done, together, through the writer the caller
  gives (the command line's stages every file and moves them into place at once), so a
  complete study is never replaced by a failed one, nor a result by half of one.
* ``parts/``: an unfinished study. ``parts/study.json`` records what the study is (its
  design, parameters, method, seed, chunking and the waveabsorb version, by a
  fingerprint), written before the first chunk; ``parts/journal.jsonl`` gets one line per
  finished chunk (its row count and the SHA-256 of its file) before that chunk's
  ``part-NNNNNN.parquet`` takes its name (written under a temporary name first), so a part
  on disk is always in the journal. An interrupted study keeps every finished chunk.

``--resume`` checks, before any work, that the unfinished study is the same study and that
every part on disk is one the journal records, byte for byte, with the points the study
draws; a part that is not is refused by name. A recorded part that is missing is computed
again. The complete study's ``study.json`` keeps each part's row count and checksum and
those of ``samples.parquet``. Every failure to write names the file.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from waveabsorb.robust.sampling import Chunk

STUDY = "study.json"
PARTS = "parts"
SAMPLES = "samples.parquet"
JOURNAL = "journal.jsonl"
REPLACED = ".waveabsorb-replaced-parts"
"""An unfinished study that ``force`` replaces waits here until the new study is complete."""
WRITTEN_BY = "waveabsorb robust"
_PART = re.compile(r"^part-(\d{6})\.parquet$")
_SHA256 = re.compile(r"^[0-9a-f]{64}$")
Writer = Callable[[Path, Mapping[str, bytes]], list[str]]


def code_version() -> str:
    """The installed waveabsorb's version (results of two versions are not mixed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("waveabsorb")
    except PackageNotFoundError:
        return "unknown"


def fingerprint(description: dict) -> str:
    """A stable hash of a campaign's description (its JSON with sorted keys)."""
    text = json.dumps(description, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass
class Study:
    """A study folder opened for one run (:func:`open_study`)."""

    folder: Path
    record: dict
    chunks: Sequence[Chunk]
    columns: list[str]
    fresh: bool
    complete: dict | None = None
    finished: dict[int, dict] = field(default_factory=dict)
    created_folder: bool = False
    replaced: bool = False
    written: int = 0

    @property
    def parts(self) -> Path:
        return self.folder / PARTS


def _read_json(path: Path) -> dict | None:
    """The record at ``path``; ``None`` if it is not one this program wrote."""
    try:
        data = json.loads(path.read_text("utf-8"))
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    except ValueError:  # not JSON, not UTF-8: not our record
        return None
    ok = isinstance(data, dict) and data.get("written_by") == WRITTEN_BY
    return data if ok and isinstance(data.get("fingerprint"), str) else None


def open_study(
    folder: Path, description: dict, chunks: Sequence[Chunk], columns: list[str], *,
    resume: bool, force: bool,
) -> Study:  # fmt: skip
    """Inspect ``folder`` for a run, writing nothing; on ``resume``, check every part.

    Raises
    ------
    ValueError
        ``resume`` where there is nothing to resume, another study, or a part or record
        that is not what this study wrote (named); an unfinished study without either flag.
    FileExistsError
        A complete study there, without ``resume`` or ``force``.
    """
    key = fingerprint(description)
    record = {"written_by": WRITTEN_BY, "version": code_version(), "fingerprint": key,
              "description": description, "chunks": len(chunks),
              "rows": [int(c.values.shape[0]) for c in chunks]}  # fmt: skip
    study = Study(folder, record, chunks, columns, fresh=not resume)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{folder} exists and is not a folder")
    top, partial = folder / STUDY, folder / PARTS / STUDY
    complete = _read_json(top) if top.is_file() else None
    unfinished = _read_json(partial) if partial.is_file() else None
    if not resume:
        if unfinished is not None and not force:
            raise ValueError(
                f"{folder / PARTS} holds an unfinished study: --resume continues it, --force "
                "replaces it"
            )
        if (top.exists() or (folder / PARTS).exists()) and not force:
            raise FileExistsError(17, "exists", str(top if top.exists() else folder / PARTS))
        return study
    if complete is not None and complete["fingerprint"] == key and "samples" in complete:
        _verify_samples(folder, complete)
        study.complete = complete
        return study
    if unfinished is not None and unfinished["fingerprint"] == key:
        study.finished = _verified_parts(study)
        return study
    other = unfinished or complete
    if other is not None:
        versions = f"written by waveabsorb {other.get('version')}, this is {record['version']}"
        raise ValueError(
            f"resume: {folder} holds a different study (its design, parameters, method, "
            f"seed or chunking differ, or it was {versions}); use another folder"
        )
    if top.exists() or (folder / PARTS).exists():
        raise ValueError(
            f"resume: {folder} holds a study this waveabsorb cannot resume (it has no record "
            "of its parts): start it again with --force"
        )
    raise ValueError(f"resume: {folder} holds no campaign to resume")


def _verify_samples(folder: Path, complete: dict) -> None:
    path, entry = folder / SAMPLES, complete.get("samples")
    digest = hashlib.sha256(_read(path)).hexdigest()
    if not isinstance(entry, dict) or digest != entry.get("sha256"):
        raise ValueError(
            f"resume: {path} is not the file this study wrote (its checksum differs from "
            f"{folder / STUDY}'s): start the study again with --force"
        )


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise ValueError(f"resume: {path} cannot be read ({exc.strerror or exc})") from None


def _journal(study: Study) -> dict[int, dict]:
    """Part index → its journal entry (the last one for a part computed twice)."""
    path = study.parts / JOURNAL
    if not path.exists():
        return {}
    # The text after the last newline is empty, or a line a kill cut short (no part yet).
    lines = _read(path).decode("utf-8", errors="replace").split("\n")[:-1]
    rows = study.record["rows"]
    entries = {}
    for number, line in enumerate(lines, 1):
        try:
            entry = json.loads(line)
            index, count, digest = entry["part"], entry["rows"], entry["sha256"]
            ok = type(index) is int and type(count) is int and _SHA256.match(str(digest))
            ok = ok and 0 <= index < len(rows) and count == rows[index]
        except (ValueError, TypeError, KeyError):
            ok = False
        if not ok:
            raise ValueError(
                f"resume: {path} line {number} is not a part of this study: the record is "
                "damaged; start again with --force"
            )
        entries[index] = entry
    return entries


def _verified_parts(study: Study) -> dict[int, dict]:
    """The parts on disk, each checked against the journal and the study's points."""
    entries = _journal(study)
    finished = {}
    for path in sorted(study.parts.iterdir()):
        name = path.name
        if not (name.startswith("part-") and name.endswith(".parquet")):
            continue
        match = _PART.match(name)
        index = int(match.group(1)) if match else -1
        if index not in entries:
            raise ValueError(
                f"resume: {path} is not a part this study wrote (its journal does not record "
                "it): remove it, or start again with --force"
            )
        data = _read_part(path, entries[index]["sha256"])
        _check_part(_table(data, path), study.chunks[index], study, path)
        finished[index] = entries[index]
    return finished


def _read_part(path: Path, digest: str) -> bytes:
    data = _read(path)
    if hashlib.sha256(data).hexdigest() != digest:
        raise ValueError(
            f"resume: {path} is not the part this study wrote (its checksum differs from the "
            "journal's): it was changed or damaged; remove it to compute it again"
        )
    return data


def _table(data: bytes, path: Path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:  # one file, read here and now: pq.read_table's dataset scanner leaves work on
        # pyarrow's thread pools that can abort the interpreter at exit (apache/arrow#33975)
        return pq.ParquetFile(pa.BufferReader(data)).read(use_threads=False)
    except Exception:  # pyarrow's errors are many; any of them means the same here
        raise ValueError(f"resume: {path} is not a readable Parquet file") from None


def _check_part(table, chunk: Chunk, study: Study, path: Path) -> None:
    names = study.record["description"]["names"]
    problem = None
    if table.column_names != study.columns:
        problem = "its columns are not the study's"
    elif table.num_rows != chunk.values.shape[0]:
        problem = f"it has {table.num_rows} rows, the chunk {chunk.values.shape[0]}"
    else:
        sample = table.column("sample").to_numpy(zero_copy_only=False)
        values = np.column_stack([table.column(n).to_numpy(zero_copy_only=False) for n in names])
        expected = np.arange(chunk.first, chunk.first + chunk.values.shape[0])
        if not np.array_equal(sample, expected) or not np.array_equal(values, chunk.values):
            problem = "its samples are not the points this study draws"
    if problem:
        raise ValueError(f"resume: {path} is not a part of this study ({problem})")


def begin(study: Study) -> None:
    """Make the folder ready for the chunks: the unfinished study's record (fresh), or the
    leftovers of a kill cleared (resume)."""
    folder, parts = study.folder, study.parts
    if study.fresh:
        study.created_folder = not folder.exists()
        _named(lambda: folder.mkdir(parents=True, exist_ok=True), folder)
        if parts.exists():  # another study's unfinished chunks, replaced by force
            _named(lambda: shutil.rmtree(folder / REPLACED, ignore_errors=True), folder)
            _named(lambda: os.replace(parts, folder / REPLACED), parts)
            study.replaced = True
        _named(parts.mkdir, parts)
        _write_file(parts / STUDY, (json.dumps(study.record, indent=1) + "\n").encode())
    else:
        for stale in parts.glob(".part-*.tmp"):
            stale.unlink(missing_ok=True)
        journal = parts / JOURNAL
        text = journal.read_bytes() if journal.exists() else b""
        if text and not text.endswith(b"\n"):  # a line a kill cut short: its part is not in
            _named(lambda: os.truncate(journal, text.rfind(b"\n") + 1), journal)


def write_part(study: Study, index: int, columns: dict[str, np.ndarray]) -> Path:
    """Write one chunk's results: its journal line first, then the part under its name."""
    data = _parquet({k: np.asarray(v) for k, v in columns.items()})
    target = study.parts / f"part-{index:06d}.parquet"
    temporary = study.parts / f".{target.name}.tmp"
    _write_file(temporary, data, target)
    entry = {"part": index, "rows": len(columns["sample"]),
             "sha256": hashlib.sha256(data).hexdigest()}  # fmt: skip
    try:
        _append(study.parts / JOURNAL, json.dumps(entry) + "\n")
        _named(lambda: os.replace(temporary, target), target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    study.finished[index] = entry
    study.written += 1
    return target


def abandon(study: Study, *, everything: bool = False) -> None:
    """After a failure: a fresh study that wrote no chunk (or, with ``everything``, whose
    chunks are worthless) leaves nothing; an unfinished study it replaced comes back."""
    if not study.fresh or (study.written and not everything):
        return
    folder = study.folder
    shutil.rmtree(study.parts, ignore_errors=True)
    if study.replaced:
        try:
            os.replace(folder / REPLACED, study.parts)
        except OSError:
            pass
    if study.created_folder:
        shutil.rmtree(folder, ignore_errors=True)


def consolidate(study: Study):
    """Every chunk, checked, in sample order: ``(table, parquet bytes)``; the bytes are
    also staged as ``parts/samples.parquet`` (the figures read them from there)."""
    import pyarrow as pa

    tables = []
    for chunk in study.chunks:
        path = study.parts / f"part-{chunk.index:06d}.parquet"
        data = _read_part(path, study.finished[chunk.index]["sha256"])
        table = _table(data, path)
        _check_part(table, chunk, study, path)
        tables.append(table)
    table = pa.concat_tables(tables)
    data = _parquet(table)
    _write_file(study.parts / SAMPLES, data)
    return table, data


def commit(study: Study, data: bytes | None, extra: Mapping[str, bytes], write: Writer | None):
    """The complete study into the folder at once (``write``, default: file by file, each
    atomically); the unfinished one's chunks are removed after. Returns ``extra``'s paths."""
    write = write or _write_each
    files = dict(extra)
    if data is not None:
        record = study.record | {
            "parts": {str(k): study.finished[k] for k in sorted(study.finished)},
            "samples": {"rows": sum(study.record["rows"]),
                        "sha256": hashlib.sha256(data).hexdigest()},
            "figures": sorted(extra),
        }  # fmt: skip
        files = {SAMPLES: data, STUDY: (json.dumps(record, indent=1) + "\n").encode()} | files
    written = write(study.folder, files) if files else []
    if data is not None:
        shutil.rmtree(study.parts, ignore_errors=True)
        shutil.rmtree(study.folder / REPLACED, ignore_errors=True)
    return [path for path, name in zip(written, files, strict=True) if name in extra]


def read_samples(folder: Path):
    """The campaign's table (pyarrow), from ``samples.parquet`` or the finished parts."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if (folder / SAMPLES).exists():
        return pq.ParquetFile(folder / SAMPLES).read(use_threads=False)
    parts = sorted((folder / PARTS).glob("part-*.parquet"))
    tables = [pq.ParquetFile(p).read(use_threads=False) for p in parts]
    return pa.concat_tables(tables).sort_by("sample")


def _parquet(table_or_columns) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = table_or_columns
    if isinstance(table, dict):
        table = pa.table(table)
    buffer = pa.BufferOutputStream()
    pq.write_table(table, buffer)
    return buffer.getvalue().to_pybytes()


def _named(action: Callable[[], object], path: Path):
    """Run ``action``; an ``OSError`` names ``path`` (never a hidden temporary name)."""
    try:
        return action()
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def _write_file(path: Path, data: bytes, name: Path | None = None) -> None:
    """``data`` to ``path`` through a temporary name (``name`` is the path errors give)."""
    shown = name or path
    temporary = path if name is not None else path.with_name(f".{path.name}.tmp")
    try:
        _named(lambda: temporary.write_bytes(data), shown)
        if name is None:
            _named(lambda: os.replace(temporary, path), shown)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def _append(path: Path, line: str) -> None:
    """One line at the end of ``path``; on failure the file is cut back to what it was."""
    data = line.encode("utf-8")
    try:
        descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        try:
            size = os.fstat(descriptor).st_size
            try:
                done = 0
                while done < len(data):
                    done += os.write(descriptor, data[done:])
            except BaseException:
                os.ftruncate(descriptor, size)
                raise
        finally:
            os.close(descriptor)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def _write_each(folder: Path, files: Mapping[str, bytes]) -> list[str]:
    for name, data in files.items():
        _write_file(folder / name, data)
    return [str(folder / name) for name in files]
