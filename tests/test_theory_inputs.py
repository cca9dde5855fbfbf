"""The theory's inputs read from the runs (analysis.theory_inputs, analysis.calibration_phi)
on synthetic results whose wrapped soil is, by construction, the theory's.

A synthetic run at δ fails where Eq. (11) says, with its middle bag's soil stress exactly
Eq. (9) at the run's T and axis: so the analysis must find a zero Eq. (9) residual, the
wrapped soil mobilising exactly φ_s, and at δ = 0 (where Eq. 14 is exact) c_sim at φ_w
equal to Eq. (14) at the runs' T and φ_w.  No YADE.
"""
import json
import math
import os

import numpy as np
import pytest

from analysis import calibration_phi, load, run, theory_inputs
from bagmodel import series, theory
from bagmodel.records import write_csv, write_json

B, H, PHI_S, T_F = 0.4, 0.1, 20.0, 6000.0


def write_run(root, delta, sigma3_kPa, seed=1, phi_s=PHI_S, T=T_F, axis=None, slip_rate=0.0, box_width=None,
              eps_v_per_eps1=0.1, slip_with_box=False, centroids0=None, record_centroids=True,
              width_at_shear=None):
    """One synthetic three-bag run: the deviator rises to Eq. (11)'s failure at T and stays;
    each bag's soil is Eq. (9) at that moment's σ1, σ3, T and axis; interface slip grows at
    ``slip_rate`` m per metre of axial shortening.  ``centroids0``: the bags' centroids at the
    start of shear, from which the box carries them (else as laid), recorded in the summary
    unless ``record_centroids`` is False."""
    axis = delta if axis is None else axis
    name = f"d{delta:g}_s{sigma3_kPa:g}_seed{seed}"
    folder = os.path.join(root, name)
    os.makedirs(folder, exist_ok=True)
    n, eps_max, h0 = 61, 0.15, 0.35
    eps = np.linspace(0, eps_max, n)
    s3 = sigma3_kPa * 1e3
    s1f = theory.failure_sigma1(s3, delta, T, B, H, phi_s)
    ramp = np.minimum(eps / (0.6 * eps_max), 1.0)
    s1 = s3 + (s1f - s3) * ramp
    Ts = T * ramp
    cols = {c: np.zeros(n) for c in series.columns(3)}
    cols.update(step=np.arange(n) * 100, time_s=eps, eps1=eps, eps_v=eps_v_per_eps1 * eps, sigma1_kPa=s1 / 1e3,
                sigma3_kPa=np.full(n, sigma3_kPa), sigma3_left_kPa=np.full(n, sigma3_kPa),
                sigma3_right_kPa=np.full(n, sigma3_kPa), deviator_kPa=(s1 - s3) / 1e3, T_mid_N_per_m=Ts,
                unbalanced_force=np.full(n, 0.01), inertial_number=np.full(n, 1e-4))
    for k in range(3):
        cols[series.bag_tension_column(k)] = Ts
        xx, yy, xy = theory.wrapped_soil_stress(s1, np.full(n, s3), axis, Ts, B, H)
        for c, v in zip(series.bag_columns(k), (xx / 1e3, yy / 1e3, xy / 1e3, np.full(n, float(axis)))):
            cols[c] = v
    from bagmodel.interfaces import box_slip, centroid_offsets, joint_offsets
    for j, (d0, _) in enumerate(centroid_offsets(centroids0, joint_offsets(axis, 3, 1, B, H, 0.00135))):
        nm = series.interface_columns(j)
        cols[nm[0]] = np.full(n, 50.0)
        cols[nm[2]] = slip_rate * eps * h0 + (box_slip(d0, axis, eps, cols["eps_v"]) if slip_with_box else 0.0)
        cols[nm[3]] = np.full(n, 5.0)
    write_csv(os.path.join(folder, "series.csv"), cols)
    write_json(os.path.join(folder, "summary.json"), {
        "delta_deg": float(delta), "sigma3_kPa": float(sigma3_kPa), "preset": "synthetic", "n_bags": 3,
        "seed": seed, "status": "complete", "strength_kPa": (s1f - s3) / 1e3, "failure": "peak",
        "T_mid_at_failure_N_per_m": T, "sigma3_at_failure_kPa": sigma3_kPa, "specimen_height_at_shear_m": h0,
        "parameters": {"geometry": {"bag_width_m": B, "bag_height_m": H, "corner_radius_m": 0.01,
                                    "bag_particle_diameter_m": 0.00135}},
        **({"specimen_width_m": box_width, "specimen_height_m": h0} if box_width else {}),
        **({"specimen_width_at_shear_m": width_at_shear} if width_at_shear else {}),
        **({"bag_centroids_at_shear_m": centroids0} if centroids0 and record_centroids else {})})
    return folder


