"""The interface shear test: its rules (plain numpy) and one tiny run end to end.

The run (module fixture, ~25 s) is checked against equilibrium, not against a number of
its own: in sliding, the force the upper frame pushes with, the force the lower frame holds
with and the interface's own shear (from its contacts) are one force, and the interface's
normal force is the top wall's σn over the bag width.
"""
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from analysis import interface_phi
from bagmodel import interface_shear as ish
from bagmodel.records import read_csv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
YADE = shutil.which("yade")
SCRIPT = os.path.join(ROOT, "yade_scripts", "interface_shear.py")


# ---------------------------------------------------------------- rules

def test_friction_angles_of_a_known_ratio():
    """S/N rising to 0.5 and sliding at 0.4: φ_i peak atan 0.5, sliding atan 0.4 (1e-9)."""
    B = 0.4
    d = np.linspace(0.0, 0.04, 201)
    ratio = np.where(d < 0.01, 0.5 * d / 0.01, np.where(d < 0.015, 0.5, 0.4))
    N = np.full_like(d, 40.0)
    f = ish.friction_angles(d, ratio * N, N, B, d)
    assert f["phi_i_sliding_deg"] == pytest.approx(math.degrees(math.atan(0.4)), abs=1e-9)
    assert f["tau_over_sigma_n_peak"] == pytest.approx(0.5, abs=1e-9)
    assert 0.01 <= f["slip_at_peak_m"] <= 0.015
    assert f["n_records"] == d.size


def test_friction_angles_leave_out_records_without_compression_and_refuse_bad_input():
    d = np.linspace(0, 0.04, 11)
    N = np.full_like(d, 10.0)
    N[3] = 0.0
    S = 0.3 * N
    S[3] = 99.0                          # a record with N = 0 must not count
    f = ish.friction_angles(d, S, N, 0.4)
    assert f["tau_over_sigma_n_sliding"] == pytest.approx(0.3, abs=1e-12) and f["n_records"] == 10
    with pytest.raises(ValueError, match="differ in length"):
        ish.friction_angles(d, S[:-1], N, 0.4)
    with pytest.raises(ValueError, match="no record with a compressive normal force"):
        ish.friction_angles(d, S, np.zeros_like(d), 0.4)


def test_shear_speed_and_travel():
    assert ish.shear_speed(0.4, 0.1) == pytest.approx(0.08)
    assert ish.target_displacement(0.4) == pytest.approx(0.04)
    assert ish.folder_name(100, 2) == "interface_s100_seed2"


def test_envelope_recovers_a_line_and_its_fit_through_the_origin():
    sn = np.array([100.0, 200.0, 300.0])
    e = interface_phi.envelope(sn, 5.0 + sn * math.tan(math.radians(20.0)))
    assert e["c_i"] == pytest.approx(5.0, abs=1e-9) and e["phi_i_deg"] == pytest.approx(20.0, abs=1e-9)
    e0 = interface_phi.envelope(sn, sn * 0.3)
    assert e0["phi_i_origin_deg"] == pytest.approx(math.degrees(math.atan(0.3)), abs=1e-12)
    assert interface_phi.envelope([100.0], [30.0])["phi_i_deg"] is None     # one σn: no line


def test_frame_boxes_touch_the_bags_and_leave_the_interface_free():
    from yade_scripts.interface_shear import frame_boxes
    lower = np.array([[-0.2, -0.1], [0.2, -0.1], [0.2, 0.0], [-0.2, 0.0]])
    upper = lower + [0.0, 0.102]
    boxes, y_i = frame_boxes(lower, upper, radius=0.001, bottom_y=-0.101, top_y=0.103, thickness=1.0,
                             wall_thickness=0.05, gap=0.025)
    assert y_i == pytest.approx(0.001)                    # midway between the two outlines
    (cx, cy, _), (hx, hy, _) = boxes["upper_left"]
    assert cx + hx == pytest.approx(-0.201)                # inner face on the bag particles' outer edge
    assert cy - hy == pytest.approx(y_i + 0.025)           # the gap above the interface
    (cx, cy, _), (hx, hy, _) = boxes["lower_right"]
    assert cx - hx == pytest.approx(0.201)
    assert cy + hy == pytest.approx(y_i - 0.025)


# ---------------------------------------------------------------- one tiny run

