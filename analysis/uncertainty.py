"""Uncertainty over independent packings (seeds): 95 % intervals of c, phi and lambda.

A study runs every case (delta, sigma3) with N independent packings (seeds).
One packing's cohesion carries a chaotic scatter of about +-15 %, which the
fit-only standard errors of :func:`analysis.mohr.fit_envelope` do not see
(they only see the residuals about one line).  The seed is the independent
unit, so the intervals here resample or average over *seeds*, each seed
bringing all of its sigma3 points.

Units: the inputs and outputs of this module are in kPa and degrees (as the
summaries and the report); they are converted to Pa for
:func:`analysis.mohr.fit_envelope`, which works in Pa, and back.

The envelope is the paper's, fitted by ``analysis.mohr.fit_envelope``::

    sigma1f = K_p sigma3 + 2 c sqrt(K_p),   K_p = (1 + sin phi)/(1 - sin phi)

Index
-----
envelope_by_seed(points, phi_deg=None)
    the fit on all points at once (c, phi, fit-only standard errors) and the
    per-seed estimates (c, phi of each seed's own points).
seed_bootstrap_ci(points, phi_deg=None, calib_points=None, confidence=0.95,
                  n_resamples=1999, random_state=None, method="BCa")
    bootstrap over seeds with ``scipy.stats.bootstrap``; optionally refits the
    calibration phi from the resampled seeds' unbagged runs.
seed_t_ci(per_seed_values, confidence=0.95)
    mean +- t_{n-1} s/sqrt(n) of per-seed estimates.
c_interval(points, phi_deg=None, calib_points=None, confidence=0.95,
           n_resamples=1999, random_state=None)
    THE interval to report for c: the t-interval below
    ``T_INTERVAL_BELOW_N_SEEDS`` seeds, the bootstrap from there on; both
    are always returned side by side.
lambda_ci(per_seed_lambda, confidence=0.95, n_resamples=1999, random_state=None)
    the same choice for lambda(delta) = T(delta)/T(0) from per-seed values.
seeds_for_precision(per_seed_c_kPa, target_half_width_kPa, confidence=0.95)
    the smallest n with t_{n-1} s/sqrt(n) <= target.
seed_bootstrap_parts(...), fill_bootstrap_interval(out, res, theta), BOOTSTRAP_METHODS
    the pieces of seed_bootstrap_ci that ``analysis.coverage`` reuses to read
    every bootstrap method off the same resamples.

Why t below 30 seeds
--------------------
The choice in :func:`c_interval` and :func:`lambda_ci` rests on measured
coverage (``analysis/coverage.py``, whose docstring holds the table;
``/usr/bin/python3 -m analysis.coverage`` reprints it): in synthetic studies
the bootstrap over seeds (percentile, basic and BCa alike) UNDERCOVERS at
small seed counts -- 0.70-0.79 of nominal-95 % intervals contain the true
c at 3 seeds, and only 0.90-0.925 at 20 -- while the t-interval of the
per-seed estimates is at its nominal rate at every n measured (3 to 40).  So
the t-interval is returned for n_seeds < 30 (``T_INTERVAL_BELOW_N_SEEDS``)
and the BCa bootstrap from 30 seeds on; both are always returned side by
side.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

from bagmodel.cases import seed_sort_key

from .mohr import envelope_c_phi, fit_envelope

__all__ = ["envelope_by_seed", "seed_bootstrap_ci", "seed_t_ci", "c_interval", "lambda_ci",
           "seeds_for_precision", "seed_bootstrap_parts", "fill_bootstrap_interval",
           "T_INTERVAL_BELOW_N_SEEDS", "DEFAULT_BOOTSTRAP_METHOD", "DEFAULT_N_RESAMPLES",
           "BOOTSTRAP_METHODS"]

_KPA = 1e3

#: c_interval / lambda_ci use the t-interval when n_seeds < this (measured: analysis/coverage.py)
T_INTERVAL_BELOW_N_SEEDS = 30
#: scipy.stats.bootstrap method used by default (see seed_bootstrap_ci)
DEFAULT_BOOTSTRAP_METHOD = "BCa"
DEFAULT_N_RESAMPLES = 1999

#: the scipy.stats.bootstrap methods accepted, by lower-case name
BOOTSTRAP_METHODS = {"percentile": "percentile", "basic": "basic", "bca": "BCa"}


# ------------------------------------------------------------------ input checks

def _check_confidence(confidence):
    try:
        conf = float(confidence)
    except (TypeError, ValueError):
        raise ValueError(f"confidence={confidence!r} is not a number; "
                         "accepted range is the open interval (0, 1)") from None
    if not (math.isfinite(conf) and 0.0 < conf < 1.0):
        raise ValueError(f"confidence={confidence!r} is outside the accepted range (0, 1)")
    return conf


def _check_n_resamples(n_resamples):
    try:
        n = int(n_resamples)
    except (TypeError, ValueError):
        n = None
    if n is None or n != n_resamples or n < 1:
        raise ValueError(f"n_resamples={n_resamples!r} is outside the accepted range: "
                         "an integer >= 1")
    return n


def _check_method(method):
    m = BOOTSTRAP_METHODS.get(str(method).lower())
    if m is None:
        raise ValueError(f"method={method!r} is not accepted; accepted: 'percentile', 'basic', 'BCa'")
    return m


def _check_phi(phi_deg):
    if phi_deg is None:
        return None
    try:
        phi = float(phi_deg)
    except (TypeError, ValueError):
        raise ValueError(f"phi_deg={phi_deg!r} is not a number; accepted range (0, 90) degrees") from None
    if not (math.isfinite(phi) and 0.0 < phi < 90.0):
        raise ValueError(f"phi_deg={phi_deg!r} is outside the accepted range (0, 90) degrees")
    return phi


def _group(points, name="points"):
    """dict seed -> (sigma3_Pa, sigma1f_Pa) arrays, in seed order (None first, then numbers
    ascending, then any other label by its text), whatever the order of ``points``."""
    if points is None:
        raise ValueError(f"{name} is None; expected a list of (seed, sigma3_kPa, sigma1f_kPa)")
    groups = {}
    for i, p in enumerate(points):
        try:
            seed, s3, s1 = p
        except (TypeError, ValueError):
            raise ValueError(f"{name}[{i}]={p!r} is not a (seed, sigma3_kPa, sigma1f_kPa) triple") from None
        try:
            s3, s1 = float(s3), float(s1)
        except (TypeError, ValueError):
            raise ValueError(f"{name}[{i}]={p!r}: sigma3_kPa and sigma1f_kPa must be numbers") from None
        if not (math.isfinite(s3) and math.isfinite(s1)):
            raise ValueError(f"{name}[{i}]={p!r}: sigma3_kPa and sigma1f_kPa must be finite")
        try:
            groups.setdefault(seed, ([], []))
        except TypeError:
            raise ValueError(f"{name}[{i}]: seed {seed!r} is not hashable") from None
        groups[seed][0].append(s3 * _KPA)
        groups[seed][1].append(s1 * _KPA)
    return {k: (np.array(groups[k][0]), np.array(groups[k][1])) for k in sorted(groups, key=seed_sort_key)}


def _pair(groups, cal):
    """The seeds with both bagged and calibration runs: (groups, cal) restricted to them, in seed
    order, and the seeds dropped from either side (a packing without its calibration cannot
    carry its own phi)."""
    common = [k for k in groups if k in cal]
    dropped = [k for k in groups if k not in cal] + [k for k in cal if k not in groups]
    return {k: groups[k] for k in common}, {k: cal[k] for k in common}, dropped


def _fit(x, y, phi):
    """fit_envelope or None when the data cannot be fitted (too few points, slope <= 1, ...)."""
    if x.size < (1 if phi is not None else 2):
        return None
    try:
        return fit_envelope(x, y, phi_deg=phi)
    except ValueError:
        return None


def _finite_values(values, name):
    if values is None:
        raise ValueError(f"{name} is None; expected a sequence of numbers (None entries allowed)")
    out = []
    for i, v in enumerate(values):
        if v is None:
            continue
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{name}[{i}]={v!r} is not a number") from None
        if math.isfinite(f):
            out.append(f)
    return np.array(out, dtype=float)


def _num(x):
    return None if x is None else float(x)


# ------------------------------------------------------------------ fits

def envelope_by_seed(points, phi_deg=None):
    """Envelope of all points at once plus the per-seed envelopes.

    Equation (``analysis.mohr.fit_envelope``, stresses converted kPa -> Pa):
        sigma1f = K_p sigma3 + 2 c sqrt(K_p),  K_p = (1 + sin phi)/(1 - sin phi)
    fitted by least squares to ALL (sigma3, sigma1f) points of all seeds,
    phi held at ``phi_deg`` (degrees, in (0, 90)) or fitted when None.

    points : list of (seed, sigma3_kPa, sigma1f_kPa); seed any hashable label.

    Returns a dict (kPa, degrees):
        c_kPa, phi_deg            pooled fit (None when it cannot be made)
        c_stderr_kPa, phi_stderr_deg
                                  fit-only standard errors, exactly mohr.py's
                                  (delta method; NaN without degrees of freedom,
                                  phi_stderr_deg = 0 with phi fixed).  They ignore
                                  the seed-to-seed scatter: do not use them as
                                  the uncertainty over packings.
        n_points, n_seeds, phi_fixed
        per_seed                  list (in seed order) of dicts
                                  seed, n_points, c_kPa, phi_deg; c_kPa/phi_deg
                                  None when the seed has fewer points than the fit
                                  needs (2 with phi free, 1 with phi fixed) or its
                                  points cannot be fitted (slope <= 1, equal sigma3)
        per_seed_c_kPa, per_seed_phi_deg   the same values as two lists
        notes                     why a fit is missing
    """
    phi = _check_phi(phi_deg)
    groups = _group(points)
    notes = []
    x = np.concatenate([g[0] for g in groups.values()]) if groups else np.zeros(0)
    y = np.concatenate([g[1] for g in groups.values()]) if groups else np.zeros(0)
    fit = _fit(x, y, phi)
    if fit is None:
        notes.append(f"pooled fit impossible with {x.size} point(s) "
                     f"({'phi fixed' if phi is not None else 'phi free'})")
    per = []
    for seed, (xs, ys) in groups.items():
        f = _fit(xs, ys, phi)
        if f is None:
            notes.append(f"seed {seed!r}: {xs.size} point(s), no per-seed fit")
        per.append(dict(seed=seed, n_points=int(xs.size),
                        c_kPa=None if f is None else f.c_Pa / _KPA,
                        phi_deg=None if f is None else f.phi_deg))
    return dict(
        c_kPa=None if fit is None else fit.c_Pa / _KPA,
        phi_deg=None if fit is None else fit.phi_deg,
        c_stderr_kPa=None if fit is None else fit.c_stderr_Pa / _KPA,
        phi_stderr_deg=None if fit is None else fit.phi_stderr_deg,
        n_points=int(x.size), n_seeds=len(groups), phi_fixed=phi is not None,
        per_seed=per,
        per_seed_c_kPa=[p["c_kPa"] for p in per],
        per_seed_phi_deg=[p["phi_deg"] for p in per],
        notes=tuple(notes))


# ------------------------------------------------------------------ bootstrap

def _resample_fitter(groups, phi, cal_groups):
    """statistic(idx[, idx_cal]) -> c_kPa (phi fixed) or [c_kPa, phi_deg]; NaN where unfittable."""
    xs = [g[0] for g in groups.values()]
    ys = [g[1] for g in groups.values()]
    if cal_groups is not None:
        cxs = [g[0] for g in cal_groups.values()]
        cys = [g[1] for g in cal_groups.values()]
    nan_out = math.nan if (phi is not None and cal_groups is None) else [math.nan, math.nan]

    def pooled(idx, xl, yl):
        idx = np.asarray(idx).astype(int)
        return (np.concatenate([xl[i] for i in idx]), np.concatenate([yl[i] for i in idx]))

    def statistic(idx, idx_cal=None):
        # envelope_c_phi: fit_envelope's c and phi to the last bit, without its standard errors
        use_phi = phi
        if cal_groups is not None:
            cf = envelope_c_phi(*pooled(idx if idx_cal is None else idx_cal, cxs, cys), None)
            if cf is None:
                return nan_out
            use_phi = cf[1]
        f = envelope_c_phi(*pooled(idx, xs, ys), use_phi)
        if f is None:
            return nan_out
        if phi is not None and cal_groups is None:
            return f[0] / _KPA
        return [f[0] / _KPA, f[1]]

    return statistic


def seed_bootstrap_parts(points, phi_deg, calib_points, confidence, n_resamples, random_state, method):
    """The core of :func:`seed_bootstrap_ci`, with its pieces: (result, res, data, statistic).

    result    : the dict :func:`seed_bootstrap_ci` returns (same arguments, same checks);
    res       : the ``scipy.stats.BootstrapResult`` (None when no bootstrap was made);
    data, statistic : what was passed to ``scipy.stats.bootstrap`` (None when it was not
                reached), so another interval method can be read off the same resamples
                (``bootstrap_result=res``, then :func:`fill_bootstrap_interval`).
    """
    conf = _check_confidence(confidence)
    n_res = _check_n_resamples(n_resamples)
    meth = _check_method(method)
    phi = _check_phi(phi_deg)
    if phi is not None and calib_points is not None:
        raise ValueError(f"phi_deg={phi_deg!r} and calib_points given: give phi_deg (phi fixed) "
                         "or calib_points (phi calibrated from the unbagged runs), not both")
    groups = _group(points)
    cal = _group(calib_points, "calib_points") if calib_points is not None else None
    phi_source = "fixed" if phi is not None else ("calibrated" if cal is not None else "free")
    out = dict(c_ci95_kPa=None, phi_ci95_deg=None, n_seeds=len(groups), method=meth,
               c_kPa=None, phi_deg=phi, phi_source=phi_source, calib_resampling=None,
               n_resamples=n_res, n_failed_resamples=None, confidence=conf, notes=())
    if len(groups) < 2:
        out["notes"] = (f"{len(groups)} seed(s): a bootstrap over seeds needs >= 2",)
        return out, None, None, None
    if cal is not None:
        g2, c2, dropped = _pair(groups, cal)
        if len(g2) >= 2:
            # same packings labels: resample the seeds jointly (a seed brings both its runs);
            # seeds without both runs are left out, so every delta is on the same basis
            groups, cal = g2, c2
            out["calib_resampling"] = "paired"
            out["n_seeds"] = len(groups)
            if dropped:
                out["notes"] = (f"seeds without both bagged and calibration runs left out: "
                                f"{', '.join(map(str, dropped))}",)
        else:
            out["calib_resampling"] = "independent"
            if len(cal) < 2:
                out["notes"] = (f"{len(cal)} calibration seed(s): the bootstrap needs >= 2",)
                return out, None, None, None
    statistic = _resample_fitter(groups, phi, cal)
    idx = np.arange(len(groups))
    data = (idx,) if out["calib_resampling"] != "independent" else (idx, np.arange(len(cal)))
    theta = np.atleast_1d(np.asarray(statistic(*data), dtype=float))
    out["c_kPa"] = _num(theta[0]) if math.isfinite(theta[0]) else None
    if theta.size > 1 and math.isfinite(theta[1]):
        out["phi_deg"] = float(theta[1])
    if not np.all(np.isfinite(theta)):
        out["notes"] = ("the fit on all seeds cannot be made",)
        return out, None, data, statistic
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")        # DegenerateDataWarning / invalid-value: handled below
        res = stats.bootstrap(data, statistic, n_resamples=n_res, vectorized=False, paired=False,
                              confidence_level=conf, method=meth, random_state=random_state)
    fill_bootstrap_interval(out, res, theta)
    return out, res, data, statistic


def fill_bootstrap_interval(out, res, theta):
    """Write the interval of a ``scipy.stats.BootstrapResult`` into a seed_bootstrap_ci dict.

    out   : the result dict (updated in place: c_ci95_kPa, phi_ci95_deg unless phi is fixed,
            n_failed_resamples, notes);
    res   : the BootstrapResult; theta : the statistic on all seeds (c_kPa[, phi_deg]).
    Any unfittable resample gives no interval; a distribution without spread gives the point
    interval [min, max]; a non-finite scipy interval gives None with a note.
    """
    dist = np.atleast_2d(np.asarray(res.bootstrap_distribution, dtype=float))
    lo = np.atleast_1d(np.asarray(res.confidence_interval.low, dtype=float))
    hi = np.atleast_1d(np.asarray(res.confidence_interval.high, dtype=float))
    bad = ~np.all(np.isfinite(dist), axis=0)
    out["n_failed_resamples"] = int(np.sum(bad))
    notes = list(out["notes"])
    if out["n_failed_resamples"]:
        notes.append(f"{out['n_failed_resamples']} of {dist.shape[1]} resamples could not be "
                     "fitted (a resample of seeds with too few sigma3): no bootstrap interval")
    ci = []
    for k in range(dist.shape[0]):
        d = dist[k]
        if out["n_failed_resamples"]:
            ci.append(None)
            continue
        scale = max(1.0, abs(float(theta[k])))
        if float(np.ptp(d)) <= 1e-11 * scale:
            # degenerate bootstrap distribution (no scatter between seeds): the interval is a point
            ci.append([float(d.min()), float(d.max())])
        elif math.isfinite(lo[k]) and math.isfinite(hi[k]):
            ci.append([float(lo[k]), float(hi[k])])
        else:
            notes.append("the bootstrap interval could not be computed (degenerate distribution)")
            ci.append(None)
    out["c_ci95_kPa"] = ci[0]
    if out["phi_source"] != "fixed":
        out["phi_ci95_deg"] = ci[1]
    out["notes"] = tuple(notes)


def seed_bootstrap_ci(points, phi_deg=None, calib_points=None, confidence=0.95,
                      n_resamples=DEFAULT_N_RESAMPLES, random_state=None,
                      method=DEFAULT_BOOTSTRAP_METHOD):
    """Bootstrap interval over seeds of c (kPa) and phi (degrees).

    Statistic of one resample: the seeds are drawn with replacement (an index
    array of the seeds, resampled by ``scipy.stats.bootstrap`` with
    ``vectorized=False``); every drawn seed brings all its sigma3 points, and
    the envelope sigma1f = K_p sigma3 + 2 c sqrt(K_p),
    K_p = (1 + sin phi)/(1 - sin phi), is refitted to the pooled points
    (``analysis.mohr.fit_envelope``, Pa inside, kPa out):

    * ``phi_deg`` given: phi held fixed, only c resampled (phi_ci95_deg None);
    * ``phi_deg`` None, no ``calib_points``: c and phi fitted together;
    * ``phi_deg`` None with ``calib_points`` (list of (seed, sigma3_kPa,
      sigma1f_kPa) of the unbagged runs): phi is CALIBRATED -- in every
      resample the calibration phi is the phi-free fit of the resampled seeds'
      calibration points, and c is refitted with phi fixed at it, so the
      uncertainty of the calibration phi propagates into c; phi_ci95_deg is the
      interval of the calibration phi.  When the calibration seeds carry the
      same labels as the bagged seeds the two are resampled jointly
      ("paired": a drawn seed brings its bagged and its unbagged runs);
      otherwise they are resampled independently (two samples).
      Giving both phi_deg and calib_points is a ValueError.

    Method: ``method`` is passed to ``scipy.stats.bootstrap``; the default is
    BCa (bias-corrected and accelerated).  Why: c = b/(2 sqrt(a)) and
    phi = asin((a - 1)/(a + 1)) are non-linear functions of the fitted line,
    and with a calibrated phi c also depends non-linearly on the resampled
    calibration, so the bootstrap distribution can be biased and skewed; BCa
    corrects both (second-order accurate), whereas the percentile interval
    corrects neither and the basic interval mirrors the skew.  Measured
    (analysis/coverage.py): from 5 seeds on the three methods agree within the
    Monte Carlo error of 200 studies (+-0.015 to 0.02), and ALL of them undercover below
    about 30 seeds (about 0.70-0.77 at n = 3, where BCa is not better: its
    jackknife acceleration from 3 leave-one-out fits is itself noise).  No
    choice of bootstrap method fixes small n -- use :func:`c_interval`, which
    returns the t-interval below ``T_INTERVAL_BELOW_N_SEEDS`` seeds.  A
    bootstrap distribution with no spread (zero scatter) gives the point
    interval [c, c] (BCa is undefined there).

    Returns dict:
        c_ci95_kPa     [lo, hi] at level ``confidence`` (key name kept for the
                       report), None when impossible (fewer than 2 seeds, or
                       resamples that cannot be fitted, e.g. a seed with a single
                       sigma3 drawn alone with phi free)
        phi_ci95_deg   [lo, hi], or None when phi is fixed
        n_seeds, method, c_kPa, phi_deg (the fit on all seeds), phi_source
        ('fixed' | 'free' | 'calibrated'), calib_resampling ('paired' |
        'independent' | None), n_resamples, n_failed_resamples, confidence, notes.
    Raises ValueError for confidence outside (0, 1), bad n_resamples, method,
    phi_deg, or malformed points.
    """
    return seed_bootstrap_parts(points, phi_deg, calib_points, confidence, n_resamples,
                          random_state, method)[0]


# ------------------------------------------------------------------ t-interval

def seed_t_ci(per_seed_values, confidence=0.95):
    """Student-t interval of the mean of per-seed estimates.

        mean +- t_{n-1, (1+confidence)/2} s / sqrt(n),
        s = sample standard deviation (ddof = 1) of the n per-seed values

    Exact when the per-seed estimates are independent and normal, whatever n
    (units: those of the values -- kPa for c, degrees for phi, none for lambda).
    None entries and non-finite values are dropped (a seed without an estimate).

    Returns dict: ci95 [lo, hi] or None for n < 2, mean (None for n = 0), sd,
    half_width, n, t_crit, method ('t'), confidence.
    """
    conf = _check_confidence(confidence)
    v = _finite_values(per_seed_values, "per_seed_values")
    n = int(v.size)
    out = dict(ci95=None, mean=float(np.mean(v)) if n else None, sd=None, half_width=None,
               n=n, t_crit=None, method="t", confidence=conf)
    if n < 2:
        return out
    s = float(np.std(v, ddof=1))
    t = float(stats.t.ppf(0.5 + conf / 2.0, n - 1))
    h = t * s / math.sqrt(n)
    out.update(ci95=[out["mean"] - h, out["mean"] + h], sd=s, half_width=h, t_crit=t)
    return out


# ------------------------------------------------------------------ the interval to report

def _per_seed_c(points, phi, calib_points):
    """Per-seed c (kPa): phi fixed/free as asked, or each seed's own calibration phi when paired."""
    if calib_points is None:
        return envelope_by_seed(points, phi)["per_seed_c_kPa"], "per-seed fit"
    groups = _group(points)
    cal = _group(calib_points, "calib_points")
    g2, c2, dropped = _pair(groups, cal)
    if g2:
        vals = []
        for seed, (x, y) in groups.items():
            if seed not in c2:
                vals.append(None)          # no calibration of this packing: no c of its own phi
                continue
            cf = _fit(*c2[seed], None)
            f = _fit(x, y, cf.phi_deg) if cf is not None else None
            vals.append(None if f is None else f.c_Pa / _KPA)
        basis = "per-seed fit at each seed's own calibration phi"
        if dropped:
            basis += f" (seeds without both runs left out: {', '.join(map(str, dropped))})"
        return vals, basis
    cx = np.concatenate([g[0] for g in cal.values()]) if cal else np.zeros(0)
    cy = np.concatenate([g[1] for g in cal.values()]) if cal else np.zeros(0)
    cf = _fit(cx, cy, None)
    if cf is None:
        return [None] * len(groups), "no calibration phi"
    return (envelope_by_seed(points, cf.phi_deg)["per_seed_c_kPa"],
            "per-seed fit at the pooled calibration phi (its uncertainty not propagated)")


