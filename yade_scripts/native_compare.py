"""Accuracy cost of the native (WirePM) bag links: the same shear from the same state.

    yade -n -x yade_scripts/native_compare.py [--preset tiny] [--delta 0] [--sigma3 100]
                                              [--out results/bench]

Prepares one case (build, grow, consolidate with the Python link engine, start_shear),
saves that state, then shears it to the end once per variant (see shear_from): the
Python link engine (the reference law), the same with a 1e-9 m perturbation (the
chaotic spread), the Python engine without dashpot, and native WirePM links
(yade_scripts/native_links.py; a NativeLinkMonitor measures their tensions every step
so that T is the same interval mean as with the Python engine).  Writes
<out>/native_vs_python_<preset>_d<delta>_s<sigma3>.json: strength, ε1 and T_mid at
failure, failure kind, mean deviator and T_mid over ε1 in WINDOW, broken links and wall
time of each, differences from the Python engine, and the (ε1, deviator, T_mid) series.
"""
import argparse
import copy
import os
import sys
import time

# `yade -n -x <this file>` puts /usr/bin, not this folder, first on sys.path (and sets
# __file__ to /usr/bin/yade): put the repository root there, so bagmodel and yade_scripts import
_here = __file__ if __file__.endswith(".py") else sys.argv[0]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(_here)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402


VARIANTS = ("python", "python_perturbed", "python_eta0", "native")
WINDOW = (0.05, 0.15)      # ε1 window of the smoothed comparison (mean deviator, mean T_mid)


