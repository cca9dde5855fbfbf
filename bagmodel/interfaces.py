"""The interfaces between stacked bags: the forces across them and the slip along them.

Interface j lies between bag j and bag j+1 (0 at the bottom).  Its plane runs along the
mean current long axis of the two bags, at ``axis_deg`` from x (counter-clockwise); its
unit tangent is t = (cos a, sin a) and its unit normal n = (−sin a, cos a), pointing from
bag j towards bag j+1 (upwards for a flat stack).

The contacts across interface j are those between a body of bag j and a body of bag j+1,
where "a body of a bag" is one of its bag particles or one of the discs it wraps.  Where
the bag-particle gap is wider than a bag particle (the paper's geometry and ``fast``), two
touching outlines interleave and one bag's discs press directly on the other bag's
particles; the normal force is therefore split into fabric on fabric (bag particle on bag
particle) and soil on fabric (a disc of one bag on a particle of the other).

With F the resultant force that bag j exerts on bag j+1 through those contacts (N), the
interface carries per metre of thickness t_z (m)

    N = F·n / t_z   (compression positive),   S = F·t / t_z   (N/m),

and mobilises τ/σn = S/N (the two are forces over the same contact length).  The slip is
the motion of bag j+1's centroid relative to bag j's along t since the start of shear (m).

The persistence of the bed joints of a column or a running-bond wall (how much of a plane through a joint is interface
and how much fill, for bagmodel.theory.nonpersistent_plane) comes from the specimen's box.

Plain numpy.  Index: frame, resolve, slip, mean_axis_deg, slip_rate, governing_mechanism,
box_slip, joint_offsets, slip_beyond_box, recorded_slip_beyond_box, line_length_in_box,
bed_joint_persistence, course_flat_overlap, course_joint_points, failure_path.
"""
from __future__ import annotations

import math

import numpy as np


def frame(axis_deg):
    """(t, n): the interface's unit tangent and unit normal (n from the lower bag to the
    upper) for a plane at ``axis_deg`` from x."""
    a = math.radians(axis_deg)
    return np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])


def resolve(force, axis_deg, thickness=1.0):
    """(normal, shear) in N per metre of thickness of a force (N, 2-vector) that the lower bag
    exerts on the upper one, resolved on the plane at ``axis_deg``: normal positive in
    compression, shear positive along the tangent t."""
    t, n = frame(axis_deg)
    f = np.asarray(force, float)[:2]
    return float(f @ n) / thickness, float(f @ t) / thickness


def slip(centroid_lower, centroid_upper, centroid_lower0, centroid_upper0, axis_deg):
    """Slip along the interface (m): the displacement of the upper bag's centroid relative to
    the lower's since the reference state (the 0 suffix), projected on the tangent t."""
    t, _ = frame(axis_deg)
    rel = (np.asarray(centroid_upper, float) - np.asarray(centroid_lower, float)) - \
        (np.asarray(centroid_upper0, float) - np.asarray(centroid_lower0, float))
    return float(rel[:2] @ t)


def mean_axis_deg(a_deg, b_deg):
    """The mean of two axis directions (degrees, defined modulo 180), in (−90, 90]."""
    a, b = math.radians(2 * a_deg), math.radians(2 * b_deg)
    m = 0.5 * math.degrees(math.atan2(math.sin(a) + math.sin(b), math.cos(a) + math.cos(b)))
    return 90.0 if m <= -90.0 else m


def joint_axis_deg(axis_a_deg, axis_b_deg, joint="bed"):
    """The plane of the joint between bags a and b (degrees from x, for :func:`frame`) from
    their long axes: a bed joint (one bag on the other) lies along their mean long axis, its
    normal from a to b along their short axis; a head joint (side by side in a course, b
    beyond a along the long axis) lies along their short axis, at the mean axis − 90°, so
    that its normal points from a to b along the long axis."""
    m = mean_axis_deg(axis_a_deg, axis_b_deg)
    if joint == "bed":
        return m
    if joint == "head":
        return m - 90.0
    raise ValueError(f"joint={joint!r} is not accepted (accepted: bed, head)")


# the slip rate along an interface, per unit of axial shortening, above which the failure is
# taken to be interface slip: pure sliding of the upper block along a plane at δ gives
# |d slip / d shortening| = 1 / cos δ >= 1; a stack failing through its wrapped soil slips little
SLIP_GOVERNS_RATE = 0.5
SLIP_WINDOW_EPS1 = 0.01     # the strain window before failure over which the rate is taken


def slip_rate(eps1, slip_m, index, height_m, window=SLIP_WINDOW_EPS1):
    """|Δ slip| / (Δε1 h0) over the ``window`` of ε1 that ends at record ``index`` (the slip
    per metre of the top wall's travel); NaN where the window holds no strain."""
    e = np.asarray(eps1, float)
    s = np.asarray(slip_m, float)
    i0 = int(np.searchsorted(e, e[index] - window))
    i0 = min(i0, index)
    de = e[index] - e[i0]
    return abs(s[index] - s[i0]) / (de * height_m) if de > 0 else math.nan


