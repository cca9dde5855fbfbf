"""The wrapped soil's stress and the bag interfaces, measured in every record.

Pure parts (bagmodel.bag_stress, bagmodel.interfaces) against closed forms; the YADE parts
(bagmodel.yade_adapter.branch_force_sums, forces_between_bags) against independent sums
over the interactions, a box in equilibrium against its boundary tractions, and a
hand-built two-bag contact against its spring law.  Scenes run inside the pytest process
with the `tiny` preset (as tests/test_preparation.py does).
"""
import copy
import math

import numpy as np
import pytest

from bagmodel import interfaces
from bagmodel.bag_stress import (bag_axis_deg, eq9_comparison, eq9_decomposition, love_weber_stress,
                                 membrane_stress, on_bag_axes, polygon_area, state_of_bag,
                                 stress_from_branch_force_sum)
from bagmodel.geometry import rotation
from bagmodel.theory import wrapped_soil_stress


# ---------------------------------------------------------------- without YADE

@pytest.mark.parametrize("delta", [0.0, 15.0, 30.0, 45.0, -20.0, 89.0])
def test_the_long_axis_of_a_rotated_outline_is_its_inclination(delta):
    B, H, n = 0.4, 0.1, 200
    s = np.linspace(0, 2 * (B + H), n, endpoint=False)       # points along the rectangle's outline
    x = np.where(s < B, s, np.where(s < B + H, B, np.where(s < 2 * B + H, 2 * B + H - s, 0.0))) - B / 2
    y = np.where(s < B, 0.0, np.where(s < B + H, s - B, np.where(s < 2 * B + H, H, 2 * (B + H) - s))) - H / 2
    xy = np.column_stack([x, y]) @ rotation(delta).T + (0.3, -0.1)
    assert bag_axis_deg(xy) == pytest.approx(delta, abs=1e-9)


def test_stress_from_a_branch_force_sum_is_love_weber():
    rng = np.random.default_rng(3)
    b, f = rng.normal(size=(40, 2)) * 1e-3, rng.normal(size=(40, 2)) * 10.0
    m = np.einsum("ni,nj->ij", b, f)
    sxx, syy, sxy = stress_from_branch_force_sum(m, 0.02, 0.5)
    np.testing.assert_allclose([[sxx, sxy], [sxy, syy]], love_weber_stress(b, f, 0.02, 0.5), rtol=1e-12)


def test_eq9_comparison_is_zero_on_the_theory_and_sees_a_turned_tensor():
    T, B, H, s1, s3, axis = 5000.0, 0.4, 0.1, 300e3, 100e3, 30.0
    pred = wrapped_soil_stress(s1, s3, axis, T, B, H)
    c = eq9_comparison(pred, s1, s3, axis, T, B, H)
    assert c["relative_residual"] == pytest.approx(0.0, abs=1e-14)
    assert c["principal_angle_deg"] == pytest.approx(0.0, abs=1e-9)
    # the same tensor turned by 10 degrees: the principal directions differ by 10 degrees
    S = np.array([[pred[0], pred[2]], [pred[2], pred[1]]])
    R = rotation(10.0)
    St = R @ S @ R.T
    c = eq9_comparison((St[0, 0], St[1, 1], St[0, 1]), s1, s3, axis, T, B, H)
    assert c["principal_angle_deg"] == pytest.approx(10.0, abs=1e-9)
    assert c["relative_residual"] > 0.01
    s1s, s3s, ang, phi = state_of_bag(*pred)
    assert math.sin(math.radians(phi)) == pytest.approx((s1s - s3s) / (s1s + s3s), rel=1e-12)


def _outline(corners, per_side):
    """Points along a closed polygon through ``corners``, ``per_side`` links a side."""
    pts = []
    for a, b in zip(corners, corners[1:] + corners[:1]):
        a, b = np.asarray(a, float), np.asarray(b, float)
        pts += [a + (b - a) * i / per_side for i in range(per_side)]
    return np.array(pts)


