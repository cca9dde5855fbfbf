"""c(δ) with friction on the bag interfaces: the interface study's settings side by side.

    /usr/bin/python3 -m analysis.interface_study results --preset fast [--out DIR]

A setting is a pair (soil-on-fabric μ, interface μ): ``contacts.particle_bag.mu``, the
friction of a disc on a bag particle, and ``contacts.bag_interface.mu``, the friction
between bag particles of different bags (docs/model.md, "Friction per pair").  The settings
are (0, 0), the matrix's own runs in ``<results>/<preset>``, and the ``interfaces-*``
studies of bagmodel/studies.toml, each in its own folder.  Per setting and δ:

* c_sim at the calibration φ (the frictional box's, as the study of record), with its
  95 % interval over seeds (analysis.study.seed_uncertainty);
* the theory's inputs measured in the runs (analysis.theory_inputs.by_delta): the wrapped
  soil's φ_w, T, c_sim(φ_w) / Eq. (14)(T, φ_w), the interfaces' mobilised τ/σn;
* which mechanism governed each run (bagmodel.interfaces.governing_mechanism: the wrapped
  soil, interface slip or a bag break) and where it failed (failure path);
* φ_i of the setting, the sliding envelope through the origin of the interface shear tests
  (yade_scripts/interface_shear.py) run with the same two friction values, found by the
  values their summaries record under ``<results>/<preset>/interface*``;
* what the closed form names at the run's own T, φ_w and that φ_i: the lesser of Eq. (11)
  and the slip criterion (bagmodel.theory.governing_mechanism_closed_form), how often it
  names the governing mechanism, and σ1f over the slip closed form where it predicts slip.

A setting's folder without calibration runs borrows those of ``<results>/<preset>``: the
fill alone has no bag particle, so neither friction value reaches it, and its runs are the
same runs.  Writes ``interface_study.md`` (the figure inline), ``interface_study.csv``
(one row per setting and δ) and ``interface_study.json`` into ``<results>/<preset>-mu/``
(or ``--out``).  Exit 0 even where settings have no runs yet (the report says so), 2 on bad
usage.  Index: Setting, settings, phi_i_by_setting, setting_results, summarise, rows,
overall, markdown, main.
"""
from __future__ import annotations

import argparse
import csv
import glob
import json
import math
import os
import sys
from dataclasses import dataclass, replace

from bagmodel import studies as S
from bagmodel.cases import seed_sort_key

from . import theory_inputs as _inputs
from .interface_phi import summarise as _phi_summary
from .load import load_results
from .study import study_from_results

DELTAS = (0.0, 30.0, 45.0)
SIGMA3S = (100.0, 200.0, 300.0)
KEYS = {"contacts.particle_bag.mu": "soil_fabric_mu", "contacts.bag_interface.mu": "interface_mu"}


@dataclass(frozen=True)
class Setting:
    """One friction setting: its study (None for the matrix's own runs), its folder under the
    results root, and its two friction values (Table 1's 0 where the study sets none)."""
    name: str
    study: str | None
    folder: str
    soil_fabric_mu: float
    interface_mu: float
    overrides: tuple = ()          # the study's --set items as (key, value) pairs, sorted

    @property
    def pair(self):
        return (self.soil_fabric_mu, self.interface_mu)


def _override_items(items):
    """Sorted (key, value) pairs of --set items or of a summary's ``overrides`` dict, numbers as
    floats, so that the two compare."""
    pairs = items.items() if isinstance(items, dict) else (str(x).partition("=")[::2] for x in items)
    out = []
    for k, v in pairs:
        try:
            v = float(v)
        except (TypeError, ValueError):
            v = str(v)
        out.append((str(k).strip(), v))
    return tuple(sorted(out))


def _mu_of_sets(sets):
    mu = dict(soil_fabric_mu=0.0, interface_mu=0.0)
    for item in sets:
        key, _, value = item.partition("=")
        if key.strip() in KEYS:
            mu[KEYS[key.strip()]] = float(value)
    return mu


