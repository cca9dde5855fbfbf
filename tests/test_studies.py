"""bagmodel/studies.toml and its runner, no YADE: validation, the folders and arguments each
study expands into (today's layout), the yade-batch table, and yade_scripts/study.py run
against a stub yade (skip, one line per case, summary, exit status, SIGTERM)."""
import copy
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import tomllib

import pytest

from bagmodel import studies as S

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = sys.executable
with open(S.STUDIES_FILE, "rb") as _fh:
    RAW = tomllib.load(_fh)


# ------------------------------------------------------------------ load and validate

def test_every_study_loads_and_expands():
    st = S.load()
    assert set(st) == {"matrix", "demo", "calibration", "calibration-smooth", "square", "strength-sweep", "accuracy",
                       "stability", "interfaces-fabric", "interfaces-bag", "interfaces-both"}
    for name in st:
        runs = S.expand(name)
        assert runs and len({r.folder for r in runs}) == len(runs), name


def test_unknown_study_is_one_line_naming_it_and_the_accepted():
    with pytest.raises(ValueError) as e:
        S.get("matrx")
    msg = str(e.value)
    assert "\n" not in msg and "'matrx'" in msg and "accepted: matrix, demo" in msg


def bad(mutate):
    data = copy.deepcopy(RAW)
    mutate(data)
    with pytest.raises(ValueError) as e:
        S.parse(data, source="studies.toml")
    assert "\n" not in str(e.value)
    return str(e.value)


@pytest.mark.parametrize("mutate, needles", [
    (lambda d: d["matrix"].update(kind="lattice"), ["[matrix]", "kind = 'lattice'", "grid, settings, named"]),
    (lambda d: d["matrix"].update(deltas=[0, 120]), ["[matrix]", "deltas = [0, 120]", "[0, 90]"]),
    (lambda d: d["matrix"].update(deltass=[0]), ["[matrix]", "unknown key 'deltass'", "accepted: description"]),
    (lambda d: d["strength-sweep"].update(case_folder="{case}"),
     ["[strength-sweep]", "case_folder = '{case}'", "{seed} when there is more than one seed"]),
    (lambda d: d["square"].update(set=["geometry.specimen square"]),
     ["[square]", "set = ['geometry.specimen square']", "'KEY=VALUE'"]),
    (lambda d: d["accuracy"]["settings"]["ref"].update(cases=["calib", "x30"]),
     ["[accuracy].settings.ref", "cases = 'x30'", "'calib' or 'd<δ>'"]),
    (lambda d: d["accuracy"]["order"].remove("link_backend"), ["[accuracy]", "order = ", "missing link_backend"]),
    (lambda d: d["accuracy"]["settings"]["bag_density_1"].update(cases=["calib", "d0"]),
     ["settings.bag_density_1", "cases = ['calib', 'd0']", "no 'calib' when borrow_calibration"]),
    (lambda d: d["accuracy"]["settings"]["rate_x2_seed_2"].update(knob="rate_x3"),
     ["settings.rate_x2_seed_2", "knob = 'rate_x3'", "its own knob"]),
    (lambda d: d["accuracy"]["settings"]["seed_3"].update(seed=2),
     ["settings.seed_3", "seed = 2", "not already run for knob 'ref' (by seed_2)"]),
    (lambda d: d["stability"]["cases"]["delta0"].update(bags=7), ["cases.delta0", "bags = 7", "one of 0, 1, 2, 3, 4, 5, 6"]),
    (lambda d: d["stability"]["cases"]["delta0"].update(in_suite="no"), ["cases.delta0", "in_suite = 'no'"]),
])
def test_bad_entry_names_key_value_and_what_is_accepted(mutate, needles):
    msg = bad(mutate)
    for n in needles:
        assert n in msg, (n, msg)


def test_the_suite_runs_every_extreme_and_leaves_only_inner_points_to_make_stability():
    """in_suite = false marks an inner point of the stability study: never δ = 0 or 90°,
    σ3 = 10 or 1000 kPa, the unconfined bag, a bag strength or dt = 1.0 x critical."""
    cases = S.get("stability").cases
    inner = {n for n, c in cases.items() if not c["in_suite"]}
    assert inner and inner < set(cases)
    for n in inner:
        c = cases[n]
        assert 0 < c["delta"] < 90 or any(s.startswith("dt_safety=") and float(s.split("=")[1]) < 1.0
                                          for s in c["set"]), n
        assert c["sigma3"] == 100 and c["bags"] == 3, n


def test_deltas_override_is_validated_and_only_for_grids():
    with pytest.raises(ValueError, match=r"deltas = \[-5\.0\] is not accepted \(a list of distinct numbers in \[0, inf\]\)"):
        S.expand("matrix", deltas=[-5.0])
    with pytest.raises(ValueError, match=r"sigma3s = \[\] is not accepted"):
        S.expand("matrix", sigma3s=[])
    with pytest.raises(ValueError, match="only for a grid study"):
        S.expand("accuracy", deltas=[0])


# ------------------------------------------------------------------ expansion: today's folders and args

def args_of(r):
    return " ".join(r.args)


def test_matrix_expands_to_seed_named_folders_and_commands():
    """fast runs every case of the matrix with 3 packings, seed 1 first; each folder names its seed."""
    runs = S.expand("matrix", preset="fast", results="results")
    names = [r.name for r in runs]
    one_seed = [f"d{d}_s{s}" for d in (0, 5, 15, 30, 45) for s in (100, 200, 300)] + \
        ["calib_s100", "calib_s200", "calib_s300"]
    assert names == [f"{n}_seed{k}" for k in (1, 2, 3) for n in one_seed]
    assert runs[0].folder == "results/fast/d0_s100_seed1"
    assert args_of(runs[0]) == ("--delta 0 --sigma3 100 --preset fast --bags 3 --seed 1 "
                                "--out results/fast/d0_s100_seed1")
    assert args_of(runs[-1]) == ("--delta 0 --sigma3 300 --preset fast --bags 0 --seed 3 "
                                 "--out results/fast/calib_s300_seed3")
    assert all(r.script == "yade_scripts/biaxial.py" and r.done == "summary.json" for r in runs)
    part = S.expand("matrix", preset="tiny", results="/r", deltas=[999, 0], sigma3s=[100])
    assert [r.folder for r in part] == ["/r/tiny/d999_s100_seed1", "/r/tiny/d0_s100_seed1",
                                        "/r/tiny/calib_s100_seed1"]


