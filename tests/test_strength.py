"""The quasi-static failure point (bagmodel/strength.py) against constructed series."""
import json
import os

import numpy as np
import pytest

from bagmodel import strength as S
from bagmodel.records import write_csv


def smooth_curve(e):
    """A peaked stress-strain curve, kPa: 200 kPa at eps1 = 8 %."""
    return 200.0 - 2.0e4 * (e - 0.08) ** 2


def series(e, q, brk=None, **extra):
    d = dict(eps1=e, deviator_kPa=q, broken_links=np.zeros_like(e) if brk is None else brk)
    d.update(extra)
    return d


def test_running_mean_constant_linear_and_identity():
    e = np.linspace(0, 0.15, 301)
    np.testing.assert_allclose(S.running_mean(e, np.full_like(e, 7.0)), 7.0, rtol=0, atol=1e-12)
    lin = 3.0 + 50.0 * e
    inner = (e > 0.006) & (e < 0.144)          # whole window inside the series
    np.testing.assert_allclose(S.running_mean(e, lin)[inner], lin[inner], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(S.running_mean(e, lin, window=0), lin)


@pytest.mark.parametrize("eps, vals, window, needle", [
    ([0, 0.1, 0.05], [1, 2, 3], 0.01, "non-decreasing"),
    ([0, 0.1], [1, 2, 3], 0.01, "differ in length"),
    ([0, 0.1], [1, 2], -0.01, "window=-0.01 must be >= 0"),
])
def test_running_mean_bad_input(eps, vals, window, needle):
    with pytest.raises(ValueError, match=needle):
        S.running_mean(eps, vals, window)


def test_one_record_spike_does_not_set_the_strength():
    """A single dynamic spike of +60 kPa sets the raw peak; the smoothed strength stays within
    the window-mean bias of the curve's own peak (spike/records in window + curvature)."""
    e = np.arange(0, 0.15 + 1e-12, 0.001)
    q = smooth_curve(e)
    q[np.argmin(abs(e - 0.05))] += 60.0
    f = S.failure_state(series(e, q))
    assert f["strength_peak_raw_kPa"] == pytest.approx(q.max())
    assert f["eps1_at_raw_peak"] == pytest.approx(0.05)
    assert f["failure"] == "peak" and f["eps1_at_failure"] == pytest.approx(0.08, abs=0.002)
    # the window mean of the parabola at its vertex: 200 - 2e4 * w^2/12 (w = 1 %)
    assert f["strength_kPa"] == pytest.approx(200.0 - 2.0e4 * 0.01 ** 2 / 12, abs=0.05)


def test_strength_does_not_depend_on_the_record_spacing():
    """The same noisy curve (noise sd 10 kPa) recorded 4x more densely: the raw peak is an
    extreme of the noise (more than 1.5 sd above the curve), the smoothed strength stays
    within 3 % of the curve's 200 kPa at both spacings."""
    rng = np.random.default_rng(3)
    out = {}
    for de in (0.002, 0.0005):
        e = np.arange(0, 0.15 + 1e-12, de)
        q = smooth_curve(e) + rng.normal(0.0, 10.0, e.size)
        f = S.failure_state(series(e, q))
        out[de] = (f["strength_kPa"], f["strength_peak_raw_kPa"])
    (s_coarse, raw_coarse), (s_fine, raw_fine) = out[0.002], out[0.0005]
    assert abs(s_coarse - 200.0) / 200.0 < 0.03 and abs(s_fine - 200.0) / 200.0 < 0.03
    assert raw_fine - 200.0 > 15.0


def test_bag_break_and_state_at_failure():
    """Links break at 6 % and the deviator drops by 30 kPa, then falls: failure is the bag break
    (its one-sided pre-break window mean), and every quantity
    at failure is the window mean at the same record."""
    e = np.arange(0, 0.15 + 1e-12, 0.001)
    q = np.where(e <= 0.06, 3000.0 * e, 150.0 - 1000.0 * (e - 0.06))
    brk = np.where(e > 0.06, 5.0, 0.0)
    T = 1.0e5 * e
    f = S.failure_state(series(e, q, brk, sigma3_kPa=np.full_like(e, 100.0), sigma1_kPa=q + 100.0,
                               T_mid_N_per_m=T, T_bag0_N_per_m=T, T_bag1_N_per_m=T, T_bag2_N_per_m=2 * T))
    assert f["failure"] == "bag_break"
    i = np.argmin(abs(e - f["eps1_at_failure"]))
    assert f["eps1_at_failure"] <= 0.06 + 1e-12
    assert f["strength_kPa"] == pytest.approx(3000.0 * (0.06 - 0.0025), abs=0.5)   # pre-break window

    assert f["sigma3_at_failure_kPa"] == pytest.approx(100.0)
    assert f["sigma1_at_failure_kPa"] == pytest.approx(f["strength_kPa"] + 100.0)
    pre = e <= 0.06 + 1e-12
    assert f["T_mid_at_failure_N_per_m"] == pytest.approx(S.running_mean(e[pre], T[pre])[i])
    assert f["T_bags_at_failure_N_per_m"][2] == pytest.approx(2 * f["T_bags_at_failure_N_per_m"][0])


def test_older_runs_are_read_with_the_same_definition(tmp_path):
    """analysis.load recomputes the failure point of a run recorded with the raw largest record."""
    from analysis.load import load_results
    folder = tmp_path / "d0_s100"
    folder.mkdir()
    e = np.arange(0, 0.15 + 1e-12, 0.001)
    q = smooth_curve(e)
    q[50] += 60.0
    cols = dict(eps1=e, deviator_kPa=q, broken_links=np.zeros_like(e), sigma1_kPa=q + 100,
                sigma3_kPa=np.full_like(e, 100.0), T_mid_N_per_m=np.full_like(e, 5000.0),
                inertial_number=1e-4 * (1 + e))
    write_csv(os.path.join(folder, "series.csv"), cols)
    old = dict(status="complete", delta_deg=0, sigma3_kPa=100, strength_kPa=float(q.max()),
               eps1_at_failure=0.05, failure="peak")
    (folder / "summary.json").write_text(json.dumps(old))
    rs = load_results(str(tmp_path), deltas="present", sigma3s=())
    c = rs.case(0, 100)
    assert c.ok and c.summary["strength_recomputed_from_series"] is True
    assert c.summary["strength_kPa"] == pytest.approx(S.failure_state(cols)["strength_kPa"])
    assert c.summary["strength_peak_raw_kPa"] == pytest.approx(q.max())
    assert c.summary["sigma1_at_failure_kPa"] == pytest.approx(c.summary["strength_kPa"] + 100.0)
    i = S.failure_state(cols)["failure_index"]
    assert c.summary["inertial_number"] == pytest.approx(1e-4 * (1 + e[i]))   # at the new failure record


def test_a_break_at_the_last_record_is_a_bag_break_not_an_unsmoothed_peak():
    """A link breaks at the last record, on a spike: the one-record post-break segment cannot
    set the strength; failure is the bag break at the pre-break running-mean peak."""
    e = np.arange(0, 0.15 + 1e-12, 0.0005)
    q = smooth_curve(e)
    q[-1] += 150.0
    brk = np.zeros_like(e)
    brk[-1] = 1
    f = S.failure_state(series(e, q, brk))
    assert f["failure"] == "bag_break"
    assert f["strength_kPa"] == pytest.approx(200.0 - 2.0e4 * 0.01 ** 2 / 12, abs=0.05)
    assert f["eps1_at_failure"] == pytest.approx(0.08, abs=0.001)
