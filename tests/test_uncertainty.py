"""Tests of analysis.uncertainty (intervals over seeds), on analysis.coverage's synthetic studies.
kPa and degrees, as the modules."""

import math

import numpy as np
import pytest

from analysis import uncertainty as U
from analysis.coverage import synthetic_points
from analysis.mohr import fit_envelope

C_TRUE, PHI_TRUE = 80.0, 24.0


def kp_of(phi_deg):
    s = math.sin(math.radians(phi_deg))
    return (1 + s) / (1 - s)


def exact_points(n_seeds, c=C_TRUE, phi=PHI_TRUE, sigma3=(100.0, 200.0, 300.0)):
    kp = kp_of(phi)
    return [(k, s3, kp * s3 + 2 * c * math.sqrt(kp)) for k in range(n_seeds) for s3 in sigma3]


# ---------------------------------------------------------------- zero scatter

@pytest.mark.parametrize("phi", [PHI_TRUE, None])
@pytest.mark.parametrize("n_seeds", [3, 25])
def test_zero_scatter_collapses_onto_true_c(phi, n_seeds):
    pts = exact_points(n_seeds)
    r = U.c_interval(pts, phi_deg=phi, n_resamples=99, random_state=1)
    for key in ("c_ci95_kPa", "c_ci95_bootstrap_kPa", "c_ci95_t_kPa"):
        assert r[key] is not None, key
        assert r[key][0] == pytest.approx(C_TRUE, abs=1e-9), key
        assert r[key][1] == pytest.approx(C_TRUE, abs=1e-9), key
    assert r["c_kPa"] == pytest.approx(C_TRUE, abs=1e-9)
    b = U.seed_bootstrap_ci(pts, phi_deg=phi, n_resamples=99, random_state=2)
    assert b["c_ci95_kPa"] == pytest.approx([C_TRUE, C_TRUE], abs=1e-9)
    if phi is None:
        assert b["phi_ci95_deg"] == pytest.approx([PHI_TRUE, PHI_TRUE], abs=1e-9)
    else:
        assert b["phi_ci95_deg"] is None
    lam = U.lambda_ci([0.7] * n_seeds, n_resamples=99, random_state=3)
    assert lam["lambda_ci95"] == pytest.approx([0.7, 0.7], abs=1e-9)
    assert lam["lambda_ci95_bootstrap"] == pytest.approx([0.7, 0.7], abs=1e-9)


def test_zero_scatter_with_calibration_collapses():
    pts = exact_points(4)
    cal = exact_points(4, c=0.0)            # unbagged fill: c = 0, phi = 24
    r = U.c_interval(pts, calib_points=cal, n_resamples=99, random_state=4)
    assert r["c_ci95_t_kPa"] == pytest.approx([C_TRUE, C_TRUE], abs=1e-9)
    assert r["c_ci95_bootstrap_kPa"] == pytest.approx([C_TRUE, C_TRUE], abs=1e-9)
    assert r["phi_ci95_deg"] == pytest.approx([PHI_TRUE, PHI_TRUE], abs=1e-9)
    assert r["phi_source"] == "calibrated"


