"""The stop rule replayed on finished runs: what it would save, and that it changes no result.

    /usr/bin/python3 -m analysis.stop_rule_check results/fast [--drop 0.10 --margin 0.03 --floor 0.08]

For every complete bagged run under the folder (and the calibration), bagmodel.stop_rule.replay
cuts its series where the rule would have stopped the shear, and the run's results are
computed again on the cut series: strength, failure kind, ε1 and T at failure (per bag), and,
over the study, the stabilised λ per δ and σ3 (analysis/tension.py, every run cut).  Prints one
row per run and the shear saved per δ and over the study (as a fraction of the shear records,
which is the fraction of shear steps).  Exit 0 when every result is identical, 1 otherwise.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from bagmodel.stop_rule import StopRule, replay

from . import tension
from .load import load_results


def check(root, rule=StopRule()):
    """dict(runs=[per run: name, delta_deg, sigma3_kPa, seed, failure, eps1_at_failure,
    eps1_stop, shear_fraction_saved, same (per key)], lambda_same (dict (δ, σ3, seed) ->
    bool), lambda_full, lambda_cut (stabilised values), saved_by_delta (mean fraction),
    saved_overall, all_same)."""
    rs = load_results(root, deltas="present")
    rows, replays = [], []
    for c in rs.complete():
        if c.series is None or len(c.series.get("eps1", ())) == 0:
            continue
        r = replay(c.series, rule)
        replays.append((c, r))
        rows.append(dict(name=c.name, delta_deg=c.delta_deg, sigma3_kPa=c.sigma3_kPa, seed=c.seed,
                         failure=c.get("failure", None), eps1_at_failure=float(c.get("eps1_at_failure")),
                         eps1_stop=r["eps1_stop"], shear_fraction_saved=r["shear_fraction_saved"], same=r["same"]))
    full, _ = tension.lambda_table(rs)
    saved_series = {}
    for c, r in replays:                       # the analysis reads the cut series from here on
        saved_series[c.name] = c._cache.get("series.csv")
        c._cache["series.csv"] = r["cut"]
    try:
        cut, _ = tension.lambda_table(rs)
    finally:
        for c, _r in replays:
            c._cache["series.csv"] = saved_series[c.name]
    lam_full = {k: v[1].value for k, v in full.items()}
    lam_cut = {k: v[1].value for k, v in cut.items()}
    lam_same = {k: (k in lam_cut and (lam_full[k] == lam_cut[k] or (np.isnan(lam_full[k]) and np.isnan(lam_cut[k]))))
                for k in lam_full}
    by_delta = {}
    for row in rows:
        by_delta.setdefault(row["delta_deg"], []).append(row["shear_fraction_saved"])
    all_same = all(all(r["same"].values()) for r in rows) and all(lam_same.values()) and set(lam_cut) == set(lam_full)
    return dict(runs=rows, lambda_same=lam_same, lambda_full=lam_full, lambda_cut=lam_cut,
                saved_by_delta={d: float(np.mean(v)) for d, v in by_delta.items()},
                saved_overall=float(np.mean([r["shear_fraction_saved"] for r in rows])) if rows else 0.0,
                all_same=bool(all_same), rule=rule)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.stop_rule_check", description=__doc__.split("\n\n")[0])
    ap.add_argument("root", help="a results folder (results/<preset>)")
    d = StopRule()
    ap.add_argument("--drop", type=float, default=d.drop_fraction, help=f"drop_fraction (default {d.drop_fraction})")
    ap.add_argument("--margin", type=float, default=d.strain_margin, help=f"strain_margin (default {d.strain_margin})")
    ap.add_argument("--floor", type=float, default=d.eps1_floor, help=f"eps1_floor (default {d.eps1_floor})")
    a = ap.parse_args(argv)
    try:
        rule = StopRule(a.drop, a.margin, a.floor)
    except ValueError as exc:
        print(f"stop_rule_check: error: {exc}", file=sys.stderr)
        return 2
    res = check(a.root, rule)
    print(f"rule: stop once eps1 >= {rule.eps1_floor:g}, {rule.strain_margin:g} past the failure record, "
          f"with the running mean {rule.drop_fraction:.0%} below it since")
    print("| run | failure | eps1 at failure | eps1 stop | shear saved | results identical |")
    print("|---|---|---|---|---|---|")
    for r in sorted(res["runs"], key=lambda r: (r["delta_deg"] is None, r["delta_deg"] or 0, r["sigma3_kPa"], str(r["seed"]))):
        bad = [k for k, v in r["same"].items() if not v]
        print(f"| {r['name']} | {r['failure']} | {r['eps1_at_failure']:.4f} | {r['eps1_stop']:.4f} "
              f"| {r['shear_fraction_saved']:.0%} | {'yes' if not bad else 'NO: ' + ', '.join(bad)} |")
    lam_bad = [k for k, v in res["lambda_same"].items() if not v]
    print(f"lambda: {len(res['lambda_same']) - len(lam_bad)} of {len(res['lambda_same'])} stabilised values identical"
          + (f"; differ: {lam_bad}" if lam_bad else ""))
    print("shear saved per delta: " + ", ".join(f"{'calib' if d is None else f'{d:g}'}: {v:.0%}"
                                                for d, v in sorted(res["saved_by_delta"].items(),
                                                                   key=lambda kv: (kv[0] is None, kv[0] or 0))))
    print(f"over the runs: {res['saved_overall']:.0%} of the shear; every result identical: {res['all_same']}")
    return 0 if res["all_same"] else 1


if __name__ == "__main__":
    sys.exit(main())
