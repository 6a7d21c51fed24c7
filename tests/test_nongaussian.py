"""Moments beyond the MSD: fourth moments and the non-Gaussian parameter, for fields and
particle samples; closed forms against block matrix exponentials and the solvers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import memdiff
from memdiff import TimeGrid, kernels
from memdiff import analysis as A

K, BETA = 2.0, 1 / 9


def occupation_moments(t, k, beta, species):
    """E tau and E tau^2 of the time spent mobile by a stationary two-state chain, conditioned on its
    state at t, from Van Loan's block exponential: with V the mobile indicator,
    expm([[Q, V, 0], [0, Q, V], [0, 0, Q]] t) holds E[tau 1{X_t=j}] and E[tau^2/2 1{X_t=j}]."""
    Q = np.array([[-k, k], [k * beta, -k * beta]])  # state 0 mobile, 1 frozen
    V = np.diag([1.0, 0.0])
    Z = np.zeros((2, 2))
    M = np.block([[Q, V, Z], [Z, Q, V], [Z, Z, Q]])
    E = expm(M * t)
    pi0 = np.array([beta, 1.0]) / (1.0 + beta)
    P, m1, m2 = pi0 @ E[:2, :2], pi0 @ E[:2, 2:4], 2.0 * pi0 @ E[:2, 4:]
    sel = {"all": [0, 1], "mobile": [0], "frozen": [1]}[species]
    p = P[sel].sum()
    return m1[sel].sum() / p, m2[sel].sum() / p


@pytest.mark.parametrize("species", A.nongaussian.SPECIES)
def test_two_state_closed_forms_against_block_exponential(species):
    """MSD = 2 D E tau and alpha_2 = E tau^2/(E tau)^2 - 1 to 1e-9 over six decades of t."""
    for t in np.geomspace(1e-3, 1e3, 13):
        m1, m2 = occupation_moments(t, K, BETA, species)
        msd = A.msd_two_state(t, D=0.7, k=K, beta=BETA, species=species)
        a2 = A.alpha2_two_state(t, k=K, beta=BETA, species=species)
        assert msd == pytest.approx(2 * 0.7 * m1, rel=1e-9)
        assert a2 == pytest.approx(m2 / m1**2 - 1, rel=1e-9, abs=1e-12)


def test_two_state_limits_and_identities():
    t = np.geomspace(1e-9, 1e6, 50)
    assert np.allclose(A.msd_two_state(t, D=1, k=K, beta=BETA, species="all"), 2 * BETA / (1 + BETA) * t, rtol=1e-14)
    assert np.allclose(A.msd_two_state(t, D=1, k=K, beta=BETA, species="mobile"),
                       A.msd_jeffreys(t, D=1, k=K, beta=BETA), rtol=1e-13)
    a_all = A.alpha2_two_state(t, k=K, beta=BETA, species="all")
    assert a_all[0] == pytest.approx(1 / BETA, rel=1e-8)
    assert a_all[-1] == pytest.approx(2 / (BETA * K * (1 + BETA) * t[-1]), rel=1e-5)
    a_mob = A.alpha2_two_state(t, k=K, beta=BETA, species="mobile")
    assert abs(a_mob[0]) < 1e-8 and a_mob[-1] < 1e-5 and np.all(a_mob >= -1e-12)
    # both sides of the switch between Taylor series and closed form (a t = 1e-2)
    for x in (0.5e-2, 0.99e-2, 1.01e-2, 2e-2):
        t1 = x / (K * (1 + BETA))
        for sp in A.nongaussian.SPECIES:
            m1, m2 = occupation_moments(t1, K, BETA, sp)
            assert A.alpha2_two_state(t1, k=K, beta=BETA, species=sp) == pytest.approx(m2 / m1**2 - 1, rel=1e-8, abs=1e-12)


def test_alpha2_fractional_from_moments():
    """<x^2n> = (2n)! D^n t^(n alpha)/Gamma(1+n alpha) for the fractional fundamental solution."""
    for alpha in (0.1, 1 / 3, 0.5, 2 / 3, 1.0):
        m2 = 2 / math.gamma(1 + alpha)
        m4 = 24 / math.gamma(1 + 2 * alpha)
        assert A.alpha2_fractional(alpha) == pytest.approx(m4 / (3 * m2**2) - 1, rel=1e-13, abs=1e-15)
    assert A.alpha2_fractional(1.0) == pytest.approx(0.0, abs=1e-15)


# a long domain, so that the walls do not matter; alpha_2 of a field is computed from
# cumulants: the Gaussian initial profile adds sigma0^2 to the variance and nothing to kappa_4
GRID = memdiff.Grid(3000, L=30.0)
S0 = 0.05
C0 = np.exp(-GRID.z**2 / (2 * S0**2))


def propagated_alpha2(m):
    kappa4 = m.fourth - 3 * m.variance**2
    return kappa4 / (3 * (m.variance - S0**2) ** 2)


def test_field_alpha2_of_jeffreys_and_fractional_solvers():
    """alpha_2 of c_d (Jeffreys memory flux) and of the fractional field against the closed forms."""
    t = np.array([0.1, 0.5, 1.0, 3.0, 10.0])
    sol = memdiff.solve(kernels.Jeffreys(1.0, K, BETA), GRID, C0, time_grid=TimeGrid.graded(10.0, 4000, 3.0),
                        save_at=t)
    m = A.moments(GRID.z, sol.c)
    ref = A.alpha2_two_state(t, k=K, beta=BETA, species="mobile")
    assert np.abs(propagated_alpha2(m) - ref).max() < 2e-3 * ref.max()
    alpha = 2 / 3
    sol = memdiff.solve(kernels.PowerLaw(1.0, alpha), GRID, C0, time_grid=TimeGrid.graded(10.0, 4000, 3.0),
                        scheme="soe", save_at=t)
    a2 = propagated_alpha2(A.moments(GRID.z, sol.c))
    assert np.abs(a2 - A.alpha2_fractional(alpha)).max() < 5e-3


def test_field_alpha2_of_all_grains_two_species_solver():
    """c_d + c_nd from the two-species solver: the 'all grains' non-Gaussian parameter (2/beta) F(at)."""
    t = np.array([0.2, 1.0, 5.0])
    p = BETA / (1 + BETA)
    sol = memdiff.solve_two_species(GRID, p * C0, (1 - p) * C0, D=1.0, k=K, beta=BETA, t_final=5.0, dt=1e-3,
                                    save_at=t)
    a2 = propagated_alpha2(A.moments(GRID.z, sol.total))
    ref = A.alpha2_two_state(t, k=K, beta=BETA, species="all")
    assert np.abs(a2 / ref - 1).max() < 1e-3


def test_moments_fourth_of_known_shapes():
    g = memdiff.Grid(20000)
    band = A.moments(g.z, np.where(np.abs(g.z) < 0.5, 1.0, 0.0))
    assert band.alpha2 == pytest.approx(-0.4, abs=1e-6)
    gauss = A.moments(g.z, np.exp(-g.z**2 / (2 * 0.05**2)))
    assert gauss.alpha2 == pytest.approx(0.0, abs=1e-8)
    assert A.non_gaussian(g.z, np.exp(-np.abs(g.z) / 0.02)) == pytest.approx(1.0, abs=1e-3)  # Laplace


def test_displacement_moments_errors_are_calibrated():
    """Over 300 uniform samples of n = 4000 (alpha_2 = -0.4, MSD = 1/3): each within 5 reported
    stderr, and the spread of the estimates matches the mean reported stderr within 15%."""
    rng = np.random.default_rng(7)
    x = rng.uniform(-1.0, 1.0, size=(300, 4000))
    m = A.displacement_moments(x)
    assert np.all(np.abs(m.alpha2 + 0.4) < 5 * m.alpha2_stderr)
    assert np.all(np.abs(m.msd - 1 / 3) < 5 * m.msd_stderr)
    assert np.std(m.alpha2) == pytest.approx(np.mean(m.alpha2_stderr), rel=0.15)
    assert np.std(m.msd) == pytest.approx(np.mean(m.msd_stderr), rel=0.15)


def test_displacement_moments_covariance_and_missing():
    rng = np.random.default_rng(3)
    steps = rng.standard_normal((5, 1000))
    x = np.cumsum(steps, axis=0)
    m = A.displacement_moments(x, covariance=True)
    assert np.allclose(m.msd_cov, np.cov(x**2) / 1000, rtol=1e-12)
    assert np.allclose(np.sqrt(np.diag(m.msd_cov)), m.msd_stderr, rtol=1e-12)
    y = x.copy()
    y[2, :500] = np.nan
    mm = A.displacement_moments(y, covariance=True)
    assert mm.n.tolist() == [1000, 1000, 500, 1000, 1000]
    assert mm.msd[2] == pytest.approx(np.mean(x[2, 500:] ** 2), rel=1e-14)
    assert mm.msd[0] == pytest.approx(m.msd[0], rel=1e-14)
    assert np.all(np.linalg.eigvalsh(mm.msd_cov) > 0)


@pytest.mark.parametrize(
    "call, pattern",
    [
        (lambda: A.displacement_moments(np.zeros((3, 0))), "x must have shape"),
        (lambda: A.displacement_moments(np.zeros((3, 4)), x0=np.zeros(5)), "x0 must"),
        (lambda: A.displacement_moments(np.array([1.0, np.inf])), "x must not contain inf"),
        (lambda: A.displacement_moments(np.array([[1.0, np.nan]])), "at least 2 grains"),
        (lambda: A.alpha2_two_state(1.0, k=1, beta=1, species="bed"), "species must be one of"),
        (lambda: A.alpha2_two_state(-1.0, k=1, beta=1), "t must be >= 0"),
        (lambda: A.alpha2_fractional(1.5), "alpha must be"),
        (lambda: A.msd_kernel("jeffreys", 1.0), "kernel must be a MemoryKernel"),
    ],
)
def test_bad_input(call, pattern):
    with pytest.raises((ValueError, TypeError), match=pattern):
        call()


def test_msd_kernel_three_routes_agree():
    """Closed form (exponential sum), adaptive quadrature (a kernel without one) and msd_jeffreys."""

    class Plain(kernels.Jeffreys):
        def exponential_sum(self):
            return None

    t = np.geomspace(1e-3, 1e2, 11)
    j = kernels.Jeffreys(1.3, 2.0, 0.4)
    ref = A.msd_jeffreys(t, D=1.3, k=2.0, beta=0.4)
    assert np.allclose(A.msd_kernel(j, t), ref, rtol=1e-13)
    assert np.allclose(A.msd_kernel(Plain(1.3, 2.0, 0.4), t), ref, rtol=1e-10)
    assert np.allclose(A.msd_kernel(kernels.PowerLaw(0.5, 0.3), t), A.msd_fractional(t, D_alpha=0.5, alpha=0.3))
    assert np.allclose(A.msd_kernel(kernels.Fickian(0.5), t), t)
