"""The design chart (analysis/design_chart.py): the slip limit as a cohesion against its closed
form, the 'unsafe from' rule, and the chart of a real study (the smoke fixtures) in the report,
its figure inline and its data as CSV."""
import csv
import math
import os
import shutil

import pytest

from analysis import design_chart as D
from analysis import run
from bagmodel import theory

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join(ROOT, "tests", "fixtures", "smoke")


def test_the_slip_limit_at_45_deg_is_the_cohesion_of_sigma1_over_sigma3_of_the_plane_of_weakness():
    """At δ = 45°, c_i = 0: σ1/σ3 = (1 + tan φ_i)/(1 − tan φ_i), so on the envelope at φ the
    cohesion is σ3 (σ1/σ3 − K_p)/(2√K_p), averaged over the σ3 fitted (1e-12)."""
    phi_i, phi, s3s = 10.0, 24.0, [100.0, 200.0, 300.0]
    t = math.tan(math.radians(phi_i))
    kp = float(theory.passive_coefficient(phi))
    want = sum(s * ((1 + t) / (1 - t) - kp) / (2 * math.sqrt(kp)) for s in s3s) / 3
    assert D.slip_cohesion_kPa(45.0, phi_i, phi, s3s) == pytest.approx(want, rel=1e-12)
    # no slip where δ <= φ_i, and none without φ_i
    assert math.isnan(D.slip_cohesion_kPa(8.0, phi_i, phi, s3s))
    assert math.isnan(D.slip_cohesion_kPa(45.0, None, phi, s3s))


def row(d, c, lo, hi, eq19, eq14):
    r = {k: math.nan for k in D.COLUMNS}
    r.update(delta_deg=d, c_sim_kPa=c, c_ci95_low_kPa=lo, c_ci95_high_kPa=hi, cT_eq19_kPa=eq19, cT_eq14_kPa=eq14,
             n_seeds=3)
    return r


def test_a_closed_form_is_unsafe_from_the_first_inclination_where_the_interval_lies_below_it():
    rows = [row(0, 90, 60, 120, 110, 110), row(15, 60, 40, 80, 85, 70), row(30, 20, 5, 35, 60, 30),
            row(45, -20, -40, 0, 0, 9)]
    assert D.unsafe_from_deg(rows, "cT_eq19_kPa") == 15        # 80 < 85: the interval lies below
    assert D.unsafe_from_deg(rows, "cT_eq14_kPa") == 45        # 0 < 9; 35 > 30 at 30°
    # no interval, no verdict
    assert D.unsafe_from_deg([row(0, 90, math.nan, math.nan, 200, 200)], "cT_eq19_kPa") is None


def test_the_chart_of_a_study_is_in_its_report_inline_with_its_data(tmp_path):
    root = str(tmp_path / "smoke")
    shutil.copytree(FIXTURES, root)
    assert run.main([root]) == 0
    out = os.path.join(root, "analysis")
    assert os.path.getsize(os.path.join(out, "design_chart.png")) > 10_000
    text = open(os.path.join(out, "report.md")).read()
    sec = text.split("## Design chart", 1)[1].split("\n## ", 1)[0]
    assert "![Design chart](design_chart.png)" in sec and "[design_chart.csv](design_chart.csv)" in sec
    with open(os.path.join(out, "design_chart.csv")) as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == D.COLUMNS and [float(r["delta_deg"]) for r in rows] == [0.0, 45.0]
    # the chart's numbers are the study's own: Eq. (19) at δ = 0 is Eq. (14) at T_v, and the
    # table row says so
    from analysis.study import analyse
    st = analyse(root)
    r0 = rows[0]
    assert float(r0["cT_eq19_kPa"]) == pytest.approx(st.comparison[0.0].cT_eq19_kPa, rel=1e-12)
    assert float(r0["cT_eq14_kPa"]) == pytest.approx(float(r0["cT_eq19_kPa"]), rel=1e-12)
    assert float(r0["T_N_per_m"]) == pytest.approx(st.comparison[0.0].T_N_per_m, rel=1e-12)
    # one seed: no interval, so no verdict of 'unsafe'
    assert r0["c_ci95_low_kPa"] == "" and r0["eq19_unsafe"] == "False"
    assert "not unsafe at any δ of the study (or no interval)" in sec
    # the paper's bag beside it, from the study of record as shipped
    from analysis.reference import read_reference
    ref = {r["delta_deg"]: r for r in read_reference()[0] if r["quantity"] == "c"}
    for r in rows:
        want = ref[float(r["delta_deg"])]
        assert (float(r["c_paper_bag_kPa"]), float(r["c_paper_bag_ci95_low_kPa"]),
                float(r["c_paper_bag_ci95_high_kPa"])) == (want["value"], want["ci95_low"], want["ci95_high"])
    assert f"| {ref[0.0]['value']:.1f} [{ref[0.0]['ci95_low']:.1f}, {ref[0.0]['ci95_high']:.1f}] |" in sec


def test_the_slip_limit_of_the_plane_that_ends_in_fill_is_jennings_at_the_runs_persistence(tmp_path):
    """Synthetic runs in a 0.53 m box, the smoke calibration as the fill: the chart's second
    slip limit is the slip limit at φ_eff = nonpersistent_plane(φ_i, calibration φ, k), k the
    runs' joint persistence (1e-12), and it lies above the single plane's."""
    from analysis import load, theory_inputs
    from analysis.study import study_from_results
    from test_theory_inputs import write_run
    from test_interface_study import _interface_run
    root = str(tmp_path / "syn")
    for seed in (1, 2):
        for s3 in (100, 200, 300):
            write_run(root, 0, s3, seed, T=6000.0, box_width=0.53)
            write_run(root, 45, s3, seed, T=1200.0, box_width=0.53)
            shutil.copytree(os.path.join(FIXTURES, f"calib_s{s3}"), os.path.join(root, f"calib_s{s3}_seed{seed}"))
    for sn in (100, 200, 300):
        _interface_run(os.path.join(root, "interface", f"interface_s{sn}_seed1"), sn, math.tan(math.radians(8.0)),
                       math.tan(math.radians(9.0)))
    st = study_from_results(load.load_results(root, deltas="present"))
    rows = {r["delta_deg"]: r for r in D.chart_rows(st)}
    k = theory_inputs.case_persistence(st.results.bagged(45.0)[0])
    phi_eff = theory.nonpersistent_plane(8.0, st.phi_calibration_deg, k)[1]
    r = rows[45.0]
    assert r["phi_nonpersistent_deg"] == pytest.approx(phi_eff, rel=1e-12)
    assert r["c_slip_nonpersistent_kPa"] == pytest.approx(
        D.slip_cohesion_kPa(45.0, phi_eff, r["phi_deg"], list(st.results.sigma3s)), rel=1e-12)
    assert r["c_slip_nonpersistent_kPa"] > r["c_slip_kPa"]
    assert math.isnan(rows[0.0]["c_slip_nonpersistent_kPa"])          # δ ≤ φ_eff: no slip
