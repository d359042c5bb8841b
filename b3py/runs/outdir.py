"""Output folders of ``b3py trials``: checked before the run, locked while it runs, and holding
exactly one run afterwards.

A run writes ``.b3py-run.json`` (the manifest: every file it wrote) last. The next run into the
same folder removes the files the previous manifest lists that it does not write itself, and never
touches anything else. A non-empty folder without a manifest is someone else's: refused unless
``force``. ``.b3py-lock`` holds the running process's id; a second run is refused while that
process lives.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from b3py.base.atomic import pid_alive, write_json
from b3py.base.errors import ConfigError

MANIFEST = ".b3py-run.json"
LOCK = ".b3py-lock"


def writable_dir(d: Path, what: str, shown: str | None = None) -> None:
    """Make the folder if needed and write (then remove) a probe file in it; ConfigError (exit
    2) naming the path when that fails, before any work starts."""
    shown = shown or str(d)
    try:
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=d, prefix=".b3py-probe-"):
            pass
    except FileExistsError:
        raise ConfigError(f"{what} {shown}: {d} is a file, not a folder") from None
    except OSError as e:
        raise ConfigError(f"{what} {shown}: cannot write there ({e.strerror or e})") from None


class OutputDir:
    """``with OutputDir(path, force) as out:`` checks and locks; ``out.finish(files)`` records."""

    def __init__(self, path: str | os.PathLike, force: bool = False):
        self.path = Path(path)
        self.force = force
        self._locked = False

    def __enter__(self) -> OutputDir:
        writable_dir(self.path, "--out")
        self._lock()
        try:
            self.previous = self._previous()
        except BaseException:
            self._unlock()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self._unlock()

    def _lock(self) -> None:
        lock = self.path / LOCK
        for _ in range(2):
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    pid = int(lock.read_text().strip() or 0)
                except (OSError, ValueError):
                    pid = 0
                if pid > 0 and pid_alive(pid) and pid != os.getpid():
                    raise ConfigError(f"--out {self.path}: another b3py run (process {pid}) is "
                                      f"writing this folder; wait for it or use another --out "
                                      f"(remove {lock} if that process is not b3py)") from None
                try:  # a stale lock of a run that died
                    lock.unlink()
                except FileNotFoundError:
                    pass
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(str(os.getpid()))
            self._locked = True
            return
        raise ConfigError(f"--out {self.path}: cannot take the lock {lock}")

    def _unlock(self) -> None:
        if self._locked:
            try:
                (self.path / LOCK).unlink()
            except FileNotFoundError:
                pass
            self._locked = False

    def _previous(self) -> list[str]:
        """Files of the previous b3py run here; refuse a foreign non-empty folder."""
        man = self.path / MANIFEST
        if man.exists():
            try:
                data = json.loads(man.read_text(encoding="utf-8"))
                files = [f for f in data.get("files", []) if isinstance(f, str)]
            except (OSError, ValueError, AttributeError):
                files = []
            return [f for f in files if _inside(self.path, f)]
        others = [c.name for c in self.path.iterdir()
                  if c.name not in (LOCK,) and not c.name.startswith(".b3py-probe-")]
        if others and not self.force:
            shown = ", ".join(sorted(others)[:5]) + (", …" if len(others) > 5 else "")
            raise ConfigError(f"--out {self.path}: the folder is not empty and was not written "
                              f"by b3py ({shown}); choose an empty or new folder, or add --force "
                              "to write into it (b3py then replaces only its own files)")
        return []

    def record(self, files: list[Path]) -> None:
        """Add files to the manifest now, removing nothing: a run that may be killed (a sweep)
        marks the folder as its own before it writes, so running it again continues there."""
        rel = {str(Path(w).resolve().relative_to(self.path.resolve())) for w in files}
        write_json(self.path / MANIFEST, {"format": "b3py-run", "version": 1,
                                          "files": sorted(set(self.previous) | rel)})

    def finish(self, written: list[Path]) -> None:
        """Remove the previous run's files this run did not write, then record this run's."""
        rel = sorted({str(Path(w).resolve().relative_to(self.path.resolve())) for w in written})
        for old in self.previous:
            if old not in rel:
                try:
                    (self.path / old).unlink()
                except (FileNotFoundError, IsADirectoryError):
                    pass
        for d in sorted({(self.path / r).parent for r in self.previous}, reverse=True):
            if d != self.path and d.is_dir() and not any(d.iterdir()):
                d.rmdir()
        write_json(self.path / MANIFEST, {"format": "b3py-run", "version": 1, "files": rel})


def _inside(base: Path, rel: str) -> bool:
    if os.path.isabs(rel) or ".." in Path(rel).parts:
        return False
    return True
