"""Bag tension and its reduction factor lambda (paper Eq. 15, Figs. 12–14).

T is the mean link tension around one bag's circumference, in N per metre of
out-of-plane thickness (``T_mid_N_per_m`` = middle bag = bag 1;
``T_bag<i>_N_per_m``), recorded against the axial strain eps1 (a fraction).

Reduction factor (Eq. 15): lambda(delta, sigma3, eps1) = T_mid(delta)/T_mid(0)
at the same eps1 and sigma3.  Both series are interpolated linearly on a common
eps1 grid from 0 to the smaller of the two final strains, cut (``cut=``):

* ``"reference_failure"`` (default): at the failure strain of the delta = 0
  run (``eps1_at_failure``, peak or bag break) and at the bag break of the
  delta run -- T_v of Eq. (15) is the tension at failure of the delta = 0 run,
  and beyond it T(0) is a post-failure (often collapsing) tension;
* ``"bag_break"``: only at the failure strain of a run that failed by a bag break;
* ``"none"``: no cut.  At small strain T(0) is near zero and the ratio
is noise, so lambda starts where T(0) first reaches ``start_fraction`` (default
0.10) of its maximum over the grid; before that it is NaN.

Stabilised lambda (the paper's "stabilized value", Fig. 13):

    lambda_ref = mean of lambda over the last half of the valid range
                 [eps_start, eps_end];
    eps_a      = smallest grid strain beyond which lambda stays within
                 +-``band`` (default 0.05) of lambda_ref;
    lambda_s   = mean of lambda over [eps_a, eps_end]  (spread: its std).

(The in-band end of a steep approach is inside [eps_a, eps_end], so lambda_s can
be biased by a small fraction of ``band`` towards the approach side.)

The plateau is flagged ``stabilised=False`` when [eps_a, eps_end] is shorter
than ``min_plateau`` (default 0.2) of the valid range, i.e. lambda is still
drifting at the end of the run; lambda_s is then lambda_ref, the mean over the
last half (eps_a is then the start of that half).

Per delta, the stabilised values are averaged over sigma3 (mean, sample std,
min, max).  Against Eq. (18), lambda = cos 2delta: the least-squares scale a of
lambda = a cos 2delta, a = sum(lambda c)/sum(c^2) with c = cos 2delta, and the
RMS misfit of lambda = cos 2delta, both over delta > 0 (lambda(0) = 1 by
definition).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from bagmodel.cases import seed_sort_key
import numpy as np

from bagmodel.theory import reduction_factor

__all__ = ["tension_series", "LambdaSeries", "Plateau", "LambdaSummary", "CosFit",
           "lambda_series", "plateau", "bag_break_strain", "first_break_strain", "lambda_table",
           "lambda_by_delta", "fit_cos2delta", "failure_strain", "CUTS",
           "START_FRACTION", "BAND", "MIN_PLATEAU", "N_GRID"]

START_FRACTION = 0.10
BAND = 0.05
MIN_PLATEAU = 0.2
N_GRID = 301


def tension_series(case, column="T_mid_N_per_m"):
    """(eps1, T) of one case, eps1 a fraction, T in N/m; arrays sorted by eps1 with duplicates removed.

    ``column``: ``T_mid_N_per_m`` or ``T_bag<i>_N_per_m``.  Returns (None, None)
    when the series or column is absent.
    """
    s = case.series
    if s is None or "eps1" not in s or column not in s:
        return None, None
    e = np.asarray(s["eps1"], float)
    t = np.asarray(s[column], float)
    ok = np.isfinite(e) & np.isfinite(t)
    e, t = e[ok], t[ok]
    e, idx = np.unique(e, return_index=True)
    return e, t[idx]


def first_break_strain(case):
    """eps1 at the first record with more broken links than the first record; inf if none."""
    s = case.series
    if s is None or "broken_links" not in s or len(s["broken_links"]) == 0:
        return math.inf
    b = np.asarray(s["broken_links"], float)
    i = np.flatnonzero(b > b[0])
    return float(s["eps1"][i[0]]) if i.size else math.inf


def bag_break_strain(case):
    """eps1 at failure when the run failed by a bag break (summary ``failure``), else inf."""
    if case.get("failure", "") != "bag_break":
        return math.inf
    e = float(case.get("eps1_at_failure"))
    return e if math.isfinite(e) else math.inf


@dataclass(frozen=True)
class LambdaSeries:
    """lambda(eps1) of one delta at one sigma3.

    eps1      common grid (fraction)
    T0, T     T_mid(0) and T_mid(delta) on the grid, N/m
    lam       T/T0, NaN where T0 < start_fraction * max(T0)
    eps_start first strain with a defined lambda (NaN if none)
    eps_end   last grid strain (fraction)
    """

    delta_deg: float
    sigma3_kPa: float
    eps1: np.ndarray
    T0: np.ndarray
    T: np.ndarray
    lam: np.ndarray
    eps_start: float
    eps_end: float
    start_fraction: float


def failure_strain(case):
    """eps1_at_failure of a case (any failure kind), inf if not a finite number."""
    e = float(case.get("eps1_at_failure"))
    return e if math.isfinite(e) else math.inf


CUTS = ("reference_failure", "bag_break", "none")


def lambda_series(case0, case, start_fraction=START_FRACTION, n_grid=N_GRID, column="T_mid_N_per_m",
                  cut=CUTS[0]):
    """lambda(eps1) = T(case)/T(case0) on a common grid (see module docstring); None if impossible.

    case0 : the delta = 0 case (reference), case : the delta case, same sigma3.
    """
    if cut not in CUTS:
        raise ValueError(f"cut={cut!r} is not one of {CUTS}")
    e0, t0 = tension_series(case0, column)
    e1, t1 = tension_series(case, column)
    if e0 is None or e1 is None or e0.size < 2 or e1.size < 2:
        return None
    hi = min(e0[-1], e1[-1])
    if cut == "reference_failure":
        hi = min(hi, failure_strain(case0), bag_break_strain(case))
    elif cut == "bag_break":
        hi = min(hi, bag_break_strain(case0), bag_break_strain(case))
    lo = max(e0[0], e1[0])
    if not hi > lo:
        return None
    grid = np.linspace(lo, hi, int(n_grid))
    T0 = np.interp(grid, e0, t0)
    T = np.interp(grid, e1, t1)
    lam = np.full_like(grid, np.nan)
    tmax = float(np.max(T0))
    eps_start = math.nan
    if tmax > 0.0:
        above = np.flatnonzero(T0 >= start_fraction * tmax)
        if above.size:
            i0 = int(above[0])
            eps_start = float(grid[i0])
            with np.errstate(divide="ignore", invalid="ignore"):
                lam[i0:] = np.where(T0[i0:] > 0.0, T[i0:] / T0[i0:], np.nan)
    return LambdaSeries(delta_deg=float(case.delta_deg), sigma3_kPa=float(case.sigma3_kPa),
                        eps1=grid, T0=T0, T=T, lam=lam, eps_start=eps_start,
                        eps_end=float(grid[-1]), start_fraction=start_fraction)


@dataclass(frozen=True)
class Plateau:
    """Stabilised lambda of one LambdaSeries (see module docstring)."""

    value: float
    std: float
    eps_a: float
    eps_end: float
    lambda_ref: float
    stabilised: bool


def plateau(eps1, lam, band=BAND, min_plateau=MIN_PLATEAU):
    """Stabilised value of lam(eps1) (module docstring); NaN Plateau if fewer than 3 defined points."""
    e = np.asarray(eps1, float)
    y = np.asarray(lam, float)
    ok = np.isfinite(y)
    e, y = e[ok], y[ok]
    if y.size < 3:
        return Plateau(math.nan, math.nan, math.nan, math.nan, math.nan, False)
    e_s, e_e = float(e[0]), float(e[-1])
    half = e >= 0.5 * (e_s + e_e)
    ref = float(np.mean(y[half]))
    out = np.abs(y - ref) > band
    # first index after the last point outside the band
    ia = int(np.flatnonzero(out)[-1]) + 1 if np.any(out) else 0
    if ia >= y.size:                  # the last point itself is outside the band
        ia = y.size - 1
    span = e_e - e_s
    stab = bool(span > 0 and e_e - float(e[ia]) >= min_plateau * span and not out[-1])
    sel = np.arange(ia, y.size) if stab else np.flatnonzero(half)
    val = float(np.mean(y[sel]))
    std = float(np.std(y[sel], ddof=1)) if sel.size > 1 else 0.0
    return Plateau(value=val, std=std, eps_a=float(e[sel[0]]), eps_end=e_e, lambda_ref=ref,
                   stabilised=stab)


def lambda_table(results, start_fraction=START_FRACTION, band=BAND, min_plateau=MIN_PLATEAU,
                 n_grid=N_GRID, cut=CUTS[0]):
    """dict (delta, sigma3, seed) -> (LambdaSeries, Plateau) for every delta > 0, sigma3 and
    packing seed where both the delta case and the delta = 0 case of that sigma3 and seed are
    complete (seed None for folders without one).  Pairs that cannot be formed are listed
    in the second return value as (delta, sigma3, reason)."""
    table, skipped = {}, []
    for d in results.deltas:
        if d == 0:
            continue
        for s in results.sigma3s:
            for seed in results.seeds:
                c = results.case(d, s, seed=seed)
                c0 = results.case(0, s, seed=seed)
                if c is None or not c.ok:
                    skipped.append((d, s, f"{c.name if c else 'case'} not complete"))
                    continue
                if c0 is None or not c0.ok:
                    skipped.append((d, s, f"{c0.name if c0 else 'the δ = 0 case'} not complete"))
                    continue
                ls = lambda_series(c0, c, start_fraction, n_grid, cut=cut)
                if ls is None:
                    skipped.append((d, s, f"{c.name}: no common strain range"))
                    continue
                table[(d, s, seed)] = (ls, plateau(ls.eps1, ls.lam, band, min_plateau))
    return table, skipped


@dataclass(frozen=True)
class LambdaSummary:
    """Stabilised lambda of one delta over its sigma3 values."""

    delta_deg: float
    mean: float
    std: float              # sample std over sigma3 (0 with one value, NaN with none)
    min: float
    max: float
    n: int
    all_stabilised: bool
    per_sigma3: dict        # sigma3_kPa -> stabilised lambda (mean over seeds)
    per_seed: dict = None   # seed -> stabilised lambda (mean over sigma3): the samples of a CI


def lambda_by_delta(table, deltas):
    """dict delta -> LambdaSummary from a :func:`lambda_table`; delta = 0 is exactly 1."""
    out = {}
    for d in deltas:
        if d == 0:
            out[d] = LambdaSummary(0.0, 1.0, 0.0, 1.0, 1.0, 0, True, {}, {})
            continue
        rows = [(s, seed, p.value) for (dd, s, seed), (_, p) in table.items()
                if dd == d and math.isfinite(p.value)]
        stab = all(p.stabilised for (dd, _, _), (_, p) in table.items() if dd == d)
        per = {s: float(np.mean([v for ss, _, v in rows if ss == s])) for s in sorted({r[0] for r in rows})}
        per_seed = {seed: float(np.mean([v for _, sd, v in rows if sd == seed]))
                    for seed in sorted({r[1] for r in rows}, key=seed_sort_key)}
        v = np.array(list(per.values()), float)
        if v.size == 0:
            out[d] = LambdaSummary(d, math.nan, math.nan, math.nan, math.nan, 0, False, {}, {})
        else:
            out[d] = LambdaSummary(d, float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0,
                                   float(v.min()), float(v.max()), int(v.size), stab, per, per_seed)
    return out


@dataclass(frozen=True)
class CosFit:
    """lambda(delta) against Eq. (18) over delta > 0 with a finite lambda."""

    a: float              # least-squares scale in lambda = a cos 2delta
    a_stderr: float
    rms_cos2delta: float  # RMS of lambda - cos 2delta
    rms_scaled: float     # RMS of lambda - a cos 2delta
    n: int


def fit_cos2delta(summaries):
    """Fit lambda = a cos 2delta (no intercept) to LambdaSummary means; NaN CosFit if no data."""
    d = np.array([s.delta_deg for s in summaries.values() if s.delta_deg > 0 and math.isfinite(s.mean)])
    y = np.array([s.mean for s in summaries.values() if s.delta_deg > 0 and math.isfinite(s.mean)])
    if d.size == 0:
        return CosFit(math.nan, math.nan, math.nan, math.nan, 0)
    c = np.asarray(reduction_factor(d), float).reshape(-1)
    rms0 = float(np.sqrt(np.mean((y - c) ** 2)))
    cc = float(np.sum(c * c))
    if cc <= 0.0:
        return CosFit(math.nan, math.nan, rms0, math.nan, int(d.size))
    a = float(np.sum(c * y) / cc)
    r = y - a * c
    rms1 = float(np.sqrt(np.mean(r ** 2)))
    se = float(np.sqrt(np.sum(r ** 2) / (d.size - 1) / cc)) if d.size > 1 else math.nan
    return CosFit(a, se, rms0, rms1, int(d.size))