@pytest.fixture()
def synthetic(tmp_path):
    root = str(tmp_path / "synthetic")
    for seed in (1, 2):
        for s3 in (100, 200, 300):
            write_run(root, 0, s3, seed, T=T_F * (1 + 0.05 * (seed - 1)))
            write_run(root, 30, s3, seed, T=0.5 * T_F)
            write_run(root, 45, s3, seed, T=0.2 * T_F, slip_rate=1.2)
    return root


def test_the_wrapped_soil_of_the_theory_is_read_back_as_such(synthetic):
    rs = load.load_results(synthetic, deltas="present")
    ti = theory_inputs.by_delta(rs)
    for d in (0.0, 30.0, 45.0):
        x = ti[d]
        assert x["n_cases"] == 6
        assert x["phi_wrapped_deg"] == pytest.approx(PHI_S, abs=1e-6)       # Eq. (11) fails at φ_s exactly
        assert x["eq9_residual_max"] == pytest.approx(0.0, abs=1e-9)
        assert x["eq9_angle_max_deg"] == pytest.approx(0.0, abs=1e-6)
    # at δ = 0 Eq. (14) is exact: c_sim fitted at φ_w is Eq. (14) at (T, φ_w), per seed and pooled
    x = ti[0.0]
    assert x["ratio_sim_to_eq14"] == pytest.approx(1.0, abs=0.03)        # pooled T: the mean of the seeds'
    for seed, v in x["per_seed"].items():
        assert v["ratio"] == pytest.approx(1.0, rel=1e-6), seed
        assert v["cT_eq14_measured_phi_kPa"] == pytest.approx(
            theory.apparent_cohesion(0.0, v["T_N_per_m"], B, H, PHI_S) / 1e3, rel=1e-12)
    # the mechanisms: slipping interfaces at 45°, the wrapped soil elsewhere
    assert ti[45.0]["mechanisms"] == {"wrapped_soil": 0, "interface_slip": 6, "bag_break": 0}
    assert ti[30.0]["mechanisms"]["wrapped_soil"] == 6
    # the failure path of a column: along its bed joints where they slip, else through the bags
    assert ti[45.0]["failure_paths"] == {"through_bags": 0, "bed_joints": 6, "head_joints": 0, "stepped": 0}
    assert ti[0.0]["failure_paths"]["through_bags"] == 6
    assert ti[30.0]["interface_fabric_share_mean"] == pytest.approx(0.1)


def test_a_turned_bag_is_seen_against_its_own_axis(tmp_path):
    """A bag recorded at an axis 10° off its nominal δ: Eq. (9) at the recorded axis still fits
    (the analysis uses the measured axis, not the nominal δ)."""
    root = str(tmp_path / "r")
    for s3 in (100, 200, 300):
        write_run(root, 30, s3, axis=40.0)
    ti = theory_inputs.by_delta(load.load_results(root, deltas="present"))
    assert ti[30.0]["eq9_residual_max"] == pytest.approx(0.0, abs=1e-9)


def test_report_and_json_carry_the_measured_inputs(synthetic):
    from analysis import figures
    assert run.main([synthetic, "--deltas", "present", "--no-figures"]) == 0
    out = os.path.join(synthetic, "analysis")
    data = json.load(open(os.path.join(out, "envelopes.json")))
    e0 = data["deltas"]["0"]
    assert e0["phi_wrapped_deg"] == pytest.approx(PHI_S, abs=1e-6)
    assert e0["cT_eq14_measured_phi_kPa"] == pytest.approx(data["theory_inputs"]["0"]["cT_eq14_measured_phi_kPa"])
    cal = data["calibration"]
    assert cal["phi_used"] == "frictional_box" and cal["phi_deg_periodic"] is None and cal["phi_deg_smooth_box"] is None
    text = open(os.path.join(out, "report.md")).read()
    assert "## The theory's inputs, measured in the runs" in text and "| 45 | 6 |" in text
    path = figures.fig16_eq9_check(load.load_results(synthetic, deltas="present"), os.path.join(out, "fig16.png"))
    assert os.path.getsize(path) > 10_000


