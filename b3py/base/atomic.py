"""Atomic file writes: temp file in the same folder, flush, fsync, os.replace.

A crash at any point leaves either the old file or the new one, never a torn mix. The temp file
is hidden and recognisable (``.NAME.b3py-tmp-PID-XXXX``); one left behind by a killed process is
removed by the next save of the same file. A new file gets the user's umask (0644 under 022);
saving over a file keeps its mode (and its group where allowed). Writing through a symlink
replaces the file it points to, not the link.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from b3py.base.errors import WriteError

_PID = re.compile(r"(\d+)-[A-Za-z0-9_]+$")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def pid_alive(pid: int) -> bool:
    """Does a process with this id run (ours or another user's)?"""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def clean_stale(path: Path) -> list[Path]:
    """Remove temp files of ``path`` left by b3py processes that no longer run."""
    gone = []
    prefix = f".{path.name}.b3py-tmp-"  # this file's temp files only (a folder may hold many)
    try:
        entries = [e for e in os.scandir(path.parent) if e.name.startswith(prefix)]
    except OSError:
        return gone
    for e in entries:
        m = _PID.fullmatch(e.name[len(prefix):])
        if m and int(m[1]) != os.getpid() and not pid_alive(int(m[1])):
            try:
                os.unlink(e.path)
                gone.append(Path(e.path))
            except OSError:
                pass
    return gone


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temp file's path in ``path``'s folder, for the caller to write however it writes (a
    text, a trace line by line, a plot); when the block ends, it is fsynced, given the old
    file's mode (a new file: the umask's), and renamed over ``path``. On any error it is
    removed and ``path`` is as it was (an OSError becomes a WriteError naming ``path``)."""
    path = Path(path)
    if path.is_symlink():
        path = Path(os.path.realpath(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(path)
    try:
        old = os.stat(path)
    except FileNotFoundError:
        old = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.b3py-tmp-{os.getpid()}-", suffix="",
                                   dir=path.parent)
        os.close(fd)
    except OSError as e:
        raise WriteError(path, e) from None
    try:
        yield Path(tmp)
        if old is not None:
            os.chmod(tmp, old.st_mode & 0o7777)
            try:
                os.chown(tmp, -1, old.st_gid)
            except OSError:
                pass
        else:
            os.chmod(tmp, 0o666 & ~_umask())
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError) and not isinstance(e, WriteError):
            raise WriteError(path, e) from None  # (a full disk: name the file, one line)
        raise
    try:  # make the rename itself durable
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def write_json(path: str | os.PathLike, data: Any, indent: int | None = 2) -> None:
    """Write JSON atomically; NaN and infinity are refused (they are not JSON)."""
    write_text(path, json.dumps(data, indent=indent, ensure_ascii=False, allow_nan=False) + "\n")
