"""The interface study's settings side by side (analysis.interface_study), without YADE.

The settings come from bagmodel/studies.toml; φ_i of a setting is found by the friction values
its interface shear runs record; a setting without calibration runs borrows the matrix's, and
then gives the c it would give with those runs copied into its folder; the overall share of
runs the closed form names right adds up the per-δ shares of analysis.theory_inputs.
"""
import json
import math
import os
import shutil
import subprocess
import sys

import pytest

from analysis import interface_study as IS
from analysis import load, theory_inputs
from bagmodel.records import write_json
from test_theory_inputs import write_run  # noqa: E402  (tests/ is on sys.path; "tests" may be YADE's after it loads)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SMOKE = os.path.join(ROOT, "tests", "fixtures", "smoke")


def test_the_settings_are_the_four_friction_pairs_of_the_studies_file():
    sts = IS.settings("fast")
    assert [s.pair for s in sts] == [(0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)]
    assert sts[0].study is None and sts[0].folder == "fast"
    assert [s.study for s in sts[1:]] == ["interfaces-fabric", "interfaces-bag", "interfaces-both"]
    assert sts[1].folder == "fast-mu/fabric0.5-interface0" and sts[3].name == "fabric0.5-interface0.5"


def _interface_run(folder, sigma_n, ratio_sliding, ratio_peak, mu_pb=0.0, mu_i=0.0, preset="fast",
                   status="complete", seed=1, extra=None):
    os.makedirs(folder, exist_ok=True)
    overrides = dict(extra or {})
    if mu_pb:
        overrides["contacts.particle_bag.mu"] = mu_pb
    if mu_i:
        overrides["contacts.bag_interface.mu"] = mu_i
    write_json(os.path.join(folder, "summary.json"), {"overrides": overrides,
        "kind": "interface_shear", "status": status, "preset": preset, "seed": seed, "sigma_n_kPa": sigma_n,
        "tau_over_sigma_n_sliding": ratio_sliding, "tau_over_sigma_n_peak": ratio_peak,
        "phi_i_sliding_deg": math.degrees(math.atan(ratio_sliding)),
        "phi_i_peak_deg": math.degrees(math.atan(ratio_peak)),
        "parameters": {"contacts": {"particle_bag": {"mu": mu_pb}, "bag_interface": {"mu": mu_i}}}})


def test_phi_i_is_grouped_by_the_overrides_the_runs_record(tmp_path):
    """Folder names do not matter: the runs' own overrides do, so a run of another bag-particle
    spacing is never pooled with Table 1's.  Equal τ/σn at every σn gives φ_i = atan(τ/σn)
    through the origin (1e-9); an unfinished run and a run of another preset are left out."""
    root = str(tmp_path / "fast")
    for sn in (100, 200, 300):
        _interface_run(os.path.join(root, "interface", f"interface_s{sn}_seed1"), sn, 0.17, 0.21)
        _interface_run(os.path.join(root, "interface-whatever", f"interface_s{sn}_seed1"), sn, 0.38, 0.42, mu_pb=0.5)
    _interface_run(os.path.join(root, "interface-whatever", "interface_s400_seed1"), 400, 0.9, 0.9,
                   mu_pb=0.5, status="running")
    _interface_run(os.path.join(root, "interface-other", "interface_s100_seed1"), 100, 0.9, 0.9, mu_pb=0.5,
                   preset="smoke")
    _interface_run(os.path.join(root, "interface-touching", "interface_s100_seed1"), 100, 0.05, 0.05,
                   extra={"geometry.bag_particle_spacing": "touching"})
    phis = IS.phi_i_by_setting(root, "fast")
    table1, fabric = IS.settings("fast")[0].overrides, IS.settings("fast")[1].overrides
    assert table1 == () and fabric == (("contacts.particle_bag.mu", 0.5),)
    assert set(phis) == {table1, fabric, (("geometry.bag_particle_spacing", "touching"),)}
    assert phis[table1]["phi_i_deg"] == pytest.approx(math.degrees(math.atan(0.17)), abs=1e-9)
    assert phis[table1]["n_runs"] == 3
    assert phis[fabric]["phi_i_deg"] == pytest.approx(math.degrees(math.atan(0.38)), abs=1e-9)
    assert phis[fabric]["phi_i_peak_deg"] == pytest.approx(math.degrees(math.atan(0.42)), abs=1e-9)
    assert phis[fabric]["n_runs"] == 3 and phis[fabric]["sigma_n_kPa"] == [100.0, 200.0, 300.0]


