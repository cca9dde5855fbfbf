"""The interface shear test: the friction angle φ_i of the plane between two soilbags.

The analogue, for the bag interfaces, of calibrating the fill's φ (docs/model.md, "The
interface's own φ_i").  Two bags of the preset, filled as in every run, lie one on the
other (δ = 0) in a shear box: a lower frame holds the lower bag's ends, an upper frame the
upper bag's, a frictionless top wall holds the normal stress σn, and the upper frame moves
along x at a constant speed (yade_scripts/interface_shear.py).  The interface carries, per
metre of thickness,

    N = F·n,  S = −F·t   (bagmodel.interfaces.resolve, the plane at the bags' mean axis),

F being the resultant force the lower bag exerts on the upper one through every contact
between them (fabric on fabric, and a disc of one bag on the other's fabric, where the
outlines interleave).  It mobilises

    τ/σn = S/N,    φ_i = atan(S/N)

(forces over the same contact length, so no area enters); S is the resistance, positive
against the drive.  The test reports the peak of
the running mean of S/N over the slip (the project's strength window, bagmodel.strength)
and its mean over the last SLIDING_WINDOW of the imposed displacement (the sliding, or
residual, φ_i), and how much of N goes through fabric on fabric.

Plain numpy.  Index: COLUMNS, shear_speed, target_displacement, folder_name, friction_angles.
"""
from __future__ import annotations

import math

import numpy as np

from .strength import running_mean

# series.csv of an interface shear run, in this order (SI units named in the keys)
COLUMNS = ("step", "time_s", "displacement_m", "slip_m", "normal_kN_per_m", "shear_kN_per_m",
           "normal_fabric_kN_per_m", "tau_over_sigma_n", "sigma_n_kPa", "sigma_n_wall_kPa",
           "push_kN_per_m", "hold_kN_per_m", "T_mean_N_per_m", "broken_links", "unbalanced_force", "inertial_number")

# the imposed displacement, as a fraction of the bag width B: past the peak and into sliding
DISPLACEMENT_FRACTION = 0.1
# the sliding φ_i: the mean of S/N over this last fraction of the imposed displacement
SLIDING_WINDOW = 0.5
# the peak: running mean of S/N over this much slip (m per m of bag width B), as the
# strength's window over axial strain (bagmodel.strength.STRAIN_WINDOW)
PEAK_WINDOW_FRACTION = 0.01


def shear_speed(axial_strain_rate_per_s, bag_height_m):
    """The upper bag's imposed speed (m/s): the preset's axial strain rate over the height
    of the two bags, v = ε̇ · 2H, as the biaxial test's top wall moves at ε̇ · h0."""
    return float(axial_strain_rate_per_s) * 2.0 * float(bag_height_m)


def target_displacement(bag_width_m):
    """The imposed displacement at which the test ends (m): DISPLACEMENT_FRACTION · B."""
    return DISPLACEMENT_FRACTION * float(bag_width_m)


def folder_name(sigma_n_kPa, seed):
    """interface_s<σn>_seed<N> (σn in kPa, written as bagmodel.cases writes numbers)."""
    from .cases import _num
    return f"interface_s{_num(sigma_n_kPa)}_seed{int(seed)}"


def friction_angles(slip_m, shear, normal, bag_width_m, displacement_m=None):
    """The interface's mobilised friction, from a run's records.

    slip_m : (n,) slip of the upper bag on the lower (m, non-decreasing in a run that
    slides; the running mean needs it so: it is made non-decreasing by its running maximum);
    shear, normal : (n,) S and N (any one unit);  bag_width_m : B (m);
    displacement_m : (n,) the imposed displacement (m), for the sliding window (default: slip).

    Returns dict(phi_i_peak_deg = atan of the largest running mean of S/N over
    PEAK_WINDOW_FRACTION · B of slip, tau_over_sigma_n_peak, slip_at_peak_m,
    phi_i_sliding_deg = atan of the mean S/N over the last SLIDING_WINDOW of the imposed
    displacement, tau_over_sigma_n_sliding, n_records).  Records with N ≤ 0 are left out.
    Raises ValueError on arrays of different lengths or no record with N > 0."""
    s = np.asarray(slip_m, float)
    S = np.asarray(shear, float)
    N = np.asarray(normal, float)
    d = s if displacement_m is None else np.asarray(displacement_m, float)
    if not (s.shape == S.shape == N.shape == d.shape):
        raise ValueError(f"slip, shear, normal and displacement differ in length "
                         f"({s.size}, {S.size}, {N.size}, {d.size})")
    ok = N > 0.0
    if not ok.any():
        raise ValueError("no record with a compressive normal force")
    s, S, N, d = s[ok], S[ok], N[ok], d[ok]
    ratio = S / N
    mono = np.maximum.accumulate(s)
    smooth = running_mean(mono, ratio, PEAK_WINDOW_FRACTION * float(bag_width_m))
    i = int(np.argmax(smooth))
    late = d >= d.min() + (1.0 - SLIDING_WINDOW) * (d.max() - d.min())
    sliding = float(ratio[late].mean())
    return dict(phi_i_peak_deg=math.degrees(math.atan(smooth[i])), tau_over_sigma_n_peak=float(smooth[i]),
                slip_at_peak_m=float(s[i]), phi_i_sliding_deg=math.degrees(math.atan(sliding)),
                tau_over_sigma_n_sliding=sliding, n_records=int(ratio.size))
