"""The coverage study behind the choice of interval in ``analysis.uncertainty``.

How often does a nominal 95 % interval of c over packing seeds contain the
true c?  Synthetic studies with a known c answer it for the Student-t
interval of the per-seed estimates and for the bootstrap over seeds
(percentile, basic, BCa); the answer fixed ``T_INTERVAL_BELOW_N_SEEDS`` in
:mod:`analysis.uncertainty`, which :func:`analysis.uncertainty.c_interval`
and :func:`analysis.uncertainty.lambda_ci` use.  This module only measures;
the intervals themselves live in ``analysis/uncertainty.py``.

Units: kPa and degrees, as ``analysis.uncertainty``.

Index
-----
synthetic_points(n_seeds, rng, ...)
    the points of one synthetic study (seed scatter common to a seed's
    sigma3, noise per point).
coverage_study(...)
    the fraction of intervals covering the true c, per seed count and
    method (``/usr/bin/python3 -m analysis.coverage`` reprints the table
    below; ``... fixed`` or ``... free`` one half only).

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
``analysis.uncertainty.c_interval`` and ``analysis.uncertainty.lambda_ci``
return the t-interval for n_seeds < 30 (``T_INTERVAL_BELOW_N_SEEDS``) and
the BCa bootstrap from 30 seeds on (0.935-0.965 measured at 30 and 40).
Even there the bootstrap is only borderline-nominal: with 199 resamples
instead of 1999 a pass at 30 seeds gave 0.915.  Its advantage over t is
not coverage but robustness (no normality of the per-seed estimates,
unbalanced designs); both intervals are always returned side by side.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

from .uncertainty import (BOOTSTRAP_METHODS, DEFAULT_BOOTSTRAP_METHOD, DEFAULT_N_RESAMPLES,
                          T_INTERVAL_BELOW_N_SEEDS, envelope_by_seed, fill_bootstrap_interval,
                          seed_bootstrap_parts, seed_t_ci)

__all__ = ["synthetic_points", "coverage_study"]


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
            out, res, data, statistic = seed_bootstrap_parts(pts, phi_deg, None, confidence,
                                                             n_resamples, rng, "BCa")
            for m in methods:
                if res is None:
                    got[f"bootstrap-{m}"] = None
                    continue
                if BOOTSTRAP_METHODS[m.lower()] == "BCa":
                    got[f"bootstrap-{m}"] = out["c_ci95_kPa"]
                    continue
                o2 = dict(out, notes=())
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    r2 = stats.bootstrap(data, statistic, n_resamples=0, vectorized=False,
                                         confidence_level=confidence, method=m, bootstrap_result=res)
                fill_bootstrap_interval(o2, r2, np.atleast_1d(np.asarray(statistic(*data), float)))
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
