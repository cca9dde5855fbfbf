"""The analysis report of one preset: ``report.md`` and ``envelopes.json`` (docs/design.md, "envelopes.json").

Both go to ``results/<preset>/analysis/`` beside the figures.

``envelopes.json`` -- per inclination (``"deltas": {"0": {...}, "30": {...}}``):

* ``c_kPa``, ``c_stderr_kPa``, ``phi_deg``: the envelope with phi fixed at the
  calibration phi, fitted to the failure points of every seed (the paper's way;
  ``c_method`` says which phi was used); ``c_stderr_kPa`` is the fit's own error;
* ``c_ci95_kPa`` [low, high]: the 95 % interval over packings (``c_ci95_method``: the
  t-interval of per-seed c below 30 seeds, BCa bootstrap over seeds from there; both in
  ``c_ci95_t_kPa``, ``c_ci95_bootstrap_kPa``; analysis/uncertainty.py), ``n_seeds``,
  ``per_seed_c_kPa``, ``seeds_for_c_ci_pm10pct_of_c0``;
* ``phi_free``: the phi-free fit (``c_kPa``, ``c_stderr_kPa``, ``phi_deg``, ``phi_stderr_deg``);
* ``phi_paper``: phi fixed at the paper's 24 deg;
* ``T_N_per_m`` (mean T_mid at failure over sigma3 at this delta), ``T_v_N_per_m``
  (the same at delta = 0);
* ``lambda`` (stabilised, mean over sigma3), ``lambda_std``, ``lambda_per_sigma3``,
  ``lambda_per_seed``, ``lambda_ci95`` (over seeds), ``lambda_ci95_method``, ``lambda_n_seeds``,
  ``lambda_at_failure`` (T/T_v), ``cos2delta``;
* ``cT_eq14_kPa``, ``cT_eq19_kPa``, ``cT_eq4_kPa``, ``cT_eq16_lambda_sim_kPa``;
* the failure states used, the paper's values where it gives them.

Top level: preset, calibration fit, B and H, lambda-vs-cos 2delta fit, the
analysis settings, and the cases that are not complete.  JSON-safe: NaN -> null.
"""

from __future__ import annotations

import datetime
import math
import os

from bagmodel.cases import seed_sort_key
from bagmodel.records import atomic_write_text, write_json

from .compare import PAPER_C_KPA, PAPER_LAMBDA, PAPER_TV_N, closest_prediction
from .envelopes import PAPER_PHI_DEG, as_kPa
from . import design_chart
from .figures import DESIGN_CHART, FIGURES

__all__ = ["envelopes_dict", "write_envelopes_json", "report_markdown", "write_report", "delta_key"]


_CUT_TEXT = {
    "reference_failure": "cut at the failure strain of the δ = 0 run and at a bag break of the δ run",
    "bag_break": "cut at the failure strain of a run that failed by a bag break",
    "none": "not cut",
}


def delta_key(d):
    """JSON key of an inclination: '0', '30', '22.5'."""
    d = float(d)
    return str(int(d)) if d == int(d) else repr(d)


def _f(x, fmt="{:.1f}", none="–"):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return none
    return fmt.format(x) if math.isfinite(x) else none


def _pm(v, e, fmt="{:.1f}"):
    if not math.isfinite(v):
        return "–"
    return f"{fmt.format(v)} ± {fmt.format(e)}" if math.isfinite(e) else fmt.format(v)


def envelopes_dict(study):
    """The content of envelopes.json as a plain dict (NaN kept; write_json turns them into null)."""
    r = study.results
    deltas = {}
    for d in r.deltas:
        env = study.envelopes[d]
        cmp_ = study.comparison[d]
        lam = study.lambda_summary.get(d)
        prim = as_kPa(env.primary)
        u = (study.uncertainty or {}).get(d) or {}
        lu = (study.lambda_uncertainty or {}).get(d) or {}
        deltas[delta_key(d)] = {
            "delta_deg": d,
            "c_kPa": prim["c_kPa"], "c_stderr_kPa": prim["c_stderr_kPa"], "phi_deg": prim["phi_deg"],
            "c_method": env.primary_method,
            "c_ci95_kPa": u.get("c_ci95_kPa"), "c_ci95_method": u.get("c_ci95_method"),
            "c_ci95_t_kPa": u.get("c_ci95_t_kPa"), "c_ci95_bootstrap_kPa": u.get("c_ci95_bootstrap_kPa"),
            "n_seeds": u.get("n_seeds", 0),
            "per_seed_c_kPa": dict(zip(map(str, u.get("seeds") or []), u.get("per_seed_c_kPa") or [])),
            "c_per_seed_basis": u.get("per_seed_basis"),
            "seeds_for_c_ci_pm10pct_of_c0": (study.seeds_for_10pct or {}).get(d),
            "n_cases": env.states.n,
            "cases": list(env.states.names),
            "sigma3f_kPa": [x / 1e3 for x in env.states.sigma3_Pa],
            "sigma1f_kPa": [x / 1e3 for x in env.states.sigma1_Pa],
            "failure": list(env.states.failure),
            "phi_free": as_kPa(env.free),
            "phi_paper": as_kPa(study.envelopes_paper_phi[d].fixed),
            "fit_notes": list(env.notes),
            "T_N_per_m": cmp_.T_N_per_m, "T_std_N_per_m": cmp_.T_std_N_per_m,
            "T_v_N_per_m": cmp_.T_v_N_per_m,
            "lambda": lam.mean if lam else math.nan,
            "lambda_std": lam.std if lam else math.nan,
            "lambda_min": lam.min if lam else math.nan,
            "lambda_max": lam.max if lam else math.nan,
            "lambda_stabilised": lam.all_stabilised if lam else False,
            "lambda_per_sigma3": {delta_key(s): v for s, v in (lam.per_sigma3 if lam else {}).items()},
            "lambda_per_seed": {str(k): v for k, v in ((lam.per_seed or {}) if lam else {}).items()},
            "lambda_ci95": lu.get("lambda_ci95"), "lambda_ci95_method": lu.get("method"),
            "lambda_n_seeds": lu.get("n_seeds", 0),
            "lambda_at_failure": cmp_.lambda_at_failure,
            "cos2delta": cmp_.cos2delta,
            "cT_eq14_kPa": cmp_.cT_eq14_kPa, "cT_eq19_kPa": cmp_.cT_eq19_kPa,
            "cT_eq4_kPa": cmp_.cT_eq4_kPa, "cT_eq16_lambda_sim_kPa": cmp_.cT_eq16_lambda_sim_kPa,
            "paper_c_kPa": PAPER_C_KPA.get(d), "paper_lambda": PAPER_LAMBDA.get(d),
            "cT_eq14_measured_phi_kPa": ((study.theory_inputs or {}).get(d) or {}).get("cT_eq14_measured_phi_kPa"),
            "phi_wrapped_deg": ((study.theory_inputs or {}).get(d) or {}).get("phi_wrapped_deg"),
        }
    any_c = next(iter(study.comparison.values()), None)
    cf = study.cos_fit
    return {
        "preset": r.preset,
        "results": os.path.abspath(r.root),
        "generated_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "phi_fixed_deg": study.phi_fixed_deg,
        "phi_source": study.phi_source,
        "calibration": {**as_kPa(study.calibration.free), "cases": list(study.calibration.states.names),
                        **_phi_three_ways(study),
                        "notes": list(study.calibration.notes),
                        "phi_ci95_deg": (study.phi_uncertainty or {}).get("ci95"),
                        "phi_ci95_method": "t" if (study.phi_uncertainty or {}).get("ci95") else None,
                        "phi_n_seeds": (study.phi_uncertainty or {}).get("n_seeds", 0),
                        "per_seed_phi_deg": (study.phi_uncertainty or {}).get("per_seed_phi_deg")},
        "B_m": any_c.B_m if any_c else math.nan, "H_m": any_c.H_m if any_c else math.nan,
        "T_v_N_per_m": any_c.T_v_N_per_m if any_c else math.nan,
        "lambda_fit_cos2delta": {"a": cf.a, "a_stderr": cf.a_stderr, "rms_lambda_minus_cos2delta":
                                 cf.rms_cos2delta, "rms_lambda_minus_a_cos2delta": cf.rms_scaled,
                                 "n_delta": cf.n},
        "settings": dict(study.settings),
        "theory_inputs": {delta_key(d): v for d, v in (study.theory_inputs or {}).items()},
        "paper": {"c_kPa": {delta_key(k): v for k, v in PAPER_C_KPA.items()},
                  "lambda": {delta_key(k): v for k, v in PAPER_LAMBDA.items()},
                  "phi_deg": PAPER_PHI_DEG, "T_v_N": PAPER_TV_N},
        "not_complete": [{"case": n, "status": st, "message": m, "log": lg}
                         for n, st, m, lg in r.problems()],
        "deltas": deltas,
    }


