"""Stress in the soil wrapped by a bag, from its contact forces (plain numpy, SI units).

The Love–Weber average over a set of bodies B occupying the area A (2D, per
metre of thickness t):

    σ_ij = −(1 / (A t)) Σ_{b ∈ B} Σ_{c on b} (x_c − x_b)_i f_j^c

x_c the contact point, x_b the body centre, f^c the contact force on b; the
minus sign makes compression positive.  Summed over the discs inside one bag
(their contacts with each other and with the bag particles), it is the stress
σ_s of the wrapped soil of paper Eq. (5), which the theory writes as the applied
stress plus the bag's 2T/H, 2T/B (Eqs. 1, 7–9).
"""
from __future__ import annotations

import math

import numpy as np


def love_weber_stress(branch, force, area, thickness=1.0):
    """Mean stress tensor (2x2, Pa, compression positive) of a set of bodies.

    branch: (n, 2) contact point minus body centre (m), one row per (body, contact);
    force: (n, 2) the contact force on that body (N); area: region area (m²);
    thickness: out-of-plane thickness t (m).  σ = −Σ branch ⊗ force / (A t),
    symmetrised (it is symmetric to round-off in equilibrium).
    """
    branch, force = np.asarray(branch, float), np.asarray(force, float)
    s = -np.einsum("ni,nj->ij", branch, force) / (area * thickness)
    return 0.5 * (s + s.T)


def principal_stresses(s):
    """(σ_major, σ_minor, angle of σ_major from x in degrees) of a 2x2 stress (compression +)."""
    c = 0.5 * (s[0, 0] + s[1, 1])
    r = math.hypot(0.5 * (s[0, 0] - s[1, 1]), s[0, 1])
    ang = 0.5 * math.degrees(math.atan2(2 * s[0, 1], s[0, 0] - s[1, 1]))
    return c + r, c - r, ang


def mobilised_friction_deg(sigma_major, sigma_minor):
    """Friction angle (deg) mobilised by a cohesionless soil at (σ1, σ3): sin φ = (σ1 − σ3)/(σ1 + σ3)."""
    return math.degrees(math.asin((sigma_major - sigma_minor) / (sigma_major + sigma_minor)))


def polygon_area(xy):
    """Area (m²) of a simple polygon by the shoelace formula."""
    x, y = np.asarray(xy, float).T
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


# ---------------------------------------------------------------- every record of a run

def stress_from_branch_force_sum(branch_force_sum, area, thickness=1.0):
    """(σ_xx, σ_yy, σ_xy) in Pa, compression positive, of Σ branch ⊗ force (N m, 2x2 or
    larger, the x–y block is used) over the area A (m²) and thickness t (m): the Love–Weber
    mean stress σ = −Σ b ⊗ f / (A t), symmetrised."""
    m = np.asarray(branch_force_sum, float)[:2, :2]
    s = -(m + m.T) / (2.0 * area * thickness)
    return float(s[0, 0]), float(s[1, 1]), float(s[0, 1])


def bag_axis_deg(xy):
    """The current long axis of a bag, degrees from x counter-clockwise in (−90, 90]: the major
    principal direction of the second moment of its bag-particle centres ``xy`` (n, 2), m.
    A bag laid out at inclination δ has its long axis at δ (bagmodel.geometry.rotation)."""
    p = np.asarray(xy, float)
    d = p - p.mean(axis=0)
    cxx, cyy, cxy = float(d[:, 0] @ d[:, 0]), float(d[:, 1] @ d[:, 1]), float(d[:, 0] @ d[:, 1])
    ang = 0.5 * math.degrees(math.atan2(2.0 * cxy, cxx - cyy))
    return 90.0 if ang <= -90.0 else ang


def _principal_axis_deg(sxx, syy, sxy):
    return 0.5 * math.degrees(math.atan2(2.0 * sxy, sxx - syy))


