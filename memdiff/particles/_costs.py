"""How much work a sample of :mod:`memdiff.particles` may take: the budgets (re-exported by
:mod:`memdiff.particles`) and the checks that refuse a sample, or warn, before its loop starts.

The samplers read the budgets from this module when they run (``_costs.NAME``), so a budget
changed here (in a test, say) changes every sampler and check that uses it; the names that
:mod:`memdiff.particles` re-exports are copies, and setting them there changes nothing."""

from __future__ import annotations

import math
import warnings

import numpy as np

EXPECTED_JUMPS = 1000  # the default tau of ctrw gives this many jumps by max(t)

# -- how much work a sample may take ------------------------------------------------
#
# The cost of a sample is its number of events: every switch (two_state) or jump (ctrw) of
# every grain, plus one per grain and output time. It is estimated before the loop starts
# (n (expected events per grain + 1 + n_t)) and refused above the limit, with the estimate
# and the faster way to the same answer; above the warning level it runs with a
# RuntimeWarning. Measured rates of the compiled loops (2-core machine, 1e7-1e8 events):
# two_state 2.6-3.0e7 events/s, ctrw 3.4-4.1e6 events/s (two uniforms, a log, two sines and
# a power per jump).

#: two_state: events per second measured, and the warning and refusal levels (~1 min, ~11 min)
TWO_STATE_RATE = 3e7
TWO_STATE_WARN_EVENTS = 2e9
TWO_STATE_MAX_EVENTS = 2e10
#: ctrw: the same (~1 min, ~10 min)
CTRW_RATE = 4e6
CTRW_WARN_EVENTS = 2.5e8
CTRW_MAX_EVENTS = 2.5e9
#: events per call of the compiled loop (~1 s): between calls Python sees Ctrl-C
TWO_STATE_CHUNK_EVENTS = 30_000_000
CTRW_CHUNK_EVENTS = 4_000_000
#: renewal (a NumPy loop, one pass per stay over the grains still running): events per second and
#: seconds per pass measured, the warning and refusal levels in seconds, and the grain x output-time
#: pairs handled per block of grains (bounds the temporaries)
RENEWAL_RATE = 1e7
RENEWAL_PASS_SECONDS = 1e-4
RENEWAL_WARN_SECONDS = 60.0
RENEWAL_MAX_SECONDS = 600.0
RENEWAL_BLOCK_PAIRS = 4_000_000
#: with walls, the rms displacement over one output interval may be at most this many L:
#: beyond it the folded positions carry a rounding error above ~1e-10 L
MAX_SPREAD_PER_INTERVAL = 1e6
#: fbm and sbm (NumPy, blocks of grains): values per work array of a block (32 MB), the most output
#: values a sample may hold (16 GB), the warning and refusal levels in seconds, the most distinct
#: times fbm factors by Cholesky (its covariance takes 8 n_t^2 bytes: 200 MB at 5000), and the rates
#: measured (2-core machine): Davies-Harte complex FFT values per second (n/2 rows of the embedding
#: length, two normals each), Cholesky flops per second (factor and products), sbm normals per second
GAUSSIAN_BLOCK_VALUES = 1 << 22
GAUSSIAN_MAX_VALUES = 2e9
GAUSSIAN_WARN_SECONDS = 60.0
GAUSSIAN_MAX_SECONDS = 600.0
FBM_MAX_CHOLESKY_TIMES = 5000
DAVIES_HARTE_RATE = 4e6
CHOLESKY_FLOPS = 5e9
SBM_RATE = 1e7


def _seconds(events: float, rate: float) -> str:
    s = events / rate
    return f"{s:.2g} s" if s < 120 else (f"{s / 60:.2g} min" if s < 7200 else f"{s / 3600:.2g} h")