@pytest.mark.parametrize("axis", [0.0, 30.0, -45.0])
def test_membrane_stress_of_a_rectangle_is_eq7(axis):
    """A B × H ring under uniform tension T gives diag(2T/H, 2T/B) on its own axes (Eq. 7),
    whatever its inclination and however finely its outline is divided."""
    B, H, T = 0.4, 0.1, 7000.0
    R = rotation(axis)
    for per_side in (1, 7):
        xy = _outline([(-B / 2, -H / 2), (B / 2, -H / 2), (B / 2, H / 2), (-B / 2, H / 2)], per_side) @ R.T
        s = membrane_stress(xy, np.full(len(xy), T), polygon_area(xy))
        xi, eta, xe = on_bag_axes(s[0, 0], s[1, 1], s[0, 1], axis)
        assert xi == pytest.approx(2 * T / H, rel=1e-12)
        assert eta == pytest.approx(2 * T / B, rel=1e-12)
        assert xe == pytest.approx(0.0, abs=1e-9 * T / H)


def test_membrane_stress_of_a_sheared_bag_has_a_bag_axis_shear():
    """A B × H bag sheared into a parallelogram (short sides tilted by γ), tension T: its long
    sides give 2T/H along ξ as before; each short side, of length H/cos γ along (sin γ, cos γ),
    adds T (H/cos γ) t ⊗ t / (B H): σ_ξη = 2T sin γ / B, σ_ηη = 2T cos γ / B,
    σ_ξξ = 2T/H + 2T sin² γ / (B cos γ)."""
    B, H, T, g = 0.4, 0.1, 5000.0, math.radians(20.0)
    sh = H * math.tan(g)
    xy = _outline([(0, 0), (B, 0), (B + sh, H), (sh, H)], 5)
    s = membrane_stress(xy, np.full(len(xy), T), polygon_area(xy))
    assert s[0, 1] == pytest.approx(2 * T * math.sin(g) / B, rel=1e-12)
    assert s[1, 1] == pytest.approx(2 * T * math.cos(g) / B, rel=1e-12)
    assert s[0, 0] == pytest.approx(2 * T / H + 2 * T * math.sin(g) ** 2 / (B * math.cos(g)), rel=1e-12)


def test_on_bag_axes_is_the_tensor_rotation():
    S = np.array([[120.0, -35.0], [-35.0, 260.0]])
    for a in (0.0, 28.0, 90.0, -61.0):
        R = rotation(a)                    # columns: the bag's ξ and η in (x, y)
        ref = R.T @ S @ R
        np.testing.assert_allclose(on_bag_axes(S[0, 0], S[1, 1], S[0, 1], a),
                                   (ref[0, 0], ref[1, 1], ref[0, 1]), rtol=1e-13, atol=1e-12)
    assert on_bag_axes(S[0, 0], S[1, 1], S[0, 1], 90.0)[:2] == pytest.approx((260.0, 120.0))


def test_eq9_decomposition_adds_up_and_names_its_parts():
    T, B, H, s1, s3, axis = 6000.0, 0.4, 0.1, 320e3, 100e3, 28.0
    eq9 = wrapped_soil_stress(s1, s3, axis, T, B, H)
    eq7 = tuple(e - a for e, a in zip(eq9, (s3, s1, 0.0)))
    zero = (0.0, 0.0, 0.0)
    # a bag loaded as the specimen, with the rectangle's membrane, is Eq. (9)
    d = eq9_decomposition(eq9, (s3, s1, 0.0), eq7, zero, s1, s3, axis, T, B, H)
    for k in ("residual", "load", "fabric", "ring", "closure"):
        assert d[k + "_relative"] == pytest.approx(0.0, abs=1e-14)
    assert d["shear_given"] == pytest.approx(1.0) and d["shear_soil"] == pytest.approx(1.0)
    # a bag given half the specimen's bag-axis shear: the residual is all "load", on ξη
    xi, eta, xe = on_bag_axes(s3, s1, 0.0, axis)
    R = rotation(axis)
    half = R @ np.array([[xi, xe / 2], [xe / 2, eta]]) @ R.T
    ext = (half[0, 0], half[1, 1], half[0, 1])
    soil = tuple(x + m for x, m in zip(ext, eq7))
    d = eq9_decomposition(soil, ext, eq7, zero, s1, s3, axis, T, B, H)
    assert d["shear_given"] == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_allclose(d["residual_axes"], (0.0, 0.0, -xe / 2), atol=1e-6)
    assert d["residual_relative"] == pytest.approx(d["load_relative"], rel=1e-12)
    assert d["closure_relative"] == pytest.approx(0.0, abs=1e-14)
    # any four tensors: residual = load + fabric − ring − closure, component by component
    rng = np.random.default_rng(3)
    parts = [tuple(rng.normal(2e5, 5e4, 3)) for _ in range(4)]
    d = eq9_decomposition(*parts, s1, s3, axis, T, B, H)
    np.testing.assert_allclose(np.array(d["residual_axes"]),
                               np.array(d["load_axes"]) + np.array(d["fabric_axes"])
                               - np.array(d["ring_axes"]) - np.array(d["closure_axes"]), rtol=1e-12)


