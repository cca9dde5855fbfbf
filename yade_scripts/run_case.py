"""Run one biaxial case and write its outputs (called by biaxial.py)."""
import math
import os
import sys
import time

import numpy as np

from bagmodel import contacts as ct
from bagmodel.records import git_revision, write_csv, write_json

EXIT_OK, EXIT_FAIL, EXIT_BLOWUP = 0, 1, 3


class Logger:
    """Prints timestamped lines to stdout and appends them to <out>/run.log."""

    def __init__(self, out):
        self.path = os.path.join(out, "run.log")
        self.t0 = time.time()

    def __call__(self, msg):
        line = f"[{time.time() - self.t0:8.1f} s] {msg}"
        print(line, flush=True)
        with open(self.path, "a") as fh:
            fh.write(line + "\n")


def estimate_cost(test, preset):
    """Rough steps of the whole run (growth + consolidation budget + shear)."""
    g = preset.geometry
    v = preset.numerics.loading_rate_m_per_s
    shear = preset.numerics.eps1_max * g.specimen_height_m / (v * test.dt)
    return int(preset.numerics.growth_steps + shear)


def run_case(args, preset):
    from scene import BiaxialTest, BlowUp
    from bagmodel.yade_adapter import yade_version
    from yade import O

    out = args.out
    log = Logger(out)
    for name in ("summary.json",):
        path = os.path.join(out, name)
        if os.path.exists(path):
            os.unlink(path)     # a rerun replaces the old result; never mix two runs
    test = BiaxialTest(preset, args.delta, args.sigma3, n_bags=args.bags, seed=args.seed, log=log)
    status, message, code = "complete", "", EXIT_OK
    t0 = time.time()
    try:
        test.build()
        steps_est = estimate_cost(test, preset)
        dtc, limiting = ct.critical_dt(preset)
        log(f"preset {preset.name}: dt={test.dt:.3e} s (critical {dtc:.3e} s, limited by {limiting}); "
            f"about {steps_est} steps")
        test.grow()
        test.consolidate()
        test.shear()
    except BlowUp as exc:
        status, message, code = "blowup", str(exc), EXIT_BLOWUP
        log(f"BLOW-UP: {exc}")
    wall = time.time() - t0
    R = test.records
    summary = summarise(test, preset, args, status, message, wall)
    summary["yade_version"] = yade_version()
    write_outputs(test, out, summary)
    log(f"{status}: strength {summary.get('strength_kPa')} kPa ({summary.get('failure')}), "
        f"T_mid at failure {summary.get('T_mid_at_failure_N_per_m')} N/m, "
        f"sigma3 error max {summary.get('sigma3_error_max_pct')} %, wall {wall:.0f} s, "
        f"steps {O.iter}; outputs in {out}")
    return code