def c_interval(points, phi_deg=None, calib_points=None, confidence=0.95,
               n_resamples=DEFAULT_N_RESAMPLES, random_state=None):
    """The interval of c (kPa) a user should trust, with both candidates side by side.

    Candidates (envelope sigma1f = K_p sigma3 + 2 c sqrt(K_p), phi fixed /
    free / calibrated exactly as in :func:`seed_bootstrap_ci`):

    * t      : mean c_i +- t_{n-1} s/sqrt(n) over the per-seed estimates c_i
               (:func:`seed_t_ci`); with paired calibration runs each c_i is
               fitted at its own seed's calibration phi, so phi's scatter is in
               s; with unpaired calibration seeds c_i uses the pooled
               calibration phi (its uncertainty is then not propagated);
    * bootstrap : :func:`seed_bootstrap_ci` (BCa over seeds).

    Choice: the t-interval when n_seeds < ``T_INTERVAL_BELOW_N_SEEDS`` (the
    bootstrap undercovers there, see analysis/coverage.py), the bootstrap
    otherwise.  If the chosen one cannot be computed the other is used and the
    method says so; with fewer than 2 usable seeds both are None.

    Returns dict: c_kPa (fit on all points), c_ci95_kPa, c_ci95_method
    ('t' | 'bootstrap-BCa' | ... | None), c_ci95_bootstrap_kPa, c_ci95_t_kPa,
    phi_deg, phi_ci95_deg (bootstrap; None with phi fixed), n_seeds,
    n_seeds_t (seeds with a per-seed estimate), per_seed_c_kPa (in the order of ``seeds``,
    the seed labels in seed order), per_seed_basis,
    threshold_n_seeds, confidence, notes.
    """
    conf = _check_confidence(confidence)
    boot = seed_bootstrap_ci(points, phi_deg, calib_points, conf, n_resamples, random_state)
    per, basis = _per_seed_c(points, _check_phi(phi_deg), calib_points)
    tci = seed_t_ci(per, conf)
    n = boot["n_seeds"]
    b_name = f"bootstrap-{boot['method']}"
    want_t = n < T_INTERVAL_BELOW_N_SEEDS
    first, second = (("t", tci["ci95"]), (b_name, boot["c_ci95_kPa"]))[::1 if want_t else -1]
    if first[1] is not None:
        method, ci = first
    elif second[1] is not None:
        ci, method = second[1], f"{second[0]} ({first[0]} unavailable)"
    else:
        ci, method = None, None
    return dict(c_kPa=boot["c_kPa"], c_ci95_kPa=ci, c_ci95_method=method,
                c_ci95_bootstrap_kPa=boot["c_ci95_kPa"], c_ci95_t_kPa=tci["ci95"],
                phi_deg=boot["phi_deg"], phi_ci95_deg=boot["phi_ci95_deg"], phi_source=boot["phi_source"],
                n_seeds=n, n_seeds_t=tci["n"], per_seed_c_kPa=per, per_seed_basis=basis,
                seeds=list(_group(points)),
                threshold_n_seeds=T_INTERVAL_BELOW_N_SEEDS, confidence=conf, notes=boot["notes"])