def test_interface_resolution_and_slip():
    # a force along the normal of a plane at 30 degrees is all normal; along its tangent all shear
    t, n = interfaces.frame(30.0)
    assert interfaces.resolve(5.0 * n, 30.0, thickness=0.5) == pytest.approx((10.0, 0.0), abs=1e-12)
    assert interfaces.resolve(-3.0 * t, 30.0) == pytest.approx((0.0, -3.0), abs=1e-12)
    # the upper bag moved 2 mm along the plane and 1 mm across it, the lower 0.5 mm along it
    s = interfaces.slip((0, 0) + 0.0005 * t, (0, 0.1) + 0.002 * t + 0.001 * n, (0, 0), (0, 0.1), 30.0)
    assert s == pytest.approx(0.0015, rel=1e-12)
    assert interfaces.mean_axis_deg(89.0, -89.0) == pytest.approx(90.0, abs=1e-9)
    assert interfaces.mean_axis_deg(10.0, 20.0) == pytest.approx(15.0, abs=1e-12)


def test_a_line_between_the_walls_of_a_box():
    """Through the centre: the width along x, the height along y, the diagonal of a square at
    45°; parallel to the diagonal at distance d: √2 a − 2d; outside the box: 0."""
    assert interfaces.line_length_in_box((0.0, 0.0), 0.0, 0.6, 0.5) == pytest.approx(0.6, rel=1e-12)
    assert interfaces.line_length_in_box((0.0, 0.0), 90.0, 0.6, 0.5) == pytest.approx(0.5, rel=1e-12)
    assert interfaces.line_length_in_box((0.0, 0.0), 45.0, 0.5, 0.5) == pytest.approx(0.5 * math.sqrt(2), rel=1e-12)
    d = 0.05
    p = (-d * math.sin(math.radians(45.0)), d * math.cos(math.radians(45.0)))
    assert interfaces.line_length_in_box(p, 45.0, 0.5, 0.5) == pytest.approx(0.5 * math.sqrt(2) - 2 * d, rel=1e-12)
    assert interfaces.line_length_in_box((0.0, 0.4), 0.0, 0.6, 0.5) == 0.0


def test_the_persistence_of_a_column_s_bed_joints():
    """A column's joints lie halfway between its bags, ±pitch/2 about its centre along the short
    axis, and each is flat over B − 2r.  At δ = 0° a joint's plane spans the box's width, so
    k = (B − 2r)/W for both joints; at 45° in a square box of side a, k = (B − 2r)/(√2 a −
    2·pitch/2); a box narrower than the flat gives 1."""
    from bagmodel.geometry import stack_centres
    pitch = 0.1014
    for delta in (0.0, 45.0):
        pts = interfaces.course_joint_points(stack_centres(3, pitch) @ rotation(delta).T, 1)
        n = interfaces.frame(delta)[1]
        assert [tuple(p) for p in pts] == [pytest.approx(tuple(s * pitch / 2 * n), abs=1e-15) for s in (-1, 1)]
    assert interfaces.course_joint_points(stack_centres(1, pitch), 1) == []
    flat = interfaces.course_flat_overlap([0.0], [0.0], 0.4, 0.01)
    assert flat == pytest.approx(0.38, rel=1e-12)
    pts = interfaces.course_joint_points(stack_centres(3, pitch), 1)
    assert interfaces.bed_joint_persistence(0.0, 0.46, 0.35, [flat] * 2, pts) == pytest.approx([0.38 / 0.46] * 2, rel=1e-12)
    k45 = 0.38 / (0.53 * math.sqrt(2) - pitch)
    pts = interfaces.course_joint_points(stack_centres(3, pitch) @ rotation(45.0).T, 1)
    assert interfaces.bed_joint_persistence(45.0, 0.53, 0.53, [flat] * 2, pts) == pytest.approx([k45] * 2, rel=1e-12)
    assert interfaces.bed_joint_persistence(0.0, 0.30, 0.35, [flat] * 2, pts) == [1.0, 1.0]     # wall to wall