def test_calibration_phi_uncertainty_propagates_into_c():
    # bagged runs without scatter, calibration phi scattered per seed: c must inherit an interval
    pts = exact_points(8)
    cal = []
    for k, phi_k in enumerate([22.0, 23.0, 24.5, 25.0, 23.5, 24.0, 26.0, 22.5]):
        kp = kp_of(phi_k)
        cal += [(k, s3, kp * s3) for s3 in (100.0, 200.0, 300.0)]
    cal_only = U.seed_bootstrap_ci(pts, calib_points=cal, n_resamples=199, random_state=5)
    assert cal_only["calib_resampling"] == "paired"
    lo, hi = cal_only["c_ci95_kPa"]
    assert hi - lo > 1.0                                   # kPa: phi's scatter reached c
    plo, phi_hi = cal_only["phi_ci95_deg"]
    assert plo < cal_only["phi_deg"] < phi_hi
    fixed = U.seed_bootstrap_ci(pts, phi_deg=cal_only["phi_deg"], n_resamples=199, random_state=5)
    assert fixed["c_ci95_kPa"][1] - fixed["c_ci95_kPa"][0] < 1e-9
    # the per-seed t-interval sees it too (each seed at its own calibration phi)
    r = U.c_interval(pts, calib_points=cal, n_resamples=99, random_state=6)
    assert r["c_ci95_t_kPa"][1] - r["c_ci95_t_kPa"][0] > 1.0
    # unpaired calibration seeds are resampled independently
    cal_other = [("cal" + str(k), s3, s1) for k, s3, s1 in cal]
    ind = U.seed_bootstrap_ci(pts, calib_points=cal_other, n_resamples=99, random_state=7)
    assert ind["calib_resampling"] == "independent" and ind["c_ci95_kPa"][1] > ind["c_ci95_kPa"][0]
    with pytest.raises(ValueError, match="not both"):
        U.seed_bootstrap_ci(pts, phi_deg=24.0, calib_points=cal)


# ---------------------------------------------------------------- agreement with mohr.py

@pytest.mark.parametrize("phi", [None, 24.0, 30.0])
def test_pooled_fit_equals_mohr_fit(phi):
    pts = synthetic_points(5, np.random.default_rng(11))
    fit = fit_envelope([p[1] * 1e3 for p in pts], [p[2] * 1e3 for p in pts], phi_deg=phi)
    e = U.envelope_by_seed(pts, phi_deg=phi)
    assert e["c_kPa"] == pytest.approx(fit.c_Pa / 1e3, rel=1e-12)
    assert e["phi_deg"] == pytest.approx(fit.phi_deg, rel=1e-12)
    assert e["c_stderr_kPa"] == pytest.approx(fit.c_stderr_Pa / 1e3, rel=1e-12)
    assert e["phi_stderr_deg"] == pytest.approx(fit.phi_stderr_deg, rel=1e-12, abs=0.0)
    assert e["n_seeds"] == 5 and e["n_points"] == 15 and e["phi_fixed"] == (phi is not None)
    # per-seed estimates are mohr fits of each seed's own points
    for k, c_k in enumerate(e["per_seed_c_kPa"]):
        own = [p for p in pts if p[0] == k]
        f_k = fit_envelope([p[1] * 1e3 for p in own], [p[2] * 1e3 for p in own], phi_deg=phi)
        assert c_k == pytest.approx(f_k.c_Pa / 1e3, rel=1e-12)
        assert e["per_seed_phi_deg"][k] == pytest.approx(f_k.phi_deg, rel=1e-12)


# ---------------------------------------------------------------- coverage

def _coverage(n_seeds, phi, n_studies=200, rng_seed=20240611, n_resamples=99, key="c_ci95_kPa"):
    rng = np.random.default_rng(rng_seed)
    hit = 0
    for _ in range(n_studies):
        r = U.c_interval(synthetic_points(n_seeds, rng), phi_deg=phi,
                         n_resamples=n_resamples, random_state=rng)
        ci = r[key]
        hit += ci is not None and ci[0] <= C_TRUE <= ci[1]
    return hit / n_studies, r


@pytest.mark.parametrize("phi", [PHI_TRUE, None])
def test_c_interval_covers_at_nominal_rate_with_3_seeds(phi):
    cov, last = _coverage(3, phi)
    print(f"\nc_interval coverage, n_seeds=3, phi={phi}: {cov:.3f} ({last['c_ci95_method']})")
    assert last["c_ci95_method"] == "t"
    assert 0.92 <= cov <= 0.98


# The bootstrap's coverage at the threshold (30 seeds) is measured in the module docstring with
# 1999 resamples (~30 s for 200 studies); not affordable here.  With 199 resamples it measured
# 0.915 at 30 seeds (borderline), so no such test is made with a cheaper resample count.