def _phi_three_ways(study):
    p = study.calibration_phis or {}
    return {"phi_deg_periodic": p.get("periodic"), "phi_deg_periodic_critical": p.get("periodic_critical"),
            "phi_deg_smooth_box": p.get("smooth_box"), "phi_deg_frictional_box": p.get("frictional_box"),
            "phi_used": p.get("phi_used", "frictional_box"), "phi_used_why": p.get("phi_used_why"),
            "phi_n_runs": p.get("n_runs")}


def write_envelopes_json(study, path):
    data = envelopes_dict(study)
    write_json(path, data)
    return path


def _cost(results):
    """(wall_s, steps, dt values, n_bodies values) over every case with a summary (blow-ups cost too)."""
    cs = [c for c in results.cases.values() if c.summary is not None]
    wall = sum(float(c.get("wall_s", 0.0)) for c in cs if math.isfinite(float(c.get("wall_s", 0.0))))
    steps = sum(int(c.get("steps", 0) or 0) for c in cs)
    dts = sorted({float(c.get("dt_s")) for c in cs if math.isfinite(float(c.get("dt_s")))})
    nb = sorted({int(c.get("n_bodies", 0) or 0) for c in cs})
    return wall, steps, dts, nb


def _statements(study):
    out = []
    for d in study.results.deltas:
        env = study.envelopes[d]
        if env.primary is None:
            out.append(f"- δ = {d:g}°: no envelope ({'; '.join(env.notes) or 'no complete case'}).")
            continue
        c_sim = env.primary.c_Pa / 1e3
        rows = closest_prediction(c_sim, study.comparison[d])
        if not rows:
            out.append(f"- δ = {d:g}°: c_sim = {c_sim:.1f} kPa; no closed-form prediction (no T).")
            continue
        best = rows[0]
        se = env.primary.c_stderr_Pa / 1e3
        c_txt = f"c_sim = {_pm(c_sim, se)} kPa"
        pct = ""
        if abs(c_sim) > 1e-9 and not (math.isfinite(se) and abs(c_sim) < 2 * se):
            pct = f" ({100 * best[2] / abs(c_sim):+.0f} % of c_sim)"
        if max(v for _, v, _ in rows) - min(v for _, v, _ in rows) < 1e-6:
            line = (f"- δ = {d:g}°: {c_txt}; " + ", ".join(k for k, _, _ in rows)
                    + f" coincide here at {best[1]:.1f} kPa, off by {best[2]:+.1f} kPa{pct}")
        else:
            others = "; ".join(f"{k} {v:.1f} kPa ({dv:+.1f})" for k, v, dv in rows[1:])
            line = (f"- δ = {d:g}°: {c_txt}; closest is {best[0]} with {best[1]:.1f} kPa, "
                    f"off by {best[2]:+.1f} kPa{pct}; then {others}")
        line += "."
        if math.isfinite(se) and se > 0:
            line += f" The closest prediction lies {abs(best[2]) / se:.1f} standard errors of c_sim away."
        if d in PAPER_C_KPA:
            line += f" Paper: {PAPER_C_KPA[d]:g} kPa."
        out.append(line)
    cf = study.cos_fit
    if cf.n:
        out.append(f"- λ(δ) against Eq. (18) over {cf.n} inclination(s) > 0: RMS(λ − cos 2δ) = "
                   f"{cf.rms_cos2delta:.3f}; least squares λ = a cos 2δ gives a = {_pm(cf.a, cf.a_stderr, '{:.2f}')}"
                   f" (RMS {_f(cf.rms_scaled, '{:.3f}')}); a = 1 would be the paper's Eq. (18)."
                   " At 45° cos 2δ = 0, so a is set by the other inclinations only.")
        for d, pl in PAPER_LAMBDA.items():
            s = study.lambda_summary.get(d)
            if s and math.isfinite(s.mean):
                out.append(f"- λ at δ = {d:g}°: simulated {_pm(s.mean, s.std, '{:.2f}')} "
                           f"(over {s.n} σ3), paper {pl:.2f}, cos 2δ = {math.cos(math.radians(2 * d)):.2f}.")
    else:
        out.append("- No reduction factor λ: it needs complete δ > 0 and δ = 0 cases at the same σ3.")
    cal = study.calibration.free
    if cal is not None:
        out.append(f"- Calibration (fill without bags): φ = {_pm(cal.phi_deg, cal.phi_stderr_deg)}° "
                   f"(paper ≈ 24°), c = {_pm(cal.c_Pa / 1e3, cal.c_stderr_Pa / 1e3)} kPa (≈ 0 expected).")
    else:
        out.append(f"- No calibration fit ({'; '.join(study.calibration.notes) or 'no complete calib case'}):"
                   f" φ fixed at the paper's {PAPER_PHI_DEG:g}° for the envelopes and Eqs. (14), (19), (4).")
    any_c = next(iter(study.comparison.values()), None)
    if any_c is not None and math.isfinite(any_c.T_v_N_per_m):
        out.append(f"- T_v (mean T_mid at failure at δ = 0) = {any_c.T_v_N_per_m:.0f} N per metre of "
                   f"thickness; the paper quotes T_v = {PAPER_TV_N:g} N, which with B = 0.4 m and φ = 24° "
                   "gives c ≈ 1.5 kPa by Eq. (17), not its 88 kPa (T ≈ 6.4 kN/m would; "
                   "docs/design.md, \"The paper's inconsistency\").")
    return out


