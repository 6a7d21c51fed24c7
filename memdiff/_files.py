"""Atomic file writes, shared by solution files (:mod:`memdiff.io`) and checkpoints."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def atomic_write(path: Path, write: Callable[[str], None], *, what: str, previous: str) -> None:
    """Write ``path`` all at once or not at all.

    ``write(tmp)`` fills a temporary file in the same folder; it is fsync'ed and then
    ``os.replace``d over ``path``. On any failure the temporary file is removed and ``path``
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