def box_slip(offset0, axis_deg, eps1, eps_v):
    """The slip (m) that the box's own homogeneous deformation gives two bag centres ``offset0``
    apart at the start of shear ((dx, dy) of bag b from bag a, m), along the joint's current
    axis ``axis_deg`` (degrees from x; per record):

        s_box = t · ((F − I) d0),   F = diag(w/w0, h/h0) = diag((1 − ε_v)/(1 − ε1), 1 − ε1),

    with t = (cos a, sin a) and ε1, ε_v the records' axial and areal strains (compression
    positive, bagmodel.series.shear_strains).  The walls only move normally, so F has no
    shear.  Two points of a continuum that deforms as the box does move apart by exactly this,
    so it is no slip: a column's joint at δ gets |ds_box/d(h0 ε1)| = pitch sin 2δ (1 + e_x/ε1)
    / (2 h0), about 0.2 at 30–45° in `fast`, and a running-bond bed joint, whose bags sit B/2
    apart along the course, gets about B/2 (e_x/ε1) / h0 at δ = 0°.  Arrays broadcast; m."""
    a = np.radians(np.asarray(axis_deg, float))
    e1, ev = np.asarray(eps1, float), np.asarray(eps_v, float)
    fx = (1.0 - ev) / (1.0 - e1) - 1.0
    fy = -e1
    return np.cos(a) * fx * float(offset0[0]) + np.sin(a) * fy * float(offset0[1])


def joint_offsets(delta_deg, n_bags, columns, bag_width, bag_height, bag_particle_diameter):
    """The centre offsets (m) of each interface's two bags as laid (bag b from bag a, in the
    order of bagmodel.geometry.interface_pairs): the stack's centres
    (bagmodel.geometry.stack_centres at its pitch) rotated by delta.  With the pairs:
    [((dx, dy), (a, b, joint))]."""
    from types import SimpleNamespace
    from .geometry import interface_pairs, rotation, stack_centres, stack_pitch, stack_pitch_x
    g = SimpleNamespace(bag_width=bag_width, bag_height=bag_height, bag_particle_diameter=bag_particle_diameter,
                        stack_columns=columns)
    c = stack_centres(n_bags, stack_pitch(g), columns, stack_pitch_x(g)) @ rotation(delta_deg).T
    return [((float(c[b, 0] - c[a, 0]), float(c[b, 1] - c[a, 1])), (a, b, joint))
            for a, b, joint in interface_pairs(g, n_bags)]


def centroid_offsets(centroids, laid):
    """The centre offsets (m) of each interface's two bags from the bags' centroids at the start
    of shear (``centroids``: per bag (x, y), m, as run_case records them in
    ``bag_centroids_at_shear_m``), in the order and with the pairs of ``laid``
    (:func:`joint_offsets`).  Consolidation moves the bags from where they were laid; the box's
    homogeneous deformation during shear acts on these offsets (:func:`box_slip`).  ``laid``
    is returned unchanged when ``centroids`` is missing or has fewer bags than a pair names."""
    if not centroids:
        return laid
    c = np.asarray(centroids, float)
    if c.ndim != 2 or c.shape[1] != 2 or any(max(a, b) >= len(c) for _, (a, b, _j) in laid):
        return laid
    return [((float(c[b, 0] - c[a, 0]), float(c[b, 1] - c[a, 1])), (a, b, joint)) for _, (a, b, joint) in laid]


def slip_beyond_box(slip_m, offset0, axis_deg, eps1, eps_v):
    """An interface's recorded slip less :func:`box_slip`: the slip of one bag over the other
    beyond what the box's homogeneous deformation gives their centres (m, per record).  The
    governing mechanism and the failure path are judged on it (:func:`slip_rate`)."""
    return np.asarray(slip_m, float) - box_slip(offset0, axis_deg, eps1, eps_v)


def recorded_slip_beyond_box(R, j, offset0, a, b, joint):
    """:func:`slip_beyond_box` of interface ``j`` (between bags ``a`` and ``b``, ``joint`` "bed"
    or "head") of a series ``R`` (dict column -> array, bagmodel.series): its recorded slip, the
    joint's axis at each record from the two bags' recorded axes (:func:`joint_axis_deg`), and
    the records' ε1 and ε_v; m per record."""
    from .series import bag_columns, interface_columns
    axis = [joint_axis_deg(x, y, joint) for x, y in zip(R[bag_columns(a)[3]], R[bag_columns(b)[3]])]
    return slip_beyond_box(R[interface_columns(j)[2]], offset0, axis, R["eps1"], R["eps_v"])


