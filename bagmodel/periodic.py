"""The periodic biaxial test of the fill, without YADE (plain numpy, SI units).

The fill's friction angle measured without walls (yade_scripts/periodic.py): the same
discs as the unbagged calibration box (the preset's size distribution and coarsening,
drawn by :func:`bagmodel.geometry.disc_diameters` from the same seed, so the same
diameters as the box's fill), the same Table 1 particle–particle contact, in a periodic
cell held by YADE's PeriTriaxController.  This module holds what needs no YADE: the cell's
size, the loose periodic packing, the stress units, and φ from a record series.

**Stress units.**  A disc is a YADE sphere standing for a slab of thickness t
(``geometry.thickness_m``, 1 m): its mass is ρπr²t and its contact springs are Table 1's
per-metre values × t, so a contact force F is the force on the whole slab (N).  The 2D
stress per metre of thickness over the cell area A = L_x L_y is the Love–Weber sum

    σ_2D = −(1/(A t)) Σ_c l_c ⊗ f_c        (compression positive),

l_c the branch vector between the two centres.  YADE divides the same sum by the cell
VOLUME V = A L_z (``Shop::getStress``, read by PeriTriaxController), with tension
positive:  σ_YADE = +(1/(A L_z)) Σ_c f_c ⊗ l_c.  Hence

    σ_2D = −σ_YADE · L_z / t,        and a 2D goal σ is the YADE goal −σ · t / L_z.

L_z is the cell's z size, which must exceed 2.1 × the largest Aabb (the periodic
collider's rule; otherwise a sphere meets its own image along z): :func:`cell_depth`.
tests/test_periodic.py checks the factor against the Love–Weber stress of the discs
(:func:`bagmodel.bag_stress.love_weber_stress`) and a sum of contact forces across cuts.
"""
from __future__ import annotations

import math

import numpy as np

from . import geometry
from .strength import STRAIN_WINDOW, failure_summary

# the cell's z size in units of d_max: the largest Aabb is d_max + 2 × YADE's Verlet
# enlargement (0.5 r_min each side by default) ≈ 1.125 d_max with d_min = d_max / 4, and
# the periodic collider needs L_z > 2.1 × that = 2.36 d_max
CELL_DEPTH_D_MAX = 3.0
# the critical state: mean over the last CRITICAL_WINDOW of ε_yy (a fraction) before eps1_max,
# ε_yy = 10-15 % at eps1_max = 15 %.  The mobilised φ of one record scatters by 1.4° (std)
# there in fast (1537 discs); the window's mean moved by 1° between 3 %, 5 % and 8 % windows
# (fast, σ3 = 100 kPa, seed 1: 15.96°, 15.33°, 14.97°), and the volume still changes a little
# (dilatancy_critical), so the critical state is approached, not reached, by 15 %.
CRITICAL_WINDOW = 0.05


def cell_depth(d_max):
    """The periodic cell's z size L_z (m) for discs of largest diameter d_max (m)."""
    return CELL_DEPTH_D_MAX * d_max


def stress_factor(cell_depth_m, thickness_m):
    """L_z / t: the 2D stress per metre of thickness is −σ_YADE × this (module docstring)."""
    return cell_depth_m / thickness_m


def stress_2d(yade_stress, cell_depth_m, thickness_m):
    """YADE's cell stress (tension positive, force / cell volume, any shape) as the 2D stress
    per metre of thickness (Pa, compression positive): −σ_YADE L_z / t."""
    return -np.asarray(yade_stress, float) * stress_factor(cell_depth_m, thickness_m)


def yade_goal(sigma_Pa, cell_depth_m, thickness_m):
    """The PeriTriaxController stress goal (YADE units, tension positive) of a 2D
    compressive stress σ (Pa per metre of thickness): −σ t / L_z."""
    return -float(sigma_Pa) / stress_factor(cell_depth_m, thickness_m)


def calibration_disc_count(geom):
    """The number of discs of the unbagged calibration box of this geometry: its fitted box
    at δ = 0 (:func:`bagmodel.geometry.fitted_box`) filled at ``fill_area_fraction`` by the
    rule of :func:`bagmodel.geometry.build_specimen` (about 1500 in ``fast``)."""
    w, h = geometry.fitted_box(geom, 0.0, 0)
    a = geometry.expected_disc_area(geom.d_min, geom.d_max, geom.size_exponent)
    return int(round(geom.fill_area_fraction * w * h / a))


