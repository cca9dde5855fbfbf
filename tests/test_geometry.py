"""Tests of bagmodel.geometry: disc sizes, the bag outline and the specimen layout.

Independent references: scipy.integrate.quad for the size distribution, a dense
hand-built sampling of the rounded rectangle for the signed distance, the
shoelace formula for orientation and area, and direct pairwise distances for the
packing.  Tolerances are stated per assertion.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate

from bagmodel import geometry as G
from bagmodel.parameters import load_preset, preset_names

SMOKE = load_preset("smoke").geometry
GEOMS = {name: load_preset(name).geometry for name in preset_names()}
N_BAGS = 3


# ---------------------------------------------------------------- disc sizes

@pytest.mark.parametrize("d_min, d_max, e", [(0.004, 0.016, 3.2), (0.01, 0.04, 2.0), (1.0, 3.0, 0.5)])
def test_power_law_quantile_endpoints_monotonic_and_cdf(d_min, d_max, e):
    assert G.power_law_quantile(0.0, d_min, d_max, e) == pytest.approx(d_min, rel=1e-12)
    assert G.power_law_quantile(1.0, d_min, d_max, e) == pytest.approx(d_max, rel=1e-12)
    u = np.linspace(0, 1, 201)
    d = G.power_law_quantile(u, d_min, d_max, e)
    assert np.all(np.diff(d) > 0)
    # F(q(u)) = u with F from numerical integration of n(d) = d^-e
    norm = integrate.quad(lambda x: x ** -e, d_min, d_max)[0]
    for ui in (0.1, 0.37, 0.5, 0.9):
        di = G.power_law_quantile(ui, d_min, d_max, e)
        assert integrate.quad(lambda x: x ** -e, d_min, di)[0] / norm == pytest.approx(ui, abs=1e-9)


@pytest.mark.parametrize("n", [147, 409, 921])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_disc_diameters_bounds_and_total_area(n, seed):
    g = SMOKE
    d = G.disc_diameters(n, g.d_min, g.d_max, g.size_exponent, np.random.default_rng(seed))
    assert d.shape == (n,)
    assert d.min() >= g.d_min and d.max() <= g.d_max
    expected = n * G.expected_disc_area(g.d_min, g.d_max, g.size_exponent)
    assert np.sum(np.pi * d ** 2 / 4) == pytest.approx(expected, rel=0.01)   # stratified: 1 %


def test_disc_diameters_random_and_shuffled():
    g = SMOKE
    a = G.disc_diameters(200, g.d_min, g.d_max, g.size_exponent, np.random.default_rng(1))
    b = G.disc_diameters(200, g.d_min, g.d_max, g.size_exponent, np.random.default_rng(2))
    assert not np.allclose(a, b)
    assert not np.all(np.diff(a) > 0)          # not returned in sorted (quantile) order


@pytest.mark.parametrize("d_min, d_max, e", [(0.004, 0.016, 3.2), (0.004, 0.016, 3.0),
                                             (0.004, 0.016, 1.0), (0.01, 0.04, 2.5)])
def test_expected_disc_area_by_quadrature(d_min, d_max, e):
    # e = 3 and e = 1 hit the logarithmic special cases of the moments
    num = integrate.quad(lambda x: np.pi / 4 * x ** 2 * x ** -e, d_min, d_max, epsabs=0, epsrel=1e-12)[0]
    den = integrate.quad(lambda x: x ** -e, d_min, d_max, epsabs=0, epsrel=1e-12)[0]
    assert G.expected_disc_area(d_min, d_max, e) == pytest.approx(num / den, rel=1e-9)


# ---------------------------------------------------------------- rounded box

def test_rounded_box_sdf_known_points():
    a, b, rc = 2.0, 1.0, 0.5
    c = 1.0 / math.sqrt(2.0)
    pts_expect = [
        ((0.0, 0.0), -1.0),                      # centre: nearest edge is top/bottom
        ((0.0, 1.0), 0.0), ((2.0, 0.0), 0.0),    # on the straight edges
        ((0.0, 1.5), 0.5), ((3.0, 0.0), 1.0),    # outside the edges
        ((0.0, 0.5), -0.5), ((1.9, 0.0), -0.1),  # inside near edges
        ((2.0, 1.0), math.sqrt(0.5) - 0.5),      # sharp corner lies outside the rounded one
        ((1.5 + 0.5 * c, 0.5 + 0.5 * c), 0.0),   # on the corner arc
        ((2.5, 1.5), math.sqrt(2.0) - 0.5),      # outside, nearest the arc
        ((1.6, 0.6), math.hypot(0.1, 0.1) - 0.5),  # inside, in the corner region
        ((1.5, 1.0), 0.0),                       # tangent point of arc and edge
    ]
    pts = np.array([p for p, _ in pts_expect])
    exp = np.array([e for _, e in pts_expect])
    np.testing.assert_allclose(G.rounded_box_sdf(pts, a, b, rc), exp, atol=1e-14)
    # symmetric in both axes
    for sx, sy in ((-1, 1), (1, -1), (-1, -1)):
        np.testing.assert_allclose(G.rounded_box_sdf(pts * [sx, sy], a, b, rc), exp, atol=1e-14)
    # sharp rectangle: corner distance
    assert G.rounded_box_sdf(np.array([[3.0, 2.0]]), a, b, 0.0)[0] == pytest.approx(math.sqrt(2))


def _dense_rounded_rect(a, b, rc, n_per=4000):
    """Points on the rounded-rectangle outline, built by hand (edges + quarter circles)."""
    t = np.linspace(0, 1, n_per)
    parts = [np.column_stack([-(a - rc) + 2 * (a - rc) * t, np.full(n_per, sy * b)]) for sy in (-1, 1)]
    parts += [np.column_stack([np.full(n_per, sx * a), -(b - rc) + 2 * (b - rc) * t]) for sx in (-1, 1)]
    th = np.linspace(0, np.pi / 2, n_per)
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(np.column_stack([sx * (a - rc + rc * np.cos(th)), sy * (b - rc + rc * np.sin(th))]))
    return np.vstack(parts)


def test_rounded_box_sdf_against_brute_force():
    a, b, rc = 0.2, 0.05, 0.01
    rng = np.random.default_rng(0)
    pts = rng.uniform([-0.3, -0.12], [0.3, 0.12], (400, 2))
    dense = _dense_rounded_rect(a, b, rc)
    dist = np.min(np.hypot(pts[:, None, 0] - dense[None, :, 0], pts[:, None, 1] - dense[None, :, 1]), axis=1)
    # inside test by hand: in the cross of two rectangles or in one of the corner discs
    x, y = np.abs(pts[:, 0]), np.abs(pts[:, 1])
    inside = ((x <= a - rc) & (y <= b)) | ((x <= a) & (y <= b - rc)) | \
             (np.hypot(x - (a - rc), y - (b - rc)) <= rc)
    ref = np.where(inside, -dist, dist)
    # dense sampling spacing <= 0.4 m / 4000 = 1e-4 m -> distance error < 1e-5 m
    np.testing.assert_allclose(G.rounded_box_sdf(pts, a, b, rc), ref, atol=1e-5)


# ---------------------------------------------------------------- bag outline

def _perimeter(B, H, rc):
    return 2 * (B + H) - (8 - 2 * np.pi) * rc


@pytest.mark.parametrize("name", ["smoke", "paper"])
def test_bag_outline(name):
    g = GEOMS[name]
    B, H, rc, n = g.bag_width, g.bag_height, g.corner_radius, g.bag_particles
    pts, spacing = G.bag_outline(n, B, H, rc)
    assert pts.shape == (n, 2)
    assert spacing == pytest.approx(_perimeter(B, H, rc) / n, rel=1e-12)
    # all points on the outline
    assert np.abs(G.rounded_box_sdf(pts, B / 2, H / 2, rc)).max() < 1e-12
    # starts at the middle of the bottom edge
    np.testing.assert_allclose(pts[0], [0.0, -H / 2], atol=1e-15)
    # equal spacing by arc length: chords between 2 rc sin(s / 2rc) (both ends on one
    # arc) and s (straight); within 1 % when s is small against rc
    chord = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
    assert chord.max() <= spacing * (1 + 1e-12)
    assert chord.min() >= 2 * rc * np.sin(spacing / (2 * rc)) * (1 - 1e-12)
    if spacing < 0.3 * rc:
        assert chord.min() >= 0.99 * spacing
    # closed and counter-clockwise: polar angle strictly increasing, one full turn
    ang = np.unwrap(np.arctan2(pts[:, 1], pts[:, 0]))
    assert np.all(np.diff(ang) > 0)
    assert ang[-1] - ang[0] < 2 * np.pi < ang[-1] - ang[0] + 2 * np.diff(ang).max()
    # shoelace area positive and close to the enclosed area B H - (4 - pi) rc^2
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(B * H - (4 - np.pi) * rc ** 2, rel=1e-3)


def test_bag_outline_fine_chords_within_one_percent():
    pts, s = G.bag_outline(480, 0.4, 0.1, 0.01)          # paper: s = 2.05 mm, rc = 10 mm
    chord = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
    np.testing.assert_allclose(chord, s, rtol=0.01)


# ---------------------------------------------------------------- specimen

DELTAS = (0, 30, 45, 90)
_CACHE = {}


def specimen(delta, seed=1):
    key = (delta, seed)
    if key not in _CACHE:
        _CACHE[key] = G.build_specimen(SMOKE, N_BAGS, delta, seed)
    return _CACHE[key]


def bag_frame(points, bag, delta):
    t = math.radians(delta)
    ex, ey = np.array([math.cos(t), math.sin(t)]), np.array([-math.sin(t), math.cos(t)])
    rel = np.asarray(points) - bag.centre
    return np.column_stack([rel @ ex, rel @ ey])


def sdf(points, bag, delta):
    g = SMOKE
    return G.rounded_box_sdf(bag_frame(points, bag, delta), g.bag_width / 2, g.bag_height / 2,
                             g.corner_radius)


@pytest.mark.parametrize("delta", DELTAS)
def test_specimen_bags(delta):
    sp = specimen(delta)
    g = SMOKE
    rb = g.bag_particle_diameter / 2
    assert sp.bag_particle_radius == pytest.approx(rb)
    assert len(sp.bags) == N_BAGS
    for bag in sp.bags:
        assert bag.outline.shape == (g.bag_particles, 2)
        # outline is the bag's rounded rectangle rotated by delta about the bag centre
        assert np.abs(sdf(bag.outline, bag, delta)).max() < 1e-12
        # rest lengths are the initial neighbour distances (link i: i -> i+1)
        np.testing.assert_allclose(bag.link_rest_length,
                                   np.hypot(*(np.roll(bag.outline, -1, 0) - bag.outline).T), rtol=1e-14)
        # exactly discs_per_bag interior discs, sizes in range
        assert len(bag.discs) == len(bag.disc_radii) == g.discs_per_bag
        assert bag.disc_radii.min() >= g.d_min / 2 and bag.disc_radii.max() <= g.d_max / 2
        # every interior disc at its final radius clear of the bag particles
        assert np.all(sdf(bag.discs, bag, delta) <= -(bag.disc_radii + rb))
        # no disc can escape: gap between neighbouring bag particles < d_min
        assert bag.link_rest_length.max() - 2 * rb < g.d_min


@pytest.mark.parametrize("delta", DELTAS)
def test_specimen_long_axis_and_stack(delta):
    sp = specimen(delta)
    t = math.radians(delta)
    for bag in sp.bags:
        # long axis of each bag along (cos delta, sin delta): principal axis of the outline
        rel = bag.outline - bag.outline.mean(axis=0)
        w, v = np.linalg.eigh(rel.T @ rel)
        axis = v[:, np.argmax(w)]
        assert abs(abs(axis @ [math.cos(t), math.sin(t)]) - 1) < 1e-9
    # bag centres on one line through the specimen centre along the short axis
    cs = np.array([b.centre for b in sp.bags])
    np.testing.assert_allclose(cs.mean(axis=0), 0.0, atol=1e-12)
    short = np.array([-math.sin(t), math.cos(t)])
    steps = np.diff(cs, axis=0)
    np.testing.assert_allclose(np.abs(steps @ short), SMOKE.bag_height + 1.05 * SMOKE.bag_particle_diameter,
                               rtol=1e-12)
    # bag particles of neighbouring bags do not overlap
    for i in range(N_BAGS - 1):
        a, b = sp.bags[i].outline, sp.bags[i + 1].outline
        dmin = np.min(np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1]))
        assert dmin >= SMOKE.bag_particle_diameter


@pytest.mark.parametrize("delta", DELTAS)
def test_specimen_fill_and_no_overlap(delta):
    sp = specimen(delta)
    g = SMOKE
    rb = sp.bag_particle_radius
    W, H = sp.width, sp.height
    assert (W, H) == G.fitted_box(g, delta)
    r = sp.fill_radii
    assert len(sp.fill) == len(r) > 0
    # fill discs at final radius inside the walls ...
    assert np.all(np.abs(sp.fill[:, 0]) <= W / 2 - r) and np.all(np.abs(sp.fill[:, 1]) <= H / 2 - r)
    # ... and outside every bag, clear of its bag particles
    for bag in sp.bags:
        assert np.all(sdf(sp.fill, bag, delta) >= r + rb)
    # the fill reaches its target area fraction (within 5 % of it) where the gaps are
    # wide (30°, 45°); in the 2 cm gaps of the 0° and 90° boxes the smoke discs
    # (10-40 mm) cannot reach it and the fill is densified by growth and consolidation
    if delta in (30, 45):
        assert sp.area_fraction_fill == pytest.approx(g.fill_area_fraction, rel=0.05)
    else:
        assert 0.4 < sp.area_fraction_fill <= g.fill_area_fraction * 1.05
    # no two discs (bags and fill together) overlap at the placement radius
    xy = np.vstack([b.discs for b in sp.bags] + [sp.fill])
    rr = sp.growth_start * np.concatenate([b.disc_radii for b in sp.bags] + [r])
    assert sp.growth_start == g.growth_start
    dx = xy[:, None, 0] - xy[None, :, 0]
    dy = xy[:, None, 1] - xy[None, :, 1]
    gap = np.hypot(dx, dy) - (rr[:, None] + rr[None, :])
    np.fill_diagonal(gap, np.inf)
    assert gap.min() >= 0.0
    # bag particles inside the walls with the fitted clearance
    allbp = np.vstack([b.outline for b in sp.bags])
    assert np.all(np.abs(allbp[:, 0]) + rb + g.wall_clearance <= W / 2 + 1e-12)
    assert np.all(np.abs(allbp[:, 1]) + rb + g.wall_clearance <= H / 2 + 1e-12)


# ---------------------------------------------------------------- the fitted specimen (paper Fig. 7)

@pytest.mark.parametrize("name", ["smoke", "fast", "paper"])
@pytest.mark.parametrize("delta", [0, 30, 45, 90])
def test_fitted_box_clears_rotated_stack_by_the_clearance(name, delta):
    """Each wall stands exactly wall_clearance_m from the outermost bag-particle edge.

    Reference: the extreme bag particles of the rotated stack found by brute force
    over the outline points (1e-12 m)."""
    g = GEOMS[name]
    W, H = G.fitted_box(g, delta)
    sp = G.build_specimen(g, N_BAGS, delta, seed=1, with_fill=False)
    assert (sp.width, sp.height) == (W, H)
    pts = np.vstack([b.outline for b in sp.bags])
    rb = g.bag_particle_diameter / 2
    gaps = [W / 2 - (pts[:, 0].max() + rb), W / 2 + (pts[:, 0].min() - rb),
            H / 2 - (pts[:, 1].max() + rb), H / 2 + (pts[:, 1].min() - rb)]
    # symmetric stack: every wall's gap is the clearance (1e-12 m; the stack is centred)
    np.testing.assert_allclose(gaps, g.wall_clearance, atol=1e-12)


def test_fitted_box_hand_values():
    # delta = 0, paper geometry: width B + d_bp + 2 c = 0.4 + 0.0009 + 0.04;
    # height 3 H + 2 x 1.05 d_bp (pitch) + d_bp + 2 c = 0.3 + 0.00189 + 0.0009 + 0.04
    g = GEOMS["paper"]
    W, H = G.fitted_box(g, 0)
    assert W == pytest.approx(0.4409, abs=1e-9) and H == pytest.approx(0.34279, abs=1e-9)
    # delta = 90 swaps the axes; delta = 45 is square
    assert G.fitted_box(g, 90) == pytest.approx((H, W), abs=1e-9)
    W45, H45 = G.fitted_box(g, 45)
    assert W45 == pytest.approx(H45, rel=1e-12)


def test_bag_area_fraction_of_specimen():
    # delta = 0, fitted: 3 (B H - (4 - pi) rc^2) / (W H) with the box above
    g = GEOMS["paper"]
    sp = G.build_specimen(g, N_BAGS, 0, seed=1, with_fill=False)
    enclosed = 0.4 * 0.1 - (4 - math.pi) * 0.01 ** 2
    assert sp.bag_area_fraction_of_specimen == pytest.approx(3 * enclosed / (0.4409 * 0.34279), rel=1e-9)
    assert 0.78 < sp.bag_area_fraction_of_specimen < 0.80
    # the square box of the earlier design dilutes the bags to 37 %
    import dataclasses
    sq = G.build_specimen(dataclasses.replace(g, specimen="square"), N_BAGS, 0, seed=1, with_fill=False)
    assert (sq.width, sq.height) == (0.57, 0.57)
    assert sq.bag_area_fraction_of_specimen == pytest.approx(3 * enclosed / 0.57 ** 2, rel=1e-9)


def test_specimen_reproducible_by_seed():
    a, b, c = specimen(30, 1), G.build_specimen(SMOKE, N_BAGS, 30, 1), specimen(30, 2)
    for ba, bb in zip(a.bags, b.bags):
        assert np.array_equal(ba.discs, bb.discs) and np.array_equal(ba.disc_radii, bb.disc_radii)
        assert np.array_equal(ba.outline, bb.outline)
    assert np.array_equal(a.fill, b.fill) and np.array_equal(a.fill_radii, b.fill_radii)
    assert not np.array_equal(a.bags[0].discs, c.bags[0].discs)
    assert a.fill.shape != c.fill.shape or not np.array_equal(a.fill, c.fill)


def test_bags_fit_all_deltas_all_presets():
    for name, g in GEOMS.items():
        for delta in range(0, 91, 5):
            assert G.bags_fit(g, N_BAGS, delta), (name, delta)


def test_bags_fit_can_say_no():
    import dataclasses
    # 0.45 m square walls.  delta = 0: half extents 0.2 + rb + 0.02 = 0.221 (x) and
    # 0.1024 + 0.05 + rb + 0.02 = 0.174 (y) <= 0.225 -> fits.  delta = 45: x half extent
    # (0.2 + 0.1524) cos 45 + rb + 0.02 = 0.270 > 0.225 -> does not fit.
    small = dataclasses.replace(SMOKE, specimen_width_m=0.45, specimen_height_m=0.45)
    assert G.bags_fit(small, N_BAGS, 0)
    assert not G.bags_fit(small, N_BAGS, 45)
    narrow = dataclasses.replace(SMOKE, specimen_width_m=0.44)   # 0.22 < 0.221 at delta = 0
    assert not G.bags_fit(narrow, N_BAGS, 0)


# ---------------------------------------------------------------- running bond (a wall section)

def _running_bond(name, columns):
    return dataclasses.replace(GEOMS[name], stack_columns=columns)


@pytest.mark.parametrize("columns,bags", [(2, 6), (2, 4), (3, 6)])
@pytest.mark.parametrize("delta", [0, 30, 45, 90])
def test_running_bond_has_no_overlapping_bags_and_a_fitted_box(columns, bags, delta):
    """Every pair of bags keeps at least one bag-particle diameter between bag-particle
    centres (1.05 of it, the stack's clearance, along the joints), and every wall stands
    exactly wall_clearance_m from the outermost bag-particle edge (1e-12 m): the stack is
    centred in its box although running bond is not symmetric."""
    g = _running_bond("fast", columns)
    outlines = G.stack_outlines(g, bags, delta)
    gap, _ = G.min_outline_gap(outlines)
    assert gap >= g.bag_particle_diameter
    assert gap == pytest.approx(1.05 * g.bag_particle_diameter, rel=1e-6)
    W, H = G.fitted_box(g, delta, bags)
    pts = np.vstack(outlines)
    rb = g.bag_particle_diameter / 2
    gaps = [W / 2 - (pts[:, 0].max() + rb), W / 2 + (pts[:, 0].min() - rb),
            H / 2 - (pts[:, 1].max() + rb), H / 2 + (pts[:, 1].min() - rb)]
    np.testing.assert_allclose(gaps, g.wall_clearance, atol=1e-12)


def test_a_running_bond_specimen_is_built_as_laid_out():
    """build_specimen places the bags of running bond where stack_outlines lays them, in the
    fitted box, with their discs inside their own outline."""
    g = _running_bond("tiny", 2)
    sp = G.build_specimen(g, 4, 30.0, seed=1, with_fill=False)
    assert (sp.width, sp.height) == G.fitted_box(g, 30.0, 4)
    for b, ref in zip(sp.bags, G.stack_outlines(g, 4, 30.0)):
        np.testing.assert_array_equal(b.outline, ref)
        loc = (b.discs - b.centre) @ G.rotation(30.0)
        assert np.all(G.rounded_box_sdf(loc, g.bag_width / 2, g.bag_height / 2, g.corner_radius) < 0)


def test_running_bond_courses_are_staggered_by_half_a_bag():
    """Two columns of three bags: each course's head joint sits over the middle of a bag of
    the course below (B/2 staggering), the courses are one stack pitch apart, and the
    interfaces are the 3 head joints and the 6 bed joints between overlapping bags."""
    g = _running_bond("paper", 2)
    c = G.stack_centres_of(g, 6)
    px, py = G.stack_pitch_x(g), G.stack_pitch(g)
    head = [0.5 * (c[2 * r, 0] + c[2 * r + 1, 0]) for r in range(3)]
    assert head[1] - head[0] == pytest.approx(px / 2, abs=1e-12)
    assert head[2] == pytest.approx(head[0], abs=1e-12)
    assert head[0] == pytest.approx(c[2, 0], abs=1e-12)      # course 0's joint: under bag 2's middle
    assert head[1] == pytest.approx(c[1, 0], abs=1e-12)      # course 1's: over bag 1's middle
    np.testing.assert_allclose(np.diff(c[::2, 1]), py, atol=1e-12)
    pairs = G.interface_pairs(g, 6)
    assert [p for p in pairs if p[2] == "head"] == [(0, 1, "head"), (2, 3, "head"), (4, 5, "head")]
    assert sorted(p[:2] for p in pairs if p[2] == "bed") == [(0, 2), (1, 2), (1, 3), (2, 4), (2, 5), (3, 5)]
    # a column keeps the interfaces every run has recorded
    assert G.interface_pairs(GEOMS["paper"], 3) == [(0, 1, "bed"), (1, 2, "bed")]


def test_min_outline_gap_finds_the_closest_pair():
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = a + [0.0, 0.3]
    c = a + [5.0, 0.0]
    assert G.min_outline_gap([a, c, b]) == (pytest.approx(0.3), (0, 2))
    assert G.min_outline_gap([a]) == (math.inf, None)


def test_a_stack_that_makes_no_whole_courses_is_refused():
    with pytest.raises(ValueError, match=r"bags=5 does not make whole courses of 2 bags"):
        G.stack_centres_of(_running_bond("fast", 2), 5)
    with pytest.raises(ValueError, match=r"bags=2 does not make whole courses of 2 bags"):
        G.stack_centres_of(_running_bond("fast", 2), 2)