def governing_mechanism(failure, eps1, slips, index, height_m):
    """What failed at record ``index``: "bag_break" when the failure rule found a break
    (bagmodel.strength), "interface_slip" when some interface slipped faster than
    SLIP_GOVERNS_RATE per metre of axial shortening over the SLIP_WINDOW_EPS1 before failure,
    else "wrapped_soil" (the paper's assumption (ii)).  ``slips``: per interface, its
    interface_slip_m series."""
    if failure == "bag_break":
        return "bag_break"
    rates = [slip_rate(eps1, s, index, height_m) for s in slips]
    if any(r > SLIP_GOVERNS_RATE for r in rates if math.isfinite(r)):
        return "interface_slip"
    return "wrapped_soil"


def line_length_in_box(point, direction_deg, box_width, box_height):
    """Length (m) of the straight line through ``point`` ((x, y), m) at ``direction_deg`` from
    the x axis between the walls of a box of ``box_width`` × ``box_height`` (m) centred on the
    origin; 0 when the line misses the box."""
    a = math.radians(direction_deg)
    u = (math.cos(a), math.sin(a))
    lo, hi = -math.inf, math.inf
    for m, ui, half in ((point[0], u[0], box_width / 2.0), (point[1], u[1], box_height / 2.0)):
        if abs(ui) < 1e-15:
            if abs(m) > half:
                return 0.0
            continue
        t1, t2 = (-half - m) / ui, (half - m) / ui
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    return max(hi - lo, 0.0)


def bed_joint_persistence(delta_deg, box_width, box_height, flats, points):
    """Persistence k = l_flat / L of each bed joint of a stack inclined at delta (a column's or
    a running-bond wall's): the joint's flat length ``flats[j]`` (m; :func:`course_flat_overlap`)
    over the length L of the straight line through ``points[j]`` ((x, y) from the box's
    centre, m), along the bags' long axis, between the walls of the box
    (:func:`line_length_in_box`).  k is at most 1 (1 where the line misses the box)."""
    out = []
    for flat, p in zip(flats, points):
        L = line_length_in_box(p, delta_deg, box_width, box_height)
        out.append(min(max(flat, 0.0) / L, 1.0) if L > 0 else 1.0)
    return out


def course_flat_overlap(lower, upper, bag_width, corner_radius):
    """Length (m) of a bed joint between two courses over which the flat sides of their bags
    lie on one another: the measure of (∪ lower flats) ∩ (∪ upper flats), where a bag centred
    at u along the course (m) has its flat side over u ± (B/2 − r).  In running bond the
    head joints of each course, with their corners, interrupt it; for a column (one bag per
    course, centred alike) it is B − 2r.  ``lower``, ``upper``: the bags' centres along the
    course (m)."""
    h = max(bag_width / 2.0 - corner_radius, 0.0)

    def union(us):
        iv = sorted((u - h, u + h) for u in us)
        out = []
        for lo, hi in iv:
            if out and lo <= out[-1][1]:
                out[-1][1] = max(out[-1][1], hi)
            else:
                out.append([lo, hi])
        return out
    total = 0.0
    for a0, a1 in union(lower):
        for b0, b1 in union(upper):
            total += max(min(a1, b1) - max(a0, b0), 0.0)
    return total


def course_joint_points(centres, columns):
    """Midpoints ((x, y), m) of the bed joints between neighbouring courses, bottom first: the
    mean of the two courses' bag centres (``centres``: per bag (x, y), bag k in course
    k // columns, bagmodel.geometry.stack_centres)."""
    c = np.asarray(centres, float).reshape(-1, 2)
    courses = len(c) // max(int(columns), 1)
    mean = [c[r * columns:(r + 1) * columns].mean(axis=0) for r in range(courses)]
    return [tuple(float(v) for v in 0.5 * (mean[r] + mean[r + 1])) for r in range(courses - 1)]


FAILURE_PATHS = ("through_bags", "bed_joints", "head_joints", "stepped")


def failure_path(joints, slip_rates, threshold=SLIP_GOVERNS_RATE):
    """Where a stack failed, from its joints' slip rates over the SLIP_WINDOW_EPS1 before
    failure (:func:`slip_rate`, per metre of axial shortening): "through_bags" when no joint
    slipped faster than ``threshold`` (the wrapped soil or a bag gave way), "bed_joints" when
    only bed joints did (sliding along the courses), "head_joints" when only head joints did,
    "stepped" when head and bed joints both did (a path that steps through the head joints
    and along the bed joints of a running-bond wall).  ``joints``: "bed" or "head" per
    interface (bagmodel.geometry.interface_pairs)."""
    kinds = {j for j, r in zip(joints, slip_rates)
             if r is not None and math.isfinite(r) and r > threshold}
    if not kinds:
        return "through_bags"
    if kinds == {"bed"}:
        return "bed_joints"
    if kinds == {"head"}:
        return "head_joints"
    return "stepped"
