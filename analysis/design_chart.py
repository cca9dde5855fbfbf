"""The design chart of a study: what a soilbag's apparent cohesion is at each inclination, and
from which inclination the closed form overstates it.

Per δ, side by side (kPa; N/m per metre of thickness):

- c_sim: the simulated c (envelope σ1f = K_p σ3f + 2c√K_p at the study's fixed φ, the
  calibration's) with its 95 % interval over seeds (analysis.uncertainty.c_interval);
- Eq. (14) at the measured T(δ) (mean middle-bag tension at failure) and the same φ; and,
  as a pair, c_sim and Eq. (14) both at the wrapped soil's own φ_w (analysis.theory_inputs:
  the theory's own test, apart from the design question);
- Eq. (19) with the measured T_v (T at δ = 0°), and Eq. (16) with the measured λ(δ):
  c = λ T_v ... (Eq. 14 with T = λ T_v);
- the slip limit of the bag interfaces, where the contact inputs give one (φ_i measured in
  the study's interface shear tests, analysis.interface_phi): Jaeger's plane of weakness,
  σ1 = σ3 + 2 σ3 tan φ_i / ((1 − tan φ_i cot δ) sin 2δ) (bagmodel.theory.slip_deviator),
  expressed as the c of the same envelope at the same φ, fitted over the study's σ3
  (least squares, as c_sim is): c_slip = mean over σ3 of (σ1_slip − K_p σ3) / (2√K_p).
  No limit where δ ≤ φ_i.  Beside it, the limit of the plane that ends in fill (the joints'
  measured persistence k, fill at the calibration φ beyond their ends:
  bagmodel.theory.nonpersistent_plane, analysis.theory_inputs), as the c of the same envelope
  (``c_slip_nonpersistent_kPa`` at ``phi_nonpersistent_deg``).

Beside them, the paper's bag: c(δ) with its 95 % interval from the study of record
(analysis/reference, three bags in a column at `fast`, φ = 23.94°), so a user's bag is read
against the paper's (:func:`paper_bag_rows`).

A closed form is *unsafe* at δ where the simulated c's interval lies wholly below it
(c_ci95_high < closed form); the chart marks the first such δ, the inclination beyond which
that closed form overstates this soilbag's strength (:func:`unsafe_from_deg`).

Writes design_chart.png and design_chart.csv (its data); plain numpy/matplotlib, reads only
the Study the analysis built.
Index: chart_rows, paper_bag_rows, slip_cohesion_kPa, unsafe_from_deg, write_csv, figure, section,
COLUMNS.
"""
from __future__ import annotations

import csv
import math
import os

import numpy as np

from bagmodel import theory

COLUMNS = ("delta_deg", "n_seeds", "c_sim_kPa", "c_ci95_low_kPa", "c_ci95_high_kPa", "phi_deg",
           "T_N_per_m", "cT_eq14_kPa", "phi_wrapped_deg", "c_sim_phi_wrapped_kPa", "cT_eq14_phi_wrapped_kPa", "T_v_N_per_m",
           "cT_eq19_kPa", "lambda_sim", "cT_eq16_lambda_kPa", "phi_i_deg", "c_slip_kPa",
           "phi_nonpersistent_deg", "c_slip_nonpersistent_kPa", "eq19_unsafe", "eq14_unsafe", "c_paper_bag_kPa", "c_paper_bag_ci95_low_kPa",
           "c_paper_bag_ci95_high_kPa")
CSV_NAME = "design_chart.csv"
CLOSED_FORMS = {"cT_eq19_kPa": "Eq. (19), measured T_v", "cT_eq14_kPa": "Eq. (14), measured T(δ)"}


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) else math.nan


def slip_cohesion_kPa(delta_deg, phi_i_deg, phi_deg, sigma3s_kPa):
    """The slip limit as the c (kPa) of σ1 = K_p σ3 + 2c√K_p at ``phi_deg``, fitted over
    ``sigma3s_kPa`` (module docstring); NaN where the interfaces cannot slip (δ ≤ φ_i) or
    without φ_i."""
    if phi_i_deg is None or not math.isfinite(phi_i_deg) or not sigma3s_kPa:
        return math.nan
    kp = float(theory.passive_coefficient(phi_deg))
    cs = []
    for s3 in sigma3s_kPa:
        dev = float(theory.slip_deviator(s3 * 1e3, delta_deg, phi_i_deg))
        if not math.isfinite(dev):
            return math.nan
        cs.append((s3 * 1e3 + dev - kp * s3 * 1e3) / (2.0 * math.sqrt(kp)) / 1e3)
    return float(np.mean(cs))


