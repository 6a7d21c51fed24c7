r"""Tracked grains from a CSV file: one row per sighting, read into a (time × grain) array.

The format is what tracking software writes: a header row, then one row per grain seen at a time,

.. code-block:: text

    grain,t,z
    17,0.0,-0.00412
    17,0.25,-0.00398
    ...

with the grain's id, the time and its axial position (other columns are ignored; the names are
chosen with ``columns``). Rows may come in any order.

**The tagging convention.** The earliest time in the file is the tagging time :math:`t_0`, and
every grain must have a row there: its start :math:`x_{0,j}`. Each later time is one observation,
and a grain not seen at it (buried in the bed, out of the camera's view) simply has no row; it
becomes NaN in :attr:`Tracks.x`. A grain without a row at :math:`t_0` is an error (not dropped):
its displacements :math:`x_j(t) - x_{0,j}` have no origin, and dropping it silently would bias the
moments towards the grains that happened to be seen at the start. The displacements are then

.. math::

    d_j(t_i) = x_j(t_i) - x_{0,j},\qquad t_i - t_0 > 0,

and :meth:`Tracks.moments` gives their MSD and non-Gaussian parameter with errors
(:func:`memdiff.analysis.displacement_moments`), which :func:`memdiff.fit.compare` fits.

Every refusal is a one-line :class:`ValueError` naming the file and the column or the 1-based
line of the file it is about (missing columns list the header found).
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _validate

__all__ = ["COLUMNS", "Tracks", "read_tracks", "write_tracks"]

#: the roles of the columns, in the order ``columns`` names them
COLUMNS = ("grain", "t", "z")


@dataclass(frozen=True, eq=False)
class Tracks:
    r"""Positions of tagged grains at the observation times after tagging.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        The distinct observation times after the tagging time, measured from it:
        :math:`t_i - t_0 > 0`, strictly increasing.
    x : ndarray, shape (n_t, n_grains)
        Positions at those times; NaN where a grain was not seen.
    x0 : ndarray, shape (n_grains,)
        Each grain's position at :math:`t_0` (its start).
    grains : tuple of str
        The grain ids as written in the file, in the order of the columns of ``x``: sorted as
        integers when every id is one, else as text.
    t0 : float
        The tagging time: the earliest time in the file.
    source : pathlib.Path or None
        The file read.

    All arrays are read-only.
    """

    t: np.ndarray
    x: np.ndarray
    x0: np.ndarray
    grains: tuple[str, ...]
    t0: float
    source: Path | None = None

    @property
    def n_grains(self) -> int:
        """Number of tagged grains (columns of ``x``)."""
        return self.x.shape[1]

    @property
    def n_seen(self) -> np.ndarray:
        """Grains seen at each time, shape (n_t,)."""
        return np.count_nonzero(~np.isnan(self.x), axis=1)

    def moments(self, covariance: bool = True):
        r"""MSD, α₂ and their errors at the times ``t`` over the grains seen at each,

        .. math::

            \mathrm{MSD}(t_i) = \overline{d^2},\qquad
            \alpha_2(t_i) = \frac{\overline{d^4}}{3\,\overline{d^2}^2} - 1,\qquad d = x(t_i) - x_0,

        :func:`memdiff.analysis.displacement_moments` with the joint covariance across times
        (``covariance=True``, the default here: what :func:`memdiff.fit.fit_moments` needs).
        """
        from .analysis.displacements import displacement_moments

        return displacement_moments(self.x, self.x0, covariance=covariance)


def _roles(columns) -> dict[str, str]:
    """``columns`` as ``{role: header name}``, checked: three distinct non-empty names."""
    if isinstance(columns, str) or len(tuple(columns)) != len(COLUMNS):
        raise ValueError(f"columns must name {len(COLUMNS)} columns, for {', '.join(COLUMNS)}, got {columns!r}")
    names = [c.strip() if isinstance(c, str) else c for c in columns]
    for role, name in zip(COLUMNS, names):
        if not isinstance(name, str) or not name:
            raise ValueError(f"columns: the name for {role!r} must be a non-empty string, got {name!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"columns must name {len(COLUMNS)} different columns, got {tuple(names)!r}")
    return dict(zip(COLUMNS, names))


def _grain_order(ids: list[str]) -> list[str]:
    try:
        return sorted(ids, key=int)
    except ValueError:
        return sorted(ids)


def read_tracks(path, *, columns=COLUMNS) -> Tracks:
    r"""Read tracked grains from a CSV file (module docstring: format and tagging convention).

    Parameters
    ----------
    path : str or os.PathLike
        A comma-separated text file (UTF-8) with a header row; blank lines are skipped.
    columns : sequence of 3 str
        The header names of the grain id, the time and the position, in that order (default
        ``("grain", "t", "z")``). Names are matched exactly, after stripping spaces.

    Returns
    -------
    Tracks
        ``t`` the times after the tagging time :math:`t_0` (the earliest in the file), measured
        from it, shape (n_t,); ``x`` shape (n_t, n_grains) with NaN where a grain was not seen;
        ``x0`` the positions at :math:`t_0`.

    Raises
    ------
    FileNotFoundError, IsADirectoryError
        No file at ``path``.
    ValueError
        One line naming the column or the line of the file: an empty file or one without data
        rows; a column missing from the header (the header found is listed); a row with another
        number of fields than the header; an empty grain id; a time or position that is not a
        number, or not finite; two rows for the same grain and time; a grain without a row at
        :math:`t_0`; a single grain; fewer than 2 times after :math:`t_0`; fewer than 2 grains
        seen at some time (the time is named).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = tempfile.TemporaryDirectory()
    >>> path = pathlib.Path(folder.name) / "tracks.csv"
    >>> _ = path.write_text("grain,t,z\na,0,0.0\nb,0,1.0\na,1,0.5\nb,1,0.5\nb,2,2.0\na,2,-1.0\n")
    >>> tracks = read_tracks(path)
    >>> tracks.t, tracks.x0, tracks.grains
    (array([1., 2.]), array([0., 1.]), ('a', 'b'))
    >>> tracks.x
    array([[ 0.5,  0.5],
           [-1. ,  2. ]])
    >>> folder.cleanup()
    """
    roles = _roles(columns)
    path = Path(path)
    name = str(path)
    if path.is_dir():
        raise IsADirectoryError(f"{name!r} is a directory, not a tracks file")
    if not path.exists():
        raise FileNotFoundError(f"no file at {name!r}")
    header, rows = _read_rows(path, roles)
    ids, times_text, lines = rows["grain"], rows["t"], rows["line"]
    t_all = _numbers(name, rows["t"], lines, roles["t"])
    z_all = _numbers(name, rows["z"], lines, roles["z"])
    lines = np.asarray(lines)

    times, t_idx = np.unique(t_all, return_inverse=True)
    order = _grain_order(list(dict.fromkeys(ids)))
    column = {g: j for j, g in enumerate(order)}
    g_idx = np.fromiter((column[g] for g in ids), dtype=np.intp, count=len(ids))
    n_times, n_grains = times.size, len(order)

    key = g_idx * n_times + t_idx
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    if first.size < key.size:
        repeat = np.ones(key.size, dtype=bool)
        repeat[first] = False
        i = int(np.flatnonzero(repeat)[0])  # the earliest row that repeats an earlier one
        j = int(first[inverse[i]])
        raise ValueError(f"{name}: lines {lines[j]} and {lines[i]} both give grain {ids[i]!r} at "
                         f"{roles['t']} = {times_text[i].strip()}; each grain has at most one row per time")

    x_all = np.full((n_times, n_grains), np.nan)
    x_all[t_idx, g_idx] = z_all
    t0 = float(times[0])
    unstarted = np.isnan(x_all[0])
    if np.any(unstarted):
        _, first_row = np.unique(g_idx, return_index=True)  # each grain's first row, by column
        rows_of = first_row[unstarted]
        i = int(rows_of.min())
        others = int(unstarted.sum()) - 1
        tail = f" ({others} other grain{'s' if others != 1 else ''} lack{'s' if others == 1 else ''} one too)" \
            if others else ""
        raise ValueError(f"{name}: grain {ids[i]!r} has no row at the tagging time {roles['t']} = {t0!r} (the "
                         f"earliest time in the file, where every grain needs its start); its first row is line "
                         f"{lines[i]}{tail}")
    if n_grains < 2:
        raise ValueError(f"{name}: the file holds a single grain ({order[0]!r}); the moments need at least 2 grains")
    if n_times - 1 < 2:
        after = "no time" if n_times == 1 else f"one time ({roles['t']} = {float(times[1])!r})"
        raise ValueError(f"{name}: the file holds {after} after the tagging time {roles['t']} = {t0!r}; at least 2 "
                         "are needed")
    seen = np.count_nonzero(~np.isnan(x_all[1:]), axis=1)
    if np.any(seen < 2):
        j = int(np.flatnonzero(seen < 2)[0]) + 1
        line = int(lines[np.flatnonzero(t_idx == j)[0]])
        raise ValueError(f"{name}: at {roles['t']} = {float(times[j])!r} only 1 grain is seen (line {line}); every time after "
                         "the tagging time needs at least 2")
    t = times[1:] - t0
    if np.any(np.diff(t) <= 0) or t[0] <= 0:
        raise ValueError(f"{name}: the times {times[1:].tolist()!r} cannot be told apart once the tagging time "
                         f"{t0!r} is subtracted (too close for double precision)")
    x, x0 = x_all[1:], x_all[0].copy()
    for a in (t, x, x0):
        a.setflags(write=False)
    return Tracks(t=t, x=x, x0=x0, grains=tuple(order), t0=t0, source=path)


def _read_rows(path: Path, roles: dict[str, str]):
    """The header (stripped names) and, per role, the text of each data row with its line number."""
    name = str(path)
    header = None
    rows = {role: [] for role in (*COLUMNS, "line")}
    line = 0
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            for row in reader:
                line = reader.line_num
                if not any(field.strip() for field in row):
                    continue
                if header is None:
                    header = [field.strip() for field in row]
                    where = _locate(name, header, roles, line)
                    continue
                if len(row) != len(header):
                    raise ValueError(f"{name}: line {line} has {len(row)} field{'s' if len(row) != 1 else ''}, the "
                                     f"header has {len(header)}")
                grain = row[where["grain"]].strip()
                if not grain:
                    raise ValueError(f"{name}: line {line}, column {roles['grain']!r}: the grain id is empty")
                rows["grain"].append(grain)
                rows["t"].append(row[where["t"]])
                rows["z"].append(row[where["z"]])
                rows["line"].append(line)
    except UnicodeDecodeError:  # decoded by blocks: find the line
        bad = next(i for i, raw in enumerate(path.read_bytes().split(b"\n"), 1) if not _decodes(raw))
        raise ValueError(f"{name}: line {bad}: not UTF-8 text (a binary file?)") from None
    except csv.Error as exc:
        raise ValueError(f"{name}: line {line + 1}: not readable as CSV ({exc})") from None
    if header is None:
        raise ValueError(f"{name}: the file is empty (no header row)")
    if not rows["line"]:
        raise ValueError(f"{name}: the file has a header but no data rows")
    return header, rows


def _decodes(raw: bytes) -> bool:
    try:
        raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return False
    return True


def _locate(name: str, header: list[str], roles: dict[str, str], line: int) -> dict[str, int]:
    """The field index of each role's column in the header (line ``line``)."""
    where = {}
    for role, col in roles.items():
        hits = [i for i, h in enumerate(header) if h == col]
        if not hits:
            found = ", ".join(repr(h) for h in header)
            raise ValueError(f"{name}: no column {col!r} (the {role} column) in the header (line {line}), which has "
                             f"{found}")
        if len(hits) > 1:
            raise ValueError(f"{name}: the header (line {line}) has {len(hits)} columns named {col!r} (fields "
                             f"{', '.join(str(i + 1) for i in hits)})")
        where[role] = hits[0]
    return where