def test_a_running_bond_bed_joint_is_flat_where_the_courses_flat_sides_overlap():
    """Two courses of two bags, B/2 staggered at pitch p along the course: their flat sides
    (u ± (B/2 − r)) overlap over 2·2 − 1 = 3 stretches of B − 2r − p/2 each, the head joints
    and their corners between.  A course laid on itself is flat over its union; courses that
    miss each other have none; overlapping flats of one course count once."""
    B, r, p = 0.4, 0.01, 0.4 + 1.05 * 0.00135
    lower, upper = [-0.75 * p, 0.25 * p], [-0.25 * p, 0.75 * p]
    assert interfaces.course_flat_overlap(lower, upper, B, r) == pytest.approx(3 * (B - 2 * r - p / 2), rel=1e-12)
    assert interfaces.course_flat_overlap(upper, lower, B, r) == pytest.approx(3 * (B - 2 * r - p / 2), rel=1e-12)
    assert interfaces.course_flat_overlap(lower, lower, B, r) == pytest.approx(2 * (B - 2 * r), rel=1e-12)
    assert interfaces.course_flat_overlap([0.0], [1.0], B, r) == 0.0
    assert interfaces.course_flat_overlap([0.0, 0.1], [0.0], B, r) == pytest.approx(B - 2 * r, rel=1e-12)
    assert interfaces.course_flat_overlap([0.0, 0.1], [0.05], B, r) == pytest.approx(B - 2 * r, rel=1e-12)


def test_the_box_s_own_deformation_is_no_slip():
    """Two bag centres carried by the box's homogeneous deformation F = diag(fx, fy) move
    apart along the joint by exactly box_slip (1e-12), so the slip beyond the box is 0; a
    rigid slip u of one bag along the joint on top of it is found as u."""
    from bagmodel.series import shear_strains
    w0, h0, fx, fy = 0.53, 0.51, 1.06, 0.9
    eps1, eps_v = shear_strains(fx * w0, fy * h0, w0, h0)
    for delta in (0.0, 30.0, 45.0):
        t, n = interfaces.frame(delta)
        a0 = np.array([0.03, -0.04])
        for d0 in (0.1014 * n, np.array([0.2007, 0.1014]) @ rotation(delta).T):
            b0 = a0 + d0
            a, b = a0 * (fx, fy), b0 * (fx, fy)
            raw = interfaces.slip(a, b, a0, b0, delta)
            assert interfaces.box_slip(d0, delta, eps1, eps_v) == pytest.approx(raw, abs=1e-12)
            assert interfaces.slip_beyond_box(raw, d0, delta, eps1, eps_v) == pytest.approx(0.0, abs=1e-12)
            moved = interfaces.slip(a, b + 0.004 * t, a0, b0, delta)
            assert interfaces.slip_beyond_box(moved, d0, delta, eps1, eps_v) == pytest.approx(0.004, abs=1e-12)


def test_joint_offsets_are_the_stack_s_centres_as_laid():
    from bagmodel.geometry import interface_pairs, stack_centres
    from types import SimpleNamespace
    pitch = 0.1 + 1.05 * 0.00135
    col = interfaces.joint_offsets(30.0, 3, 1, 0.4, 0.1, 0.00135)
    t, n = interfaces.frame(30.0)
    assert [p for _, p in col] == [(0, 1, "bed"), (1, 2, "bed")]
    for d0, _ in col:
        assert d0 == pytest.approx(tuple(pitch * n), abs=1e-12)
    g = SimpleNamespace(bag_width=0.4, bag_height=0.1, bag_particle_diameter=0.00135, stack_columns=2)
    rb = interfaces.joint_offsets(45.0, 6, 2, 0.4, 0.1, 0.00135)
    assert [p for _, p in rb] == interface_pairs(g, 6)
    c = stack_centres(6, pitch, 2, 0.4 + 1.05 * 0.00135) @ rotation(45.0).T
    for d0, (a, b, _) in rb:
        assert d0 == pytest.approx(tuple(c[b] - c[a]), abs=1e-12)


