"""Control and measurement laws of the biaxial test, without YADE.

The YADE engines in ``bagmodel.yade_adapter`` read the scene's state (wall forces,
contact stiffnesses), call these functions and write back wall velocities; the laws
themselves are tested here on plain numbers (tests/test_control.py).

Index:

* :func:`servo_displacement` -- the PI wall servo's step (stress error to wall motion);
* :func:`wall_stiffness` -- the one-step stiffness a wall sees, dashpots included;
* :func:`ramp_velocity` -- the top wall's speed during its start-up ramp;
* :class:`ForceAverager` -- interval means of wall forces (records carry means, not snapshots);
* :func:`wall_stresses` -- σ1 and the two σ3 from mean wall forces.

Units: SI (Pa, N, m, s); forces and stiffnesses of a 2D scene of thickness t are
those of the t-thick slice.
"""
from __future__ import annotations

import math

ALPHA_P = 0.5      # proportional gain of the servo (fraction of the error closed per step)


def wall_stiffness(kn_cn, dt, kn_min):
    """K = Σ (k_n + c_n/dt) over the wall's real contacts, at least ``kn_min`` (N/m).

    kn_cn: iterable of (k_n in N/m, c_n in N s/m); dt in s.  The dashpot term is the
    one-step stiffness of a dashpot in an explicit scheme: a servo that ignores it
    chatters when c_n/dt is comparable to k_n."""
    k = 0.0
    for kn, cn in kn_cn:
        k += kn + cn / dt
    return max(k, kn_min)


def servo_displacement(stress, goal, length, thickness, stiffness, integral, alpha_i, cap,
                       alpha_p=ALPHA_P):
    """One step of the PI wall servo: (outward wall displacement d in m, new integral I in m).

    The stress error becomes the displacement that would cancel it at once,
    e = (σ − σ_goal)·A/K with A = length × thickness (m²) and K the wall stiffness
    (N/m, :func:`wall_stiffness`); then I ← clip(I + α_i e, ±cap) and
    d = clip(α_p e + I, ±cap), cap = v_max·dt.  The integral keeps the wall moving with a
    dilating specimen without a proportional servo's standing error.  For an elastic
    wall contact the loop z² − (2 − α_p − α_i) z + (1 − α_p) is stable (Jury) for
    0 < α_p < 2 and 0 < α_i < 4 − 2α_p, i.e. α_i < 3 at α_p = 0.5.

    Example: σ = 110 kPa against 100 kPa on 0.3 m × 1 m with K = 3e6 N/m gives
    e = 1e-3 m; with α_i = 0.01, I = 1e-5 m and d = 5.1e-4 m (if cap is larger).
    """
    e = (stress - goal) * length * thickness / stiffness
    i_new = integral + alpha_i * e
    i_new = min(max(i_new, -cap), cap)
    d = min(max(alpha_p * e + i_new, -cap), cap)
    return d, i_new


def ramp_velocity(velocity, steps, ramp_steps):
    """Speed (m/s) of the top wall after ``steps`` steps of a linear ramp to ``velocity`` over
    ``ramp_steps`` (full speed at once when ramp_steps ≤ 0).  A sudden start sends a
    stress wave through the specimen (the deviator of a smoke run swung to −30 kPa)."""
    f = min(1.0, steps / ramp_steps) if ramp_steps > 0 else 1.0
    return velocity * f


class ForceAverager:
    """Running sums of named forces, so that a record carries the mean over its interval.

    add(name, F) once per step for each name, then :meth:`take_mean` returns the means
    since the previous take (and resets), None when no step was added."""

    def __init__(self, names):
        self.names = tuple(names)
        self.sums = {n: 0.0 for n in self.names}
        self.n = 0

    def add(self, name, force):
        self.sums[name] += force

    def count_step(self):
        self.n += 1

    def take_mean(self):
        if self.n == 0:
            return None
        out = {k: v / self.n for k, v in self.sums.items()}
        self.sums = {n: 0.0 for n in self.names}
        self.n = 0
        return out

    def state(self):
        return {"sums": dict(self.sums), "n": self.n}

    def restore(self, st):
        self.sums = dict(st["sums"])
        self.n = int(st["n"])


def wall_stresses(forces, width, height, thickness, confined=True):
    """(σ1, σ3_left, σ3_right) in Pa from outward-positive wall forces (N), compression positive.

    σ1 = (F_top + F_bottom)/2 / (w t); σ3 = F_side / (h t); without side walls
    (unconfined) both σ3 are 0."""
    s1 = 0.5 * (forces["top"] + forces["bottom"]) / (width * thickness)
    if not confined:
        return s1, 0.0, 0.0
    return s1, forces["left"] / (height * thickness), forces["right"] / (height * thickness)


def inertial_number(strain_rate, d50, density, stress):
    """I = ε̇ d50 √(ρ/σ) (dimensionless): 1/s, m, kg/m³, Pa.  Quasi-static for I ≲ 1e-3."""
    return strain_rate * d50 * math.sqrt(density / stress)
