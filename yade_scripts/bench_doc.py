"""Writes docs/benchmarks.md from results/bench/step_cost.json and native_vs_python_*.json.

Called by bench.py after each run (and by native_compare.py); also runnable alone:

    /usr/bin/python3 yade_scripts/bench_doc.py [results/bench]
"""
import glob
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TARGET = 1.3
ORDER = ("nolinks", "python_reference", "python", "native")
LABEL = {
    "nolinks": "bag particles, no links (`BagLinks.active = False`)",
    "python_reference": "Python link engine before optimisation (8dd0d29)",
    "python": "Python link engine, optimised (now in `BagLinks`)",
    "native": "native WirePM links (`yade_scripts/native_links.py`)",
}
ENGINE_ORDER = ("ForceResetter", "collider", "InteractionLoop", "pythonEngines", "meter", "servo", "bagLinkEngine",
                "topWallDriver", "newton")


def f3(x):
    return "–" if x is None else f"{x:.3f}"


def f2(x):
    return "–" if x is None else f"{x:.2f}"


def preset_section(name, r):
    m = r["machine"]
    title = {"paper-counts": "`paper-counts`: the paper's particle counts (preset `fast`, size_scale = 1)"}
    lines = [f"### {title.get(name, f'Preset `{name}`')}", ""]
    lines.append(f"{r['n_bodies']} bodies ({r['n_discs']} discs, {r['n_bag_particles']} bag particles in "
                 f"{r['n_links']} links), δ = {r['delta_deg']:g}°, σ3 = {r['sigma3_kPa']:g} kPa, "
                 f"dt = {r['dt_s']:.3e} s; {r['steps']} timed shear steps per variant in "
                 f"{r['rounds']} rounds of {r['chunk_steps']}, after {r['warmup_steps']} warm-up steps.  "
                 f"Preparation: {r['prep_wall_s']:.0f} s"
                 + (f" with {', '.join(f'{k}={v}' for k, v in r['prep_overrides'].items())}"
                    if r.get("prep_overrides") else "") + ".")
    lines.append("")
    lines.append(f"Command: `{r['command']}`; git {r['git_rev'][:10]}{' (dirty)' if r.get('git_dirty') else ''}, "
                 f"YADE {r['yade_version']}, {r['date']}; load average at start "
                 f"{', '.join(f'{x:.1f}' for x in m['loadavg_1_5_15'])}, at end "
                 f"{', '.join(f'{x:.1f}' for x in r['loadavg_end'])} (on {m['nproc']} cores).")
    lines.append("")
    lines += ["| variant | ms/step (median of turns) | min–max of turns | wall ms/step (mean) | "
              "CPU ms/step (median) | link engine share | real interactions at end |",
              "|---|---|---|---|---|---|---|"]
    for v in ORDER:
        if v in r["ms_per_step"]:
            smp = r["ms_per_step_samples"][v]
            lines.append(f"| {LABEL[v]} | **{f3(r['ms_per_step'][v])}** | {f3(min(smp))}–{f3(max(smp))} | "
                         f"{f3(r['wall_ms_per_step_mean'][v])} | {f3(r['cpu_ms_per_step'][v])} | "
                         f"{100 * r['engine_share'][v]:.0f} % | {r['real_interactions'].get(v, '–')} |")
    lines.append("")
    ok = r.get("ratio_python_vs_native")
    lines += ["| ratio | step time | CPU |", "|---|---|---|",
              f"| **python / native** (`ratio_python_vs_native`) | **{f2(ok)}** | "
              f"{f2(r.get('cpu_ratio_python_vs_native'))} |",
              f"| python / nolinks (`ratio_python_vs_nolinks`) | {f2(r.get('ratio_python_vs_nolinks'))} | "
              f"{f2(r.get('cpu_ratio_python_vs_nolinks'))} |",
              f"| python / (python − its engine's execTime) | "
              f"{f2(r.get('ratio_python_vs_python_without_engine'))} | |",
              f"| python before optimisation / native | {f2(r.get('ratio_python_reference_vs_native'))} | "
              f"{f2(r.get('cpu_ratio_python_reference_vs_native'))} |",
              f"| python before optimisation / nolinks | {f2(r.get('ratio_python_reference_vs_nolinks'))} | |",
              f"| python / native, median of the turn-by-turn ratios | "
              f"{f2(r.get('median_round_ratio_python_vs_native'))} | |",
              f"| python / native, ratio of the means | {f2(r.get('mean_ratio_python_vs_native'))} | |",
              f"| python / native, wall clock (means) | {f2(r.get('wall_ratio_python_vs_native'))} | |"]
    rr = r.get("round_ratio_python_vs_native") or []
    if rr:
        lines.append("")
        lines.append("python / native turn by turn (the two run back to back in each round): "
                     + ", ".join(f2(x) for x in rr) + ".")
    lines.append("")
    same = r.get("python_identical_to_reference")
    if same is not None:
        lines.append(f"End-to-end check: after the {r['steps'] + r['warmup_steps']} steps of this run, the "
                     "optimised and the reference engine's scenes hold "
                     + ("**identical** positions, velocities and tension sums (every body, bit for bit)."
                        if same else "**different** states: the optimisation changed results!"))
        lines.append("")
    if ok is not None:
        lines.append(f"Target `ratio_python_vs_native` ≤ {TARGET}: **{'met' if ok <= TARGET else 'not met'}** "
                     f"on this run ({ok:.2f}).")
        lines.append("")
    # where the time goes
    b = r["breakdown_ms_per_step"]
    vs = [v for v in ORDER if v in b]
    sh = r.get("engine_share", {})
    lines += ["Where the time goes (`O.timingEnabled`, execTime per engine / steps, ms/step, medians "
              "over rounds).  Share of the step in the link engine: "
              + ", ".join(f"{v} {100 * sh[v]:.0f} %" for v in ("python_reference", "python") if v in sh)
              + ".", "",
              "| engine | " + " | ".join(vs) + " |", "|---|" + "---|" * len(vs)]
    names = [e for e in ENGINE_ORDER if any(e in b[v] for v in vs)]
    names += sorted({e for v in vs for e in b[v]} - set(names))
    for e in names:
        lines.append(f"| {e} | " + " | ".join(f3(b[v].get(e)) for v in vs) + " |")
    lines.append("| *sum of engines* | " + " | ".join(f3(sum(b[v].values())) for v in vs) + " |")
    lines.append("| *wall clock per step (mean)* | " + " | ".join(f3(r["wall_ms_per_step_mean"][v]) for v in vs)
                 + " |")
    lines.append("")
    p = r["python_engine_pieces_us"]
    lines += [f"The Python engine's pieces, timed alone on the shear state (µs per step, best of 5 × 200; "
              f"{p['n_bag_particles']} bag particles, {p['taut_links']} taut links, "
              f"{p['optimised']['particles_with_force']} particles with a nonzero force).  Inside the "
              "running loop the engine costs more than the sum of its pieces timed alone (the "
              "`bagLinkEngine` row above): the PyRunner call "
              f"(≈ {f3(b.get('nolinks', {}).get('bagLinkEngine'))} ms, the `nolinks` row), and, "
              "plausibly, caches just filled by the InteractionLoop's own data.", "",
              "| piece | before (8dd0d29) | now |", "|---|---|---|",
              f"| read positions | {p['reference']['read_us']:.0f} | {p['optimised']['read_us']:.0f} |",
              f"| law (numpy) | {p['reference']['law_us']:.0f} | {p['optimised']['law_us']:.0f} |",
              f"| O.forces.addF | {p['reference']['addF_us']:.0f} | {p['optimised']['addF_us']:.0f} |",
              f"| total | {p['reference']['total_us']:.0f} | {p['optimised']['total_us']:.0f} |", ""]
    oh = r.get("run_call_overhead_ms")
    if oh:
        lines += ["Advancing a scene (a ForceResetter only) by n steps, the same run (ms per call, "
                  "mean of 20): one `O.run(n, True)` returns on YADE's 40 ms polling grid, n `O.step()` "
                  "calls do not; `BiaxialTest.run` therefore loops `O.step()`.", "",
                  "| n | O.run(n, True) | n × O.step() |", "|---|---|---|"]
        lines += [f"| {n} | {v['o_run_ms']:.2f} | {v['o_step_loop_ms']:.3f} |" for n, v in oh.items()]
        lines.append("")
    return lines


