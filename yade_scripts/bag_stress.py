"""The wrapped soil's stress, against the theory's (paper Eqs. 1, 2, 5–10).

    yade -n -x yade_scripts/bag_stress.py RUN_DIR [RUN_DIR ...] [--json OUT]
    yade -n -x yade_scripts/bag_stress.py --live --delta 0 --sigma3 100 [--preset fast]
                                          [--eps1-stop 0.06] [--set KEY=VALUE] --out DIR

The first form reads finished runs (their end state); the second runs a case afresh and
probes the middle bag at every record of the shear, up to --eps1-stop, into
DIR/bag_stress_series.csv (the failure point itself, not only the end).

For each finished run folder (final.yade.gz, contacts_final.npz, series.csv,
summary.json) and each bag: the Love–Weber stress of the discs inside the bag
(bagmodel/bag_stress.py) over the area of its bag-particle polygon, its
principal values σ1s, σ3s and the friction angle they mobilise, beside what the
theory assumes at δ = 0: σ1s = σ1 + 2T/B, σ3s = σ3 + 2T/H (Eq. 1, with σ1, σ3 the
last record's wall stresses and T that bag's mean link tension), and
σ1s = K_p σ3s at failure (Eq. 2) with the fill's φ.  Prints one line per bag and
writes the numbers as JSON (default <RUN_DIR>/bag_stress.json).
"""
import argparse
import json
import os
import sys

# `yade -n -x <this file>` puts /usr/bin, not this folder, first on sys.path (and sets
# __file__ to /usr/bin/yade): put the repository root there, so bagmodel and yade_scripts import
_here = __file__ if __file__.endswith(".py") else sys.argv[0]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(_here)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

from bagmodel import yade_adapter  # noqa: E402,F401  (puts YADE on sys.path)
from bagmodel.bag_stress import (love_weber_stress, mobilised_friction_deg,  # noqa: E402
                                 polygon_area, principal_stresses)
from bagmodel.records import read_csv  # noqa: E402


def bag_soil_stress(ring, inner, thickness):
    """Love–Weber stress (2x2, Pa) of the discs ``inner`` (ids) over the polygon of the
    bag particles ``ring`` (ids), from the live YADE scene."""
    from yade import O
    inner = set(int(i) for i in inner)
    poly = np.array([(O.bodies[int(i)].state.pos[0], O.bodies[int(i)].state.pos[1]) for i in ring])
    branch, force = [], []
    for it in O.interactions:
        if not it.isReal or (it.id1 not in inner and it.id2 not in inner):
            continue
        F = it.phys.normalForce + it.phys.shearForce      # YADE's force on id2; id1 gets −F
        cp = it.geom.contactPoint
        for b, sign in ((it.id1, -1.0), (it.id2, 1.0)):
            if b in inner:
                x = O.bodies[b].state.pos
                branch.append((cp[0] - x[0], cp[1] - x[1]))
                force.append((sign * F[0], sign * F[1]))
    return love_weber_stress(branch, force, polygon_area(poly), thickness)


def compare_row(sig, T, B, H, sigma1, sigma3):
    """The wrapped soil's principal stresses beside Eq. (1)'s σ1 + 2T/B, σ3 + 2T/H (kPa)."""
    s1s, s3s, ang = principal_stresses(sig)
    return dict(sigma_xx_kPa=sig[0, 0] / 1e3, sigma_yy_kPa=sig[1, 1] / 1e3, sigma_xy_kPa=sig[0, 1] / 1e3,
                sigma1s_kPa=s1s / 1e3, sigma3s_kPa=s3s / 1e3, major_axis_from_x_deg=ang,
                phi_mobilised_deg=mobilised_friction_deg(s1s, s3s), T_N_per_m=T,
                eq1_sigma1s_kPa=(sigma1 + 2 * T / B) / 1e3, eq1_sigma3s_kPa=(sigma3 + 2 * T / H) / 1e3,
                sigma1_kPa=sigma1 / 1e3, sigma3_kPa=sigma3 / 1e3)