def summarise(test, preset, args, status, message, wall):
    from yade import O
    R = {k: np.asarray(v, float) for k, v in test.records.items()}
    rev, dirty = git_revision()
    s = dict(delta_deg=args.delta, sigma3_kPa=args.sigma3, preset=preset.name, n_bags=args.bags,
             seed=args.seed, status=status, message=message, steps=int(O.iter),
             dt_s=getattr(test, "dt", None), wall_s=wall, git_rev=rev, git_dirty=dirty,
             threads=int(os.environ.get("OMP_NUM_THREADS", "1")),
             overrides=getattr(args, "overrides", {}), parameters=preset.as_dict(),
             phase_steps=test.phase_steps, growth_scale=getattr(test, "growth_scale", None))
    if hasattr(test, "layout"):
        L = test.layout
        s["n_bodies"] = len(O.bodies)
        s["n_discs"] = len(test.disc_ids)
        s["n_fill_discs"] = len(test.fill_ids)
        s["n_bag_particles"] = sum(len(i) for i in test.bag_particle_ids)
        s["area_fraction_bag"] = L.area_fraction_bag
        s["area_fraction_fill"] = L.area_fraction_fill
        s["specimen_width_m"], s["specimen_height_m"] = L.width, L.height
        dtc, limiting = ct.critical_dt(preset)
        s["dt_critical_s"], s["dt_limited_by"] = dtc, limiting
        s["contact_pairs_used"] = ct.pair_table(preset.contacts, preset.geometry.thickness_m)
    if R["eps1"].size:
        i, kind = test.failure()
        s["strength_kPa"] = R["deviator_kPa"][i]
        s["eps1_at_failure"] = R["eps1"][i]
        s["failure"] = kind if status == "complete" else "blowup"
        s["T_mid_at_failure_N_per_m"] = R["T_mid_N_per_m"][i]
        s["T_bags_at_failure_N_per_m"] = [R[f"T_bag{k}_N_per_m"][i] for k in range(test.n_bags)]
        s["sigma1_at_failure_kPa"] = R["sigma1_kPa"][i]
        s["sigma3_at_failure_kPa"] = R["sigma3_kPa"][i]
        s["eps_v_at_failure"] = R["eps_v"][i]
        s["broken_links_final"] = int(R["broken_links"][-1])
        s["eps1_final"] = R["eps1"][-1]
        s["inertial_number"] = R["inertial_number"][i]
        s["inertial_number_max"] = R["inertial_number"].max()
        s["unbalanced_force_at_failure"] = R["unbalanced_force"][i]
        if args.sigma3 > 0:
            err = np.maximum(np.abs(R["sigma3_left_kPa"] - args.sigma3),
                             np.abs(R["sigma3_right_kPa"] - args.sigma3)) / args.sigma3 * 100
            s["sigma3_error_max_pct"] = err[1:].max() if err.size > 1 else err.max()
            s["sigma3_mean_error_max_pct"] = (np.abs(R["sigma3_kPa"] - args.sigma3) / args.sigma3 * 100)[1:].max() \
                if err.size > 1 else None
        else:
            s["sigma3_error_max_pct"] = None
        if s["inertial_number"] is not None and s["inertial_number"] > 1e-3:
            s["warning"] = f"inertial number {s['inertial_number']:.2g} > 1e-3: not quasi-static"
    else:
        s.update(strength_kPa=None, eps1_at_failure=None, failure="blowup" if status != "complete" else None,
                 T_mid_at_failure_N_per_m=None, inertial_number=None, sigma3_error_max_pct=None)
    return s


def write_outputs(test, out, summary):
    prov = (f"preset={summary['preset']} delta_deg={summary['delta_deg']} sigma3_kPa={summary['sigma3_kPa']} "
            f"bags={summary['n_bags']} seed={summary['seed']} git_rev={summary['git_rev']} "
            f"yade={summary.get('yade_version')}")
    if test.records["step"]:
        write_csv(os.path.join(out, "series.csv"), test.records, header_comment=prov)
    if test.profiles:
        cols = {k: [] for k in ("eps1_target", "eps1", "bag", "link", "s_m", "x_m", "y_m",
                                "T_N_per_m", "intact")}
        for pr in test.profiles:
            for k in np.unique(pr["bag"]):
                m = pr["bag"] == k
                mid = pr["mid"][m]
                seg = np.hypot(*np.diff(mid, axis=0).T)
                sc = np.concatenate([[0.0], np.cumsum(seg)])
                for j in range(m.sum()):
                    cols["eps1_target"].append(pr["eps1_target"])
                    cols["eps1"].append(pr["eps1"])
                    cols["bag"].append(int(k))
                    cols["link"].append(j)
                    cols["s_m"].append(sc[j])
                    cols["x_m"].append(mid[j, 0])
                    cols["y_m"].append(mid[j, 1])
                    cols["T_N_per_m"].append(pr["tension"][m][j])
                    cols["intact"].append(int(pr["intact"][m][j]))
        write_csv(os.path.join(out, "profiles.csv"), cols, header_comment=prov)
    if hasattr(test, "layout"):
        try:
            snap = test.contact_snapshot()
            tmp = os.path.join(out, ".tmp-contacts_final.npz")
            walls = snap.pop("walls")
            np.savez_compressed(tmp, wall_names=np.array(list(walls)), wall_ids=np.array(list(walls.values())),
                                **snap)
            os.replace(tmp, os.path.join(out, "contacts_final.npz"))
        except Exception as exc:  # the snapshot is a by-product; never lose the summary for it
            summary["snapshot_error"] = str(exc)
    write_json(os.path.join(out, "summary.json"), summary)
