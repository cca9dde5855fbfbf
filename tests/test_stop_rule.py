"""The stop rule (bagmodel/stop_rule.py) on synthetic series whose answer is known, and in a
running tiny scene, cut and uncut."""
import json
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bagmodel.records import read_csv
from bagmodel.stop_rule import StopRule, replay, stop_index
from bagmodel.strength import failure_state
from tests.shared_runs import run_once, stability_command


def series(q, brk=None):
    e = np.linspace(0.0, 0.15, len(q))
    n = len(q)
    return dict(eps1=e, deviator_kPa=np.asarray(q, float), broken_links=np.zeros(n) if brk is None else brk,
                sigma1_kPa=np.asarray(q, float) + 100, sigma3_kPa=np.full(n, 100.0), eps_v=0.01 * e,
                T_mid_N_per_m=1000 * e, T_bag0_N_per_m=900 * e, T_bag1_N_per_m=1000 * e, T_bag2_N_per_m=1100 * e)


E = np.linspace(0.0, 0.15, 301)


def test_a_collapse_after_the_peak_stops_the_run_and_changes_nothing():
    """Peak 400 kPa at 4 %, then a fall to 200: the raw curve is the rule's drop below the
    peak from E_d = 4 % + 400 d / 8000 on, its 1 % running mean at most half a window later,
    so the rule stops between E_d + 3 % and E_d + 3.5 % (above its 8 % floor); the cut series
    gives the same failure to the last bit."""
    rule = StopRule()
    q = np.where(E < 0.04, 400 * E / 0.04, np.maximum(400 - 8000 * (E - 0.04), 200))
    s = series(q)
    i = stop_index(s, rule)
    e_d = 0.04 + 400 * rule.drop_fraction / 8000
    assert i is not None and e_d + rule.strain_margin <= E[i] <= e_d + rule.strain_margin + 0.005 + 1e-9
    r = replay(s, rule)
    assert all(r["same"].values()) and r["shear_fraction_saved"] == pytest.approx(1 - E[i] / 0.15)


def test_a_second_higher_peak_after_a_small_dip_is_waited_for():
    """Peak 400 at 4 %, a dip to 340 (15 %) held from 5 to 8 %, then 420 at 10 %: the default
    rule (25 %) does not fire in the dip, so the strength stays the second peak's; a 10 % rule
    over 2 % fires in the dip and loses it (the kind of run that sets the default:
    docs/stop-rule.md)."""
    q = np.interp(E, [0, 0.04, 0.05, 0.08, 0.10, 0.11, 0.15], [0, 400, 340, 340, 420, 320, 320])
    s = series(q)
    full = failure_state(s)
    assert full["eps1_at_failure"] == pytest.approx(0.10, abs=0.006)
    r = replay(s)
    assert all(r["same"].values())
    assert r["stop_index"] is None or E[r["stop_index"]] >= full["eps1_at_failure"] + 0.03
    loose = replay(s, StopRule(drop_fraction=0.10, strain_margin=0.02, eps1_floor=0.05))
    assert loose["stop_index"] is not None and E[loose["stop_index"]] < 0.09
    assert not loose["same"]["strength_kPa"]


def test_a_hardening_run_is_never_stopped():
    s = series(300 * E / 0.15 + 50)
    assert stop_index(s) is None and replay(s)["shear_fraction_saved"] == 0.0


@pytest.mark.parametrize("kw, needle", [({"drop_fraction": 0.0}, "stop_rule.drop_fraction=0.0 is outside"),
                                        ({"strain_margin": 1.5}, "stop_rule.strain_margin=1.5 is outside"),
                                        ({"strain_margin": 0.6}, "stop_rule.strain_margin=0.6 is outside the accepted range (0, 0.5]"),
                                        ({"eps1_floor": -0.1}, "stop_rule.eps1_floor=-0.1 is outside the accepted range [0, 0.5]")])
def test_bad_rule_is_refused_with_its_range(kw, needle):
    with pytest.raises(ValueError, match=re.escape(needle)):
        StopRule(**kw)