def eq9_comparison(measured, sigma1, sigma3, axis_deg, T, B, H):
    """The wrapped soil's measured stress against Eq. (9) at the bag's current axis.

    measured : (σ_xx, σ_yy, σ_xy) of the soil inside the bag, Pa;  sigma1, sigma3 : the
    applied stresses (walls), Pa;  axis_deg : the bag's current long axis from x;  T : that
    bag's mean link tension, N/m;  B, H : m.  Returns dict with the predicted components
    (Pa), the residuals measured − predicted (Pa), the relative residual |Δσ|_F / |σ_pred|_F,
    and the angle (deg, in [0, 90]) between the measured and predicted major principal
    directions."""
    from .theory import wrapped_soil_stress
    axis = ((axis_deg + 180.0) % 360.0) - 180.0
    pxx, pyy, pxy = wrapped_soil_stress(sigma1, sigma3, axis, max(T, 0.0), B, H)
    mxx, myy, mxy = measured
    dxx, dyy, dxy = mxx - pxx, myy - pyy, mxy - pxy
    norm = math.sqrt(pxx * pxx + pyy * pyy + 2 * pxy * pxy)
    rel = math.sqrt(dxx * dxx + dyy * dyy + 2 * dxy * dxy) / norm if norm > 0 else math.nan
    da = abs(_principal_axis_deg(mxx, myy, mxy) - _principal_axis_deg(pxx, pyy, pxy)) % 180.0
    return dict(predicted_Pa=(pxx, pyy, pxy), residual_Pa=(dxx, dyy, dxy), relative_residual=rel,
                principal_angle_deg=min(da, 180.0 - da))


def state_of_bag(sxx, syy, sxy):
    """(σ_major, σ_minor, direction of σ_major from x in degrees, mobilised φ in degrees) of a
    wrapped soil's stress (Pa, compression positive); φ is NaN unless both are compressive."""
    s1, s3, ang = principal_stresses(np.array([[sxx, sxy], [sxy, syy]]))
    phi = mobilised_friction_deg(s1, s3) if s3 > 0 else math.nan
    return s1, s3, ang, phi


def wrapped_soil_at(records, index, n_bags, B, H):
    """The wrapped soil of every bag at record ``index`` of a run's records (dict of
    bagmodel.series columns): per bag its principal stresses (kPa), major direction and long
    axis (deg from x), mobilised φ (deg) and tension (N/m), and for the middle bag the
    comparison with Eq. (9) at its current axis (:func:`eq9_comparison`).  Returns
    dict(bags=[...], eq9=...) or None when the records have no wrapped-soil columns."""
    from .series import bag_columns, bag_tension_column
    if n_bags < 1 or bag_columns(0)[0] not in records:
        return None
    bags = []
    for k in range(n_bags):
        sxx, syy, sxy, axis = (float(records[c][index]) for c in bag_columns(k))
        s1, s3, direction, phi = state_of_bag(sxx * 1e3, syy * 1e3, sxy * 1e3)
        bags.append(dict(sigma_major_kPa=s1 / 1e3, sigma_minor_kPa=s3 / 1e3, major_direction_deg=direction,
                         phi_mobilised_deg=phi, axis_deg=axis,
                         T_N_per_m=float(records[bag_tension_column(k)][index])))
    mid = n_bags // 2
    sxx, syy, sxy, axis = (float(records[c][index]) for c in bag_columns(mid))
    eq9 = eq9_comparison((sxx * 1e3, syy * 1e3, sxy * 1e3), float(records["sigma1_kPa"][index]) * 1e3,
                         float(records["sigma3_kPa"][index]) * 1e3, axis, bags[mid]["T_N_per_m"], B, H)
    return dict(bags=bags, eq9=eq9)


# ---------------------------------------------------------------- why Eq. (9) departs

def membrane_stress(ring_xy, tension, area, thickness=1.0):
    """Stress (2x2, Pa, compression positive) that a bag's fabric exerts on what it wraps.

    ring_xy: (n, 2) bag-particle centres in ring order (m); tension: (n,) force of link i,
    which joins particle i and i+1 (the last joins n−1 and 0), N over the thickness t;
    area: the ring polygon's area (m²).  With L_i the link's length and n_i its unit vector,

        σ_T = Σ_i T_i L_i n_i ⊗ n_i / (A t).

    Each link pulls its two particles together, so the ring squeezes what is inside.  A B × H
    rectangle with uniform tension T per metre gives σ_T = diag(2T/H, 2T/B) on its own axes,
    the paper's Eq. (7).  An outline sheared into a parallelogram, or a tension that varies
    along the outline, adds a shear on the bag's axes that Eq. (7) does not have.
    """
    p = np.asarray(ring_xy, float)
    d = np.roll(p, -1, axis=0) - p
    length = np.hypot(d[:, 0], d[:, 1])
    w = np.asarray(tension, float) / np.where(length > 0, length, np.inf)
    s = np.einsum("n,ni,nj->ij", w, d, d) / (area * thickness)
    return 0.5 * (s + s.T)


