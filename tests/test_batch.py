"""`make matrix` as a batch (yade_scripts/study.py): two cases at a time give the serial
results, finished cases are skipped, unfinished ones rerun, and a failing case neither stops
the others nor goes unreported.

Uses the `plumbing` preset (the tiny scene, prepared short) on one δ and one σ3 (two cases: d0_s100_seed1 and calib_s100_seed1),
each into its own results folder; about 25 s on this machine's 2 cores.
"""
import json
import os
import re
import shutil
import subprocess
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = ("d0_s100_seed1", "calib_s100_seed1")
SAME = ("strength_kPa", "eps1_at_failure", "failure", "T_mid_at_failure_N_per_m",
        "T_bags_at_failure_N_per_m", "broken_links_final", "steps", "dt_s", "n_bodies", "status")

pytestmark = pytest.mark.skipif(shutil.which("yade") is None or shutil.which("make") is None,
                                reason="yade or make is not installed")


def make(results, *extra, deltas="0", jobs=1, timeout=600):
    # JOBS runs cases side by side; make's own -j is passed too, and must change nothing
    cmd = ["make", "-C", ROOT, "--no-print-directory"] + (["-j%d" % jobs] if jobs > 1 else []) + \
          ["matrix", "PRESET=plumbing", f"DELTAS={deltas}", "SIGMA3S=100", f"RESULTS={results}", f"JOBS={jobs}"] \
        + list(extra)
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    p.wall = time.time() - t0
    return p


def summary(results, case):
    with open(os.path.join(results, "plumbing", case, "summary.json")) as fh:
        return json.load(fh)


def series_body(results, case):
    """series.csv without its provenance line (which holds the git revision)."""
    with open(os.path.join(results, "plumbing", case, "series.csv")) as fh:
        return fh.readlines()[1:]


def stamp(results, case):
    """(summary mtime, run.log size) of a case: both change whenever the case runs."""
    d = os.path.join(results, "plumbing", case)
    return os.stat(os.path.join(d, "summary.json")).st_mtime_ns, os.path.getsize(os.path.join(d, "run.log"))


def out(p):
    return f"exit {p.returncode}\n--- stdout\n{p.stdout[-3000:]}\n--- stderr\n{p.stderr[-3000:]}"


@pytest.fixture(scope="module")
def batches(tmp_path_factory):
    serial = str(tmp_path_factory.mktemp("serial"))
    parallel = str(tmp_path_factory.mktemp("parallel"))
    ps = make(serial)
    pp = make(parallel, jobs=2)
    return dict(serial=serial, parallel=parallel, ps=ps, pp=pp)


def line(case, what):
    return re.compile(rf"^\[\d+/\d+\] {re.escape(case)} {what} in \d+ (s|min)", re.M)


def test_serial_and_parallel_batches_agree(batches):
    """(a) at one thread per case the code is deterministic: JOBS=2 changes nothing."""
    for p in (batches["ps"], batches["pp"]):
        assert p.returncode == 0, out(p)
    for case in CASES:
        a, b = summary(batches["serial"], case), summary(batches["parallel"], case)
        assert a["status"] == "complete", case
        for k in SAME:
            assert a.get(k) == b.get(k), (case, k, a.get(k), b.get(k))
        assert series_body(batches["serial"], case) == series_body(batches["parallel"], case), case
    for p in (batches["ps"], batches["pp"]):
        for case in CASES:
            assert line(case, r"complete").search(p.stdout), out(p)
        assert re.search(r"^2 cases: 2 complete, 0 failed, wall", p.stdout, re.M), out(p)


def test_rerun_skips_finished_cases(batches):
    """(b) a second `make matrix` runs nothing: summaries and logs are untouched."""
    before = {c: stamp(batches["serial"], c) for c in CASES}
    p = make(batches["serial"])
    assert p.returncode == 0, out(p)
    assert "biaxial.py" not in p.stdout, out(p)          # no case command was issued
    assert p.stdout.startswith("2 of 2 finished already, skipped"), out(p)
    assert {c: stamp(batches["serial"], c) for c in CASES} == before
    assert p.wall < 30, p.wall


def test_unfinished_case_reruns_and_failure_is_isolated(batches):
    """(c) a case with outputs but no summary.json (a killed run) is run again;
    (d) a failing case (δ = 999°, rejected as bad input) comes first, yet the
    others still run, the status lists it with its log and the batch exits non-zero."""
    res = batches["parallel"]
    os.unlink(os.path.join(res, "plumbing", "d0_s100_seed1", "summary.json"))
    log0 = os.path.getsize(os.path.join(res, "plumbing", "d0_s100_seed1", "run.log"))
    calib0 = stamp(res, "calib_s100_seed1")
    p = make(res, deltas="999 0")
    assert p.returncode != 0, out(p)
    # (d) the failure is reported in its line, with its logs, and in the summary
    bad = os.path.join(res, "plumbing", "d999_s100_seed1")
    fail = line("d999_s100_seed1", r"failed \(exit 2\)")
    assert fail.search(p.stdout), out(p)
    assert f"see {bad}/run.log and stdout.log" in p.stdout, out(p)
    assert re.search(r"^3 cases: 2 complete, 1 failed, wall", p.stdout, re.M), out(p)
    with open(os.path.join(bad, "stdout.log")) as fh:
        assert "--delta=999 is outside the accepted range" in fh.read()
    # ... and did not stop the case listed after it: (c) d0_s100 ran again
    assert fail.search(p.stdout).start() < line("d0_s100_seed1", "complete").search(p.stdout).start(), out(p)
    s = summary(res, "d0_s100_seed1")
    assert s["status"] == "complete"
    assert os.path.getsize(os.path.join(res, "plumbing", "d0_s100_seed1", "run.log")) > log0
    ref = summary(batches["serial"], "d0_s100_seed1")
    for k in SAME:
        assert s.get(k) == ref.get(k), (k, s.get(k), ref.get(k))
    assert p.stdout.startswith("1 of 3 finished already, skipped"), out(p)
    assert stamp(res, "calib_s100_seed1") == calib0            # finished: not rerun
