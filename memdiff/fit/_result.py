"""Results of a fit and of a model comparison."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ..kernels import MemoryKernel
from ._models import ALIASES

CRITERIA = ("bic", "aic", "aicc")


@dataclass(frozen=True)
class FitResult:
    r"""One model fitted to one data set by (generalised) least squares.

    Attributes
    ----------
    model : str
        Model name as given (``"fickian"``, ``"jeffreys"``, ``"fractional"`` or a kernel name).
    kind : str
        ``"msd"`` or ``"profiles"``.
    params, stderr : Mapping[str, float]
        Best-fit values and their standard errors (0 for parameters held ``fixed``).
    cov : ndarray, shape (n_free, n_free)
        Covariance of the free parameters, in the order of ``free``.
    free, fixed : tuple of str
        Names of the fitted and of the held parameters.
    fitted, residuals : ndarray
        Model values at the data points and ``data - fitted``, in the data's shape and units.
    chi2 : float
        Sum of squared whitened residuals (with ``sigma``), or the residual sum of squares
        in the fitted scale (without).
    loglike : float
        Gaussian log-likelihood of the data as given (the log-scale Jacobian included).
    n_data, n_params : int
        Data points, and estimated parameters (free ones, plus the noise level when
        ``sigma`` was not given).
    aic, aicc, bic : float
        :math:`2k - 2\ell`, AIC with the small-sample correction, :math:`k\ln n - 2\ell`.
    sigma_hat : float or None
        Estimated noise level (in the fitted scale) when ``sigma`` was not given.
    scale : str
        ``"linear"`` or ``"log"``: where residuals were measured.
    success : bool, message : str, nfev : int
        From ``scipy.optimize.least_squares`` (best of the starts).
    dof : int
        Degrees of freedom of the residuals, ``n_data - n_params``.
    p_value : float
        The chance of a fit at least this poor if the model were true: the adequacy test.
        NaN when ``sigma`` was not given (the noise level was estimated from these residuals,
        so they cannot also test the model).
    p_method : str
        How ``p_value`` was computed: ``"chi2"`` (:math:`\chi^2_{dof}`, ``sigma`` taken as
        known), ``"hotelling"`` (the covariance was estimated from the same n grains:
        Hotelling's :math:`T^2`, :math:`\frac{n-d}{d(n-1)}\chi^2 \sim F(d, n-d)`),
        ``"bootstrap"`` (too few grains for a covariance: a bootstrap over grains recentred to
        the fit, see :func:`~memdiff.fit.fit_moments`) or ``"none"``.
    z_scores : ndarray or None
        Residuals over their marginal standard errors, flattened (in the fitted scale).
    labels : tuple of str or None
        What each data point is (e.g. ``"alpha2 at t = 0.5"``), in the order of ``z_scores``.
    observer : str or None
        Whose moments were fitted (:func:`~memdiff.fit.fit_moments`).
    """

    model: str
    kind: str
    params: Mapping[str, float]
    stderr: Mapping[str, float]
    cov: np.ndarray
    free: tuple[str, ...]
    fixed: tuple[str, ...]
    fitted: np.ndarray
    residuals: np.ndarray
    chi2: float
    loglike: float
    n_data: int
    n_params: int
    aic: float
    aicc: float
    bic: float
    sigma_hat: float | None
    scale: str
    success: bool
    message: str
    nfev: int
    kernel_class: type | None = None
    #: the model's parameters that were not fitted because they are not numbers (a bed law)
    constants: Mapping = dataclasses.field(default_factory=dict)
    dof: int = 0
    p_value: float = math.nan
    p_method: str = "none"
    z_scores: np.ndarray | None = None
    labels: tuple[str, ...] | None = None
    observer: str | None = None
    #: the smallest p-value the method can give (a bootstrap of B resamples: 1/(B + 1)); a p_value
    #: equal to it means "at most this"
    p_resolution: float = 0.0

    @property
    def p_text(self) -> str:
        """``p_value`` for reading: ``"≤0.001"`` at a bootstrap's resolution, ``"n/a"`` if untested."""
        if self.tested and self.p_resolution > 0 and self.p_value <= self.p_resolution:
            return "≤" + format_p(self.p_resolution)
        return format_p(self.p_value)

    @property
    def tested(self) -> bool:
        """Whether the fit was tested for adequacy (a finite ``p_value``)."""
        return math.isfinite(self.p_value)

    @property
    def undetermined(self) -> tuple[str, ...]:
        """The free parameters whose standard error exceeds their value (or is not finite): the model
        may fit, but the data do not fix them (e.g. Jeffreys on Brownian grains: any exchange rate k
        fits an MSD without a bend)."""
        return tuple(n for n in self.free if not (math.isfinite(self.stderr.get(n, math.nan))
                                                  and self.stderr[n] <= abs(self.params[n])))

    def worst(self) -> tuple[str, float]:
        """The data point the fit misses most, and by how many marginal standard errors (signed:
        data above the model is positive)."""
        if self.z_scores is None or self.z_scores.size == 0:
            raise ValueError("worst: the fit has no standard errors (sigma was not given)")
        i = int(np.nanargmax(np.abs(self.z_scores)))
        label = self.labels[i] if self.labels is not None else f"point {i}"
        return label, float(self.z_scores[i])

    def kernel(self) -> MemoryKernel:
        """The fitted kernel, e.g. ``Jeffreys(D=..., k=..., beta=...)``."""
        return self.kernel_class(**self.constants, **self.params)

    def predict_msd(self, t) -> np.ndarray:
        """The fitted model's MSD at ``t`` (:func:`memdiff.analysis.msd_kernel`)."""
        from ..analysis import msd_kernel

        return msd_kernel(self.kernel(), t)

    def interval(self, name: str, level: float = 0.95) -> tuple[float, float]:
        """Normal-approximation confidence interval of parameter ``name``."""
        from scipy.stats import norm

        if name not in self.params:
            raise ValueError(f"name must be one of {list(self.params)}, got {name!r}")
        if not 0.0 < level < 1.0:
            raise ValueError(f"level must be in (0, 1), got {level!r}")
        z = norm.ppf(0.5 + level / 2.0)
        return self.params[name] - z * self.stderr[name], self.params[name] + z * self.stderr[name]

    def criterion(self, name: str) -> float:
        if name not in CRITERIA:
            raise ValueError(f"criterion must be one of {', '.join(CRITERIA)}, got {name!r}")
        return getattr(self, name)

    def __str__(self) -> str:
        rows = [f"{self.model} ({self.kind}, {self.n_data} points, {self.scale} scale): "
                f"AIC {self.aic:.2f}, BIC {self.bic:.2f}"]
        if self.tested:
            rows.append(f"  chi2 = {self.chi2:.4g} on {self.dof} dof, p {_eq(self.p_text)} ({self.p_method})")
        undetermined = self.undetermined
        for n, v in self.params.items():
            tag = "  (fixed)" if n in self.fixed else f" ± {self.stderr[n]:.3g}"
            if n in undetermined:
                tag += "  (not determined by the data)"
            rows.append(f"  {n:>8} = {v:.6g}{tag}")
        return "\n".join(rows)


def _eq(text: str) -> str:
    """``"= 0.25"`` or ``"≤ 0.001"``."""
    return f"≤ {text[1:]}" if text.startswith("≤") else f"= {text}"


def format_p(p: float) -> str:
    if not math.isfinite(p):
        return "n/a"
    if p < 1e-300:
        return "<1e-300"
    return f"{p:.2g}" if p < 0.01 else f"{p:.3f}"


def information(loglike: float, k: int, n: int) -> tuple[float, float, float]:
    aic = 2.0 * k - 2.0 * loglike
    aicc = aic + (2.0 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.inf)
    bic = k * math.log(n) - 2.0 * loglike
    return aic, aicc, bic


@dataclass(frozen=True)
class Caveats:
    """What :attr:`Comparison.verdict` adds about the model it names, for programs.

    Attributes
    ----------
    model : str or None
        The model the verdict names (the best adequate one), None when no model is adequate.
    fickian_within_errors : bool
        It is a power law in time (fractional, Gaussian anomalous) whose α is within 2 standard
        errors of 1 (or at the bound α = 1), where it is Fickian, and Fickian is adequate too: the
        data do not tell the spreading from Fickian.
    undetermined : tuple of str
        Its free parameters whose standard error exceeds their value (or is not finite): the data do
        not determine them.
    """

    model: str | None
    fickian_within_errors: bool
    undetermined: tuple[str, ...]


@dataclass(frozen=True)
class Comparison:
    """Fits ranked by an information criterion, best first, each tested for adequacy.

    Attributes
    ----------
    results : tuple of FitResult
        Best first.
    criterion : str
        ``"bic"`` (default), ``"aic"`` or ``"aicc"``.
    delta : ndarray
        Criterion minus the best one's (0 for the best).
    weights : ndarray
        :math:`e^{-\\Delta/2}/\\sum e^{-\\Delta/2}`: Akaike (or Schwarz) weights, the relative
        support for each model *within the set*: they sum to 1 even when no model fits.
    alpha : float
        Level of the adequacy test: a model is adequate when its ``p_value >= alpha``.
    """

    results: tuple[FitResult, ...]
    criterion: str
    delta: np.ndarray
    weights: np.ndarray
    alpha: float = 0.01

    @property
    def best(self) -> FitResult:
        """The best fit by the criterion (adequate or not: see :attr:`verdict`)."""
        return self.results[0]

    @property
    def ranking(self) -> tuple[str, ...]:
        return tuple(r.model for r in self.results)

    @property
    def adequate(self) -> tuple[str, ...]:
        """The models whose fit passes the adequacy test (``p_value >= alpha``), in ranking order."""
        return tuple(r.model for r in self.results if r.tested and r.p_value >= self.alpha)

    @property
    def caveats(self) -> Caveats:
        """What the verdict says about the model it names beyond its adequacy: :class:`Caveats`."""
        ok = self.adequate
        if not ok:
            return Caveats(model=None, fickian_within_errors=False, undetermined=())
        r = self[ok[0]]
        return Caveats(model=r.model, fickian_within_errors=_fickian_within_errors(r, ok), undetermined=r.undetermined)

    @property
    def verdict(self) -> str:
        """One plain sentence: the best adequate model with its weight, or that no candidate is
        adequate, with the best one's p-value and the observable it misses by how many σ. When the
        best adequate model is a power law in time (fractional, Gaussian anomalous) whose α is within
        2 standard errors of 1 and Fickian is adequate too, it adds that the data do not tell the
        spreading from Fickian; and it names the chosen model's parameters whose standard error exceeds
        their value, which the data do not determine."""
        crit = self.criterion.upper()
        if not any(r.tested for r in self.results):
            return (f"Adequacy not tested (no sigma: the noise level was estimated from the residuals); "
                    f"best by {crit}: {self.best.model} (weight {self.weights[0]:.3f}).")
        ok = self.adequate
        if ok:
            i = self.ranking.index(ok[0])
            r = self.results[i]
            text = (f"{r.model} is adequate (p {_eq(r.p_text)}, {r.p_method}) with {crit} weight "
                    f"{self.weights[i]:.3f}")
            if i > 0:
                text += f"; the {crit}-best {self.best.model} is not adequate (p {_eq(self.best.p_text)})"
            if len(ok) > 1:
                text += "; also adequate: " + ", ".join(ok[1:])
            caveats = self.caveats
            if caveats.fickian_within_errors:
                alpha, se = r.params["alpha"], r.stderr["alpha"]
                text += (f"; but its alpha = {alpha:.3g} ± {se:.2g} is within 2σ of 1, where {r.model} is Fickian, "
                         "also adequate: the data do not tell the spreading from Fickian")
            if caveats.undetermined:
                text += "; but these data do not determine its " + ", ".join(
                    f"{n} ({r.params[n]:.3g} ± {r.stderr.get(n, math.nan):.2g})" for n in caveats.undetermined)
            if r.kind == "msd" and _gaussian_twin(r.model):
                text += ("; from the MSD alone fractional and Gaussian anomalous spreading (MSD ∝ t^α, α₂ = 0) "
                         "cannot be told apart: fit the moments (fit_moments) to see α₂")
            return text + "."
        r = self.best
        if r.tested:
            label, z = r.worst()
            return (f"No candidate model is adequate: the best by {crit}, {r.model} (p {_eq(r.p_text)}, "
                    f"{r.p_method}), misses {label} by {abs(z):.1f}σ ({'data above' if z > 0 else 'data below'} "
                    "the model).")
        return f"No tested candidate model is adequate; the best by {crit}, {r.model}, was not tested."

    def __getitem__(self, model: str) -> FitResult:
        for r in self.results:
            if r.model == model:
                return r
        raise KeyError(model)

    def __str__(self) -> str:
        head = (f"{'model':>18} {self.criterion.upper():>12} {'Δ':>9} {'weight':>8} {'chi2':>10} {'dof':>5} "
                f"{'p':>9}  adequate")
        lines = [head]
        for r, d, w in zip(self.results, self.delta, self.weights):
            mark = "n/a" if not r.tested else ("yes" if r.p_value >= self.alpha else "no")
            chi2 = f"{r.chi2:10.4g}" if r.tested else f"{'':>10}"
            lines.append(f"{r.model:>18} {r.criterion(self.criterion):12.3f} {d:9.3f} {w:8.3f} {chi2} {r.dof:5d} "
                         f"{r.p_text:>9}  {mark}")
        lines.append(f"(adequate: p >= {self.alpha:g})")
        lines.append(self.verdict)
        return "\n".join(lines)


def _fickian_within_errors(r: FitResult, adequate: tuple[str, ...]) -> bool:
    """Whether the chosen model is a power law in time whose fitted α is within 2 standard errors of
    1, where it is Fickian, with Fickian adequate too: the extra parameter is then not supported by
    the data, whatever the weights say (BIC among fits weighted by their own errors over-rewards a
    nested model: the Brownian grains of docs/model-adequacy.md)."""
    if not any(ALIASES.get(m, m) == "fickian" for m in adequate):
        return False
    if not _gaussian_twin(r.model) or "alpha" not in r.params or "alpha" in r.fixed:
        return False
    alpha, se = r.params["alpha"], r.stderr.get("alpha", math.nan)
    # at the bound alpha -> 1 of the power-law kernel the fit reports alpha = 1 with no error: Fickian itself
    return math.isfinite(se) and abs(alpha - 1.0) <= max(2.0 * se, 1e-6)


def _gaussian_twin(model: str) -> bool:
    """Models whose MSD is a pure power law: fractional and Gaussian anomalous spreading."""
    return ALIASES.get(model, model) in ("power_law", "gaussian_anomalous")


def frozen_mapping(d: dict) -> Mapping[str, float]:
    return MappingProxyType(dict(d))
