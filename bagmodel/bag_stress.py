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
