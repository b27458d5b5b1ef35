"""Writing output files so that a reader never sees one half-written, and so that a command
stopped part-way can take back what it wrote.

`write_atomic` writes to a temporary file and renames it into place. Inside `recording()`, every
temporary file, finished file and created folder is noted in an `Outputs` log, which `Outputs.discard`
removes (the command line calls it when interrupted); files under a folder named in ``keep`` stay
(a sweep's finished chunks, from which a rerun resumes).
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import tempfile
import threading
from pathlib import Path


class OutputsClosed(RuntimeError):
    """A write after `Outputs.discard`: the command was stopped and its outputs taken back."""


class Outputs:
    """The files and folders one command has begun or finished writing."""

    def __init__(self):
        self.lock = threading.Lock()
        self.temporary: set[Path] = set()
        self.written: list[Path] = []
        self.folders: list[Path] = []  # created, parents first
        self.closed = False

    def discard(self, keep=()) -> list[Path]:
        """Remove every temporary file, every finished file not under a folder of `keep`, and every
        created folder left empty; refuse later writes. Returns the files kept."""
        keep = [Path(k).resolve() for k in keep]
        under = lambda p: any(p.resolve().is_relative_to(k) for k in keep)  # noqa: E731
        with self.lock:
            self.closed = True
            for p in self.temporary:
                with contextlib.suppress(OSError):
                    os.remove(p)
            kept = [p for p in self.written if under(p) and p.exists()]
            for p in self.written:
                if not under(p):
                    with contextlib.suppress(OSError):
                        os.remove(p)
            for d in reversed(self.folders):
                if not under(d):
                    with contextlib.suppress(OSError):
                        d.rmdir()  # only if empty: a folder with files from elsewhere stays
        return kept


_CURRENT: contextvars.ContextVar[Outputs | None] = contextvars.ContextVar("drilljax_outputs", default=None)


@contextlib.contextmanager
def recording():
    """Note every file written by `write_atomic` (and folder made by `make_folder`) in the
    `Outputs` this yields, for the block and the threads started in a copy of its context."""
    log = Outputs()
    token = _CURRENT.set(log)
    try:
        yield log
    finally:
        _CURRENT.reset(token)


def make_folder(path: str | Path) -> Path:
    """``mkdir -p`` that notes each folder it creates in the current `Outputs`."""
    path = Path(path)
    log = _CURRENT.get()
    missing = []
    p = path
    while not p.exists():
        missing.append(p)
        p = p.parent
    path.mkdir(parents=True, exist_ok=True)
    if log is not None:
        with log.lock:
            log.folders += reversed(missing)
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str | Path, write) -> None:
    """Call ``write(tmp_path)`` then move the file into place (no half-written output). The file
    gets the permissions a plain ``open(path, "w")`` would give it (``0o666`` less the umask),
    not the owner-only ones of the temporary file."""
    path = Path(path)
    log = _CURRENT.get()
    make_folder(path.parent)
    fd, tmp = tempfile.mkstemp(suffix=path.suffix, dir=path.parent, prefix=".tmp-")
    os.close(fd)
    tmp = Path(tmp)
    if log is not None:
        with log.lock:
            log.temporary.add(tmp)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        if log is None:
            os.replace(tmp, path)
        else:
            with log.lock:
                if log.closed:
                    raise OutputsClosed(f"{path}: not written, the command was stopped")
                os.replace(tmp, path)
                log.temporary.discard(tmp)
                log.written.append(path)
    finally:
        if tmp.exists():
            os.remove(tmp)
            if log is not None:
                with log.lock:
                    log.temporary.discard(tmp)

