"""Cost of the bag links per time step, side by side in one run (docs/benchmarks.md).

    yade -n -x yade_scripts/bench.py [--preset fast|paper-counts] [--chunk N] [--rounds R]
                                     [--out results/bench]

This file measures the steps; the scenes it times are built by
yade_scripts/bench_scenes.py: the full three-bag scene of one case, prepared once,
saved, and loaded into one YADE scene per variant (nolinks, python_reference, python,
native; the variants are described there).

After a warm-up, the variants take turns: R rounds, each running N shear steps of
every variant (order rotated each round) with O.timingEnabled, so that all variants
see the same slowly varying load of a shared machine.  The step time of a turn is the
sum of the engines' execTime per step; medians over the turns are reported (wall and
CPU times of the turns are kept too), with the link engine's share of the step, the
Python engine's pieces timed alone, the cost of O.run against O.step loops and the
ratios between the variants.  Writes <out>/step_cost.json (this run at top
level, the latest run of every preset under "by_preset") and regenerates
docs/benchmarks.md from the measured numbers.
"""
import argparse
import datetime
import json
import os
import platform
import statistics
import sys
import time
import timeit

# `yade -n -x <this file>` puts /usr/bin, not this folder, first on sys.path (and sets
# __file__ to /usr/bin/yade): put the repository root there, so bagmodel and yade_scripts import
_here = __file__ if __file__.endswith(".py") else sys.argv[0]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(_here)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

from yade_scripts.bench_scenes import PREP_OVERRIDES, VARIANTS, Scenes, prepare  # noqa: E402

DEFAULTS = {"paper": dict(chunk=100, rounds=12, warmup=50),
            "paper-counts": dict(chunk=100, rounds=16, warmup=50)}
CHUNK, ROUNDS, WARMUP = 250, 16, 100


def finish(code):
    """Flush the output and leave the process with ``code`` at once (YADE's exit can hang)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def machine_info():
    """The machine the steps ran on: CPU model, cores (all and available), platform, Python,
    numpy, OMP_NUM_THREADS and the load average (1, 5, 15 min) now."""
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return dict(cpu_model=model, nproc=os.cpu_count(),
                nproc_available=len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
                platform=platform.platform(), python=platform.python_version(),
                numpy=np.__version__, omp_num_threads=os.environ.get("OMP_NUM_THREADS"),
                loadavg_1_5_15=load)


def engine_times(O):
    """{name: ns} of the scene's engines so far (label, else class name; the Python
    engines that share a PyRunner each under its own label): bagmodel.yade_adapter.engine_clock."""
    from bagmodel import yade_adapter as ya
    return ya.engine_clock()


def time_chunk(steps):
    """Run ``steps`` steps of the current scene.

    Returns (step ms, wall ms, CPU ms, {engine: ms}), all per step.  The step time is the
    sum of the engines' execTime (YADE's own clock, O.timingEnabled): O.run(n, True)
    returns on YADE's 40 ms polling grid, too coarse a wall clock for turns of ~1 s."""
    from yade import O
    before = engine_times(O)
    c0 = time.process_time()
    t0 = time.perf_counter()
    O.run(steps, True)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    after = engine_times(O)
    per_engine = {k: (after[k] - before.get(k, 0)) / 1e6 / steps for k in after}
    return sum(per_engine.values()), wall / steps * 1e3, cpu / steps * 1e3, per_engine


