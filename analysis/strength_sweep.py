"""The bag strength from the paper's breakage pattern (paper §4.4, Fig. 8a).

At δ = 0° the paper's bags broke at σ3 = 200 and 300 kPa and held at 100 kPa.
Each run of the sweep is unbreakable and records, per interval, the largest
tension any link reached (``T_link_max_N_per_m``).  A link breaks as soon as its
tension passes the strength S, and until then a run with strength S is the same
run step for step, so

    bags break in a run with strength S  <=>  max over the run of T_link_max > S.

The strengths that reproduce the pattern over every seed are therefore

    max_seeds M(100 kPa) < S < min_seeds min(M(200 kPa), M(300 kPa)),

M the run's largest link tension up to ε1 = eps1_max.  No bisection is needed.

    /usr/bin/python3 -m analysis.strength_sweep results/strength-sweep/fast [--json OUT]

Exit status 0 when a range exists, 1 when the pattern cannot be reproduced
(the runs say why), 2 on bad usage.
"""
from __future__ import annotations

import argparse
import glob
import json
import math
import os
import sys

import numpy as np

from bagmodel.records import read_csv
from bagmodel.strength import failure_state

BREAK_AT = (200.0, 300.0)   # kPa: bags broke (paper Fig. 8a)
HOLD_AT = (100.0,)          # kPa: bags held


def read_sweep(folder):
    """{(seed, sigma3_kPa): dict(max_N_per_m, eps1, T_link_max)} from <folder>/seed*/d0_s*/."""
    runs = {}
    for path in sorted(glob.glob(os.path.join(folder, "seed*", "d0_s*", "summary.json"))):
        with open(path) as fh:
            s = json.load(fh)
        if s.get("status") != "complete":
            continue
        series = read_csv(os.path.join(os.path.dirname(path), "series.csv"))
        tmax = np.asarray(series["T_link_max_N_per_m"], float)
        runs[(int(s["seed"]), float(s["sigma3_kPa"]))] = dict(
            max_N_per_m=float(tmax.max()), eps1=np.asarray(series["eps1"], float), T_link_max=tmax,
            T_mid=np.asarray(series["T_mid_N_per_m"], float), series=series,
            strength_used_N_per_m=float(s["bag_tensile_strength_N_per_m"]))
    return runs


def admissible_range(runs):
    """(low, high) N/m: strengths that hold at HOLD_AT and break at BREAK_AT in every seed.

    low = largest link tension of any run at σ3 in HOLD_AT; high = smallest, over
    runs at σ3 in BREAK_AT, of their largest link tension.  low >= high: no strength
    reproduces the pattern."""
    hold = [r["max_N_per_m"] for (seed, s3), r in runs.items() if s3 in HOLD_AT]
    brk = [r["max_N_per_m"] for (seed, s3), r in runs.items() if s3 in BREAK_AT]
    if not hold or not brk:
        raise ValueError("the sweep needs complete runs at sigma3 = 100 and at 200 or 300 kPa")
    return max(hold), min(brk)


def first_break_eps1(run, strength):
    """ε1 of the first record whose interval saw a link tension above ``strength``, or None."""
    over = np.flatnonzero(run["T_link_max"] > strength)
    return float(run["eps1"][over[0]]) if over.size else None


def sigma1f_if_strength(run, strength):
    """σ1f (kPa) the run would have with bag strength S: the strength (bagmodel.strength)
    of its records before the first interval whose largest link tension passes S, plus σ3.

    Exact up to the break (the runs are identical until then); the pre-break maximum of
    the smoothed deviator is the strength of a bag_break failure."""
    over = np.flatnonzero(run["T_link_max"] > strength)
    n = int(over[0]) if over.size else len(run["eps1"])
    if n < 2:
        return math.nan
    cut = {k: np.asarray(v)[:n] for k, v in run["series"].items()}
    cut["broken_links"] = np.zeros(n)
    f = failure_state(cut)
    return f["strength_kPa"] + float(np.mean(cut["sigma3_kPa"][-1:]))


