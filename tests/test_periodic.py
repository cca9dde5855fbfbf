"""The periodic biaxial test of the fill (yade_scripts/periodic.py, bagmodel/periodic.py).

- Plain numpy: the stress units (YADE's cell stress × −L_z/t), the periodic packing, the
  disc count and sizes of the calibration box, φ from a series.
- One `tiny` run in a `yade -n -x` subprocess (module fixture, about 5 s), as a user starts
  it: σ_xx is held within 1 % of σ3 while ε_yy grows to eps1_max; the cell's stress, as the
  driver rescales it, is the Love–Weber stress of its discs (bagmodel.bag_stress) and the
  mean of the contact forces across cuts; the files carry their provenance; the same
  command again does nothing; bad input is one line and exit 2.
"""
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bagmodel import periodic as pr
from bagmodel.bag_stress import love_weber_stress
from bagmodel.parameters import load_preset
from bagmodel.records import _clean, read_csv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "yade_scripts", "periodic.py")
YADE = shutil.which("yade")
needs_yade = pytest.mark.skipif(YADE is None, reason="yade is not installed")
SIGMA3 = 100.0


# ------------------------------------------------------------------ plain numpy

def test_stress_units_round_trip_and_factor():
    # a 2D compressive σ per metre of thickness is the YADE goal −σ t / L_z, and back
    for lz, t in ((0.072, 1.0), (0.192, 1.0), (0.05, 0.1)):
        g = pr.yade_goal(1e5, lz, t)
        assert g == pytest.approx(-1e5 * t / lz)
        assert float(pr.stress_2d(g, lz, t)) == pytest.approx(1e5)
        assert pr.stress_factor(lz, t) == pytest.approx(lz / t)


def test_cell_depth_clears_the_periodic_collider():
    # L_z > 2.1 × the largest Aabb (d_max + Verlet enlargement 2 × 0.5 r_min) for every preset
    for name in ("tiny", "smoke", "fast", "paper"):
        g = load_preset(name).geometry
        assert pr.cell_depth(g.d_max) > 2.1 * (g.d_max + g.d_min / 2)


def test_periodic_rsa_places_without_overlap():
    rng = np.random.default_rng(3)
    g = load_preset("smoke").geometry
    r = pr.fill_diameters(g, 300, rng) / 2
    side = pr.loose_side(r, 0.5)
    xy, rr = pr.periodic_rsa(r, side, rng)
    assert np.all((xy >= 0) & (xy < side))
    assert sorted(rr) == sorted(r)
    d = xy[:, None, :] - xy[None, :, :]
    d -= side * np.round(d / side)                      # nearest image
    dist = np.hypot(d[..., 0], d[..., 1])
    np.fill_diagonal(dist, np.inf)
    assert np.all(dist >= (rr[:, None] + rr[None, :]) * (1 - 1e-12))
    assert math.pi * np.sum(rr ** 2) / side ** 2 == pytest.approx(0.5)


def test_same_discs_as_the_calibration_box():
    from bagmodel.geometry import build_specimen
    g = load_preset("tiny").geometry
    n = pr.calibration_disc_count(g)
    box = build_specimen(g, 0, 0.0, 1)
    assert n == len(box.fill_radii) + box.rsa_failed
    d = pr.fill_diameters(g, n, np.random.default_rng(1))
    if box.rsa_failed == 0:
        np.testing.assert_allclose(np.sort(d / 2), np.sort(box.fill_radii), rtol=1e-12)
    assert 1300 < pr.calibration_disc_count(load_preset("fast").geometry) < 1700


def test_phi_summary_of_a_synthetic_series():
    e = np.linspace(0, 0.15, 301)
    q = 150 * (e / 0.03) * np.exp(1 - e / 0.03)          # peak 150 kPa at ε = 3 %
    q = np.where(e > 0.03, 100 + 50 * np.exp(-(e - 0.03) / 0.02), q)
    sxx = np.full_like(e, 100.0)
    S = dict(eps_yy=e, eps_v=-0.1 * e, sigma_xx_kPa=sxx, sigma_yy_kPa=sxx + q, deviator_kPa=q)
    f = pr.phi_summary(S)
    assert f["eps_yy_at_peak"] == pytest.approx(0.03, abs=0.005)     # the running mean moves it a little
    assert f["phi_peak_deg"] == pytest.approx(math.degrees(math.asin(f["strength_kPa"] / (200 + f["strength_kPa"]))))
    assert 140 < f["strength_kPa"] < 150
    assert f["critical_window_eps_yy"] == pytest.approx([0.15 - pr.CRITICAL_WINDOW, 0.15])
    crit = (e >= 0.15 - pr.CRITICAL_WINDOW - 1e-12)
    assert f["phi_critical_deg"] == pytest.approx(np.mean(pr.mobilised_phi_deg(sxx[crit] + q[crit], sxx[crit])))
    assert f["dilatancy_critical"] == pytest.approx(-0.1)