def shear_from(test, path, state, variant):
    """Shear the saved state to the end with one link variant:

    python            the Python engine (the reference law)
    python_perturbed  the same, one disc moved by 1e-9 m first: the spread that the
                      chaotic dynamics alone gives (any change of law is at least this)
    python_eta0       the Python engine without the link dashpot (η = 0): separates the
                      dashpot's share of the native difference from the contact's
    native            WirePM links (no dashpot, no contact between linked neighbours)
    """
    from yade import O, Vector3
    from bagmodel import yade_adapter as ya
    from yade_scripts import native_links as nl
    from bagmodel.strength import failure_state
    O.load(path)
    test.restore_state(copy.deepcopy(state))
    if variant == "python_perturbed":
        b = O.bodies[test.state.disc_ids[len(test.state.disc_ids) // 2]]
        b.state.pos = b.state.pos + Vector3(1e-9, 0.0, 0.0)
    elif variant == "python_eta0":
        test.links.eta = 0.0
    elif variant == "native":
        links = test.links
        nl.install(links, kill_engine=False)     # the PyRunner stays: it runs the monitor
        mon = nl.NativeLinkMonitor.from_links(links)
        mon.attach()
        ya.register("bag_links", mon)
        test.links = mon
    t0 = time.time()
    test.shear()
    wall = time.time() - t0
    R = {k: np.asarray(v, float) for k, v in test.state.records.items()}
    f = failure_state(R)                      # the quasi-static failure point (bagmodel/strength.py)
    w = (R["eps1"] >= WINDOW[0]) & (R["eps1"] <= WINDOW[1])
    return dict(strength_kPa=f["strength_kPa"], eps1_at_failure=f["eps1_at_failure"], failure=f["failure"],
                strength_peak_raw_kPa=f["strength_peak_raw_kPa"],
                mean_deviator_window_kPa=R["deviator_kPa"][w].mean(),
                mean_T_mid_window_N_per_m=R["T_mid_N_per_m"][w].mean(),
                T_mid_at_failure_N_per_m=f["T_mid_at_failure_N_per_m"],
                T_bags_at_failure_N_per_m=f["T_bags_at_failure_N_per_m"],
                broken_links_final=int(R["broken_links"][-1]), shear_wall_s=wall,
                shear_steps=int(test.state.shear_done),
                series=dict(eps1=R["eps1"], deviator_kPa=R["deviator_kPa"], broken_links=R["broken_links"],
                            T_mid_N_per_m=R["T_mid_N_per_m"]))


def at(series, eps):
    e = np.asarray(series["eps1"])
    return {k: float(np.interp(eps, e, np.asarray(v))) for k, v in series.items() if k != "eps1"}


def main(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x yade_scripts/native_compare.py")
    ap.add_argument("--preset", default="tiny")
    ap.add_argument("--delta", type=float, default=0.0)
    ap.add_argument("--sigma3", type=float, default=100.0)
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "bench"))
    ap.add_argument("--variants", default=",".join(VARIANTS),
                    help="comma-separated subset of " + ",".join(VARIANTS) + " (python is always run)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override one key of the preset, as for biaxial.py (repeatable)")
    ap.add_argument("--no-docs", dest="docs", action="store_false",
                    help="do not rewrite docs/benchmarks.md")
    args = ap.parse_args(argv)
    args.variants = ["python"] + [v for v in args.variants.split(",") if v and v != "python"]
    bad = [v for v in args.variants if v not in VARIANTS]
    if bad:
        ap.error(f"unknown variants {bad}")
    from yade_scripts.bench import machine_info
    from yade_scripts.bench_scenes import prepare
    from bagmodel.case_identity import CaseInputError, parse_overrides
    from bagmodel.parameters import ParameterError, load_preset
    try:
        overrides = parse_overrides(args.set)
        load_preset(args.preset, overrides=overrides)      # bad keys or values: one line, exit 2
    except (CaseInputError, ParameterError) as exc:
        print(f"native_compare.py: error: {exc}", file=sys.stderr)
        return 2
    from bagmodel.records import git_revision, write_json
    from bagmodel.yade_adapter import yade_version
    t_start = time.time()

    def log(msg):
        print(f"[compare {time.time() - t_start:7.1f} s] {msg}", flush=True)

    test, path, state, prep_s = prepare(args.preset, args.delta, args.sigma3, overrides, log)
    res = dict(preset=args.preset, overrides=overrides, parameters=test.p.as_dict(),
               delta_deg=args.delta, sigma3_kPa=args.sigma3, prep_wall_s=prep_s,
               window_eps1=WINDOW, variants=list(args.variants))
    for name in args.variants:
        log(f"shear with the {name} links")
        res[name] = shear_from(test, path, state, name)
        r = res[name]
        log(f"{name}: strength {r['strength_kPa']:.2f} kPa at eps1 {r['eps1_at_failure']:.4f} "
            f"({r['failure']}), T_mid {r['T_mid_at_failure_N_per_m']:.1f} N/m, mean deviator "
            f"{r['mean_deviator_window_kPa']:.1f} kPa and T_mid {r['mean_T_mid_window_N_per_m']:.1f} N/m "
            f"over eps1 {WINDOW}, broken {r['broken_links_final']}, shear {r['shear_wall_s']:.0f} s")
    p = res["python"]

    def diff(n):
        out = {}
        for k in ("strength_kPa", "T_mid_at_failure_N_per_m", "mean_deviator_window_kPa",
                  "mean_T_mid_window_N_per_m"):
            out[k] = n[k] - p[k]
            out[k.replace("_kPa", "").replace("_N_per_m", "") + "_pct"] = \
                100 * (n[k] - p[k]) / p[k] if p[k] else None
        out["eps1_at_failure"] = n["eps1_at_failure"] - p["eps1_at_failure"]
        return out
    res["difference_vs_python"] = {v: diff(res[v]) for v in args.variants if v != "python"}
    res["at_strain"] = {f"{e:.2f}": {v: at(res[v]["series"], e) for v in args.variants}
                        for e in (0.02, 0.04, 0.08, 0.15)}
    rev, dirty = git_revision()
    res.update(yade_version=yade_version(), git_rev=rev, git_dirty=dirty, machine=machine_info(),
               command=" ".join(["yade -n -x yade_scripts/native_compare.py"] + argv))
    out = os.path.join(args.out, f"native_vs_python_{args.preset}_d{args.delta:g}_s{args.sigma3:g}.json")
    write_json(out, res)
    for v, d in res["difference_vs_python"].items():
        log(f"{v} - python: strength {d['strength_kPa']:+.2f} kPa ({d['strength_pct']:+.2f} %), "
            f"T_mid at failure {d['T_mid_at_failure_N_per_m']:+.1f} N/m ({d['T_mid_at_failure_pct']:+.1f} %), "
            f"window means: deviator {d['mean_deviator_window_pct']:+.1f} %, T_mid {d['mean_T_mid_window_pct']:+.1f} %")
    log(f"wrote {out}")
    cost = os.path.join(args.out, "step_cost.json")
    if args.docs and os.path.exists(cost):
        import json
        from yade_scripts import bench_doc
        with open(cost) as fh:
            by_preset = json.load(fh).get("by_preset", {})
        log(f"wrote {bench_doc.write(os.path.join(ROOT, 'docs', 'benchmarks.md'), by_preset, args.out)}")
    os.unlink(path)
    os.rmdir(os.path.dirname(path))
    return 0


if __name__ == "__main__":
    try:
        code = main(sys.argv[1:])
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        import traceback
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
