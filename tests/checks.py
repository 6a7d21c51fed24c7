"""Assertion helpers shared by test files, and the in-process command line. They call memdiff;
the yardsticks they compare against live in references.py, which does not."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess

import numpy as np
from references import two_species_expm_mp

from memdiff import exact


def assert_two_species_modes_match_mp(beta, Da, T, ns, starts, *, rel=1e-12, guard=contextlib.nullcontext):
    """``exact.two_species_modes`` against the 60-digit mpmath expm for modes ``ns`` and initial
    partitions ``starts``: relative to each entry itself (an entry that decayed to 1e-200 of the
    start is compared to itself, not to the start); entries below 1e-280 must be below 1e-250.
    ``guard`` wraps the memdiff call (e.g. warnings and floating-point errors as errors)."""
    for n in ns:
        x = (n * np.pi) ** 2
        for a0, b0 in starts:
            with guard():
                a, b = exact.two_species_modes(x, T, a0, b0, beta=beta, Da=Da)
            ra, rb = two_species_expm_mp(x, T, a0, b0, beta, Da)
            for got, ref in ((a, ra), (b, rb)):
                assert np.isfinite(got)
                if abs(ref) > 1e-280:
                    assert abs(got - ref) / abs(ref) <= rel, (n, a0, b0, got, ref)
                else:
                    assert abs(got) < 1e-250


def run_here(*args, cwd=None) -> subprocess.CompletedProcess:
    """``memdiff ARGS`` in this process (``cli.main``, as the entry point calls it): the same exit code
    and output without a new interpreter, for batteries of outputs and error messages. An exception
    that ``main`` lets through fails the test, as a traceback would in a shell."""
    from memdiff import cli

    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = cli.main([str(a) for a in args])
            except SystemExit as stop:  # argparse
                code = stop.code if isinstance(stop.code, int) else 1
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(["memdiff", *args], code, out.getvalue(), err.getvalue())


def one_error_line(r, code=2) -> str:
    """The single stderr line of a failed command, after checking the exit code and the form."""
    assert r.returncode == code, (r.args, r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, (r.args, r.stderr)
    return r.stderr.rstrip("\n")