# ------------------------------------------------------------------ one tiny run

def run(args, timeout=300, interpreter=None):
    """`yade -n -x periodic.py ...`; with ``interpreter`` the same script under that Python (its
    command line is checked before anything imports YADE, without YADE's 3 s of start-up)."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run(([interpreter] if interpreter else [YADE, "-n", "-x"]) + [SCRIPT] + args,
                          capture_output=True, text=True, timeout=timeout, env=env, stdin=subprocess.DEVNULL, cwd=ROOT)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("periodic") / "periodic_s100_seed1"
    p = run(["--sigma3", "100", "--preset", "tiny", "--seed", "1", "--out", str(out)])
    return p, out


@needs_yade
def test_run_writes_its_files_with_provenance(tiny_run):
    p, out = tiny_run
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    for name in ("series.csv", "summary.json", "contacts_final.npz", "run.log"):
        assert (out / name).exists(), name
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "complete" and s["kind"] == "periodic"
    assert s["preset"] == "tiny" and s["seed"] == 1 and s["sigma3_kPa"] == SIGMA3
    assert s["parameters"] == json.loads(json.dumps(_clean(load_preset("tiny").as_dict())))
    assert s["yade_version"].startswith("2023")
    assert len(s["git_rev"]) == 40
    assert s["n_discs"] == pr.calibration_disc_count(load_preset("tiny").geometry)
    for k in ("phi_peak_deg", "phi_critical_deg", "strength_kPa", "sigma_xx_at_peak_kPa", "eps_yy_at_peak",
              "wall_s", "dt_s", "cell_depth_m", "stress_factor", "prepared", "sigma3_error_max_pct"):
        assert s[k] is not None, k
    assert s["critical_window_eps_yy"] == pytest.approx([0.10, 0.15])
    assert 0 < s["phi_critical_deg"] < 45 and 0 < s["phi_peak_deg"] < 45
    assert s["phi_peak_deg"] == pytest.approx(math.degrees(math.asin(
        s["strength_kPa"] / (2 * s["sigma_xx_at_peak_kPa"] + s["strength_kPa"]))))
    assert (out / "series.csv").read_text().split("\n", 1)[0].split(",") == list(pr.COLUMNS)


@needs_yade
def test_sigma_xx_held_while_eps_yy_grows(tiny_run):
    p, out = tiny_run
    assert p.returncode == 0, p.stderr[-3000:]
    R = read_csv(out / "series.csv")
    e = R["eps_yy"]
    assert np.all(np.diff(e) > 0)
    assert e[-1] == pytest.approx(0.15, abs=1e-3)
    # the cell shortens at the preset's engineering strain rate (the box's top wall ε̇ h0)
    rate = np.diff(e) / np.diff(R["time_s"])
    np.testing.assert_allclose(rate[1:], load_preset("tiny").numerics.axial_strain_rate_per_s, rtol=0.01)
    err = np.abs(R["sigma_xx_kPa"][3:] - SIGMA3) / SIGMA3
    assert err.max() < 0.01, err.max()
    assert np.all(R["deviator_kPa"][3:] > 0)               # σ_yy is the major stress in shear


@needs_yade
def test_cell_stress_is_the_love_weber_stress_of_the_discs(tiny_run):
    p, out = tiny_run
    assert p.returncode == 0, p.stderr[-3000:]
    z = np.load(out / "contacts_final.npz")
    lx, ly, lz = z["cell_m"]
    t = float(z["thickness_m"])
    s = json.loads((out / "summary.json").read_text())
    # z is left alone: the cell keeps its z size through compaction and shear
    assert lz == s["cell_depth_m"] == pr.cell_depth(load_preset("tiny").geometry.d_max)
    assert s["stress_factor"] == pytest.approx(lz / t)
    branch = np.concatenate([z["branch1_m"], z["branch2_m"]])
    force = np.concatenate([z["force1_N"], z["force2_N"]])
    lw = love_weber_stress(branch, force, lx * ly, t)
    s2d = np.asarray(z["stress_2d_Pa"])[:2, :2]
    sym = 0.5 * (s2d + s2d.T)
    assert lw[0, 0] > 0.5e5 and lw[1, 1] > lw[0, 0]        # compressive, σ_yy major
    np.testing.assert_allclose(sym, lw, rtol=1e-9, atol=1e-6 * lw[1, 1])
    # the factor from first principles: YADE divides Σ f ⊗ l by the cell volume lx ly lz,
    # tension positive; the 2D stress divides it by lx ly t, compression positive
    raw = np.asarray(z["stress_yade"])[:2, :2]
    np.testing.assert_allclose(-0.5 * (raw + raw.T) * lz / t, lw, rtol=1e-9, atol=1e-6 * lw[1, 1])

    # a hand sum of contact forces across cuts: the mean over evenly spaced cuts x = X
    # (y = Y) of −Σ f_x (f_y) on the body below the cut, over ly t (lx t); its mean over
    # cuts is the Love–Weber sum (a branch |l_x| crosses a fraction |l_x|/lx of them)
    x1 = np.column_stack([z["x_m"], z["y_m"]])[z["pairs"][:, 0]]     # body 1's centre
    x2 = x1 + z["branch1_m"] - z["branch2_m"]                        # body 2's image beside it
    f1, f2 = z["force1_N"], z["force2_N"]

    def cut_mean(axis, length, width):
        a, b = x1[:, axis], x2[:, axis]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        f_low = np.where((a <= b)[:, None], f1, f2)                   # on the body below the cut
        each = []
        for c in (np.arange(400) + 0.37) * length / 400:
            crosses = np.floor((lo - c) / length) != np.floor((hi - c) / length)
            each.append(-f_low[crosses, axis].sum() / (width * t))
        return float(np.mean(each)), np.asarray(each)

    sxx_cut, each_x = cut_mean(0, lx, ly)
    syy_cut, each_y = cut_mean(1, ly, lx)
    assert sxx_cut == pytest.approx(lw[0, 0], rel=0.01)
    assert syy_cut == pytest.approx(lw[1, 1], rel=0.01)
    # (a single cut differs from it by some 10-30 % here: tiny at 2/s is far from
    # equilibrium, I ~ 1e-2; only the mean over cuts is an identity)


@needs_yade
def test_same_command_again_does_nothing(tiny_run):
    p, out = tiny_run
    assert p.returncode == 0, p.stderr[-3000:]
    before = (out / "summary.json").read_text()
    q = run(["--sigma3", "100", "--preset", "tiny", "--seed", "1", "--out", str(out)])
    assert q.returncode == 0 and "nothing to do" in q.stdout, q.stdout[-2000:] + q.stderr[-2000:]
    assert (out / "summary.json").read_text() == before
    r = run(["--sigma3", "200", "--preset", "tiny", "--seed", "1", "--out", str(out)])
    assert r.returncode == 2 and "sigma3_kPa" in r.stderr, r.stderr


@needs_yade
@pytest.mark.parametrize("args, word", [
    (["--sigma3", "0"], "--sigma3"),
    (["--sigma3", "abc"], "--sigma3"),
    (["--sigma3", "100", "--seed", "x"], "--seed"),
    (["--sigma3", "100", "--preset", "nope"], "--preset"),
    (["--sigma3", "100", "--preset", "tiny", "--discs", "20"], "--discs"),
    (["--sigma3", "100", "--preset", "tiny", "--set", "nokey=1"], "nokey"),
])
def test_bad_input_is_one_line_and_exit_2(args, word, tmp_path):
    """Under YADE for the last (unknown key), under Debian's Python for the rest: the script
    reads its command line the same way under both, before YADE is imported."""
    p = run(args + ["--out", str(tmp_path / "x")], timeout=60,
            interpreter=None if word == "nokey" else sys.executable)
    assert p.returncode == 2, p.stdout[-1000:] + p.stderr[-1000:]
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("periodic.py: error:")]
    assert len(lines) == 1 and word in lines[0], p.stderr
