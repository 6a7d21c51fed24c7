"""Analysis of solutions and particle samples: moments, MSD, non-Gaussian parameter,
local exponents, power-law fits, closed forms, and every kernel's fourth moment and α₂ per
observer (:mod:`.kernel_moments`)."""

from .apparent import apparent_exponent, spreading_tumbler
from .displacements import DisplacementMoments, displacement_moments
from .kernel_moments import alpha2_kernel, fourth_kernel, kernel_moments
from .moments import Moments, moments, msd, non_gaussian
from .nongaussian import alpha2_ctrw, alpha2_fractional, alpha2_two_state, msd_two_state
from .renewal import alpha2_renewal, msd_renewal, renewal_moments
from .scaling import (
    PowerLawFit,
    fit_power_law,
    fit_spreading,
    local_exponent,
    local_exponent_jeffreys,
    msd_fickian,
    msd_fractional,
    msd_jeffreys,
    msd_kernel,
    wall_time,
)

__all__ = [
    "apparent_exponent",
    "spreading_tumbler",
    "DisplacementMoments",
    "Moments",
    "alpha2_ctrw",
    "alpha2_fractional",
    "alpha2_kernel",
    "alpha2_renewal",
    "alpha2_two_state",
    "displacement_moments",
    "fourth_kernel",
    "kernel_moments",
    "msd_two_state",
    "msd_renewal",
    "renewal_moments",
    "non_gaussian",
    "PowerLawFit",
    "fit_power_law",
    "fit_spreading",
    "wall_time",
    "local_exponent",
    "local_exponent_jeffreys",
    "moments",
    "msd",
    "msd_fickian",
    "msd_fractional",
    "msd_jeffreys",
    "msd_kernel",
]