def test_phi_three_ways_reads_the_smooth_box_and_the_periodic_cell(tmp_path):
    """The smooth box's φ comes from <root>-smooth's calibration envelope, the periodic cell's
    from its runs' peak states; both are cohesionless fills here, so φ = asin((K−1)/(K+1))."""
    root, smooth = str(tmp_path / "fast"), str(tmp_path / "fast-smooth")
    os.makedirs(root)
    for phi, folder, kind in ((21.0, smooth, "calib"), (19.0, root, "periodic")):
        kp = theory.passive_coefficient(phi)
        for s3 in (100.0, 200.0, 300.0):
            name = f"{kind}_s{s3:g}_seed1"
            f = os.path.join(folder, name)
            os.makedirs(f)
            s = {"status": "complete", "sigma3_kPa": s3, "delta_deg": 0.0, "n_bags": 0, "seed": 1,
                 "preset": "synthetic", "strength_kPa": (kp - 1) * s3, "sigma3_at_failure_kPa": s3,
                 "sigma3_at_peak_kPa": s3, "sigma1_at_peak_kPa": kp * s3, "phi_critical_deg": phi - 2}
            write_json(os.path.join(f, "summary.json"), s)
            e = np.linspace(0, 0.15, 31)
            write_csv(os.path.join(f, "series.csv"), {
                "eps1": e, "sigma1_kPa": s3 + (kp - 1) * s3 * np.minimum(e / 0.09, 1), "sigma3_kPa": np.full(31, s3),
                "deviator_kPa": (kp - 1) * s3 * np.minimum(e / 0.09, 1), "T_mid_N_per_m": np.zeros(31),
                "broken_links": np.zeros(31)})
    p = calibration_phi.calibration_phis(root, 25.0)
    assert p["smooth_box"] == pytest.approx(21.0, abs=1e-6) and p["n_runs"]["smooth_box"] == 3
    assert p["periodic"] == pytest.approx(19.0, abs=1e-6) and p["periodic_critical"] == pytest.approx(17.0)
    assert p["frictional_box"] == 25.0 and p["phi_used"] == "frictional_box"


def test_the_closed_form_names_the_mechanism_at_the_runs_own_inputs(synthetic):
    """The synthetic runs fail at Eq. (11) with φ_s and slip at 45° (their interfaces move).
    With φ_i = 5° the slip closed form is below Eq. (11) at 45° (it names slip: right) and
    cannot act at 0° (δ ≤ φ_i: the wrapped soil, right); with φ_i = 40° slip needs
    σ1/σ3 = (1 + tan 40°)/(1 − tan 40°) = 11.4 at 45°, so it names the wrapped soil there
    (wrong: agreement 0).  Where it names slip, the measured σ1f is set over its σ1 (1e-9)."""
    rs = load.load_results(synthetic, deltas="present")
    low = theory_inputs.by_delta(rs, phi_i_deg=5.0)
    assert low[0.0]["mechanism_agreement"] == 1.0 and low[0.0]["mechanisms_predicted"]["interface_slip"] == 0
    assert low[45.0]["mechanism_agreement"] == 1.0 and low[45.0]["mechanisms_predicted"]["interface_slip"] == 6
    for case in rs.bagged(45.0):
        r = theory_inputs.case_inputs(case, B, H)
        x = theory_inputs.closed_form_mechanism(case, r, B, H, 5.0)
        s3 = case.sigma3_kPa * 1e3
        assert x["sigma1_slip_kPa"] == pytest.approx((s3 + theory.slip_deviator(s3, 45.0, 5.0)) / 1e3, rel=1e-12)
        assert x["sigma1_eq11_kPa"] == pytest.approx(x["sigma1_sim_kPa"], rel=1e-3)   # the run fails at Eq. (11)
    ratios = low[45.0]["sigma1_sim_over_slip_closed_form"]
    assert len(ratios) == 6 and all(r > 1.0 for r in ratios)
    high = theory_inputs.by_delta(rs, phi_i_deg=40.0)
    assert high[45.0]["mechanism_agreement"] == 0.0
    assert theory_inputs.by_delta(rs)[45.0]["mechanism_agreement"] is None      # no φ_i: not asked


