"""The wrapped soil's stress, against the theory's (paper Eqs. 1, 2, 5–10).

    yade -n -x yade_scripts/bag_stress.py RUN_DIR [RUN_DIR ...] [--json OUT]
    yade -n -x yade_scripts/bag_stress.py --live --delta 0 --sigma3 100 [--preset fast]
                                          [--eps1-stop 0.06] [--set KEY=VALUE] --out DIR

The first form reads finished runs (their end state); the second runs a case afresh and
probes the middle bag at every record of the shear, up to --eps1-stop, into
DIR/bag_stress_series.csv (the failure point itself, not only the end).  The live probe
also splits the middle bag's Eq. (9) residual into what the bag is given and what its
fabric adds (bagmodel.bag_stress.eq9_decomposition): the whole bag's stress from its contacts
with the outside against the applied stress ("load"), its links' membrane stress against
Eq. (7) ("fabric"), its bag particles' own stress ("ring") and what does not balance
("closure"), each averaged over the record's interval, sampled every --sample-every steps.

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
from bagmodel.bag_stress import (eq9_comparison, eq9_decomposition, love_weber_stress,  # noqa: E402
                                 membrane_stress, mobilised_friction_deg, polygon_area,
                                 principal_stresses)
from bagmodel.records import read_csv  # noqa: E402


def bag_soil_stress(ring, inner, thickness):
    """Love–Weber stress (2x2, Pa) of the discs ``inner`` (ids) over the polygon of the
    bag particles ``ring`` (ids), from the live YADE scene."""
    from yade import O
    inner = set(int(i) for i in inner)
    poly = yade_adapter.positions_xy([int(i) for i in ring])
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


def bag_boundary_stresses(ring, inner, thickness):
    """(external, ring) stresses (2x2, Pa, compression positive) of one bag in the live scene,
    over its ring polygon's area: external = −Σ (x_c − x̄) ⊗ f_c /(A t) over the contacts between
    a body of the bag (bag particle or wrapped disc) and a body outside it, f_c the force on
    the bag's body and x̄ the ring's centroid; ring = the Love–Weber stress of the bag
    particles' own contacts (bagmodel.bag_stress.eq9_decomposition)."""
    from yade import O
    ring_ids = [int(i) for i in ring]
    members = set(ring_ids) | set(int(i) for i in inner)
    ring_set = set(ring_ids)
    poly = yade_adapter.positions_xy(ring_ids)
    area = polygon_area(poly)
    centre = poly.mean(axis=0)
    ext_b, ext_f, ring_b, ring_f = [], [], [], []
    for it in O.interactions:
        if not it.isReal:
            continue
        a_in, b_in = it.id1 in members, it.id2 in members
        if not (a_in or b_in):
            continue
        F = it.phys.normalForce + it.phys.shearForce      # on id2; id1 gets −F
        cp = it.geom.contactPoint
        for b, sign, inside, other_inside in ((it.id1, -1.0, a_in, b_in), (it.id2, 1.0, b_in, a_in)):
            if not inside:
                continue
            f = (sign * F[0], sign * F[1])
            if not other_inside:
                ext_b.append((cp[0] - centre[0], cp[1] - centre[1]))
                ext_f.append(f)
            if b in ring_set:
                x = O.bodies[b].state.pos
                ring_b.append((cp[0] - x[0], cp[1] - x[1]))
                ring_f.append(f)
    z = np.zeros((0, 2))
    return (love_weber_stress(ext_b or z, ext_f or z, area, thickness),
            love_weber_stress(ring_b or z, ring_f or z, area, thickness))


def bag_membrane_stress(links, k, ring, thickness):
    """:func:`bagmodel.bag_stress.membrane_stress` of bag ``k`` of the live scene from the link
    engine's tensions of the last step (N over the thickness)."""
    off = int(sum(links.n_per_bag[:k]))
    n = links.n_per_bag[k]
    poly = yade_adapter.positions_xy([int(i) for i in ring])
    return membrane_stress(poly, links.tension[off:off + n], polygon_area(poly), thickness)


