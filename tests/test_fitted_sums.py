"""memdiff.quadrature.fit_exponential_sum and the "exponential" scheme on fitted sums: the error is
within tol against 30-digit inversions (mpmath) and the kernel's own, on points the fit never saw;
an exponential bed law gives back the Jeffreys exponential; delayed and non-monotone laws are
refused with a message naming "product"; the solver converges at second order to the exact
semi-discrete solution (Laplace modes of the grid's eigenvalues), and tol bounds what the fit adds."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import mpmath
import numpy as np
import pytest
from scipy.fft import dct, idct

import memdiff
from memdiff import TimeGrid, exact, kernels, quadrature, residence, schemes
from memdiff.quadrature import FittedSum, fit_exponential_sum

TEMPERED = kernels.Tempered(D=1.0, k=200.0, gamma=0.6, tau=1e-3, cutoff=1.0)
HEAVY = kernels.HeavyTailed(D=1.0, k=10.0, gamma=0.3, tau=1.0)
GAMMA_HALF = kernels.MobileImmobile(1.0, 50.0, residence.Gamma(0.5, 0.05))
DELAYED = kernels.MobileImmobile(1.0, 2.0, residence.Deterministic(1.5))
GAMMA_3_2 = kernels.MobileImmobile(1.0, 50.0, residence.Gamma(1.5, 0.15))  # not completely monotone: laplace_delayed


def _mp_survival_transform(bed, s):
    """The bed law's transform of the survival in mpmath, from its closed form (not memdiff's code)."""
    if isinstance(bed, residence.MittagLeffler):
        g, tau = mpmath.mpf(bed.gamma), mpmath.mpf(bed.tau)
        return s ** (g - 1) / (s**g + tau ** (-g))
    if isinstance(bed, residence.TemperedPowerLaw):  # Mittag-Leffler density tempered by e^{-t/cutoff}
        g, tau, lam = mpmath.mpf(bed.gamma), mpmath.mpf(bed.tau), 1 / mpmath.mpf(bed.cutoff)
        x, z = (tau * lam) ** g, s / lam
        return x / lam * (((1 + z) ** g - 1) / z) / (1 + x * (1 + z) ** g)
    if isinstance(bed, residence.Gamma):
        a = mpmath.mpf(bed.shape)
        theta = mpmath.mpf(bed.mean) / a
        return (1 - (1 + s * theta) ** (-a)) / s
    raise NotImplementedError(bed)


def mp_regular(kernel, t):
    """K_reg(t) = L^{-1}[-Dk Phi/(1 + k Phi)](t) by mpmath's Talbot inversion at 30 digits."""
    with mpmath.workdps(30):
        D, k = mpmath.mpf(kernel.D), mpmath.mpf(kernel.k)

        def F(s):
            kphi = k * _mp_survival_transform(kernel.bed, s)
            return -D * kphi / (1 + kphi)

        return float(mpmath.invertlaplace(F, mpmath.mpf(float(t)), method="talbot"))


def weighted_error(fit, kernel_values, t):
    return np.max(t * np.abs(fit(t) - kernel_values)) / fit.scale


# k = 1e4 against a bed law spread over decades: a sharp peak of the spectral measure, which the
# log-spaced pools alone did not resolve (NNLS stalled at 8e-4); the real poles of AAA on the real axis do
SHARP = kernels.HeavyTailed(D=1.0, k=1e4, gamma=0.9, tau=1e-2)


@pytest.mark.parametrize("kernel, t_min, t_max", [(TEMPERED, 1e-5, 1.0), (HEAVY, 1e-5, 1.0), (GAMMA_HALF, 1e-5, 1.0),
                                                  (SHARP, 1e-5, 1.0)],
                         ids=["tempered", "heavy_tailed", "gamma_half", "sharp_peak"])
