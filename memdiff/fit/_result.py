"""Results of a fit and of a model comparison."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ..kernels import MemoryKernel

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
        for n, v in self.params.items():
            tag = "  (fixed)" if n in self.fixed else f" ± {self.stderr[n]:.3g}"
            rows.append(f"  {n:>8} = {v:.6g}{tag}")
        return "\n".join(rows)


def information(loglike: float, k: int, n: int) -> tuple[float, float, float]:
    aic = 2.0 * k - 2.0 * loglike
    aicc = aic + (2.0 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.inf)
    bic = k * math.log(n) - 2.0 * loglike
    return aic, aicc, bic


@dataclass(frozen=True)
class Comparison:
    """Fits ranked by an information criterion, best first.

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
        support for each model within the set.
    """

    results: tuple[FitResult, ...]
    criterion: str
    delta: np.ndarray
    weights: np.ndarray

    @property
    def best(self) -> FitResult:
        return self.results[0]

    @property
    def ranking(self) -> tuple[str, ...]:
        return tuple(r.model for r in self.results)

    def __getitem__(self, model: str) -> FitResult:
        for r in self.results:
            if r.model == model:
                return r
        raise KeyError(model)

    def __str__(self) -> str:
        head = f"{'model':>12} {self.criterion.upper():>12} {'Δ':>9} {'weight':>8}"
        lines = [head]
        for r, d, w in zip(self.results, self.delta, self.weights):
            lines.append(f"{r.model:>12} {r.criterion(self.criterion):12.3f} {d:9.3f} {w:8.3f}")
        return "\n".join(lines)


def frozen_mapping(d: dict) -> Mapping[str, float]:
    return MappingProxyType(dict(d))
