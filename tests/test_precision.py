"""Seeds until the interval is tight (analysis/precision.py, yade_scripts/seeding.py): the rule
on a synthetic study with a known scatter, its budget, and the runner end to end with a stub
yade whose runs carry a known per-seed cohesion."""
import json
import math
import os
import random
import subprocess
import sys

import pytest

from analysis import precision as P
from analysis import uncertainty as U

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = sys.executable


# ------------------------------------------------------------------ the rule alone

def synthetic_intervals(per_seed):
    """δ -> the interval the report gives from per-seed c (the t-interval below 30 seeds)."""
    out = {}
    for d, cs in per_seed.items():
        t = U.seed_t_ci(cs)
        out[d] = dict(c_kPa=sum(cs) / len(cs), c_ci95_kPa=t["ci95"], per_seed_c_kPa=list(cs))
    return out


def draw(d, seed, c_true, spread):
    return c_true[d] + spread[d] * random.Random(1000 * seed + int(d)).gauss(0.0, 1.0)


def run_synthetic(target, c_true, spread, n0=3, budget=None, price=None, max_seeds=P.MAX_SEEDS):
    seeds = {d: n0 for d in c_true}
    spent, history = 0.0, []
    while True:
        per = {d: [draw(d, k, c_true, spread) for k in range(1, seeds[d] + 1)] for d in seeds}
        iv = synthetic_intervals(per)
        dec = P.next_round(iv, seeds, target, max_seeds=max_seeds, budget_core_h=budget, spent_core_h=spent,
                           run_price_core_h=price, runs_per_seed=3, calib_seeds=max(seeds.values()))
        history.append((dict(seeds), dec))
        if dec.done:
            return history
        if budget is not None:
            assert spent + dec.price_core_h <= budget + 1e-9
        spent += dec.price_core_h
        seeds = dec.seeds


def test_the_rule_stops_at_the_target_on_a_synthetic_study_with_known_scatter():
    c_true, spread = {0.0: 100.0, 45.0: -20.0}, {0.0: 30.0, 45.0: 12.0}
    target = P.parse_precision("25%")
    hist = run_synthetic(target, c_true, spread)
    seeds, last = hist[-1]
    assert set(last.status.values()) == {"met"}
    for d in c_true:
        assert last.half_width_kPa[d] <= last.target_kPa
        # the round before a δ was met, it was not: the rule stopped at the target, not past it
        before = [dec for s, dec in hist if dec.status[d] == "more"]
        if before:
            assert before[-1].half_width_kPa[d] > before[-1].target_kPa
    # h* is 25 % of the c(0°) of the seeds run
    c0 = sum(draw(0.0, k, c_true, spread) for k in range(1, seeds[0.0] + 1)) / seeds[0.0]
    assert last.target_kPa == pytest.approx(0.25 * c0, rel=1e-12)
    # and the seeds it took are near what the known scatter asks: t s/sqrt(n) <= 0.25 c
    n_known = U.seeds_for_precision([c_true[0.0] + spread[0.0] * z for z in (-1, 1)], 25.0 * math.sqrt(2))
    assert abs(seeds[0.0] - n_known) <= max(3, 0.5 * n_known)
    # never more than twice today's seeds in one round
    for (s0, dec) in hist[:-1]:
        for d in c_true:
            assert dec.seeds[d] <= 2 * s0[d]


def test_the_rule_respects_the_budget_and_says_so():
    c_true, spread = {0.0: 100.0, 30.0: 60.0}, {0.0: 40.0, 30.0: 40.0}
    price = {0.0: 0.5, "bagged": 0.5, "calibration": 0.2}
    hist = run_synthetic(P.parse_precision("10%"), c_true, spread, budget=8.0, price=price)
    _, last = hist[-1]
    assert "budget" in last.status.values()
    spent = sum(dec.price_core_h for _, dec in hist[:-1])
    assert spent <= 8.0 + 1e-9
    # one more seed of the δ that stopped would have gone over
    assert spent + 3 * 0.5 > 8.0 - 3 * 0.2 - 1e-9


def test_a_cap_on_seeds_stops_a_delta_that_cannot_meet_the_target():
    hist = run_synthetic(P.parse_precision("5kPa"), {0.0: 100.0}, {0.0: 50.0}, max_seeds=8)
    seeds, last = hist[-1]
    assert last.status[0.0] == "max_seeds" and seeds[0.0] == 8


def test_a_fraction_of_a_negative_or_unknown_c0_gives_no_target():
    iv = synthetic_intervals({0.0: [-5.0, -10.0, -7.0]})
    dec = P.next_round(iv, {0.0: 3}, P.parse_precision("25%"))
    assert dec.status == {0.0: "no_target"} and dec.done


