"""The interface's φ_i over normal stresses: the envelope of the interface shear tests.

    /usr/bin/python3 -m analysis.interface_phi results/fast/interface [--json out.json]

Reads every ``interface_s<σn>_seed<N>/summary.json`` under the folder (finished runs of
yade_scripts/interface_shear.py; others are listed and left out) and gives, for the peak and
for the sliding state, each run's τ/σn and φ_i, and the Mohr–Coulomb envelope of the runs,

    τ = c_i + σn tan φ_i          (least squares over the runs' (σn, τ), kPa),

beside the envelope through the origin (c_i = 0: tan φ_i = Σ τ σn / Σ σn²), which is what
the slip closed form (bagmodel.theory.slip_deviator) takes by default.  Writes
``interface_phi.json`` in the folder (or --json) and prints one table.
"""
from __future__ import annotations

import argparse
import glob
import json
import math
import os
import sys

import numpy as np


def read_runs(folder):
    """(runs, left_out): finished interface shear summaries under ``folder`` (dicts), and
    [(folder, why)] of the others."""
    runs, left = [], []
    for path in sorted(glob.glob(os.path.join(folder, "**", "summary.json"), recursive=True)):
        try:
            with open(path) as fh:
                s = json.load(fh)
        except (OSError, ValueError) as exc:
            left.append((os.path.dirname(path), f"unreadable summary ({exc})"))
            continue
        if s.get("kind") != "interface_shear":
            continue
        if s.get("status") != "complete":
            left.append((os.path.dirname(path), f"status {s.get('status')}"))
            continue
        if "tau_over_sigma_n_sliding" not in s:
            left.append((os.path.dirname(path), s.get("friction_angles_error", "no friction angles")))
            continue
        s["folder"] = os.path.dirname(path)
        runs.append(s)
    return runs, left


def envelope(sigma_n, tau):
    """Mohr–Coulomb envelopes of points (σn, τ) (any one stress unit): dict(c_i, phi_i_deg) of
    the least-squares line τ = c_i + σn tan φ_i (None for fewer than two distinct σn), and
    phi_i_origin_deg of the line through the origin."""
    s = np.asarray(sigma_n, float)
    t = np.asarray(tau, float)
    if s.shape != t.shape or s.size == 0:
        raise ValueError("sigma_n and tau must be non-empty and of one length")
    origin = math.degrees(math.atan(float(np.sum(t * s) / np.sum(s * s))))
    out = dict(phi_i_origin_deg=origin, c_i=None, phi_i_deg=None, n=int(s.size))
    if np.unique(s).size >= 2:
        slope, intercept = np.polyfit(s, t, 1)
        out.update(c_i=float(intercept), phi_i_deg=math.degrees(math.atan(float(slope))))
    return out


def summarise(runs):
    """Per state ("peak", "sliding"): the envelope over the runs in kPa (c_i_kPa), and the
    mean φ_i of the runs; plus each run's row."""
    rows = [dict(sigma_n_kPa=r["sigma_n_kPa"], seed=r["seed"], phi_i_peak_deg=r["phi_i_peak_deg"],
                 phi_i_sliding_deg=r["phi_i_sliding_deg"],
                 fabric_share_of_normal_sliding=r.get("fabric_share_of_normal_sliding"),
                 push_over_shear_sliding=r.get("push_over_shear_sliding"),
                 inertial_number=r.get("inertial_number"), folder=r["folder"]) for r in runs]
    out = dict(runs=rows)
    for state in ("peak", "sliding"):
        sn = np.array([r["sigma_n_kPa"] for r in runs])          # the σn the top wall holds
        ratio = np.array([r[f"tau_over_sigma_n_{state}"] for r in runs])
        env = envelope(sn, ratio * sn)
        env["c_i_kPa"] = env.pop("c_i")
        env["phi_i_mean_deg"] = float(np.mean([r[f"phi_i_{state}_deg"] for r in runs]))
        out[state] = env
    return out


def phi_i_of_study(root, state="sliding"):
    """The interface's φ_i (degrees) for the runs under ``root`` (results/<preset>): the
    envelope through the origin of the interface shear tests in ``<root>/interface`` (the
    pair values of Table 1), in ``state`` ("sliding" or "peak"), or None when there are none."""
    folder = os.path.join(root, "interface")
    if not os.path.isdir(folder):
        return None
    runs, _ = read_runs(folder)
    if not runs:
        return None
    return float(summarise(runs)[state]["phi_i_origin_deg"])


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.interface_phi", description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", help="a folder holding interface_s<σn>_seed<N> runs")
    ap.add_argument("--json", default=None, help="where to write the result (default <folder>/interface_phi.json)")
    a = ap.parse_args(argv)
    if not os.path.isdir(a.folder):
        print(f"interface_phi: error: {a.folder!r} is not a folder", file=sys.stderr)
        return 2
    runs, left = read_runs(a.folder)
    for f, why in left:
        print(f"left out: {f}: {why}")
    if not runs:
        print(f"interface_phi: error: no finished interface shear run under {a.folder!r}", file=sys.stderr)
        return 1
    res = summarise(runs)
    res["left_out"] = [dict(folder=f, why=w) for f, w in left]
    path = a.json or os.path.join(a.folder, "interface_phi.json")
    with open(path, "w") as fh:
        json.dump(res, fh, indent=1, sort_keys=True)
    print("| σn (kPa) | seed | φ_i peak (°) | φ_i sliding (°) | fabric share of N | push / shear |")
    print("|---|---|---|---|---|---|")
    for r in sorted(res["runs"], key=lambda r: (r["sigma_n_kPa"], r["seed"])):
        fab = r["fabric_share_of_normal_sliding"]
        push = r["push_over_shear_sliding"]
        print(f"| {r['sigma_n_kPa']:g} | {r['seed']} | {r['phi_i_peak_deg']:.1f} | {r['phi_i_sliding_deg']:.1f} | "
              f"{'-' if fab is None else f'{fab:.2f}'} | {'-' if push is None else f'{push:.2f}'} |")
    for state in ("peak", "sliding"):
        e = res[state]
        fit = "" if e["phi_i_deg"] is None else f"; τ = {e['c_i_kPa']:.1f} kPa + σn tan {e['phi_i_deg']:.1f}°"
        print(f"{state}: φ_i through the origin {e['phi_i_origin_deg']:.1f}°, mean of runs {e['phi_i_mean_deg']:.1f}°{fit}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