def test_seeds_default_per_preset_and_seeds_override():
    """SEEDS=N (--seeds N) runs seeds 1..N of a grid study; the default is the study's number
    for the preset (1 for smoke, 3 for fast); N = 2 holds the folders of N = 1."""
    assert S.study_seeds(S.get("matrix"), "smoke") == (1,)
    assert S.study_seeds(S.get("matrix"), "fast") == (1, 2, 3)
    one = {r.folder for r in S.expand("demo", n_seeds=1)}
    two = {r.folder for r in S.expand("demo", n_seeds=2)}
    assert len(one) == 9 and len(two) == 18 and one < two
    assert {f.rsplit("_seed", 1)[1] for f in two} == {"1", "2"}
    with pytest.raises(ValueError, match=r"SEEDS/--seeds=0 is not accepted \(accepted: an integer >= 1\)"):
        S.expand("matrix", n_seeds=0)
    with pytest.raises(ValueError, match=r"fixed seeds \[1, 2\]: SEEDS/--seeds=3 is not accepted"):
        S.expand("strength-sweep", n_seeds=3)
    with pytest.raises(ValueError, match="accepted only for a grid study"):
        S.expand("accuracy", n_seeds=2)


def test_demo_square_sweep_and_calibration_folders():
    demo = S.expand("demo")
    assert [r.folder for r in demo] == [f"results/smoke/d{d}_s{s}_seed1" for d in (0, 45) for s in (100, 200, 300)] + \
        [f"results/smoke/calib_s{s}_seed1" for s in (100, 200, 300)]
    assert all("--preset smoke" in args_of(r) for r in demo)
    sq = S.expand("square", preset="fast", n_seeds=1)
    assert sorted(r.folder for r in sq) == sorted(f"results/fast-square/{c}_s{s}_seed1" for c in ("d0", "calib")
                                                  for s in (100, 200, 300))
    assert all(args_of(r).endswith(f"--set geometry.specimen=square --out {r.folder}") for r in sq)
    sw = S.expand("strength-sweep", preset="fast")
    assert [r.name for r in sw] == [f"seed{n}/d0_s{s}" for n in (1, 2) for s in (100, 200, 300)]
    assert args_of(sw[3]) == ("--delta 0 --sigma3 100 --preset fast --bags 3 --seed 2 "
                              "--set bag.tensile_strength_N_per_m=1e12 "
                              "--out results/strength-sweep/fast/seed2/d0_s100")
    assert [r.name for r in S.expand("calibration", preset="smoke")] == \
        ["calib_s100_seed1", "calib_s200_seed1", "calib_s300_seed1"]


# the accuracy map on the fitted specimen: every knob of fast, 3 paired seeds each
C, D0, D30, D45 = "calib_s100", "d0_s100", "d30_s100", "d45_s100"
KNOBS = {   # knob: (its --set, its cases)
    "ref": ("", [C, D0, D30, D45]),
    "stiffness_1.0": ("--set stiffness_scale=1.0", [C, D0, D30, D45]),
    "stiffness_1.0_soft_prep": ("--set stiffness_scale=1.0 --set prep_stiffness_scale=0.1", [C, D0, D30, D45]),
    "rate_half": ("--set axial_strain_rate_per_s=0.2", [C, D0, D30, D45]),
    "clearance_0.04": ("--set geometry.wall_clearance_m=0.04", [C, D0, D30, D45]),
    "size_1.0": ("--set size_scale=1.0", [C, D0, D30, D45]),
    "rate_x2": ("--set axial_strain_rate_per_s=0.8", [C, D0, D30, D45]),
    "size_2.0": ("--set size_scale=2.0", [C, D0, D30, D45]),
    "dt_0.25": ("--set dt_safety=0.25", [C, D0, D45]),
    "damping_0.10": ("--set damping_scale=0.10", [C, D0, D45]),
    "bag_density_1": ("--set bag_density_scale=1.0", [D0, D30, D45]),
}


def setting_name(knob, seed):
    return knob if seed == 1 else (f"seed_{seed}" if knob == "ref" else f"{knob}_seed_{seed}")