def engine_breakdown(links, number=200):
    """Where the Python engine's time goes: its pieces timed alone on the current state (us).

    ``links`` is the BagLinks of the current scene; its state is restored afterwards and
    the forces it adds are reset (the next step's ForceResetter would do so anyway)."""
    from yade import O
    from bagmodel.links import link_forces
    st = links.state()
    out = {}
    pos = links.read()
    vel = (pos - links.prev_pos) / O.dt

    def t(f):
        return min(timeit.repeat(f, number=number, repeat=5)) / number * 1e6

    # reference (8dd0d29): component reads, kernel, addF of every particle with a tuple
    out["reference"] = dict(
        read_us=t(lambda: np.array([(p[0], p[1]) for p in [s.pos for s in links._states]])),
        law_us=t(lambda: link_forces(pos, vel, links.first, links.second, links.rest, links.k,
                                     links.eta, links.strength, links.intact.copy())))
    _, force, _ = link_forces(pos, vel, links.first, links.second, links.rest, links.k, links.eta,
                              links.strength, links.intact.copy())
    addF = O.forces.addF
    fl = force.tolist()

    def apply_ref():
        for i, f in zip(links._ids_list, fl):
            addF(i, (f[0], f[1], 0.0))
    out["reference"]["addF_us"] = t(apply_ref)
    out["optimised"] = dict(read_us=t(links.read), law_us=t(lambda: links.forces(pos, vel)))
    links.restore(st)
    _, fx, fy, _ = links.forces(pos, vel)
    links.restore(st)
    out["optimised"]["addF_us"] = t(lambda: links._add_forces(fx, fy))
    out["optimised"]["particles_with_force"] = int(((fx != 0) | (fy != 0)).sum())
    out["n_bag_particles"] = len(links.ids)
    out["taut_links"] = int((links.tension > 0).sum())
    for k in ("reference", "optimised"):
        out[k]["total_us"] = sum(v for n, v in out[k].items() if n.endswith("_us"))
    links.restore(st)
    O.forces.reset()
    return out


def run_call_overhead(repeats=20):
    """Wall time (ms) of advancing a scene with only a ForceResetter by n steps, one
    ``O.run(n, True)`` call against n ``O.step()`` calls, for n = 11 and 200 (the
    sizes of a growth sample and of a record interval of the small presets), each the
    mean of ``repeats`` calls.  O.run returns on YADE's 40 ms polling grid; this is
    why BiaxialTest.run loops O.step().  Resets the current scene."""
    from yade import O
    from yade.wrapper import ForceResetter
    O.reset()
    O.engines = [ForceResetter()]
    out = {}
    for n in (11, 200):
        t0 = time.perf_counter()
        for _ in range(repeats):
            O.run(n, True)
        t_run = (time.perf_counter() - t0) / repeats
        t0 = time.perf_counter()
        for _ in range(repeats):
            for _ in range(n):
                O.step()
        t_step = (time.perf_counter() - t0) / repeats
        out[str(n)] = dict(o_run_ms=t_run * 1e3, o_step_loop_ms=t_step * 1e3)
    O.reset()
    return out


def ratio(med, a, b):
    """med[a] / med[b], or None when either variant was not timed."""
    return med[a] / med[b] if a in med and b in med else None


def median_dict(dicts):
    """Key by key median of dicts with the same keys (the engine breakdowns of the turns)."""
    keys = dicts[0].keys()
    return {k: statistics.median(d[k] for d in dicts) for k in keys}