def test_the_shortfall_decomposes_into_its_measured_factors(synthetic):
    """walls × wrapped layer × ratio(φ_w) is the ratio at the frictional φ (1e-12), each factor
    the ratio of two measured ratios; the tension uniformity is mean / largest link tension."""
    rs = load.load_results(synthetic, deltas="present")
    ti = theory_inputs.by_delta(rs, {"periodic": 17.0, "smooth_box": 21.0, "frictional_box": 26.0})
    x = ti[0.0]["decomposition"]
    assert x["walls"] * x["wrapped_layer"] * x["ratio_wrapped"] == pytest.approx(x["ratio_frictional"], rel=1e-12)
    cs, ce = ti[0.0]["c_sim_at_calibration_phi_kPa"], ti[0.0]["cT_eq14_at_calibration_phi_kPa"]
    assert x["walls"] == pytest.approx((cs["frictional_box"] / ce["frictional_box"]) / (cs["periodic"] / ce["periodic"]))
    assert x["ratio_wrapped"] == pytest.approx(ti[0.0]["ratio_sim_to_eq14"])
    assert theory_inputs.decomposition({})["walls"] is None             # no calibration φ: no factors


def test_eq9_on_the_bags_axes_is_one_where_the_soil_is_eq9(synthetic):
    """The synthetic runs' wrapped soil is Eq. (9) itself: every component on the bag's axes
    is 1 to round-off, and σ_ξη is not asked at δ = 0° (Eq. (9) has none there)."""
    ti = theory_inputs.by_delta(load.load_results(synthetic))
    assert math.isnan(ti[0.0]["eq9_on_bag_axes_median"][2])
    assert ti[0.0]["eq9_on_bag_axes_median"][:2] == pytest.approx([1.0, 1.0], rel=1e-9)
    assert ti[30.0]["eq9_on_bag_axes_median"] == pytest.approx([1.0, 1.0, 1.0], rel=1e-9)


def test_the_nonpersistent_plane_is_read_from_the_run_s_own_box(tmp_path):
    """At δ = 0° a joint's plane spans the box's width W, so k = (B − 2r)/W; at 45° the plane's
    φ is Jennings' combination at that k and the fill's φ (the frictional box's), and its slip
    strength is σ3 + slip_deviator(σ3, 45°, φ_eff).  Without the fill's φ, or without the
    box on record, the non-persistent plane is not asked."""
    root = str(tmp_path / "box")
    for d in (0, 45):
        for s3 in (100, 200, 300):
            write_run(root, d, s3, 1, T=0.2 * T_F, slip_rate=1.2 if d else 0.0, box_width=0.53)
    rs = load.load_results(root, deltas="present")
    c0 = rs.bagged(0.0)[0]
    assert theory_inputs.case_persistence(c0) == pytest.approx(0.38 / 0.53, rel=1e-12)
    c45 = rs.bagged(45.0)[0]
    k = theory_inputs.case_persistence(c45)
    assert 0.0 < k < 1.0
    r = theory_inputs.case_inputs(c45, B, H)
    x = theory_inputs.closed_form_mechanism(c45, r, B, H, 5.0, phi_fill_deg=24.0)
    phi_np = theory.nonpersistent_plane(5.0, 24.0, k)[1]
    assert x["persistence"] == k and x["phi_nonpersistent_deg"] == pytest.approx(phi_np, rel=1e-12)
    s3 = c45.sigma3_kPa * 1e3
    assert x["sigma1_slip_nonpersistent_kPa"] == pytest.approx((s3 + theory.slip_deviator(s3, 45.0, phi_np)) / 1e3,
                                                               rel=1e-12)
    assert x["sigma1_slip_nonpersistent_kPa"] > x["sigma1_slip_kPa"]
    by = theory_inputs.by_delta(rs, {"frictional_box": 24.0}, phi_i_deg=5.0)
    assert by[45.0]["persistence"] == pytest.approx(k, rel=1e-12)
    assert by[45.0]["mechanism_agreement_nonpersistent"] is not None
    assert len(by[45.0]["sigma1_sim_over_nonpersistent_slip"]) == 3
    assert by[0.0]["sigma1_sim_over_nonpersistent_slip"] == []          # δ ≤ φ_eff: it cannot slip
    assert theory_inputs.by_delta(rs, phi_i_deg=5.0)[45.0]["mechanism_agreement_nonpersistent"] is None
    write_run(str(tmp_path / "nobox"), 45, 100, 1)
    nobox = load.load_results(str(tmp_path / "nobox"), deltas="present").bagged(45.0)[0]
    assert theory_inputs.case_persistence(nobox) is None


