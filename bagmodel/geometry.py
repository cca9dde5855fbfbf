"""2D packing geometry of the soilbag specimen (plain numpy, SI units).

Everything here is a pure function of its inputs and a seed: disc sizes, the bag
outline with its bag particles, the stack of three bags rotated by delta, and a
random sequential addition (RSA) packing of discs inside the bags and in the fill
around them.  RSA places discs at a reduced radius ``growth_start * r``; the YADE
scene then grows them to full size while the bag outlines and the walls are held
fixed (see :mod:`bagmodel.yade_adapter`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


# ---------------------------------------------------------------------------
# Disc sizes
# ---------------------------------------------------------------------------

def power_law_quantile(u, d_min, d_max, exponent):
    """Inverse CDF of a number density n(d) ∝ d^-exponent on [d_min, d_max].

    u in [0, 1]; d_min, d_max in m; returns diameters in m.  exponent != 1.
    """
    u = np.asarray(u, dtype=float)
    a = 1.0 - exponent
    lo, hi = d_min ** a, d_max ** a
    return (lo + u * (hi - lo)) ** (1.0 / a)


def disc_diameters(n, d_min, d_max, exponent, rng):
    """n diameters (m) drawn from n(d) ∝ d^-exponent on [d_min, d_max].

    Stratified sampling (one draw per quantile bin, jittered by ``rng`` and
    shuffled), so that the total disc area of a small sample is within a fraction
    of a percent of its expectation while sizes stay random.
    """
    u = (np.arange(n) + rng.random(n)) / n
    d = power_law_quantile(u, d_min, d_max, exponent)
    rng.shuffle(d)
    return d


def expected_disc_area(d_min, d_max, exponent):
    """Mean area (m²) of one disc, π/4·E[d²], for n(d) ∝ d^-exponent."""
    def moment(k):
        p = k - exponent + 1.0
        if abs(p) < 1e-12:
            return np.log(d_max / d_min)
        return (d_max ** p - d_min ** p) / p
    return np.pi / 4.0 * moment(2) / moment(0)


# ---------------------------------------------------------------------------
# Rounded rectangle (the bag outline)
# ---------------------------------------------------------------------------

def rounded_box_sdf(points, half_width, half_height, corner_radius):
    """Signed distance (m) from points (n, 2) to a rounded rectangle centred at 0.

    Negative inside.  The rectangle has outer half-extents (half_width,
    half_height) and corners rounded with ``corner_radius``.
    """
    p = np.abs(np.atleast_2d(points))
    q = p - np.array([half_width - corner_radius, half_height - corner_radius])
    outside = np.hypot(np.maximum(q[:, 0], 0.0), np.maximum(q[:, 1], 0.0))
    inside = np.minimum(np.maximum(q[:, 0], q[:, 1]), 0.0)
    return outside + inside - corner_radius


def bag_outline(n_points, width, height, corner_radius):
    """n_points equally spaced (by arc length) on a rounded-rectangle outline.

    Returns (points (n, 2) in m, counter-clockwise from the middle of the bottom
    edge, spacing in m).  The outline is the locus of the bag-particle centres.
    """
    a, b, rc = width / 2.0, height / 2.0, corner_radius
    sx, sy = width - 2 * rc, height - 2 * rc          # straight lengths
    arc = np.pi * rc / 2.0
    # segments in order, counter-clockwise, starting at (0, -b)
    seg = [("line", (0.0, -b), (1, 0), sx / 2),
           ("arc", (a - rc, -b + rc), -np.pi / 2, arc),
           ("line", (a, -b + rc), (0, 1), sy),
           ("arc", (a - rc, b - rc), 0.0, arc),
           ("line", (a - rc, b), (-1, 0), sx),
           ("arc", (-a + rc, b - rc), np.pi / 2, arc),
           ("line", (-a, b - rc), (0, -1), sy),
           ("arc", (-a + rc, -b + rc), np.pi, arc),
           ("line", (-a + rc, -b), (1, 0), sx / 2)]
    total = sum(s[3] for s in seg)
    s_pts = np.arange(n_points) * total / n_points
    out = np.empty((n_points, 2))
    start = 0.0
    for kind, origin, direction, length in seg:
        m = (s_pts >= start) & (s_pts < start + length + 1e-15)
        t = s_pts[m] - start
        if kind == "line":
            out[m] = np.asarray(origin) + np.outer(t, direction)
        else:
            ang = direction + t / rc
            out[m] = np.asarray(origin) + rc * np.column_stack([np.cos(ang), np.sin(ang)])
        start += length
    return out, total / n_points


def outline_perimeter(width, height, corner_radius):
    """Length (m) of a rounded-rectangle outline: 2(B + H) − (8 − 2π) r_c."""
    return 2.0 * (width + height) - (8.0 - 2.0 * np.pi) * corner_radius


def rotation(delta_deg):
    """2x2 rotation matrix by delta (degrees, counter-clockwise)."""
    t = np.radians(delta_deg)
    return np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])


# ---------------------------------------------------------------------------
# RSA packing on a uniform grid
# ---------------------------------------------------------------------------

class _Grid:
    """Uniform grid of placed discs for overlap queries (cell >= largest diameter)."""

    def __init__(self, lo, hi, cell):
        self.lo = np.asarray(lo, float)
        self.cell = cell
        self.shape = np.maximum(np.ceil((np.asarray(hi) - self.lo) / cell).astype(int), 1)
        self.cells = {}
        self.xy = []
        self.r = []

    def _key(self, p):
        k = np.floor((p - self.lo) / self.cell).astype(int)
        return int(k[0]), int(k[1])

    def neighbours(self, p):
        i, j = self._key(p)
        idx = []
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                idx.extend(self.cells.get((i + di, j + dj), ()))
        return idx

    def add(self, p, r):
        self.cells.setdefault(self._key(p), []).append(len(self.r))
        self.xy.append(p)
        self.r.append(r)


def rsa_pack(radii, inside, lo, hi, rng, attempts=400, batch=32, grid=None):
    """Random sequential addition of discs (largest first) into a region.

    radii: radii (m) to place; inside(points (n,2), r) -> bool mask of candidate
    centres whose disc fits in the region; lo, hi: bounding box (m) of the region.
    ``grid`` (optional) holds discs already placed that the new ones must not
    overlap.  Returns (centres (k,2), radii (k,), grid, n_failed): discs that found
    no place after ``attempts`` candidates are skipped and counted.
    """
    radii = np.asarray(radii, float)
    order = np.argsort(-radii)
    if grid is None:
        grid = _Grid(lo, hi, 2.0 * radii.max())
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    placed_xy, placed_r, failed = [], [], 0
    for r in radii[order]:
        ok = False
        for _ in range(max(1, attempts // batch)):
            cand = lo + rng.random((batch, 2)) * (hi - lo)
            cand = cand[inside(cand, r)]
            for c in cand:
                nb = grid.neighbours(c)
                if nb:
                    xy = np.asarray([grid.xy[i] for i in nb])
                    rr = np.asarray([grid.r[i] for i in nb])
                    if np.any(np.hypot(*(xy - c).T) < rr + r):
                        continue
                grid.add(c, r)
                placed_xy.append(c)
                placed_r.append(r)
                ok = True
                break
            if ok:
                break
        if not ok:
            failed += 1
    return np.asarray(placed_xy).reshape(-1, 2), np.asarray(placed_r), grid, failed


# ---------------------------------------------------------------------------
# The specimen
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class BagLayout:
    """One bag of the specimen: its bag particles and interior discs (global frame)."""
    centre: np.ndarray            # (2,) m
    delta_deg: float
    outline: np.ndarray           # (n_bp, 2) bag-particle centres, m
    link_rest_length: np.ndarray  # (n_bp,) m, link i joins particle i and i+1
    discs: np.ndarray             # (n, 2) disc centres, m
    disc_radii: np.ndarray        # (n,) final radii, m


@dataclass(frozen=True)
class SpecimenLayout:
    """Everything the YADE adapter needs to build a scene."""
    width: float                  # m, inner distance between side walls
    height: float                 # m, inner distance between top and bottom walls
    bags: tuple                   # tuple of BagLayout
    fill: np.ndarray              # (n, 2) fill disc centres, m
    fill_radii: np.ndarray        # (n,) m
    bag_particle_radius: float    # m
    growth_start: float           # radii are placed at growth_start * r
    area_fraction_bag: float      # disc area / area enclosed by the outline
    area_fraction_fill: float     # fill disc area / fill region area
    rsa_failed: int
    bag_area_fraction_of_specimen: float = 0.0   # area enclosed by the outlines / W H


def stack_centres(n_bags, pitch, columns=1, pitch_x=0.0):
    """Centres (stack frame, m) of the stack's n_bags bags, bag k in course k // columns.

    columns = 1: one column along y with centre distance ``pitch`` (the paper's Fig. 7).
    columns >= 2: running bond, a section of a soilbag wall: courses of ``columns`` bags side
    by side, ``pitch_x`` apart, the courses ``pitch`` apart along y and each course shifted by
    half a bag against the one below (every other course by −pitch_x/4, the others by
    +pitch_x/4), so the head joints of one course sit at the middle of the bags of the next.
    The stack is centred on the origin (the mean of the course shifts aside)."""
    if columns <= 1:
        return np.array([[0.0, (k - (n_bags - 1) / 2.0) * pitch] for k in range(n_bags)]).reshape(-1, 2)
    courses = n_bags // columns
    out = []
    for k in range(n_bags):
        r, c = divmod(k, columns)
        shift = (-0.25 if r % 2 == 0 else 0.25) * pitch_x
        out.append([(c - (columns - 1) / 2.0) * pitch_x + shift, (r - (courses - 1) / 2.0) * pitch])
    return np.array(out, float).reshape(-1, 2)


STACK_BAGS = 3       # the paper's specimen: three bags (Fig. 7)
ARRANGEMENT_COLUMN = 1   # geometry.stack_columns of the paper's single column


def stack_pitch(geom):
    """Distance (m) between the centres of neighbouring bags of the stack (one above another)."""
    return geom.bag_height + geom.bag_particle_diameter * 1.05


def stack_pitch_x(geom):
    """Distance (m) between the centres of neighbouring bags of one course (running bond):
    the bags' width and the same clearance as between courses."""
    return geom.bag_width + geom.bag_particle_diameter * 1.05


def check_stack(n_bags, columns, name="bags"):
    """Refuse a stack that cannot be laid: ValueError with one line naming the value.
    columns = 1 takes any n_bags >= 0; running bond (columns >= 2) needs whole courses of
    ``columns`` bags and at least two courses (one course has no joint to stagger)."""
    if columns < 1:
        raise ValueError(f"geometry.stack_columns={columns} is not accepted (accepted: 1 for a column, "
                         ">= 2 for running bond)")
    if columns > 1 and n_bags and (n_bags % columns or n_bags // columns < 2):
        raise ValueError(f"{name}={n_bags} does not make whole courses of {columns} bags, two or more "
                         f"(accepted for geometry.stack_columns={columns}: "
                         f"{', '.join(str(columns * c) for c in range(2, 4) if columns * c <= 6)})")


def stack_columns_of(geom, n_bags):
    """The columns the stack of ``n_bags`` bags is laid in: geom.stack_columns, 1 for no bags
    (the unbagged calibration is tested in the column's box)."""
    return geom.stack_columns if n_bags else ARRANGEMENT_COLUMN


def stack_centres_of(geom, n_bags):
    """:func:`stack_centres` of the preset's stack (stack frame, m)."""
    cols = stack_columns_of(geom, n_bags)
    check_stack(n_bags, cols)
    return stack_centres(n_bags, stack_pitch(geom), cols, stack_pitch_x(geom))


def placed_centres(geom, n_bags, delta_deg):
    """Centres (m) of the stack's bags in the specimen, rotated by delta about the origin.
    A column is symmetric about its centre at every delta; running bond is not (its courses
    shift alternately), so it is moved to put the bounding box of its rotated bag particles
    on the origin, where the fitted box is centred."""
    R = rotation(delta_deg)
    centres = stack_centres_of(geom, n_bags) @ R.T
    if stack_columns_of(geom, n_bags) > 1:
        local, _ = bag_outline(geom.bag_particles, geom.bag_width, geom.bag_height, geom.corner_radius)
        pts = np.concatenate([local @ R.T + c for c in centres])
        centres = centres - 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    return centres


def stack_outlines(geom, n_bags, delta_deg):
    """Bag-particle centres (list of (n_bp, 2) arrays, m) of n_bags bags rotated by delta,
    as placed in the specimen (:func:`placed_centres`)."""
    R = rotation(delta_deg)
    local, _ = bag_outline(geom.bag_particles, geom.bag_width, geom.bag_height, geom.corner_radius)
    return [local @ R.T + c for c in placed_centres(geom, n_bags, delta_deg)]


def interface_pairs(geom, n_bags):
    """The stack's bag-to-bag interfaces, in series.csv order: tuples (a, b, joint) with bag
    a below or left of bag b, joint "bed" (between courses: the interface plane along the
    bags' long axis) or "head" (between neighbours in one course: the plane along their short
    axis).  A column has the bed joints (j, j + 1), as every run has recorded them; running
    bond lists each course's head joints, then the bed joints to the next course between bags
    whose extents along the course overlap."""
    cols = stack_columns_of(geom, n_bags)
    if cols <= 1:
        return [(j, j + 1, "bed") for j in range(max(n_bags - 1, 0))]
    centres = stack_centres_of(geom, n_bags)
    courses = n_bags // cols
    out = []
    for r in range(courses):
        out += [(r * cols + c, r * cols + c + 1, "head") for c in range(cols - 1)]
        if r + 1 < courses:
            for a in range(r * cols, (r + 1) * cols):
                for b in range((r + 1) * cols, (r + 2) * cols):
                    if abs(centres[a, 0] - centres[b, 0]) < geom.bag_width:
                        out.append((a, b, "bed"))
    return out


def min_outline_gap(outlines):
    """The least distance (m) between the bag-particle centres of two different bags, and the
    pair (a, b) where it is; (inf, None) for fewer than two bags.  Two bags clear each other
    when it is at least one bag-particle diameter."""
    best, where = math.inf, None
    for a in range(len(outlines)):
        for b in range(a + 1, len(outlines)):
            d = np.hypot(*(outlines[a][:, None, :] - outlines[b][None, :, :]).transpose(2, 0, 1)).min()
            if d < best:
                best, where = float(d), (a, b)
    return best, where


def fitted_box(geom, delta_deg, n_bags=STACK_BAGS):
    """(width, height) in m of the specimen of paper Fig. 7 at inclination delta.

    The walls stand at the bounding box of the rotated stack (the outer edges of its bag
    particles) plus ``geom.wall_clearance_m`` on every side; the stack is a column or, with
    geometry.stack_columns >= 2, running bond (:func:`stack_centres`).  The unbagged
    calibration (n_bags = 0) uses the box of the three-bag column, so fill and soilbags are
    tested in the same box.
    """
    pts = np.concatenate(stack_outlines(geom, n_bags or STACK_BAGS, delta_deg))
    ext = np.abs(pts).max(axis=0) + geom.bag_particle_diameter / 2.0 + geom.wall_clearance
    return 2.0 * float(ext[0]), 2.0 * float(ext[1])


def specimen_box(geom, delta_deg, n_bags=STACK_BAGS):
    """(width, height) in m between the walls: fitted (Fig. 7) or the fixed square."""
    if geom.specimen == "square":
        return geom.specimen_width, geom.specimen_height
    return fitted_box(geom, delta_deg, n_bags)


def build_specimen(geom, n_bags, delta_deg, seed, with_fill=True):
    """Generate the 2D specimen: n_bags bags rotated by delta inside the walls.

    geom: a :class:`bagmodel.parameters.Geometry`.  The stack of bags (touching
    along their long sides) is rotated by delta about the specimen centre, so the
    short axis of every bag makes the angle delta with the vertical σ1 (paper
    Fig. 3).  The walls: :func:`specimen_box`.  Interior discs:
    ``geom.discs_per_bag`` per bag; fill: as many discs as the fill region takes at
    ``geom.fill_area_fraction``.
    """
    rng = np.random.default_rng(seed)
    W, Hs = specimen_box(geom, delta_deg, n_bags)
    rb = geom.bag_particle_diameter / 2.0
    s = geom.growth_start
    R = rotation(delta_deg)
    centres = placed_centres(geom, n_bags, delta_deg)
    local_outline, _ = bag_outline(geom.bag_particles, geom.bag_width, geom.bag_height,
                                   geom.corner_radius)
    enclosed = geom.bag_width * geom.bag_height - (4 - np.pi) * geom.corner_radius ** 2
    dmax = geom.d_max
    grid = _Grid((-W / 2, -Hs / 2), (W / 2, Hs / 2), s * dmax)
    bags, failed = [], 0
    disc_area_bags = 0.0
    for c in centres:
        outline = local_outline @ R.T + c
        rest = np.hypot(*(np.roll(outline, -1, axis=0) - outline).T)
        d = disc_diameters(geom.discs_per_bag, geom.d_min, geom.d_max, geom.size_exponent, rng)

        def inside_bag(p, r, c=c):
            # r is the placement radius s*r_final: the final disc must fit
            loc = (p - c) @ R       # to bag frame
            return rounded_box_sdf(loc, geom.bag_width / 2, geom.bag_height / 2,
                                   geom.corner_radius) <= -(r / s + rb * 1.02)
        half = np.abs(R) @ np.array([geom.bag_width / 2, geom.bag_height / 2])
        xy, rr, grid, f = rsa_pack(s * d / 2, inside_bag, c - half, c + half, rng, grid=grid,
                                   attempts=20000)
        failed += f
        disc_area_bags += np.pi * np.sum((rr / s) ** 2)
        bags.append(BagLayout(centre=c, delta_deg=delta_deg, outline=outline,
                              link_rest_length=rest, discs=xy, disc_radii=rr / s))
    # fill
    fill_xy, fill_r = np.zeros((0, 2)), np.zeros(0)
    frac_fill = 0.0
    if with_fill:
        # region area by Monte Carlo on a fine lattice (exact enough, deterministic)
        gx, gy = np.meshgrid(np.linspace(-W / 2, W / 2, 600), np.linspace(-Hs / 2, Hs / 2, 600))
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        free = np.ones(len(pts), bool)
        for b in bags:
            free &= rounded_box_sdf((pts - b.centre) @ R, geom.bag_width / 2,
                                    geom.bag_height / 2, geom.corner_radius) > rb
        fill_area = W * Hs * free.mean()
        n_fill = int(round(geom.fill_area_fraction * fill_area /
                           expected_disc_area(geom.d_min, geom.d_max, geom.size_exponent)))
        d = disc_diameters(n_fill, geom.d_min, geom.d_max, geom.size_exponent, rng)

        def inside_fill(p, r):
            rf = r / s          # the final disc must fit between walls and bags
            ok = (np.abs(p[:, 0]) <= W / 2 - rf) & (np.abs(p[:, 1]) <= Hs / 2 - rf)
            for b in bags:
                ok &= rounded_box_sdf((p - b.centre) @ R, geom.bag_width / 2, geom.bag_height / 2,
                                      geom.corner_radius) >= rf + rb * 1.02
            return ok
        fill_xy, rr, grid, f = rsa_pack(s * d / 2, inside_fill, (-W / 2, -Hs / 2), (W / 2, Hs / 2),
                                        rng, grid=grid, attempts=2000)
        failed += f
        fill_r = rr / s
        frac_fill = np.pi * np.sum(fill_r ** 2) / fill_area if fill_area > 0 else 0.0
    return SpecimenLayout(width=W, height=Hs, bags=tuple(bags), fill=fill_xy, fill_radii=fill_r,
                          bag_particle_radius=rb, growth_start=s,
                          area_fraction_bag=(disc_area_bags / (enclosed * n_bags)) if n_bags else 0.0,
                          area_fraction_fill=frac_fill, rsa_failed=failed,
                          bag_area_fraction_of_specimen=enclosed * n_bags / (W * Hs))


def bags_fit(geom, n_bags, delta_deg):
    """True if the rotated stack of bags fits inside the square box with geom.min_clearance."""
    R = rotation(delta_deg)
    pitch = geom.bag_height + geom.bag_particle_diameter * 1.05
    corners = []
    for c in stack_centres(n_bags, pitch):
        for sx in (-1, 1):
            for sy in (-1, 1):
                corners.append(c + np.array([sx * geom.bag_width / 2, sy * geom.bag_height / 2]))
    pts = np.asarray(corners) @ R.T
    ext = np.abs(pts).max(axis=0) + geom.bag_particle_diameter / 2 + geom.min_clearance
    return bool(ext[0] <= geom.specimen_width / 2 and ext[1] <= geom.specimen_height / 2)