def run(args):
    """Prepare the scenes, time the variants turn by turn, write step_cost.json (and
    docs/benchmarks.md unless --no-docs); returns the exit status."""
    from bagmodel.records import git_revision, write_json
    from bagmodel.yade_adapter import yade_version
    from yade import O
    t_start = time.time()

    def log(msg):
        print(f"[bench {time.time() - t_start:7.1f} s] {msg}", flush=True)

    preset_name, overrides = args.preset, {}
    overrides = dict(overrides)
    overrides.update(PREP_OVERRIDES.get(args.preset, {}))
    overrides.update(args.overrides)
    if args.preset == "paper":
        log("warning: the paper preset (dt = 5e-7 s) cannot be consolidated within a benchmark; "
            f"its preparation is capped ({PREP_OVERRIDES['paper']}) and the state is loose (few "
            "contacts): use --preset paper-counts for the paper's particle counts in a dense state")
    d = DEFAULTS.get(args.preset, {})
    chunk = args.chunk or d.get("chunk", CHUNK)
    rounds = args.rounds or d.get("rounds", ROUNDS)
    warmup = args.warmup if args.warmup is not None else d.get("warmup", WARMUP)
    machine_start = machine_info()
    overhead = run_call_overhead()
    log("advancing n steps: " + ", ".join(f"n={n}: O.run {v['o_run_ms']:.2f} ms, O.step loop "
                                           f"{v['o_step_loop_ms']:.3f} ms" for n, v in overhead.items()))
    test, path, state, prep_s = prepare(preset_name, args.delta, args.sigma3, overrides, log)
    n_links = len(test.links.rest)
    log(f"state saved after {prep_s:.0f} s of preparation ({O.iter} steps); loading it into "
        f"{len(args.variants)} scenes: {', '.join(args.variants)}")
    scenes = Scenes(test.p, args.delta, args.sigma3, path, state, args.variants, log)
    O.timingEnabled = True
    for v in args.variants:
        scenes.activate(v)
        O.run(warmup, True)
    log(f"timing {rounds} rounds x {chunk} steps of each variant")
    samples = {v: [] for v in args.variants}
    wall_samples = {v: [] for v in args.variants}
    cpu_samples = {v: [] for v in args.variants}
    engines = {v: [] for v in args.variants}
    nv = len(args.variants)
    for r in range(rounds):
        order = list(args.variants[r % nv:]) + list(args.variants[:r % nv])
        for v in order:
            scenes.activate(v)
            ms, wall_ms, cpu_ms, per_engine = time_chunk(chunk)
            samples[v].append(ms)
            wall_samples[v].append(wall_ms)
            cpu_samples[v].append(cpu_ms)
            engines[v].append(per_engine)
        log(f"round {r + 1}/{rounds}: " + ", ".join(f"{v} {samples[v][-1]:.3f}" for v in args.variants)
            + " ms/step")
    O.timingEnabled = False
    n_real, final = {}, {}
    for v in args.variants:
        t = scenes.activate(v)
        n_real[v] = sum(1 for i in O.interactions if i.isReal)
        final[v] = (np.array([tuple(b.state.pos) + tuple(b.state.vel) for b in O.bodies]),
                    t.links.tension_sum.copy(), O.iter)
    # end-to-end exactness: the optimised and the reference engine ran the same steps from
    # the same state; every body's position and velocity must be equal
    same = None
    if {"python", "python_reference"} <= set(final):
        a, b = final["python"], final["python_reference"]
        same = bool(a[2] == b[2] and np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]))
        log(f"python and python_reference after {a[2]} steps: "
            + ("identical positions, velocities and tension sums" if same else "DIFFERENT states"))
    med = {v: statistics.median(x) for v, x in samples.items()}
    cpu_med = {v: statistics.median(x) for v, x in cpu_samples.items()}
    wall_tot = {v: statistics.fmean(x) for v, x in wall_samples.items()}
    mean = {v: statistics.fmean(x) for v, x in samples.items()}
    breakdown = {v: median_dict(engines[v]) for v in args.variants}
    paired = ([a / b for a, b in zip(samples["python"], samples["native"])]
              if {"python", "native"} <= set(samples) else [])
    pieces = None
    if "python" in args.variants:
        log("timing the Python engine's pieces")
        pieces = engine_breakdown(scenes.activate("python").links)
    n_bodies = len(O.bodies)
    rev, dirty = git_revision()
    share = {v: breakdown[v].get("bagLinkEngine", 0.0) / med[v] for v in med}
    res = dict(
        preset=args.preset, preset_used=preset_name, delta_deg=args.delta, sigma3_kPa=args.sigma3,
        steps=chunk * rounds, chunk_steps=chunk, rounds=rounds, warmup_steps=warmup, dt_s=test.state.dt,
        prep_overrides=overrides, prep_wall_s=prep_s,
        n_bodies=n_bodies, n_links=n_links, n_bag_particles=len(test.links.ids),
        n_discs=len(test.state.disc_ids), real_interactions=n_real,
        ms_per_step_definition="sum over engines of execTime per step (O.timingEnabled), median of the turns",
        ms_per_step=med, ms_per_step_samples=samples, ms_per_step_mean=mean,
        wall_ms_per_step_mean=wall_tot, wall_ms_per_step_samples=wall_samples,
        wall_ratio_python_vs_native=ratio(wall_tot, "python", "native"),
        cpu_ms_per_step=cpu_med, cpu_ms_per_step_samples=cpu_samples,
        ratio_python_vs_native=ratio(med, "python", "native"),
        ratio_python_vs_nolinks=ratio(med, "python", "nolinks"),
        ratio_python_reference_vs_native=ratio(med, "python_reference", "native"),
        ratio_python_reference_vs_nolinks=ratio(med, "python_reference", "nolinks"),
        cpu_ratio_python_vs_native=ratio(cpu_med, "python", "native"),
        cpu_ratio_python_vs_nolinks=ratio(cpu_med, "python", "nolinks"),
        cpu_ratio_python_reference_vs_native=ratio(cpu_med, "python_reference", "native"),
        mean_ratio_python_vs_native=ratio(mean, "python", "native"),
        round_ratio_python_vs_native=paired,
        median_round_ratio_python_vs_native=statistics.median(paired) if paired else None,
        engine_share=share,
        ratio_python_vs_python_without_engine=(
            med["python"] / (med["python"] - breakdown["python"]["bagLinkEngine"])
            if "python" in med else None),
        breakdown_ms_per_step=breakdown, python_engine_pieces_us=pieces, run_call_overhead_ms=overhead,
        python_identical_to_reference=same,
        machine=machine_start, loadavg_end=machine_info()["loadavg_1_5_15"],
        yade_version=yade_version(), git_rev=rev, git_dirty=dirty,
        date=datetime.datetime.now().isoformat(timespec="seconds"),
        wall_s=time.time() - t_start,
        command=" ".join(["yade -n -x yade_scripts/bench.py"] + sys.argv[1:]))
    os.makedirs(args.out, exist_ok=True)
    out = os.path.join(args.out, "step_cost.json")
    try:
        with open(out) as fh:
            by_preset = json.load(fh).get("by_preset", {})
    except (OSError, ValueError):
        by_preset = {}
    by_preset[args.preset] = {k: v for k, v in res.items() if k != "by_preset"}
    res["by_preset"] = by_preset
    write_json(out, res)
    log(f"wrote {out}")
    for v in args.variants:
        log(f"{v:17s} median {med[v]:.3f} ms/step (cpu {cpu_med[v]:.3f}, mean {mean[v]:.3f}); "
            f"link engine {100 * share[v]:.0f} % of the step")
    for k in ("ratio_python_vs_native", "cpu_ratio_python_vs_native", "median_round_ratio_python_vs_native",
              "mean_ratio_python_vs_native", "ratio_python_vs_nolinks",
              "ratio_python_vs_python_without_engine", "ratio_python_reference_vs_native",
              "ratio_python_reference_vs_nolinks"):
        if res.get(k) is not None:
            log(f"{k} = {res[k]:.3f}")
    if args.docs:
        from yade_scripts import bench_doc
        path_doc = bench_doc.write(os.path.join(ROOT, "docs", "benchmarks.md"), by_preset, args.out)
        log(f"wrote {path_doc}")
    os.unlink(path)
    os.rmdir(os.path.dirname(path))
    return 0