def test_bootstrap_undercovers_with_3_seeds():
    # the documented failure the choice in c_interval rests on
    cov, _ = _coverage(3, PHI_TRUE, n_resamples=199, key="c_ci95_bootstrap_kPa")
    print(f"\nBCa bootstrap coverage, n_seeds=3, phi fixed: {cov:.3f}")
    assert cov < 0.85


# ---------------------------------------------------------------- t-interval, precision

def test_seed_t_ci_by_hand():
    r = U.seed_t_ci([70.0, 80.0, None, 90.0, float("nan")])
    # t_{0.975, 2} = 4.302653; s = 10; half width 4.302653 * 10 / sqrt(3) = 24.8414
    assert r["n"] == 3 and r["mean"] == pytest.approx(80.0) and r["sd"] == pytest.approx(10.0)
    assert r["half_width"] == pytest.approx(24.8414, abs=1e-4)
    assert r["ci95"] == pytest.approx([80 - 24.8414, 80 + 24.8414], abs=1e-4)


def test_lambda_ci_small_n_is_t():
    r = U.lambda_ci([0.6, 0.7, 0.8], n_resamples=99, random_state=0)
    assert r["method"] == "t" and r["n_seeds"] == 3
    assert r["lambda_ci95"] == pytest.approx([0.7 - 0.248414, 0.7 + 0.248414], abs=1e-6)
    assert r["lambda_ci95_bootstrap"] is not None


def test_seeds_for_precision_by_hand():
    # s = 10 kPa; t_{0.975,7} sqrt(8)^-1 * 10 = 2.364624/2.828427*10 = 8.360 > 8;
    #            t_{0.975,8} / 3 * 10 = 2.306004/3*10 = 7.687 <= 8  -> n = 9
    assert U.seeds_for_precision([70.0, 80.0, 90.0], 8.0) == 9
    # 90 %: t_{0.95,4}/sqrt(5)*10 = 2.131847/2.236068*10 = 9.534 <= 10; t_{0.95,3}/2*10 = 11.77 -> 5
    assert U.seeds_for_precision([70.0, 80.0, 90.0], 10.0, confidence=0.90) == 5
    # large n: close to (z s / target)^2 = (1.959964 * 10 / 1)^2 = 384.1 -> t makes it 387
    n = U.seeds_for_precision([70.0, 80.0, 90.0], 1.0)
    from scipy import stats
    assert stats.t.ppf(0.975, n - 1) * 10 / math.sqrt(n) <= 1.0
    assert stats.t.ppf(0.975, n - 2) * 10 / math.sqrt(n - 1) > 1.0
    assert 385 <= n <= 390
    assert U.seeds_for_precision([80.0, 80.0], 1.0) == 2
    assert U.seeds_for_precision([80.0], 1.0) is None
    assert U.seeds_for_precision([80.0, None], 1.0) is None
    with pytest.raises(ValueError, match=r"target_half_width_kPa=0\.0.*> 0"):
        U.seeds_for_precision([70.0, 80.0], 0.0)


# ---------------------------------------------------------------- degenerate and bad input

def test_one_seed_gives_none_intervals():
    pts = synthetic_points(1, np.random.default_rng(3))
    for phi in (None, 24.0):
        r = U.c_interval(pts, phi_deg=phi, n_resamples=99, random_state=0)
        assert r["c_ci95_kPa"] is None and r["c_ci95_method"] is None
        assert r["c_ci95_bootstrap_kPa"] is None and r["c_ci95_t_kPa"] is None
        assert r["n_seeds"] == 1 and r["c_kPa"] is None           # no bootstrap fit with 1 seed
        b = U.seed_bootstrap_ci(pts, phi_deg=phi)
        assert b["c_ci95_kPa"] is None and b["phi_ci95_deg"] is None and b["notes"]
        e = U.envelope_by_seed(pts, phi_deg=phi)
        assert e["c_kPa"] is not None and e["n_seeds"] == 1
    assert U.seed_t_ci([80.0])["ci95"] is None
    assert U.seed_t_ci([])["ci95"] is None and U.seed_t_ci([])["mean"] is None
    assert U.lambda_ci([0.7])["lambda_ci95"] is None