def test_fitted_sum_meets_tol_against_30_digit_and_dense_inversions(kernel, t_min, t_max):
    tol = 1e-8
    fit = fit_exponential_sum(kernel, t_min, t_max, tol=tol)
    assert isinstance(fit, FittedSum) and fit.error <= tol and fit.method.startswith("nnls")
    assert 1 <= fit.n_terms <= 40 and np.all(fit.rates > 0) and np.all(np.diff(fit.rates) > 0)
    assert not fit.rates.flags.writeable and not fit.weights.flags.writeable
    # the window reaches down to where the lags below it cannot matter: 2 t |K| <= tol D_s
    assert fit.t_low <= t_min
    assert 2 * fit.t_low * abs(float(kernel.regular(np.array([fit.t_low]))[0])) <= tol * fit.scale
    assert kernel.D <= fit.scale <= 2 * kernel.D
    rng = np.random.default_rng(7)
    # 30-digit Talbot inversion of the closed-form transform at points of no grid of the fit
    t_mp = np.exp(rng.uniform(np.log(t_min), np.log(t_max), 5))
    ref = np.array([mp_regular(kernel, t) for t in t_mp])
    assert weighted_error(fit, ref, t_mp) <= tol
    # the kernel's own inversion on a dense random grid of [t_low, t_max]
    t_dense = np.sort(np.exp(rng.uniform(np.log(fit.t_low), np.log(t_max), 3000)))
    assert weighted_error(fit, kernel.regular(t_dense), t_dense) <= tol


@pytest.mark.parametrize("D, k, beta", [(1.3, 2.0, 0.3), (1.0, 200.0, 1 / 9)])
def test_exponential_bed_gives_back_the_single_jeffreys_exponential(D, k, beta):
    kernel = kernels.MobileImmobile(D, k, residence.Exponential(1.0 / (k * beta)))
    fit = fit_exponential_sum(kernel, 1e-6, 10.0, tol=1e-10)
    assert fit.method == "aaa" and fit.n_terms == 1
    exact_sum = kernels.Jeffreys(D, k, beta).exponential_sum()
    np.testing.assert_allclose(fit.weights, [-D * k], rtol=1e-10)
    np.testing.assert_allclose(fit.rates, [k * (1 + beta)], rtol=1e-10)
    np.testing.assert_allclose(fit.weights, exact_sum.weights, rtol=1e-10)
    assert fit.error < 1e-14


@dataclass(frozen=True, repr=False)
class DampedOscillation(kernels.MemoryKernel):
    """K = D[2 delta - k e^{-t} cos(w t)]: a transform with complex poles that does not say it is delayed."""

    D: float = 1.0
    k: float = 20.0
    w: float = 30.0

    @property
    def local_diffusivity(self):
        return self.D

    def regular(self, t):
        t = np.asarray(t, dtype=float)
        return -self.D * self.k * np.exp(-t) * np.cos(self.w * t)

    def laplace(self, s):
        s = np.asarray(s, dtype=complex)
        return self.D - self.D * self.k * (s + 1) / ((s + 1) ** 2 + self.w**2)


def test_fits_are_cached_and_tighter_tolerances_take_more_terms():
    loose = fit_exponential_sum(HEAVY, 1e-4, 1.0, tol=1e-5)
    assert fit_exponential_sum(HEAVY, 1e-4, 1.0, tol=1e-5) is loose
    tight = fit_exponential_sum(HEAVY, 1e-4, 1.0, tol=1e-9)
    assert loose.n_terms < tight.n_terms and tight.error <= 1e-9 < loose.error <= 1e-5