def run(args, timeout=600, interpreter=None):
    """`yade -n -x interface_shear.py ...`; with ``interpreter`` the same script under that
    Python (its command line is checked before anything imports YADE)."""
    return subprocess.run(([interpreter] if interpreter else [YADE, "-n", "-x"]) + [SCRIPT] + args,
                          capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, OMP_NUM_THREADS="1"), stdin=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    if YADE is None:
        pytest.skip("yade is not installed")
    out = tmp_path_factory.mktemp("interface") / "interface_s100_seed1"
    p = run(["--sigma-n", "100", "--preset", "tiny", "--out", str(out)])
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    return out


def test_tiny_run_writes_its_files_with_provenance(tiny_run):
    s = json.loads((tiny_run / "summary.json").read_text())
    assert s["status"] == "complete" and s["kind"] == "interface_shear" and s["sigma_n_kPa"] == 100.0
    assert len(s["git_rev"]) == 40 and s["yade_version"].startswith("2023") and s["preset"] == "tiny"
    assert s["parameters"]["contacts"]["bag_interface"]["mu"] == 0.0
    for k in ("phi_i_peak_deg", "phi_i_sliding_deg", "fabric_share_of_normal_sliding", "inertial_number",
              "prepared", "contact_pairs_used", "code_sha256"):
        assert k in s, k
    assert (tiny_run / "series.csv").read_text().split("\n", 1)[0].split(",") == list(ish.COLUMNS)
    R = read_csv(tiny_run / "series.csv")
    assert R["displacement_m"][-1] == pytest.approx(ish.target_displacement(0.4), rel=0.05)


def test_tiny_run_is_in_equilibrium_while_it_slides(tiny_run):
    """Sliding (the last half of the travel): push, hold and interface shear agree within
    15 % (tiny is coarse and fast: I ~ 7e-3); the interface's N is the top wall's σn · B
    within 10 % (N is resolved on the bags' mean axis, which tilts as they shear, taking a
    share of S: measured 7.5 % in tiny); σn held within 10 % of 100 kPa at every record
    after the first three."""
    s = json.loads((tiny_run / "summary.json").read_text())
    assert s["push_over_shear_sliding"] == pytest.approx(1.0, abs=0.15)
    assert s["hold_over_shear_sliding"] == pytest.approx(1.0, abs=0.15)
    assert s["normal_over_wall_sliding"] == pytest.approx(1.0, abs=0.10)
    assert s["sigma_n_error_max_pct"] < 10.0
    assert 0.0 < s["phi_i_sliding_deg"] <= s["phi_i_peak_deg"] < 45.0


def test_the_same_command_again_does_nothing(tiny_run):
    before = (tiny_run / "summary.json").read_text()
    p = run(["--sigma-n", "100", "--preset", "tiny", "--out", str(tiny_run)], timeout=120)
    assert p.returncode == 0 and "nothing to do" in p.stdout
    assert (tiny_run / "summary.json").read_text() == before


def test_analysis_reads_the_run(tiny_run, tmp_path):
    runs, left = interface_phi.read_runs(str(tiny_run.parent))
    assert len(runs) == 1 and not left
    assert interface_phi.main([str(tiny_run.parent), "--json", str(tmp_path / "phi.json")]) == 0
    res = json.loads((tmp_path / "phi.json").read_text())
    assert res["sliding"]["phi_i_origin_deg"] == pytest.approx(runs[0]["phi_i_sliding_deg"], abs=1e-9)


@pytest.mark.skipif(YADE is None, reason="yade is not installed")
@pytest.mark.parametrize("args, needle", [
    (["--sigma-n", "0"], "--sigma-n=0 is outside the accepted range"),
    (["--sigma-n", "x"], "--sigma-n='x' is not a number"),
    (["--sigma-n", "100", "--set", "contacts.bag_bag.mu=0.3"], "contacts.bag_bag.mu=0.3 cannot reach YADE"),
])
def test_bad_input_is_one_line_and_exit_2(args, needle, tmp_path):
    """Under YADE for the override it refuses, under Debian's Python for the rest: the script
    reads its command line the same way under both, before YADE is imported."""
    p = run(args + ["--preset", "tiny", "--out", str(tmp_path / "o")], timeout=60,
            interpreter=None if "cannot reach YADE" in needle else sys.executable)
    assert p.returncode == 2, p.stderr
    errors = [ln for ln in p.stderr.splitlines() if "error" in ln]
    assert len(errors) == 1 and needle in errors[0], p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "o" / "summary.json").exists()
