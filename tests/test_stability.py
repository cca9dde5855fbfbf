"""Numerical stability at the extremes (docs/stability.md), at the `tiny` preset.

Every extreme either completes with sane, physically ordered results or stops
with the blow-up message (exit 3, summary status "blowup") -- never NaN in the
outputs, never a disc outside an intact bag.  The extremes are the `stability` study
of bagmodel/studies.toml; what happened at each is recorded in docs/stability.md.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.path import Path

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
from bagmodel import studies  # noqa: E402
from bagmodel.records import read_csv  # noqa: E402
from tests.shared_runs import run_once, stability_command  # noqa: E402

YADE = shutil.which("yade")
pytestmark = pytest.mark.skipif(YADE is None, reason="yade is not installed")
SCRIPT = os.path.join(ROOT, "yade_scripts", "biaxial.py")

STUDY = studies.get("stability")
# name: (delta, sigma3, bags, extra --set overrides)
CASES = {name: (c["delta"], c["sigma3"], c["bags"], list(c["set"])) for name, c in STUDY.cases.items()}
MUST_COMPLETE = tuple(name for name, c in STUDY.cases.items() if c["must_complete"])
# `make stability` sets STABILITY_ALL=1 and runs the inner points too (in_suite = false)
ALL = os.environ.get("STABILITY_ALL") == "1"
INNER = pytest.mark.skipif(not ALL, reason="an inner point, not an extreme: run by `make stability`")
_results = {}


def run_case(name, tmp_path_factory):
    """(process result, out folder, summary) of one extreme, run once per test session
    (tests/shared_runs.py: test_biaxial_cli.py reads the δ = 0° extreme too)."""
    if name in _results:
        return _results[name]
    cmd = stability_command(name)
    code, stdout, stderr, out, ran = run_once(tmp_path_factory, cmd)
    p = subprocess.CompletedProcess(cmd, code, stdout, stderr)
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    _results[name] = (p, out, summary)
    if ran:                                  # one line per extreme, whichever worker ran it
        log_outcome(name, p, out, summary)
    return _results[name]


def log_outcome(name, p, out, summary):
    """One line per extreme in results/stability/outcomes.jsonl, for docs/stability.md."""
    row = dict(case=name, args=CASES[name], exit=p.returncode)
    if summary:
        row.update({k: summary.get(k) for k in ("status", "message", "failure", "strength_kPa",
                                                 "T_mid_at_failure_N_per_m", "broken_links_final",
                                                 "sigma3_error_max_pct", "dt_s", "dt_critical_s",
                                                 "inertial_number", "warning", "git_rev")})
        if (out / "series.csv").exists():
            R = read_csv(out / "series.csv")
            s3 = summary["sigma3_kPa"]
            if s3 > 0 and len(R["eps1"]) > 1:
                e = np.maximum(abs(R["sigma3_left_kPa"] - s3), abs(R["sigma3_right_kPa"] - s3))[1:] / s3
                row["sigma3_error_p95_pct"] = float(np.percentile(e, 95) * 100)
            row["any_nan"] = bool(any(not np.all(np.isfinite(v)) for v in R.values()))
    folder = os.path.join(ROOT, "results", "stability")
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "outcomes.jsonl"), "a") as fh:
        fh.write(json.dumps(row) + "\n")


def no_disc_outside_intact_bag(out):
    """Independent check on the final snapshot: discs of an intact bag lie inside its outline."""
    snap = np.load(out / "contacts_final.npz", allow_pickle=False)
    prof = read_csv(out / "profiles.csv")
    last = prof["eps1_target"] == prof["eps1_target"].max()
    for k in np.unique(snap["bag"][snap["bag"] >= 0]):
        intact = prof["intact"][last & (prof["bag"] == k)]
        if intact.size and not np.all(intact == 1):
            continue  # an open bag may lose discs; broken_links says so
        ring = (snap["kind"] == "bag_particle") & (snap["bag"] == k)
        inner = (snap["kind"] == "bag_disc") & (snap["bag"] == k)
        poly = Path(np.column_stack([snap["x_m"][ring], snap["y_m"][ring]]))
        inside = poly.contains_points(np.column_stack([snap["x_m"][inner], snap["y_m"][inner]]))
        assert inside.all(), f"bag {k}: {int((~inside).sum())} discs outside an intact bag"


def check_sane(name, p, out, summary):
    assert p.returncode in (0, 3), (name, p.returncode, p.stderr[-1500:])
    assert "Traceback" not in p.stderr, p.stderr[-1500:]
    assert summary is not None
    if p.returncode == 3:
        assert summary["status"] == "blowup" and summary["message"]
        assert "BLOW-UP" in p.stdout
        return False
    assert summary["status"] == "complete"
    R = read_csv(out / "series.csv")
    for col, values in R.items():
        assert np.all(np.isfinite(values)), (name, col)
    assert summary["strength_kPa"] > 0
    assert R["eps1"][-1] >= 0.145
    if name == "dt_1.0":
        # at the critical step itself the run may finish, but it must say so
        assert "x critical" in summary.get("warning", ""), summary.get("warning")
        return True
    if summary["sigma3_kPa"] > 0:
        # interval means of σ3 stay near the target through the shear.  tiny is coarse
        # (a side wall carries ~10 contacts) and a slip along the frictionless bag
        # interfaces unloads a wall for a record or two: 95 % of records within 10 %.
        s3 = summary["sigma3_kPa"]
        err = np.maximum(abs(R["sigma3_left_kPa"] - s3), abs(R["sigma3_right_kPa"] - s3))[1:] / s3
        assert np.percentile(err, 95) < 0.10, (name, np.percentile(err, 95))
    if summary["n_bags"]:
        no_disc_outside_intact_bag(out)
    return True


@pytest.mark.parametrize("name", [n if c["in_suite"] else pytest.param(n, marks=INNER)
                                  for n, c in STUDY.cases.items()])
def test_extreme_completes_sanely_or_stops_cleanly(name, tmp_path_factory):
    p, out, summary = run_case(name, tmp_path_factory)
    completed = check_sane(name, p, out, summary)
    if name in MUST_COMPLETE:
        assert completed, f"{name} should complete at the tiny preset: {summary.get('message')}"


def test_confinement_orders_strength(tmp_path_factory):
    """Higher σ3, higher strength: 10 kPa < 100 kPa < 1000 kPa (δ = 0)."""
    s = [run_case(n, tmp_path_factory)[2]["strength_kPa"] for n in ("sigma3_10", "delta0", "sigma3_1000")]
    assert s[0] < s[1] < s[2], s


def test_weak_bag_breaks_and_strong_bag_does_not(tmp_path_factory):
    _, _, weak = run_case("weak_bag", tmp_path_factory)
    _, _, strong = run_case("unbreakable_bag", tmp_path_factory)
    if weak["status"] == "complete":
        assert weak["broken_links_final"] > 0
        assert weak["failure"] in ("bag_break", "peak")
    assert strong["broken_links_final"] == 0
    # with bags intact at 1000 kPa their tension is far above the weak bag's 300 N/m limit
    assert strong["T_mid_at_failure_N_per_m"] > 300.0


def test_inclination_lowers_bag_tension(tmp_path_factory):
    """The paper's main finding, robust even at tiny size: T(0°) > T(90°) at failure."""
    t0 = run_case("delta0", tmp_path_factory)[2]["T_mid_at_failure_N_per_m"]
    t90 = run_case("delta90", tmp_path_factory)[2]["T_mid_at_failure_N_per_m"]
    assert t0 > t90, (t0, t90)


