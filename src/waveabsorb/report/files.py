"""File output that never leaves a half-written file and never overwrites silently."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def write_atomic(path: str | Path, data: str | bytes, *, force: bool = False) -> Path:
    """Write ``data`` to ``path`` through a temporary file and an atomic rename.

    Raises
    ------
    FileExistsError
        If ``path`` exists and ``force`` is false.
    ValueError
        If ``path`` is a folder.
    """
    target = Path(path)
    if target.is_dir():
        raise ValueError(f"{target} is a folder, not a file name")
    if target.exists() and not force:
        raise FileExistsError(errno.EEXIST, "exists", str(target))
    target.parent.mkdir(parents=True, exist_ok=True)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    handle, temporary = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"
    )
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(payload)
        # mkstemp creates 0600; give the file the mode a plain open() would (or keep the
        # mode of the file it replaces).
        mode = target.stat().st_mode & 0o777 if target.exists() else 0o666 & ~_umask()
        os.chmod(temporary, mode)
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return target


def check_outputs(folder: str | Path, names, force: bool) -> None:
    """Refuse early (before any work) when an output would replace a file without ``force``,
    or when ``folder`` exists and is not a folder.

    Raises
    ------
    FileExistsError
        A file named in ``names`` exists in ``folder`` and ``force`` is false.
    ValueError
        ``folder`` is not a folder.
    """
    target = Path(folder)
    if target.exists() and not target.is_dir():
        raise ValueError(f"{target} exists and is not a folder")
    if not force:
        existing = [name for name in names if (target / name).exists()]
        if existing:
            raise FileExistsError(errno.EEXIST, "exists", str(target / existing[0]))


def write_outputs(folder: str | Path, files: dict[str, bytes | str], force: bool) -> list[str]:
    """Write several files into ``folder``, each atomically; refuse (before writing any) if
    one exists and ``force`` is false. Returns the paths written."""
    check_outputs(folder, files, force)
    target = Path(folder)
    return [str(write_atomic(target / name, data, force=True)) for name, data in files.items()]
