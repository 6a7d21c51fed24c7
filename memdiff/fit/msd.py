"""Fitting MSD curves with the closed forms of :func:`memdiff.analysis.msd_kernel`."""

from __future__ import annotations


import numpy as np

from .. import _validate
from ..analysis import msd_kernel
from ._common import starts_from_data
from ._engine import least_squares_fit
from ._models import resolve
from ._result import FitResult


def fit_msd(t, msd, *, model, sigma=None, p0=None, fixed=None, scale="log", max_nfev=None) -> FitResult:
    r"""Fit an MSD curve with a memory model's exact MSD.

    The forward model is the infinite-line MSD of the model's kernel,
    :math:`2D_\text{loc}t + 2\int_0^t (t-s)K_\text{reg}(s)\,ds`
    (:func:`memdiff.analysis.msd_kernel`): :math:`2Dt` (``"fickian"``), Eq. (21) (``mem_kernel``)'s
    :math:`2D_Ft + 2(D-D_F)(1-e^{-at})/a` (``"jeffreys"``, the grains of the flowing layer),
    :math:`2D_\alpha t^\alpha/\Gamma(1+\alpha)` (``"fractional"``), or any registered kernel.
    On a finite tumbler use it while the MSD is well below :math:`L^2/3`.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing times (>= 0), in any unit (seconds with physical data).
    msd : array_like, shape (n,)
        Mean-squared displacements at ``t``.
    model : str, kernel class or kernel instance
        ``"fickian"``, ``"jeffreys"``, ``"fractional"`` (aliases ``"brownian"``,
        ``"two_state"``, ``"ctrw"``), any name of :func:`memdiff.kernels.available` whose
        class declares its parameters as dataclass fields (bounds from
        ``parameter_bounds``), a kernel class, or an instance (then also the start).
    sigma : float, array (n,), or array (n, n), optional
        Standard errors of ``msd`` (absolute, in its units), or their covariance matrix
        (e.g. :attr:`memdiff.analysis.DisplacementMoments.msd_cov`: the MSDs of the same
        tracked grains are correlated across times). Without it, the errors are taken
        equal (in the fitted scale) with a level estimated from the residuals, and that
        level counts as a parameter in AIC and BIC.
    p0 : dict, sequence, or TumblerParameters, optional
        Starting point; by default built from the data (several starts for Jeffreys).
        A :class:`~memdiff.params.TumblerParameters` gives D, k, β in SI units (for
        ``"fickian"``: its long-time ``D_effective``).
    fixed : dict, optional
        Parameters held at given values, e.g. ``{"beta": params.beta}`` from the drum's
        geometry. They get stderr 0 and do not count in AIC/BIC.
    scale : {"log", "linear"}
        Measure residuals in log MSD (default: MSD spans decades and its relative error is
        what is roughly constant) or in MSD itself.
    max_nfev : int, optional
        Cap on model evaluations per start.

    Returns
    -------
    FitResult

    Examples
    --------
    >>> import numpy as np
    >>> from memdiff.analysis import msd_jeffreys
    >>> t = np.geomspace(1e-2, 1e2, 30)
    >>> r = fit_msd(t, msd_jeffreys(t, D=1.0, k=0.9, beta=1/9), model="jeffreys")
    >>> round(r.params["k"], 6), round(r.params["beta"], 6)
    (0.9, 0.111111)
    """
    t = _validate.nonnegative_times("t", t, ndim=(1,), increasing="strictly")
    m = _validate.real_array("msd", msd, ndim=(1,))
    if m.shape != t.shape:
        raise ValueError(f"msd must have the shape of t {t.shape}, got {m.shape}")
    mod = resolve(model, p0)
    if scale == "log":
        keep = t > 0
        if not np.all(m[keep] > 0):
            raise ValueError("msd must be > 0 at t > 0 for scale='log'")
        if not np.all(keep):
            if sigma is not None and np.ndim(sigma) >= 1:
                raise ValueError("drop the t = 0 point from t, msd and sigma for scale='log' (its log MSD is -inf)")
            t, m = t[keep], m[keep]
    if mod.p0 is not None and all(n in mod.p0 for n in mod.names):
        starts = [mod.p0]
    else:
        starts = [{**s, **(mod.p0 or {})} for s in starts_from_data(mod, t, m)]

    def forward(theta):
        return msd_kernel(mod.cls(**mod.constants, **theta), t)

    if max_nfev is not None:
        max_nfev = _validate.positive_int("max_nfev", max_nfev)
    return least_squares_fit(mod, forward, m, kind="msd", sigma=sigma, scale=scale, fixed=fixed,
                             starts=starts, max_nfev=max_nfev)