def lambda_ci(per_seed_lambda, confidence=0.95, n_resamples=DEFAULT_N_RESAMPLES, random_state=None):
    """Interval of the reduction factor lambda(delta) = T(delta)/T(0) (dimensionless) over seeds.

    per_seed_lambda : one lambda per seed (None / NaN entries dropped).
    t       : mean +- t_{n-1} s/sqrt(n)  (:func:`seed_t_ci`);
    bootstrap : BCa interval of the mean over the seeds (``scipy.stats.bootstrap``).
    The interval returned is chosen as in :func:`c_interval`: t below
    ``T_INTERVAL_BELOW_N_SEEDS`` seeds, bootstrap from there on (the mean of
    per-seed values is exactly the case measured for c with phi fixed).

    Returns dict: lambda_mean, lambda_ci95, method, lambda_ci95_t,
    lambda_ci95_bootstrap, n_seeds, confidence.
    """
    conf = _check_confidence(confidence)
    n_res = _check_n_resamples(n_resamples)
    v = _finite_values(per_seed_lambda, "per_seed_lambda")
    tci = seed_t_ci(v, conf)
    b = None
    if v.size >= 2:
        if float(np.ptp(v)) <= 1e-12 * max(1.0, float(np.max(np.abs(v)))):
            b = [float(np.mean(v))] * 2
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = stats.bootstrap((v,), np.mean, n_resamples=n_res, confidence_level=conf,
                                      method=DEFAULT_BOOTSTRAP_METHOD, random_state=random_state)
            lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
            b = [lo, hi] if math.isfinite(lo) and math.isfinite(hi) else None
    b_name = f"bootstrap-{DEFAULT_BOOTSTRAP_METHOD}"
    if v.size < T_INTERVAL_BELOW_N_SEEDS:
        ci, method = (tci["ci95"], "t") if tci["ci95"] is not None else (None, None)
    else:
        ci, method = (b, b_name) if b is not None else (tci["ci95"], f"t ({b_name} unavailable)")
    return dict(lambda_mean=tci["mean"], lambda_ci95=ci, method=method, lambda_ci95_t=tci["ci95"],
                lambda_ci95_bootstrap=b, n_seeds=int(v.size), confidence=conf)