def test_accuracy_map_every_knob_at_three_paired_seeds_in_a_usable_order():
    """Every knob at seeds 1-3 and the link comparison, each setting's cases together;
    a knob's seed N never before the reference's seed N (its pair), nor before its own
    seed N - 1; the one-seed map of the cheap knobs first; the seeds of the knobs that
    could make fast cheaper (rate_x2, size_2.0) before the costly finer knobs."""
    runs = S.expand("accuracy", preset="fast", results="results")
    names = [r.name for r in runs]
    expected = ["link_backend"] + [f"{setting_name(k, seed)}/{c}" for seed in (1, 2, 3)
                                   for k, (_, cases) in KNOBS.items() for c in cases]
    assert sorted(names) == sorted(expected) and len(names) == len(set(names))
    first = {}
    for i, n in enumerate(names):
        first.setdefault(n.split("/")[0], i)
    for knob, (_, cases) in KNOBS.items():
        for seed in (1, 2, 3):
            name = setting_name(knob, seed)
            idx = [names.index(f"{name}/{c}") for c in cases]
            assert idx == list(range(idx[0], idx[0] + len(cases))), name        # together, in order
            assert first[name] >= first[setting_name("ref", seed)], name
            if seed > 1:
                assert first[name] > first[setting_name(knob, seed - 1)], name
    assert names[:4] == ["ref/" + c for c in KNOBS["ref"][1]]
    cheap_one_seed = ["rate_x2", "size_2.0", "rate_half", "clearance_0.04"]
    assert max(first[k] for k in cheap_one_seed) < first["seed_2"]
    deciding = [setting_name(k, s) for k in ("ref", "rate_x2", "size_2.0") for s in (2, 3)]
    assert max(first[k] for k in deciding) < min(first[k] for k in ("stiffness_1.0", "bag_density_1", "size_1.0"))
    by = {r.name: r for r in runs}
    for seed in (1, 2, 3):
        for knob, (sets, cases) in KNOBS.items():
            for c in cases:
                name = setting_name(knob, seed)
                a = args_of(by[f"{name}/{c}"])
                assert f"--seed {seed} " in a, (name, a)
                assert a.endswith((sets + " " if sets else "") + f"--out results/accuracy/{name}/{c}"), (name, a)
                assert ("--bags 0" in a) == (c == C)
    lb = by["link_backend"]
    assert lb.script == "yade_scripts/native_compare.py" and lb.done == "native_vs_python_fast_d0_s100.json"
    assert args_of(lb) == ("--preset fast --delta 0 --sigma3 100 --variants python_perturbed,native --no-docs "
                           "--out results/accuracy/link_backend")


def test_accuracy_roles_pairing_and_borrowing_are_declared():
    a = S.get("accuracy")
    assert a.reference == "ref" and a.rate_half == "rate_half"
    assert a.role("seed_3") == ("ref", 3) and a.role("rate_x2_seed_2") == ("rate_x2", 2)
    assert a.role("stiffness_1.0") == ("stiffness_1.0", 1) and a.role("not_declared") is None
    borrowers = sorted(k for k in a.settings if a.lender(k))
    assert borrowers == ["bag_density_1", "bag_density_1_seed_2", "bag_density_1_seed_3"]
    assert a.lender("bag_density_1_seed_3") == "seed_3" and a.lender("bag_density_1") == "ref"
    assert a.lender("rate_x2") is None and a.lender("clearance_0.04_seed_2") is None


def test_matrix_table_is_the_generated_one():
    with open(os.path.join(ROOT, "yade_scripts", "matrix.table")) as fh:
        committed = fh.read()
    assert committed == S.table("matrix", "fast"), \
        "regenerate: python3 -m yade_scripts.study table matrix --preset fast > yade_scripts/matrix.table"
    p = subprocess.run([PY, "-m", "yade_scripts.study", "table", "matrix", "--preset", "fast"], cwd=ROOT,
                       capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout == committed
    rows = [ln.split() for ln in committed.splitlines() if ln and not ln.startswith("#")]
    assert rows[0] == ["description", "delta", "sigma3", "preset", "bags", "seed"] and len(rows) == 1 + 3 * 18
    assert rows[1] == ["d0_s100_seed1", "0", "100", "'fast'", "3", "1"]
    assert rows[-1] == ["calib_s300_seed3", "0", "300", "'fast'", "0", "3"]
    with pytest.raises(ValueError, match="not accepted for a yade-batch table"):
        S.table("square")


# ------------------------------------------------------------------ the runner, with a stub yade

STUB = """#!/usr/bin/python3
import json, os, sys, time
sys.path.insert(0, os.getcwd())        # the repository the runner runs in
from bagmodel.case_identity import CaseRequest
a = sys.argv[1:]
out = a[a.index("--out") + 1]
delta = float(a[a.index("--delta") + 1])
print("stub", os.environ.get("OMP_NUM_THREADS"), " ".join(a), flush=True)
with open(os.path.join(out, "stub.pid"), "w") as fh:
    fh.write(str(os.getpid()))
time.sleep(float(os.environ.get("STUB_SLEEP", "0")))
if a[a.index("--sigma3") + 1] == os.environ.get("STUB_LOCKED_SIGMA3"):   # as run_case when another run holds --out
    print(f"biaxial.py: error: --out={out!r} is in use by another run", file=sys.stderr)
    sys.exit(4)
if delta == 45:
    sys.exit(3)
with open(os.path.join(out, "summary.json"), "w") as fh:
    req = CaseRequest.from_args(a)[0]     # the identity biaxial.py records
    json.dump(dict(status="complete", strength_kPa=200.0 + delta + float(a[a.index("--sigma3") + 1]) / 100,
                   failure="peak", delta_deg=req.delta_deg, sigma3_kPa=req.sigma3_kPa, n_bags=req.n_bags,
                   seed=req.seed, preset=req.preset, overrides=req.override_dict,
                   parameters=req.load_preset().as_dict()), fh)
"""


@pytest.fixture
def stub(tmp_path):
    path = tmp_path / "fake-yade"
    path.write_text(STUB)
    path.chmod(0o755)
    return dict(env=dict(os.environ, YADE=str(path)), res=str(tmp_path / "res"))


def runner(stub, *args, timeout=60, extra_env=None):
    env = dict(stub["env"], **(extra_env or {}))
    return subprocess.run([PY, "-m", "yade_scripts.study", "run", *args, "--results", stub["res"]],
                          cwd=ROOT, capture_output=True, text=True, env=env, timeout=timeout)


def write_summary(folder, status="complete", preset=None, overrides=None):
    """A finished run's summary.json recording the identity its folder names (δ, σ3, bags,
    seed from the name; the preset from the parent folder's name unless given)."""
    from bagmodel.cases import parse_case
    from bagmodel.parameters import load_preset
    kind, delta, sigma3, seed = parse_case(os.path.basename(folder))
    preset = preset or os.path.basename(os.path.dirname(folder))
    params = json.loads(json.dumps(load_preset(preset, overrides=overrides).as_dict(), default=str))
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "summary.json"), "w") as fh:
        json.dump(dict(status=status, strength_kPa=1.0, delta_deg=delta or 0.0, sigma3_kPa=sigma3,
                       n_bags=3 if kind == "bagged" else 0, seed=seed if seed is not None else 1, preset=preset,
                       overrides=overrides or {}, parameters=params), fh)