def test_bags_that_move_with_the_box_do_not_slip(tmp_path):
    """A strongly dilating synthetic run at 45° (ε_v = −3 ε1) whose bags' centres move only as
    the box deforms: their raw relative motion along the joints is over the 0.5 per metre of
    shortening that counts as slip, but beyond the box's own deformation it is nil, so the run
    fails through its wrapped soil.  The same run with a real slip of 1.2 on top slips."""
    root = str(tmp_path / "box")
    for s3 in (100, 200, 300):
        write_run(root, 45, s3, 1, T=1200.0, eps_v_per_eps1=-3.0, slip_with_box=True)
        write_run(root, 45, s3, 2, T=1200.0, eps_v_per_eps1=-3.0, slip_with_box=True, slip_rate=1.2)
    rs = load.load_results(root, deltas="present")
    for case in rs.bagged(45.0):
        r = theory_inputs.case_inputs(case, B, H)
        raw = [x["slip_rate"] for x in r["interfaces"]]
        beyond = [x["slip_rate_beyond_box"] for x in r["interfaces"]]
        if case.seed == 1:
            assert all(v > 0.5 for v in raw) and all(v == pytest.approx(0.0, abs=1e-9) for v in beyond)
            assert r["mechanism"] == "wrapped_soil" and r["failure_path"] == "through_bags"
        else:
            assert all(v == pytest.approx(1.2, rel=1e-6) for v in beyond)
            assert r["mechanism"] == "interface_slip" and r["failure_path"] == "bed_joints"


def test_the_box_carries_the_bags_from_where_the_shear_starts(tmp_path):
    """Consolidation moves the bags off their layout: here the middle bag 20 mm along its long
    axis and the top bag 8 mm across.  Bags that then move only with the box do not slip beyond
    it when the summary records their centroids at the start of shear, and seem to when it does
    not (the layout's offsets are then wrong by those 20 and 8 mm).  The joints' persistence
    takes the box's width at the start of shear."""
    from bagmodel.interfaces import joint_offsets
    laid = joint_offsets(45.0, 3, 1, B, H, 0.00135)
    t, n = (np.array([math.cos(math.radians(45.0)), math.sin(math.radians(45.0))]),
            np.array([-math.sin(math.radians(45.0)), math.cos(math.radians(45.0))]))
    c = np.cumsum([[0.0, 0.0]] + [d0 for d0, _ in laid], axis=0)
    c[1] += 0.02 * t
    c[2] += 0.008 * n
    moved = [list(map(float, x)) for x in c]
    root = str(tmp_path / "moved")
    for s3 in (100, 200, 300):
        write_run(root, 45, s3, 1, T=1200.0, eps_v_per_eps1=-3.0, slip_with_box=True, centroids0=moved,
                  box_width=0.53, width_at_shear=0.50)
        write_run(root, 45, s3, 2, T=1200.0, eps_v_per_eps1=-3.0, slip_with_box=True, centroids0=moved,
                  record_centroids=False)
    rs = load.load_results(root, deltas="present")
    for case in rs.bagged(45.0):
        beyond = [x["slip_rate_beyond_box"] for x in theory_inputs.case_inputs(case, B, H)["interfaces"]]
        if case.seed == 1:
            assert all(v == pytest.approx(0.0, abs=1e-9) for v in beyond), beyond
        else:
            assert max(abs(v) for v in beyond) > 0.05, beyond
    write_run(str(tmp_path / "w"), 0, 100, 1, box_width=0.53, width_at_shear=0.50)
    c0 = load.load_results(str(tmp_path / "w"), deltas="present").bagged(0.0)[0]
    assert theory_inputs.case_persistence(c0) == pytest.approx(0.38 / 0.50, rel=1e-12)


class _Case:
    """A case as case_persistence reads it: its summary, δ and number of bags."""

    def __init__(self, summary, delta_deg, n_bags):
        self.summary, self.delta_deg, self._n = summary, delta_deg, n_bags

    def get(self, key, default=None):
        return self._n if key == "n_bags" else default