PAPER_BREAK_SIGMA3_KPA = (200.0, 300.0)   # δ = 0°: bags broke at these σ3, held at 100 kPa (§4.4)


def paper_envelope_sigma1_kPa(sigma3_kPa, c_kPa, phi_deg=PAPER_PHI_DEG):
    """σ1f (kPa) on the paper's envelope: σ1f = K_p σ3 + 2 c √K_p (text under Eq. 2)."""
    s = math.sin(math.radians(phi_deg))
    kp = (1 + s) / (1 - s)
    return kp * sigma3_kPa + 2 * c_kPa * math.sqrt(kp)


def _broke(case):
    """Did a bag break in this run before or at its failure point (bag_break, or links lost)?"""
    if case.get("failure") == "bag_break":
        return True
    n = case.get("broken_links_at_failure", case.get("broken_links_final", 0))
    try:
        return int(n) > 0
    except (TypeError, ValueError):
        return False


def paper_check(study):
    """Lines of the 'Paper check' section: our c, σ1f, φ, λ and breakage beside the paper's."""
    r = study.results
    L = ["## Paper check", "",
         "c_sim: envelope with φ fixed at the calibration φ (± its standard error over the σ3 of one "
         "δ, one seed); Eq. (14) with the tension T the same runs measure at failure; the paper's c "
         f"with φ = {PAPER_PHI_DEG:g}°.", "",
         "| δ (°) | c_sim (kPa) | c Eq. 14 at measured T (kPa) | c_sim / Eq. 14 | paper c (kPa) | T (N/m) |",
         "|---|---|---|---|---|---|"]
    for d in r.deltas:
        env, cmp_ = study.envelopes[d], study.comparison[d]
        p = as_kPa(env.primary)
        ratio = p["c_kPa"] / cmp_.cT_eq14_kPa if (math.isfinite(p["c_kPa"]) and
                                                   math.isfinite(cmp_.cT_eq14_kPa) and cmp_.cT_eq14_kPa) \
            else math.nan
        L.append(f"| {d:g} | {_pm(p['c_kPa'], p['c_stderr_kPa'])} | {_f(cmp_.cT_eq14_kPa)} | "
                 f"{_f(ratio, '{:.2f}')} | {_f(PAPER_C_KPA.get(d), '{:g}')} | {_f(cmp_.T_N_per_m, '{:.0f}')} |")
    L += ["", f"σ1f against the paper's envelope σ1f = K_p σ3 + 2c√K_p (its c, φ = {PAPER_PHI_DEG:g}°): "
          "strengths compared directly, whatever φ the fill has.", "",
          "| δ (°) | σ3 (kPa) | σ1f sim (kPa) | σ1f paper envelope (kPa) | sim / paper | failure |",
          "|---|---|---|---|---|---|"]
    for d in r.deltas:
        cpap = PAPER_C_KPA.get(d)
        for c in r.bagged(d):
            s1 = float(c.get("strength_kPa", math.nan)) + float(c.sigma3_kPa)
            pe = paper_envelope_sigma1_kPa(c.sigma3_kPa, cpap) if cpap is not None else math.nan
            L.append(f"| {d:g} | {c.sigma3_kPa:g} | {_f(s1)} | {_f(pe)} | "
                     f"{_f(s1 / pe if math.isfinite(pe) else math.nan, '{:.2f}')} | {c.get('failure', '–')} |")
    cal = study.calibration.free
    L += ["", f"- φ of the fill (calibration, φ free): "
          f"{_pm(cal.phi_deg, cal.phi_stderr_deg) if cal is not None else '–'}° against the paper's "
          f"{PAPER_PHI_DEG:g}°."]
    for d, pl in PAPER_LAMBDA.items():
        s_ = study.lambda_summary.get(d)
        L.append(f"- λ({d:g}°) = {_pm(s_.mean, s_.std, '{:.2f}') if s_ and math.isfinite(s_.mean) else '–'} "
                 f"(mean ± std over σ3) against the paper's {pl:g}.")
    broke = [c.sigma3_kPa for c in r.bagged(0.0) if _broke(c)]
    held = [c.sigma3_kPa for c in r.bagged(0.0) if not _broke(c)]
    if broke or held:
        same = sorted(broke) == sorted(s for s in PAPER_BREAK_SIGMA3_KPA if s in set(broke) | set(held))
        L.append(f"- δ = 0°: bags broke at σ3 = {', '.join(f'{x:g}' for x in sorted(broke)) or 'none'} kPa "
                 f"and held at {', '.join(f'{x:g}' for x in sorted(held)) or 'none'} kPa; the paper's broke at "
                 f"200 and 300 kPa and held at 100 kPa ({'the same pattern' if same else 'a different pattern'}).")
    prep = [c for c in r.complete() if c.summary and c.summary.get("prepared")]
    if prep:
        def rng(key, sub=None):
            vals = []
            for c in prep:
                v = c.summary.get(key) if sub is None else c.summary.get("prepared", {}).get(sub)
                if isinstance(v, list):
                    vals += [float(x) for x in v if x is not None]
                elif v is not None:
                    vals.append(float(v))
            return (min(vals), max(vals)) if vals else None
        fmt = lambda t, f="{:.3f}": "–" if t is None else f"{f.format(t[0])}–{f.format(t[1])}"  # noqa: E731
        L += ["", "The state simulated (range over the complete cases):", "",
              f"- bags' share of the specimen area: {fmt(rng('bag_area_fraction_of_specimen'), '{:.2f}')}",
              f"- area fraction after preparation: bags {fmt(rng('bag_area_fraction_after_preparation'))}, "
              f"fill {fmt(rng('fill_area_fraction_after_consolidation'))}",
              f"- mean link tension at the start of shear: {fmt(rng('T_start_of_shear_N_per_m'), '{:.0f}')} N/m; "
              f"slack links at the start of shear {fmt(rng('slack_link_fraction_start_of_shear'), '{:.2f}')}, "
              f"at ε1 = 2 % {fmt(rng('slack_link_fraction_at_eps1_2pct'), '{:.2f}')}",
              f"- bag axial stiffness J = {fmt(rng('bag_axial_stiffness_N_per_m'), '{:.3g}')} N/m, strength "
              f"{fmt(rng('bag_tensile_strength_N_per_m'), '{:.0f}')} N/m",
              f"- inertial number at failure: {fmt(rng('inertial_number'), '{:.2g}')}"]
    return L + [""]