def decomposition_terms(test, k, thickness):
    """(soil, external, ring, membrane) stresses (2x2, Pa) of bag ``k`` of the live scene at
    this step: bag_soil_stress, bag_boundary_stresses and bag_membrane_stress."""
    ring, inner = test.state.bag_particle_ids[k], test.state.bag_disc_ids[k]
    ext, ring_s = bag_boundary_stresses(ring, inner, thickness)
    return (bag_soil_stress(ring, inner, thickness), ext, ring_s,
            bag_membrane_stress(test.links, k, ring, thickness))


def decomposition_row(terms, axis, B, H, T, sigma1, sigma3):
    """The middle bag's Eq. (9) residual split (bagmodel.bag_stress.eq9_decomposition) of the
    stresses ``terms`` = (soil, external, ring, membrane), 2x2 in Pa (averaged over a record's
    interval), as flat columns in kPa on the bag's axes (xi, eta, xi_eta) and as fractions of
    |Eq. (9)|."""
    soil, ext, ring_s, mem = ((m[0, 0], m[1, 1], m[0, 1]) for m in terms)
    d = eq9_decomposition(soil, ext, mem, ring_s, sigma1, sigma3, axis, T, B, H)
    row = dict(bag_axis_deg=axis)
    for term in ("soil", "eq9", "external", "applied", "membrane", "residual", "load", "fabric", "ring",
                 "closure"):
        for comp, v in zip(("xi", "eta", "xi_eta"), d[term + "_axes"]):
            row[f"{term}_{comp}_kPa"] = v / 1e3
    for term in ("residual", "load", "fabric", "ring", "closure"):
        row[f"{term}_relative"] = d[term + "_relative"]
    row["shear_given"], row["shear_soil"] = d["shear_given"], d["shear_soil"]
    return row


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
    test.stiffen()
    test.start_shear()
    g = p.geometry
    mid = 1
    rows = []
    every = max(1, min(args.sample_every, p.numerics.record_every))
    while test.state.records["eps1"][-1] < args.eps1_stop:
        # the stresses of the decomposition, averaged over the record's interval (the bag
        # particles vibrate: one step's tensors do not balance, their means do)
        acc, n_acc, done = [np.zeros((2, 2)) for _ in range(4)], 0, 0
        while done < p.numerics.record_every:
            n = min(every, p.numerics.record_every - done)
            test.run(n, "shear")
            done += n
            for a, v in zip(acc, decomposition_terms(test, mid, g.thickness_m)):
                a += v
            n_acc += 1
        test.state.shear_done += p.numerics.record_every
        test.record()
        R = test.state.records
        sig = bag_soil_stress(test.state.bag_particle_ids[mid], test.state.bag_disc_ids[mid], g.thickness_m)
        T, s1, s3 = R["T_mid_N_per_m"][-1], R["sigma1_kPa"][-1] * 1e3, R["sigma3_kPa"][-1] * 1e3
        row = dict(eps1=R["eps1"][-1], deviator_kPa=R["deviator_kPa"][-1],
                   broken_links=R["broken_links"][-1],
                   **compare_row(sig, T, g.bag_width_m, g.bag_height_m, s1, s3))
        axis = R[f"bag_axis_bag{mid}_deg"][-1]
        row["snapshot_residual_relative"] = eq9_comparison(
            (sig[0, 0], sig[1, 1], sig[0, 1]), s1, s3, axis, T, g.bag_width_m, g.bag_height_m)["relative_residual"]
        row.update(decomposition_row([a / n_acc for a in acc], axis, g.bag_width_m, g.bag_height_m, T, s1, s3))
        rows.append(row)
        print(f"eps1 {row['eps1']:.4f} q {row['deviator_kPa']:.0f} T {row['T_N_per_m']:.0f} broken "
              f"{row['broken_links']:.0f}: phi_mob {row['phi_mobilised_deg']:.1f}; Eq.9 residual "
              f"{row['residual_relative']:.2f} (one step: {row['snapshot_residual_relative']:.2f}); load "
              f"{row['load_relative']:.2f}, fabric {row['fabric_relative']:.2f}, ring {row['ring_relative']:.2f}, "
              f"closure {row['closure_relative']:.3f}; bag-axis shear given {row['shear_given']:.2f}, "
              f"in the soil {row['shear_soil']:.2f} of Eq.9's", flush=True)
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
    ap.add_argument("--sample-every", dest="sample_every", type=int, default=25,
                    help="with --live: steps between the samples averaged into each record's "
                         "Eq. (9) decomposition (default 25)")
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