def _numbers(name: str, texts: list[str], lines: list[int], col: str) -> np.ndarray:
    """The column's texts as finite floats; the first that is not one names its line."""
    out = np.empty(len(texts))
    for i, text in enumerate(texts):
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"{name}: line {lines[i]}, column {col!r}: not a number: {text.strip()!r}") from None
        if not math.isfinite(value):
            raise ValueError(f"{name}: line {lines[i]}, column {col!r}: must be a finite number, got {text.strip()!r}")
        out[i] = value
    return out


def write_tracks(path, t, x, x0, *, t0=0.0, grains=None, columns=COLUMNS) -> Path:
    r"""Write tracked grains in the format :func:`read_tracks` reads (written atomically).

    The rows are the n_grains starts at :math:`t_0`, then, time by time, the grains seen
    (non-NaN in ``x``) at :math:`t_0 + t_i`. Numbers are written in full precision (shortest
    round-trip repr), so ``read_tracks(write_tracks(path, t, x, x0))`` gives ``t``, ``x`` and
    ``x0`` back exactly when ``t0 = 0`` (otherwise to the rounding of :math:`(t_0 + t_i) - t_0`).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (its folder must exist).
    t : array_like, shape (n_t,)
        Observation times after tagging, measured from :math:`t_0`: strictly increasing, > 0.
    x : array_like, shape (n_t, n_grains)
        Positions; NaN where a grain was not seen (no row is written).
    x0 : array_like, shape (n_grains,)
        Positions at :math:`t_0`, finite.
    t0 : float
        The tagging time (default 0).
    grains : sequence, optional
        Grain ids (written with ``str``), distinct; default 0, 1, ..., n_grains - 1.
    columns : sequence of 3 str
        Header names for the grain id, the time and the position.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    roles = _roles(columns)
    t = _validate.nonnegative_times("t", t, ndim=(1,), increasing="strictly")
    if t.size == 0 or not t[0] > 0:
        raise ValueError(f"t must hold times after t0, all > 0, got {t.tolist()!r}")
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[0] != t.size:
        raise ValueError(f"x must have shape (n_t, n_grains) = ({t.size}, n_grains), got {x.shape}")
    if np.any(np.isinf(x)):
        raise ValueError("x must not contain inf (NaN marks a grain not seen)")
    x0 = _validate.real_array("x0", x0, ndim=(1,))
    if x0.shape != (x.shape[1],):
        raise ValueError(f"x0 must have n_grains = {x.shape[1]} values, got shape {x0.shape}")
    t0 = _validate.real_scalar("t0", t0)
    ids = [str(g) for g in (range(x.shape[1]) if grains is None else grains)]
    if len(ids) != x.shape[1] or len(set(ids)) != len(ids) or not all(g.strip() == g and g for g in ids):
        raise ValueError(f"grains must be {x.shape[1]} distinct non-empty ids without surrounding spaces")
    path = Path(path)
    _validate.existing_folder("path", path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow([roles[r] for r in COLUMNS])
            start = repr(t0)
            w.writerows((g, start, repr(z)) for g, z in zip(ids, x0.tolist()))
            for ti, row in zip((t0 + t).tolist(), x.tolist()):
                w.writerows((ids[j], repr(ti), repr(z)) for j, z in enumerate(row) if z == z)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