def test_runner_skips_reports_each_case_and_fails_on_a_failed_case(stub):
    res = stub["res"]
    write_summary(os.path.join(res, "smoke", "d0_s100_seed1"))
    write_summary(os.path.join(res, "smoke", "calib_s300_seed1"))
    before = os.stat(os.path.join(res, "smoke", "d0_s100_seed1", "summary.json")).st_mtime_ns
    p = runner(stub, "demo", "--jobs", "2")
    lines = p.stdout.splitlines()
    assert p.returncode == 1, p.stdout + p.stderr
    assert lines[0] == "2 of 9 finished already, skipped"
    case_lines = lines[1:-1]
    assert [ln.split()[0] for ln in case_lines] == [f"[{i}/9]" for i in range(3, 10)]
    done = {ln.split()[1]: ln for ln in case_lines}
    assert set(done) == {"d0_s200_seed1", "d0_s300_seed1", "d45_s100_seed1", "d45_s200_seed1", "d45_s300_seed1", "calib_s100_seed1", "calib_s200_seed1"}
    assert re.fullmatch(r"\[\d/9\] d0_s300_seed1 complete in \d+ s: strength 203\.0 kPa, peak", done["d0_s300_seed1"])
    f = os.path.join(res, "smoke", "d45_s200_seed1")
    assert re.fullmatch(rf"\[\d/9\] d45_s200_seed1 failed \(exit 3\) in \d+ s: see {re.escape(f)}/run.log and stdout.log",
                        done["d45_s200_seed1"])
    assert re.fullmatch(r"9 cases: 6 complete, 3 failed, wall \d+ s", lines[-1])
    # skipped: untouched; run: its own stdout.log, one thread, the study's arguments
    assert os.stat(os.path.join(res, "smoke", "d0_s100_seed1", "summary.json")).st_mtime_ns == before
    assert not os.path.exists(os.path.join(res, "smoke", "d0_s100_seed1", "stdout.log"))
    with open(os.path.join(res, "smoke", "calib_s200_seed1", "stdout.log")) as fh:
        log = fh.read()
    assert log.startswith("stub 1 -n -x ") and "yade_scripts/biaxial.py --delta 0 --sigma3 200 --preset smoke " \
        "--bags 0 --seed 1 --out " in log
    # again: only the failed ones run, and fail again
    p = runner(stub, "demo", "--jobs", "1")
    assert p.returncode == 1 and p.stdout.splitlines()[0] == "6 of 9 finished already, skipped", p.stdout
    assert p.stdout.count(" failed (exit 3)") == 3 and "[7/9] d45_s100_seed1 failed" in p.stdout


def test_runner_all_complete_exits_0_and_an_earlier_blowup_is_not_hidden(stub):
    p = runner(stub, "calibration", "--preset", "tiny")
    assert p.returncode == 0, p.stdout + p.stderr
    assert re.search(r"^3 cases: 3 complete, 0 failed, wall \d+ s$", p.stdout, re.M)
    p = runner(stub, "calibration", "--preset", "tiny")
    assert p.returncode == 0 and p.stdout.splitlines()[0] == "3 of 3 finished already, skipped"
    write_summary(os.path.join(stub["res"], "tiny", "calib_s200_seed1"), status="blowup")
    p = runner(stub, "calibration", "--preset", "tiny")
    assert p.returncode == 1 and "calib_s200_seed1 (blowup)" in p.stdout.splitlines()[0], p.stdout
    assert "3 cases: 2 complete, 1 failed" in p.stdout


def test_seeds_2_study_skips_what_a_seeds_1_study_finished(stub):
    """SEEDS=1 then SEEDS=2: the second run starts only the seed-2 cases, into folders that
    name the seed, and leaves every seed-1 run untouched."""
    res = stub["res"]
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1")
    assert p.returncode == 0, p.stdout + p.stderr
    seed1 = {n: os.stat(os.path.join(res, "tiny", n, "summary.json")).st_mtime_ns
             for n in ("calib_s100_seed1", "calib_s200_seed1", "calib_s300_seed1")}
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "2")
    assert p.returncode == 0, p.stdout + p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "3 of 6 finished already, skipped"
    assert sorted(ln.split()[1] for ln in lines[1:-1]) == ["calib_s100_seed2", "calib_s200_seed2", "calib_s300_seed2"]
    for n, t in seed1.items():
        assert os.stat(os.path.join(res, "tiny", n, "summary.json")).st_mtime_ns == t, n
    with open(os.path.join(res, "tiny", "calib_s200_seed2", "stdout.log")) as fh:
        assert "--seed 2 --out " in fh.read()


def test_runner_runs_jobs_in_parallel(stub):
    """--jobs 3: the three runs are under way at once: each started (its stub.pid written)
    before any finished (its summary.json written after a 3 s sleep).  Judged by the runs'
    own start and end, not by a wall time, which a loaded machine stretches."""
    p = runner(stub, "calibration", "--preset", "tiny", "--sigma3s", "100 200 300", "--jobs", "3",
               extra_env=dict(STUB_SLEEP="3"))
    assert p.returncode == 0, p.stdout + p.stderr
    folders = [os.path.join(stub["res"], "tiny", f"calib_s{s}_seed1") for s in (100, 200, 300)]
    starts = [os.stat(os.path.join(f, "stub.pid")).st_mtime for f in folders]
    ends = [os.stat(os.path.join(f, "summary.json")).st_mtime for f in folders]
    assert max(starts) < min(ends), (starts, ends)