def test_a_setting_without_calibration_gives_the_c_it_would_with_the_matrix_runs_copied_in(tmp_path):
    """Borrowing the matrix's calibration is the same as copying its calib_* folders in."""
    base, setting, copied = (str(tmp_path / n) for n in ("fast", "fast-mu/s", "copied"))
    for dest in (base, setting, copied):
        os.makedirs(dest)
    for name in os.listdir(SMOKE):
        src = os.path.join(SMOKE, name)
        if not os.path.isdir(src):
            continue
        if name.startswith("calib_"):
            shutil.copytree(src, os.path.join(base, name))
            shutil.copytree(src, os.path.join(copied, name))
        elif name.startswith("d45_"):
            shutil.copytree(src, os.path.join(setting, name))
            shutil.copytree(src, os.path.join(copied, name))
    borrowed = IS.setting_results(setting, base, deltas=(45.0,))
    assert sorted(c.name for c in borrowed.calibration()) == ["calib_s100", "calib_s200", "calib_s300"]
    a = IS.summarise(None, borrowed, None)[45.0]
    b = IS.summarise(None, load.load_results(copied, deltas=(45.0,), sigma3s=IS.SIGMA3S), None)[45.0]
    assert math.isfinite(a["phi_calibration_deg"]) and a["phi_calibration_deg"] == b["phi_calibration_deg"]
    assert a["c_kPa"] == b["c_kPa"] and a["n_runs"] == b["n_runs"] == 3
    assert IS.setting_results(base, base).calibration()          # the matrix keeps its own


@pytest.fixture()
def study_root(tmp_path):
    """Synthetic runs that fail at Eq. (11) (tests/test_theory_inputs.py) as the matrix's
    (0, 0) and as the soil-on-fabric setting, with φ_i measured for (0, 0) only."""
    results = str(tmp_path / "results")
    for folder in ("fast", "fast-mu/fabric0.5-interface0"):
        for seed in (1, 2):
            for s3 in (100, 200, 300):
                for d, T, slip in ((0, 6000.0, 0.0), (45, 1200.0, 1.2)):
                    write_run(os.path.join(results, folder), d, s3, seed, T=T, slip_rate=slip)
    for sn in (100, 200, 300):
        _interface_run(os.path.join(results, "fast", "interface", f"interface_s{sn}_seed1"), sn,
                       math.tan(math.radians(5.0)), math.tan(math.radians(6.0)))
    return results


def test_the_report_counts_what_the_closed_form_names_as_theory_inputs_does(study_root):
    """At φ_i = 5° the closed form names every synthetic run right (the wrapped soil at 0°, slip
    at 45°: tests/test_theory_inputs.py); the setting without a φ_i is not counted."""
    code = subprocess.run([sys.executable, "-m", "analysis.interface_study", study_root, "--preset", "fast",
                           "--no-figure"], cwd=ROOT, capture_output=True, text=True)
    assert code.returncode == 0, code.stderr
    out = os.path.join(study_root, "fast-mu")
    doc = json.load(open(os.path.join(out, "interface_study.json")))
    rows = {(r["setting"], r["delta_deg"]): r for r in doc["rows"]}
    assert set(rows) == {(s, d) for s in ("fabric0-interface0", "fabric0.5-interface0") for d in (0.0, 45.0)}
    expected = theory_inputs.by_delta(load.load_results(os.path.join(study_root, "fast"), deltas=IS.DELTAS,
                                                        sigma3s=IS.SIGMA3S), phi_i_deg=5.0)
    for d in (0.0, 45.0):
        r = rows[("fabric0-interface0", d)]
        assert r["phi_i_deg"] == pytest.approx(5.0, abs=1e-9)
        assert r["n_named"] == 6 and r["named_right"] == round(expected[d]["mechanism_agreement"] * 6) == 6
        assert rows[("fabric0.5-interface0", d)]["n_named"] == 0 and rows[("fabric0.5-interface0", d)]["phi_i_deg"] is None
    assert rows[("fabric0-interface0", 45.0)]["predicted_interface_slip"] == 6
    assert rows[("fabric0-interface0", 45.0)]["governing_interface_slip"] == 6
    assert doc["overall"]["n_named"] == 12 and doc["overall"]["share_named_right"] == 1.0
    md = open(os.path.join(out, "interface_study.md")).read()
    assert "12 of 12 runs (100 %)" in md and "not measured" in md
    header = open(os.path.join(out, "interface_study.csv")).readline().strip().split(",")
    assert {"setting", "delta_deg", "c_kPa", "c_lo_kPa", "c_hi_kPa", "named_right", "phi_i_deg"} <= set(header)


def test_a_missing_results_folder_is_one_line_and_exit_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "analysis.interface_study", str(tmp_path / "nope")], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "results=" in r.stderr


def test_a_setting_with_one_seed_still_has_its_c(tmp_path):
    """δ = 0° runs one seed in the interfaces-* studies: no interval, but the envelope's c."""
    folder = str(tmp_path / "one")
    for s3 in (100, 200, 300):
        write_run(folder, 0, s3, 1, T=6000.0)
    v = IS.summarise(None, load.load_results(folder, deltas=(0.0,), sigma3s=IS.SIGMA3S), None)[0.0]
    assert v["c_ci95_kPa"] is None and v["c_kPa"] is not None and math.isfinite(v["c_kPa"]) and v["c_kPa"] > 0
