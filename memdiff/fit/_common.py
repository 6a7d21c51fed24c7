"""What :func:`~memdiff.fit.fit_msd` and :func:`~memdiff.fit.fit_profiles` share: starting
points built from an MSD curve."""

from __future__ import annotations

import math

import numpy as np

from ..analysis import fit_power_law


def starts_from_data(model, t, m):
    """Starting points from the data: slopes for D, a power-law fit for alpha, a log-spread of
    memory rates across the window for Jeffreys (its least-squares surface has several basins)."""
    pos = (t > 0) & (m > 0)
    tp, mp = t[pos], m[pos]
    if tp.size == 0:
        raise ValueError(f"p0 is needed: the data hold no point with t > 0 and msd > 0 (model {model.name!r})")
    D_mean = float(np.median(mp / (2.0 * tp)))
    names = set(model.names)
    if names == {"D"}:
        return [{"D": D_mean}]
    if names == {"D_alpha", "alpha"}:
        if tp.size >= 3:
            pl = fit_power_law(tp, mp, t_min=tp[0], t_max=tp[-1])
            alpha = min(max(pl.exponent, 0.05), 0.95)
            D_alpha = pl.prefactor * math.gamma(1.0 + alpha) / 2.0
        else:
            alpha, D_alpha = 0.5, float(mp[-1] * math.gamma(1.5) / (2.0 * math.sqrt(tp[-1])))
        return [{"alpha": alpha, "D_alpha": D_alpha}, {"alpha": 0.9, "D_alpha": D_mean}]
    if names == {"K", "alpha"}:  # Gaussian anomalous spreading, MSD 2 K t^alpha with alpha in (0, 2)
        alpha, K = 0.5, float(mp[-1] / (2.0 * math.sqrt(tp[-1])))
        if tp.size >= 3:
            pl = fit_power_law(tp, mp, t_min=tp[0], t_max=tp[-1])
            alpha = min(max(pl.exponent, 0.05), 1.95)
            K = pl.prefactor / 2.0
        return [{"alpha": alpha, "K": K}, {"alpha": 1.0, "K": D_mean}]
    if names == {"D", "k", "beta"}:
        D0 = float(mp[0] / (2.0 * tp[0]))
        if tp.size >= 2:
            DF0 = float((mp[-1] - mp[-2]) / (2.0 * (tp[-1] - tp[-2])))
        else:
            DF0 = D0 / 2.0
        if not 0.0 < DF0 < 0.9 * D0:
            DF0 = 0.5 * D0
        beta0 = DF0 / (D0 - DF0)
        rates = np.geomspace(0.3 / tp[-1], 3.0 / tp[0], 7)
        return [{"D": D0, "beta": beta0, "k": float(a / (1.0 + beta0))} for a in rates]
    raise ValueError(f"p0 is needed to fit model {model.name!r} (parameters {list(model.names)})")