def test_the_check_replays_every_run_of_a_study_and_says_where_results_change(tmp_path):
    """analysis.stop_rule_check on the smoke fixtures: every complete run is replayed, its
    exit status is 0 exactly when every run's results and every λ are unchanged, and a run
    the rule changes is one whose cut series fails elsewhere (recomputed here)."""
    import os
    import shutil
    from analysis import stop_rule_check
    from analysis.load import load_results
    root = str(tmp_path / "smoke")
    shutil.copytree(os.path.join(os.path.dirname(__file__), "fixtures", "smoke"), root)
    res = stop_rule_check.check(root)
    rs = load_results(root, deltas="present")
    assert len(res["runs"]) == len(rs.complete())
    for row in res["runs"]:
        case = rs.cases[row["name"]]
        r = replay(case.series)
        cut_f, full_f = failure_state(r["cut"]), failure_state(case.series)
        assert row["same"]["strength_kPa"] == (cut_f["strength_kPa"] == full_f["strength_kPa"])
    assert stop_rule_check.main([root]) == (0 if res["all_same"] else 1)


# ------------------------------------------------------------------ the rule in a running scene

YADE = shutil.which("yade")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The stability study's weak bag (tiny, δ = 0°, σ3 = 100 kPa, bag strength 300 N/m): its bags
# tear, its deviator falls more than 25 % below the failure point, and the rule the docs
# recommend (25 %, 3 %, floor 8 %) stops it at ε1 = 13.2 % of 15 %.  The uncut run is the
# stability test's own (tests/shared_runs.py: one run per session for both files), so only the
# cut run is this file's.
RULE = ["--set", "stop_drop_fraction=0.25", "--set", "stop_strain_margin=0.03", "--set", "stop_eps1_floor=0.08"]


