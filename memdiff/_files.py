"""Atomic file writes, shared by solution files (:mod:`memdiff.io`) and checkpoints."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

#: where Linux (>= 4.7) reports a process's umask without changing it
PROC_STATUS = "/proc/self/status"
_umask_at_import: int | None = None


def _umask() -> int:
    """The process's umask, read without changing it where the system allows.

    ``os.umask`` can only be read by setting it (``old = os.umask(0); os.umask(old)``), and
    between the two calls another thread creating a file would get mode 0o666. So: the
    ``Umask:`` line of /proc/self/status, read at each write (a program that changes its umask
    later is honoured); elsewhere the set-and-restore, done once and remembered (at the first
    write, not at import, so that importing memdiff never touches the umask).
    """
    global _umask_at_import
    try:
        with open(PROC_STATUS) as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    if _umask_at_import is None:
        _umask_at_import = os.umask(0o022)  # 0o022, not 0: a file made meanwhile is at worst 0o644
        os.umask(_umask_at_import)
    return _umask_at_import


def atomic_write(path: Path, write: Callable[[str], None], *, what: str, previous: str) -> None:
    """Write ``path`` all at once or not at all.

    ``write(tmp)`` fills a temporary file in the same folder; it is fsync'ed and then
    ``os.replace``d over ``path``, with the mode a new file gets from ``open``, ``0o666 & ~umask``
    (``mkstemp`` creates it 0o600). On any failure the temporary file is removed and ``path``
    is left as it was; an ``OSError`` (a full disk, a folder that cannot be written) is
    re-raised naming the file: ``"<what>: could not write '<path>' (<reason>); the
    <previous>, if any, is unchanged"``.
    """
    folder = path.parent if str(path.parent) else Path(".")
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
        os.close(fd)
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        _discard(tmp)
        raise OSError(exc.errno, f"{what}: could not write {str(path)!r} ({exc.strerror or exc}); "
                                 f"the {previous}, if any, is unchanged") from exc
    except BaseException:
        _discard(tmp)
        raise


def _discard(tmp) -> None:
    if tmp is not None and os.path.exists(tmp):
        os.unlink(tmp)
