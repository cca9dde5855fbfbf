"""The accuracy map written out: its tables (markdown), its frontier plot and its command line.

    /usr/bin/python3 -m analysis.accuracy_report results/accuracy [--doc docs/accuracy-speed.md]

Writes <folder>/accuracy.json, <folder>/accuracy.md and <folder>/frontier.png, and
with ``--doc`` the table into the markdown file between the accuracy-table markers.

The quantities, the pairing over seeds and the rule that chooses ``fast`` are in
analysis/accuracy.py; this module only presents them.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

from analysis.accuracy import (DELTAS_C, INERTIAL_MAX, TOL_C_FRACTION, TOL_LAMBDA, TOL_RATE_STRENGTH_PCT, choose,
                               compare, differences, lender, link_backend, load_settings, paired,
                               rate_convergence, reference_c0, reference_name, reference_repeats, resolution,
                               role, seed_spread, setting_metrics)
from bagmodel import studies

#: the first line of ``--help`` (the map's own title, analysis/accuracy.py)
DESCRIPTION = "The accuracy map: one knob at a time around a reference setting."


def _verdict(v):
    """The last column of a setting: a cheaper one is a candidate for ``fast`` (passes or
    why not); a costlier one (cost ≥ the reference's: a finer numerical knob, or a larger
    specimen) checks the reference, which agrees with it when every paired difference is
    resolved inside its tolerance."""
    ok, why, cost, _n = v
    if cost < 1.0:
        return "**pass**" if ok else "no: " + "; ".join(why)
    return "costlier; `ref` agrees (resolved)" if ok else "costlier; `ref` not certified against it: " + "; ".join(why)


def link_markdown(lb):
    """The paired link-backend comparison (analysis.accuracy.link_backend) as a markdown table."""
    w = lb["window_eps1"] or ("?", "?")
    out = [f"Link backend, paired: each variant sheared from the same consolidated reference state, δ = 0, "
           f"in one process (`{os.path.basename(lb['file'])}`; window means over ε1 {w[0]}–{w[1]}). "
           "Step cost: `make bench` (docs/benchmarks.md).", "",
           "| links | strength (kPa) | Δ (%) | failure | T at failure (N/m) | Δ (%) | Δ mean deviator (%) "
           "| Δ mean T (%) |",
           "|---|---|---|---|---|---|---|---|"]
    for r in lb["rows"]:
        out.append(f"| {r['label']} | {r['strength_kPa']:.1f} | {r['d_strength_pct']:+.1f} | {r['failure']} | "
                   f"{r['T_N_per_m']:.0f} | {r['d_T_pct']:+.1f} | {r['d_mean_deviator_pct']:+.1f} | "
                   f"{r['d_mean_T_pct']:+.1f} |")
    return "\n".join(out)


def frontier_plot(metrics, spread, path, ref=None, study=None):
    """Error against cost: |Δ strength|, |Δc(0°)|, |Δc(45°)| (% of the reference c(0°)) and
    |Δλ(30°)|; a knob with seed repeats is drawn at its paired means, the reference's own seed
    repeats (x) show the packing spread."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ref = reference_name(ref, study)
    c_ref0 = abs(reference_c0(metrics, ref, study) or math.nan)
    pairs = paired(metrics, ref, study)
    points = {}
    for k, m in metrics.items():
        base, seed = role(k, study)
        if base == ref and seed != 1:
            points[k] = m                    # a packing repeat of the reference: the spread
        elif base != ref and seed == 1:      # a knob: its paired seed means where it has seeds
            p = pairs.get(base)
            points[k] = dict(m, **{q: p[q] for q in ("d_strength_pct", "d_c_kPa", "d_lambda30")}) \
                if p and p["n"] > 1 else m
    for k, m in points.items():
        x = m["cost_ratio"]
        if x is None:
            continue
        mk = "x" if role(k, study)[0] == ref else "o"
        pts = [(m["d_strength_pct"], "C0"),
               (None if m["d_c_kPa"].get(0.0) is None else 100 * m["d_c_kPa"][0.0] / c_ref0, "C1"),
               (None if m["d_c_kPa"].get(45.0) is None else 100 * m["d_c_kPa"][45.0] / c_ref0, "C3")]
        for y, col in pts:
            if y is not None:
                a1.scatter(x, abs(y), color=col, marker=mk)
        top = max(abs(y) for y, _ in pts if y is not None) if any(y is not None for y, _ in pts) else None
        if top is not None:
            a1.annotate(k, (x, top), fontsize=7, xytext=(4, 3), textcoords="offset points")
        if m["d_lambda30"] is not None:
            a2.scatter(x, abs(m["d_lambda30"]), color="C2", marker=mk)
            a2.annotate(k, (x, abs(m["d_lambda30"])), fontsize=7, xytext=(4, 3), textcoords="offset points")
    a1.scatter([], [], color="C0", label="|Δ strength| at δ = 0 (%)")
    a1.scatter([], [], color="C1", label="|Δc(0°)| (% of c_ref(0°))")
    a1.scatter([], [], color="C3", label="|Δc(45°)| (% of c_ref(0°))")
    a1.axhline(100 * TOL_C_FRACTION, color="k", ls="--", lw=0.8, label="c tolerance")
    if spread and "c0_kPa" in spread:
        a1.axhspan(0, 100 * spread["c0_kPa"]["std"] / c_ref0, color="0.88",
                   label="seed sd of c(0°)", zorder=0)
    a2.axhline(TOL_LAMBDA, color="k", ls="--", lw=0.8, label="λ tolerance")
    if spread and "lambda30" in spread:
        a2.axhspan(0, spread["lambda30"]["std"], color="0.88", label="seed sd of λ(30°)", zorder=0)
    xs = [m["cost_ratio"] for m in points.values() if m["cost_ratio"] is not None and m["cost_ratio"] > 0]
    for ax, ylabel in ((a1, "difference from the reference (%)"), (a2, "|Δλ(30°)|")):
        ax.set_xlabel("cost: body-steps of the δ = 0 case / reference")
        ax.set_ylabel(ylabel)
        if xs:                       # a log axis needs a positive cost (none before a knob ran)
            ax.set_xscale("log")
        else:
            ax.text(0.5, 0.5, "no knob with a measured cost yet", transform=ax.transAxes, ha="center")
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("Accuracy against cost, one knob at a time (x: seed repeats)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _f(v, fmt):
    return "–" if v is None else format(v, fmt)


def _overrides(m, r):
    """What a setting moves against the reference, as its runs were asked for: their --set
    overrides beyond the reference's, and the seed; the parameters that differ when the
    runs do not record their overrides.  "–" for none."""
    ov, ref_ov = m.get("overrides"), r.get("overrides") or {}
    if ov is None:
        diff = differences(m["params"], r["params"])
    else:
        diff = {k: v for k, v in sorted(ov.items()) if ref_ov.get(k) != v}
        if m.get("seed") not in (None, r.get("seed")):
            diff["seed"] = m["seed"]
    return ", ".join(f"{a}={b}" for a, b in diff.items()) or "–"


def markdown(metrics, spread, rate, chosen, verdicts, ref=None, study=None):
    """The map as markdown: one row per setting (the reference, its seed repeats, then the knobs),
    the tolerances, the seed spread, the rate convergence, the paired differences over seeds
    with their 95 % intervals and resolution, and the choice of ``fast``."""
    ref = reference_name(ref, study)
    r = metrics[ref]
    head = ("| setting | overrides vs reference | cases | strength δ=0 (kPa) | Δ (%) | raw peak (kPa) | Δ raw (%) "
            "| T at failure (N/m) | Δ (%) "
            "| φ fill (°) | c(0°) (kPa) | Δc(0°) | c(30°) | c(45°) | Δc(45°) | λ(30°) | Δλ(30°) | λ_f(30°) "
            "| cost / ref | wall δ=0 (s) | I | fast? |")
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    repeats = reference_repeats(metrics, ref, study)
    order = [ref] + repeats + sorted(k for k in metrics if k != ref and k not in repeats)
    for k in order:
        m = metrics[k]
        ov = _overrides(m, r)
        c = m["c_kPa"]
        dc = m["d_c_kPa"]
        lam = _f(m["lambda30"], ".2f") + ("" if m["lambda30_stabilised"] in (None, True) else "*")
        verdict = "reference" if k == ref else ("–" if k not in verdicts else _verdict(verdicts[k])
                                                + ("" if verdicts[k][3] <= 1
                                                   else f" (paired means over {verdicts[k][3]} seeds)"))
        calib = "" if m["calib_from"] in ("own", None) else f" ({m['calib_from']} calib)"
        out.append(
            f"| {k} | {ov} | {len(m['cases'])}{calib} | {_f(m['strength_kPa'], '.1f')} | "
            f"{_f(m['d_strength_pct'], '+.1f')} | {_f(m['strength_peak_raw_kPa'], '.1f')} | "
            f"{_f(m['d_strength_raw_pct'], '+.1f')} | {_f(m['T_N_per_m'], '.0f')} | {_f(m['d_T_pct'], '+.1f')} | "
            f"{_f(m['phi_fill_deg'], '.1f')} | {_f(c.get(0.0), '.1f')} | {_f(dc.get(0.0), '+.1f')} | "
            f"{_f(c.get(30.0), '.1f')} | {_f(c.get(45.0), '.1f')} | {_f(dc.get(45.0), '+.1f')} | {lam} | "
            f"{_f(m['d_lambda30'], '+.2f')} | {_f(m['lambda30_f'], '.2f')} | {_f(m['cost_ratio'], '.2f')} | "
            f"{_f(m['wall_s'], '.0f')} | {_f(m['inertial_number'], '.2g')} | {verdict} |")
    out.append("")
    out.append(f"σ3 = {r['sigma3_kPa']:g} kPa. c from the bagged and the fill strength at that σ3 "
               "(`single_stress_cohesion`); Δc in kPa. * λ still drifting at the end of the run. "
               f"Tolerances: |Δc| ≤ {100 * TOL_C_FRACTION:.0f} % of c_ref(0°) = "
               f"{_f(None if reference_c0(metrics, ref, study) is None else TOL_C_FRACTION * abs(reference_c0(metrics, ref, study)), '.1f')} kPa "
               f"for c(0°) and c(45°); |Δλ(30°)| ≤ {TOL_LAMBDA}; I at failure ≤ {INERTIAL_MAX:g} (quasi-static).")
    if spread:
        parts = []
        for q, lab, fmt in (("strength_kPa", "strength", ".1f"), ("T_N_per_m", "T at failure", ".0f"),
                            ("c0_kPa", "c(0°)", ".1f"), ("c45_kPa", "c(45°)", ".1f"), ("lambda30", "λ(30°)", ".2f")):
            if q in spread:
                s = spread[q]
                cv = "" if q in ("c45_kPa", "lambda30") else f" (CV {_f(s['cv_pct'], '.1f')} %)"
                parts.append(f"{lab} {s['mean']:{fmt}} ± {s['std']:{fmt}}{cv} [n = {s['n']}]")
        n = max(s["n"] for s in spread.values())
        out.append(f"Seed spread over {n} packings at the reference settings (mean ± sample std): "
                   + "; ".join(parts) + ".")
    if rate:
        sd = rate.get("d_strength_sd_pct")
        dcs = rate.get("d_c_sd_kPa") or {}
        out.append(f"Rate convergence: halving the loading rate at the reference (I {_f(rate['inertial_number_ref'], '.2g')}"
                   f" → {_f(rate['inertial_number_half'], '.2g')}) changes the strength at δ = 0 by "
                   f"{rate['d_strength_pct']:+.1f} %" + ("" if sd is None else f" ± {sd:.1f} %")
                   + (f" (paired mean over {rate['n_seeds']} seeds)" if rate["n_seeds"] > 1 else " (one seed)")
                   + f" against a tolerance of {rate['tol_pct']:g} %: "
                   + ("**converged**" if rate["converged"] else "**not converged**")
                   + f" (the raw largest record, seed 1: {_f(rate['d_strength_raw_pct'], '+.1f')} %)."
                   + "".join(f" Δc({d:g}°) = {v:+.1f}" + ("" if dcs.get(d) is None else f" ± {dcs[d]:.1f}") + " kPa."
                             for d, v in sorted(rate["d_c_kPa"].items())))
    pairs = paired(metrics, ref, study)
    multi = {k: p for k, p in pairs.items() if p["n"] > 1}
    if multi:
        out += ["", "Paired differences over seeds (knob at seed N minus the reference at seed N: the same "
                "discs, and for a knob outside the preparation the same consolidated state; a size knob "
                "draws other discs), mean ± sample std:", "",
                "| knob | seeds | Δ strength (%) | Δc(0°) (kPa) | Δc(30°) (kPa) | Δc(45°) (kPa) | Δλ(30°) "
                "| 95 % interval Δc(0°) | Δc(45°) | Δλ(30°) | against the tolerance (c(0°), c(45°), λ(30°)) | cost / ref |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        c_tol = None if reference_c0(metrics, ref, study) is None else TOL_C_FRACTION * abs(reference_c0(metrics, ref, study))

        def pm(mu, sd, fmt):
            return "–" if mu is None else (format(mu, fmt) + ("" if sd is None else " ± " + format(sd, fmt.lstrip("+"))))

        def iv(ci, fmt):
            return "–" if ci is None else f"[{ci[0]:{fmt}}, {ci[1]:{fmt}}]"
        for k, p in sorted(multi.items()):
            res = [resolution(p["d_c_ci95_kPa"].get(0.0), c_tol) if c_tol else None,
                   resolution(p["d_c_ci95_kPa"].get(45.0), c_tol) if c_tol else None,
                   resolution(p["d_lambda30_ci95"], TOL_LAMBDA)]
            out.append(f"| {k} | {', '.join(map(str, p['seeds']))} | {pm(p['d_strength_pct'], p['d_strength_sd_pct'], '+.1f')} | "
                       + " | ".join(pm(p["d_c_kPa"].get(d), p["d_c_sd_kPa"].get(d), "+.1f") for d in DELTAS_C)
                       + f" | {pm(p['d_lambda30'], p['d_lambda30_sd'], '+.2f')} | "
                       + f"{iv(p['d_c_ci95_kPa'].get(0.0), '+.1f')} | {iv(p['d_c_ci95_kPa'].get(45.0), '+.1f')} | "
                       + f"{iv(p['d_lambda30_ci95'], '+.2f')} | {', '.join(r or '–' for r in res)} | "
                       + f"{_f(p['cost_ratio'], '.2f')} |")
        out += ["", "inside / outside: the paired mean's 95 % t-interval lies wholly within / beyond the "
                "tolerance; unresolved: it straddles a bound, and more seeds are needed to decide."]
    out.append("")
    out.append(f"Choice of `fast`: **{chosen}**" + (" (no cheaper setting passes)." if chosen == ref else "."))
    return "\n".join(out)


def _jsonable(metrics):
    """``metrics`` as JSON can hold it: float keys as their %g text, non-finite floats as None."""
    def fix(v):
        if isinstance(v, dict):
            return {(f"{k:g}" if isinstance(k, float) else k): fix(x) for k, x in v.items()}
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v
    return fix(metrics)


def main(argv=None):
    """The command line: load, measure, pair and choose (analysis/accuracy.py), then write
    accuracy.md, accuracy.json and frontier.png into the folder and, with ``--doc``, the table
    between the accuracy-table markers of that markdown file.  Returns the exit status:
    0 when written, 2 with a one-line error (no folder, no usable reference, bad study file)."""
    ap = argparse.ArgumentParser(prog="python3 -m analysis.accuracy_report", description=DESCRIPTION)
    ap.add_argument("folder")
    ap.add_argument("--doc", help="also write the table into this markdown file (between markers)")
    ap.add_argument("--studies", default=studies.STUDIES_FILE,
                    help="the studies file declaring the `accuracy` study (default bagmodel/studies.toml)")
    args = ap.parse_args(argv)
    if not os.path.isdir(args.folder):
        print(f"error: {args.folder!r} is not a folder", file=sys.stderr)
        return 2
    try:
        study = studies.get("accuracy", studies.load(args.studies))
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    reference = study.reference
    settings = load_settings(args.folder)
    if reference not in settings:
        print(f"error: no reference setting (folder {reference!r}) in {args.folder!r}", file=sys.stderr)
        return 2
    pending = sorted(k for k, rs in settings.items() if not rs.complete())
    if reference in pending:
        print(f"error: the reference setting {os.path.join(args.folder, reference)!r} has no complete case yet",
              file=sys.stderr)
        return 2
    metrics, unusable = {}, []
    for k, rs in settings.items():
        if k in pending:
            continue
        # a setting declared fill-neutral borrows the calibration of the reference at its seed
        lend = lender(k, study)
        try:
            metrics[k] = setting_metrics(rs, settings[lend] if lend in settings else None)
        except ValueError as exc:
            unusable.append(f"{k} ({exc})")
    if reference not in metrics:
        print(f"error: the reference setting is unusable: {'; '.join(unusable)}", file=sys.stderr)
        return 2
    try:
        compare(metrics, study=study)
        chosen, verdicts = choose(metrics, study=study)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    spread = seed_spread(metrics, study=study)
    rate = rate_convergence(metrics, study=study)
    frontier_plot(metrics, spread, os.path.join(args.folder, "frontier.png"), study=study)
    table = markdown(metrics, spread, rate, chosen, verdicts, study=study)
    if pending:
        table += "\n\nNo complete case yet (not run, running or failed): " + ", ".join(pending) + "."
    if unusable:
        table += "\n\nLeft out, their outputs cannot be read: " + "; ".join(unusable) + "."
    lb = link_backend(args.folder)
    if lb:
        table += "\n\n" + link_markdown(lb)
    with open(os.path.join(args.folder, "accuracy.md"), "w") as fh:
        fh.write(table + "\n")
    with open(os.path.join(args.folder, "accuracy.json"), "w") as fh:
        json.dump(_jsonable(dict(settings=metrics, seed_spread=spread, rate_convergence=rate, chosen=chosen,
                                 paired=paired(metrics, study=study),
                                 verdicts={k: dict(passes=v[0], reasons=v[1], cost_ratio=v[2], n_seeds=v[3])
                                           for k, v in verdicts.items()},
                                 link_backend=link_backend(args.folder),
                                 tolerances=dict(c_fraction_of_ref_c0=TOL_C_FRACTION, lambda30=TOL_LAMBDA,
                                                 rate_strength_pct=TOL_RATE_STRENGTH_PCT,
                                                 inertial_number_max=INERTIAL_MAX))),
                  fh, indent=2)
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