def test_runner_bad_input_is_one_line_exit_2(stub):
    for args, needle in ((["nosuch"], "study 'nosuch' is not defined"),
                         (["matrix", "--preset", "nosuch"], "--preset='nosuch' is not defined"),
                         (["matrix", "--jobs", "0"], "--jobs=0 is not accepted")):
        p = runner(stub, *args)
        err = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(err) == 1 and needle in err[0], (args, p.stderr)
    assert not os.path.exists(stub["res"])


def test_sigterm_stops_the_running_cases(stub):
    env = dict(stub["env"], STUB_SLEEP="120")
    proc = subprocess.Popen([PY, "-m", "yade_scripts.study", "run", "calibration", "--preset", "tiny",
                             "--jobs", "2", "--results", stub["res"]], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    pidfiles = [os.path.join(stub["res"], "tiny", c, "stub.pid") for c in ("calib_s100_seed1", "calib_s200_seed1")]
    t0 = time.time()
    while not all(os.path.exists(f) and open(f).read() for f in pidfiles):
        assert time.time() - t0 < 30 and proc.poll() is None, "the stubs did not start"
        time.sleep(0.1)
    pids = [int(open(f).read()) for f in pidfiles]
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM, out + err
    assert "interrupted: stopped 2 running case(s): calib_s100_seed1, calib_s200_seed1" in out
    for pid in pids:
        t0 = time.time()
        while os.path.exists(f"/proc/{pid}") and time.time() - t0 < 5:
            time.sleep(0.1)
        assert not os.path.exists(f"/proc/{pid}"), f"stub {pid} still running"
    assert not os.path.exists(os.path.join(stub["res"], "tiny", "calib_s300"))     # never started


def test_list_root_and_folder_subcommands():
    def run(*a):
        p = subprocess.run([PY, "-m", "yade_scripts.study", *a], cwd=ROOT, capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        return p.stdout.split()
    assert run("list", "strength-sweep", "--preset", "tiny")[:2] == [
        "results/strength-sweep/tiny/seed1/d0_s100", "results/strength-sweep/tiny/seed1/d0_s200"]
    assert run("root", "square", "--preset", "fast", "--results", "/x") == ["/x/fast-square"]
    assert run("folder", "--delta", "30.0", "--sigma3", "100", "--preset", "fast") == ["results/fast/d30_s100_seed1"]
    assert run("folder", "--delta", "7", "--sigma3", "100", "--bags", "0", "--preset", "p", "--seed", "4") == ["results/p/calib_s100_seed4"]


def test_make_targets_pass_seeds_to_the_runner():
    """make matrix/paper/demo SEEDS=N hand --seeds N to the study runner; without SEEDS the
    study's own number for the preset is used (no --seeds); make case names the seed."""
    def dry(*a):
        p = subprocess.run(["make", "-n", *a], cwd=ROOT, capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        return p.stdout
    assert "--seeds 2" in dry("matrix", "PRESET=tiny", "SEEDS=2")
    assert "--seeds 3" in dry("paper", "PRESET=tiny", "SEEDS=3")
    assert "--seeds" not in dry("paper", "PRESET=fast")
    assert "--seeds 2" in dry("demo", "SEEDS=2")
    assert "folder --delta 30 --sigma3 100 --bags 3 --seed 2" in dry("case", "DELTA=30", "SIGMA3=100", "SEED=2")
    # pricing a study writes under the results, never over the document of record unless asked
    assert "--doc results/cost.md --json results/cost.json" in dry("cost")
    assert "docs/cost.md" not in dry("cost", "RESULTS=/x") and "study_projection" not in dry("cost")
    assert "--doc docs/cost.md --json results/bench/study_projection.json" in dry("cost", "COST_DOC=docs/cost.md")
    # a user's study file is priced instead of a study of studies.toml
    f = dry("cost", "FILE=docs/examples/bag-60x15.toml")
    assert '--file "docs/examples/bag-60x15.toml"' in f and "--study" not in f


def write_donor(folder, preset="tiny", delta=0.0, sigma3=100.0, bags=0, seed=1, overrides=None, status="complete",
                **extra):
    """A finished run's folder as biaxial.py leaves it: summary.json naming its case, its
    parameters and the hash of the mechanics it ran (today's, unless ``extra`` says
    otherwise), beside a series.csv, a stdout.log and a vtk/ folder."""
    from bagmodel.parameters import load_preset
    from bagmodel.records import code_hash
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "series.csv"), "w") as fh:
        fh.write("step,eps1\n0,0.0\n")
    with open(os.path.join(folder, "stdout.log"), "w") as fh:
        fh.write("the donor's own log\n")
    os.makedirs(os.path.join(folder, "vtk"), exist_ok=True)
    params = json.loads(json.dumps(load_preset(preset, overrides=overrides).as_dict(), default=str))
    params["numerics"]["description"] = "an older wording"       # not physics: still the same case
    summary = dict(status=status, strength_kPa=123.4, failure="peak", delta_deg=delta, sigma3_kPa=sigma3,
                   n_bags=bags, seed=seed, preset=preset, parameters=params, git_rev="abcdef1234",
                   git_dirty=True, code_sha256=code_hash(),
                   checkpoint_records=params["numerics"]["checkpoint_every_records"])
    summary.update(extra)
    with open(os.path.join(folder, "summary.json"), "w") as fh:
        json.dump(summary, fh)


def test_a_case_finished_in_another_study_is_copied_not_run(stub):
    """The accuracy map's reference is the matrix's case at the same σ3 and seed: the
    runner copies it (summary gains reused_from, keeps the donor's git_rev) instead of
    running it.  No donor: other parameters, seed, status or mechanics, an unsafe time
    step, another checkpoint interval.  --no-reuse runs it."""
    res = stub["res"]
    acc = os.path.join(res, "accuracy")
    write_donor(os.path.join(acc, "ref", "calib_s100"))                                  # the same case
    write_donor(os.path.join(acc, "stiff", "calib_s200"), sigma3=200.0, overrides={"stiffness_scale": 1.0})
    write_donor(os.path.join(acc, "seed_2", "calib_s300"), sigma3=300.0, seed=2)
    write_donor(os.path.join(acc, "old", "calib_s300"), sigma3=300.0, status="blowup")
    write_donor(os.path.join(acc, "mech", "calib_s300"), sigma3=300.0, code_sha256="0" * 64)  # other mechanics
    write_donor(os.path.join(acc, "unsafe", "calib_s300"), sigma3=300.0, allow_unsafe_dt=True)
    write_donor(os.path.join(acc, "ckpt", "calib_s300"), sigma3=300.0, checkpoint_records=1)
    write_donor(os.path.join(acc, "dirty", "calib_s300"), sigma3=300.0, code_sha256=None)  # older, dirty tree
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1")
    assert p.returncode == 0, p.stdout + p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "[1/3] calib_s100_seed1 copied from accuracy/ref/calib_s100 (same case, parameters and " \
                       "mechanics, git abcdef12): strength 123.4 kPa, peak", lines
    folder = os.path.join(res, "tiny", "calib_s100_seed1")
    with open(os.path.join(folder, "summary.json")) as fh:
        s = json.load(fh)
    assert s["reused_from"] == "accuracy/ref/calib_s100" and s["git_rev"] == "abcdef1234"
    assert os.path.exists(os.path.join(folder, "series.csv")) and not os.path.exists(os.path.join(folder, "vtk"))
    assert not os.path.exists(os.path.join(folder, "stub.pid"))          # nothing ran there
    assert not [f for f in os.listdir(os.path.join(res, "tiny")) if f.startswith(".")]   # no copy left over
    for n in ("calib_s200_seed1", "calib_s300_seed1"):                   # no donor: run by the stub
        assert os.path.exists(os.path.join(res, "tiny", n, "stub.pid")), n
    assert re.search(r"^3 cases: 3 complete \(1 copied\), 0 failed, wall \d+ s$", p.stdout, re.M), p.stdout
    # --no-reuse: the same case is run
    shutil.rmtree(folder)
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1", "--sigma3s", "100", "--no-reuse")
    assert p.returncode == 0 and "copied" not in p.stdout, p.stdout
    assert os.path.exists(os.path.join(folder, "stub.pid"))


def test_an_older_run_counts_only_from_a_clean_revision_with_the_same_mechanics(tmp_path):
    """A summary without code_sha256 (written before it was recorded) stands for a new run
    only if its revision was clean and its mechanics sources there hash as today's."""
    from bagmodel.records import code_hash
    from bagmodel import case_identity as reuse
    head = subprocess.run(["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    code = reuse.CodeCheck()
    base = dict(status="complete", delta_deg=0.0, sigma3_kPa=100.0, n_bags=0, seed=1,
                parameters=json.loads(json.dumps(__import__("bagmodel.parameters", fromlist=["x"])
                                                 .load_preset("tiny").as_dict(), default=str)))
    same_tree = code_hash(head) == code.current          # false only while the mechanics are being edited
    assert (reuse.donor_key(dict(base, git_rev=head, git_dirty=False), code) is not None) == same_tree
    assert reuse.donor_key(dict(base, git_rev=head, git_dirty=True), code) is None
    assert reuse.donor_key(dict(base, git_rev=head), code) is None                 # dirty unknown
    assert reuse.donor_key(dict(base, git_rev="0" * 40, git_dirty=False), code) is None   # no such revision
    assert reuse.donor_key(dict(base, code_sha256=code.current), code) is not None


def test_a_donor_still_locked_is_not_copied_and_a_failed_copy_leaves_nothing(tmp_path, monkeypatch):
    import fcntl
    from bagmodel import case_identity as ci, studies as St
    from yade_scripts import reuse
    res = str(tmp_path / "res")
    donor = os.path.join(res, "accuracy", "ref", "calib_s100")
    write_donor(donor)
    run = [r for r in St.expand(St.get("calibration"), "tiny", res, None, None, 1) if r.name == "calib_s100_seed1"][0]
    index = ci.donors(res)
    assert ci.find_donor(run, index) == donor
    with open(os.path.join(donor, ".lock"), "a+") as fh:                 # a run still writing its outputs
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert ci.find_donor(run, index) is None
    assert ci.find_donor(run, index) == donor
    calls = []

    def failing_copy(src, dst):
        calls.append(src)
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(reuse.shutil, "copy2", failing_copy)
    with pytest.raises(OSError, match="No space left"):
        reuse.copy_run(donor, run.folder, res)
    assert calls and not os.path.exists(run.folder)
    assert not [f for f in os.listdir(os.path.dirname(run.folder)) if f.startswith(".")]


def test_reuse_refuses_runs_with_other_flags():
    from bagmodel import case_identity as reuse
    base = ["--delta", "0", "--sigma3", "100", "--preset", "tiny", "--bags", "0", "--seed", "1", "--out", "x"]
    assert reuse.run_key(base) is not None
    assert reuse.run_key(base + ["--vtk"]) is None                      # writes what a donor may lack
    assert reuse.run_key(base + ["--set", "nosuch=1"]) is None          # bad input: the run reports it
    assert reuse.run_key(base + ["--set", "stiffness_scale=1.0"]) != reuse.run_key(base)
    assert reuse.run_key(base[:-4] + ["--seed", "2", "--out", "x"]) != reuse.run_key(base)


def test_dry_run_says_what_run_would_do_and_runs_nothing(stub):
    res = stub["res"]
    write_donor(os.path.join(res, "accuracy", "ref", "calib_s100"))
    write_summary(os.path.join(res, "tiny", "calib_s200_seed1"))
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1", "--dry-run")
    assert p.returncode == 0, p.stdout + p.stderr
    write_summary(os.path.join(res, "tiny", "calib_s300_seed2"), status="blowup")
    assert p.stdout.splitlines() == ["calib_s100_seed1 copy from accuracy/ref/calib_s100 (git abcdef12)",
                                     "calib_s200_seed1 finished", "calib_s300_seed1 run",
                                     "3 cases: 1 finished, 1 to copy, 1 to run"]
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "2", "--sigma3s", "300", "--dry-run")
    assert p.stdout.splitlines()[1] == "calib_s300_seed2 finished, blowup (not run again)", p.stdout
    assert sorted(os.listdir(os.path.join(res, "tiny"))) == ["calib_s200_seed1", "calib_s300_seed2"]  # nothing run
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1", "--dry-run", "--no-reuse")
    assert p.stdout.splitlines()[0] == "calib_s100_seed1 run"


def test_runner_runs_a_case_whose_copy_failed(stub, monkeypatch):
    import io
    from bagmodel import studies as St
    from yade_scripts import reuse, study
    res = stub["res"]
    write_donor(os.path.join(res, "accuracy", "ref", "calib_s100"))

    def broken(donor, folder, results):
        raise OSError(13, "Permission denied")
    monkeypatch.setattr(reuse, "copy_run", broken)
    runs = [r for r in St.expand(St.get("calibration"), "tiny", res, None, None, 1) if r.name == "calib_s100_seed1"]
    out = io.StringIO()
    assert study.run_all(runs, jobs=1, yade=stub["env"]["YADE"], out=out, reuse_from=res) == 0
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("calib_s100_seed1: could not copy ") and lines[0].endswith(
        "([Errno 13] Permission denied); running it instead"), lines
    assert lines[1].startswith("[1/1] calib_s100_seed1 complete in ")
    assert os.path.exists(os.path.join(runs[0].folder, "stub.pid"))


def test_the_dry_run_predicts_what_the_run_does(stub):
    """Both call bagmodel.case_identity.classify: the runs the dry run says it would copy are the ones
    copied, those it would run are run, the finished are left alone."""
    res = stub["res"]
    write_donor(os.path.join(res, "accuracy", "ref", "calib_s100"))
    write_donor(os.path.join(res, "accuracy", "seed_2", "calib_s300"), sigma3=300.0, seed=2)
    write_summary(os.path.join(res, "tiny", "calib_s200_seed1"))
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "2", "--dry-run")
    plan = dict(line.split(" ", 1) for line in p.stdout.splitlines()[:-1])
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "2")
    assert p.returncode == 0, p.stdout + p.stderr
    copied = {line.split()[1] for line in p.stdout.splitlines() if " copied from " in line}
    ran = {n for n in plan if os.path.exists(os.path.join(res, "tiny", n, "stub.pid"))}
    assert copied == {n for n, what in plan.items() if what.startswith("copy")} == \
        {"calib_s100_seed1", "calib_s300_seed2"}
    assert ran == {n for n, what in plan.items() if what == "run"} and len(ran) == 3
    assert plan["calib_s200_seed1"] == "finished" and "calib_s200_seed1" not in copied | ran


