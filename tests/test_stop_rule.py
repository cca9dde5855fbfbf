"""The stop rule (bagmodel/stop_rule.py) on synthetic series whose answer is known."""
import numpy as np
import pytest

from bagmodel.stop_rule import StopRule, replay, stop_index
from bagmodel.strength import failure_state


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
                                        ({"eps1_floor": -0.1}, "stop_rule.eps1_floor=-0.1 is outside")])
def test_bad_rule_is_refused_with_its_range(kw, needle):
    with pytest.raises(ValueError, match=needle):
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