def _check_cost(name, events, per_grain, n, n_t, rate, warn_at, max_at, faster):
    """Refuse (ValueError) above ``max_at`` events, warn (RuntimeWarning) above ``warn_at``."""
    what = (f"{name}: about {events:.3g} events ({n} grains x ({per_grain:.3g} expected {'switches' if name == 'two_state' else 'jumps'} "
            f"+ {n_t} output times)), ~{_seconds(events, rate)} at the measured {rate:.0e} events/s")
    if not events <= max_at:
        raise ValueError(f"{what}; the limit is {max_at:.3g} events. {faster}")
    if events > warn_at:
        warnings.warn(f"{what}. {faster}", RuntimeWarning, stacklevel=4)  # the caller of two_state/ctrw


def _check_spread(name, spread, gap, L):
    if math.isfinite(L) and not spread <= MAX_SPREAD_PER_INTERVAL * L:
        raise ValueError(f"{name}: the rms displacement over the longest output interval ({gap:g}) is {spread:.3g}, more "
                         f"than {MAX_SPREAD_PER_INTERVAL:g} L (L = {L:g}): every grain is spread uniformly over [-L, L] "
                         "long before, and its folded position would carry a rounding error above 1e-10 L. Use output "
                         "times closer together or a smaller diffusivity")


def _longest_gap(t: np.ndarray) -> float:
    return float(np.max(np.diff(np.concatenate([[0.0], t]))))


def check_two_state_cost(n, D, k, beta, t, L) -> None:
    """Expected switches per grain by max(t): the stationary switching rate 2kβ/(1+β) (two per
    cycle of mean length 1/k + 1/(kβ)) times max(t), plus at most one from the start."""
    t_max = float(t.max())
    p = beta / (1.0 + beta)
    per_grain = 2.0 * k * p * t_max + 1.0
    events = n * (per_grain + t.size)
    D_F = D * p
    if per_grain > t.size and k * t_max > 1e3:
        faster = (f"With k max(t) = {k * t_max:.3g} the grains are deep in the exchange limit: all of them spread as "
                  f"Fickian grains with D_F = D beta/(1+beta) = {D_F:.6g} (exactly, at every t: analysis.msd_two_state), and "
                  f"the field is memdiff.solve(kernels.Jeffreys(D, k, beta), ...) or, for k max(t) >> 1, "
                  f"kernels.Fickian({D_F:.6g}); or use fewer grains or a smaller k")
    elif per_grain > t.size:
        faster = "Use fewer grains or a smaller k"
    else:
        faster = "Use fewer grains or fewer output times"
    _check_cost("two_state", events, per_grain, n, t.size, TWO_STATE_RATE, TWO_STATE_WARN_EVENTS, TWO_STATE_MAX_EVENTS,
                faster)
    gap = _longest_gap(t)
    _check_spread("two_state", math.sqrt(2.0 * D * gap), gap, L)


def check_ctrw_cost(n, alpha, D_alpha, tau, t, L) -> None:
    """Expected jumps per grain by max(t): E N(t) = (t/tau)^alpha/Gamma(1+alpha) exactly (renewal at 0)."""
    t_max = float(t.max())
    with np.errstate(over="ignore"):
        per_grain = (float(np.exp(alpha * (math.log(t_max) - math.log(tau)))) if t_max > 0 else 0.0) / math.gamma(1.0 + alpha)
    events = n * (per_grain + 1.0 + t.size)
    default = t_max * (EXPECTED_JUMPS * math.gamma(1.0 + alpha)) ** (-1.0 / alpha) if t_max > 0 else 1.0
    if per_grain > t.size:
        faster = (f"A coarser tau gives the same MSD exactly at every t, and the same fractional density as tau -> 0: "
                  f"tau=None chooses {EXPECTED_JUMPS} jumps by max(t) (tau = {default:.3g}); or use fewer grains")
    else:
        faster = "Use fewer grains or fewer output times"
    _check_cost("ctrw", events, per_grain, n, t.size, CTRW_RATE, CTRW_WARN_EVENTS, CTRW_MAX_EVENTS, faster)
    gap = _longest_gap(t)
    with np.errstate(over="ignore"):
        spread = math.sqrt(2.0 * D_alpha * float(np.power(gap, alpha)) / math.gamma(1.0 + alpha))
    _check_spread("ctrw", spread, gap, L)