def live(args):
    """Run a case afresh and probe the middle bag at every shear record up to eps1_stop."""
    from bagmodel.parameters import load_preset
    from bagmodel.records import write_csv
    from yade_scripts.scene import BiaxialTest
    from yade import O
    from bagmodel.case_identity import parse_overrides
    p = load_preset(args.preset, overrides=parse_overrides(args.set))
    os.makedirs(args.out, exist_ok=True)
    test = BiaxialTest(p, args.delta, args.sigma3, n_bags=3, seed=args.seed, log=print)
    test.build()
    test.grow()
    test.consolidate()
    test.start_shear()
    g = p.geometry
    mid = 1
    rows = []
    while test.state.records["eps1"][-1] < args.eps1_stop:
        test.run(p.numerics.record_every, "shear")
        test.state.shear_done += p.numerics.record_every
        test.record()
        R = test.state.records
        sig = bag_soil_stress(test.state.bag_particle_ids[mid], test.state.bag_disc_ids[mid], g.thickness_m)
        row = dict(eps1=R["eps1"][-1], deviator_kPa=R["deviator_kPa"][-1],
                   broken_links=R["broken_links"][-1],
                   **compare_row(sig, R["T_mid_N_per_m"][-1], g.bag_width_m, g.bag_height_m,
                                 R["sigma1_kPa"][-1] * 1e3, R["sigma3_kPa"][-1] * 1e3))
        rows.append(row)
        print(f"eps1 {row['eps1']:.4f} q {row['deviator_kPa']:.0f} T {row['T_N_per_m']:.0f} broken "
              f"{row['broken_links']:.0f}: sigma1s {row['sigma1s_kPa']:.0f} (Eq.1 {row['eq1_sigma1s_kPa']:.0f}) "
              f"sigma3s {row['sigma3s_kPa']:.0f} (Eq.1 {row['eq1_sigma3s_kPa']:.0f}) phi_mob "
              f"{row['phi_mobilised_deg']:.1f}", flush=True)
    write_csv(os.path.join(args.out, "bag_stress_series.csv"), {k: [r[k] for r in rows] for k in rows[0]})
    return 0


def wrapped_soil(run_dir):
    from yade import O
    O.load(os.path.join(run_dir, "final.yade.gz"))
    snap = np.load(os.path.join(run_dir, "contacts_final.npz"), allow_pickle=False)
    with open(os.path.join(run_dir, "summary.json")) as fh:
        s = json.load(fh)
    R = read_csv(os.path.join(run_dir, "series.csv"))
    geom = s["parameters"]["geometry"]
    B, H, t = geom["bag_width_m"], geom["bag_height_m"], geom["thickness_m"]
    sigma1, sigma3 = R["sigma1_kPa"][-1] * 1e3, R["sigma3_kPa"][-1] * 1e3
    out = []
    for k in np.unique(snap["bag"][snap["bag"] >= 0]):
        ring = snap["body_id"][(snap["kind"] == "bag_particle") & (snap["bag"] == k)]
        inner = set(int(i) for i in snap["body_id"][(snap["kind"] == "bag_disc") & (snap["bag"] == k)])
        sig = bag_soil_stress(ring, inner, t)
        T = float(R[f"T_bag{int(k)}_N_per_m"][-1])
        out.append(dict(bag=int(k), eps1=float(R["eps1"][-1]), **compare_row(sig, T, B, H, sigma1, sigma3)))
    return out


def main(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x yade_scripts/bag_stress.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", help="finished run folders")
    ap.add_argument("--json", help="output file (default <run>/bag_stress.json)")
    ap.add_argument("--live", action="store_true", help="run a case afresh and probe it at every record")
    ap.add_argument("--delta", type=float, default=0.0)
    ap.add_argument("--sigma3", type=float, default=100.0)
    ap.add_argument("--preset", default="fast")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--eps1-stop", dest="eps1_stop", type=float, default=0.06)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out", default="results/bag_stress")
    args = ap.parse_args(argv)
    if args.live:
        return live(args)
    if not args.runs:
        ap.error("give finished run folders, or --live")
    for run in args.runs:
        if not os.path.exists(os.path.join(run, "final.yade.gz")):
            print(f"bag_stress.py: error: {run!r} has no final.yade.gz (not a finished run)", file=sys.stderr)
            return 2
        rows = wrapped_soil(run)
        for r in rows:
            print(f"{run} bag {r['bag']}: eps1 {r['eps1']:.3f}; sigma1s {r['sigma1s_kPa']:.0f} kPa "
                  f"(Eq. 1: {r['eq1_sigma1s_kPa']:.0f}), sigma3s {r['sigma3s_kPa']:.0f} kPa "
                  f"(Eq. 1: {r['eq1_sigma3s_kPa']:.0f}); phi mobilised {r['phi_mobilised_deg']:.1f} deg; "
                  f"T {r['T_N_per_m']:.0f} N/m; major axis {r['major_axis_from_x_deg']:.0f} deg from x")
        with open(args.json or os.path.join(run, "bag_stress.json"), "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    os._exit(code)
