"""Assertion helpers shared by test files. They call memdiff; the yardsticks they compare
against live in references.py, which does not."""

from __future__ import annotations

import contextlib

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