def settings(preset, studies=None):
    """The interface study's settings at ``preset``: (0, 0) first (the matrix's folder), then
    every ``interfaces-*`` study of bagmodel/studies.toml in file order."""
    studies = S.load() if studies is None else studies
    matrix = studies["matrix"]
    out = [Setting("fabric0-interface0", None, matrix.folder.format(preset=preset), 0.0, 0.0)]
    for name, st in studies.items():
        if name.startswith("interfaces-"):
            mu = _mu_of_sets(st.set)
            out.append(Setting(f"fabric{mu['soil_fabric_mu']:g}-interface{mu['interface_mu']:g}", name,
                               st.folder.format(preset=preset), mu["soil_fabric_mu"], mu["interface_mu"],
                               _override_items(st.set)))
    return out


def phi_i_by_setting(preset_root, preset=None):
    """{overrides: dict(phi_i_deg (sliding, through the origin), phi_i_peak_deg, sigma_n_kPa
    (list), n_runs)} from the finished interface shear tests under ``<preset_root>/interface*``
    (of ``preset`` when given), grouped by the overrides their summaries record (sorted
    (key, value) pairs, as :attr:`Setting.overrides`): a run of other settings, such as another
    bag-particle spacing, is never pooled with a setting's."""
    groups = {}
    for path in sorted(glob.glob(os.path.join(preset_root, "interface*", "**", "summary.json"), recursive=True)):
        try:
            with open(path) as fh:
                s = json.load(fh)
        except (OSError, ValueError):
            continue
        if s.get("kind") != "interface_shear" or s.get("status") != "complete" \
                or "tau_over_sigma_n_sliding" not in s or (preset is not None and s.get("preset") != preset):
            continue
        s["folder"] = os.path.dirname(path)
        groups.setdefault(_override_items(s.get("overrides") or {}), []).append(s)
    out = {}
    for key, runs in groups.items():
        summ = _phi_summary(runs)
        out[key] = dict(phi_i_deg=float(summ["sliding"]["phi_i_origin_deg"]),
                        phi_i_peak_deg=float(summ["peak"]["phi_i_origin_deg"]),
                        sigma_n_kPa=sorted(float(r["sigma_n_kPa"]) for r in runs), n_runs=len(runs))
    return out


def setting_results(folder, base_folder, deltas=DELTAS, sigma3s=SIGMA3S):
    """The ResultSet of a setting's folder; where it has no complete calibration run, the
    calibration cases of ``base_folder`` (the matrix's) take their place."""
    rs = load_results(folder, deltas=deltas, sigma3s=sigma3s, include_present=False)
    if rs.calibration() or os.path.abspath(folder) == os.path.abspath(base_folder) \
            or not os.path.isdir(base_folder):
        return rs
    base = load_results(base_folder, deltas=(), sigma3s=sigma3s, include_present=False)
    cases = {n: c for n, c in rs.cases.items() if c.kind != "calib"}
    cases.update({n: c for n, c in base.cases.items() if c.kind == "calib" and c.ok})
    seeds = tuple(sorted(set(rs.seeds) | {c.seed for c in base.calibration()}, key=seed_sort_key))
    return replace(rs, cases=cases, seeds=seeds)


def summarise(setting, results, phi_i):
    """Per δ of one setting: dict(c_kPa, c_ci95_kPa, n_seeds, n_runs, phi_calibration_deg,
    and the theory inputs of analysis.theory_inputs.by_delta at the setting's ``phi_i``
    (None: no interface shear test with its values))."""
    study = study_from_results(results)
    inputs = _inputs.by_delta(results, {"frictional_box": study.phi_calibration_deg}, phi_i_deg=phi_i)
    out = {}
    for d in results.deltas:
        u = (study.uncertainty or {}).get(d) or {}
        x = inputs.get(d)
        if x is None and not u:
            continue
        c = u.get("c_kPa")
        env = study.envelopes.get(d)
        if c is None and env is not None and env.fixed is not None:
            c = env.fixed.c_Pa / 1e3            # one seed: the envelope's c, without an interval
        out[d] = dict(c_kPa=c, c_ci95_kPa=u.get("c_ci95_kPa"), n_seeds=u.get("n_seeds", 0),
                      n_runs=len(results.bagged(d)), phi_calibration_deg=study.phi_calibration_deg,
                      inputs=x)
    return out