def chart_rows(study, phi_i_deg=None):
    """One dict per δ of the study with a complete run (COLUMNS), in δ order.  ``phi_i_deg``: the interfaces'
    φ_i; when not given, the study's interface shear tests' (analysis.theory_inputs, from
    analysis.interface_phi), and no slip limit where the study has none."""
    if phi_i_deg is None:
        phi_i_deg = next((x.get("phi_i_deg") for x in (study.theory_inputs or {}).values()
                          if x.get("phi_i_deg") is not None), None)
    sigma3s = list(study.results.sigma3s)
    rows = []
    for d in study.results.deltas:
        if not study.results.bagged(d):        # an expected δ with no complete run
            continue
        cmp_ = study.comparison.get(d)
        unc = (study.uncertainty or {}).get(d) or {}
        ti = (study.theory_inputs or {}).get(d) or {}
        env = study.envelopes.get(d)
        ci = unc.get("c_ci95_kPa") or (math.nan, math.nan)
        c_sim = _num(unc.get("c_kPa"))
        if not math.isfinite(c_sim) and env is not None and env.fixed is not None:
            c_sim = env.fixed.c_Pa / 1e3
        lam = study.lambda_summary.get(d) if d != 0 else None
        lam_v = 1.0 if d == 0 else _num(getattr(lam, "mean", math.nan))
        phi = _num(getattr(cmp_, "phi_deg", study.phi_fixed_deg))
        # the plane that ends in fill at the chart's φ_i, the runs' persistence and the fill's φ
        k, phi_fill = ti.get("persistence"), ti.get("phi_fill_deg")
        phi_np = (float(theory.nonpersistent_plane(phi_i_deg, phi_fill, k)[1])
                  if k is not None and phi_fill is not None and phi_i_deg is not None and math.isfinite(phi_i_deg)
                  else None)
        rows.append(dict(
            delta_deg=float(d), n_seeds=int(unc.get("n_seeds") or 0), c_sim_kPa=c_sim,
            c_ci95_low_kPa=_num(ci[0]), c_ci95_high_kPa=_num(ci[1]), phi_deg=phi,
            T_N_per_m=_num(getattr(cmp_, "T_N_per_m", math.nan)),
            cT_eq14_kPa=_num(getattr(cmp_, "cT_eq14_kPa", math.nan)),
            phi_wrapped_deg=_num(ti.get("phi_wrapped_deg")),
            c_sim_phi_wrapped_kPa=_num(ti.get("c_sim_at_phi_wrapped_kPa")),
            cT_eq14_phi_wrapped_kPa=_num(ti.get("cT_eq14_measured_phi_kPa")),
            T_v_N_per_m=_num(getattr(cmp_, "T_v_N_per_m", math.nan)),
            cT_eq19_kPa=_num(getattr(cmp_, "cT_eq19_kPa", math.nan)),
            lambda_sim=lam_v,
            # at δ = 0 λ = 1 by definition and Eq. (16) is Eq. (19)
            cT_eq16_lambda_kPa=_num(getattr(cmp_, "cT_eq16_lambda_sim_kPa" if d != 0 else "cT_eq19_kPa", math.nan)),
            phi_i_deg=_num(phi_i_deg), c_slip_kPa=slip_cohesion_kPa(d, phi_i_deg, phi, sigma3s),
            phi_nonpersistent_deg=_num(phi_np),
            c_slip_nonpersistent_kPa=slip_cohesion_kPa(d, phi_np, phi, sigma3s)))
    for key, flag in (("cT_eq19_kPa", "eq19_unsafe"), ("cT_eq14_kPa", "eq14_unsafe")):
        for r in rows:
            r[flag] = bool(math.isfinite(r["c_ci95_high_kPa"]) and math.isfinite(r[key])
                           and r["c_ci95_high_kPa"] < r[key])
    return _with_paper_bag(rows)


