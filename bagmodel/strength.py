"""Strength of a run: the failure point of the quasi-static deviator (docs/design.md, "The test and the specimen").

The recorded deviator (σ1 − σ3, interval means of ``record_every`` steps) carries
dynamic fluctuations: force chains that build and collapse within a fraction of a
percent of axial strain.  Their amplitude grows with the loading rate, so the raw
largest record is an extreme-value statistic of that noise, not the peak of the
soil's response.  Measured on the ``fast`` scene at δ = 0°, σ3 = 100 kPa
(docs/accuracy-speed.md): two shears of one consolidated state that differ by a
1e-9 m shift of one disc differ by 3.4 % in the raw peak but by 1.0 % in the peak
of the running mean over 1 % of ε1; halving the loading rate moved the raw peak by
−9.5 % and the smoothed one by +1.5 %.  (Smoothing does not remove the chaotic
divergence of the failure path itself: at 0.25 m/s the same 1e-9 m test differs by
9 %, the two shears breaking a link at different strains.)

So the strength is taken on the running mean over a window of axial strain
(``STRAIN_WINDOW``, a fraction; 0.01 = 1 %), centred on each record:

    q̄(ε_i) = mean of q(ε_j) over |ε_j − ε_i| ≤ window/2.

Windows do not reach across the first link break (the records before it and from
it on are averaged separately; next to the break the window is one-sided).  The
failure record i and its kind follow the rule of
:func:`failure_point` applied to q̄: "bag_break" at the largest q̄
before the first break when q̄ never exceeds it from the break on, otherwise "peak"
at the largest q̄.  (``failure_point`` counts the record of the first break with the
pre-break records; here it opens the post-break segment, since its interval mean
already holds the break.)  At a segment's ends the window is one-sided, half as
wide, so a curve still rising into a break or at the end of the run is averaged
over 0.5 % there.  A record whose window holds fewer than half the records of a
full window (the median count) cannot be the failure point: a link that breaks
at the last record or two leaves a post-break segment too short to average, and
the failure is then the bag break.  Every quantity at failure (σ1, σ3, T of each bag, ε_v)
is the running mean over the same window at ε_i, so they belong to one state.
The raw largest deviator is kept beside it (``strength_peak_raw_kPa``).

Units: strains as fractions, stresses in kPa, tensions in N/m (as in series.csv).
"""
from __future__ import annotations

import numpy as np


__all__ = ["STRAIN_WINDOW", "running_mean", "failure_point", "failure_state", "failure_summary"]

STRAIN_WINDOW = 0.01

# quantities averaged over the window at the failure record: summary key -> series column
_AT_FAILURE = (("sigma1_at_failure_kPa", "sigma1_kPa"), ("sigma3_at_failure_kPa", "sigma3_kPa"),
               ("T_mid_at_failure_N_per_m", "T_mid_N_per_m"), ("eps_v_at_failure", "eps_v"))


def running_mean(eps1, values, window=STRAIN_WINDOW):
    """Centred running mean of ``values`` over axial strain: mean of values[j] for
    |eps1[j] − eps1[i]| ≤ window/2, for every record i.  eps1 need not be evenly spaced
    but must be non-decreasing (a shear).  window = 0 returns the values unchanged."""
    e = np.asarray(eps1, float)
    v = np.asarray(values, float)
    if e.shape != v.shape:
        raise ValueError(f"eps1 and values differ in length ({e.size} and {v.size})")
    if not window >= 0:
        raise ValueError(f"window={window!r} must be >= 0 (a fraction of axial strain)")
    if e.size and np.any(np.diff(e) < 0):
        raise ValueError("eps1 must be non-decreasing")
    if window == 0 or e.size == 0:
        return v.copy()
    lo, hi = _window_bounds(e, window)
    c = np.concatenate([[0.0], np.cumsum(v)])
    return (c[hi] - c[lo]) / (hi - lo)


def _window_bounds(e, window):
    half = 0.5 * window + 1e-12           # strains that round-off puts on the window's edge are in
    return np.searchsorted(e, e - half, side="left"), np.searchsorted(e, e + half, side="right")


