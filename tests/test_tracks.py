"""memdiff.tracks: tracked grains read from CSV files (round trips, row order, the tagging
convention, and a refusal naming the column or line for every kind of bad file)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

import memdiff
from memdiff.analysis import displacement_moments
from memdiff.tracks import Tracks, read_tracks, write_tracks

#: 5 grains, 3 times after t0; grain 1 is not seen at the 2nd time, grain 4 only at the last
T = np.array([0.5, 1.25, 3.0])
X = np.array([[0.1, -0.2, 0.3, 1.5, np.nan],
              [0.15, np.nan, -0.35, 1.25, np.nan],
              [0.4, -0.1, 0.05, 1.0, 2.5]])
X0 = np.array([0.0, -0.25, 0.25, 1.0, 2.0])


def _write(tmp_path, text, name="tracks.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_round_trip_with_known_arrays(tmp_path):
    path = write_tracks(tmp_path / "t.csv", T, X, X0)
    tracks = read_tracks(path)
    assert isinstance(tracks, Tracks) and tracks.source == path and tracks.t0 == 0.0
    np.testing.assert_array_equal(tracks.t, T)
    np.testing.assert_array_equal(tracks.x, X)  # NaN where NaN, every other value bit for bit
    np.testing.assert_array_equal(tracks.x0, X0)
    assert tracks.grains == ("0", "1", "2", "3", "4") and tracks.n_grains == 5
    np.testing.assert_array_equal(tracks.n_seen, [4, 3, 5])
    # one row per start and per sighting, nothing for the NaNs
    assert len(path.read_text().splitlines()) == 1 + 5 + int(np.isfinite(X).sum())
    for a in (tracks.t, tracks.x, tracks.x0):
        assert not a.flags.writeable


def test_round_trip_with_a_tagging_time_ids_and_column_names(tmp_path):
    ids = ["g-b", "g-a", "g-c", "g-e", "g-d"]
    path = write_tracks(tmp_path / "t.csv", T, X, X0, t0=100.0, grains=ids, columns=("id", "time", "x_mm"))
    assert path.read_text().splitlines()[0] == "id,time,x_mm"
    tracks = read_tracks(path, columns=("id", "time", "x_mm"))
    assert tracks.t0 == 100.0 and tracks.grains == tuple(sorted(ids))  # not integers: sorted as text
    np.testing.assert_allclose(tracks.t, T, rtol=0, atol=1e-13)  # (100 + t) - 100
    order = [ids.index(g) for g in tracks.grains]
    np.testing.assert_array_equal(tracks.x, X[:, order])
    np.testing.assert_array_equal(tracks.x0, X0[order])


def test_unsorted_rows_blank_lines_and_extra_columns_read_the_same(tmp_path):
    lines = write_tracks(tmp_path / "sorted.csv", T, X, X0).read_text().splitlines()
    body = lines[1:]
    random.Random(3).shuffle(body)
    assert body != lines[1:]
    text = " grain , t , z ,note\r\n" + "\r\n".join(f"{row},x" if i % 4 else f"{row},x\r\n" for i, row in enumerate(body))
    shuffled = read_tracks(_write(tmp_path, text + "\r\n\r\n"))
    ref = read_tracks(tmp_path / "sorted.csv")
    for name in ("t", "x", "x0"):
        np.testing.assert_array_equal(getattr(shuffled, name), getattr(ref, name))
    assert shuffled.grains == ref.grains and shuffled.t0 == ref.t0


def test_integer_ids_are_sorted_as_numbers(tmp_path):
    rows = [f"{g},{t},{g * 0.1 + t}" for t in (0, 1, 2) for g in (10, 9, 2, 100)]
    tracks = read_tracks(_write(tmp_path, "grain,t,z\n" + "\n".join(rows) + "\n"))
    assert tracks.grains == ("2", "9", "10", "100")
    np.testing.assert_allclose(tracks.x0, [0.2, 0.9, 1.0, 10.0])
    np.testing.assert_allclose(tracks.x[1], [2.2, 2.9, 3.0, 12.0])


def test_grains_not_seen_are_nan_and_left_out_of_the_moments(tmp_path):
    text = "grain,t,z\na,0,0\nb,0,0\nc,0,0\na,1,1\nb,1,-1\na,2,2\nc,2,4\nb,2,-2\n"
    tracks = read_tracks(_write(tmp_path, text))
    np.testing.assert_array_equal(tracks.x, [[1.0, -1.0, np.nan], [2.0, -2.0, 4.0]])
    m = tracks.moments()
    np.testing.assert_array_equal(m.n, [2, 3])
    np.testing.assert_allclose(m.msd, [1.0, 8.0])  # (1 + 1)/2 and (4 + 4 + 16)/3
    assert m.cov is not None and m.cov.shape == (4, 4)
    assert tracks.moments(covariance=False).cov is None


def test_moments_of_two_state_tracks_are_those_of_the_sample(tmp_path):
    t = np.geomspace(0.1, 10.0, 6)
    grains = memdiff.particles.two_state(400, D=1.0, k=0.9, beta=1 / 9, t=t, L=math.inf, seed=5)
    seen = np.where(grains.mobile, grains.x, np.nan)  # only flowing-layer grains are imaged
    tracks = read_tracks(write_tracks(tmp_path / "two_state.csv", t, seen, grains.x0))
    np.testing.assert_array_equal(tracks.x, seen)
    ours, theirs = tracks.moments(), grains.moments("mobile", covariance=True)
    np.testing.assert_array_equal(ours.n, theirs.n)
    np.testing.assert_allclose(ours.msd, theirs.msd, rtol=1e-14)
    np.testing.assert_allclose(ours.alpha2, theirs.alpha2, rtol=1e-12)
    np.testing.assert_allclose(ours.cov, displacement_moments(seen, grains.x0, covariance=True).cov, rtol=1e-12)


HEAD = "grain,t,z\n"
GOOD = "a,0,0\nb,0,1\na,1,0.5\nb,1,1.5\na,2,1\nb,2,2\n"  # lines 2-7


@pytest.mark.parametrize("text, message", [
    ("", "the file is empty (no header row)"),
    ("\n  \n\n", "the file is empty (no header row)"),
    (HEAD, "the file has a header but no data rows"),
    ("grain,time,z\n" + GOOD, "no column 't' (the t column) in the header (line 1), which has 'grain', 'time', 'z'"),
    ("id,t,z\n" + GOOD, "no column 'grain' (the grain column) in the header (line 1), which has 'id', 't', 'z'"),
    ("grain,t,z,t\n" + GOOD.replace("\n", ",9\n"), "the header (line 1) has 2 columns named 't' (fields 2, 4)"),
    (HEAD + GOOD + "a,abc,1\n", "line 8, column 't': not a number: 'abc'"),
    (HEAD + "a,0,0\nb,0,1\na,nan,0.5\n" + GOOD[12:], "line 4, column 't': must be a finite number, got 'nan'"),
    (HEAD + GOOD + "a,3,inf\n", "line 8, column 'z': must be a finite number, got 'inf'"),
    (HEAD + GOOD + "a,3,-\n", "line 8, column 'z': not a number: '-'"),
    (HEAD + GOOD + "a,3,\n", "line 8, column 'z': not a number: ''"),
    (HEAD + GOOD + "a,3\n", "line 8 has 2 fields, the header has 3"),
    (HEAD + GOOD + " ,3,1\n", "line 8, column 'grain': the grain id is empty"),
    (HEAD + GOOD + "b,1.0,7\n", "lines 5 and 8 both give grain 'b' at t = 1.0; each grain has at most one row per time"),
    (HEAD + GOOD + "c,1,0\nc,2,0\n", "grain 'c' has no row at the tagging time t = 0.0 (the earliest time in the file, "
                                     "where every grain needs its start); its first row is line 8"),
    (HEAD + "d,2,0\n" + GOOD + "c,1,0\n", "grain 'd' has no row at the tagging time t = 0.0 (the earliest time in the "
                                          "file, where every grain needs its start); its first row is line 2 (1 other "
                                          "grain lacks one too)"),
    (HEAD + "a,0,0\na,1,1\na,2,2\n", "the file holds a single grain ('a'); the moments need at least 2 grains"),
    (HEAD + "a,0,0\nb,0,1\n", "the file holds no time after the tagging time t = 0.0; at least 2 are needed"),
    (HEAD + "a,0,0\nb,0,1\na,1,1\nb,1,0\n", "the file holds one time (t = 1.0) after the tagging time t = 0.0; at least "
                                             "2 are needed"),
    (HEAD + GOOD + "a,5,3\n", "at t = 5.0 only 1 grain is seen (line 8); every time after the tagging time needs at "
                              "least 2"),
    (HEAD + "\n\na,0,0\nb,0,1\n\na,x,1\n", "line 7, column 't': not a number: 'x'"),  # blank lines are counted
])
def test_each_bad_file_is_one_line_naming_the_column_or_line(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as info:
        read_tracks(path)
    assert str(info.value) == f"{path}: {message}"


def test_bad_bytes_missing_files_and_folders(tmp_path):
    path = tmp_path / "binary.csv"
    path.write_bytes(b"grain,t,z\na,0,0\n\xff\xfe\x00\x01,1,2\n")
    with pytest.raises(ValueError, match=r"binary\.csv: line 3: not UTF-8 text \(a binary file\?\)$"):
        read_tracks(path)
    path.write_text("grain,t,z\na,0,0\nb,0," + "1" * 200_000 + "\n")  # beyond the csv module's field limit
    with pytest.raises(ValueError, match=r"binary\.csv: line 3: not readable as CSV \(field larger than"):
        read_tracks(path)
    with pytest.raises(FileNotFoundError, match="no file at"):
        read_tracks(tmp_path / "missing.csv")
    with pytest.raises(IsADirectoryError, match="is a directory"):
        read_tracks(tmp_path)


def test_a_byte_order_mark_is_not_part_of_the_first_column_name(tmp_path):
    path = tmp_path / "excel.csv"
    path.write_bytes(b"\xef\xbb\xbf" + (HEAD + GOOD).encode())
    assert read_tracks(path).grains == ("a", "b")


@pytest.mark.parametrize("columns, message", [
    (("grain", "t"), "columns must name 3 columns, for grain, t, z, got ('grain', 't')"),
    ("grain,t,z", "columns must name 3 columns"),
    (("grain", "", "z"), "columns: the name for 't' must be a non-empty string, got ''"),
    (("grain", "t", "t"), "columns must name 3 different columns, got ('grain', 't', 't')"),
])
def test_bad_columns_are_named(tmp_path, columns, message):
    path = _write(tmp_path, HEAD + GOOD)
    with pytest.raises(ValueError) as info:
        read_tracks(path, columns=columns)
    assert str(info.value).startswith(message)


def test_columns_map_roles_to_header_names(tmp_path):
    text = "frame_s, id ,x_mm,y_mm\n0,a,0,9\n0,b,1,9\n1,a,0.5,9\n1,b,1.5,9\n2,a,1,9\n2,b,2,9\n"
    tracks = read_tracks(_write(tmp_path, text), columns=(" id", "frame_s", "x_mm"))
    np.testing.assert_array_equal(tracks.x, [[0.5, 1.5], [1.0, 2.0]])
    with pytest.raises(ValueError, match="no column 'grain' .* which has 'frame_s', 'id', 'x_mm', 'y_mm'"):
        read_tracks(tmp_path / "tracks.csv")


@pytest.mark.parametrize("kwargs, message", [
    (dict(t=[1.0, 0.5, 2.0]), "t must be strictly increasing"),
    (dict(t=[0.0, 1.0, 2.0]), "t must hold times after t0, all > 0"),
    (dict(x=X[:2]), "x must have shape (n_t, n_grains) = (3, n_grains), got (2, 5)"),
    (dict(x=np.where(np.isnan(X), np.inf, X)), "x must not contain inf"),
    (dict(x0=np.array([0.0, np.nan, 0.0, 0.0, 0.0])), "x0 must contain only finite values"),
    (dict(x0=X0[:4]), "x0 must have n_grains = 5 values, got shape (4,)"),
    (dict(grains=["a", "a", "b", "c", "d"]), "grains must be 5 distinct non-empty ids"),
    (dict(t0=math.nan), "t0 must be a finite number"),
])
def test_write_tracks_refuses_what_it_could_not_read_back(tmp_path, kwargs, message):
    with pytest.raises(ValueError) as info:
        write_tracks(tmp_path / "w.csv", **{**dict(t=T, x=X, x0=X0), **kwargs})
    assert str(info.value).startswith(message)
    assert list(tmp_path.iterdir()) == []  # nothing half-written