# ------------------------------------------------------------------ stale runs

def _repo_copy(tmp_path):
    """The packages of this repository in a folder of their own, so a test can edit its presets."""
    repo = tmp_path / "repo"
    for pkg in ("bagmodel", "yade_scripts", "analysis"):
        shutil.copytree(os.path.join(ROOT, pkg), repo / pkg, ignore=shutil.ignore_patterns("__pycache__", "notebooks"))
    return str(repo)


def test_a_preset_edited_after_its_study_finished_makes_its_runs_stale(stub, tmp_path):
    """A study finishes; then its preset is edited.  The runner lists every run of the study as
    stale with the key that changed, runs nothing and exits 1; the analysis lists them stale
    and pools none; --rerun-stale moves each aside (kept under stale/) and runs its case."""
    repo, res = _repo_copy(tmp_path), stub["res"]

    def study(*args):
        return subprocess.run([PY, "-m", "yade_scripts.study", "run", "calibration", "--preset", "tiny",
                               "--seeds", "1", "--results", res, *args],
                              cwd=repo, capture_output=True, text=True, env=stub["env"], timeout=60)
    p = study()
    assert p.returncode == 0 and "3 cases: 3 complete, 0 failed" in p.stdout, p.stdout + p.stderr
    folders = [os.path.join(res, "tiny", f"calib_s{s}_seed1") for s in (100, 200, 300)]
    assert p.stdout.splitlines()[0] != "3 of 3 finished already, skipped"
    assert study().stdout.splitlines()[0] == "3 of 3 finished already, skipped"      # as it was
    pids = {f: open(os.path.join(f, "stub.pid")).read() for f in folders}
    presets = os.path.join(repo, "bagmodel", "presets.toml")
    text = open(presets).read()
    tiny = text.index("[presets.tiny]")
    line = text.index("axial_strain_rate_per_s = 2.0", tiny)
    with open(presets, "w") as fh:                                  # the edit: tiny sheared at half the rate
        fh.write(text[:line] + "axial_strain_rate_per_s = 1.0" + text[line + len("axial_strain_rate_per_s = 2.0"):])
    p = study()
    assert p.returncode == 1, p.stdout + p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].startswith("3 of 3 stale, kept and not run"), lines
    assert lines[0].count("numerics.axial_strain_rate_per_s 2.0 on record, 1.0 asked for") == 3, lines[0]
    assert re.fullmatch(r"3 cases: 0 complete, 0 failed, 3 stale \(kept, not run\), wall \d+ s", lines[-1]), lines
    assert {f: open(os.path.join(f, "stub.pid")).read() for f in folders} == pids     # nothing ran
    dry = study("--dry-run").stdout.splitlines()
    assert dry[0].startswith("calib_s100_seed1 stale, kept (numerics.axial_strain_rate_per_s 2.0 on record")
    assert dry[-1] == "3 cases: 0 finished, 3 stale (kept), 0 to copy, 0 to run"
    # the analysis, with the edited presets: listed as stale, none pooled (a record series to read)
    for f in folders:
        with open(os.path.join(f, "series.csv"), "w") as fh:
            fh.write("eps1,sigma1_kPa,sigma3_kPa,deviator_kPa,T_mid_N_per_m,broken_links\n"
                     + "".join(f"{e / 100},{100 + e},100,{e},0,0\n" for e in range(16)))
    a = subprocess.run([PY, "-c", "import sys; from analysis.load import load_results; "
                        "r = load_results(sys.argv[1], deltas=(), sigma3s=(100, 200, 300)); "
                        "print(len(r.complete())); [print(n, s, m) for n, s, m, _ in r.problems()]",
                        os.path.join(res, "tiny")], cwd=repo, capture_output=True, text=True, timeout=60)
    out = a.stdout.splitlines()
    assert a.returncode == 0 and out[0] == "0", a.stdout + a.stderr
    assert sum(" stale its parameters are not those of preset 'tiny' as written today" in x for x in out) == 3, out
    # --rerun-stale: moved aside, kept, and run afresh
    p = study("--rerun-stale")
    assert p.returncode == 0 and "3 cases: 3 complete, 0 failed" in p.stdout, p.stdout + p.stderr
    assert "calib_s100_seed1 stale (numerics.axial_strain_rate_per_s 2.0 on record, 1.0 asked for): moved to " \
           "stale/calib_s100_seed1" in p.stdout
    for f in folders:
        kept = os.path.join(os.path.dirname(f), "stale", os.path.basename(f))
        assert open(os.path.join(kept, "stub.pid")).read() == pids[f]            # the old run, kept whole
        s = json.load(open(os.path.join(f, "summary.json")))
        assert s["parameters"]["numerics"]["axial_strain_rate_per_s"] == 1.0       # the new run
    assert study().stdout.splitlines()[0] == "3 of 3 finished already, skipped"