def _ci(ci, fmt="{:.1f}"):
    return f"[{fmt.format(ci[0])}, {fmt.format(ci[1])}]" if ci else "–"


def theory_inputs_section(study):
    """Markdown lines: the fill's φ three ways, and per δ the theory's inputs as the runs
    measured them (analysis.theory_inputs), with Eq. (14) at the runs' own T and φ."""
    p = study.calibration_phis or {}
    L = ["## The theory's inputs, measured in the runs", "",
         "**The fill's φ three ways** (`analysis/calibration_phi.py`): the paper's box with frictional walls "
         "(Table 1's μ = 0.29), the same box with smooth walls (study `calibration-smooth`, folder "
         "`<results>-smooth`), and a wall-free periodic cell (`periodic_s<σ3>_seed<N>`).", "",
         "| source | φ (°) | runs |", "|---|---|---|",
         f"| frictional box (the paper's) | {_f(p.get('frictional_box'), '{:.2f}')} | {len(study.calibration.states.names)} |",
         f"| smooth box | {_f(p.get('smooth_box'), '{:.2f}')} | {(p.get('n_runs') or {}).get('smooth_box', 0)} |",
         f"| periodic cell, peak (critical state; φ-free envelope) | {_f(p.get('periodic'), '{:.2f}')} "
         f"({_f(p.get('periodic_critical'), '{:.2f}')}; {_f(p.get('periodic_envelope'), '{:.2f}')}) "
         f"| {(p.get('n_runs') or {}).get('periodic', 0)} |", "",
         f"The envelopes and the Eq. (14), (19), (4) columns above use the {p.get('phi_used', 'frictional_box').replace('_', ' ')} φ: "
         f"{p.get('phi_used_why', '')}.", ""]
    ti = study.theory_inputs or {}
    if not ti:
        return L + ["No run of this folder records the wrapped soil's stress (runs made before it was recorded): "
                    "nothing to check against Eqs. (9) and (14) here.", ""]
    L += ["**Per inclination** (`analysis/theory_inputs.py`), at each run's failure record: φ_w is the φ the "
          "middle bag's wrapped soil mobilises (its Love–Weber stress over its bag-particle polygon), T that "
          "bag's tension. c_sim(φ_w) is the envelope fitted with φ fixed at φ_w, so it and Eq. (14) take the "
          "same φ. The Eq. (9) residual is |σ_meas − σ_Eq9| / |σ_Eq9| for the middle bag at its current axis "
          "and tension; the angle is between the measured and predicted major principal directions.", "",
          "| δ (°) | runs | φ_w (°) per bag | T (N/m) | c_sim(φ_w) (kPa) | Eq. 14 (T, φ_w) | ratio [95 % over seeds] "
          "| Eq. 14 at periodic / smooth / frictional φ | Eq. 9 residual median (max) | angle median (max) (°) "
          "| governing: soil / slip / break | failure path: through bags / bed joints / head joints / stepped "
          "| interface τ/σn, fabric share |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in sorted(ti):
        x = ti[d]
        ci = x.get("ratio_ci95")
        ratio = _f(x["ratio_sim_to_eq14"], "{:.2f}") + (f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else "")
        cal = x.get("cT_eq14_at_calibration_phi_kPa") or {}
        m = x["mechanisms"]
        inter = (f"{_f(x['interface_tau_over_sigma_n_mean'], '{:.2f}')}, "
                 f"{_f(x['interface_fabric_share_mean'], '{:.2f}')}") if x.get("interface_tau_over_sigma_n_mean") is not None else "–"
        L.append(f"| {d:g} | {x['n_cases']} | {_f(x['phi_wrapped_deg'], '{:.1f}')} ("
                 + " / ".join(_f(v, '{:.1f}') for v in x["phi_wrapped_bags_deg"]) + ") "
                 f"| {_f(x['T_N_per_m'], '{:.0f}')} | {_f(x['c_sim_at_phi_wrapped_kPa'])} | {_f(x['cT_eq14_measured_phi_kPa'])} "
                 f"| {ratio} | " + " / ".join(_f(cal.get(k)) for k in ("periodic", "smooth_box", "frictional_box"))
                 + f" | {_f(x['eq9_residual_median'], '{:.2f}')} ({_f(x['eq9_residual_max'], '{:.2f}')}) "
                 f"| {_f(x['eq9_angle_median_deg'], '{:.0f}')} ({_f(x['eq9_angle_max_deg'], '{:.0f}')}) "
                 f"| {m['wrapped_soil']} / {m['interface_slip']} / {m['bag_break']} | "
                 + " / ".join(str((x.get("failure_paths") or {}).get(k, "–"))
                              for k in ("through_bags", "bed_joints", "head_joints", "stepped"))
                 + f" | {inter} |")
    rows = [(d, ti[d]) for d in sorted(ti) if ti[d].get("c_sim_at_calibration_phi_kPa")]
    if rows:
        L += ["", "**c_sim / Eq. (14) at each φ** (both at the same φ and the runs' own T): how much of the "
              "shortfall each φ source explains.", "",
              "| δ (°) | frictional box | smooth box | periodic cell | wrapped soil φ_w |", "|---|---|---|---|---|"]
        for d, x in rows:
            cs, ce = x["c_sim_at_calibration_phi_kPa"], x["cT_eq14_at_calibration_phi_kPa"]
            cells = [_f(cs[k] / ce[k], "{:.2f}") if k in cs and k in ce and ce[k] else "–"
                     for k in ("frictional_box", "smooth_box", "periodic")]
            L.append(f"| {d:g} | " + " | ".join(cells) + f" | {_f(x['ratio_sim_to_eq14'], '{:.2f}')} |")
    dec = [(d, ti[d]["decomposition"]) for d in sorted(ti) if (ti[d].get("decomposition") or {}).get("walls")]
    if dec:
        L += ["", "**The shortfall in measured factors** (`analysis.theory_inputs.decomposition`): c_sim / Eq. (14) "
              "at the paper's (frictional box) φ = walls × wrapped layer × c_sim / Eq. (14) at the wrapped soil's φ_w; "
              "walls = ratio(frictional) / ratio(periodic), wrapped layer = ratio(periodic) / ratio(φ_w). "
              "Tension uniformity: mean / largest link tension at failure.", "",
              "| δ (°) | ratio at frictional φ | walls | wrapped layer | ratio at φ_w | tension uniformity |",
              "|---|---|---|---|---|---|"]
        for d, x in dec:
            L.append(f"| {d:g} | {_f(x['ratio_frictional'], '{:.2f}')} | {_f(x['walls'], '{:.2f}')} "
                     f"| {_f(x['wrapped_layer'], '{:.2f}')} | {_f(x['ratio_wrapped'], '{:.2f}')} "
                     f"| {_f(x['tension_uniformity'], '{:.2f}')} |")
    axes = [(d, ti[d]["eq9_on_bag_axes_median"]) for d in sorted(ti) if ti[d].get("eq9_on_bag_axes_median")]
    if axes:
        L += ["", "**Eq. (9) on the bag's own axes**: the middle bag's wrapped soil over Eq. (9), per component "
              "on its long axis ξ and short axis η, median over the δ's runs at failure (– where Eq. (9)'s "
              "component is under 5 % of its largest, as σ_ξη at δ = 0°). Where the fabric's stress is Eq. (7)'s (the live "
              "probe, `yade_scripts/bag_stress.py --live`, measures it), a ratio off 1 is the bag carrying "
              "another stress than the specimen's mean (`docs/model.md`, \"Why Eq. (9) departs\").", "",
              "| δ (°) | σ_ξξ / Eq. 9 | σ_ηη / Eq. 9 | σ_ξη / Eq. 9 |", "|---|---|---|---|"]
        for d, v in axes:
            L.append(f"| {d:g} | " + " | ".join(_f(x, "{:.2f}") for x in v) + " |")
    L += ["", "Governing mechanism (`bagmodel.interfaces.governing_mechanism`): bag break where the failure rule "
          "found one; interface slip where an interface slipped more than 0.5 m per metre of axial shortening "
          "over the 1 % of ε1 before failure; else the wrapped soil. Failure path "
          "(`bagmodel.interfaces.failure_path`): through the bags where no joint slipped so; along the bed "
          "joints where only bed joints did; stepped where head joints (between bags side by side in a "
          "running-bond course) and bed joints both did. Fabric share: the part of an interface's "
          "normal force carried by bag particle on bag particle (the rest goes through discs on the other "
          "bag's fabric).", ""]
    named = [(d, ti[d]) for d in sorted(ti) if ti[d].get("mechanism_agreement") is not None]
    if named:
        phi_i = named[0][1]["phi_i_deg"]
        L += [f"**The closed form's mechanism** at each run's own T and φ_w, with the interfaces' φ_i = {phi_i:.1f}° "
              "(the sliding φ_i of the interface shear tests in `<results>/interface`, `analysis/interface_phi.py`): "
              "the lesser of Eq. (11) and the slip closed form (`bagmodel.theory.stack_failure_sigma1`). A bag "
              "break counts as the wrapped soil's failure (Eq. 11 at the bag's limit tension).", "",
              "| δ (°) | runs | predicted soil / slip | named right | σ1f sim / slip closed form (where slip) |",
              "|---|---|---|---|---|"]
        for d, x in named:
            mp = x["mechanisms_predicted"]
            r = x["sigma1_sim_over_slip_closed_form"] or []
            L.append(f"| {d:g} | {x['n_cases']} | {mp['wrapped_soil']} / {mp['interface_slip']} "
                     f"| {x['mechanism_agreement']:.0%} | " + (", ".join(f"{v:.2f}" for v in r) or "–") + " |")
        L.append("")
        nonp = [(d, x) for d, x in named if x.get("mechanism_agreement_nonpersistent") is not None]
        if nonp:
            L += [f"**The interfaces end in fill.** A plane through a bed joint runs on through the fill to the walls: "
                  "interface over its persistence k (the joint's flat length B − 2r over the plane's length in the "
                  f"box), fill at the frictional box's φ = {nonp[0][1]['phi_fill_deg']:.1f}° beyond it "
                  "(`bagmodel.theory.nonpersistent_plane`, docs/model.md, \"Where the closed form holds\"). The "
                  "lesser of Eq. (11) and that plane's slip:", "",
                  "| δ (°) | k | φ of the plane (°) | predicted soil / slip | named right | σ1f sim / the plane's slip |",
                  "|---|---|---|---|---|---|"]
            for d, x in nonp:
                mp = x["mechanisms_predicted_nonpersistent"]
                r = x["sigma1_sim_over_nonpersistent_slip"] or []
                L.append(f"| {d:g} | {x['persistence']:.2f} | {x['phi_nonpersistent_deg_mean']:.1f} "
                         f"| {mp['wrapped_soil']} / {mp['interface_slip']} | {x['mechanism_agreement_nonpersistent']:.0%} "
                         "| " + (f"{min(r):.2f}–{max(r):.2f}" if r else "–") + " |")
            L.append("")
    return L


def uncertainty_section(study):
    """Markdown: c, phi and lambda with 95 % intervals over packing seeds, beside the fit-only
    error, and the seeds a +-10 % interval on c would need, from the measured spread."""
    r = study.results
    unc = study.uncertainty or {}
    seeds = [x for x in getattr(r, "seeds", (None,)) if x is not None]
    L = ["## Uncertainty over packings", "",
         f"Seeds: {', '.join(map(str, seeds)) if seeds else 'one packing (folders without a seed)'}. "
         "c is fitted to every seed's failure points (φ from the calibration runs of the same seeds); its 95 % interval "
         "comes from the per-seed c, each at its own seed's calibration φ: the Student-t interval "
         "below 30 seeds, the BCa bootstrap over seeds from there (a bootstrap over 3 seeds covers "
         "the true c in only about 75 % of synthetic studies, the t-interval in 95 %: "
         "`analysis/uncertainty.py`). '± fit' is the envelope fit's own standard error, which "
         "ignores the scatter between packings. Seeds for ±10 %: the smallest n with "
         "t_{n−1} s/√n ≤ 0.1 c(0°), from this δ's spread s of per-seed c.", "",
         "| δ (°) | seeds | c (kPa) | ± fit | 95 % interval (kPa) | method | per-seed c (kPa) "
         "| seeds for ±10 % of c(0°) | λ | λ 95 % interval | paper c | paper λ |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in r.deltas:
        env = study.envelopes[d]
        p = as_kPa(env.primary)
        u = unc.get(d) or {}
        lam = study.lambda_summary.get(d)
        lu = (study.lambda_uncertainty or {}).get(d) or {}
        per = ", ".join(f"{s}: {_f(v)}" for s, v in zip(u.get("seeds") or [], u.get("per_seed_c_kPa") or []))
        need = (study.seeds_for_10pct or {}).get(d)
        # the pooled c at the calibration phi of the seeds this delta has (uncertainty.c_interval
        # pairs them), so it agrees with its interval in a study some seeds have not finished
        c_pooled = u.get("c_kPa") if u.get("c_kPa") is not None else p["c_kPa"]
        L.append(f"| {d:g} | {u.get('n_seeds', 0)} | {_f(c_pooled)} | {_f(p['c_stderr_kPa'])} "
                 f"| {_ci(u.get('c_ci95_kPa'))} | {u.get('c_ci95_method') or '–'} | {per or '–'} "
                 f"| {need if need is not None else '–'} "
                 f"| {'1 (def.)' if d == 0 else _f(lam.mean if lam else math.nan, '{:.2f}')} "
                 f"| {_ci(lu.get('lambda_ci95'), '{:.2f}')} "
                 f"| {_f(PAPER_C_KPA.get(d), '{:g}')} | {_f(PAPER_LAMBDA.get(d), '{:g}')} |")
    pu = study.phi_uncertainty or {}
    L += ["", f"Calibration φ: {_f(study.phi_calibration_deg, '{:.2f}')}° over all seeds; "
          f"95 % interval {_ci(pu.get('ci95'), '{:.2f}')}° (t over {pu.get('n_seeds', 0)} seeds' own fits"
          f"{': ' + ', '.join(f'{k}: ' + _f(v, '{:.2f}') for k, v in pu.get('per_seed_phi_deg').items()) if pu.get('per_seed_phi_deg') else ''}); "
          f"paper: {PAPER_PHI_DEG:g}°.", ""]
    scales = sorted({c.get("parameters", {}).get("numerics", {}).get("damping_scale")
                     for c in r.complete()} - {None})
    L += ["These intervals hold the preset's numerics and model choices fixed: they cover the "
          "scatter between packings only. What the numerics change is measured in "
          "`docs/accuracy-speed.md`. The dashpots here are Table 1's × "
          f"{', '.join(f'{x:g}' for x in scales) or '–'}, a choice of model that no step size "
          "converges; what other scales do to the strength is in `docs/model.md` (\"The dashpots\").",
          ""]
    return L


# per figure of analysis.figures.FIGURES: the paper's figure it answers, and what to look for
FIGURE_NOTES = {
    "fig08_stress_strain.png": (
        "the paper's Fig. 8",
        "Look for where each curve peaks or drops: a sharp fall is a bag breaking (marked as the failure "
        "point), a plateau a peak failure, and the peak should rise with σ3 and fall with δ"),
    "fig09_mohr_envelopes.png": (
        "the paper's Fig. 9",
        "Look at how far each δ's envelope sits above the unbagged fill's: that offset at σ = 0 is c, "
        "and the circles should touch their envelope"),
    "fig10_contact_network.png": (
        "the paper's Fig. 10",
        "Look for thicker force chains inside the bags than in the fill around them at δ = 0°, and for "
        "that contrast fading as δ grows"),
    "fig11_mid_bag_profile.png": (
        "the paper's Fig. 11",
        "Look for a nearly uniform tension around the middle bag, larger at small δ; local dips are slack "
        "links, zeros after a break an open bag"),
    "fig12_T_mid.png": (
        "the paper's Fig. 12",
        "Look for the middle bag's tension rising about linearly with ε1, and lower at larger δ"),
    "fig12b_T_each_bag.png": (
        "no figure of the paper; our check of its Fig. 12",
        "Look for the three bags carrying similar tension: a bag far from the others means the stack "
        "does not deform as one"),
    "fig13_lambda_vs_strain.png": (
        "the paper's Fig. 13",
        "Look for λ falling early in the shear and then levelling off, at about the same value for every σ3"),
    "fig14_lambda_vs_delta.png": (
        "the paper's Fig. 14",
        "Look at how close the stabilised λ lies to cos 2δ (Eq. 18) and to the paper's 0.47 and 0.13"),
    "fig15_cohesion_vs_delta.png": (
        "the paper's Fig. 15",
        "Look at the simulated c against the closed forms: Eq. (14) at the runs' own tension with each φ "
        "(the frictional box's, the smooth box's, the periodic cell's and the wrapped soil's), Eq. (19) with T_v, "
        "Eq. (4), and the paper's simulated 88, 25 and 5 kPa; the green pair (c_sim and Eq. 14, both at φ_w) "
        "is the theory's own test"),
    "fig16_eq9_check.png": (
        "no figure of the paper; the check of its Eq. (9)",
        "Look at how far the middle bag's measured wrapped-soil stress stays from Eq. (9) as the test goes on, "
        "per δ: a small residual and angle mean the applied stress plus 2T/H, 2T/B along the bag's current "
        "axes is the soil's stress"),
}


def _coarsening(r):
    """(size_scale, discs per bag, bag particles, n seeds) of a study's runs, from the first
    complete run's parameters (None where unknown)."""
    for c in r.complete():
        params = c.get("parameters", None)
        if isinstance(params, dict):
            g, n = params.get("geometry", {}), params.get("numerics", {})
            return (n.get("size_scale"), g.get("discs_per_bag"), g.get("bag_particles"),
                    len([x for x in getattr(r, "seeds", ()) if x is not None]) or 1)
    return None, None, None, None


def study_of_record_section(study):
    """Markdown: this study's c, φ and λ beside the study of record's (analysis/reference), with
    one sentence on what this preset gives up against it."""
    from .reference import read_reference
    try:
        ref, _prov = read_reference()
    except (OSError, ValueError) as exc:
        return ["## Beside the study of record", "", f"The reference data could not be read ({exc}).", ""]
    r = study.results
    k, discs, bps, seeds = _coarsening(r)
    L = ["## Beside the study of record", "",
         "The study of record is `make paper PRESET=fast SEEDS=3`: 54 runs, 4.6 h on 2 cores "
         "(`docs/results.md`; its numbers are `analysis/reference/study_of_record_fast.csv`)."]
    if r.preset != "fast" or (seeds or 1) < 3:
        what = (f"`{r.preset}` makes the discs and bag particles {k:g} times the paper's size ({discs} discs and "
                f"{bps} bag particles a bag, against 409 and 320 in `fast`)" if k and discs and bps else
                f"`{r.preset}` is not the study of record's preset")
        L.append(f"{what} and ran {seeds or 1} packing{'s' if (seeds or 1) > 1 else ''}: it checks that the chain "
                 "runs end to end and reads its own numbers the same way, but its c carries the coarse packing's "
                 "bias and no interval over packings, so it is no measurement of the soilbag's strength; the "
                 "study of record's column is.")
    L += ["", "| quantity | this study | its 95 % interval | study of record | its 95 % interval | paper |",
          "|---|---|---|---|---|---|"]
    unc = study.uncertainty or {}
    for row in ref:
        d, q = row["delta_deg"], row["quantity"]
        mine, ci = None, None
        label = f"c({d:g}°) (kPa)" if q == "c" else f"{q}({'' if d is None else f'{d:g}°'})"
        if q == "c":
            if d in study.envelopes and study.envelopes[d].primary is not None:
                mine = as_kPa(study.envelopes[d].primary)["c_kPa"]
                ci = (unc.get(d) or {}).get("c_ci95_kPa")
        elif q == "phi_fill":
            mine = study.phi_calibration_deg
            ci = (study.phi_uncertainty or {}).get("ci95") if isinstance(study.phi_uncertainty, dict) else None
            label = "φ of the fill, calibration (°)"
        elif q == "lambda":
            lam = study.lambda_summary.get(d) if d is not None else None
            mine = lam.mean if lam else None
            ci = ((study.lambda_uncertainty or {}).get(d) or {}).get("lambda_ci95") \
                if isinstance(study.lambda_uncertainty, dict) else None
            label = f"λ({d:g}°)"
        L.append(f"| {label} | {_f(mine, '{:.2f}' if q == 'lambda' else '{:.1f}')} | {_ci(ci) if ci else '–'} "
                 f"| {row['value']:g} | [{row['ci95_low']:g}, {row['ci95_high']:g}] | {_f(row['paper'], '{:g}')} |")
    L.append("")
    return L


def report_markdown(study, figures=None, figure_errors=None):
    """The text of report.md.  ``figures``: dict file name -> path (links relative to the report)."""
    r = study.results
    wall, steps, dts, nb = _cost(r)
    L = [f"# Soilbags under inclined loads — analysis of preset `{r.preset}`", "",
         f"Results folder: `{r.root}`. Generated "
         f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC by `python3 -m analysis.run`.",
         "", "## Cost", "",
         f"- complete cases: {len(r.complete())} of {len(r.cases)} expected",
         f"- total wall time: {wall:.0f} s ({wall / 3600:.2f} h), total steps: {steps} "
         f"(every run with a summary, failed ones included)",
         f"- time step dt: {', '.join(f'{x:.3g} s' for x in dts) or '–'}; bodies per case: "
         f"{', '.join(str(x) for x in nb) or '–'}"]
    copied = [c for c in r.complete() if c.get("reused_from", None)]
    if copied:
        L.append(f"- copied from an identical earlier run (same case, parameters and mechanics; `reused_from` "
                 f"in their summary.json; their wall time above was spent there): {len(copied)} of the "
                 f"{len(r.complete())} complete cases")
    revs = sorted({str(c.get("git_rev", "?")) for c in r.complete()})
    if revs:
        L.append(f"- simulation git rev(s): {', '.join('`%s`' % x[:12] for x in revs)}")
    L += [""] + study_of_record_section(study)
    L += paper_check(study)
    L += ["## Envelopes and theory per inclination", "",
          f"c and φ: Mohr–Coulomb fit σ1f = K_p σ3f + 2c√K_p over the σ3 of one δ, φ fixed at "
          f"{study.phi_fixed_deg:.2f}° ({study.phi_source}); ± is the standard error. "
          "'φ free' fits both. T = mean over σ3 of the middle bag's tension at failure (N per metre of "
          "thickness); T_v = T at δ = 0. λ_sim = stabilised T(δ)/T(0), mean ± std over σ3 "
          "(`analysis/tension.py`); λ_f = T/T_v at failure. Eq. (14) uses T, Eqs. (19) and (4) use T_v; "
          "all with the same φ and B, H from the runs' parameters.", "",
          "| δ (°) | n | c_sim (kPa) | φ (°) | c, φ free (kPa, °) | T (N/m) | λ_sim | λ_f | cos 2δ "
          "| c Eq.14 | c Eq.19 | c Eq.4 | paper c | paper λ |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in r.deltas:
        env, cmp_, lam = study.envelopes[d], study.comparison[d], study.lambda_summary.get(d)
        p = as_kPa(env.primary)
        fr = as_kPa(env.free)
        free = (f"{_pm(fr['c_kPa'], fr['c_stderr_kPa'])}, {_pm(fr['phi_deg'], fr['phi_stderr_deg'])}"
                if env.free is not None else "–")
        lam_txt = "1 (def.)" if d == 0 else (_pm(lam.mean, lam.std, "{:.2f}") if lam else "–")
        if lam and d != 0 and lam.n and not lam.all_stabilised:
            lam_txt += " *"
        L.append(f"| {d:g} | {env.states.n} | {_pm(p['c_kPa'], p['c_stderr_kPa'])} | {_f(p['phi_deg'], '{:.1f}')} "
                 f"| {free} | {_f(cmp_.T_N_per_m, '{:.0f}')} | {lam_txt} | {_f(cmp_.lambda_at_failure, '{:.2f}')} "
                 f"| {cmp_.cos2delta:.2f} | {_f(cmp_.cT_eq14_kPa)} | {_f(cmp_.cT_eq19_kPa)} | {_f(cmp_.cT_eq4_kPa)} "
                 f"| {_f(PAPER_C_KPA.get(d), '{:g}')} | {_f(PAPER_LAMBDA.get(d), '{:g}')} |")
    L += ["", f"Paper (§4.4): c = 88 / 25 / 5 kPa at δ = 0 / 30 / 45° with φ = {PAPER_PHI_DEG:g}°; "
          "λ = 0.47 at 30°, 0.13 at 45°. * λ still drifting at the end of the run (plateau shorter than "
          f"{100 * study.settings['min_plateau']:.0f} % of the valid strain range).", ""]
    L += uncertainty_section(study)
    L += theory_inputs_section(study)
    L += design_chart.section(design_chart.chart_rows(study), (figures or {}).get(DESIGN_CHART),
                              design_chart.CSV_NAME)
    L += ["## What the numbers say", ""]
    L += _statements(study)
    # lambda detail
    st = study.settings
    L += ["", "## Reduction factor per case", "",
          f"λ(ε1) = T_mid(δ)/T_mid(0) at the same σ3 on a common ε1 grid, from where T(0) first reaches "
          f"{100 * st['start_fraction']:.0f} % of its maximum, up to the end of the shorter run, "
          + _CUT_TEXT.get(st.get("lambda_cut"), "") + ". Stabilised value: mean of λ over [ε_a, ε_end], ε_a the smallest strain beyond which "
          f"λ stays within ±{st['band']:g} of its mean over the last half of the valid range "
          f"(if that plateau is shorter than {100 * st['min_plateau']:.0f} % of the range: 'stable no', "
          "and the value is the mean over the last half).", "",
          "| δ (°) | σ3 (kPa) | seed | λ start ε1 (%) | ε_a (%) | ε_end (%) | λ stabilised | std | stable |",
          "|---|---|---|---|---|---|---|---|---|"]
    for (d, s, seed), (ls, pl) in sorted(study.lambda_table.items(),
                                         key=lambda kv: (kv[0][0], kv[0][1], seed_sort_key(kv[0][2]))):
        L.append(f"| {d:g} | {s:g} | {'–' if seed is None else seed} | {_f(100 * ls.eps_start)} | {_f(100 * pl.eps_a)} "
                 f"| {_f(100 * pl.eps_end)} | {_f(pl.value, '{:.3f}')} | {_f(pl.std, '{:.3f}')} "
                 f"| {'yes' if pl.stabilised else 'no'} |")
    if not study.lambda_table:
        L.append("| – | – | – | – | – | – | – | – | – |")
    for d, s, why in study.lambda_skipped:
        L.append(f"- no λ for δ = {d:g}°, σ3 = {s:g} kPa: {why}")
    # cases
    L += ["", "## Cases", "",
          "| case | status | failure | strength (kPa) | ε1 at failure (%) | T_mid at failure (N/m) "
          "| σ3 error max (%) | inertial number | broken links | wall (s) | steps | warning |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in sorted(r.cases.values(), key=lambda c: (c.kind != "bagged", c.delta_deg or 0, c.sigma3_kPa)):
        if c.summary is None:
            L.append(f"| `{c.name}` | {c.status} | – | – | – | – | – | – | – | – | – | – |")
            continue
        L.append(f"| `{c.name}` | {c.status} | {c.get('failure', '–')} | {_f(c.get('strength_kPa'))} "
                 f"| {_f(100 * float(c.get('eps1_at_failure')))} | {_f(c.get('T_mid_at_failure_N_per_m'), '{:.0f}')} "
                 f"| {_f(c.get('sigma3_error_max_pct'), '{:.2f}')} | {_f(c.get('inertial_number'), '{:.2g}')} "
                 f"| {c.get('broken_links_final', '–')} | {_f(c.get('wall_s'), '{:.0f}')} | {c.get('steps', '–')} "
                 f"| {str(c.get('warning', '') or '').replace('|', '/')} |")
    # problems
    L += ["", "## Missing or failed cases", ""]
    probs = r.problems()
    if probs:
        L += ["These cases are expected but not in the analysis:", "",
              "| case | status | why | log |", "|---|---|---|---|"]
        for n, stt, m, lg in probs:
            L.append(f"| `{n}` | **{stt}** | {m.replace('|', '/')} | {f'`{lg}`' if lg else '–'} |")
    else:
        L.append("None: every expected case is complete.")
    if r.ignored:
        L += ["", "Folders that are not matrix cases (ignored): " + ", ".join(f"`{x}`" for x in r.ignored)]
    # figures, shown where the report is read (a forge, an editor's preview, a notebook)
    L += ["", "## Figures", ""]
    for name, caption in FIGURES:
        paper_fig, look_for = FIGURE_NOTES[name]
        if figures and name in figures:
            L += [f"### {caption}", "", f"{look_for} ({paper_fig}.)", "", f"![{caption}]({figures[name]})", ""]
        elif figure_errors and name in figure_errors:
            L += [f"### {caption}", "", f"**Not drawn** ({figure_errors[name]}).", ""]
    L += ["Machine-readable: [envelopes.json](envelopes.json).", ""]
    return "\n".join(L)


def write_report(study, outdir, figures=None, figure_errors=None):
    """Write ``outdir``/report.md, ``outdir``/envelopes.json and the design chart's data
    ``outdir``/design_chart.csv; returns (report_path, json_path)."""
    os.makedirs(outdir, exist_ok=True)
    jp = write_envelopes_json(study, os.path.join(outdir, "envelopes.json"))
    design_chart.write_csv(design_chart.chart_rows(study), os.path.join(outdir, design_chart.CSV_NAME))
    rp = os.path.join(outdir, "report.md")
    rel = {k: os.path.relpath(v, outdir) for k, v in (figures or {}).items()}
    atomic_write_text(rp, report_markdown(study, rel, figure_errors))
    return rp, jp
