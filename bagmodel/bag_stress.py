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