def fill_diameters(geom, n, rng):
    """n diameters (m) of the fill: :func:`bagmodel.geometry.disc_diameters` with the preset's
    d_min, d_max and exponent.  With a fresh ``default_rng(seed)`` and n the box's count these
    are the calibration box's fill discs of the same seed (the box draws its fill first when
    it has no bags)."""
    return geometry.disc_diameters(n, geom.d_min, geom.d_max, geom.size_exponent, rng)


def loose_side(radii, area_fraction):
    """Side (m) of the square cell in which discs of these radii (m) cover ``area_fraction``."""
    return math.sqrt(math.pi * float(np.sum(np.asarray(radii, float) ** 2)) / area_fraction)


def periodic_rsa(radii, side, rng, attempts=4000):
    """Random sequential addition of discs (largest first) in a periodic square [0, side)².

    Overlaps are checked with the nearest periodic image.  Returns (centres (n, 2), radii
    (n,) in the order placed); raises ValueError when a disc finds no place after
    ``attempts`` candidates (the target is too dense for RSA)."""
    radii = np.sort(np.asarray(radii, float))[::-1]
    m = max(1, int(side // (2.0 * radii.max())))     # grid cells at least one largest diameter wide
    cell = side / m
    grid = {}
    xy = np.empty((radii.size, 2))
    for k, r in enumerate(radii):
        for _ in range(attempts):
            c = rng.random(2) * side
            i, j = int(c[0] // cell) % m, int(c[1] // cell) % m
            near = [q for di in (-1, 0, 1) for dj in (-1, 0, 1)
                    for q in grid.get(((i + di) % m, (j + dj) % m), ())]
            if near:
                d = xy[near] - c
                d -= side * np.round(d / side)          # nearest periodic image
                if np.any(np.einsum("ij,ij->i", d, d) < (radii[near] + r) ** 2):
                    continue
            xy[k] = c
            grid.setdefault((i, j), []).append(k)
            break
        else:
            raise ValueError(f"periodic RSA: disc {k} of {radii.size} (r = {r:.4g} m) found no place "
                             f"after {attempts} attempts in a {side:.4g} m cell")
    return xy, radii


# ------------------------------------------------------------------ the record series

# series.csv of a periodic run, one row per record (every record_every steps of shear, from
# its start); stresses are interval means (every step), per metre of thickness, compression
# positive; strains from the cell at the start of shear, compression positive
COLUMNS = (
    "step",               # YADE iteration
    "time_s",             # s
    "eps_yy",             # (h0 − h)/h0, the axial strain (the box's eps1)
    "eps_xx",             # (w0 − w)/w0, negative as the cell widens
    "eps_v",              # (A0 − A)/A0, positive in contraction
    "sigma_xx_kPa",       # the lateral stress, held at σ3
    "sigma_yy_kPa",       # the axial stress σ1
    "sigma_xy_kPa",
    "deviator_kPa",       # σ_yy − σ_xx
    "phi_mob_deg",        # asin((σ_yy − σ_xx)/(σ_yy + σ_xx)) of the record
    "unbalanced_force",   # YADE's unbalanced-force ratio
    "inertial_number",    # ε̇ d50 √(ρ/σ3)
    "kinetic_energy_J",
    "area_fraction",      # disc area / cell area
    "coordination",       # 2 × contacts / discs
    "cell_x_m", "cell_y_m",
)


def mobilised_phi_deg(sigma1, sigma3):
    """Mobilised friction angle (deg) asin((σ1 − σ3)/(σ1 + σ3)), element-wise; NaN where
    σ1 + σ3 ≤ 0."""
    s1, s3 = np.asarray(sigma1, float), np.asarray(sigma3, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        x = np.where(s1 + s3 > 0, (s1 - s3) / (s1 + s3), np.nan)
    return np.degrees(np.arcsin(np.clip(x, -1.0, 1.0)))


def as_failure_series(series):
    """The periodic series in the columns bagmodel.strength reads: eps1 = eps_yy,
    sigma1_kPa = sigma_yy_kPa, sigma3_kPa = sigma_xx_kPa, deviator_kPa, eps_v, and no
    broken links."""
    e = np.asarray(series["eps_yy"], float)
    return dict(eps1=e, deviator_kPa=np.asarray(series["deviator_kPa"], float),
                broken_links=np.zeros(e.size), sigma1_kPa=np.asarray(series["sigma_yy_kPa"], float),
                sigma3_kPa=np.asarray(series["sigma_xx_kPa"], float), eps_v=np.asarray(series["eps_v"], float))


def phi_summary(series, eps_end=None, window=STRAIN_WINDOW, critical_window=CRITICAL_WINDOW):
    """Peak and critical-state φ of one periodic run (summary keys).

    series: dict column -> array with eps_yy, eps_v, sigma_xx_kPa, sigma_yy_kPa,
    deviator_kPa (as series.csv).  Peak: the project's failure rule
    (:func:`bagmodel.strength.failure_summary`: the largest running mean of the deviator over
    ``window`` of ε_yy), φ_peak = asin(q̄ / (2σ̄_xx + q̄)) with σ̄_xx the running mean of σ_xx
    at that record, as the calibration box's φ per run.  Critical state: over the last
    ``critical_window`` of ε_yy before ``eps_end`` (default: the last record), the mean of
    the mobilised φ of each record (``phi_critical_deg``), φ of the mean stresses
    (``phi_critical_of_means_deg``), the mean deviator and stresses, and the dilatancy
    dε_v/dε_yy (least-squares slope, positive in contraction) that says whether the volume
    has stopped changing there."""
    f = failure_summary(as_failure_series(series), window)
    if not f:
        return {}
    q, s3 = f["strength_kPa"], f["sigma3_at_failure_kPa"]
    out = dict(strength_kPa=q, failure=f["failure"], strength_window_eps1=window,
               eps_yy_at_peak=f["eps1_at_failure"], sigma_xx_at_peak_kPa=s3,
               sigma_yy_at_peak_kPa=f["sigma1_at_failure_kPa"], eps_v_at_peak=f["eps_v_at_failure"],
               # the same state under the names of a principal-stress envelope (σ3 = σ_xx, σ1 = σ_yy)
               sigma3_at_peak_kPa=s3, sigma1_at_peak_kPa=f["sigma1_at_failure_kPa"],
               strength_peak_raw_kPa=f["strength_peak_raw_kPa"], eps_yy_at_raw_peak=f["eps1_at_raw_peak"],
               peak_index=f["failure_index"],
               phi_peak_deg=float(mobilised_phi_deg(s3 + q, s3)))
    e = np.asarray(series["eps_yy"], float)
    hi = float(e[-1]) if eps_end is None else float(eps_end)
    lo = round(hi - critical_window, 12)
    m = (e >= lo - 1e-12) & (e <= hi + 1e-12)
    sxx = np.asarray(series["sigma_xx_kPa"], float)[m]
    syy = np.asarray(series["sigma_yy_kPa"], float)[m]
    ev = np.asarray(series["eps_v"], float)[m]
    out.update(critical_window_eps_yy=[lo, hi], critical_records=int(m.sum()))
    if m.sum() >= 2:
        out.update(phi_critical_deg=float(np.mean(mobilised_phi_deg(syy, sxx))),
                   phi_critical_std_deg=float(np.std(mobilised_phi_deg(syy, sxx))),
                   phi_critical_of_means_deg=float(mobilised_phi_deg(syy.mean(), sxx.mean())),
                   deviator_critical_kPa=float(np.mean(syy - sxx)),
                   sigma_xx_critical_kPa=float(sxx.mean()), sigma_yy_critical_kPa=float(syy.mean()),
                   dilatancy_critical=float(np.polyfit(e[m], ev, 1)[0]))
    return out


def sigma3_error_pct(sigma_xx_kPa, sigma3_kPa, skip=0):
    """(largest, mean) |σ_xx − σ3| / σ3 in % over the records from ``skip`` on."""
    s = np.asarray(sigma_xx_kPa, float)[skip:]
    if s.size == 0:
        return math.nan, math.nan
    err = np.abs(s - sigma3_kPa) / sigma3_kPa * 100.0
    return float(err.max()), float(err.mean())