def main(argv):
    """The command line (module docstring): parse ``argv``, then :func:`run`."""
    ap = argparse.ArgumentParser(prog="yade -n -x yade_scripts/bench.py",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="fast",
                    help="preset of the scene (default fast); paper-counts: the paper's particle "
                         "counts with fast's numerics (size_scale=1), the paper's scene size")
    ap.add_argument("--chunk", type=int, default=None,
                    help=f"shear steps per turn of a variant (default {CHUNK}; paper 100)")
    ap.add_argument("--rounds", type=int, default=None,
                    help=f"rounds of turns (default {ROUNDS}; paper 12): medians reported")
    ap.add_argument("--warmup", type=int, default=None,
                    help=f"untimed steps of each scene after loading (default {WARMUP}; paper 50)")
    ap.add_argument("--delta", type=float, default=0.0, help="bag inclination of the case (default 0)")
    ap.add_argument("--sigma3", type=float, default=100.0, help="confining stress, kPa (default 100)")
    ap.add_argument("--variants", default=",".join(VARIANTS),
                    help="comma-separated subset of " + ",".join(VARIANTS))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a preset key for the preparation (e.g. consolidation_max_steps=5000)")
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "bench"), help="output folder")
    ap.add_argument("--no-docs", dest="docs", action="store_false",
                    help="do not rewrite docs/benchmarks.md")
    args = ap.parse_args(argv)
    args.variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    bad = [v for v in args.variants if v not in VARIANTS]
    if bad:
        ap.error(f"unknown variants {bad} (accepted: {', '.join(VARIANTS)})")
    args.overrides = {}
    for item in args.set:
        k, _, v = item.partition("=")
        try:
            args.overrides[k] = int(v) if v.strip().lstrip("-").isdigit() else float(v)
        except ValueError:
            args.overrides[k] = v
    return run(args)


if __name__ == "__main__":
    try:
        finish(main(sys.argv[1:]))
    except SystemExit as exc:
        finish(exc.code if isinstance(exc.code, int) else 1)
    except BaseException:
        import traceback
        traceback.print_exc()
        finish(1)
