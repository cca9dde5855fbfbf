"""Figures of the closed-form theory (no simulation data needed).

    /usr/bin/python3 -m analysis.theory_figures --out results/theory

writes

* ``fig04_envelopes_pq.png`` -- analogue of the paper's Fig. 4: strength
  envelopes (sigma1 - sigma3)/2 vs (sigma1 + sigma3)/2 at delta = 0, 30, 45 deg
  from the exact condition Eq. (11) (solid, via ``failure_sigma1`` over a
  range of sigma3) and the asymptote Eq. (13) (dashed); T = 30 N/m, B = 0.4 m,
  H = 0.1 m, phi = 24 deg, c_s = 0.
* ``fig15_cT_vs_delta.png`` -- c_T(delta) from Eq. (19) beside the empirical
  Eq. (4), T_v = 6400 N/m (the tension for which Eq. (17) gives the paper's
  c = 88 kPa at delta = 0), with the paper's DEM cohesions (Fig. 9) as points.
"""

from __future__ import annotations

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bagmodel import theory  # noqa: E402

B, H, PHI = 0.4, 0.1, 24.0
T_FIG4 = 30.0      # N per metre of thickness, as in the paper's Fig. 4
TV_FIG15 = 6400.0  # N/m: Eq. (17) gives 88 kPa at delta = 0
PAPER_DEM_C_KPA = {0.0: 88.0, 30.0: 25.0, 45.0: 5.0}   # paper §4.4, Fig. 9


def _upper_branch_q(p, delta, T, c_s):
    """Upper branch of the hyperbola Eq. (12) solved for q (Pa); NaN left of its vertex."""
    S = T / H + T / B
    D = T / H - T / B
    phi = np.radians(PHI)
    c2 = np.cos(np.radians(2.0 * delta))
    P = p + S + c_s / np.tan(phi)
    rad = (P * np.sin(phi)) ** 2 - D * D * (1.0 - c2 * c2)
    with np.errstate(invalid="ignore"):
        return np.where((rad >= 0.0) & (P > 0.0), D * c2 + np.sqrt(rad), np.nan)


def figure_envelopes(path, T=T_FIG4, deltas=(0.0, 30.0, 45.0), c_s=0.0, p_max=3000.0):
    """Eq. (11) exact envelopes and Eq. (13) asymptotes in the (p, q) plane, kPa axes.

    The exact envelope is the largest root of Eq. (11) (``failure_sigma1``)
    over a range of sigma3; the range includes negative (tensile) sigma3 only
    so that the curve q(p) is traced down to small p -- the envelope is a
    property of Eq. (11), not of the stress path.  The largest root covers
    the upper branch where its slope dq/dp <= 1; the short steeper part next
    to the vertex (reached by the smaller root) is drawn thin, from Eq. (12).
    """
    sigma3 = np.linspace(-2000.0, p_max, 5001)           # Pa
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=150)
    colors = ["tab:blue", "tab:orange", "tab:green"]
    qmax = 0.0
    for delta, col in zip(deltas, colors):
        s1 = theory.failure_sigma1(sigma3, delta, T, B, H, PHI, c_s)
        ok = np.isfinite(s1) & (s1 >= sigma3)
        p = 0.5 * (s1[ok] + sigma3[ok])
        q = 0.5 * (s1[ok] - sigma3[ok])
        keep = (p >= 0.0) & (p <= p_max)
        p, q = p[keep], q[keep]
        qmax = max(qmax, q.max())
        ax.plot(p / 1e3, q / 1e3, color=col, lw=2.0)
        ph = np.linspace(0.0, p_max, 3001)
        ax.plot(ph / 1e3, _upper_branch_q(ph, delta, T, c_s) / 1e3, color=col, lw=0.8)
        pa = np.linspace(0.0, p_max, 50)
        qa = theory.asymptote_q(pa, delta, T, B, H, PHI, c_s)
        ax.plot(pa / 1e3, qa / 1e3, color=col, lw=1.2, ls="--")
        ax.plot([], [], color=col, lw=6, label=rf"$\delta$ = {delta:g}°")
    ax.plot([], [], color="k", lw=2.0, label="exact, Eq. (11) (largest root)")
    ax.plot([], [], color="k", lw=0.8, label="Eq. (12), whole upper branch")
    ax.plot([], [], color="k", lw=1.2, ls="--", label="asymptote, Eq. (13)")
    ax.set_xlim(0.0, p_max / 1e3)
    ax.set_ylim(0.0, 1.45 * qmax / 1e3)
    ax.set_xlabel(r"$(\sigma_1+\sigma_3)/2$ (kPa)")
    ax.set_ylabel(r"$(\sigma_1-\sigma_3)/2$ (kPa)")
    ax.set_title(rf"Strength envelopes, T = {T:g} N/m, B = {B:g} m, H = {H:g} m, "
                 rf"$\varphi_s$ = {PHI:g}°, $c_s$ = {c_s:g}", fontsize=9)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="upper left", ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def figure_cohesion(path, T_v=TV_FIG15):
    """c_T(delta): Eq. (19) vs Eq. (4) (and Eq. 14 with no tension reduction), kPa."""
    delta = np.linspace(0.0, 90.0, 361)
    c19 = theory.apparent_cohesion_inclined(delta, T_v, B, H, PHI) / 1e3
    c4 = theory.apparent_cohesion_empirical(delta, T_v, B, H, PHI) / 1e3
    c14 = theory.apparent_cohesion(delta, T_v, B, H, PHI) / 1e3
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=150)
    ax.plot(delta, c19, color="tab:red", lw=1.8,
            label=r"Eq. (19): Eq. (14) with $T=\lambda T_v$, $\lambda=\cos 2\delta$")
    ax.plot(delta, c4, color="tab:blue", lw=1.8, ls="--",
            label=r"Eq. (4): $c_T(0)\cos 2\delta$ (empirical)")
    ax.plot(delta, c14, color="0.4", lw=1.0, ls=":",
            label=r"Eq. (14) with $T=T_v$ (no reduction)")
    dd = np.array(sorted(PAPER_DEM_C_KPA))
    ax.plot(dd, [PAPER_DEM_C_KPA[d] for d in dd], "ks", ms=5, clip_on=False,
            zorder=5, label="paper's DEM fits (Fig. 9)")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.axvline(45.0, color="k", lw=0.4, ls="-.", alpha=0.5)
    ax.set_xlim(0.0, 90.0)
    ax.set_xticks(np.arange(0, 91, 15))
    ax.set_xlabel(r"inclination $\delta$ (°)")
    ax.set_ylabel(r"apparent cohesion $c_T$ (kPa)")
    ax.set_title(rf"$T_v$ = {T_v:g} N/m (Eq. 17: $c_T$(0) = "
                 rf"{theory.apparent_cohesion_vertical_eq17(T_v, B, H, PHI) / 1e3:.0f} kPa), B = {B:g} m, H = {H:g} m, "
                 rf"$\varphi_s$ = {PHI:g}°", fontsize=9)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.theory_figures",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("results", "theory"),
                    help="output directory (default results/theory)")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    paths = [
        figure_envelopes(os.path.join(args.out, "fig04_envelopes_pq.png")),
        figure_cohesion(os.path.join(args.out, "fig15_cT_vs_delta.png")),
    ]
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
