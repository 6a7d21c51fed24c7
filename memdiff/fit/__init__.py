r"""Fitting memory models to measurements, choosing between them, and saying whether any fits.

:func:`fit_msd` fits an MSD curve with a model's exact MSD; :func:`fit_moments` fits the MSD and
the non-Gaussian parameter α₂ of tracked grains together (generalised least squares with their
joint covariance); :func:`fit_profiles` fits concentration profiles with the solver as forward
model; :func:`compare` ranks models by an information criterion and tests each for adequacy.
Every fit returns a frozen :class:`FitResult` (parameters, standard errors, covariance,
residuals, log-likelihood, AIC, AICc, BIC, and the adequacy test: ``chi2``, ``dof``,
``p_value``, ``p_method``).

The models are the paper's three, ``"fickian"``, ``"jeffreys"`` (Eq. (21) (``mem_kernel``)) and
``"fractional"`` (Eq. (22) (``plaw_kernel``)), Gaussian anomalous spreading
``"gaussian_anomalous"`` (aliases ``"sbm"``, ``"fbm"``: MSD 2K t^α, α₂ = 0), and any registered
kernel whose class declares its parameters (dataclass fields, bounds in ``parameter_bounds``).
"""

from ._models import CANDIDATES, MODELS
from ._result import CRITERIA, Caveats, Comparison, FitResult
from .compare import compare
from .moments import fit_moments
from .msd import fit_msd
from .profiles import fit_profiles

__all__ = ["CANDIDATES", "CRITERIA", "MODELS", "Caveats", "Comparison", "FitResult", "compare", "fit_moments",
           "fit_msd", "fit_profiles"]