@pytest.mark.parametrize("text, want", [("20kPa", (20.0, None)), ("20 kPa", (20.0, None)),
                                        ("25%", (None, 0.25)), ("0.1", (None, 0.1))])
def test_precision_is_read_as_a_half_width_or_a_fraction(text, want):
    t = P.parse_precision(text)
    assert (t.half_width_kPa, t.fraction_of_c0) == want


@pytest.mark.parametrize("text, needle", [("20", "precision='20' is outside the accepted range"),
                                          ("-3kPa", "must be > 0 kPa"), ("150%", "outside the accepted range"),
                                          ("tight", "precision='tight' is not understood")])
def test_a_bad_precision_is_refused_in_one_line(text, needle):
    with pytest.raises(P.PrecisionError, match=needle) as e:
        P.parse_precision(text)
    assert "\n" not in str(e.value)


# ------------------------------------------------------------------ the runner, with a stub yade

STUB = r'''#!/usr/bin/python3
"""A stub yade: writes a complete run whose strength follows a known envelope, phi = 24 deg,
with c = C[delta] + 15 kPa * N(0, 1) drawn from the seed (0 for the unbagged calibration)."""
import json, math, os, random, sys
sys.path.insert(0, os.getcwd())
from bagmodel.case_identity import CaseRequest
a = sys.argv[1:]
out = a[a.index("--out") + 1]
req = CaseRequest.from_args(a)[0]
C = {0.0: 100.0, 45.0: -20.0}
c = 0.0 if req.n_bags == 0 else C[req.delta_deg] + 15.0 * random.Random(1000 * req.seed + int(req.delta_deg)).gauss(0, 1)
kp = (1 + math.sin(math.radians(24))) / (1 - math.sin(math.radians(24)))
s3 = req.sigma3_kPa
q = (kp - 1) * s3 + 2 * c * math.sqrt(kp)
with open(os.path.join(out, "series.csv"), "w") as fh:
    fh.write("eps1,sigma1_kPa,sigma3_kPa,deviator_kPa,T_mid_N_per_m,broken_links\n")
    for i in range(151):
        e = i / 1000
        qi = q * min(1.0, e / 0.02)
        fh.write(f"{e!r},{s3 + qi!r},{s3!r},{qi!r},0.0,0\n")
with open(os.path.join(out, "summary.json"), "w") as fh:
    json.dump(dict(status="complete", strength_kPa=q, failure="peak", delta_deg=req.delta_deg,
                   sigma3_kPa=s3, n_bags=req.n_bags, seed=req.seed, preset=req.preset,
                   overrides=req.override_dict, parameters=req.load_preset().as_dict(),
                   wall_s=360.0, threads=1), fh)
with open(os.path.join(os.path.dirname(os.path.dirname(out)), "stub_runs.log"), "a") as fh:
    fh.write(os.path.basename(out) + "\n")
'''


@pytest.fixture
def stub(tmp_path):
    path = tmp_path / "fake-yade"
    path.write_text(STUB)
    path.chmod(0o755)
    return dict(env=dict(os.environ, YADE=str(path)), res=str(tmp_path / "res"))


def study(stub, *args):
    return subprocess.run([PY, "-m", "yade_scripts.study", "run", "matrix", "--preset", "tiny",
                           "--deltas", "0 45", "--sigma3s", "100 200", "--jobs", "2",
                           "--results", stub["res"], *args],
                          cwd=ROOT, capture_output=True, text=True, env=stub["env"], timeout=300)


