"""Run a study of bagmodel/studies.toml, a few cases at a time, with one line per case.

    /usr/bin/python3 -m yade_scripts.study run matrix --preset fast [--jobs 2] [--results results]
    /usr/bin/python3 -m yade_scripts.study list accuracy            # its folders, one a line
    /usr/bin/python3 -m yade_scripts.study root square --preset fast   # the study's folder
    /usr/bin/python3 -m yade_scripts.study table matrix --preset fast  # a yade-batch table
    /usr/bin/python3 -m yade_scripts.study sets interfaces-fabric      # its --set overrides
    /usr/bin/python3 -m yade_scripts.study folder --delta 30 --sigma3 100 --preset fast
    /usr/bin/python3 -m yade_scripts.study state -- --delta 0 --sigma3 100 --preset fast --out DIR
                                                  # finished <status> | stale (<why>) | run

`run` sorts every run as bagmodel.case_identity.classify does: it skips a finished
one (its summary.json records this run, or, for a comparison, its output file exists),
lists a stale one (its summary.json records another case or other parameters, e.g. a
preset edited since) and keeps it, counted nowhere (--rerun-stale moves it to
<folder's parent>/stale/ and runs the case), copies a case whose identical run (same case,
parameters and mechanics) is complete elsewhere under --results (yade_scripts/reuse.py;
--no-reuse runs it), and runs the
others as `OMP_NUM_THREADS=1 $YADE -n -x <script> ...` (YADE from the environment,
default yade), --jobs at a time, each with its stdout
and stderr appended to <folder>/stdout.log.  It prints one line per finished run and a
summary; the exit status is 1 if any run failed, an earlier one ended without
completing, a stale run was kept, or a case was left to another run that holds its folder
(its line says "in use by another run"), 2 on bad input, 130/143 when interrupted.  Ctrl-C or SIGTERM stops the
running cases; rerunning the same command resumes them from their checkpoints.

Plain Python: it never imports yade.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from bagmodel import studies as S
from bagmodel.case_identity import BAG_COUNTS, classify, integer, is_locked
from bagmodel.cases import case_dir
from bagmodel.cli import OneLineParser
from yade_scripts import reuse
from yade_scripts.one_run import EXIT_LOCKED     # a run's exit when its folder is in use

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Interrupted(Exception):
    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _duration(s):
    if s < 100:
        return f"{s:.0f} s"
    if s < 100 * 60:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def _summary(run):
    try:
        with open(os.path.join(run.folder, "summary.json")) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def _outcome(run, code):
    """(ok, what, tail) of a finished run: its line is '<name> <what> in <time><tail>'."""
    if run.is_case:
        s = _summary(run)
        if code == 0 and s is not None and s.get("status") == "complete":
            strength = s.get("strength_kPa")
            st = f"{strength:.1f} kPa" if isinstance(strength, (int, float)) else "?"
            return True, "complete", f": strength {st}, {s.get('failure')}"
        why = f"exit {code}" if code != 0 else f"exit 0, summary status {(s or {}).get('status')!r}"
        return False, f"failed ({why})", f": see {os.path.join(run.folder, 'run.log')} and stdout.log"
    if code == 0 and os.path.exists(run.done_path):
        return True, "complete", ""
    why = f"exit {code}" if code != 0 else f"exit 0, no {run.done}"
    return False, f"failed ({why})", f": see {os.path.join(run.folder, 'stdout.log')}"


IN_USE = "in use by another run: left to it, not run here"


def _stop(running, out):
    """Stop every child this runner started (each is its own process group), SIGTERM then SIGKILL."""
    for p in running:
        try:
            os.killpg(p.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    t0 = time.time()
    while any(p.poll() is None for p in running) and time.time() - t0 < 20:
        time.sleep(0.1)
    for p in running:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()


def run_all(runs, jobs=2, yade=None, out=None, poll_s=0.1, reuse_from=None, rerun_stale=False):
    """Run ``runs`` (bagmodel.studies.Run), ``jobs`` at a time; returns the exit status.

    ``reuse_from``: a results folder; a case whose identical run (same case, same
    parameters) is complete anywhere under it is copied, not run (yade_scripts/reuse.py).
    A folder holding a stale run (bagmodel.case_identity) is listed and kept, and the exit
    status is then 1; with ``rerun_stale`` it is moved to <parent>/stale/ and its case run."""
    out = out or sys.stdout
    yade = yade or os.environ.get("YADE", "yade")
    jobs = max(1, int(jobs))

    def say(text):
        print(text, file=out, flush=True)

    t_start = time.time()
    n = len(runs)
    sorted_runs = classify(runs, reuse_from, rerun_stale=rerun_stale)
    done = [c.run for c in sorted_runs if c.kind == "finished"]
    stale = [c for c in sorted_runs if c.kind == "stale"]
    todo = [c.run for c in sorted_runs if c.kind in ("copy", "run")]
    earlier_bad = [c for c in sorted_runs if c.kind == "finished" and c.status != "complete"]
    if done:
        extra = ""
        if earlier_bad:
            extra = "; not complete: " + ", ".join(f"{c.run.name} ({c.status})" for c in earlier_bad) + \
                " (delete a summary.json to run that case again)"
        say(f"{len(done)} of {n} finished already, skipped{extra}")
    if stale:
        say(f"{len(stale)} of {n} stale, kept and not run (their summary.json records another case or other "
            "parameters; RUNFLAGS=--rerun-stale moves them to stale/ and runs them): "
            + "; ".join(f"{c.run.name} ({c.why})" for c in stale))
    held = 0                       # cases another process was running: neither complete nor failed
    for c in (c for c in sorted_runs if c.replaces_stale):
        if is_locked(c.run.folder):    # a stale folder another run is writing: not ours to move
            todo.remove(c.run)
            held += 1
            say(f"{c.run.name} stale ({c.replaces_stale}) and {IN_USE}")
            continue
        dest = reuse.move_aside(c.run.folder)
        say(f"{c.run.name} stale ({c.replaces_stale}): moved to {os.path.relpath(dest, os.path.dirname(c.run.folder))}")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    running = {}                   # Popen -> (run, t0, log file)
    finished = len(done)
    complete = len(done) - len(earlier_bad)
    failed = len(earlier_bad)
    copied = 0
    for c in (c for c in sorted_runs if c.kind == "copy"):
        r = c.run
        try:
            s = reuse.copy_run(c.donor, r.folder, reuse_from)
        except (OSError, ValueError) as exc:
            say(f"{r.name}: could not copy {c.donor} ({exc}); running it instead")
            continue
        todo.remove(r)
        finished += 1
        complete += 1
        copied += 1
        st = s.get("strength_kPa")
        st = f"{st:.1f} kPa" if isinstance(st, (int, float)) else "–"
        say(f"[{finished}/{n}] {r.name} copied from {s['reused_from']} (same case, parameters and "
            f"mechanics, git {str(s.get('git_rev', '?'))[:8]}): strength {st}, {s.get('failure', '?')}")

    def on_signal(signum, frame):
        raise Interrupted(signum)
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        while todo or running:
            while todo and len(running) < jobs:
                r = todo.pop(0)
                if is_locked(r.folder):        # another run holds it: leave its stdout.log whole
                    finished += 1
                    held += 1
                    say(f"[{finished}/{n}] {r.name} {IN_USE}")
                    continue
                os.makedirs(r.folder, exist_ok=True)
                # appended, not truncated: an earlier attempt's output stays above a resumed
                # one's, and a run that took the folder after the probe keeps its own
                log = open(os.path.join(r.folder, "stdout.log"), "a")
                script = os.path.join(ROOT, r.script)
                p = subprocess.Popen([yade, "-n", "-x", script, *r.args], stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, start_new_session=True)
                running[p] = (r, time.time(), log)
            time.sleep(poll_s)
            for p in [p for p in running if p.poll() is not None]:
                r, t0, log = running.pop(p)
                log.close()
                finished += 1
                if r.is_case and p.returncode == EXIT_LOCKED:    # taken between the probe and the start
                    held += 1
                    say(f"[{finished}/{n}] {r.name} {IN_USE}")
                    continue
                ok, what, tail = _outcome(r, p.returncode)
                complete += ok
                failed += not ok
                say(f"[{finished}/{n}] {r.name} {what} in {_duration(time.time() - t0)}{tail}")
    except Interrupted as exc:
        names = ", ".join(r.name for r, _, _ in running.values())
        _stop(list(running), out)
        for r, _, log in running.values():
            log.close()
        say(f"interrupted: stopped {len(running)} running case(s){': ' + names if names else ''} "
            "(the same command resumes them from their checkpoints)")
        say(f"{n} cases: {complete} complete, {failed} failed, {n - complete - failed} not run, stopped or in use, "
            f"wall {_duration(time.time() - t_start)}")
        return 128 + exc.signum
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    kept = f", {len(stale)} stale (kept, not run)" if stale else ""
    kept += f", {held} in use by another run (not finished here)" if held else ""
    say(f"{n} cases: {complete} complete{f' ({copied} copied)' if copied else ''}, {failed} failed{kept}, "
        f"wall {_duration(time.time() - t_start)}")
    return 0 if failed == 0 and not stale and not held else 1


def plan(runs, reuse_from=None, out=None, rerun_stale=False):
    """Print, one line per run, what `run` would do with it: finished, stale (kept), copy
    from <folder>, or run; then the counts.  Runs nothing; returns 0."""
    out = out or sys.stdout
    counts = dict(finished=0, stale=0, copy=0, run=0)
    for c in classify(runs, reuse_from, rerun_stale=rerun_stale):
        if c.kind == "stale":
            what = f"stale, kept ({c.why})"
        elif c.kind == "finished":
            what = "finished" if c.status == "complete" else f"finished, {c.status} (not run again)"
        elif c.kind == "copy":
            with open(os.path.join(c.donor, "summary.json")) as fh:
                rev = str(json.load(fh).get("git_rev", "?"))[:8]
            what = f"copy from {os.path.relpath(c.donor, reuse_from)} (git {rev})"
        else:
            what = "run"
        if c.replaces_stale:
            what += f" (replaces a stale run, moved to stale/: {c.replaces_stale})"
        counts[c.kind] += 1
        print(f"{c.run.name} {what}", file=out)
    kept = f", {counts['stale']} stale (kept)" if counts["stale"] else ""
    print(f"{len(runs)} cases: {counts['finished']} finished{kept}, {counts['copy']} to copy, "
          f"{counts['run']} to run", file=out)
    return 0


def state(case_args, out=None):
    """Print what a study does with the folder of one case (its biaxial.py arguments, --out
    included): "finished <status>", "stale (<why>)" or "run"; returns 0.  The SLURM script
    asks this before it runs a task, so a cluster study sorts its folders as `run` does."""
    a = list(case_args)
    if "--out" not in a[:-1]:
        raise ValueError("state needs the case's --out DIR")
    folder = a[a.index("--out") + 1]
    c = classify([S.Run(name=os.path.basename(folder), folder=folder, args=tuple(a))])[0]
    what = {"finished": f"finished {c.status}", "stale": f"stale ({c.why})"}.get(c.kind, "run")
    print(what, file=out or sys.stdout)
    return 0


def run_file(args):
    """`run-file FILE`: read and check the file (exit 2 with one line, nothing written, on a
    bad one), then run its study with the ordinary runner."""
    from bagmodel import soilbag
    try:
        if args.jobs < 1:
            raise ValueError(f"--jobs={args.jobs} is not accepted (accepted: an integer >= 1)")
        us = soilbag.read_study(args.file)
        study = us.as_study()
        runs = S.expand(study, us.preset, "/")
    except ValueError as exc:
        print(f"study.py: error: {exc}", file=sys.stderr)
        return 2
    if args.print_root:
        print(us.results)
        return 0
    if args.print_sigma3s:
        print(",".join(f"{s:g}" for s in us.sigma3s_kPa))
        return 0
    if args.dry_run:
        return plan(runs, reuse_from=None, rerun_stale=args.rerun_stale)
    print(f"study {us.path}: {len(us.deltas_deg)} deltas x {len(us.sigma3s_kPa)} sigma3 x {us.seeds} seeds, "
          f"{us.soilbag.bags} bags of {us.soilbag.width_m:g} x {us.soilbag.height_m:g} m at {us.preset}, "
          f"into {us.results}", flush=True)
    return run_all(runs, jobs=args.jobs, reuse_from=None, rerun_stale=args.rerun_stale)


def task(args):
    """`task`: the study's runs as `list` gives them; --count prints their number, --index N
    runs the N-th (1-based) exactly as `run` would (skipped when finished, kept when stale,
    resumed from its checkpoint), and exits with the runner's status."""
    from bagmodel import soilbag
    try:
        if (args.study is None) == (args.file is None):
            raise ValueError("give a study name or --file, not both and not neither")
        if args.file is not None:
            if any(v is not None for v in (args.preset, args.deltas, args.sigma3s, args.seeds)):
                raise ValueError("--preset, --deltas, --sigma3s and --seeds are the file's own with --file")
            us = soilbag.read_study(args.file)
            runs = S.expand(us.as_study(), us.preset, "/")
        else:
            study = S.get(args.study)
            if args.preset is not None:
                from bagmodel.parameters import preset_names
                if args.preset not in preset_names():
                    raise ValueError(f"--preset={args.preset!r} is not defined (accepted: {', '.join(preset_names())})")
            runs = S.expand(study, args.preset, args.results, args.deltas, args.sigma3s, args.seeds)
        if args.count:
            print(len(runs))
            return 0
        if args.index is None or not 1 <= args.index <= len(runs):
            raise ValueError(f"--index={args.index} is outside the accepted range [1, {len(runs)}] "
                             f"(the study's {len(runs)} runs)")
    except ValueError as exc:
        print(f"study.py: error: {exc}", file=sys.stderr)
        return 2
    run = runs[args.index - 1]
    print(f"task {args.index} of {len(runs)}: {run.folder}", flush=True)
    return run_all([run], jobs=1, reuse_from=None if args.file else args.results)


