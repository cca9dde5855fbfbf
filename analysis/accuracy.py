"""The accuracy map: one knob at a time around a reference case (issue 5 §2).

    /usr/bin/python3 -m analysis.accuracy results/accuracy [--doc docs/accuracy-speed.md]

Each sub-folder of results/accuracy/ is one run of the same case (δ, σ3) with
one setting changed from the reference (folder ``ref``); seed_* folders repeat
the reference with other packing seeds and give the statistical spread.  For
every run: strength, T of the middle bag at failure, wall time and steps, and
their relative differences from the reference; cost is counted in body-steps
(steps × bodies), since wall time on a shared machine swings with the load; a plot of |error| against cost
(the frontier) goes to <folder>/frontier.png.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np


def load_runs(root):
    runs = {}
    for name in sorted(os.listdir(root)):
        path = os.path.join(root, name, "summary.json")
        if os.path.exists(path):
            with open(path) as fh:
                runs[name] = json.load(fh)
    return runs


def accuracy_table(runs):
    """Rows: knob, strength_kPa, T_N_per_m, wall_s, steps, err_strength_pct, err_T_pct, cost ratio."""
    if "ref" not in runs:
        raise ValueError("no reference run (folder 'ref') in the accuracy results")
    ref = runs["ref"]
    rows = []
    for name, s in runs.items():
        ok = s.get("status") == "complete"
        st, T = s.get("strength_kPa"), s.get("T_mid_at_failure_N_per_m")
        rows.append(dict(
            knob=name, status=s.get("status"), overrides=s.get("overrides", {}), seed=s.get("seed"),
            strength_kPa=st, T_N_per_m=T, wall_s=s.get("wall_s"), steps=s.get("steps"),
            dt_s=s.get("dt_s"), inertial_number=s.get("inertial_number"),
            sigma3_error_max_pct=s.get("sigma3_error_max_pct"),
            err_strength_pct=100 * (st - ref["strength_kPa"]) / ref["strength_kPa"] if ok else None,
            err_T_pct=100 * (T - ref["T_mid_at_failure_N_per_m"]) / ref["T_mid_at_failure_N_per_m"]
            if ok and ref["T_mid_at_failure_N_per_m"] else None,
            # cost = body-steps: wall time on this shared machine swings by 3x with the load
            cost_ratio=(s["steps"] * s["n_bodies"]) / (ref["steps"] * ref["n_bodies"])
            if s.get("steps") and s.get("n_bodies") else None))
    return rows


def seed_spread(runs):
    """Mean and sample std of strength and T over the reference and its seed_* repeats."""
    keys = ["ref"] + [k for k in runs if k.startswith("seed_")]
    st = np.array([runs[k]["strength_kPa"] for k in keys if runs[k].get("status") == "complete"])
    T = np.array([runs[k]["T_mid_at_failure_N_per_m"] for k in keys if runs[k].get("status") == "complete"])
    if st.size < 2:
        return None
    return dict(n=int(st.size), strength_mean_kPa=float(st.mean()), strength_std_kPa=float(st.std(ddof=1)),
                strength_cv_pct=float(100 * st.std(ddof=1) / st.mean()),
                T_mean_N_per_m=float(T.mean()), T_std_N_per_m=float(T.std(ddof=1)),
                T_cv_pct=float(100 * T.std(ddof=1) / T.mean()))


def frontier_plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for r in rows:
        if r["err_strength_pct"] is None or r["knob"] == "ref":
            continue
        ax.scatter(r["cost_ratio"], abs(r["err_strength_pct"]), color="C0")
        ax.scatter(r["cost_ratio"], abs(r["err_T_pct"]), color="C1", marker="s")
        ax.annotate(r["knob"], (r["cost_ratio"], abs(r["err_strength_pct"])), fontsize=8,
                    xytext=(4, 3), textcoords="offset points")
    ax.scatter([], [], color="C0", label="|Δ strength| (%)")
    ax.scatter([], [], color="C1", marker="s", label="|Δ T at failure| (%)")
    ax.set_xlabel("cost: body-steps / body-steps of the reference")
    ax.set_ylabel("difference from the reference (%)")
    ax.set_title("Accuracy against cost, one knob at a time")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def markdown(rows, spread, ref):
    out = ["| run | overrides | status | strength (kPa) | Δ strength (%) | T at failure (N/m) | Δ T (%) "
           "| wall (s) | cost / ref (body-steps) | steps | I | σ3 err max (%) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        f = lambda v, fmt: "–" if v is None else format(v, fmt)  # noqa: E731
        ov = ", ".join(f"{k}={v}" for k, v in (r["overrides"] or {}).items()) or \
            ("seed " + str(r["seed"]) if r["knob"].startswith("seed") else "–")
        out.append(f"| {r['knob']} | {ov} | {r['status']} | {f(r['strength_kPa'], '.1f')} | "
                   f"{f(r['err_strength_pct'], '+.1f')} | {f(r['T_N_per_m'], '.0f')} | {f(r['err_T_pct'], '+.1f')} | "
                   f"{f(r['wall_s'], '.0f')} | {f(r['cost_ratio'], '.2f')} | {r['steps']} | "
                   f"{f(r['inertial_number'], '.2g')} | {f(r['sigma3_error_max_pct'], '.2f')} |")
    if spread:
        out.append("")
        out.append(f"Seed spread over {spread['n']} packings (reference settings): strength "
                   f"{spread['strength_mean_kPa']:.1f} ± {spread['strength_std_kPa']:.1f} kPa "
                   f"(CV {spread['strength_cv_pct']:.1f} %), T at failure {spread['T_mean_N_per_m']:.0f} ± "
                   f"{spread['T_std_N_per_m']:.0f} N/m (CV {spread['T_cv_pct']:.1f} %).")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.accuracy", description=__doc__.split("\n\n")[0])
    ap.add_argument("folder")
    ap.add_argument("--doc", help="also write the table into this markdown file (between markers)")
    args = ap.parse_args(argv)
    if not os.path.isdir(args.folder):
        print(f"error: {args.folder!r} is not a folder", file=sys.stderr)
        return 2
    runs = load_runs(args.folder)
    try:
        rows = accuracy_table(runs)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    spread = seed_spread(runs)
    frontier_plot(rows, os.path.join(args.folder, "frontier.png"))
    table = markdown(rows, spread, runs["ref"])
    with open(os.path.join(args.folder, "accuracy.md"), "w") as fh:
        fh.write(table + "\n")
    with open(os.path.join(args.folder, "accuracy.json"), "w") as fh:
        json.dump(dict(rows=rows, seed_spread=spread), fh, indent=2)
    print(table)
    print(f"frontier: {os.path.join(args.folder, 'frontier.png')}")
    if args.doc and os.path.exists(args.doc):
        text = open(args.doc).read()
        a, b = "<!-- accuracy-table -->", "<!-- /accuracy-table -->"
        if a in text and b in text:
            text = text[: text.index(a) + len(a)] + "\n" + table + "\n" + text[text.index(b):]
            with open(args.doc, "w") as fh:
                fh.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