@pytest.fixture(scope="module")
def cut_and_uncut(tmp_path_factory):
    """The same tiny case as the preset has it (no rule) and with the rule; the cut run starts
    first, side by side with the uncut one where this worker runs that too."""
    if YADE is None:
        pytest.skip("yade is not installed")
    cmd = stability_command("weak_bag")
    out = tmp_path_factory.mktemp("stop_rule") / "cut"
    proc = subprocess.Popen(cmd + RULE + ["--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=dict(os.environ, OMP_NUM_THREADS="1"), stdin=subprocess.DEVNULL)
    code, stdout, stderr, full_out, _ = run_once(tmp_path_factory, cmd)
    log, _ = proc.communicate(timeout=600)
    # the stability study allows the weak bag to blow up (it is not must_complete); this test
    # needs it to complete, as it does at this commit
    assert code == 0, "the stability study's weak bag did not complete: " + stderr[-2000:]
    assert proc.returncode == 0, log[-2000:]
    done = {}
    for name, folder, text in (("uncut", full_out, stdout), ("cut", out, log)):
        with open(folder / "summary.json") as fh:
            done[name] = (json.load(fh), read_csv(folder / "series.csv"), text)
    return done


def test_a_tiny_run_cut_by_the_rule_keeps_every_result_of_the_uncut_run(cut_and_uncut):
    full, full_R, _ = cut_and_uncut["uncut"]
    cut, cut_R, log = cut_and_uncut["cut"]
    assert full["stop_rule"] is None and full["stopped_at_eps1"] is None
    assert full["eps1_final"] == pytest.approx(0.15, abs=0.005)
    assert cut["stop_rule"] == {"drop_fraction": 0.25, "strain_margin": 0.03, "eps1_floor": 0.08}
    n = len(cut_R["eps1"])
    assert 0 < n < len(full_R["eps1"])
    assert cut["stopped_at_eps1"] == cut_R["eps1"][-1] == cut["eps1_final"]
    assert cut["stopped_at_eps1"] >= 0.08 and cut["stopped_at_eps1"] - cut["eps1_at_failure"] >= 0.03
    assert cut["steps"] < full["steps"]
    assert "stop rule:" in log
    # the records up to the stop are the uncut run's, bit for bit
    for col, values in cut_R.items():
        assert np.array_equal(np.asarray(full_R[col])[:n], np.asarray(values)), col
    # and every result the analysis reads from the run is the same to the last bit
    for key in ("strength_kPa", "failure", "eps1_at_failure", "T_mid_at_failure_N_per_m",
                "T_bags_at_failure_N_per_m", "sigma1_at_failure_kPa", "governing_mechanism"):
        assert cut[key] == full[key], key
    # the rule stops where the replay of the uncut series says it would
    i = stop_index(full_R, StopRule(drop_fraction=0.25, strain_margin=0.03, eps1_floor=0.08))
    assert i == n - 1


def test_the_stop_rule_settings_are_checked_and_off_means_off():
    from bagmodel.parameters import ParameterError, load_preset
    from bagmodel.stop_rule import from_numerics
    assert from_numerics(load_preset("fast").numerics) is None
    rule = from_numerics(load_preset("fast", overrides={"stop_drop_fraction": 0.25}).numerics)
    assert rule == StopRule(drop_fraction=0.25, strain_margin=0.03, eps1_floor=0.08)
    # every value the preset accepts makes a rule (a floor of 0 included)
    for floor in (0.0, 0.5):
        n = load_preset("fast", overrides={"stop_drop_fraction": 0.99, "stop_strain_margin": 0.5,
                                           "stop_eps1_floor": floor}).numerics
        assert from_numerics(n).eps1_floor == floor
    for key, bad, needle in (("stop_drop_fraction", 1.0, "[0.0, 1.0)"), ("stop_strain_margin", 0.0, "(0.0, 0.5]"),
                             ("stop_eps1_floor", 0.6, "[0.0, 0.5]")):
        with pytest.raises(ParameterError, match=re.escape(f"presets.fast.{key}={bad} is outside the accepted range {needle}")):
            load_preset("fast", overrides={key: bad})


def test_a_run_without_the_rule_matches_one_recorded_before_it_existed():
    """The rule's margin and floor do not make a run with the rule off a different case, and
    a summary written before the keys existed reads as the rule off."""
    from bagmodel import case_identity as ci
    from bagmodel.parameters import load_preset
    now = load_preset("fast").as_dict()
    old = json.loads(json.dumps(now))
    for key in ("stop_drop_fraction", "stop_strain_margin", "stop_eps1_floor"):
        del old["numerics"][key]
    assert ci.canonical_parameters(ci.recorded_parameters({"parameters": old, "dt_s": 1.0})) == \
        ci.canonical_parameters(ci.recorded_parameters({"parameters": now, "dt_s": 1.0}))
    other_margin = load_preset("fast", overrides={"stop_strain_margin": 0.05}).as_dict()
    assert ci.canonical_parameters(other_margin) == ci.canonical_parameters(now)
    on = load_preset("fast", overrides={"stop_drop_fraction": 0.25}).as_dict()
    assert ci.canonical_parameters(on) != ci.canonical_parameters(now)


def test_the_stress_strain_figure_shows_where_the_rule_stopped_a_run(cut_and_uncut, tmp_path, monkeypatch):
    from analysis import figures
    from analysis.load import load_results
    cut = cut_and_uncut["cut"][0]
    src = tmp_path / "tiny" / "d0_s100_seed1"
    src.mkdir(parents=True)
    (src / "summary.json").write_text(json.dumps(cut))
    R = cut_and_uncut["cut"][1]
    with open(src / "series.csv", "w") as fh:
        fh.write(",".join(R) + "\n")
        for row in zip(*R.values()):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    kept = {}
    monkeypatch.setattr(figures, "_save", lambda fig, path: kept.setdefault("fig", fig))
    figures.fig08_stress_strain(load_results(str(tmp_path / "tiny")), str(tmp_path / "f.png"))
    fig = kept["fig"]
    bars = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_marker() == "|"]
    assert len(bars) == 1
    assert bars[0].get_xdata()[0] == pytest.approx(100 * cut["stopped_at_eps1"])
    assert "stopped by the stop rule" in fig._suptitle.get_text()


# ---------------------------------------------------------------- the rule asked of a study

RULE_SETS = ["--set", "stop_drop_fraction=0.25", "--set", "stop_strain_margin=0.03", "--set", "stop_eps1_floor=0.08"]
SMOKE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures", "smoke")


def test_a_run_without_the_rule_answers_a_request_with_it_only_where_the_rule_changes_nothing():
    """uncut_answers: a complete run without a rule answers a request for one when the rule,
    replayed on its series, changes none of its results (smoke d0_s100 at 25 %: it would stop
    at record 38 with the same strength); not where it would (d0_s300 at 10 %: a stop changes
    its failure point), not without its folder, not for a stopped run asked for without the
    rule, and not for any other difference."""
    from bagmodel.case_identity import request_key, stale_reason, uncut_answers

    def key(case, sets=()):
        d, s3 = case[1:].split("_s")
        return request_key(["--delta", d, "--sigma3", s3, "--preset", "smoke", "--seed", "1", "--out", "x"]
                           + list(sets))
    rule25 = RULE_SETS
    rule10 = ["--set", "stop_drop_fraction=0.1", "--set", "stop_strain_margin=0.03", "--set", "stop_eps1_floor=0.08"]
    for case, sets, answers in (("d0_s100", rule25, True), ("d0_s300", rule10, False)):
        folder = os.path.join(SMOKE, case)
        summary = json.load(open(os.path.join(folder, "summary.json")))
        uncut, cut = key(case), key(case, sets)
        assert stale_reason(summary, uncut, folder) is None
        assert uncut_answers(uncut, cut, summary, folder) is answers
        assert (stale_reason(summary, cut, folder) is None) is answers
        assert stale_reason(summary, cut) is not None                     # no folder: no replay, no answer
        assert not uncut_answers(cut, uncut, summary, folder)             # a stopped run lacks the tail
        assert not uncut_answers(uncut, cut, dict(summary, status="failed"), folder)
        other = key(case, list(sets) + ["--set", "axial_strain_rate_per_s=0.2"])
        assert "axial_strain_rate_per_s" in stale_reason(summary, other, folder)


def test_a_study_asked_for_the_rule_passes_it_to_every_run_and_keeps_finished_whole_runs(tmp_path):
    """`study run demo --stop-rule 0.25,0.03,0.08`: every run (calibration too) carries the
    preset's three stop keys; the finished smoke runs without a rule count as finished; a
    stopped run asked for without the rule is stale; bad rules and non-grid studies exit 2."""
    from yade_scripts import study as runner
    root = tmp_path / "smoke"
    root.mkdir()
    for name in ("d0_s100", "calib_s100"):
        shutil.copytree(os.path.join(SMOKE, name), root / f"{name}_seed1")
    args = ["run", "demo", "--preset", "smoke", "--results", str(tmp_path), "--deltas", "0", "--sigma3s", "100",
            "--dry-run"]
    from bagmodel import studies as S
    from dataclasses import replace
    from bagmodel.stop_rule import as_overrides, parse
    st = S.get("demo")
    runs = S.expand(replace(st, set=tuple(st.set) + tuple(as_overrides(parse("0.25,0.03,0.08")))), "smoke",
                    str(tmp_path), [0.0], [100.0])
    assert runs and all(" ".join(RULE_SETS) in " ".join(r.args) for r in runs)
    out = subprocess.run([sys.executable, "-m", "yade_scripts.study"] + args + ["--stop-rule", "0.25,0.03,0.08"],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "d0_s100_seed1 finished" in out.stdout and "calib_s100_seed1 finished" in out.stdout
    s = json.load(open(root / "d0_s100_seed1" / "summary.json"))
    s["parameters"]["numerics"].update(stop_drop_fraction=0.25, stop_strain_margin=0.03, stop_eps1_floor=0.08)
    json.dump(s, open(root / "d0_s100_seed1" / "summary.json", "w"))
    out = subprocess.run([sys.executable, "-m", "yade_scripts.study"] + args, cwd=ROOT, capture_output=True, text=True)
    assert "d0_s100_seed1 stale" in out.stdout and "stop_drop_fraction" in out.stdout
    for extra, needle in ((["--stop-rule", "0.25,0.03"], "is not three numbers"),
                          (["--stop-rule", "1.5,0.03,0.08"], "stop_rule.drop_fraction=1.5 is outside")):
        bad = subprocess.run([sys.executable, "-m", "yade_scripts.study"] + args + extra, cwd=ROOT,
                             capture_output=True, text=True)
        assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and needle in bad.stderr
    bad = subprocess.run([sys.executable, "-m", "yade_scripts.study", "run", "accuracy", "--dry-run", "--stop-rule",
                          "0.25,0.03,0.08"], cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode == 2 and "accepted only for a grid study" in bad.stderr
