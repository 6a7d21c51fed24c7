"""Atomic file writes, shared by solution files (:mod:`memdiff.io`) and checkpoints.

A write to a symbolic link writes through to the file the link points to (followed to the end, as
editors and ``rsync --copy-links`` do), atomically in that file's folder; the link stays as it was.
A write first removes the temporaries that earlier writes of the same target left behind when
they were killed (:func:`remove_stale_temporaries`), never one a live writer may still be using.
"""

from __future__ import annotations

import hashlib
import os
import re
import socket
import stat
import tempfile
import time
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


def write_target(path: Path, what: str) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or for a symbolic link the file it
    points to, followed through every link (it need not exist yet). A ``ValueError`` naming ``what``
    (the argument: ``"path"``, ``"checkpoint"``), the link and its target refuses a link whose
    target's folder does not exist, a loop of links, and a link to a directory."""
    path = Path(path)
    if not os.path.islink(path):
        return path
    target = Path(os.path.realpath(path))
    if os.path.islink(target):  # realpath stops, without an error, where the links go round
        raise ValueError(f"{what}: {str(path)!r} is a symbolic link that leads to no file (a loop of links)")
    if target.is_dir():
        raise ValueError(f"{what}: {str(path)!r} is a symbolic link to the directory {str(target)!r}, not to a file")
    if not target.parent.is_dir():
        raise ValueError(f"{what}: {str(path)!r} is a symbolic link to {str(target)!r}, whose folder does not exist")
    return target


#: a temporary nothing has written to for this long is stale, whoever made it (a temporary of
#: another host, or named without a pid by memdiff before it recorded one)
STALE_SECONDS = 3600.0
#: the characters of the random part of a ``mkstemp`` name, 8 of them
_RANDOM = "[a-z0-9_]{8}"
_HOST: str | None = None


def _host() -> str:
    """This host, as 8 hex digits: of its name and, on Linux, of this process's pid namespace, whose pids
    are the ones ``os.kill`` probes (two containers of one hostname each have their own; a hostname
    may be long, and hold characters a file name should not)."""
    global _HOST
    if _HOST is None:
        try:
            namespace = os.readlink("/proc/self/ns/pid")
        except (OSError, AttributeError):
            namespace = ""
        key = f"{socket.gethostname()}\0{namespace}".encode("utf-8", "surrogatepass")
        _HOST = hashlib.sha256(key).hexdigest()[:8]
    return _HOST


def _prefix(name: str) -> str:
    """The start of the name of a temporary of the target ``name``: ``".NAME.HOST-PID."``, then ``mkstemp``'s
    8 random characters and ``".tmp"``. Who wrote it, and whether that process still lives, can be read
    from the name; a name that would exceed 255 bytes drops the host and pid (as memdiff named them before)."""
    prefix = f".{name}.{_host()}-{os.getpid()}."
    return prefix if len(os.fsencode(prefix)) + 12 <= 255 else f".{name}."


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (a zombie, or another user's, counts as alive).
    Outside POSIX there is no harmless probe (``os.kill`` ends the process on Windows): alive."""
    if os.name != "posix" or pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):  # PermissionError: it exists, and is someone else's
        return True
    return True


def remove_stale_temporaries(path: Path) -> list[str]:
    """Remove the temporaries of ``path`` that a killed write left in its folder; the names removed.

    A temporary of ``path`` is named ``".NAME.HOST-PID.XXXXXXXX.tmp"`` (or, before memdiff recorded who
    made it, ``".NAME.XXXXXXXX.tmp"``), so those of other targets, e.g. of ``NAME.bak``, never match.
    It is stale, and removed, when its writer is dead: it was made on this host by a process that no
    longer exists; or when nothing has written to it for :data:`STALE_SECONDS` (a temporary of another
    host sharing the folder, or one named without a pid). So a live writer's temporary, of this
    process or another, of this host or another, is never removed: it is of a live pid, or fresh (a
    writer writes its temporary from start to end, then renames it). Only regular files are removed;
    a failure to remove one (another writer removed it first, no permission) is ignored: cleaning
    never makes a write fail.
    """
    folder = path.parent if str(path.parent) else Path(".")
    pattern = re.compile(re.escape(f".{path.name}.") + rf"(?:([0-9a-f]{{8}})-([0-9]{{1,10}})\.)?{_RANDOM}\.tmp")
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        match = pattern.fullmatch(entry.name)
        if match is None:
            continue
        try:
            info = entry.stat(follow_symlinks=False)
            if not stat.S_ISREG(info.st_mode):
                continue
            host, pid = match.groups()
            dead = pid is not None and host == _host() and not _alive(int(pid))
            if dead or now - info.st_mtime > STALE_SECONDS:
                os.unlink(entry.path)
                removed.append(entry.name)
        except OSError:
            continue
    return removed


def atomic_write(path: Path, write: Callable[[str], None], *, what: str, previous: str) -> None:
    """Write ``path`` all at once or not at all.

    ``write(tmp)`` fills a temporary file in the same folder; it is fsync'ed and then
    ``os.replace``d over ``path``, with the mode a new file gets from ``open``, ``0o666 & ~umask``
    (``mkstemp`` creates it 0o600). On any failure the temporary file is removed and ``path``
    is left as it was; an ``OSError`` (a full disk, a folder that cannot be written) is
    re-raised naming the file: ``"<what>: could not write '<path>' (<reason>); the
    <previous>, if any, is unchanged"``.

    A symbolic link ``path`` is written through: the file it points to is replaced, in its own
    folder, and the link kept (:func:`write_target`, whose ``ValueError`` refuses a link into a
    missing folder or a loop). Before writing, the stale temporaries of the same file are removed
    (:func:`remove_stale_temporaries`).
    """
    target = write_target(path, what)
    folder = target.parent if str(target.parent) else Path(".")
    remove_stale_temporaries(target)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=_prefix(target.name), suffix=".tmp", dir=folder)
        os.close(fd)
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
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
