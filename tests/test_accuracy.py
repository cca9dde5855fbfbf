"""The accuracy map (analysis/accuracy.py, written out by analysis/accuracy_report.py) on constructed
setting folders, no YADE."""
import json
import math
import os

import numpy as np
import pytest

from analysis import accuracy as A
from analysis import accuracy_report as R
from bagmodel.records import write_csv, write_json

PHI = 24.0
KP = (1 + math.sin(math.radians(PHI))) / (1 - math.sin(math.radians(PHI)))


def write_case(root, name, sigma3, strength, T_end, steps=1000, n_bodies=100, params=None):
    """A case whose deviator rises to ``strength`` (kPa) at 6 % and holds it; T rises linearly."""
    folder = os.path.join(root, name)
    os.makedirs(folder, exist_ok=True)
    e = np.linspace(0, 0.15, 151)
    dev = strength * np.minimum(e / 0.06, 1.0)
    T = T_end * e / 0.15
    cols = dict(eps1=e, eps_v=0 * e, deviator_kPa=dev, sigma1_kPa=sigma3 + dev, sigma3_kPa=np.full_like(e, sigma3),
                T_mid_N_per_m=T, broken_links=0 * e)
    write_csv(os.path.join(folder, "series.csv"), cols)
    bagged = not name.startswith("calib")
    d = float(name[1:].split("_")[0]) if bagged else 0.0
    write_json(os.path.join(folder, "summary.json"), dict(
        status="complete", delta_deg=d, sigma3_kPa=sigma3, n_bags=3 if bagged else 0, seed=1,
        strength_kPa=strength, steps=steps, n_bodies=n_bodies, wall_s=10.0, inertial_number=1e-3,
        parameters=params or {"numerics": {"loading_rate_m_per_s": 0.25}}))


def write_setting(root, setting, c_by_delta, T_by_delta, steps=1000, rate=0.25, sigma3=100.0):
    """Fill strength from K_p (cohesionless), bagged strengths from c(δ) by σ1 = K_p σ3 + 2c√K_p."""
    params = {"numerics": {"loading_rate_m_per_s": rate}}
    write_case(os.path.join(root, setting), f"calib_s{sigma3:g}", sigma3, (KP - 1) * sigma3, 0.0, steps, params=params)
    for d, c in c_by_delta.items():
        s1 = KP * sigma3 + 2 * c * math.sqrt(KP)
        write_case(os.path.join(root, setting), f"d{d:g}_s{sigma3:g}", sigma3, s1 - sigma3, T_by_delta[d], steps,
                   params=params)


def test_cohesion_from_one_stress_recovers_c():
    kp, phi = A.fill_passive_coefficient(KP * 100e3, 100e3)
    assert phi == pytest.approx(PHI, abs=1e-12) and kp == pytest.approx(KP)
    s1 = KP * 100e3 + 2 * 40e3 * math.sqrt(KP)
    assert A.single_stress_cohesion(s1, 100e3, kp) == pytest.approx(40e3, rel=1e-12)


@pytest.mark.parametrize("s1, s3, needle", [(50e3, 100e3, "sigma1 > sigma3 > 0"), (1e3, 0.0, "sigma1 > sigma3 > 0")])
def test_fill_coefficient_bad_input(s1, s3, needle):
    with pytest.raises(ValueError, match=needle):
        A.fill_passive_coefficient(s1, s3)


@pytest.fixture
def study(tmp_path):
    root = str(tmp_path / "accuracy")
    T = {0: 10000.0, 30: 5000.0, 45: 2000.0}
    write_setting(root, "ref", {0: 40.0, 30: 15.0, 45: 1.0}, T, steps=1000)
    # twice the rate, half the steps: c(0) 3 kPa lower (within 4 kPa), c(45) 2 lower, same lambda
    write_setting(root, "rate_x2", {0: 37.0, 30: 14.0, 45: -1.0}, T, steps=500, rate=0.5)
    # half the rate: strength within 5 %
    write_setting(root, "rate_half", {0: 39.0}, T, steps=2000, rate=0.125)
    # a cheap setting that is off in c(45)
    write_setting(root, "dt_0.8", {0: 40.0, 30: 15.0, 45: 8.0}, T, steps=600)
    return root


