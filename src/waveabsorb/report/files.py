"""File output that is all or nothing and never touches a file it did not write.

* One file (:func:`write_atomic`): written to a temporary name beside the target and
  renamed over it, so a reader sees the old file or the new one, never half of one.
* Several files into a folder (:func:`write_outputs`): all are staged in a hidden folder
  inside the target folder first; only when every one is written are they moved into
  place. If anything fails or the process is interrupted before that, nothing new is left
  and nothing the user had is changed.
* A folder records what waveabsorb wrote into it (:data:`MANIFEST`, with each file's
  SHA-256): those files, unchanged since, may be refreshed without ``force`` (running the
  same command twice just works); a file waveabsorb did not write, or one changed since,
  is replaced only with ``force``, and only at the end.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

MANIFEST = ".waveabsorb-manifest.json"
"""The record, in an output folder, of the files waveabsorb wrote there."""
COMMIT_HOOKS: list = []
"""Called (no arguments) when files start moving into place: from then on the outputs are
complete, so a caller (the command line) defers interrupts instead of reporting failure."""


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def _new_file_mode() -> int:
    # mkstemp creates 0600; a written file gets the mode a plain open() would give it.
    return 0o666 & ~_umask()


def _encode(data: str | bytes) -> bytes:
    return data.encode("utf-8") if isinstance(data, str) else data


def _check_path(path: str | Path, what: str) -> Path:
    if str(path).strip() == "":
        raise ValueError(f"an output {what} must be named (got an empty path)")
    return Path(path)


def blocked_path(path: str | Path) -> str | None:
    """Why ``path`` cannot be created whatever ``force`` says, or ``None``: a folder above it
    that is a file (or a link to nothing, a device), or one that cannot be written.

    Only the folders above ``path`` are examined (``path`` itself is the caller's to judge).
    The message names ``path`` and the folder at fault, e.g. ``cannot write out/a.csv: out
    is a file, not a folder``. Unwritable is what :func:`os.access` says (the superuser may
    write where the permission bits say no; a read-only file system refuses everyone).
    """
    target = Path(path)
    for folder in target.parents:
        if folder.is_symlink() and not folder.exists():
            return f"cannot write {target}: {folder} is a link to nothing, not a folder"
        if not folder.exists():
            continue
        if not folder.is_dir():
            kind = "a file" if folder.is_file() else "a special file"
            return f"cannot write {target}: {folder} is {kind}, not a folder"
        if not os.access(folder, os.W_OK | os.X_OK):
            return f"cannot write {target}: the folder {folder} is not writable"
        return None
    return None


def _unblocked(path: Path) -> None:
    reason = blocked_path(path)
    if reason is not None:
        raise ValueError(reason)


def check_file(path: str | Path, force: bool) -> Path:
    """Refuse early an output file that exists (without ``force``), names a folder, or
    cannot be created (a folder above it is a file or is not writable)."""
    target = _check_path(path, "file")
    _unblocked(target)
    if target.is_dir():
        raise ValueError(f"{target} is a folder, not a file name")
    if target.is_symlink() or (target.exists() and not target.is_file()):
        # A link, a device or a pipe: replacing it would destroy what it is (--force too).
        raise ValueError(f"{target} is a link or a special file, not a regular file: not replaced")
    if target.exists() and not force:
        raise FileExistsError(errno.EEXIST, "exists", str(target))
    return target


def write_atomic(path: str | Path, data: str | bytes, *, force: bool = False) -> Path:
    """Write ``data`` to ``path`` through a temporary file and an atomic rename.

    Parameters
    ----------
    path
        The file to write (its folder is created if needed).
    data
        Text (written as UTF-8) or bytes.
    force
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    FileExistsError
        If ``path`` exists and ``force`` is false.
    ValueError
        If ``path`` is empty or a folder, or a folder above it is a file or not writable
        (:func:`blocked_path`).
    """
    target = check_file(path, force)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(
            dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"
        )
    except OSError as exc:  # name the target, not the hidden temporary file
        _unblocked(target)  # a file put in the way since the check: say so, not "exists"
        raise _named(exc, target) from None
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(_encode(data))
        mode = target.stat().st_mode & 0o777 if target.exists() else _new_file_mode()
        os.chmod(temporary, mode)
        for hook in COMMIT_HOOKS:
            hook()
        os.replace(temporary, target)
    except BaseException as exc:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise _named(exc, target) from None
        raise
    return target


def _named(exc: OSError, target: Path) -> OSError:
    """``exc`` naming ``target``. Never a FileExistsError: that means "pass force" to the
    command line, and whatever went wrong here, force would not have changed it."""
    errno_ = errno.EIO if exc.errno == errno.EEXIST else exc.errno
    return OSError(errno_, exc.strerror or "cannot be written", str(target))


def _digest(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _recorded(folder: Path) -> dict[str, str] | None:
    """Name → SHA-256 of the files waveabsorb wrote into ``folder`` (empty if it wrote none);
    ``None`` if a file of the manifest's name is there but is not waveabsorb's."""
    path = folder / MANIFEST
    if not path.exists() and not path.is_symlink():
        return {}
    try:
        if path.is_symlink() or not path.is_file():
            return None
        data = json.loads(path.read_text("utf-8"))
        files = data["files"]
        if data.get("written_by") != "waveabsorb" or not isinstance(files, dict):
            return None
        return {str(k): str(v) for k, v in files.items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def _check_names(names: Iterable[str]) -> list[str]:
    names = list(names)
    for name in names:
        if not name or Path(name).name != name or name in (".", "..", MANIFEST):
            raise ValueError(f"output file names must be plain names (got {name!r})")
    return names


def check_outputs(folder: str | Path, names: Iterable[str], force: bool) -> None:
    """Refuse early (before any work) an output that would replace a file waveabsorb did not
    write (or that changed since it did) without ``force``, or a ``folder`` that is not one.

    Parameters
    ----------
    folder
        The output folder (it need not exist).
    names
        The files the command will write there.
    force
        Allow replacing any of them.

    Raises
    ------
    FileExistsError
        A file in ``folder`` would be replaced without ``force``.
    ValueError
        ``folder`` is empty, exists and is not a folder, or cannot be written (it, or the
        nearest folder above it that exists, is not writable; a folder above it is a file:
        :func:`blocked_path`).
    """
    target = _check_path(folder, "folder")
    names = _check_names(names)
    if target.is_symlink() and not target.exists():
        raise ValueError(f"{target} is a link to nothing, not a folder")
    if target.exists() and not target.is_dir():
        raise ValueError(f"{target} exists and is not a folder")
    if not target.exists():
        _unblocked(target)
        return
    if not os.access(target, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write into {target}: the folder is not writable")
    for name in [*names, MANIFEST]:
        path = target / name
        if path.is_symlink() or (path.exists() and not path.is_file()):
            raise ValueError(f"{path} is a folder, a link or a special file: not replaced")
    ours = _recorded(target)
    if ours is None:
        raise ValueError(f"{target / MANIFEST} is not waveabsorb's manifest: not replaced")
    if force:
        return
    for name in names:
        path = target / name
        if path.exists() and (name not in ours or _digest(path) != ours[name]):
            raise FileExistsError(errno.EEXIST, "exists", str(path))


def write_outputs(folder: str | Path, files: Mapping[str, bytes | str], force: bool) -> list[str]:
    """Write several files into ``folder``, all or nothing.

    Parameters
    ----------
    folder
        The output folder; created if missing (and removed again if the writing fails).
    files
        File name → content (text is written as UTF-8).
    force
        Replace files that waveabsorb did not write (see :func:`check_outputs`).

    Returns
    -------
    list of str
        The paths written, in the order of ``files``.
    """
    check_outputs(folder, files, force)
    target = Path(folder)
    created = not target.exists()
    try:
        target.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".waveabsorb-staging-", dir=target))
    except OSError as exc:
        check_outputs(folder, files, force)  # something put in the way since: say what
        raise _named(exc, target) from None
    try:
        digests = {}
        for name, data in files.items():
            payload = _encode(data)
            (staging / name).write_bytes(payload)
            os.chmod(staging / name, _new_file_mode())
            digests[name] = hashlib.sha256(payload).hexdigest()
        for hook in COMMIT_HOOKS:
            hook()
        _commit(target, staging, list(files))
        record = (_recorded(target) or {}) | digests
        manifest = json.dumps({"written_by": "waveabsorb", "files": record}, indent=1)
        write_atomic(target / MANIFEST, manifest + "\n", force=True)
    except BaseException as exc:
        shutil.rmtree(staging, ignore_errors=True)
        if created:
            shutil.rmtree(target, ignore_errors=True)
        if isinstance(exc, OSError) and (exc.filename is None or exc.errno == errno.EEXIST):
            raise _named(exc, target) from None
        raise
    shutil.rmtree(staging, ignore_errors=True)
    return [str(target / name) for name in files]


def _commit(target: Path, staging: Path, names: list[str]) -> None:
    """Move the staged files into place; on any failure put back what was there."""
    backups = staging / ".previous"
    backups.mkdir()
    moved: list[str] = []
    try:
        for name in names:
            if (target / name).exists():
                os.replace(target / name, backups / name)
            moved.append(name)
            os.replace(staging / name, target / name)
    except BaseException:
        for name in moved:
            (target / name).unlink(missing_ok=True)
            if (backups / name).exists():
                os.replace(backups / name, target / name)
        raise
