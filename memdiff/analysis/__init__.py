"""Analysis of solutions and particle samples: moments, MSD, non-Gaussian parameter,
local exponents, power-law fits, closed forms."""

from .displacements import DisplacementMoments, displacement_moments
from .moments import Moments, moments, msd, non_gaussian
from .nongaussian import alpha2_ctrw, alpha2_fractional, alpha2_two_state, msd_two_state
from .scaling import (
    PowerLawFit,
    fit_power_law,
    local_exponent,
    local_exponent_jeffreys,
    msd_fickian,
    msd_fractional,
    msd_jeffreys,
    msd_kernel,
)

__all__ = [
    "DisplacementMoments",
    "Moments",
    "alpha2_ctrw",
    "alpha2_fractional",
    "alpha2_two_state",
    "displacement_moments",
    "msd_two_state",
    "non_gaussian",
    "PowerLawFit",
    "fit_power_law",
    "local_exponent",
    "local_exponent_jeffreys",
    "moments",
    "msd",
    "msd_fickian",
    "msd_fractional",
    "msd_jeffreys",
    "msd_kernel",
]
