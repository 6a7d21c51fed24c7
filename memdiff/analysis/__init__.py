"""Analysis of solutions: moments, MSD, local exponents, power-law fits, closed forms."""

from .moments import Moments, moments, msd
from .scaling import (
    PowerLawFit,
    fit_power_law,
    local_exponent,
    local_exponent_jeffreys,
    msd_fickian,
    msd_fractional,
    msd_jeffreys,
)

__all__ = [
    "Moments",
    "PowerLawFit",
    "fit_power_law",
    "local_exponent",
    "local_exponent_jeffreys",
    "moments",
    "msd",
    "msd_fickian",
    "msd_fractional",
    "msd_jeffreys",
]