def test_centroid_offsets_replace_the_layout_with_the_bags_at_the_start_of_shear():
    laid = interfaces.joint_offsets(30.0, 3, 1, 0.4, 0.1, 0.00135)
    c = [[0.001, -0.1], [0.0, 0.002], [0.01, 0.105]]
    got = interfaces.centroid_offsets(c, laid)
    assert [p for _, p in got] == [p for _, p in laid]
    assert got[0][0] == pytest.approx((-0.001, 0.102), abs=1e-15)
    assert got[1][0] == pytest.approx((0.01, 0.103), abs=1e-15)
    assert interfaces.centroid_offsets(None, laid) is laid              # a run recorded before them
    assert interfaces.centroid_offsets(c[:2], laid) is laid             # fewer bags than the pairs name


def test_bed_joints_from_the_bags_centroids():
    """A joint's midpoint is halfway between its two courses' mean centres: bags pressed 10 %
    closer bring the joints in by 10 %, a stack shifted as a whole shifts them alike, and a
    running-bond wall's joints lie between its courses (its course shifts cancel in a mean)."""
    from bagmodel.geometry import stack_centres
    pitch = 0.1 + 1.05 * 0.00135
    for delta in (0.0, 30.0, 45.0):
        c = stack_centres(3, pitch, 1, 0.0) @ rotation(delta).T
        pts = np.array(interfaces.course_joint_points(c, 1))
        assert pts == pytest.approx(0.5 * (c[:-1] + c[1:]), abs=1e-15)
        moved = np.array(interfaces.course_joint_points(0.9 * c + [0.01, -0.02], 1))
        assert moved == pytest.approx(0.9 * pts + [0.01, -0.02], abs=1e-15)
    rb = stack_centres(6, pitch, 2, 0.4 + 1.05 * 0.00135)
    assert np.array(interfaces.course_joint_points(rb, 2)) == pytest.approx(np.array([[0.0, -pitch / 2], [0.0, pitch / 2]]), abs=1e-15)


# ---------------------------------------------------------------- YADE scenes

ya = pytest.importorskip(
    "bagmodel.yade_adapter",
    reason="YADE cannot be imported (needs the Debian yade package and /usr/bin/python3)")

from bagmodel.parameters import load_preset  # noqa: E402
from yade_scripts.scene import BiaxialTest  # noqa: E402

TINY = load_preset("tiny", overrides={"consolidation_max_steps": 1500, "growth_steps": 900})


def sheared_scene(delta=30.0, steps=2000):
    t = BiaxialTest(TINY, delta, 100, n_bags=3, seed=1, log=lambda m: None)
    t.build()
    t.grow()
    t.consolidate()
    t.stiffen()
    t.start_shear()
    t.run(steps, "shear")
    return t


def python_branch_force_sum(ids):
    """Σ branch ⊗ force over the bodies ``ids`` and their contacts, summed in Python."""
    from yade import O
    ids = set(int(i) for i in ids)
    m = np.zeros((2, 2))
    for it in O.interactions:
        if not it.isReal or (it.id1 not in ids and it.id2 not in ids):
            continue
        F = it.phys.normalForce + it.phys.shearForce          # on id2; id1 gets −F
        cp = it.geom.contactPoint
        for b, sign in ((it.id1, -1.0), (it.id2, 1.0)):
            if b in ids:
                x = O.bodies[b].state.pos
                m += np.outer((cp[0] - x[0], cp[1] - x[1]), (sign * F[0], sign * F[1]))
    return m


@pytest.fixture(scope="module")
def saved_scene(tmp_path_factory):
    """One sheared three-bag scene, built once and saved (other tests replace the YADE scene)."""
    t = sheared_scene()
    path = str(tmp_path_factory.mktemp("scene") / "sheared.yade.gz")
    ya.save_scene(path)
    return t, path, copy.deepcopy(t.checkpoint_state())


@pytest.fixture()
def scene(saved_scene):
    """The saved sheared scene, loaded afresh for each test."""
    t, path, state = saved_scene
    ya.load_scene(path)
    t.restore_state(copy.deepcopy(state))
    return t