def _biaxial(args, out):
    cmd = [YADE, "-n", "-x", SCRIPT, "--delta", "0", "--sigma3", "100", "--out", str(out)] + args
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900,
                          env=dict(os.environ, OMP_NUM_THREADS="1"), stdin=subprocess.DEVNULL)


@pytest.mark.parametrize("preset, dt_safety", [("fast", "1.0"), ("paper", None)])
def test_physics_preset_above_safe_dt_is_refused(preset, dt_safety, tmp_path):
    """fast/paper above 0.5 x critical: one line naming dt and the limit, exit 2, nothing written."""
    args = ["--preset", preset]
    if dt_safety:
        args += ["--set", f"dt_safety={dt_safety}"]
    else:
        args += ["--set", "dt_s=2e-6"]      # paper's fixed step raised above 0.5 x its 1.73e-6 s
    p = _biaxial(args, tmp_path)
    assert p.returncode == 2, p.stdout[-800:] + p.stderr[-800:]
    # YADE's own banner goes to stderr too; ours is the one line that starts "biaxial.py:"
    err = [ln for ln in p.stderr.splitlines() if ln.startswith("biaxial.py:")]
    assert "Traceback" not in p.stderr
    assert len(err) == 1 and "x the critical step" in err[0] and "--allow-unsafe-dt" in err[0], err
    assert not (tmp_path / "summary.json").exists()


def test_override_runs_and_is_recorded(tmp_path):
    """--allow-unsafe-dt runs the refused case and says so in summary.json (a fast case made
    cheap by coarsening and a short shear; the guard looks at the preset name and dt only)."""
    p = _biaxial(["--preset", "fast", "--set", "dt_safety=0.6", "--set", "size_scale=4",
                  "--set", "eps1_max=0.005", "--set", "growth_steps=600",
                  "--set", "consolidation_max_steps=1000", "--allow-unsafe-dt"], tmp_path)
    assert p.returncode == 0, p.stdout[-1500:] + p.stderr[-1500:]
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["allow_unsafe_dt"] is True
    assert s["dt_s"] / s["dt_critical_s"] == pytest.approx(0.6, rel=1e-9)
    assert "x critical" in s.get("warning", "")