def test_a_running_bond_wall_s_bed_joints_end_at_its_head_joints():
    """A 2 × 3 running-bond wall: a bed joint's flat length is where the two courses' flat
    sides overlap, 3 (B − 2r − p/2) with p the bags' pitch along a course.  At δ = 0° its plane
    spans the box's width W, so k = 3 (B − 2r − p/2) / W, the column's k in the same box times
    3 (B − 2r − p/2)/(B − 2r).  At 30° in the wall's own fitted box the two joints' planes
    differ in length, and k is the larger flat / L, L found independently from the outlines
    as laid (the line midway between one course's upper and the next's lower bag particles).
    Centroids recorded at the start of shear as laid give the same k; shifted as a whole they
    leave it; pressed 10 % together about their mean they move the joints in and change k to
    what the same construction gives for them.  A stack of fewer than two courses, or one
    that does not fill its courses, gives None."""
    from types import SimpleNamespace
    from bagmodel.geometry import fitted_box, placed_centres, stack_outlines
    from bagmodel.interfaces import frame, line_length_in_box
    d, r = 0.00135, 0.01
    p = B + 1.05 * d
    flat = 3 * (B - 2 * r - p / 2)
    geom = {"bag_width_m": B, "bag_height_m": H, "corner_radius_m": r, "bag_particle_diameter_m": d,
            "stack_columns": 2, "bag_particles": 320}
    s = {"specimen_width_m": 1.0, "specimen_height_m": 0.36, "parameters": {"geometry": geom}}
    k0 = theory_inputs.case_persistence(_Case(s, 0.0, 6))
    assert k0 == pytest.approx(flat / 1.0, rel=1e-12)
    column = dict(s, parameters={"geometry": dict(geom, stack_columns=1)})
    assert k0 / theory_inputs.case_persistence(_Case(column, 0.0, 3)) == pytest.approx(flat / (B - 2 * r), rel=1e-12)

    g = SimpleNamespace(bag_width=B, bag_height=H, corner_radius=r, bag_particle_diameter=d, stack_columns=2,
                        bag_particles=320, wall_clearance=0.02)
    W, Hb = fitted_box(g, 30.0, 6)
    n = frame(30.0)[1]

    def k_from_outlines(shift_n):
        """flat / L of the weakest joint, the joints midway between courses' outlines (+ shifts)."""
        out = stack_outlines(g, 6, 30.0)
        ks = []
        for c, ds in zip(range(2), shift_n):
            below = max(float((o @ n).max()) for o in out[2 * c:2 * c + 2])
            above = min(float((o @ n).min()) for o in out[2 * c + 2:2 * c + 4])
            m = 0.5 * (below + above) + ds
            ks.append(flat / line_length_in_box(m * n, 30.0, W, Hb))
        return ks
    s30 = dict(s, specimen_width_m=W, specimen_height_m=Hb)
    ks = k_from_outlines([0.0, 0.0])
    assert abs(ks[0] - ks[1]) > 1e-3                                  # the two planes differ
    k30 = theory_inputs.case_persistence(_Case(s30, 30.0, 6))
    assert k30 == pytest.approx(max(ks), rel=1e-9)
    c = placed_centres(g, 6, 30.0)
    rec = lambda cc: _Case(dict(s30, bag_centroids_at_shear_m=cc.tolist()), 30.0, 6)
    assert theory_inputs.case_persistence(rec(c)) == pytest.approx(k30, rel=1e-12)
    assert theory_inputs.case_persistence(rec(c + [0.004, -0.003])) == pytest.approx(k30, rel=1e-12)
    mean = c.mean(axis=0)
    pressed = mean + 0.9 * (c - mean)
    # each joint's midpoint moves 10 % towards the centroids' mean, along n
    mids = [0.5 * (c[2 * j:2 * j + 2].mean(axis=0) + c[2 * j + 2:2 * j + 4].mean(axis=0)) for j in range(2)]
    shifts = [-0.1 * float((m - mean) @ n) for m in mids]
    k_pressed = theory_inputs.case_persistence(rec(pressed))
    assert k_pressed == pytest.approx(max(k_from_outlines(shifts)), rel=1e-9)
    assert abs(k_pressed - k30) > 1e-3
    assert theory_inputs.case_persistence(_Case(s, 0.0, 2)) is None
    assert theory_inputs.case_persistence(_Case(s, 0.0, 5)) is None
