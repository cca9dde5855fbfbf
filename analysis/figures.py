"""Figures of the simulated tests, analogues of the paper's Figs. 8–15 (PNG, matplotlib Agg).

One function per figure; each takes the loaded results (``analysis.load``) and
what the other analysis modules computed, writes one PNG and returns its path.
Axes are labelled with units: stresses in kPa, strain in %, tension in N per
metre of thickness (N/m), arc length in m.  A panel without data says so in the
axes instead of failing.

==========  ===========================================================
Fig.  8     deviator vs eps1, one panel per delta, the sigma3 as lines
Fig.  9     Mohr circles at failure and the fitted envelopes, per delta
Fig. 10     contact-force network at the end of shearing, sigma3 = 100 kPa
Fig. 11     tension around the middle bag vs arc length, eps1 ~ 8 % and 15 %
Fig. 12     T_mid vs eps1, one panel per sigma3 (and ``fig12b``: every bag)
Fig. 13     lambda vs eps1 for delta > 0, one panel per sigma3
Fig. 14     stabilised lambda vs delta beside cos 2delta (Eq. 18)
Fig. 15     apparent cohesion vs delta: simulation, Eqs. (4), (14), (19); Eq. (14) at
            the measured T and each phi (periodic, smooth box, frictional box, wrapped soil)
(16)        the middle bag's wrapped soil against Eq. (9) at every record (no paper figure)
==========  ===========================================================
"""

from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from bagmodel.cases import seed_sort_key
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from bagmodel import theory  # noqa: E402

from .compare import PAPER_C_KPA, PAPER_LAMBDA  # noqa: E402
from .mohr import envelope_line, mohr_circle  # noqa: E402
from .tension import tension_series  # noqa: E402

__all__ = ["fig08_stress_strain", "fig09_mohr", "fig10_contact_network", "fig11_bag_profile",
           "fig12_tension", "fig12b_tension_each_bag", "fig13_lambda", "fig14_lambda_vs_delta",
           "fig15_cohesion_vs_delta", "fig16_eq9_check", "write_figures", "FIGURES", "SIGMA3_COLOURS", "BAG_COLOURS"]

DPI = 130
EPS_MAX_PCT = 15.0        # strain axis range (%), the paper's end of shearing
SIGMA3_COLOURS = {100.0: "tab:blue", 200.0: "tab:orange", 300.0: "tab:green"}
BAG_COLOURS = ("tab:red", "tab:blue", "tab:green")


def _s3_colour(s):
    return SIGMA3_COLOURS.get(float(s), plt.cm.tab10(int(s) % 10))


def _delta_colour(d, deltas):
    ds = sorted(float(x) for x in deltas) or [0.0]
    i = ds.index(float(d)) if float(d) in ds else 0
    return plt.cm.viridis(0.9 * i / max(len(ds) - 1, 1))


def _no_data(ax, text="no data"):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
            fontsize=9, color="0.4", wrap=True)