def test_yade_branch_force_sums_equal_a_sum_over_the_interactions(scene):
    sums = ya.branch_force_sums(scene.state.bag_disc_ids)
    for k, ids in enumerate(scene.state.bag_disc_ids):
        ref = python_branch_force_sum(ids)
        assert np.abs(ref).max() > 0
        np.testing.assert_allclose(sums[k][:2, :2].T, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_forces_between_bags_equal_a_sum_over_the_interactions(scene):
    from yade import O
    st = scene.state
    owner = np.full(len(O.bodies), -1, int)
    particle = set()
    for k in range(3):
        owner[st.bag_particle_ids[k]] = k
        owner[st.bag_disc_ids[k]] = k
        particle |= set(st.bag_particle_ids[k])
    ref, ref_fab = np.zeros((2, 2)), np.zeros((2, 2))
    for it in O.interactions:
        if not it.isReal:
            continue
        o1, o2 = owner[it.id1], owner[it.id2]
        if o1 < 0 or o2 < 0 or abs(o1 - o2) != 1 or not (it.id1 in particle or it.id2 in particle):
            continue
        F = np.array(it.phys.normalForce + it.phys.shearForce)[:2]      # on id2
        on_upper = F if o2 > o1 else -F
        ref[min(o1, o2)] += on_upper
        if it.id1 in particle and it.id2 in particle:
            ref_fab[min(o1, o2)] += on_upper
    total, fabric = ya.forces_between_bags(owner, [i for ids in st.bag_particle_ids for i in ids], 3)
    assert np.abs(ref).max() > 0
    np.testing.assert_allclose(total, ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(fabric, ref_fab, rtol=1e-12, atol=1e-9)
    # compressed stack: every interface is in compression along its normal
    for j in range(2):
        a = interfaces.mean_axis_deg(bag_axis_deg(ya.positions_xy(st.bag_particle_ids[j])),
                                     bag_axis_deg(ya.positions_xy(st.bag_particle_ids[j + 1])))
        assert interfaces.resolve(total[j], a)[0] > 0


def boundary_traction_moment(walls):
    """Σ over every contact of a wall of x_c ⊗ f (N m, 2x2), f the force on the wall."""
    from yade import O
    wid = set(walls.values())
    m = np.zeros((2, 2))
    for it in O.interactions:
        if not it.isReal:
            continue
        F = np.array(it.phys.normalForce + it.phys.shearForce)[:2]      # on id2; id1 gets −F
        cp = np.array(it.geom.contactPoint)[:2]
        for b, sign in ((it.id1, -1.0), (it.id2, 1.0)):
            if b in wid:
                m += np.outer(cp, sign * F)
    return m


@pytest.mark.parametrize("wall_mu", [None, 0.0])
def test_a_box_in_equilibrium_has_the_love_weber_stress_of_its_boundary_tractions(wall_mu):
    """The unbagged box after consolidation to σ3 = 100 kPa: the Love–Weber stress of every
    disc over the box's area equals the mean boundary traction (1/A) Σ_walls x_c ⊗ f within
    0.5 % of σ3 (the rest is the discs' out-of-balance).  With smooth walls that is the side
    walls' σ3 itself; with Table 1's wall friction (μ = 0.29) the top and bottom walls' shear
    lowers the specimen's mean σ_xx below the side walls' σ3 (by 3.5 % here)."""
    from yade import O
    p = load_preset("tiny", overrides={} if wall_mu is None else {"contacts.particle_wall.mu": wall_mu})
    t = BiaxialTest(p, 0.0, 100, n_bags=0, seed=1, log=lambda m: None)
    t.build()
    t.grow()
    t.consolidate()
    w, h = t.box()
    th = p.geometry.thickness_m
    sxx, syy, sxy = stress_from_branch_force_sum(ya.branch_force_sums([t.state.disc_ids])[0], w * h, th)
    walls = t.state.walls
    bnd = boundary_traction_moment(walls) / (w * h * th)
    np.testing.assert_allclose([[sxx, sxy], [sxy, syy]], 0.5 * (bnd + bnd.T), atol=0.005 * 100e3)
    side = 0.5 * (abs(O.forces.f(walls["left"])[0]) + abs(O.forces.f(walls["right"])[0])) / (h * th)
    if wall_mu == 0.0:
        assert sxx == pytest.approx(side, rel=0.005)
    else:
        assert 0.90 < sxx / side < 0.995          # wall friction carries part of the lateral load


def test_two_bag_particles_and_a_disc_hand_built():
    """Bag 0: a bag particle A and a disc D it wraps; bag 1: a bag particle P.  P rests on A
    (vertical overlap) and D touches P at 45 degrees.  After one step at rest the force bag 0
    exerts on bag 1 is k_n × overlap along each line of centres, and only A–P is fabric."""
    from yade import O
    from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                              Ig2_Sphere_Sphere_ScGeom, Ip2_ViscElMat_ViscElMat_ViscElPhys,
                              Law2_ScGeom_ViscElPhys_Basic, NewtonIntegrator)
    O.reset()
    p = load_preset("tiny")
    mats = ya.make_materials(p, n_bags=2)
    th, rho = p.geometry.thickness_m, p.contacts.density_kg_per_m3
    r, d, ov = 0.001, 0.004, 1e-5
    A = ya.add_disc(0.0, 0.0, r, mats["bag0"], rho, th)
    P = ya.add_disc(0.0, 2 * r - ov, r, mats["bag1"], rho, th)
    u = np.array([1.0, -1.0]) / math.sqrt(2)              # from P towards D
    D = ya.add_disc(*(np.array([0.0, 2 * r - ov]) + (r + d - ov) * u), d, mats["particle"], rho, th)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                                 [Law2_ScGeom_ViscElPhys_Basic()]),
                 NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
    O.dt = 1e-12
    O.step()
    owner = np.array([0, 1, 0])
    total, fabric = ya.forces_between_bags(owner, [A, P], 2)
    kAP, kDP = O.interactions[A, P].phys.kn, O.interactions[D, P].phys.kn
    push_AP = kAP * ov * np.array([0.0, 1.0])             # A pushes P up
    push_DP = kDP * ov * (-u)                              # D pushes P away from itself
    np.testing.assert_allclose(fabric[0], push_AP, rtol=1e-6)
    np.testing.assert_allclose(total[0], push_AP + push_DP, rtol=1e-6)
    normal, shear = interfaces.resolve(total[0], 0.0, th)
    assert normal == pytest.approx((kAP + kDP / math.sqrt(2)) * ov / th, rel=1e-6)
    assert shear == pytest.approx(-kDP * ov / math.sqrt(2) / th, rel=1e-6)
    # the same contacts as a running bond's joint between bags that are not neighbours in
    # number: A and D in bag 2, P in bag 0, asked for pairs (0, 2) and one that is not there;
    # the force is the one bag 0 exerts on bag 2
    t2, f2 = ya.forces_between_bags(np.array([2, 0, 2]), [A, P], [(0, 2), (0, 1)])
    np.testing.assert_allclose(t2[0], -(push_AP + push_DP), rtol=1e-6)
    np.testing.assert_allclose(f2[0], -push_AP, rtol=1e-6)
    np.testing.assert_array_equal(t2[1], [0.0, 0.0])
    O.reset()


