"""Run a study of bagmodel/studies.toml, a few cases at a time, with one line per case.

    /usr/bin/python3 -m yade_scripts.study run matrix --preset fast [--jobs 2] [--results results]
    /usr/bin/python3 -m yade_scripts.study list accuracy            # its folders, one a line
    /usr/bin/python3 -m yade_scripts.study root square --preset fast   # the study's folder
    /usr/bin/python3 -m yade_scripts.study table matrix --preset fast  # a yade-batch table
    /usr/bin/python3 -m yade_scripts.study folder --delta 30 --sigma3 100 --preset fast

`run` skips every run whose summary.json (or, for a comparison, its output file)
exists, copies a case whose identical run (same case and parameters) is complete
elsewhere under --results (yade_scripts/reuse.py; --no-reuse runs it), and runs the
others as `OMP_NUM_THREADS=1 $YADE -n -x <script> ...` (YADE from the environment,
default yade), --jobs at a time, each with its stdout
and stderr in <folder>/stdout.log.  It prints one line per finished run and a
summary; the exit status is 1 if any run failed or an earlier one ended without
completing, 2 on bad input, 130/143 when interrupted.  Ctrl-C or SIGTERM stops the
running cases; rerunning the same command resumes them from their checkpoints.

Plain Python: it never imports yade.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

from bagmodel import studies as S
from bagmodel.cases import case_dir
from yade_scripts import reuse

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


@dataclass(frozen=True)
class Planned:
    """What `run` does with one run: ``kind`` is "finished" (its done file exists;
    ``status`` is its summary's status, "complete" for a comparison), "copy" (an identical
    finished run, ``donor``, can stand for it) or "run"."""
    run: S.Run
    kind: str
    status: str | None = None
    donor: str | None = None


def classify(runs, reuse_from=None):
    """[Planned] for ``runs``, in their order: the one sorting that both `run` and
    `run --dry-run` use.  ``reuse_from``: the results folder searched for donors, or None
    (copy nothing)."""
    index = reuse.donors(reuse_from) if reuse_from is not None else {}
    planned = []
    for r in runs:
        if os.path.exists(r.done_path):
            status = (_summary(r) or {}).get("status", "unreadable") if r.is_case else "complete"
            planned.append(Planned(r, "finished", status=status))
            continue
        donor = reuse.find_donor(r, index) if reuse_from is not None else None
        planned.append(Planned(r, "copy", donor=donor) if donor else Planned(r, "run"))
    return planned


def run_all(runs, jobs=2, yade=None, out=None, poll_s=0.1, reuse_from=None):
    """Run ``runs`` (bagmodel.studies.Run), ``jobs`` at a time; returns the exit status.

    ``reuse_from``: a results folder; a case whose identical run (same case, same
    parameters) is complete anywhere under it is copied, not run (yade_scripts/reuse.py)."""
    out = out or sys.stdout
    yade = yade or os.environ.get("YADE", "yade")
    jobs = max(1, int(jobs))

    def say(text):
        print(text, file=out, flush=True)

    t_start = time.time()
    n = len(runs)
    sorted_runs = classify(runs, reuse_from)
    done = [c.run for c in sorted_runs if c.kind == "finished"]
    todo = [c.run for c in sorted_runs if c.kind != "finished"]
    earlier_bad = [c for c in sorted_runs if c.kind == "finished" and c.status != "complete"]
    if done:
        extra = ""
        if earlier_bad:
            extra = "; not complete: " + ", ".join(f"{c.run.name} ({c.status})" for c in earlier_bad) + \
                " (delete a summary.json to run that case again)"
        say(f"{len(done)} of {n} finished already, skipped{extra}")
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
                os.makedirs(r.folder, exist_ok=True)
                log = open(os.path.join(r.folder, "stdout.log"), "w")
                script = os.path.join(ROOT, r.script)
                p = subprocess.Popen([yade, "-n", "-x", script, *r.args], stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, start_new_session=True)
                running[p] = (r, time.time(), log)
            time.sleep(poll_s)
            for p in [p for p in running if p.poll() is not None]:
                r, t0, log = running.pop(p)
                log.close()
                finished += 1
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
        say(f"{n} cases: {complete} complete, {failed} failed, {n - complete - failed} not run or stopped, "
            f"wall {_duration(time.time() - t_start)}")
        return 128 + exc.signum
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    say(f"{n} cases: {complete} complete{f' ({copied} copied)' if copied else ''}, {failed} failed, "
        f"wall {_duration(time.time() - t_start)}")
    return 0 if failed == 0 else 1


def plan(runs, reuse_from=None, out=None):
    """Print, one line per run, what `run` would do with it: finished, copy from <folder>,
    or run; then the counts.  Runs nothing; returns 0."""
    out = out or sys.stdout
    counts = dict(finished=0, copy=0, run=0)
    for c in classify(runs, reuse_from):
        if c.kind == "finished":
            what = "finished" if c.status == "complete" else f"finished, {c.status} (not run again)"
        elif c.kind == "copy":
            with open(os.path.join(c.donor, "summary.json")) as fh:
                rev = str(json.load(fh).get("git_rev", "?"))[:8]
            what = f"copy from {os.path.relpath(c.donor, reuse_from)} (git {rev})"
        else:
            what = "run"
        counts[c.kind] += 1
        print(f"{c.run.name} {what}", file=out)
    print(f"{len(runs)} cases: {counts['finished']} finished, {counts['copy']} to copy, {counts['run']} to run",
          file=out)
    return 0


def _floats(text):
    return [float(x) for x in text.replace(",", " ").split()]


def make_parser():
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.study", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)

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
    p = sub.add_parser("run", help="run the study's unfinished cases")
    common(p, grid=True)
    p.add_argument("--jobs", type=int, default=2, help="cases at a time (default 2)")
    p.add_argument("--dry-run", dest="dry_run", action="store_true",
                   help="print what run would do with each case (finished, copy from <folder>, run) "
                        "and run nothing")
    p.add_argument("--no-reuse", dest="reuse", action="store_false",
                   help="run every unfinished case, even one whose identical run is complete elsewhere "
                        "under --results (default: copy it; yade_scripts/reuse.py)")
    common(sub.add_parser("list", help="the study's folders, one a line"), grid=True)
    common(sub.add_parser("root", help="the study's folder"))
    p = sub.add_parser("table", help="the study's yade-batch table")
    p.add_argument("study")
    p.add_argument("--preset", default=None)
    p.add_argument("--seeds", type=int, default=None)
    p = sub.add_parser("folder", help="the folder of one case (make case)")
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
            if args.bags not in (0, 1, 3):
                raise ValueError(f"--bags={args.bags} is not accepted (accepted: 0, 1, 3)")
            print(case_dir(args.preset, args.delta, args.sigma3, args.bags, results=args.results, seed=args.seed))
            return 0
        if args.command == "table":
            sys.stdout.write(S.table(args.study, args.preset, args.seeds))
            return 0
        study = S.get(args.study)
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
    except ValueError as exc:
        print(f"study.py: error: {exc}", file=sys.stderr)
        return 2
    if args.dry_run:
        return plan(runs, reuse_from=args.results if args.reuse else None)
    return run_all(runs, jobs=args.jobs, reuse_from=args.results if args.reuse else None)


if __name__ == "__main__":
    sys.exit(main())