def _floats(text):
    return [float(x) for x in text.replace(",", " ").split()]


def make_parser():
    ap = OneLineParser(prog="python3 -m yade_scripts.study", description=__doc__.split("\n\n")[0],
                       error_prefix="study.py: error: ")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    def subcommand(name, **kw):
        return sub.add_parser(name, error_prefix=ap.error_prefix, **kw)

    def common(p, grid=False):
        p.add_argument("study", help="a study of bagmodel/studies.toml")
        p.add_argument("--preset", default=None, help="the preset (default: the study's)")
        p.add_argument("--results", default="results", help="the results folder (default results)")
        if grid:
            p.add_argument("--deltas", type=_floats, default=None,
                           help="replace a grid study's δ list, e.g. '0 45' or 0,45")
            p.add_argument("--sigma3s", type=_floats, default=None,
                           help="replace a grid study's σ3 list, e.g. '100 200'")
            p.add_argument("--seeds", type=int, default=None,
                           help="packings per case, seeds 1..N (default: the study's number for the "
                                "preset, bagmodel/studies.toml seeds_per_preset)")
    p = subcommand("run", help="run the study's unfinished cases")
    common(p, grid=True)
    p.add_argument("--jobs", type=int, default=2, help="cases at a time (default 2)")
    p.add_argument("--dry-run", dest="dry_run", action="store_true",
                   help="print what run would do with each case (finished, copy from <folder>, run) "
                        "and run nothing")
    p.add_argument("--no-reuse", dest="reuse", action="store_false",
                   help="run every unfinished case, even one whose identical run is complete elsewhere "
                        "under --results (default: copy it; yade_scripts/reuse.py)")
    p.add_argument("--precision", default=None,
                   help="run seeds in rounds until the 95 %% interval of c at every delta meets this "
                        "half-width: 20kPa, or a fraction of c(0 deg), 25%% or 0.25 (yade_scripts/seeding.py)")
    p.add_argument("--budget-core-h", dest="budget_core_h", default=None,
                   help="with --precision: core-hours the study may spend in all (default: no limit)")
    p.add_argument("--stop-rule", dest="stop_rule", default=None, metavar="DROP,MARGIN,FLOOR",
                   help="end each run's shear by this stop rule (bagmodel/stop_rule.py), e.g. 0.25,0.03,0.08: the "
                        "preset's stop_* keys passed to every run of a grid study; a finished run without a "
                        "rule still answers (its records hold the cut run's: docs/stop-rule.md)")
    p.add_argument("--max-seeds", dest="max_seeds", type=int, default=None,
                   help="with --precision: the most seeds of one delta (default 60)")
    p.add_argument("--rerun-stale", dest="rerun_stale", action="store_true",
                   help="move a folder whose summary.json records another case or other parameters (a "
                        "stale run, e.g. of a preset edited since) to <its parent>/stale/ and run the case "
                        "(default: list it, keep it, run nothing there, exit 1)")
    p = subcommand("run-file", help="run a user's study: a TOML file with [soilbag] and [study] "
                                    "(bagmodel/soilbag.py, docs/soilbag.md)")
    p.add_argument("file", help="the study file")
    p.add_argument("--jobs", type=int, default=2, help="cases at a time (default 2)")
    p.add_argument("--dry-run", dest="dry_run", action="store_true",
                   help="print what run-file would do with each case and run nothing")
    p.add_argument("--print-root", dest="print_root", action="store_true",
                   help="print the study's results folder and run nothing")
    p.add_argument("--print-sigma3s", dest="print_sigma3s", action="store_true",
                   help="print the study's sigma3 list (kPa, comma-separated) and run nothing")
    p.add_argument("--rerun-stale", dest="rerun_stale", action="store_true",
                   help="move a folder holding a stale run to <its parent>/stale/ and run the case "
                        "(default: list it, keep it, run nothing there, exit 1)")
    p = subcommand("task", help="run one run of a study, the N-th of `list` (1-based): a SLURM array "
                                "task (yade_scripts/slurm_study.sh); --count prints N's range")
    p.add_argument("study", nargs="?", default=None, help="a study of bagmodel/studies.toml (or --file)")
    p.add_argument("--file", default=None, help="a user's study file instead of a study name")
    p.add_argument("--preset", default=None)
    p.add_argument("--results", default="results")
    p.add_argument("--deltas", type=_floats, default=None)
    p.add_argument("--sigma3s", type=_floats, default=None)
    p.add_argument("--seeds", type=int, default=None)
    p.add_argument("--index", type=int, default=None, help="the run to do, 1-based")
    p.add_argument("--count", action="store_true", help="print how many runs the study has and run nothing")
    common(subcommand("list", help="the study's folders, one a line"), grid=True)
    common(subcommand("root", help="the study's folder"))
    p = subcommand("sets", help="the --set overrides the study passes to every run, space-separated")
    p.add_argument("study")
    p = subcommand("table", help="the study's yade-batch table")
    p.add_argument("study")
    p.add_argument("--preset", default=None)
    p.add_argument("--seeds", type=int, default=None)
    p = subcommand("state", help="what a study would do with one case folder: finished, stale or run "
                                 "(bagmodel.case_identity.classify), one line")
    p.add_argument("case_args", nargs="+", metavar="BIAXIAL_ARGS",
                   help="the case's biaxial.py arguments after --, --out included: -- --delta 0 --sigma3 100 ... --out DIR")
    p = subcommand("folder", help="the folder of one case (make case)")
    p.add_argument("--delta", type=float, required=True)
    p.add_argument("--sigma3", type=float, required=True)
    p.add_argument("--bags", type=int, default=3)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--preset", required=True)
    p.add_argument("--results", default="results")
    return ap