def check_renewal_cost(n, D, mean_f, mean_b, t, L) -> None:
    """Expected stays per grain by max(t): two per cycle of mean length τ̄_f + τ̄_b, plus the two
    it starts in; with an infinite-mean bed at most two per flowing stay, 2 (1 + max(t)/τ̄_f).
    The NumPy loop makes one pass per stay over the grains still running, so the time is
    ``events / RENEWAL_RATE`` plus ``RENEWAL_PASS_SECONDS`` per pass (the longest grain's stays)."""
    t_max = float(t.max())
    cycle = mean_f + mean_b
    per_grain = 2.0 + 2.0 * t_max / (cycle if math.isfinite(cycle) else mean_f)
    events = n * (per_grain + t.size)
    blocks = math.ceil(n / max(1, RENEWAL_BLOCK_PAIRS // t.size))
    passes = blocks * (per_grain + 6.0 * math.sqrt(per_grain) + 1.0)
    seconds = events / RENEWAL_RATE + passes * RENEWAL_PASS_SECONDS
    bound = "at most " if not math.isfinite(cycle) else ""
    what = (f"renewal: about {events:.3g} events ({n} grains x ({bound}{per_grain:.3g} expected stays + {t.size} output "
            f"times)) in {passes:.3g} NumPy passes, ~{_seconds(seconds, 1.0)} at the measured {RENEWAL_RATE:.0e} events/s "
            f"and {RENEWAL_PASS_SECONDS:.0e} s per pass")
    if per_grain > t.size and math.isfinite(cycle) and t_max > 1e3 * cycle:
        D_F = D * mean_f / cycle
        faster = (f"With max(t) = {t_max / cycle:.3g} mean cycles the grains are deep in the exchange limit: all of them "
                  f"spread as Fickian grains with D_F = D tau_f/(tau_f + tau_b) = {D_F:.6g}, and the per-mode answer is "
                  "memdiff.exact.renewal_modes; or use fewer grains or longer stays")
    elif per_grain > t.size:
        faster = "Use fewer grains or longer stays; memdiff.exact.renewal_modes gives the per-mode answer"
    else:
        faster = "Use fewer grains or fewer output times"
    if not seconds <= RENEWAL_MAX_SECONDS:
        raise ValueError(f"{what}; the limit is {_seconds(RENEWAL_MAX_SECONDS, 1.0)}. {faster}")
    if seconds > RENEWAL_WARN_SECONDS:
        warnings.warn(f"{what}. {faster}", RuntimeWarning, stacklevel=3)  # the caller of renewal
    gap = _longest_gap(t)
    _check_spread("renewal", math.sqrt(2.0 * D * gap), gap, L)


def check_gaussian_cost(name, n, n_t, seconds, work, faster) -> None:
    """Refuse (ValueError) an output above GAUSSIAN_MAX_VALUES values or a run estimated above
    GAUSSIAN_MAX_SECONDS; warn (RuntimeWarning) above GAUSSIAN_WARN_SECONDS."""
    values = n * n_t
    if values > GAUSSIAN_MAX_VALUES:
        raise ValueError(f"{name}: the positions would be n_particles x n_t = {n} x {n_t} = {values:.3g} values "
                         f"({8e-9 * values:.3g} GB); the limit is {GAUSSIAN_MAX_VALUES:.3g} values. Use fewer grains or "
                         "fewer output times")
    what = f"{name}: {work}, ~{_seconds(seconds, 1.0)}"
    if not seconds <= GAUSSIAN_MAX_SECONDS:
        raise ValueError(f"{what}; the limit is {_seconds(GAUSSIAN_MAX_SECONDS, 1.0)}. {faster}")
    if seconds > GAUSSIAN_WARN_SECONDS:
        warnings.warn(f"{what}. {faster}", RuntimeWarning, stacklevel=3)  # the caller of fbm/sbm