def on_bag_axes(sxx, syy, sxy, axis_deg):
    """(σ_ξξ, σ_ηη, σ_ξη) of a 2D stress (any unit) on the axes of a bag whose long axis ξ lies
    at ``axis_deg`` from x (η at axis_deg + 90°): the tensor rotation
    σ_ξξ = σxx c² + σyy s² + 2σxy s c,  σ_ηη = σxx s² + σyy c² − 2σxy s c,
    σ_ξη = (σyy − σxx) s c + σxy (c² − s²),  c = cos, s = sin of the axis angle."""
    a = math.radians(axis_deg)
    c, s = math.cos(a), math.sin(a)
    return (sxx * c * c + syy * s * s + 2 * sxy * s * c, sxx * s * s + syy * c * c - 2 * sxy * s * c,
            (syy - sxx) * s * c + sxy * (c * c - s * s))


def _frob(t):
    return math.sqrt(t[0] * t[0] + t[1] * t[1] + 2 * t[2] * t[2])


def eq9_decomposition(soil, external, membrane, ring, sigma1, sigma3, axis_deg, T, B, H):
    """Eq. (9)'s residual split into what the bag is given and what its fabric adds.

    Each stress is (σ_xx, σ_yy, σ_xy) in Pa, compression positive, over the bag's ring area:
    soil, the Love–Weber stress of the discs it wraps; external, the stress of the whole bag
    (soil and fabric) from the contacts it has with everything outside it, −Σ x_c ⊗ f_c /(A t);
    membrane, :func:`membrane_stress` of its links; ring, the Love–Weber stress of its bag
    particles' own contacts.  In equilibrium the whole bag's stress is both external and
    soil + ring − membrane, so

        soil − Eq. (9) = (external − applied) + (membrane − Eq. (7)) − ring − closure,

    with applied = diag(σ3, σ1) (walls, σ1 along y; Pa), Eq. (7) = diag(2T/H, 2T/B) on the
    bag's axes at ``axis_deg`` (T in N/m, B and H in m) and closure = external + membrane −
    ring − soil (zero up to inertia).  Returns dict of each term on the bag's axes
    (``*_axes``: (σ_ξξ, σ_ηη, σ_ξη) in Pa) and as a fraction |·|_F / |Eq. (9)|_F
    (``*_relative``), for the terms ``residual`` (soil − Eq. 9), ``load`` (external − applied),
    ``fabric`` (membrane − Eq. 7), ``ring`` and ``closure``; and the bag-axis shear each part
    carries against Eq. (9)'s: ``shear_given`` = external_ξη / applied_ξη and ``shear_soil`` =
    soil_ξη / Eq. (9)_ξη (NaN where the applied shear on the axes is zero)."""
    from .theory import wrapped_soil_stress
    axis = ((axis_deg + 180.0) % 360.0) - 180.0
    eq9 = wrapped_soil_stress(sigma1, sigma3, axis, max(T, 0.0), B, H)
    eq7 = tuple(e - a for e, a in zip(eq9, (sigma3, sigma1, 0.0)))
    applied = (sigma3, sigma1, 0.0)
    terms = dict(residual=tuple(s - e for s, e in zip(soil, eq9)),
                 load=tuple(x - a for x, a in zip(external, applied)),
                 fabric=tuple(m - e for m, e in zip(membrane, eq7)),
                 ring=tuple(ring),
                 closure=tuple(x + m - r - s for x, m, r, s in zip(external, membrane, ring, soil)))
    norm = _frob(eq9)
    out = {}
    for k, t in terms.items():
        out[k + "_axes"] = on_bag_axes(*t, axis)
        out[k + "_relative"] = _frob(t) / norm if norm > 0 else math.nan
    applied_xe = on_bag_axes(*applied, axis)[2]
    eq9_xe = on_bag_axes(*eq9, axis)[2]
    out["shear_given"] = on_bag_axes(*external, axis)[2] / applied_xe if applied_xe else math.nan
    out["shear_soil"] = on_bag_axes(*soil, axis)[2] / eq9_xe if eq9_xe else math.nan
    for name, t in (("soil", soil), ("external", external), ("membrane", membrane), ("eq9", eq9),
                    ("applied", applied)):
        out[name + "_axes"] = on_bag_axes(*t, axis)
    return out