def test_delayed_laws_and_sums_that_do_not_exist_are_refused_naming_product():
    for kernel in (DELAYED, GAMMA_3_2):
        assert kernel.laplace_delayed and not quadrature.fitted.fittable(kernel)
        with pytest.raises(ValueError, match=r"has a delayed transform \(laplace_delayed.*kinks at multiples of a delay or "
                                             r"oscillates \(complex poles\).*use scheme 'product'$"):
            fit_exponential_sum(kernel, 1e-3, 1.0)
    with pytest.raises(ValueError, match=r"^no sum of at most 100 real exponentials meets tol=1e-08 for kernel "
                                         r"DampedOscillation\(.*\) on the lags \[0.0001, 1\] \(the closest, .*Use scheme 'product'"):
        fit_exponential_sum(DampedOscillation(), 1e-4, 1.0)
    with pytest.raises(ValueError, match=r"no sum of at most 3 real exponentials meets tol=1e-08"):
        fit_exponential_sum(TEMPERED, 1e-5, 1.0, max_terms=3)
    grid = memdiff.Grid(8)
    with pytest.raises(ValueError, match=r"^scheme 'exponential' does not support kernel MobileImmobile \(.*laplace_delayed"
                                         r".*\); schemes for it: product$"):
        memdiff.solve(DELAYED, grid, np.ones(8), t_final=0.1, dt=0.01, scheme="exponential")
    with pytest.raises(ValueError, match=r"^no sum of at most 100 real exponentials.*scheme 'product'"):
        memdiff.solve(DampedOscillation(), grid, np.ones(8), t_final=0.1, dt=1e-3, scheme="exponential")


def test_scheme_none_runs_product_for_a_delayed_law_silently_and_warns_when_no_sum_fits():
    grid = memdiff.Grid(8)
    c0 = 1.0 + np.cos(np.pi * grid.z)
    for kernel in (DELAYED, GAMMA_3_2):
        assert schemes.select(kernel) is schemes.ProductScheme
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert memdiff.solve(kernel, grid, c0, t_final=0.1, dt=0.01).scheme == "product"
    kernel = DampedOscillation()
    assert schemes.select(kernel) is schemes.NaturalExponentialScheme
    with pytest.warns(RuntimeWarning, match=r"^scheme=None runs 'product' \(O\(N\^2\) direct history\), not 'exponential': "
                                            r"no sum of at most 100 real exponentials"):
        sol = memdiff.solve(kernel, grid, c0, t_final=0.1, dt=1e-3)
    ref = memdiff.solve(kernel, grid, c0, t_final=0.1, dt=1e-3, scheme="product")
    assert sol.scheme == "product" and np.array_equal(sol.c, ref.c)
    with pytest.raises(ValueError, match=r"^scheme=None: no sum .*'product' runs on uniform time grids only"):
        memdiff.solve(kernel, grid, c0, time_grid=TimeGrid.graded(0.1, 100, 2.0))


def test_bad_arguments_are_refused_naming_them():
    with pytest.raises(TypeError, match="^kernel must be a memdiff.kernels.MemoryKernel"):
        fit_exponential_sum("tempered", 1e-3, 1.0)
    for bad, match in [(dict(t_min=0.0), "^t_min must be a finite number > 0, got 0.0"),
                       (dict(t_min=2.0), r"^t_min must be < t_max = 1, got 2.0"),
                       (dict(t_max=-1.0), "^t_max must be a finite number > 0"),
                       (dict(tol=0.0), r"^tol must be a finite number in \(0, 1\), got 0.0"),
                       (dict(tol=float("nan")), r"^tol must be a finite number in \(0, 1\)"),
                       (dict(max_terms=0), "^max_terms must be an integer >= 1, got 0")]:
        args = {"t_min": 1e-3, "t_max": 1.0, **bad}
        with pytest.raises((ValueError, TypeError), match=match):
            fit_exponential_sum(TEMPERED, args.pop("t_min"), args.pop("t_max"), **args)
    with pytest.raises(ValueError, match="has an exact exponential sum"):
        fit_exponential_sum(kernels.Jeffreys(1.0, 2.0, 0.3), 1e-3, 1.0)
    with pytest.raises(ValueError, match="Riemann-Liouville power law: use scheme 'soe'"):
        fit_exponential_sum(kernels.PowerLaw(1.0, 0.5), 1e-3, 1.0)
    with pytest.raises(ValueError, match=r"^tol must be a finite number in \(0, 1\), got 2.0"):
        memdiff.solve(TEMPERED, memdiff.Grid(8), np.ones(8), t_final=0.1, dt=0.01, tol=2.0)