def test_choice_is_the_cheapest_within_tolerance(study):
    settings = A.load_settings(study)
    m = A.compare({k: A.setting_metrics(rs, settings["ref"]) for k, rs in settings.items()})
    assert m["ref"]["c_kPa"][0.0] == pytest.approx(40.0, rel=1e-9)
    assert m["rate_x2"]["d_c_kPa"][0.0] == pytest.approx(-3.0, rel=1e-9)
    assert m["rate_x2"]["cost_ratio"] == pytest.approx(0.5)
    assert m["ref"]["lambda30"] == pytest.approx(0.5, abs=1e-9)      # T(30)/T(0) = 5000/10000
    chosen, verdicts = A.choose(m, resolved=False)         # judged on the single differences
    assert chosen == "rate_x2"
    assert verdicts["dt_0.8"][0] is False and "Δc(45°) = +7.0 kPa" in verdicts["dt_0.8"][1][0]
    # the rule: one seed resolves nothing, so nothing cheaper is certified
    chosen, verdicts = A.choose(m)
    assert chosen == "ref"
    assert verdicts["rate_x2"][1] == ["Δc(0°) = -3.0 kPa from one seed: unresolved",
                                      "Δc(45°) = -2.0 kPa from one seed: unresolved",
                                      "Δλ(30°) = +0.00 from one seed: unresolved"]
    assert verdicts["rate_half"][0] is False        # not measured at 30/45: cannot pass
    assert m["rate_x2"]["params"]["numerics.loading_rate_m_per_s"] == 0.5
    assert A.differences(m["rate_x2"]["params"], m["ref"]["params"]) == {"numerics.loading_rate_m_per_s": 0.5}


def test_no_cheaper_setting_passing_keeps_the_reference(study):
    write_setting(study, "rate_x2", {0: 30.0, 30: 14.0, 45: -1.0}, {0: 1e4, 30: 5e3, 45: 2e3}, steps=500)
    settings = A.load_settings(study)
    m = A.compare({k: A.setting_metrics(rs, settings["ref"]) for k, rs in settings.items()})
    chosen, verdicts = A.choose(m)
    assert chosen == "ref" and "Δc(0°) = -10.0 kPa, beyond ±4.0" in verdicts["rate_x2"][1][0]


def test_rate_convergence_against_tolerance(study):
    settings = A.load_settings(study)
    m = A.compare({k: A.setting_metrics(rs, settings["ref"]) for k, rs in settings.items()})
    r = A.rate_convergence(m)
    s_ref = (KP - 1) * 100 + 2 * 40 * math.sqrt(KP)
    s_half = (KP - 1) * 100 + 2 * 39 * math.sqrt(KP)
    assert r["d_strength_pct"] == pytest.approx(100 * (s_half - s_ref) / s_ref, rel=1e-9)
    assert r["converged"] is True
    assert A.rate_convergence(m, tol_pct=0.5)["converged"] is False


