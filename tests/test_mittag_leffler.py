"""memdiff.mittag_leffler against mpmath and closed forms."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

from memdiff import mittag_leffler
from references import mittag_leffler_mp

X = np.concatenate([[0.0], np.logspace(-6, 6, 37)])


@pytest.mark.parametrize("alpha", [0.1, 1 / 3, 0.5, 2 / 3, 0.9, 1.0])
def test_against_mpmath(alpha):
    got = mittag_leffler(-X, alpha)
    assert got.dtype == float and got.shape == X.shape
    checked = 0
    for x, g in zip(X, got):
        ref = mp.exp(-x) if alpha == 1.0 else mittag_leffler_mp(x, alpha)
        if abs(ref) > 1e-300:
            assert abs(g - float(ref)) <= 1e-12 * abs(float(ref)), (x, g, ref)
            checked += 1
        else:
            assert abs(g) < 1e-290
    assert checked >= 20


def test_half_order_closed_form():
    """E_{1/2}(-x) = exp(x^2) erfc(x)."""
    x = np.array([0.0, 0.01, 0.3, 1.0, 4.0, 30.0, 1e3])
    ref = [float(mp.exp(mp.mpf(v) ** 2) * mp.erfc(mp.mpf(v))) for v in x]
    np.testing.assert_allclose(mittag_leffler(-x, 0.5), ref, rtol=1e-13)


def test_two_parameter_closed_form():
    """E_{1,2}(z) = (e^z - 1)/z."""
    z = np.array([-30.0, -2.0, -0.5, 0.7, 3.0])
    np.testing.assert_allclose(mittag_leffler(z, 1.0, 2.0), np.expm1(z) / z, rtol=1e-13)


def test_shapes_complex_and_limits():
    assert isinstance(mittag_leffler(-1.0, 0.5), float)
    z = -np.ones((2, 3))
    assert mittag_leffler(z, 0.7).shape == (2, 3)
    zc = np.array([-1.0 + 0.5j, 0.2j])
    got = mittag_leffler(zc, 1.0)
    assert np.iscomplexobj(got)
    np.testing.assert_allclose(got, np.exp(zc), rtol=1e-13)
    np.testing.assert_array_equal(mittag_leffler(np.array([-np.inf, 0.0]), 0.4), [0.0, 1.0])


@pytest.mark.parametrize("alpha", [0.0, -0.5, np.nan])
def test_bad_alpha(alpha):
    with pytest.raises(ValueError, match="^alpha must"):
        mittag_leffler(-1.0, alpha)


def test_bad_z():
    with pytest.raises(TypeError, match="^z must"):
        mittag_leffler("abc", 0.5)