def seeds_for_precision(per_seed_c_kPa, target_half_width_kPa, confidence=0.95):
    """Smallest number of seeds n (>= 2) whose t-interval half-width meets a target.

        smallest n with  t_{n-1, (1+confidence)/2} s / sqrt(n) <= target_half_width_kPa

    s = sample standard deviation (ddof = 1, kPa) of the measured per-seed c
    (None entries dropped), taken as the population spread.  The report calls
    it with target = 10 % of c(0 deg).  Returns an int, or None when s cannot
    be estimated (fewer than 2 per-seed values).  Raises ValueError for a
    target that is not a positive finite number or confidence outside (0, 1).
    """
    conf = _check_confidence(confidence)
    try:
        target = float(target_half_width_kPa)
    except (TypeError, ValueError):
        target = math.nan
    if not (math.isfinite(target) and target > 0.0):
        raise ValueError(f"target_half_width_kPa={target_half_width_kPa!r} is outside the accepted "
                         "range: a finite number > 0 (kPa)")
    v = _finite_values(per_seed_c_kPa, "per_seed_c_kPa")
    if v.size < 2:
        return None
    s = float(np.std(v, ddof=1))
    q = 0.5 + conf / 2.0
    # t_{n-1} > z, so the answer is >= (z s / target)^2: start the search there
    n = max(2, int(math.floor((stats.norm.ppf(q) * s / target) ** 2)))
    while stats.t.ppf(q, n - 1) * s / math.sqrt(n) > target:
        n += 1
    return n