def _f(x, fmt="{:.1f}"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def rows(per_setting, phis):
    """One flat row per (setting, δ): the CSV and the report's table.  ``per_setting``:
    [(Setting, summarise(...))], ``phis``: phi_i_by_setting(...)."""
    out = []
    for st, by_d in per_setting:
        phi = phis.get(st.overrides)
        for d, v in sorted(by_d.items()):
            x = v["inputs"] or {}
            mech = x.get("mechanisms") or {}
            pred = x.get("mechanisms_predicted") or {}
            paths = x.get("failure_paths") or {}
            ci = v["c_ci95_kPa"] or (None, None)
            slip = x.get("sigma1_sim_over_slip_closed_form") or []
            n_closed = sum(pred.values()) if pred else 0
            agree = x.get("mechanism_agreement")
            pred_np = x.get("mechanisms_predicted_nonpersistent") or {}
            agree_np = x.get("mechanism_agreement_nonpersistent")
            n_np = sum(pred_np.values()) if pred_np else 0
            ratio_np = x.get("sigma1_sim_over_nonpersistent_slip") or []
            out.append(dict(
                setting=st.name, soil_fabric_mu=st.soil_fabric_mu, interface_mu=st.interface_mu, delta_deg=d,
                n_runs=v["n_runs"], n_seeds=v["n_seeds"], c_kPa=v["c_kPa"], c_lo_kPa=ci[0], c_hi_kPa=ci[1],
                phi_calibration_deg=v["phi_calibration_deg"], phi_wrapped_deg=x.get("phi_wrapped_deg"),
                T_mid_N_per_m=x.get("T_N_per_m"), c_sim_over_eq14_at_phi_wrapped=x.get("ratio_sim_to_eq14"),
                governing_wrapped_soil=mech.get("wrapped_soil", 0), governing_interface_slip=mech.get("interface_slip", 0),
                governing_bag_break=mech.get("bag_break", 0),
                **{f"path_{k}": paths.get(k, 0) for k in ("through_bags", "bed_joints", "head_joints", "stepped")},
                interface_tau_over_sigma_n=x.get("interface_tau_over_sigma_n_mean"),
                interface_fabric_share=x.get("interface_fabric_share_mean"),
                phi_i_deg=phi["phi_i_deg"] if phi else None,
                predicted_wrapped_soil=pred.get("wrapped_soil", 0), predicted_interface_slip=pred.get("interface_slip", 0),
                named_right=int(round(agree * n_closed)) if agree is not None else 0, n_named=n_closed,
                sigma1_sim_over_slip_min=min(slip) if slip else None, sigma1_sim_over_slip_max=max(slip) if slip else None,
                n_slip_predicted=len(slip), slip_sigma1_within_20pct=sum(abs(q - 1.0) <= 0.2 for q in slip),
                persistence=x.get("persistence"), phi_nonpersistent_deg=x.get("phi_nonpersistent_deg_mean"),
                predicted_nonpersistent_slip=pred_np.get("interface_slip", 0),
                named_right_nonpersistent=int(round(agree_np * n_np)) if agree_np is not None else 0,
                n_named_nonpersistent=n_np,
                sigma1_sim_over_nonpersistent_min=min(ratio_np) if ratio_np else None,
                sigma1_sim_over_nonpersistent_max=max(ratio_np) if ratio_np else None,
                nonpersistent_sigma1_within_20pct=sum(abs(q - 1.0) <= 0.2 for q in ratio_np),
                n_nonpersistent_ratio=len(ratio_np)))
    return out


def overall(table):
    """The share of runs whose governing mechanism the closed form names (the issue's goal:
    80 %), and, where it predicts slip, the share whose σ1f it predicts within 20 %: dict."""
    named = sum(r["n_named"] for r in table)
    right = sum(r["named_right"] for r in table)
    slip = sum(r["n_slip_predicted"] for r in table)
    close = sum(r["slip_sigma1_within_20pct"] for r in table)
    named_np = sum(r["n_named_nonpersistent"] for r in table)
    right_np = sum(r["named_right_nonpersistent"] for r in table)
    n_ratio = sum(r["n_nonpersistent_ratio"] for r in table)
    close_np = sum(r["nonpersistent_sigma1_within_20pct"] for r in table)
    return dict(n_named=named, named_right=right, share_named_right=right / named if named else None,
                n_slip_predicted=slip, slip_sigma1_within_20pct=close,
                share_slip_within_20pct=close / slip if slip else None,
                n_named_nonpersistent=named_np, named_right_nonpersistent=right_np,
                share_named_right_nonpersistent=right_np / named_np if named_np else None,
                n_nonpersistent_ratio=n_ratio, nonpersistent_sigma1_within_20pct=close_np)


def markdown(per_setting, table, phis, figure=None):
    """The report: the settings, φ_i per setting, the table per (setting, δ), the overall share."""
    lines = ["# c(δ) with friction on the bag interfaces", "",
             "Generated by `python3 -m analysis.interface_study`. A setting is (soil-on-fabric μ, interface μ): "
             "`contacts.particle_bag.mu` and `contacts.bag_interface.mu`. c at the calibration φ (the frictional box, "
             "as the study of record) with its 95 % interval over seeds; the mechanism that governed each run "
             "(wrapped soil / interface slip / bag break); what the closed form (the lesser of Eq. 11 and the "
             "slip criterion at the run's T, φ_w and the setting's φ_i) names, and how often it names it right.", ""]
    if figure:
        lines += [f"![c(δ) per setting]({os.path.basename(figure)})", ""]
    lines += ["| setting | study | folder | runs | φ_i sliding (interface shear test) |", "|---|---|---|---|---|"]
    for st, by_d in per_setting:
        phi = phis.get(st.overrides)
        ph = f"{phi['phi_i_deg']:.1f}° (σn {', '.join(f'{s:g}' for s in phi['sigma_n_kPa'])} kPa)" if phi else \
            "not measured: `make interface-shear` with its values"
        lines.append(f"| {st.name} | {st.study or 'matrix'} | `{st.folder}` | {sum(v['n_runs'] for v in by_d.values())} | {ph} |")
    lines += ["", "| setting | δ (°) | runs (seeds) | c (kPa) [95 %] | φ_w (°) | T (kN/m) | c_sim/Eq. 14 at φ_w | "
              "governing soil / slip / break | path bags / bed / head / stepped | τ/σn | closed form soil / slip; right | "
              "σ1f / slip closed form |", "|" + "---|" * 12]
    for r in table:
        ci = f" [{_f(r['c_lo_kPa'])}, {_f(r['c_hi_kPa'])}]" if r["c_lo_kPa"] is not None else ""
        slip = "–" if r["sigma1_sim_over_slip_min"] is None else \
            f"{r['sigma1_sim_over_slip_min']:.2f}–{r['sigma1_sim_over_slip_max']:.2f}"
        right = f"{r['named_right']} of {r['n_named']}" if r["n_named"] else "no φ_i"
        T = r["T_mid_N_per_m"]
        lines.append(
            f"| {r['setting']} | {r['delta_deg']:g} | {r['n_runs']} ({r['n_seeds']}) | {_f(r['c_kPa'])}{ci} | "
            f"{_f(r['phi_wrapped_deg'])} | {_f(T / 1e3 if T is not None else None, '{:.2f}')} | "
            f"{_f(r['c_sim_over_eq14_at_phi_wrapped'], '{:.2f}')} | "
            f"{r['governing_wrapped_soil']} / {r['governing_interface_slip']} / {r['governing_bag_break']} | "
            f"{r['path_through_bags']} / {r['path_bed_joints']} / {r['path_head_joints']} / {r['path_stepped']} | "
            f"{_f(r['interface_tau_over_sigma_n'], '{:.2f}')} | "
            f"{r['predicted_wrapped_soil']} / {r['predicted_interface_slip']}; {right} | {slip} |")
    o = overall(table)
    share = "–" if o["share_named_right"] is None else f"{100 * o['share_named_right']:.0f} %"
    lines += ["", f"The closed form names the governing mechanism of **{o['named_right']} of {o['n_named']} runs "
              f"({share})** over the settings with a measured φ_i (goal: 80 %). A bag break counts as the wrapped "
              "soil's mechanism: Eq. (11) is the wrapped soil's failure at the bag's tension, and a break is that "
              "tension's limit.", ""]
    if o["n_slip_predicted"]:
        lines += [f"Where it predicts slip, the slip closed form gives σ1f within 20 % in "
                  f"{o['slip_sigma1_within_20pct']} of {o['n_slip_predicted']} runs (goal: every one).", ""]
    if o["n_named_nonpersistent"]:
        sh = f"{100 * o['share_named_right_nonpersistent']:.0f} %"
        lines += ["**The interfaces end in fill.** A plane through a bed joint runs on through the fill to the "
                  "walls; over its persistence k (the joint's flat length over the plane's length in the box) it "
                  "is interface, beyond it fill at the frictional box's φ (`bagmodel.theory.nonpersistent_plane`, "
                  "docs/model.md). With that plane in place of the through-going one the closed form names "
                  f"**{o['named_right_nonpersistent']} of {o['n_named_nonpersistent']} runs ({sh})**, and its slip "
                  f"strength is within 20 % of σ1f in {o['nonpersistent_sigma1_within_20pct']} of "
                  f"{o['n_nonpersistent_ratio']} runs where it can slip.", "",
                  "| setting | δ (°) | k | φ of the plane (°) | closed form soil / slip; right | σ1f / its slip strength |",
                  "|---|---|---|---|---|---|"]
        for r in table:
            if not r["n_named_nonpersistent"]:
                continue
            rr = "–" if r["sigma1_sim_over_nonpersistent_min"] is None else \
                f"{r['sigma1_sim_over_nonpersistent_min']:.2f}–{r['sigma1_sim_over_nonpersistent_max']:.2f}"
            lines.append(f"| {r['setting']} | {r['delta_deg']:g} | {_f(r['persistence'], '{:.2f}')} | "
                         f"{_f(r['phi_nonpersistent_deg'])} | "
                         f"{r['n_named_nonpersistent'] - r['predicted_nonpersistent_slip']} / "
                         f"{r['predicted_nonpersistent_slip']}; {r['named_right_nonpersistent']} of "
                         f"{r['n_named_nonpersistent']} | {rr} |")
        lines.append("")
    return "\n".join(lines)


def figure(per_setting, path):
    """c(δ) with its 95 % interval, one line per setting."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, (st, by_d) in enumerate(per_setting):
        ds = [d for d, v in sorted(by_d.items()) if v["c_kPa"] is not None]
        if not ds:
            continue
        c = [by_d[d]["c_kPa"] for d in ds]
        lo = [c_ - (by_d[d]["c_ci95_kPa"] or (c_, c_))[0] for d, c_ in zip(ds, c)]
        hi = [(by_d[d]["c_ci95_kPa"] or (c_, c_))[1] - c_ for d, c_ in zip(ds, c)]
        ax.errorbar([d + 0.8 * (k - 1.5) for d in ds], c, yerr=[lo, hi], marker="os^D"[k % 4], capsize=3,
                    label=f"soil–fabric μ {st.soil_fabric_mu:g}, interface μ {st.interface_mu:g}")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("δ (°)")
    ax.set_ylabel("c at the calibration φ (kPa)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.interface_study", description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="the results root holding <preset>/ and the settings' folders")
    ap.add_argument("--preset", default="fast")
    ap.add_argument("--out", default=None, help="output folder (default <results>/<preset>-mu)")
    ap.add_argument("--no-figure", action="store_true")
    a = ap.parse_args(argv)
    if not os.path.isdir(a.results):
        print(f"interface_study: error: results={a.results!r} is not a folder", file=sys.stderr)
        return 2
    sts = settings(a.preset)
    base = os.path.join(a.results, sts[0].folder)
    phis = phi_i_by_setting(base, a.preset)
    per = []
    for st in sts:
        folder = os.path.join(a.results, st.folder)
        if not os.path.isdir(folder):
            per.append((st, {}))
            continue
        per.append((st, summarise(st, setting_results(folder, base), (phis.get(st.overrides) or {}).get("phi_i_deg"))))
    table = rows(per, phis)
    out = a.out or os.path.join(a.results, f"{a.preset}-mu")
    os.makedirs(out, exist_ok=True)
    fig = None if a.no_figure else figure(per, os.path.join(out, "interface_study.png"))
    with open(os.path.join(out, "interface_study.md"), "w") as fh:
        fh.write(markdown(per, table, phis, fig))
    with open(os.path.join(out, "interface_study.csv"), "w", newline="") as fh:
        if table:
            w = csv.DictWriter(fh, fieldnames=list(table[0]))
            w.writeheader()
            w.writerows(table)
    with open(os.path.join(out, "interface_study.json"), "w") as fh:
        json.dump(dict(rows=table, overall=overall(table),
                       phi_i={(" ".join(f"{a}={b:g}" if isinstance(b, float) else f"{a}={b}" for a, b in k)
                               or "table1"): v for k, v in phis.items()}), fh, indent=1, default=str)
    o = overall(table)
    print(f"interface study ({a.preset}): {len(table)} setting × δ rows; closed form names "
          f"{o['named_right']} of {o['n_named']} runs right")
    print(f"report: {os.path.join(out, 'interface_study.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