def test_the_runner_runs_rounds_until_the_target_and_a_rerun_runs_nothing(stub):
    p = study(stub, "--seeds", "2", "--precision", "25%")
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    rec = json.load(open(os.path.join(stub["res"], "tiny", "precision.json")))
    assert rec["finished"] and rec["status"] == {"0": "met", "45": "met"}
    assert rec["target"] == "±25 % of c(0°)" and rec["rounds"][0] == {"0": 2, "45": 2}
    assert rec["c_kPa"]["0"] == pytest.approx(sum(rec["c_ci95_kPa"]["0"]) / 2, rel=0.2)
    assert len(rec["rounds"]) >= 2
    for d in ("0", "45"):
        assert rec["half_width_kPa"][d] <= rec["h_star_kPa"]
    n = {d: rec["rounds"][-1][d] for d in ("0", "45")}
    # the folders of every seed run, once each, and the calibration of every seed
    ran = open(os.path.join(stub["res"], "stub_runs.log")).read().split()
    assert len(ran) == len(set(ran))
    want = {f"d{d}_s{s}_seed{k}" for d in ("0", "45") for s in (100, 200) for k in range(1, n[d] + 1)} | \
        {f"calib_s{s}_seed{k}" for s in (100, 200) for k in range(1, max(n.values()) + 1)}
    assert set(ran) == want
    assert "delta 0 deg:" in p.stdout and "interval met the target" in p.stdout
    # the same command again: every run is finished, nothing runs, the same answer
    p2 = study(stub, "--seeds", "2", "--precision", "25%")
    assert p2.returncode == 0, p2.stdout + p2.stderr
    assert open(os.path.join(stub["res"], "stub_runs.log")).read().split() == ran
    rec2 = json.load(open(os.path.join(stub["res"], "tiny", "precision.json")))
    assert rec2["rounds"][-1] == rec["rounds"][-1] and rec2["half_width_kPa"] == rec["half_width_kPa"]


def test_the_runner_stops_when_the_budget_is_spent(stub):
    # each stub run is 0.1 core-h; the first round (2 seeds) is 12 runs = 1.2 core-h
    p = study(stub, "--seeds", "2", "--precision", "2kPa", "--budget-core-h", "2.0")
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    rec = json.load(open(os.path.join(stub["res"], "tiny", "precision.json")))
    assert "budget" in rec["status"].values()
    assert rec["spent_core_h"] <= 2.0 + 1e-9
    ran = open(os.path.join(stub["res"], "stub_runs.log")).read().split()
    assert 0.1 * len(ran) == pytest.approx(rec["spent_core_h"])
    assert "budget spent" in p.stdout


@pytest.mark.parametrize("args, needle", [
    (["--precision", "25%", "--deltas", "45"], "needs delta 0 among the study's deltas"),
    (["--budget-core-h", "3"], "accepted only with --precision"),
    (["--precision", "25%", "--budget-core-h", "-1"], "budget='-1' is outside the accepted range"),
    (["--precision", "25%", "--seeds", "1"], "--seeds=1 is not accepted with --precision"),
    (["--precision", "2"], "precision='2' is outside the accepted range")])
def test_bad_precision_input_exits_2_in_one_line_and_runs_nothing(stub, args, needle):
    p = subprocess.run([PY, "-m", "yade_scripts.study", "run", "matrix", "--preset", "tiny",
                        "--results", stub["res"], *args],
                       cwd=ROOT, capture_output=True, text=True, env=stub["env"], timeout=60)
    assert p.returncode == 2, p.stdout + p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert not os.path.exists(stub["res"])


def test_a_budget_below_the_first_round_is_refused_before_anything_runs(stub):
    # a first call measures the runs (0.1 core-h each): 2 seeds, 12 runs, 1.2 core-h
    assert study(stub, "--seeds", "2").returncode == 0
    before = open(os.path.join(stub["res"], "stub_runs.log")).read().split()
    p = study(stub, "--seeds", "4", "--precision", "25%", "--budget-core-h", "1.5")
    assert p.returncode == 2, p.stdout + p.stderr
    assert p.stderr.count("\n") == 1 and "--budget-core-h=1.5 is below the first round: 1.20 core-h spent " \
        "and 1.20 to go for its 12 unfinished runs" in p.stderr
    assert open(os.path.join(stub["res"], "stub_runs.log")).read().split() == before


def test_a_delta_whose_runs_fail_stops_with_no_progress_and_no_run_starts_twice(stub, tmp_path):
    """The stub fails every δ = 45° run past seed 2: that δ's next round gives no complete
    seed, so it stops ("no_progress"), and no failed run is started again."""
    text = open(stub["env"]["YADE"]).read().replace(
        "req = CaseRequest.from_args(a)[0]\n",
        "req = CaseRequest.from_args(a)[0]\n"
        "open(os.path.join(os.path.dirname(os.path.dirname(out)), 'started.log'), 'a').write(os.path.basename(out) + '\\n')\n"
        "if req.delta_deg == 45.0 and req.n_bags and req.seed > 2: sys.exit(3)\n")
    open(stub["env"]["YADE"], "w").write(text)
    p = study(stub, "--seeds", "2", "--precision", "25%")
    assert p.returncode == 1, p.stdout + p.stderr                       # failed runs are reported
    rec = json.load(open(os.path.join(stub["res"], "tiny", "precision.json")))
    assert rec["status"]["45"] == "no_progress", rec
    started = open(os.path.join(stub["res"], "started.log")).read().split()
    assert len(started) == len(set(started))