def paper_strength_match(runs, strengths, c_kPa=88.0, phi_deg=24.0):
    """{S: (ratios σ1f(S)/σ1f paper envelope per run, RMS of their logs)} over the runs,
    the paper's envelope σ1f = K_p σ3 + 2c√K_p at the run's nominal σ3."""
    sn = math.sin(math.radians(phi_deg))
    kp = (1 + sn) / (1 - sn)
    out = {}
    for S in strengths:
        r = np.array([sigma1f_if_strength(run, S) / (kp * s3 + 2 * c_kPa * math.sqrt(kp))
                      for (seed, s3), run in sorted(runs.items())])
        out[S] = (r, float(np.sqrt(np.mean(np.log(r) ** 2))))
    return out


def summarise(folder):
    runs = read_sweep(folder)
    low, high = admissible_range(runs)
    mid = 0.5 * (low + high) if high > low else None
    out = dict(folder=folder, low_N_per_m=low, high_N_per_m=high, chosen_N_per_m=mid,
               runs=[dict(seed=seed, sigma3_kPa=s3, T_link_max_N_per_m=r["max_N_per_m"],
                          eps1_first_break_at_chosen=(first_break_eps1(r, mid) if mid else None))
                     for (seed, s3), r in sorted(runs.items())])
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.strength_sweep", description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", help="the sweep's folder, e.g. results/strength-sweep/fast")
    ap.add_argument("--json", help="write the result here (default <folder>/strength_range.json)")
    args = ap.parse_args(argv)
    if not os.path.isdir(args.folder):
        ap.error(f"{args.folder!r} is not a folder")
    try:
        res = summarise(args.folder)
    except ValueError as exc:
        print(f"strength_sweep: error: {exc}", file=sys.stderr)
        return 2
    for r in res["runs"]:
        brk = r["eps1_first_break_at_chosen"]
        print(f"seed {r['seed']} sigma3 {r['sigma3_kPa']:g} kPa: largest link tension "
              f"{r['T_link_max_N_per_m']:.0f} N/m" +
              ("" if res["chosen_N_per_m"] is None else
               f"; at the chosen strength {'breaks at eps1 = %.3f' % brk if brk is not None else 'holds'}"))
    runs = read_sweep(args.folder)
    match = paper_strength_match(runs, [float(x) for x in range(15000, 40001, 1000)])
    best = min(match, key=lambda S: match[S][1])
    print("sigma1f / paper envelope (c = 88 kPa, phi = 24 deg) if the bags had strength S; runs "
          + ", ".join(f"seed {a} {b:g} kPa" for a, b in sorted(runs)))
    for S, (r, rms) in match.items():
        print(f"  S = {S / 1e3:4.0f} kN/m: " + " ".join(f"{x:.2f}" for x in r) + f"   rms ln {rms:.3f}")
    print(f"best match to the paper's delta = 0 strengths: S = {best / 1e3:.0f} kN/m (rms ln {match[best][1]:.3f})")
    res["paper_strength_match"] = {str(S): dict(ratios=list(map(float, r)), rms_ln=rms) for S, (r, rms) in match.items()}
    res["best_match_to_paper_strengths_N_per_m"] = best
    path = args.json or os.path.join(args.folder, "strength_range.json")
    with open(path, "w") as fh:
        json.dump(res, fh, indent=2)
    if res["chosen_N_per_m"] is None:
        print(f"no strength reproduces the pattern: a run at 100 kPa reaches {res['low_N_per_m']:.0f} N/m, "
              f"a run at 200 or 300 kPa only {res['high_N_per_m']:.0f} N/m ({path})")
        return 1
    print(f"strengths that break the bags at 200 and 300 kPa but not at 100 kPa: "
          f"{res['low_N_per_m']:.0f} < S < {res['high_N_per_m']:.0f} N/m; middle {res['chosen_N_per_m']:.0f} N/m "
          f"({path})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