def semi_discrete(kernel, grid, c0, t):
    """The exact solution of the space-discrete problem: DCT-II modes of the grid's Laplacian,
    each multiplied by the Laplace-exact mode factor of the kernel (memdiff.exact.laplace_modes)."""
    modes = exact.laplace_modes(kernel, grid.laplacian_eigenvalues(), [t])[0]
    return idct(dct(c0, type=2, norm="ortho") * modes, type=2, norm="ortho")


def test_fitted_exponential_scheme_converges_at_second_order_to_the_semi_discrete_solution():
    kernel = kernels.Tempered(D=1.0, k=20.0, gamma=0.6, tau=1e-2, cutoff=1.0)
    grid = memdiff.Grid(32)
    c0 = np.exp(-grid.z**2 / 0.05)
    T = 0.5
    ref = semi_discrete(kernel, grid, c0, T)
    errors = []
    for n in (50, 100, 200):
        sol = memdiff.solve(kernel, grid, c0, t_final=T, dt=T / n, tol=1e-10, save_at=[T])
        assert sol.scheme == "exponential"
        errors.append(np.max(np.abs(sol.c[-1] - ref)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # measured 1.81, 1.85 (1.89 at 400 steps): second order, approached from below (K_reg ~ t^gamma at 0)
    assert np.all((1.7 < orders) & (orders < 2.3)), (errors, orders)
    assert errors[-1] < 1e-5
    # what the fit adds is bounded by tol: measured 0.1 tol max|c0|
    base = memdiff.solve(kernel, grid, c0, t_final=T, dt=T / 200, tol=1e-11, save_at=[T]).c[-1]
    for tol in (1e-4, 1e-6):
        c = memdiff.solve(kernel, grid, c0, t_final=T, dt=T / 200, tol=tol, save_at=[T]).c[-1]
        assert 0 < np.max(np.abs(c - base)) <= tol * np.max(np.abs(c0))
    # graded steps run too (the sum is fitted from the smallest step)
    graded = memdiff.solve(kernel, grid, c0, time_grid=TimeGrid.graded(T, 200, 2.0), tol=1e-10)
    assert graded.scheme == "exponential" and np.max(np.abs(graded.c[-1] - ref)) < 1e-4


def test_the_scheme_declares_the_fitted_size_and_resumes_bit_for_bit(tmp_path):
    kernel = kernels.Tempered(D=1.0, k=20.0, gamma=0.6, tau=1e-2, cutoff=1.0)
    assert schemes.select(kernel) is schemes.NaturalExponentialScheme
    assert "exponential" in schemes.available(kernel) and quadrature.Exponential.supports(kernel)
    assert schemes.select(kernels.Jeffreys(1.0, 2.0, 0.3)) is schemes.ExponentialScheme  # exact sums: unchanged
    tg = TimeGrid.uniform(0.1, 100)
    fit = fit_exponential_sum(kernel, 1e-3, 0.1, tol=1e-7)
    shapes = schemes.ExponentialScheme.state_shapes(kernel, 16, tg, tol=1e-7)
    assert shapes["H"] == (fit.n_terms, 15)
    grid = memdiff.Grid(16)
    c0 = np.exp(-grid.z**2 / 0.05)
    path = tmp_path / "run.ckpt"
    sol = memdiff.solve(kernel, grid, c0, t_final=0.1, dt=1e-3, tol=1e-7, checkpoint=path, checkpoint_every=30)
    assert int(np.load(path)["n"]) == 90
    resumed = memdiff.resume(path)
    assert resumed.scheme == "exponential" and np.array_equal(resumed.c, sol.c)