def test_main_writes_outputs_and_refuses_without_reference(study, tmp_path, capsys):
    assert R.main([study]) == 0
    data = json.load(open(os.path.join(study, "accuracy.json")))
    assert data["chosen"] == "ref" and data["rate_convergence"]["converged"] is True      # one seed: unresolved
    assert data["verdicts"]["rate_x2"]["passes"] is False
    assert os.path.exists(os.path.join(study, "frontier.png"))
    empty = tmp_path / "none"
    empty.mkdir()
    assert R.main([str(empty)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no reference setting (folder 'ref')" in err[0]


def test_seed_repeats_are_paired_with_the_reference_seed(study):
    """seed_2 is a stronger packing (+6 kPa in every c); rate_x2_seed_2 keeps the same -3 kPa
    offset from it as rate_x2 from ref in c(0): the paired mean is -3 with zero spread, although
    the unpaired difference rate_x2_seed_2 - ref would be +3."""
    T = {0: 10000.0, 30: 5000.0, 45: 2000.0}
    write_setting(study, "seed_2", {0: 46.0, 30: 21.0, 45: 7.0}, T, steps=1000)
    write_setting(study, "rate_x2_seed_2", {0: 43.0, 30: 20.0, 45: 5.0}, T, steps=500, rate=0.5)
    settings = A.load_settings(study)
    m = A.compare({k: A.setting_metrics(rs, settings["ref"]) for k, rs in settings.items()})
    p = A.paired(m)["rate_x2"]
    assert p["n"] == 2 and p["seeds"] == [1, 2]
    assert p["d_c_kPa"][0.0] == pytest.approx(-3.0, abs=1e-9) and p["d_c_sd_kPa"][0.0] == pytest.approx(0, abs=1e-9)
    assert p["d_c_kPa"][45.0] == pytest.approx(-2.0, abs=1e-9)
    assert A.reference_c0(m) == pytest.approx(43.0)
    chosen, verdicts = A.choose(m)
    assert chosen == "rate_x2" and verdicts["rate_x2"][3] == 2
    assert "rate_x2_seed_2" not in verdicts and "seed_2" not in verdicts


def test_a_nan_is_never_a_measurement():
    ok, why = A.passes(dict(d_c_kPa={0.0: 1.0, 45.0: float("nan")}, d_lambda30=float("nan")), 40.0, resolved=False)
    assert not ok and why == ["c(45°) not measured", "λ(30°) not measured"]


def test_reference_without_a_complete_case_is_one_line_exit_2(tmp_path, capsys):
    (tmp_path / "ref" / "d0_s100").mkdir(parents=True)          # running: no summary yet
    assert R.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "has no complete case yet" in err[0]


def test_only_fill_neutral_knobs_borrow_the_reference_calibration(study, capsys):
    import shutil
    T = {0: 10000.0, 30: 5000.0, 45: 2000.0}
    shutil.rmtree(os.path.join(study, "dt_0.8", "calib_s100"))        # changes the fill: no c
    write_setting(study, "bag_density_1", {0: 41.0}, T, steps=1100)
    shutil.rmtree(os.path.join(study, "bag_density_1", "calib_s100"))   # borrows ref's
    assert R.main([study]) == 0
    data = json.load(open(os.path.join(study, "accuracy.json")))
    s = data["settings"]
    assert s["dt_0.8"]["c_kPa"] == {} and s["dt_0.8"]["calib_from"] is None
    assert "c(0°) not measured" in data["verdicts"]["dt_0.8"]["reasons"]
    assert s["bag_density_1"]["calib_from"] == "ref"
    assert s["bag_density_1"]["c_kPa"]["0"] == pytest.approx(41.0, rel=1e-9)


def test_fill_neutral_seed_repeat_borrows_the_same_seed_calibration(study):
    """bag_density_1_seed_2 has no calib: it takes seed_2's (a weaker fill here), not ref's."""
    import shutil
    T = {0: 10000.0, 30: 5000.0, 45: 2000.0}
    write_setting(study, "seed_2", {0: 46.0, 30: 21.0, 45: 7.0}, T, steps=1000)
    s1f = 0.9 * KP * 100.0                             # seed 2's fill: 10 % weaker in sigma1
    write_case(os.path.join(study, "seed_2"), "calib_s100", 100.0, s1f - 100.0, 0.0)
    write_setting(study, "bag_density_1_seed_2", {0: 46.0}, T, steps=1300)
    shutil.rmtree(os.path.join(study, "bag_density_1_seed_2", "calib_s100"))
    assert R.main([study]) == 0
    s = json.load(open(os.path.join(study, "accuracy.json")))["settings"]
    assert s["bag_density_1_seed_2"]["calib_from"] == "seed_2"
    assert s["bag_density_1_seed_2"]["c_kPa"]["0"] == pytest.approx(s["seed_2"]["c_kPa"]["0"], rel=1e-9)
    assert s["seed_2"]["phi_fill_deg"] == pytest.approx(s["bag_density_1_seed_2"]["phi_fill_deg"])
    assert s["seed_2"]["phi_fill_deg"] < s["ref"]["phi_fill_deg"] - 1.0   # ... from seed_2, not ref


CUSTOM_STUDY = """
[accuracy]
description = "a map whose names say nothing of knobs or seeds"
kind = "settings"
preset = "fast"
folder = "accuracy"
sigma3 = 100
reference = "base"
rate_half = "slow"
[accuracy.settings.base]
cases = ["calib", "d0", "d30", "d45"]
[accuracy.settings.other_packing]
knob = "base"
seed = 2
cases = ["calib", "d0", "d30", "d45"]
[accuracy.settings.quick]
set = ["axial_strain_rate_per_s=0.8"]
cases = ["calib", "d0", "d30", "d45"]
[accuracy.settings.quick_again]
knob = "quick"
seed = 2
set = ["axial_strain_rate_per_s=0.8"]
cases = ["calib", "d0", "d30", "d45"]
[accuracy.settings.slow]
set = ["axial_strain_rate_per_s=0.2"]
cases = ["calib", "d0"]
[accuracy.settings.heavy_bags]
set = ["bag_density_scale=1.0"]
seed = 2
cases = ["d0"]
borrow_calibration = true
"""


@pytest.fixture
def custom(tmp_path):
    """Settings named freely: the pairing, the spread and the borrowing can only come from the study."""
    from bagmodel import studies
    path = tmp_path / "studies.toml"
    path.write_text(CUSTOM_STUDY)
    root = str(tmp_path / "accuracy")
    T = {0: 10000.0, 30: 5000.0, 45: 2000.0}
    write_setting(root, "base", {0: 40.0, 30: 15.0, 45: 1.0}, T, steps=1000)
    write_setting(root, "other_packing", {0: 46.0, 30: 21.0, 45: 7.0}, T, steps=1000)
    write_case(os.path.join(root, "other_packing"), "calib_s100", 100.0, 0.9 * KP * 100.0 - 100.0, 0.0)
    write_setting(root, "quick", {0: 37.0, 30: 14.0, 45: -1.0}, T, steps=500, rate=0.5)
    write_setting(root, "quick_again", {0: 43.0, 30: 20.0, 45: 5.0}, T, steps=500, rate=0.5)
    write_setting(root, "slow", {0: 39.0}, T, steps=2000)
    write_setting(root, "heavy_bags", {0: 46.0}, T, steps=1300)
    import shutil
    shutil.rmtree(os.path.join(root, "heavy_bags", "calib_s100"))
    write_setting(root, "stray_seed_2", {0: 40.0}, T, steps=900)      # not in the study
    return dict(study=studies.get("accuracy", studies.load(str(path))), root=root, path=str(path))


def test_pairing_spread_and_borrowing_come_from_the_study(custom):
    st, root = custom["study"], custom["root"]
    assert A.role("quick_again", st) == ("quick", 2) and A.role("stray_seed_2", st) == ("stray_seed_2", 1)
    settings = A.load_settings(root)
    m = {k: A.setting_metrics(rs, settings[A.lender(k, st)] if A.lender(k, st) else None)
         for k, rs in settings.items()}
    A.compare(m, study=st)
    p = A.paired(m, study=st)
    # quick_again (seed 2) is paired with other_packing (the reference at seed 2), not with base
    assert p["quick"]["n"] == 2 and p["quick"]["seeds"] == [1, 2]
    c0 = {k: m[k]["c_kPa"][0.0] for k in ("base", "other_packing", "quick", "quick_again")}
    paired_mean = ((c0["quick"] - c0["base"]) + (c0["quick_again"] - c0["other_packing"])) / 2
    unpaired_mean = ((c0["quick"] - c0["base"]) + (c0["quick_again"] - c0["base"])) / 2
    assert p["quick"]["d_c_kPa"][0.0] == pytest.approx(paired_mean, rel=1e-12)
    assert abs(paired_mean - unpaired_mean) > 1.0
    assert "other_packing" not in p and "quick_again" not in p
    # a folder the study does not declare is a knob of its own at seed 1, paired with base
    assert p["stray_seed_2"]["seeds"] == [1]
    spread = A.seed_spread(m, study=st)
    assert spread["c0_kPa"]["n"] == 2                                     # base and other_packing
    assert spread["c0_kPa"]["mean"] == pytest.approx((c0["base"] + c0["other_packing"]) / 2)
    assert A.rate_convergence(m, study=st)["d_strength_pct"] < 0          # slow, the study's rate_half
    # heavy_bags borrows the seed-2 reference's (weaker) fill, as declared
    assert m["heavy_bags"]["calib_from"] == "other_packing"
    assert m["heavy_bags"]["phi_fill_deg"] == pytest.approx(m["other_packing"]["phi_fill_deg"])
    assert m["heavy_bags"]["phi_fill_deg"] < m["base"]["phi_fill_deg"] - 1.0


def test_main_reads_the_study_file_and_keeps_undeclared_folders(custom, capsys):
    assert R.main([custom["root"], "--studies", custom["path"]]) == 0
    data = json.load(open(os.path.join(custom["root"], "accuracy.json")))
    assert data["settings"]["heavy_bags"]["calib_from"] == "other_packing"
    assert data["paired"]["quick"]["n"] == 2
    assert "stray_seed_2" in data["verdicts"] and "quick_again" not in data["verdicts"]
    # with the repository's study the reference 'ref' is absent: one line, exit 2
    capsys.readouterr()
    assert R.main([custom["root"]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no reference setting (folder 'ref')" in err[0]


def test_a_map_with_only_its_reference_reports_without_a_traceback(tmp_path, capsys):
    """The first runs of a map: only `ref` is complete.  The table, the choice (ref) and the
    frontier plot are written; no knob has a cost yet, so the plot says so instead of failing
    on its log axis."""
    root = str(tmp_path / "accuracy")
    write_setting(root, "ref", {0: 40.0, 30: 15.0, 45: 1.0}, {0: 10000.0, 30: 5000.0, 45: 2000.0})
    assert R.main([root]) == 0
    assert os.path.getsize(os.path.join(root, "frontier.png")) > 0
    assert "Choice of `fast`: **ref**" in capsys.readouterr().out


def test_paired_interval_is_the_t_interval_of_the_mean_difference():
    d = [4.0, -2.0, 7.0]
    mean, sd = 3.0, math.sqrt(((1.0) ** 2 + 5.0 ** 2 + 4.0 ** 2) / 2)    # sample sd = sqrt(21)
    half = 4.302652729911275 * sd / math.sqrt(3)                          # t(0.975, 2) = 4.3027
    lo, hi = A.paired_interval(d)
    assert lo == pytest.approx(mean - half, rel=1e-9) and hi == pytest.approx(mean + half, rel=1e-9)
    assert A.paired_interval([5.0]) is None and A.paired_interval([]) is None


@pytest.mark.parametrize("interval,verdict", [([-3.0, 7.9], "inside"), ([8.1, 20.0], "outside"),
                                              ([-30.0, -8.5], "outside"), ([-2.0, 9.0], "unresolved"),
                                              ([-9.0, 9.0], "unresolved"), (None, None)])
def test_resolution_against_a_tolerance(interval, verdict):
    assert A.resolution(interval, 8.0) == verdict


def test_paired_table_gives_each_knobs_interval_and_its_resolution(study):
    """rate_x2 at 3 seeds with c(0°) differences −3, −1, −2 kPa (mean −2, sd 1) and c(45°)
    differences −20, −22, −18, against ±4.2 kPa (10 % of the reference's mean c(0°), 42):
    the c(0°) mean is well within, but its interval [−4.48, +0.48] crosses −4.2, so three
    seeds leave it unresolved; the c(45°) interval [−24.97, −15.03] lies wholly beyond;
    λ(30°) differs by exactly 0 at every seed: inside."""
    from analysis.accuracy_report import markdown
    T = {0: 10000.0, 30: 5000.0, 45: 2000.0}
    write_setting(study, "rate_x2", {0: 37.0, 30: 14.0, 45: -19.0}, T, steps=500, rate=0.5)
    write_setting(study, "seed_2", {0: 42.0, 30: 15.0, 45: 3.0}, T, steps=1000)
    write_setting(study, "rate_x2_seed_2", {0: 41.0, 30: 15.0, 45: -19.0}, T, steps=500, rate=0.5)
    write_setting(study, "seed_3", {0: 44.0, 30: 15.0, 45: 0.0}, T, steps=1000)
    write_setting(study, "rate_x2_seed_3", {0: 42.0, 30: 15.0, 45: -18.0}, T, steps=500, rate=0.5)
    settings = A.load_settings(study)
    lend = {k: settings["ref"] for k in settings}
    m = A.compare({k: A.setting_metrics(rs, lend[k]) for k, rs in settings.items()})
    p = A.paired(m)["rate_x2"]
    half = 4.302652729911275 * 1.0 / math.sqrt(3)
    assert p["d_c_ci95_kPa"][0.0] == pytest.approx([-2 - half, -2 + half], rel=1e-9)
    assert p["d_c_ci95_kPa"][45.0] == pytest.approx([-20 - 2 * half, -20 + 2 * half], rel=1e-9)
    tol = 0.1 * A.reference_c0(m)                              # mean c(0°) of ref, seeds 2 and 3: 42
    assert tol == pytest.approx(4.2)
    chosen, verdicts = A.choose(m)
    text = markdown(m, A.seed_spread(m), A.rate_convergence(m), chosen, verdicts)
    row = [ln for ln in text.splitlines() if ln.startswith("| rate_x2 | 1, 2, 3 |")]
    assert len(row) == 1, text
    cells = [c.strip() for c in row[0].strip("|").split("|")]
    assert cells[7] == f"[{-2 - half:+.1f}, {-2 + half:+.1f}]" and cells[8] == f"[{-20 - 2 * half:+.1f}, {-20 + 2 * half:+.1f}]"
    assert cells[10] == "unresolved, outside, inside", cells
    assert A.resolution(p["d_c_ci95_kPa"][0.0], tol) == "unresolved"
    assert A.resolution(p["d_c_ci95_kPa"][0.0], 4.5) == "inside"


def test_a_shear_beyond_the_quasi_static_bound_does_not_pass():
    m = dict(d_c_kPa={0.0: 1.0, 45.0: -1.0}, d_lambda30=0.01, inertial_number=1.1e-3,
             d_c_ci95_kPa={0.0: [-2.0, 3.0], 45.0: [-3.0, 1.0]}, d_lambda30_ci95=[-0.02, 0.04])
    ok, why = A.passes(m, 40.0)
    assert not ok and why == ["I at failure = 0.0011, beyond the quasi-static 0.001"]
    assert A.passes(dict(m, inertial_number=1e-3), 40.0) == (True, [])
    assert A.passes(dict(m, inertial_number=None), 40.0) == (True, [])       # unknown: not held against it
    assert A.passes(m, 40.0, inertial_max=None) == (True, [])


def test_a_mean_within_the_tolerance_on_an_interval_across_it_does_not_pass():
    """The map's size_2.0 on 2026-12-17: Δc(0°) +3.3 kPa on an interval of [-63.8, +70.4]
    (3 seeds) against ±9.0: within on the mean, unresolved on the interval."""
    m = dict(d_c_kPa={0.0: 3.3, 45.0: -4.0}, d_lambda30=-0.03, inertial_number=7e-4,
             d_c_ci95_kPa={0.0: [-63.8, 70.4], 45.0: [-8.8, 0.9]}, d_lambda30_ci95=[-0.45, 0.39])
    ok, why = A.passes(m, 90.5)
    assert not ok and why == ["Δc(0°) = +3.3 kPa, 95 % interval [-63.8, +70.4] crosses ±9.1: unresolved",
                              "Δλ(30°) = -0.03, 95 % interval [-0.45, +0.39] crosses ±0.05: unresolved"]
    assert A.passes(m, 90.5, resolved=False) == (True, [])


def test_a_costlier_setting_reads_as_a_check_of_the_reference_not_as_a_candidate():
    from analysis.accuracy_report import _verdict
    assert _verdict((True, [], 0.5, 3)) == "**pass**"
    assert _verdict((False, ["Δc(0°) = +20.0 kPa, beyond ±9.0"], 0.5, 3)) == "no: Δc(0°) = +20.0 kPa, beyond ±9.0"
    assert _verdict((True, [], 2.3, 3)) == "costlier; `ref` agrees (resolved)"
    assert _verdict((False, ["λ(30°) not measured"], 2.3, 1)) == \
        "costlier; `ref` not certified against it: λ(30°) not measured"