def test_the_interface_studies_run_fewer_seeds_where_slip_cannot_govern():
    """seeds_at_most: δ = 0° at seed 1 only, δ = 30° and 45° at seeds 1..3 (fast), every run with
    the study's friction; a key that is not one of the study's δ is refused in one line."""
    runs = S.expand("interfaces-both", "fast")
    by = {}
    for r in runs:
        a = dict(zip(r.args[::2], r.args[1::2]))
        by.setdefault(float(a["--delta"]), set()).add(r.seed)
        assert "contacts.particle_bag.mu=0.5" in r.args and "contacts.bag_interface.mu=0.5" in r.args
    assert by == {0.0: {1}, 30.0: {1, 2, 3}, 45.0: {1, 2, 3}} and len(runs) == 21
    assert {len(S.expand(n, "smoke")) for n in ("interfaces-fabric", "interfaces-bag", "interfaces-both")} == {9}
    bad = dict(RAW["interfaces-both"], seeds_at_most={"15": 1})
    with pytest.raises(ValueError) as e:
        S.parse({"x": bad})
    assert "\n" not in str(e.value) and "seeds_at_most" in str(e.value) and "'15'" in str(e.value)


def test_a_case_another_run_holds_is_left_to_it_and_its_log_kept(stub):
    """Two runners on one study: a case whose folder lock another process holds is reported as
    in use, not as failed, and neither started nor its stdout.log truncated; the runner exits 1
    (the study is not finished here).  A run that takes the folder between the runner's probe
    and its own start (exit 4) is counted the same, and the log it appends to is kept.  Once
    the lock is free the same command runs that case alone."""
    import fcntl
    res = stub["res"]
    folder = os.path.join(res, "tiny", "calib_s200_seed1")
    os.makedirs(folder)
    with open(os.path.join(folder, "stdout.log"), "w") as fh:
        fh.write("the other run's log\n")
    lock = open(os.path.join(folder, ".lock"), "a+")
    fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    try:
        p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1", "--jobs", "1")
    finally:
        lock.close()
    lines = p.stdout.splitlines()
    assert p.returncode == 1, p.stdout + p.stderr
    assert "[2/3] calib_s200_seed1 in use by another run: left to it, not run here" in lines, lines
    assert not any("failed (" in x for x in lines), lines
    assert lines[-1].startswith("3 cases: 2 complete, 0 failed, 1 in use by another run (not finished here), wall ")
    with open(os.path.join(folder, "stdout.log")) as fh:
        assert fh.read() == "the other run's log\n"
    assert not os.path.exists(os.path.join(folder, "stub.pid"))
    # taken between the probe and the start: the run exits 4 and the other run's log is kept
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1", "--jobs", "1",
               extra_env={"STUB_LOCKED_SIGMA3": "200"})
    assert p.returncode == 1, p.stdout + p.stderr
    assert p.stdout.splitlines()[1] == "[3/3] calib_s200_seed1 in use by another run: left to it, not run here"
    with open(os.path.join(folder, "stdout.log")) as fh:
        log = fh.read()
    assert log.startswith("the other run's log\n") and "is in use by another run" in log, log
    p = runner(stub, "calibration", "--preset", "tiny", "--seeds", "1", "--jobs", "1")
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.splitlines()[0] == "2 of 3 finished already, skipped"
    assert p.stdout.splitlines()[1].startswith("[3/3] calib_s200_seed1 complete in ")