def _eligible(e, window, split):
    """Records whose window, clipped to its segment, holds at least half the records of a full
    window (the median count): a post-break segment of one or two records, or the first records
    after a break, cannot set the strength with an unsmoothed value."""
    n = e.size
    segs = [(0, n)] if split is None or split <= 0 or split >= n else [(0, split), (split, n)]
    counts = np.empty(n, int)
    for a, b in segs:
        lo, hi = _window_bounds(e[a:b], window)
        counts[a:b] = hi - lo
    if window == 0:
        return np.ones(n, bool)
    return counts >= max(1, int(np.median(counts)) // 2)


def _segment_mean(eps1, values, window, split):
    """running_mean applied separately to records [0, split) and [split, n): windows do not
    reach across the first link break, so a post-break collapse does not dilute the pre-break
    peak (and the reverse)."""
    e, v = np.asarray(eps1, float), np.asarray(values, float)
    if split is None or split <= 0 or split >= e.size:
        return running_mean(e, v, window)
    return np.concatenate([running_mean(e[:split], v[:split], window),
                           running_mean(e[split:], v[split:], window)])


def failure_point(deviator, broken_links):
    """The raw failure point of a record series (no smoothing): index of failure and its kind.

    deviator: (n,) deviator (σ1 − σ3) per record; broken_links: (n,) cumulative
    broken links.  If links break and the deviator never again exceeds its value at
    the first break, failure is "bag_break" at the largest deviator up to that
    record; otherwise "peak", the largest deviator of the run.
    Returns (index, kind); (None, None) for an empty series.
    """
    dev = np.asarray(deviator, float)
    brk = np.asarray(broken_links)
    if dev.size == 0:
        return None, None
    first = np.flatnonzero(brk > brk[0])
    if first.size:
        ib = int(first[0])
        pre = dev[: ib + 1].max()
        if ib == dev.size - 1 or dev[ib + 1:].max() <= pre:
            return int(np.argmax(dev[: ib + 1])), "bag_break"
    return int(np.argmax(dev)), "peak"


def failure_state(series, window=STRAIN_WINDOW):
    """Failure of one run from its series (dict column -> array, as series.csv).

    Needs eps1, deviator_kPa and broken_links; uses sigma1_kPa, sigma3_kPa, eps_v and
    every T_*_N_per_m column present.  Returns a dict of summary keys: strength_kPa,
    failure ('peak' or 'bag_break'), eps1_at_failure, failure_index, the window means at
    failure (sigma1/sigma3_at_failure_kPa, T_mid_at_failure_N_per_m,
    T_bags_at_failure_N_per_m, eps_v_at_failure), strength_peak_raw_kPa and
    eps1_at_raw_peak (the unsmoothed failure point), strength_window_eps1.
    Empty dict for an empty series."""
    e = np.asarray(series["eps1"], float)
    if e.size == 0:
        return {}
    q = np.asarray(series["deviator_kPa"], float)
    brk = np.asarray(series["broken_links"], float)
    first = np.flatnonzero(brk > brk[0])
    split = int(first[0]) if first.size else None
    qs = _segment_mean(e, q, window, split)
    ok = _eligible(e, window, split)
    if not ok.any():
        ok[:] = True
    qe = np.where(ok, qs, -np.inf)
    i, kind = int(np.argmax(qe)), "peak"
    if split is not None:
        pre = qe[:split] if np.isfinite(qe[:split]).any() else qs[:split]
        ipre = int(np.argmax(pre))
        if qe[split:].max() <= pre[ipre]:
            i, kind = ipre, "bag_break"
    j, _ = failure_point(q, brk)
    out = dict(strength_kPa=float(qs[i]), failure=kind, eps1_at_failure=float(e[i]), failure_index=int(i),
               strength_peak_raw_kPa=float(q[j]), eps1_at_raw_peak=float(e[j]),
               strength_window_eps1=float(window))
    for key, col in _AT_FAILURE:
        if col in series:
            out[key] = float(_segment_mean(e, series[col], window, split)[i])
    bags = sorted((int(c[5:-8]), c) for c in series if c.startswith("T_bag") and c.endswith("_N_per_m"))
    if bags:
        out["T_bags_at_failure_N_per_m"] = [float(_segment_mean(e, series[c], window, split)[i])
                                            for _, c in bags]
    return out


_AT_FAILURE_RECORD = (("inertial_number", "inertial_number"),
                      ("unbalanced_force_at_failure", "unbalanced_force"))


def failure_summary(series, window=STRAIN_WINDOW):
    """The summary keys of a run's failure, computed in one place for the run
    (yade_scripts/run_case.py) and for the analysis (analysis/load.py).

    :func:`failure_state`, plus the raw values of the failure record: inertial_number,
    unbalanced_force_at_failure, broken_links_at_failure, and the largest link tension
    up to failure T_link_max_to_failure_N_per_m (N/m) where the series has them.
    Empty dict for an empty series."""
    f = failure_state(series, window)
    if not f:
        return f
    i = f["failure_index"]
    for key, col in _AT_FAILURE_RECORD:
        if col in series:
            f[key] = float(series[col][i])
    if "broken_links" in series:
        f["broken_links_at_failure"] = int(series["broken_links"][i])
    if "T_link_max_N_per_m" in series and len(series["T_link_max_N_per_m"]):
        f["T_link_max_to_failure_N_per_m"] = float(np.max(np.asarray(series["T_link_max_N_per_m"], float)[:i + 1]))
    return f