def unsafe_from_deg(rows, key="cT_eq19_kPa"):
    """The least δ at which the simulated c's 95 % interval lies wholly below the closed form
    ``key`` (a column of :func:`chart_rows`), or None where it never does."""
    for r in rows:
        if math.isfinite(r["c_ci95_high_kPa"]) and math.isfinite(r[key]) and r["c_ci95_high_kPa"] < r[key]:
            return r["delta_deg"]
    return None


def write_csv(rows, path):
    """The chart's data, one row per δ, COLUMNS in order (NaN written as empty)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow(["" if isinstance(r[k], float) and not math.isfinite(r[k]) else
                        (repr(r[k]) if isinstance(r[k], float) else r[k]) for k in COLUMNS])
    os.replace(tmp, path)
    return path


def paper_bag_rows():
    """{δ (deg): (c, ci95_low, ci95_high)} in kPa of the paper's bag, the study of record
    (analysis.reference.read_reference, quantity "c"); {} if the file cannot be read."""
    from .reference import read_reference
    try:
        ref, _ = read_reference()
    except (OSError, ValueError):
        return {}
    return {r["delta_deg"]: (r["value"], r["ci95_low"], r["ci95_high"]) for r in ref
            if r["quantity"] == "c" and r["delta_deg"] is not None}


def _with_paper_bag(rows):
    ref = paper_bag_rows()
    for r in rows:
        v = ref.get(float(r["delta_deg"]), (math.nan,) * 3)
        r["c_paper_bag_kPa"], r["c_paper_bag_ci95_low_kPa"], r["c_paper_bag_ci95_high_kPa"] = v
    return rows


def figure(rows, path, title=None):
    """design_chart.png: c_sim with its interval, the closed forms, the slip limit, and the
    inclination from which Eq. (19) (and Eq. 14) is unsafe."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.2, 4.4))
    if not rows:
        ax.text(0.5, 0.5, "no complete case: no design chart", transform=ax.transAxes, ha="center")
        ax.set_axis_off()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return path
    d = np.array([r["delta_deg"] for r in rows])

    def col(k):
        return np.array([r[k] for r in rows], float)
    c, lo, hi = col("c_sim_kPa"), col("c_ci95_low_kPa"), col("c_ci95_high_kPa")
    ok = np.isfinite(lo) & np.isfinite(hi)
    if ok.any():
        seeds = sorted({r["n_seeds"] for r, k in zip(rows, ok) if k})
        ax.errorbar(d[ok], c[ok], yerr=[c[ok] - lo[ok], hi[ok] - c[ok]], fmt="none", ecolor="tab:red",
                    elinewidth=6, alpha=0.3, capsize=0,
                    label=f"simulated c, 95 % interval over {'/'.join(str(n) for n in seeds)} seeds")
    ax.plot(d, c, "o-", color="tab:red", lw=1.5, label=f"simulated c (φ = {rows[0]['phi_deg']:.1f}°)")
    ref = paper_bag_rows()
    if ref:
        rd = np.array(sorted(ref))
        rc, rlo, rhi = (np.array([ref[x][k] for x in rd]) for k in range(3))
        ax.fill_between(rd, rlo, rhi, color="0.5", alpha=0.15, lw=0)
        ax.plot(rd, rc, "o--", color="0.45", mfc="none", lw=1.0,
                label="the paper's bag (3 in a column, fast, 3 seeds, φ = 23.9°) and its 95 % interval")
    for key, style, colour, label in (
            ("cT_eq19_kPa", "-", "k", "Eq. (19), measured T_v"),
            ("cT_eq16_lambda_kPa", "--", "0.35", "Eq. (16), measured λ(δ) T_v"),
            ("cT_eq14_kPa", "^", "tab:blue", "Eq. (14), measured T(δ)"),
            ("cT_eq14_phi_wrapped_kPa", "D", "tab:green", "at the wrapped soil's φ_w: Eq. (14), measured T(δ)"),
            ("c_sim_phi_wrapped_kPa", "x", "tab:green", "at the wrapped soil's φ_w: simulated c")):
        y = col(key)
        m = np.isfinite(y)
        if m.any():
            if style in ("^", "D", "x"):
                ax.plot(d[m], y[m], style, color=colour, mfc="none", ms=7, label=label)
            else:
                ax.plot(d[m], y[m], style, color=colour, lw=1.2, label=label)
    s = col("c_slip_kPa")
    m = np.isfinite(s)
    if m.any():
        ax.plot(d[m], s[m], "s:", color="tab:orange", mfc="none",
                label=f"interface slip limit, φ_i = {rows[0]['phi_i_deg']:.1f}°")
    s = col("c_slip_nonpersistent_kPa")
    m = np.isfinite(s)
    if m.any():
        ax.plot(d[m], s[m], "s--", color="tab:purple", mfc="none", label="slip on the plane that ends in fill")
    marks = {}
    for key in CLOSED_FORMS:
        u = unsafe_from_deg(rows, key)
        if u is not None:
            marks.setdefault(u, []).append(CLOSED_FORMS[key].split(",")[0])
    for u, names in marks.items():
        ax.axvline(u, color="k", ls="-.", lw=1.0)
        ax.text(u, ax.get_ylim()[1], f" {' and '.join(names)} unsafe from {u:g}°", rotation=90, va="top",
                ha="right", fontsize=7)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlabel("inclination δ (°)")
    ax.set_ylabel("apparent cohesion c (kPa)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(title or "Design chart: simulated c against the closed forms", fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _f(x, fmt="{:.1f}"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def section(rows, figure_rel=None, csv_rel=None):
    """The report's section: the chart inline, its table, and where each closed form is unsafe."""
    L = ["## Design chart", "",
         "Simulated c with its 95 % interval over seeds against the closed forms at the runs' own "
         "inputs: Eq. (14) at the measured T(δ) (at the envelope's φ, and at the wrapped soil's φ_w), "
         "Eq. (19) with the measured T_v, Eq. (16) with the measured λ(δ), and the bag interfaces' slip "
         "limit (Jaeger's plane of weakness at the measured φ_i, as a c of the same envelope) where the "
         "study has interface tests, and the same for the plane that ends in fill (the joints' measured "
         "persistence, fill at the calibration φ beyond); all at the envelope's φ. A closed form is unsafe at δ where the "
         "interval of c lies wholly below it (`analysis/design_chart.py`). The last three columns are the "
         "theory's own test, c_sim and Eq. (14) both at the wrapped soil's φ_w; the last, the paper's bag "
         "(three in a column at `fast`, the study of record, `analysis/reference`) for comparison.", ""]
    for key, label in CLOSED_FORMS.items():
        u = unsafe_from_deg(rows, key)
        L.append(f"- {label}: " + (f"**unsafe from δ = {u:g}°** (the simulated c's interval lies below it)"
                                   if u is not None else "not unsafe at any δ of the study (or no interval)"))
    L += ["", "| δ (°) | seeds | c_sim (kPa) | 95 % interval | Eq. 14 | Eq. 19 | Eq. 16 (λ) | slip limit "
          "| slip, plane ending in fill | Eq. 19 unsafe | φ_w (°) | c_sim at φ_w | Eq. 14 at φ_w | the paper's bag: c [95 %] |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        iv = (f"[{_f(r['c_ci95_low_kPa'])}, {_f(r['c_ci95_high_kPa'])}]"
              if math.isfinite(r["c_ci95_low_kPa"]) else "–")
        L.append(f"| {r['delta_deg']:g} | {r['n_seeds']} | {_f(r['c_sim_kPa'])} | {iv} | {_f(r['cT_eq14_kPa'])} "
                 f"| {_f(r['cT_eq19_kPa'])} | {_f(r['cT_eq16_lambda_kPa'])} | {_f(r['c_slip_kPa'])} "
                 f"| {_f(r['c_slip_nonpersistent_kPa'])} | {'yes' if r['eq19_unsafe'] else 'no'} | {_f(r['phi_wrapped_deg'])} "
                 f"| {_f(r['c_sim_phi_wrapped_kPa'])} | {_f(r['cT_eq14_phi_wrapped_kPa'])} "
                 f"| {_f(r['c_paper_bag_kPa'])}" + (f" [{_f(r['c_paper_bag_ci95_low_kPa'])}, "
                                                    f"{_f(r['c_paper_bag_ci95_high_kPa'])}]"
                                                    if math.isfinite(r["c_paper_bag_kPa"]) else "") + " |")
    L.append("")
    if figure_rel:
        L += [f"![Design chart]({figure_rel})", ""]
    if csv_rel:
        L += [f"Its data: [{os.path.basename(csv_rel)}]({csv_rel}).", ""]
    return L