def test_recording_does_not_change_the_run(scene, tmp_path):
    """From one saved state: n steps, a record row of the wrapped soil and interfaces, n steps
    gives the positions, to the bit, of n + n steps without it."""
    from yade import O
    path = str(tmp_path / "s.yade.gz")
    ya.save_scene(path)
    state = scene.checkpoint_state()

    def branch(with_row):
        ya.load_scene(path)
        scene.restore_state(state)
        scene.run(100, "shear")
        if with_row:
            row = scene.wrapped_soil_row()
            assert len(row) == 3 * 4 + 2 * 4 and all(math.isfinite(v) for v in row.values())
        scene.run(100, "shear")
        return np.array([tuple(b.state.pos) + tuple(b.state.vel) for b in O.bodies])
    a, b = branch(True), branch(False)
    assert np.array_equal(a, b)


def test_a_bag_balances_its_boundary_its_fabric_and_its_soil(scene):
    """The identity under the Eq. (9) decomposition (bagmodel.bag_stress.eq9_decomposition):
    the whole bag's stress from its contacts with the outside, plus its links' membrane
    stress, minus its bag particles' own contact stress, is its soil's Love–Weber stress.
    The bag particles vibrate, so one step does not balance; averaged over 50 samples 10
    steps apart (as yade_scripts/bag_stress.py --live does per record) it closes within
    5 % of |σ_soil| for each of the three bags of the sheared δ = 30° scene (measured: at most
    3.7 %; the rest is the discs' and bag particles' inertia, `tiny` being far from
    quasi-static; a step-by-step sum does not close: 28 % for bag 1)."""
    from yade_scripts.bag_stress import decomposition_terms
    th = scene.p.geometry.thickness_m
    acc = [[np.zeros((2, 2)) for _ in range(4)] for _ in range(3)]
    for _ in range(50):
        scene.run(10, "shear")
        for k in range(3):
            for a, v in zip(acc[k], decomposition_terms(scene, k, th)):
                a += v / 50
    for k in range(3):
        soil, ext, ring, mem = acc[k]
        assert np.linalg.norm(mem) > 0.01 * np.linalg.norm(soil)       # the links do pull
        closure = ext + mem - ring - soil
        assert np.linalg.norm(closure) < 0.05 * np.linalg.norm(soil), (k, closure, soil)