def compare_section(files):
    if not files:
        return ["No native-versus-Python comparison has been run yet "
                "(`yade -n -x yade_scripts/native_compare.py --preset tiny`).", ""]
    lines = ["Each row shears the *same* consolidated state to ε1 = 15 % (native_compare.py).  "
             "`python_perturbed` is the Python engine again after moving one disc by 1e-9 m: the "
             "spread the chaotic dynamics gives by itself, against which the other differences must be "
             "read.  Strength = peak deviator (or the deviator at a bag break); the window means "
             "average the records over ε1 ∈ [5 %, 15 %].", "",
             "| case | variant | strength kPa | ε1 at failure | T_mid at failure N/m | mean deviator kPa | "
             "mean T_mid N/m | Δ strength | Δ mean deviator | Δ mean T_mid | broken links |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for fn in files:
        with open(fn) as fh:
            c = json.load(fh)
        case = f"{c['preset']} δ={c['delta_deg']:g}° σ3={c['sigma3_kPa']:g}"
        dv = c.get("difference_vs_python", {})
        if "native" in dv and "python_perturbed" in dv:
            n, z = dv["native"], dv["python_perturbed"]
            parts = []
            for key, what in (("strength_pct", "strength"), ("mean_deviator_window_pct", "mean deviator"),
                              ("mean_T_mid_window_pct", "mean T_mid")):
                inside = abs(n[key]) <= abs(z[key])
                parts.append(f"{what} {n[key]:+.1f} % ({'within' if inside else 'beyond'} the "
                             f"{abs(z[key]):.1f} % spread)")
            verdicts.append(f"- {case}: native vs Python " + ", ".join(parts) + ".")
        for v in c.get("variants", ["python", "native"]):
            r = c[v]
            d = c.get("difference_vs_python", {}).get(v)
            dd = ("–", "–", "–") if d is None else (
                f"{d['strength_pct']:+.1f} %", f"{d['mean_deviator_window_pct']:+.1f} %",
                f"{d['mean_T_mid_window_pct']:+.1f} %")
            lines.append(f"| {case} | {v} | {r['strength_kPa']:.1f} | {r['eps1_at_failure']:.3f} | "
                         f"{r['T_mid_at_failure_N_per_m']:.0f} | {r['mean_deviator_window_kPa']:.1f} | "
                         f"{r['mean_T_mid_window_N_per_m']:.0f} | {dd[0]} | {dd[1]} | {dd[2]} | "
                         f"{r['broken_links_final']} |")
    lines.append("")
    if verdicts:
        lines += ["Read against the chaotic spread (|python_perturbed − python|):", ""] + verdicts + [
            "", "T_mid *at failure* compares tensions at different ε1 when the peaks fall at different "
            "strains; the window means are the fairer measure of T.  `python_eta0` (Python engine, no "
            "dashpot) separates the dashpot's share of the native difference from the missing "
            "neighbour contact.", ""]
    return lines


def study_section(path):
    """A study's wall time, from analysis.cost's projection (``--json``), if it was written:
    every run priced from the measured cases, all computed against only those not
    finished or copied (or a line saying none is left), beside the floor at I ≤ 1e-3."""
    if not os.path.exists(path):
        return []
    with open(path) as fh:
        p = json.load(fh)
    h = 3600.0
    lines = ["## A study's wall time", "",
             f"{p['label']}, priced from the measured cases in `{os.path.relpath(p['measured_from'], ROOT)}` "
             f"(`python3 -m analysis.cost <folder> --study ... --json {os.path.relpath(path, ROOT)}`, git "
             f"{str(p.get('git_rev', '?'))[:12]}; the table per kind of case and where each case's time goes: "
             "`docs/cost.md`).  Both columns come from the same measurements, side by side; the floor keeps "
             f"the inertial number at failure at {p['inertial_max']:g} (`analysis/cost.py`).", "",
             f"| on {p['cores']} cores | runs | as measured (h) | at the floor (h) |",
             "|---|---|---|---|",
             f"| every run computed | {p['n_priced']} | {p['all_s'] / h:.1f} | {p['all_floor_s'] / h:.1f} |"]
    if p["n_to_run"]:
        lines += [f"| without the {p['n_finished']} finished and {p['n_copied']} copied from identical runs "
                  f"(`yade_scripts/reuse.py`) | {p['n_to_run']} | {p['to_run_s'] / h:.1f} | "
                  f"{p['to_run_floor_s'] / h:.1f} |", ""]
    else:
        lines += ["", f"None is left to run: {p['n_finished']} are finished and {p['n_copied']} would be "
                  "copied, so the row prices the study as if it were run afresh.", ""]
    if p.get("unpriced"):
        lines += [f"Not priced: {len(p['unpriced'])} runs (no measured case of their kind).", ""]
    return lines + ["What the three-seed `fast` study took as it ran, against this pricing and the one-seed "
                    "study, is in `docs/results.md` (\"Wall time\").", ""]


def write(path, by_preset, folder):
    lines = ["# Benchmarks: what the bag links cost per time step", "",
             "*Generated by `yade_scripts/bench.py` (numbers) and `yade_scripts/bench_doc.py` (this page) "
             "from `results/bench/step_cost.json` and `results/bench/native_vs_python_*.json`; rerun "
             "`make bench` to refresh.  Hand edits are overwritten.*", "",
             "## Command", "",
             "    make bench                      # = OMP_NUM_THREADS=1 yade -n -x yade_scripts/bench.py --preset fast",
             "    make bench-paper                # = ... bench.py --preset paper-counts: the paper's particle counts",
             "    yade -n -x yade_scripts/native_compare.py --preset tiny [--delta D --sigma3 S]",
             "", "## Method", "",
             "One process builds the full three-bag scene of a case with `BiaxialTest` (build, grow, "
             "consolidate, start_shear) and saves it once with `O.save`.  The same saved state is loaded "
             "into one YADE scene per variant (`O.addScene`, `O.load`; Python engines restored as after "
             "a checkpoint), each scene runs warm-up steps, and then the variants take turns "
             "(`O.switchToScene`): in every round each variant runs a chunk of shear steps with "
             "`O.timingEnabled = True`, the order rotating from round to round.  A shared machine's "
             "load drifts on a scale of seconds; turns of about a second let every variant sample the "
             "same load, and medians over the turns are reported.  The step time of a turn is the sum "
             "of the engines' execTime per step (YADE's own clock; the loop outside the engines costs "
             "nothing measurable): `O.run(n, True)` returns on a 40 ms polling grid, too coarse a wall "
             "clock for turns of about a second.  Mean wall-clock and CPU times are given beside it.  "
             "Variants:", ""]
    for v in ORDER:
        lines.append(f"- `{v}`: {LABEL[v]}.")
    lines += ["", "Without links the bags open under the pressure of their discs, the scene loses "
              "contacts (see the real interactions at the end of each run) and its steps get cheaper for "
              "that reason too, so python / nolinks mixes the engine's cost with a different scene.  The "
              "engine's own cost is its execTime (`bagLinkEngine` below); python / (python − that) is "
              "the ratio to the same mechanics with a free engine.  (Holding the bag particles in place "
              "instead was tried: the bags then stop carrying the discs' pressure and the scene loses "
              "contacts as well.)", "",
              "## Results", ""]
    m = None
    for name in sorted(by_preset, key=lambda n: {"fast": 0, "paper-counts": 1}.get(n, 2)):
        r = by_preset[name]
        m = r["machine"]
        lines += preset_section(name, r)
    if m:
        lines[lines.index("## Results") + 1:lines.index("## Results") + 1] = [
            "", f"Machine: {m['cpu_model']}, {m['nproc']} cores (`nproc`), Python {m['python']}, "
            f"numpy {m['numpy']}, OMP_NUM_THREADS={m['omp_num_threads']}, {m['platform']}.", ""]
    lines += ["## What changed in the Python engine (`BagLinks.read`/`step`)", "",
              "The law is untouched: `BagLinks` runs, operation for operation, the floating-point "
              "arithmetic of `bagmodel.links.link_forces`, and `tests/test_yade_links_fast.py` checks "
              "that YADE's forces, the tensions, intact flags, break counts and tension sums are *equal* "
              "(not close) to the kernel's on a three-bag scene with taut, slack, clipped, broken and "
              "breaking links; a one-ulp change fails it.  `tests/test_yade_links.py` passes unchanged.",
              "",
              "- **Reads**: one `State.pos` and one `Vector3.__getinitargs__` per particle (x, y, z in one "
              "call instead of two indexings and a tuple), mapped from C (`map`, `itertools.chain`, "
              "`np.fromiter`): no Python loop, no per-particle bytecode.",
              "- **Law**: on 1-D x/y arrays; the rings' `first` is the identity, so `x[first]` is `x` and "
              "the scatter `force[second] -= f` is the gather `f[prev]` (same operations, same bits), "
              "with fewer and cheaper numpy calls than the 2-D kernel.",
              "- **Forces**: `O.forces.addF` only for particles whose net force is nonzero (adding ±0 "
              "changes nothing), fed by `map` over `zip(fx, fy, repeat(0.0))` (no intermediate arrays "
              "or lists of lists).",
              "- Bulk alternatives measured and rejected: `utils.coordsAndDisplacements` (walks every "
              "body and builds four lists: slower than per-particle reads here), `np.array` of Vector3 "
              "or of tuples (slow sequence discovery), `tuple(Vector3)` (12 µs: iteration ends by "
              "exception), `Vector3(x, y, z)` to feed addF (constructor overload resolution costs more "
              "than addF saves).",
              "",
              "What remains is about one boost.python call per particle for the read and one for addF: "
              "YADE offers no bulk position read or bulk force write from Python.  The fastest *exact* "
              "option beyond this is a C++ engine implementing the same law (spring + dashpot, "
              "tension-only, breaking) as a YADE plugin, which needs YADE's headers and a build "
              "against the installed 2023.02a; the native WirePM option below is fast but not exact.",
              "",
              "## The native option (`yade_scripts/native_links.py`) and what it leaves out", "",
              "WirePM with a one-segment force–displacement curve gives F = k (L − L0) for L > L0, 0 "
              "otherwise, along the line of centres, breaking for good when k (L − L0) > S.  Compared "
              "with the law of docs/design.md (\"The bag and its link law\") it leaves out:", "",
              "- **the link dashpot** η dL/dt (and with it the dashpot's share of the breaking test);",
              "- **the bag–bag contact between linked neighbours**: a linked pair has one YADE "
              "interaction, the link, so two neighbours pressed together overlap without the Table 1 "
              "bag–bag push (it returns once the link is broken).", "",
              "Everything else (contacts with discs, walls, other bags and non-neighbour bag particles) "
              "is unchanged.  It is an option for speed, never a silent substitute.", "",
              "### Its measured effect on strength and T", ""]
    lines += compare_section(sorted(glob.glob(os.path.join(folder, "native_vs_python_*.json"))))
    lines += study_section(os.path.join(folder, "study_projection.json"))
    lines += ["## Caveats", "",
              "- The machine is shared: every number moves by several per cent from run to run; the "
              "ratios come from interleaved rounds of the same run, and the round-by-round ratios show "
              "their spread.",
              "- `paper-counts` has the paper's particle counts, prepared with the numerics of `fast`: the "
              "`paper` preset itself (dt = 5e-7 s) needs up to 2e6 consolidation steps, and capped "
              "preparations leave a loose state with almost no contacts (127 real interactions in a "
              "trial), whose steps are unrepresentatively cheap.  Step costs follow the numbers of "
              "bodies and contacts, which are reported.",
              "- An earlier one-bag prototype, not kept in the repository (1.9 vs 0.95 ms/step, 480 links), is a different, "
              "smaller scene: with three bags and the fill, the links are a smaller share of the step.",
              ""]
    from bagmodel.records import atomic_write_text
    atomic_write_text(path, "\n".join(lines))
    return path


def main(argv):
    folder = argv[0] if argv else os.path.join(ROOT, "results", "bench")
    with open(os.path.join(folder, "step_cost.json")) as fh:
        by_preset = json.load(fh)["by_preset"]
    print(write(os.path.join(ROOT, "docs", "benchmarks.md"), by_preset, folder))


if __name__ == "__main__":
    main(sys.argv[1:])
