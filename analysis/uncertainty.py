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
synthetic_points(n_seeds, rng, ...), coverage_study(...)
    the synthetic studies that measured the coverage table below
    (``/usr/bin/python3 -m analysis.uncertainty`` reprints it).

Measured coverage (what the choice rests on)
--------------------------------------------
Synthetic studies: true c = 80 kPa, phi = 24 deg, sigma3 = 100, 200, 300 kPa;
each seed shifts its c by a normal deviate of sd 12 kPa (common to its three
sigma3), each point gets a normal noise of sd 3 % of its sigma1f.  200 studies
per seed count, ``numpy.random.default_rng(20240611)``, n_resamples = 1999.
Fraction of the 200 intervals (nominal 95 %) that contain c = 80 kPa
(binomial standard error of a fraction near 0.95 with 200 studies: 0.015):

    phi fixed at 24 deg (the paper's way)
    n_seeds |   t   | boot-percentile | boot-basic | boot-BCa | c_interval
        3   | 0.945 |      0.785      |   0.770    |  0.755   | 0.945 (t)
        5   | 0.920 |      0.790      |   0.790    |  0.815   | 0.920 (t)
       10   | 0.935 |      0.850      |   0.870    |  0.850   | 0.935 (t)
       20   | 0.945 |      0.925      |   0.920    |  0.920   | 0.945 (t)
       30   | 0.980 |      0.965      |   0.965    |  0.965   | 0.965 (BCa)
       40   | 0.950 |      0.940      |   0.945    |  0.935   | 0.935 (BCa)

    phi free (c and phi fitted together, per seed and pooled)
    n_seeds |   t   | boot-percentile | boot-basic | boot-BCa | c_interval
        3   | 0.950 |      0.780      |   0.735    |  0.775   | 0.950 (t)
        5   | 0.935 |      0.835      |   0.845    |  0.850   | 0.935 (t)
       10   | 0.945 |      0.900      |   0.895    |  0.915   | 0.945 (t)
       20   | 0.945 |      0.920      |   0.915    |  0.920   | 0.945 (t)
       30   | 0.960 |      0.955      |   0.950    |  0.955   | 0.955 (BCa)
       40   | 0.980 |      0.965      |   0.960    |  0.945   | 0.945 (BCa)

(rows drawn from ``default_rng((20240611, n))``; an earlier pass with one
stream for all rows gave BCa 0.705 / 0.875 / 0.895 / 0.920 (phi fixed) and
0.740 / 0.845 / 0.890 / 0.900 (phi free) at n = 3 / 5 / 10 / 20, and 0.945
at n = 30 and 40 (phi fixed) -- the same picture.)

Reading: the bootstrap over seeds (percentile, basic and BCa alike)
UNDERCOVERS at small seed counts -- at n = 3 there are only 10 distinct
resamples, the bootstrap distribution is too narrow (it uses z instead of
t_{n-1} and the plug-in spread sqrt((n-1)/n) s), and a nominal "95 %"
interval contains the true c far less often than 95 %.  Do not report a
bootstrap interval of c from a handful of seeds.  The t-interval of the
per-seed estimates is at its nominal rate at every n measured.
Threshold: the bootstrap first reaches the band 95 % +- 3 % (>= 0.92) at
20 seeds, and only at its lower edge (0.900-0.920 over the passes), so
:func:`c_interval` and :func:`lambda_ci` return the t-interval for
n_seeds < 30 (``T_INTERVAL_BELOW_N_SEEDS``) and the BCa bootstrap from 30
seeds on (0.935-0.965 measured at 30 and 40).  Even there the bootstrap is
only borderline-nominal: with 199 resamples instead of 1999 a pass at 30
seeds gave 0.915.  Its advantage over t is not coverage but robustness
(no normality of the per-seed estimates, unbalanced designs); both intervals
are always returned side by side.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

from bagmodel.cases import seed_sort_key

from .mohr import fit_envelope

__all__ = ["envelope_by_seed", "seed_bootstrap_ci", "seed_t_ci", "c_interval", "lambda_ci",
           "seeds_for_precision", "synthetic_points", "coverage_study",
           "T_INTERVAL_BELOW_N_SEEDS", "DEFAULT_BOOTSTRAP_METHOD", "DEFAULT_N_RESAMPLES"]

_KPA = 1e3

#: c_interval / lambda_ci use the t-interval when n_seeds < this (measured, see module docstring)
T_INTERVAL_BELOW_N_SEEDS = 30
#: scipy.stats.bootstrap method used by default (see seed_bootstrap_ci)
DEFAULT_BOOTSTRAP_METHOD = "BCa"
DEFAULT_N_RESAMPLES = 1999

_METHODS = {"percentile": "percentile", "basic": "basic", "bca": "BCa"}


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
    m = _METHODS.get(str(method).lower())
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
        use_phi = phi
        if cal_groups is not None:
            cf = _fit(*pooled(idx if idx_cal is None else idx_cal, cxs, cys), None)
            if cf is None:
                return nan_out
            use_phi = cf.phi_deg
        f = _fit(*pooled(idx, xs, ys), use_phi)
        if f is None:
            return nan_out
        if phi is not None and cal_groups is None:
            return f.c_Pa / _KPA
        return [f.c_Pa / _KPA, f.phi_deg]

    return statistic


def _bootstrap_raw(points, phi_deg, calib_points, confidence, n_resamples, random_state, method):
    """Shared core of seed_bootstrap_ci: (result dict, scipy BootstrapResult or None, data, statistic)."""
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
    _fill_interval(out, res, theta)
    return out, res, data, statistic


def _fill_interval(out, res, theta):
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
    corrects neither and the basic interval mirrors the skew.  Measured (module
    docstring): from 5 seeds on the three methods agree within the Monte Carlo
    error of 200 studies (+-0.015 to 0.02), and ALL of them undercover below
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
    return _bootstrap_raw(points, phi_deg, calib_points, confidence, n_resamples,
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
    bootstrap undercovers there, see the module docstring), the bootstrap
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


# ------------------------------------------------------------------ synthetic studies

def synthetic_points(n_seeds, rng, c_kPa=80.0, phi_deg=24.0, sigma3_kPa=(100.0, 200.0, 300.0),
                     seed_sd_kPa=12.0, noise_frac=0.03):
    """Points of one synthetic study: list of (seed, sigma3_kPa, sigma1f_kPa).

        sigma1f = [K_p sigma3 + 2 (c + dc_seed) sqrt(K_p)] (1 + noise_frac e),
        dc_seed ~ N(0, seed_sd_kPa) common to a seed's sigma3, e ~ N(0, 1) per point.
    """
    s = math.sin(math.radians(phi_deg))
    kp = (1.0 + s) / (1.0 - s)
    pts = []
    for k in range(int(n_seeds)):
        cs = c_kPa + seed_sd_kPa * rng.standard_normal()
        for s3 in sigma3_kPa:
            s1 = (kp * s3 + 2.0 * cs * math.sqrt(kp)) * (1.0 + noise_frac * rng.standard_normal())
            pts.append((k, float(s3), float(s1)))
    return pts


def coverage_study(n_seeds_list=(3, 5, 10, 20, 30, 40), n_studies=200, rng_seed=20240611, phi_deg=24.0,
                   n_resamples=DEFAULT_N_RESAMPLES, c_kPa=80.0, true_phi_deg=24.0,
                   methods=("percentile", "basic", "BCa"), confidence=0.95):
    """Measured coverage of the intervals of c: {n_seeds: {name: fraction covering c_kPa}}.

    Synthetic studies from :func:`synthetic_points` (``numpy.random.default_rng((rng_seed, n))``
    for the row of n seeds; the same generator draws the bootstrap resamples);
    ``phi_deg`` the fixed phi of the fits (None: phi free).  Names: 't' and
    'bootstrap-<method>' (all methods from the same resamples), and 'c_interval'.
    """
    table = {}
    for n in n_seeds_list:
        rng = np.random.default_rng((rng_seed, n))      # one stream per seed count: rows reproducible alone
        hits = {}
        for _ in range(n_studies):
            pts = synthetic_points(n, rng, c_kPa=c_kPa, phi_deg=true_phi_deg)
            tci = seed_t_ci(envelope_by_seed(pts, phi_deg)["per_seed_c_kPa"], confidence)
            got = {"t": tci["ci95"]}
            out, res, data, statistic = _bootstrap_raw(pts, phi_deg, None, confidence, n_resamples,
                                                       rng, "BCa")
            for m in methods:
                if res is None:
                    got[f"bootstrap-{m}"] = None
                    continue
                if _METHODS[m.lower()] == "BCa":
                    got[f"bootstrap-{m}"] = out["c_ci95_kPa"]
                    continue
                o2 = dict(out, notes=())
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    r2 = stats.bootstrap(data, statistic, n_resamples=0, vectorized=False,
                                         confidence_level=confidence, method=m, bootstrap_result=res)
                _fill_interval(o2, r2, np.atleast_1d(np.asarray(statistic(*data), float)))
                got[f"bootstrap-{m}"] = o2["c_ci95_kPa"]
            use_t = n < T_INTERVAL_BELOW_N_SEEDS
            got["c_interval"] = got["t"] if use_t else got[f"bootstrap-{DEFAULT_BOOTSTRAP_METHOD}"]
            for k, ci in got.items():
                hits[k] = hits.get(k, 0) + int(ci is not None and ci[0] <= c_kPa <= ci[1])
        table[n] = {k: v / n_studies for k, v in hits.items()}
    return table


if __name__ == "__main__":      # reprint the coverage table of the module docstring
    import sys
    modes = (("phi fixed at 24 deg", 24.0), ("phi free", None))
    if len(sys.argv) > 1:                       # 'fixed' or 'free': one half only
        modes = [m for m in modes if sys.argv[1] in m[0]]
    for label, phi in modes:
        tab = coverage_study(phi_deg=phi)
        names = list(next(iter(tab.values())))
        print(f"{label}:  n_seeds | " + " | ".join(names))
        for n, row in tab.items():
            print(f"  {n:>3} | " + " | ".join(f"{row[k]:.3f}" for k in names))
        sys.stdout.flush()