def main(argv=None):
    args = make_parser().parse_args(argv)
    try:
        if args.command == "folder":
            integer("--bags", args.bags, allowed=BAG_COUNTS)
            print(case_dir(args.preset, args.delta, args.sigma3, args.bags, results=args.results, seed=args.seed))
            return 0
        if args.command == "state":
            return state(args.case_args)
        if args.command == "table":
            sys.stdout.write(S.table(args.study, args.preset, args.seeds))
            return 0
        if args.command == "run-file":
            return run_file(args)
        if args.command == "task":
            return task(args)
        study = S.get(args.study)
        if getattr(args, "stop_rule", None) is not None:
            from dataclasses import replace
            from bagmodel.stop_rule import as_overrides, parse
            rule = parse(args.stop_rule)
            if study.kind != "grid":
                raise ValueError(f"--stop-rule={args.stop_rule} is accepted only for a grid study "
                                 f"(study {study.name!r} is a {study.kind} study)")
            study = replace(study, set=tuple(study.set) + tuple(as_overrides(rule)))
        if args.command == "sets":
            print(" ".join(study.set))
            return 0
        if args.preset is not None:
            from bagmodel.parameters import preset_names
            if args.preset not in preset_names():
                raise ValueError(f"--preset={args.preset!r} is not defined (accepted: {', '.join(preset_names())})")
        if args.command == "root":
            print(study.root(args.preset, args.results))
            return 0
        runs = S.expand(study, args.preset, args.results, args.deltas, args.sigma3s, args.seeds)
        if args.command == "list":
            for r in runs:
                print(r.folder)
            return 0
        if args.jobs < 1:
            raise ValueError(f"--jobs={args.jobs} is not accepted (accepted: an integer >= 1)")
        target = None
        if args.precision is not None or args.budget_core_h is not None or args.max_seeds is not None:
            from analysis import precision as P
            if args.precision is None:
                raise ValueError("--budget-core-h and --max-seeds are accepted only with --precision")
            if study.kind != "grid":
                raise ValueError(f"study {study.name!r} is a {study.kind} study: --precision is accepted "
                                 "only for a grid study")
            if args.dry_run:
                raise ValueError("--dry-run is not accepted with --precision (the rounds depend on the results)")
            target = P.parse_precision(args.precision)
            budget = P.check_budget(args.budget_core_h)
            max_seeds = P.MAX_SEEDS if args.max_seeds is None else args.max_seeds
    except ValueError as exc:
        print(f"study.py: error: {exc}", file=sys.stderr)
        return 2
    reuse_from = args.results if args.reuse else None
    if target is not None:
        from yade_scripts.seeding import run_rounds
        try:
            return run_rounds(study, args.preset, args.results, args.deltas, args.sigma3s, args.seeds, target,
                              budget_core_h=budget, max_seeds=max_seeds, run_all=run_all, jobs=args.jobs,
                              reuse_from=reuse_from, rerun_stale=args.rerun_stale)
        except ValueError as exc:
            print(f"study.py: error: {exc}", file=sys.stderr)
            return 2
    if args.dry_run:
        return plan(runs, reuse_from=reuse_from, rerun_stale=args.rerun_stale)
    return run_all(runs, jobs=args.jobs, reuse_from=reuse_from, rerun_stale=args.rerun_stale)


if __name__ == "__main__":
    sys.exit(main())