def test_a_head_joint_has_its_normal_along_the_bags_long_axis():
    """Bags side by side (a head joint, bag b beyond bag a along the long axis at 30°): a force
    from a on b along the long axis is all normal; along the short axis all shear.  A bed
    joint of the same bags has them the other way round."""
    axis = 30.0
    xi = np.array([math.cos(math.radians(axis)), math.sin(math.radians(axis))])
    eta = np.array([-xi[1], xi[0]])
    head = interfaces.joint_axis_deg(axis, axis, "head")
    assert interfaces.resolve(1000 * xi, head) == pytest.approx((1000.0, 0.0), abs=1e-9)
    assert abs(interfaces.resolve(1000 * eta, head)[1]) == pytest.approx(1000.0)
    bed = interfaces.joint_axis_deg(axis, axis, "bed")
    assert interfaces.resolve(1000 * eta, bed) == pytest.approx((1000.0, 0.0), abs=1e-9)
    with pytest.raises(ValueError, match="joint='diagonal' is not accepted"):
        interfaces.joint_axis_deg(axis, axis, "diagonal")


@pytest.mark.parametrize("joints, rates, path", [
    (["bed", "bed"], [0.1, 0.2], "through_bags"),
    (["bed", "bed"], [0.1, 1.2], "bed_joints"),
    (["head", "bed", "head"], [0.9, 0.1, 0.2], "head_joints"),
    (["head", "bed", "bed"], [0.9, 1.1, 0.0], "stepped"),
    (["head", "bed"], [float("nan"), None], "through_bags"),
])
def test_the_failure_path_names_the_joints_that_slipped(joints, rates, path):
    assert interfaces.failure_path(joints, rates) == path


def test_a_running_bond_scene_records_every_joint():
    """Two columns of two bags (`tiny`, δ = 30°): the scene's bags stand where the layout puts
    them, its records have the 5 joints of bagmodel.geometry.interface_pairs (2 head, 3 bed),
    and a record row fills exactly those columns."""
    import dataclasses
    from bagmodel import series
    from bagmodel.geometry import interface_pairs, stack_outlines
    from yade import O
    p = dataclasses.replace(TINY, geometry=dataclasses.replace(TINY.geometry, stack_columns=2))
    t = BiaxialTest(p, 30.0, 100, n_bags=4, seed=1, log=lambda m: None)
    assert t.interface_pairs == interface_pairs(p.geometry, 4)
    assert [j for *_, j in t.interface_pairs] == ["head", "bed", "bed", "bed", "head"]
    t.build()
    t.run(200, "growth")
    assert list(t.state.records) == series.columns(4, 5)
    for ids, outline in zip(t.state.bag_particle_ids, stack_outlines(p.geometry, 4, 30.0)):
        xy = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in ids])
        assert np.abs(xy - outline).max() < 0.05 * p.geometry.bag_height_m
    row = t.wrapped_soil_row()
    assert sorted(k for k in row if k.startswith("interface_")) == sorted(
        c for j in range(5) for c in series.interface_columns(j))
