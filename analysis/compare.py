"""Simulated apparent cohesion against the closed form (paper Eqs. 4, 14, 19; Fig. 15).

Per inclination delta, with the tensions measured in the same runs (T is per metre
of out-of-plane thickness, N/m, so T/B is a stress: docs/design.md, "2D by
constrained spheres"):

* T(delta) = mean over sigma3 of ``T_mid_at_failure_N_per_m`` of the complete
  delta cases (middle bag);
* T_v      = T(0), the same mean at delta = 0 (Eq. 15);
* c by Eq. (14) with T = T(delta)            -- ``apparent_cohesion``;
* c by Eq. (19) with T_v and lambda = cos 2delta -- ``apparent_cohesion_inclined``;
* c by Eq. (4),  c_T(0)(T_v) cos 2delta       -- ``apparent_cohesion_empirical``;
* c by Eq. (16) with T_v and the simulated stabilised lambda (extra);

all with phi = the calibration phi (the friction angle of the fill; the
paper's 24 deg if there is no calibration, noted) and B, H from the summaries'
``parameters.geometry.bag_width_m`` / ``bag_height_m``.  Pa inside; the
:class:`Comparison` fields are in kPa and N/m as named.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bagmodel import theory

from .envelopes import PAPER_PHI_DEG

__all__ = ["Comparison", "bag_geometry", "mean_tension_at_failure", "compare", "closest_prediction",
           "PAPER_C_KPA", "PAPER_LAMBDA", "PAPER_TV_N"]

PAPER_C_KPA = {0.0: 88.0, 30.0: 25.0, 45.0: 5.0}     # §4.4, Fig. 9 (phi = 24 deg)
PAPER_LAMBDA = {30.0: 0.47, 45.0: 0.13}              # §4.4, Fig. 13
PAPER_TV_N = 110.0                                    # §4.4, text on Fig. 15 ("110 N", read from Fig. 11)


def bag_geometry(results):
    """(B, H) in m from the first complete bagged case's parameters.geometry; (NaN, NaN) if none.

    Raises ValueError if complete cases disagree on B or H.
    """
    vals = set()
    for c in results.complete():
        if c.kind != "bagged":
            continue
        g = ((c.summary or {}).get("parameters") or {}).get("geometry") or {}
        if "bag_width_m" in g and "bag_height_m" in g:
            vals.add((float(g["bag_width_m"]), float(g["bag_height_m"])))
    if len(vals) > 1:
        raise ValueError(f"cases disagree on the bag geometry (B, H): {sorted(vals)}")
    return vals.pop() if vals else (math.nan, math.nan)


def mean_tension_at_failure(cases):
    """(mean, sample std, n) of T_mid_at_failure_N_per_m over complete cases, N/m."""
    v = np.array([float(c.get("T_mid_at_failure_N_per_m")) for c in cases if c.ok], float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan, 0
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0, int(v.size)


@dataclass(frozen=True)
class Comparison:
    """Closed-form cohesions of one delta beside the simulated one (kPa, N/m)."""

    delta_deg: float
    T_N_per_m: float           # mean T_mid at failure at this delta
    T_std_N_per_m: float
    T_v_N_per_m: float         # the same at delta = 0
    lambda_at_failure: float   # T / T_v
    cos2delta: float           # Eq. (18)
    phi_deg: float
    phi_source: str
    B_m: float
    H_m: float
    cT_eq14_kPa: float
    cT_eq19_kPa: float
    cT_eq4_kPa: float
    cT_eq16_lambda_sim_kPa: float


def _safe(f, *args):
    try:
        if not all(math.isfinite(float(a)) for a in args):
            return math.nan
        return float(f(*args)) / 1e3
    except ValueError:
        return math.nan


def compare(results, phi_deg=None, lambda_sim=None, phi_source="calibration"):
    """dict delta -> Comparison for every expected delta.

    phi_deg : friction angle of the fill, deg (the calibration phi); None -> the
        paper's 24 deg, recorded in ``phi_source``.
    lambda_sim : optional dict delta -> simulated stabilised lambda (for Eq. 16).
    phi_source : where phi_deg comes from (copied into each Comparison).
    """
    if phi_deg is None or not math.isfinite(phi_deg):
        phi_deg, phi_source = PAPER_PHI_DEG, "paper (no calibration)"
    B, H = bag_geometry(results)
    Tv, _, _ = mean_tension_at_failure(results.bagged(0))
    out = {}
    for d in results.deltas:
        T, Tsd, _ = mean_tension_at_failure(results.bagged(d))
        lam_s = (lambda_sim or {}).get(d, math.nan)
        out[d] = Comparison(
            delta_deg=d, T_N_per_m=T, T_std_N_per_m=Tsd, T_v_N_per_m=Tv,
            lambda_at_failure=T / Tv if Tv and math.isfinite(Tv) and Tv > 0 else math.nan,
            cos2delta=float(theory.reduction_factor(d)), phi_deg=float(phi_deg),
            phi_source=phi_source, B_m=B, H_m=H,
            cT_eq14_kPa=_safe(theory.apparent_cohesion, d, T, B, H, phi_deg),
            cT_eq19_kPa=_safe(theory.apparent_cohesion_inclined, d, Tv, B, H, phi_deg),
            cT_eq4_kPa=_safe(theory.apparent_cohesion_empirical, d, Tv, B, H, phi_deg),
            cT_eq16_lambda_sim_kPa=_safe(theory.apparent_cohesion_lambda, d, Tv, lam_s, B, H, phi_deg),
        )
    return out


def closest_prediction(c_sim_kPa, comparison):
    """Sorted list of (label, c_pred_kPa, c_pred - c_sim) over Eqs. 14, 19, 4, closest first."""
    preds = [("Eq. (14)", comparison.cT_eq14_kPa), ("Eq. (19)", comparison.cT_eq19_kPa),
             ("Eq. (4)", comparison.cT_eq4_kPa)]
    rows = [(k, v, v - c_sim_kPa) for k, v in preds if math.isfinite(v) and math.isfinite(c_sim_kPa)]
    return sorted(rows, key=lambda r: abs(r[2]))