def test_seed_with_missing_sigma3_gives_none_intervals():
    pts = synthetic_points(2, np.random.default_rng(4))
    pts = [p for p in pts if not (p[0] == 1 and p[1] != 100.0)]   # seed 1 keeps only sigma3 = 100
    e = U.envelope_by_seed(pts)                                     # phi free needs 2 points a seed
    assert e["per_seed"][1]["n_points"] == 1 and e["per_seed"][1]["c_kPa"] is None
    assert e["per_seed_c_kPa"][0] is not None and e["c_kPa"] is not None
    r = U.c_interval(pts, n_resamples=99, random_state=0)
    assert r["c_ci95_t_kPa"] is None                                # one usable per-seed c
    assert r["c_ci95_bootstrap_kPa"] is None                        # resample {1, 1} unfittable
    assert r["c_ci95_kPa"] is None and r["c_ci95_method"] is None
    # a seed reduced to no points at all with phi fixed: still no traceback
    assert U.envelope_by_seed([(0, 100.0, 400.0)], phi_deg=24.0)["per_seed_c_kPa"][0] is not None
    assert U.envelope_by_seed([(0, 100.0, 400.0)])["c_kPa"] is None


@pytest.mark.parametrize("bad", [0.0, 1.0, 1.5, -0.1, 95, float("nan")])
def test_confidence_outside_range_raises(bad):
    pts = synthetic_points(3, np.random.default_rng(5))
    calls = [lambda: U.seed_bootstrap_ci(pts, confidence=bad),
             lambda: U.seed_t_ci([1.0, 2.0], confidence=bad),
             lambda: U.c_interval(pts, confidence=bad),
             lambda: U.lambda_ci([1.0, 2.0], confidence=bad),
             lambda: U.seeds_for_precision([1.0, 2.0], 1.0, confidence=bad)]
    for call in calls:
        with pytest.raises(ValueError) as exc:
            call()
        msg = str(exc.value)
        assert "confidence" in msg and repr(bad) in msg and "(0, 1)" in msg


def test_other_bad_input_raises():
    with pytest.raises(ValueError, match="phi_deg=95"):
        U.envelope_by_seed([(0, 100.0, 400.0)], phi_deg=95)
    with pytest.raises(ValueError, match=r"points\[0\]"):
        U.envelope_by_seed([(0, 100.0)])
    with pytest.raises(ValueError, match="n_resamples=0"):
        U.seed_bootstrap_ci(synthetic_points(3, np.random.default_rng(0)), n_resamples=0)
    with pytest.raises(ValueError, match="method='studentized'"):
        U.seed_bootstrap_ci(synthetic_points(3, np.random.default_rng(0)), method="studentized")



def test_pairing_uses_the_seeds_with_both_runs_and_keeps_seed_order():
    """Seed 3 lost its bagged runs at this δ: the other seeds keep their own calibration φ (the
    basis does not fall back to the pooled φ), and per-seed values follow the seed labels in
    seed order whatever the order of the points."""
    import math as _m
    kp = lambda phi: (1 + _m.sin(_m.radians(phi))) / (1 - _m.sin(_m.radians(phi)))
    phis = {1: 24.0, 2: 26.0, 3: 25.0}
    cal = [(k, s3, kp(phi) * s3) for k, phi in phis.items() for s3 in (100.0, 200.0, 300.0)]
    pts = [(k, s3, kp(phis[k]) * s3 + 2 * c * _m.sqrt(kp(phis[k])))
           for k, c in ((2, 70.0), (1, 90.0)) for s3 in (300.0, 100.0, 200.0)]
    out = U.c_interval(pts, calib_points=cal, random_state=1)
    assert out["seeds"] == [1, 2]
    assert out["per_seed_c_kPa"] == pytest.approx([90.0, 70.0], abs=1e-6)
    assert "own calibration phi" in out["per_seed_basis"] and "left out: 3" in out["per_seed_basis"]
    assert out["n_seeds"] == 2 and out["c_ci95_kPa"] is not None