def _panels(n, ncols=3, size=(4.2, 3.4), sharex=False, sharey=False):
    n = max(int(n), 1)
    ncols = min(ncols, n)
    nrows = int(math.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(size[0] * ncols, size[1] * nrows),
                             squeeze=False, sharex=sharex, sharey=sharey)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def _save(fig, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _fmt(x, f="{:.1f}"):
    return f.format(x) if x is not None and math.isfinite(x) else "n/a"


# ----------------------------------------------------------------- Fig. 8

def fig08_stress_strain(results, path):
    """Deviator sigma1 - sigma3 (kPa) vs eps1 (%), one panel per delta, one line per sigma3.

    The failure point of each run is marked: dot for a peak, cross for a bag break; a run
    the preset's stop rule ended (summary ``stopped_at_eps1``, docs/stop-rule.md) ends in a bar.
    """
    deltas = results.deltas
    fig, axes = _panels(len(deltas), sharey=True)
    stopped = False
    for ax, d in zip(axes, deltas):
        cases = results.bagged(d)
        ax.set_title(f"δ = {d:g}°")
        ax.set_xlabel("axial strain ε1 (%)")
        ax.set_ylabel("deviator σ1 − σ3 (kPa)")
        ax.set_xlim(0, EPS_MAX_PCT)
        ax.grid(alpha=0.3)
        if not cases:
            _no_data(ax, f"no complete case at δ = {d:g}°")
            continue
        for c in cases:
            s = c.series
            col = _s3_colour(c.sigma3_kPa)
            ax.plot(100 * s["eps1"], s["deviator_kPa"], color=col, lw=1.3,
                    label=f"σ3 = {c.sigma3_kPa:g} kPa")
            e_f, q_f = float(c.get("eps1_at_failure")), float(c.get("strength_kPa"))
            mk = "x" if c.get("failure", "") == "bag_break" else "o"
            ax.plot(100 * e_f, q_f, mk, color=col, ms=7, mfc="none" if mk == "o" else col)
            stop = c.get("stopped_at_eps1", None)
            if stop is not None:
                ax.plot(100 * float(stop), float(s["deviator_kPa"][-1]), "|", color=col, ms=14, mew=2)
                stopped = True
        missing = [s for s in results.sigma3s if all(c.sigma3_kPa != s for c in cases)]
        if missing:
            ax.text(0.02, 0.98, "missing σ3: " + ", ".join(f"{s:g}" for s in missing) + " kPa",
                    transform=ax.transAxes, va="top", fontsize=8, color="tab:red")
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle("Stress–strain (cf. paper Fig. 8); o peak, x bag break" +
                 ("; | stopped by the stop rule" if stopped else ""), fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------- Fig. 9

def _mohr_panel(ax, env, title):
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("normal stress σ (kPa)")
    ax.set_ylabel("shear stress τ (kPa)")
    ax.grid(alpha=0.3)
    st = env.states
    if st.n == 0:
        _no_data(ax, "no complete case")
        return
    smax = float(np.max(st.sigma1_Pa))
    for s3, s1, name in zip(st.sigma3_Pa, st.sigma1_Pa, st.names):
        sig, tau = mohr_circle(s3, s1)
        ax.plot(sig / 1e3, tau / 1e3, color="0.35", lw=1)
    for fit, style, label in ((env.fixed, "-", "φ fixed"), (env.free, "--", "φ free")):
        if fit is None:
            continue
        sig, tau = envelope_line(fit.c_Pa, fit.phi_deg, 1.05 * smax)
        ax.plot(sig / 1e3, tau / 1e3,
                style, color="tab:red" if style == "-" else "tab:purple", lw=1.4,
                label=(f"{label}: c = {fit.c_Pa / 1e3:.1f} ± {_fmt(fit.c_stderr_Pa / 1e3)} kPa, "
                       f"φ = {fit.phi_deg:.1f}°"))
    ax.set_xlim(0, 1.05 * smax / 1e3)
    ax.set_ylim(0, 0.6 * smax / 1e3)
    ax.set_aspect("equal", adjustable="box")
    if env.notes:
        ax.text(0.02, 0.98, "\n".join(env.notes), transform=ax.transAxes, va="top",
                fontsize=7, color="tab:red", wrap=True)
    ax.legend(fontsize=7, loc="lower right")


def fig09_mohr(results, envelopes, calibration, path):
    """Mohr circles at failure (kPa) and the envelopes tau = c + sigma tan phi, per delta.

    ``envelopes``: dict delta -> EnvelopeResult; ``calibration``: the fill's
    EnvelopeResult (first panel).  Solid: phi fixed at the calibration phi;
    dashed: phi free.
    """
    fig, axes = _panels(len(results.deltas) + 1, size=(4.4, 3.3))
    _mohr_panel(axes[0], calibration, "unbagged fill (calibration)")
    for ax, d in zip(axes[1:], results.deltas):
        _mohr_panel(ax, envelopes[d], f"δ = {d:g}°")
    fig.suptitle("Mohr circles at failure and Mohr–Coulomb envelopes (cf. paper Fig. 9)", fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------- Fig. 10

def _network(ax, case, fmax):
    con = case.contacts
    walls = set(int(w) for w in np.atleast_1d(con.get("wall_ids", [])))
    ids = np.asarray(con["body_id"], int)
    index = {int(b): i for i, b in enumerate(ids)}
    x, y = np.asarray(con["x_m"], float), np.asarray(con["y_m"], float)
    bag = np.asarray(con["bag"], int)
    kind = np.asarray(con["kind"]).astype(str)
    pairs = np.asarray(con["pairs"], int).reshape(-1, 2)
    fn = np.abs(np.asarray(con["fn_N"], float))
    keep = [k for k, (a, b) in enumerate(pairs) if int(a) not in walls and int(b) not in walls
            and int(a) in index and int(b) in index]
    ia = np.array([index[int(pairs[k, 0])] for k in keep], int)
    ib = np.array([index[int(pairs[k, 1])] for k in keep], int)
    f = fn[keep] if keep else np.zeros(0)
    seg = np.stack([np.column_stack([x[ia], y[ia]]), np.column_stack([x[ib], y[ib]])], axis=1) \
        if keep else np.zeros((0, 2, 2))
    same_bag = (bag[ia] == bag[ib]) & (bag[ia] >= 0) if keep else np.zeros(0, bool)
    colours = [BAG_COLOURS[bag[i] % 3] if sb else "0.15" for i, sb in zip(ia, same_bag)]
    widths = 0.15 + 3.0 * f / fmax if fmax > 0 else np.full(len(f), 0.5)
    # outline of the bags: their bag particles, light
    for b in sorted(set(bag[(kind == "bag_particle")].tolist())):
        m = (kind == "bag_particle") & (bag == b)
        ax.plot(x[m], y[m], ".", ms=0.8, color=BAG_COLOURS[b % 3], alpha=0.5)
    ax.add_collection(LineCollection(seg, linewidths=widths, colors=colours, capstyle="round"))
    ax.set_xlim(x.min() - 0.01, x.max() + 0.01)
    ax.set_ylim(y.min() - 0.01, y.max() + 0.01)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return int(len(keep))


def fig10_contact_network(results, path, sigma3_kPa=100.0):
    """Contact-force network at the end of shearing (contacts_final.npz), one panel per delta.

    Line between the centres of two bodies in contact, width proportional to
    |fn| (common scale over the panels, N per metre of thickness); contacts
    between bodies of the same bag in that bag's colour (bag 0 red, bag 1 =
    middle blue, bag 2 green), all others (fill, fill–bag) black; wall contacts
    are left out.
    """
    deltas = results.deltas
    cases = {d: results.case(d, sigma3_kPa) for d in deltas}
    have = {d: c for d, c in cases.items() if c is not None and c.ok and c.contacts is not None}
    fmax = 0.0
    for c in have.values():
        fn = np.abs(np.asarray(c.contacts["fn_N"], float))
        if fn.size:
            fmax = max(fmax, float(np.max(fn)))
    shown = [d for d in deltas if d in have]
    fig, axes = _panels(len(shown) or 1, size=(4.6, 4.6))
    if not shown:
        _no_data(axes[0], f"no contacts_final.npz of a complete case at σ3 = {sigma3_kPa:g} kPa")
        axes[0].set_xticks([])
        axes[0].set_yticks([])
    for ax, d in zip(axes, shown):
        c = have[d]
        n = _network(ax, c, fmax)
        eps = float(c.get("eps1_final", c.get("eps1_at_failure")))
        ax.set_title(f"δ = {d:g}°, σ3 = {sigma3_kPa:g} kPa, ε1 = {100 * eps:.1f} %\n"
                     f"{n} contacts; widest line |fn| = {fmax / 1e3:.1f} kN/m", fontsize=9)
    absent = [d for d in deltas if d not in have]
    if absent:
        fig.text(0.01, 0.005, "not shown (case not complete or no contacts_final.npz): δ = "
                 + ", ".join(f"{d:g}" for d in absent) + "°", fontsize=8, color="tab:red")
    fig.suptitle("Contact forces at the end of shearing (cf. paper Fig. 10)\nwidth ∝ |fn|; "
                 "red / blue / green: inside bag 0 / 1 (middle) / 2; black: fill and fill–bag", fontsize=9)
    return _save(fig, path)


# ----------------------------------------------------------------- Fig. 11

def fig11_bag_profile(results, path, sigma3_kPa=100.0, targets=(0.08, 0.15), bag=1):
    """Link tension T (N/m) around the middle bag vs arc length s (m), one panel per target eps1.

    From profiles.csv (rows with eps1_target = target, bag = ``bag``); one line
    per delta, its mean as a dotted line.
    """
    fig, axes = _panels(len(targets), ncols=2, size=(5.6, 3.8), sharey=True)
    deltas = results.deltas
    for ax, tgt in zip(axes, targets):
        ax.set_title(f"middle bag, σ3 = {sigma3_kPa:g} kPa, ε1 ≈ {100 * tgt:g} %", fontsize=10)
        ax.set_xlabel("arc length along the bag s (m)")
        ax.set_ylabel("link tension T (N/m)")
        ax.grid(alpha=0.3)
        drawn = 0
        for d in deltas:
            c = results.case(d, sigma3_kPa)
            if c is None or not c.ok or c.profiles is None:
                continue
            p = c.profiles
            m = (np.abs(np.asarray(p["eps1_target"], float) - tgt) < 1e-6) & \
                (np.asarray(p["bag"], float) == bag)
            if not np.any(m):
                continue
            s, T = np.asarray(p["s_m"], float)[m], np.asarray(p["T_N_per_m"], float)[m]
            o = np.argsort(s)
            col = _delta_colour(d, deltas)
            e = float(np.asarray(p["eps1"], float)[m][0])
            ax.plot(s[o], T[o], color=col, lw=0.9,
                    label=f"δ = {d:g}° (ε1 = {100 * e:.1f} %, mean {T.mean():.0f} N/m)")
            ax.axhline(T.mean(), color=col, ls=":", lw=1)
            drawn += 1
        if drawn:
            ax.legend(fontsize=7, loc="upper right")
        else:
            _no_data(ax, f"no profile at ε1 = {100 * tgt:g} % for σ3 = {sigma3_kPa:g} kPa")
    fig.suptitle("Tension around the circumference of the middle bag (cf. paper Fig. 11)", fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------- Fig. 12

def fig12_tension(results, path):
    """Middle-bag tension T_mid (N/m) vs eps1 (%), one panel per sigma3, one line per delta."""
    fig, axes = _panels(len(results.sigma3s), sharey=True)
    for ax, s in zip(axes, results.sigma3s):
        ax.set_title(f"σ3 = {s:g} kPa")
        ax.set_xlabel("axial strain ε1 (%)")
        ax.set_ylabel("middle-bag tension T (N/m)")
        ax.set_xlim(0, EPS_MAX_PCT)
        ax.grid(alpha=0.3)
        drawn = 0
        for d in results.deltas:
            c = results.case(d, s)
            if c is None or not c.ok:
                continue
            e, T = tension_series(c)
            if e is None:
                continue
            ax.plot(100 * e, T, color=_delta_colour(d, results.deltas), label=f"δ = {d:g}°")
            drawn += 1
        if drawn:
            ax.legend(fontsize=8, loc="upper left")
        else:
            _no_data(ax, f"no complete bagged case at σ3 = {s:g} kPa")
    fig.suptitle("Evolution of the middle bag's mean tension (cf. paper Fig. 12)", fontsize=10)
    return _save(fig, path)


def fig12b_tension_each_bag(results, path, sigma3_kPa=100.0):
    """T of each bag (N/m) vs eps1 (%) at one sigma3, one panel per delta (bag 1 = middle)."""
    fig, axes = _panels(len(results.deltas), sharey=True)
    for ax, d in zip(axes, results.deltas):
        ax.set_title(f"δ = {d:g}°, σ3 = {sigma3_kPa:g} kPa")
        ax.set_xlabel("axial strain ε1 (%)")
        ax.set_ylabel("bag tension T (N/m)")
        ax.set_xlim(0, EPS_MAX_PCT)
        ax.grid(alpha=0.3)
        c = results.case(d, sigma3_kPa)
        drawn = 0
        if c is not None and c.ok:
            for b in range(3):
                e, T = tension_series(c, f"T_bag{b}_N_per_m")
                if e is not None:
                    ax.plot(100 * e, T, color=BAG_COLOURS[b],
                            label=f"bag {b}" + (" (middle)" if b == 1 else ""))
                    drawn += 1
        if drawn:
            ax.legend(fontsize=8, loc="upper left")
        else:
            _no_data(ax, "no complete case")
    fig.suptitle("Mean tension of each bag (bottom 0, middle 1, top 2)", fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------- Fig. 13

def fig13_lambda(results, table, path):
    """lambda = T_mid(delta)/T_mid(0) vs eps1 (%) for delta > 0, one panel per sigma3.

    ``table``: from :func:`analysis.tension.lambda_table`.  The stabilised value
    is drawn dashed over its plateau [eps_a, eps_end]; cos 2delta dotted at the right edge.
    """
    fig, axes = _panels(len(results.sigma3s), sharey=True)
    deltas = [d for d in results.deltas if d > 0]
    for ax, s in zip(axes, results.sigma3s):
        ax.set_title(f"σ3 = {s:g} kPa")
        ax.set_xlabel("axial strain ε1 (%)")
        ax.set_ylabel("λ = T(δ) / T(0)")
        ax.grid(alpha=0.3)
        drawn = 0
        for d in deltas:
            keys = sorted((k for k in table if k[:2] == (d, s)), key=lambda k: seed_sort_key(k[2]))
            for j, key in enumerate(keys):
                ls, p = table[key]
                col = _delta_colour(d, results.deltas)
                seed = "" if key[2] is None else f", seed {key[2]}"
                ax.plot(100 * ls.eps1, ls.lam, color=col, lw=1.2 if j == 0 else 0.8, alpha=1.0 if j == 0 else 0.6,
                        label=f"δ = {d:g}°{seed}: λ = {_fmt(p.value, '{:.2f}')}"
                              + ("" if p.stabilised else " (not stable)"))
                if math.isfinite(p.value):
                    ax.hlines(p.value, 100 * p.eps_a, 100 * p.eps_end, colors=[col], linestyles="--", lw=1)
            if not keys:
                continue
            cd = float(theory.reduction_factor(d))
            ax.plot([100 * ls.eps_end], [cd], "<", color=col, ms=6)
            drawn += 1
        ax.set_ylim(-0.1, 1.6)
        ax.set_xlim(0, EPS_MAX_PCT)
        if drawn:
            ax.legend(fontsize=7, loc="upper right")
            ax.text(0.02, 0.02, "dashed: plateau; ◄ cos 2δ", transform=ax.transAxes, fontsize=7)
        else:
            _no_data(ax, "no δ > 0 case paired with δ = 0 at this σ3")
    fig.suptitle("Reduction factor of the middle bag's tension (cf. paper Fig. 13)", fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------- Fig. 14

def fig14_lambda_vs_delta(summaries, cos_fit, path, table=None, intervals=None):
    """Stabilised lambda vs delta (deg): mean over sigma3 +- sample std, beside Eq. (18).

    ``summaries``: dict delta -> LambdaSummary; ``cos_fit``: CosFit.  Also the
    per-sigma3 values (small dots, if ``table`` given), the least-squares a cos 2delta
    and the paper's 0.47 (30 deg) and 0.13 (45 deg).  ``intervals``: dict delta ->
    analysis.uncertainty.lambda_ci; where a 95 % interval over seeds exists it is drawn
    as a thick bar beside the point.
    """
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    dd = np.linspace(0, 45, 181)
    ax.plot(dd, np.cos(np.radians(2 * dd)), "k-", lw=1, label="Eq. (18): λ = cos 2δ")
    if math.isfinite(cos_fit.a):
        ax.plot(dd, cos_fit.a * np.cos(np.radians(2 * dd)), "k--", lw=1,
                label=f"fit λ = a cos 2δ, a = {cos_fit.a:.2f}")
    pd = sorted(PAPER_LAMBDA)
    ax.plot(pd, [PAPER_LAMBDA[d] for d in pd], "s", color="tab:gray", mfc="none", ms=8,
            label="paper (0.47 at 30°, 0.13 at 45°)")
    sims = [s for s in summaries.values() if s.delta_deg > 0 and math.isfinite(s.mean)]
    if table:
        seen = set()
        for (d, s, _seed), (_, p) in sorted(table.items(), key=lambda kv: (kv[0][0], kv[0][1], seed_sort_key(kv[0][2]))):
            if math.isfinite(p.value):
                ax.plot(d + 0.8 * (s - 200.0) / 100.0, p.value, "d", color=_s3_colour(s), ms=4,
                        label=None if s in seen else f"σ3 = {s:g} kPa")
                seen.add(s)
    if sims:
        ax.errorbar([s.delta_deg for s in sims], [s.mean for s in sims],
                    yerr=[s.std if math.isfinite(s.std) else 0 for s in sims], fmt="o",
                    color="tab:red", capsize=3, label="simulated (mean ± std over σ3)")
        ci = [(d, u["lambda_ci95"]) for d, u in sorted((intervals or {}).items()) if u.get("lambda_ci95")]
        if ci:
            ax.vlines([d + 1.0 for d, _ in ci], [c[0] for _, c in ci], [c[1] for _, c in ci], color="tab:red",
                      lw=3, alpha=0.5, label=f"95 % interval over seeds ({(intervals[ci[0][0]]['method'])})")
        if math.isfinite(cos_fit.rms_cos2delta):
            ax.text(0.03, 0.05, f"RMS(λ − cos 2δ) = {cos_fit.rms_cos2delta:.3f} over {cos_fit.n} δ",
                    transform=ax.transAxes, fontsize=8)
    else:
        _no_data(ax, "no simulated λ (needs δ > 0 and δ = 0 at the same σ3)")
    ax.set_xlabel("inclination δ (°)")
    ax.set_ylabel("stabilised reduction factor λ")
    ax.set_xlim(-2, 47)
    ax.set_ylim(-0.1, 1.3)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("Reduction factor vs inclination (cf. paper Fig. 14)", fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------- Fig. 15

def fig16_eq9_check(results, path):
    """The middle bag's wrapped soil against Eq. (9) at every record: the relative residual
    |σ_meas − σ_Eq9| / |σ_Eq9| (left) and the angle between the measured and predicted major
    principal directions (right) against ε1, one colour per δ, one line per run
    (analysis.theory_inputs.eq9_series).  A panel says so where no run records the stress."""
    from .compare import bag_geometry
    from .theory_inputs import eq9_series
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 3.6))
    B, H = bag_geometry(results)
    drawn = set()
    for d in results.deltas:
        for c in results.bagged(d):
            ser = eq9_series(c, B, H) if math.isfinite(B) else None
            if ser is None or not ser[0].size:
                continue
            col = _delta_colour(d, results.deltas)
            lab = f"δ = {d:g}°" if d not in drawn else None
            drawn.add(d)
            a1.plot(100 * ser[0], ser[1], color=col, lw=0.8, alpha=0.8, label=lab)
            a2.plot(100 * ser[0], ser[2], color=col, lw=0.8, alpha=0.8)
    if not drawn:
        for ax in (a1, a2):
            _no_data(ax, "no run records the wrapped soil's stress")
    a1.set_xlabel("ε1 (%)")
    a1.set_ylabel("|σ_meas − σ_Eq.9| / |σ_Eq.9| (−)")
    a2.set_xlabel("ε1 (%)")
    a2.set_ylabel("principal directions apart (°)")
    for ax in (a1, a2):
        ax.set_xlim(0, EPS_MAX_PCT)
        ax.grid(alpha=0.3)
    if drawn:
        a1.legend(fontsize=7)
    fig.suptitle("Middle bag: measured wrapped-soil stress against Eq. (9) at its current axis", fontsize=10)
    return _save(fig, path)


def fig15_cohesion_vs_delta(envelopes, comparison, path, intervals=None, theory_inputs=None, calibration_phis=None):
    """Apparent cohesion c (kPa) vs delta (deg): simulated (phi fixed, +- stderr; phi free hollow;
    ``intervals``: dict delta -> analysis.uncertainty.c_interval, its 95 % interval over seeds as a
    thick bar where it exists),
    Eq. (19) and Eq. (4) curves with the measured T_v, Eq. (14) points with the measured T(delta),
    the paper's DEM values 88 / 25 / 5 kPa at 0 / 30 / 45 deg, and the study of record's c with its
    95 % interval (analysis/reference), beside every study's own.
    """
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    any_c = next((c for c in comparison.values()), None)
    dd = np.linspace(0, 45, 181)
    if any_c is not None and all(math.isfinite(v) for v in (any_c.T_v_N_per_m, any_c.B_m, any_c.H_m)):
        Tv, B, H, phi = any_c.T_v_N_per_m, any_c.B_m, any_c.H_m, any_c.phi_deg
        ax.plot(dd, theory.apparent_cohesion_inclined(dd, Tv, B, H, phi) / 1e3, "k-", lw=1.2,
                label=f"Eq. (19), T_v = {Tv:.0f} N/m, φ = {phi:.1f}°")
        ax.plot(dd, theory.apparent_cohesion_empirical(dd, Tv, B, H, phi) / 1e3, "k--", lw=1,
                label="Eq. (4), empirical")
    else:
        ax.text(0.5, 0.6, "no T_v (no complete δ = 0 case): no closed-form curves",
                transform=ax.transAxes, ha="center", fontsize=8, color="0.4")
    d14 = [d for d, c in comparison.items() if math.isfinite(c.cT_eq14_kPa)]
    if d14:
        ax.plot(d14, [comparison[d].cT_eq14_kPa for d in d14], "^", color="tab:blue", ms=7,
                mfc="none", label=f"Eq. (14), measured T(δ), frictional-box φ = {comparison[d14[0]].phi_deg:.1f}°")
    ti = theory_inputs or {}
    cal_phi = calibration_phis or {}
    for key, marker, colour in (("periodic", "v", "tab:purple"), ("smooth_box", "<", "tab:cyan")):
        dk = [d for d in sorted(ti) if math.isfinite((ti[d].get("cT_eq14_at_calibration_phi_kPa") or {}).get(key, math.nan))]
        if dk and cal_phi.get(key) is not None:
            ax.plot(dk, [ti[d]["cT_eq14_at_calibration_phi_kPa"][key] for d in dk], marker, color=colour, ms=6,
                    mfc="none", label=f"Eq. (14), measured T(δ), {key.replace('_', ' ')} φ = {cal_phi[key]:.1f}°")
    dw = [d for d in sorted(ti) if math.isfinite(ti[d].get("cT_eq14_measured_phi_kPa", math.nan))]
    if dw:
        ax.plot(dw, [ti[d]["cT_eq14_measured_phi_kPa"] for d in dw], "D", color="tab:green", ms=6,
                label="Eq. (14), measured T(δ) and wrapped-soil φ_w")
        dc = [d for d in dw if math.isfinite(ti[d].get("c_sim_at_phi_wrapped_kPa", math.nan))]
        ax.plot(dc, [ti[d]["c_sim_at_phi_wrapped_kPa"] for d in dc], "x", color="tab:green", ms=8,
                label="simulated, φ fixed at φ_w")
    ds = [d for d, e in envelopes.items() if e.fixed is not None]
    if ds:
        ax.errorbar(ds, [envelopes[d].fixed.c_Pa / 1e3 for d in ds],
                    yerr=[(envelopes[d].fixed.c_stderr_Pa / 1e3
                           if math.isfinite(envelopes[d].fixed.c_stderr_Pa) else 0) for d in ds],
                    fmt="o", color="tab:red", capsize=3,
                    label=f"simulated, φ fixed at {envelopes[ds[0]].phi_fixed_deg:.1f}° (± s.e. of the fit)")
        ci = [(d, u["c_ci95_kPa"]) for d, u in sorted((intervals or {}).items()) if u.get("c_ci95_kPa")]
        if ci:
            ax.vlines([d + 1.0 for d, _ in ci], [c[0] for _, c in ci], [c[1] for _, c in ci], color="tab:red",
                      lw=3, alpha=0.5, label=f"95 % interval over {intervals[ci[0][0]]['n_seeds']} seeds "
                                             f"({intervals[ci[0][0]]['c_ci95_method']})")
    df = [d for d, e in envelopes.items() if e.free is not None]
    if df:
        ax.plot(df, [envelopes[d].free.c_Pa / 1e3 for d in df], "o", color="tab:red", mfc="none",
                ms=8, alpha=0.6, label="simulated, φ free")
    if not ds and not df:
        _no_data(ax, "no simulated envelope")
    pd = sorted(PAPER_C_KPA)
    ax.plot(pd, [PAPER_C_KPA[d] for d in pd], "s", color="tab:gray", ms=7, mfc="none",
            label="paper DEM (88, 25, 5 kPa)")
    try:
        from .reference import read_reference
        ref = [r for r in read_reference()[0] if r["quantity"] == "c"]
    except (OSError, ValueError):
        ref = []
    if ref:
        rd = [r["delta_deg"] - 1.0 for r in ref]
        ax.errorbar(rd, [r["value"] for r in ref],
                    yerr=[[r["value"] - r["ci95_low"] for r in ref], [r["ci95_high"] - r["value"] for r in ref]],
                    fmt="P", color="tab:olive", ms=7, capsize=3, lw=1.5,
                    label="study of record (fast, 3 seeds), 95 % interval")
    ax.set_xlabel("inclination δ (°)")
    ax.set_ylabel("apparent cohesion c (kPa)")
    ax.set_xlim(-2, 47)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("Apparent cohesion vs inclination (cf. paper Fig. 15)", fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------- all of them

DESIGN_CHART = "design_chart.png"     # shown in the report's own section (analysis/design_chart.py)
FIGURES = (
    ("fig08_stress_strain.png", "Fig. 8: deviator vs ε1 per δ"),
    ("fig09_mohr_envelopes.png", "Fig. 9: Mohr circles and envelopes per δ"),
    ("fig10_contact_network.png", "Fig. 10: contact forces at the end, σ3 = 100 kPa"),
    ("fig11_mid_bag_profile.png", "Fig. 11: tension around the middle bag, ε1 ≈ 8 % and 15 %"),
    ("fig12_T_mid.png", "Fig. 12: middle-bag tension vs ε1 per σ3"),
    ("fig12b_T_each_bag.png", "tension of each bag vs ε1, σ3 = 100 kPa"),
    ("fig13_lambda_vs_strain.png", "Fig. 13: λ vs ε1 per σ3"),
    ("fig14_lambda_vs_delta.png", "Fig. 14: stabilised λ vs δ"),
    ("fig15_cohesion_vs_delta.png", "Fig. 15: apparent cohesion vs δ"),
    ("fig16_eq9_check.png", "Eq. (9) checked: the middle bag's wrapped soil against the theory, every record"),
)


def write_figures(study, outdir):
    """Write every figure of a :class:`analysis.study.Study` into ``outdir``.

    Returns (written, errors): dict file name -> path, and dict file name ->
    error message for a figure that could not be drawn (the others are still
    written).
    """
    r = study.results
    makers = {
        "fig08_stress_strain.png": lambda p: fig08_stress_strain(r, p),
        "fig09_mohr_envelopes.png": lambda p: fig09_mohr(r, study.envelopes, study.calibration, p),
        "fig10_contact_network.png": lambda p: fig10_contact_network(r, p),
        "fig11_mid_bag_profile.png": lambda p: fig11_bag_profile(r, p),
        "fig12_T_mid.png": lambda p: fig12_tension(r, p),
        "fig12b_T_each_bag.png": lambda p: fig12b_tension_each_bag(r, p),
        "fig13_lambda_vs_strain.png": lambda p: fig13_lambda(r, study.lambda_table, p),
        "fig14_lambda_vs_delta.png": lambda p: fig14_lambda_vs_delta(
            study.lambda_summary, study.cos_fit, p, study.lambda_table, study.lambda_uncertainty),
        "fig15_cohesion_vs_delta.png": lambda p: fig15_cohesion_vs_delta(
            study.envelopes, study.comparison, p, study.uncertainty, study.theory_inputs, study.calibration_phis),
        "fig16_eq9_check.png": lambda p: fig16_eq9_check(r, p),
    }
    os.makedirs(outdir, exist_ok=True)
    written, errors = {}, {}
    from . import design_chart
    makers[DESIGN_CHART] = lambda p: design_chart.figure(design_chart.chart_rows(study), p)
    for name in [n for n, _ in FIGURES] + [DESIGN_CHART]:
        try:
            written[name] = makers[name](os.path.join(outdir, name))
        except Exception as exc:  # a broken figure must not stop the report
            plt.close("all")
            errors[name] = f"{type(exc).__name__}: {exc}"
    return written, errors
