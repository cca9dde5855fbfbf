"""Closed-form strength theory of soilbags under inclined loads (paper §2–3).

All quantities are SI and two-dimensional, per metre of out-of-plane thickness:

* stresses and cohesions in Pa (compression positive),
* the bag tension ``T`` (and ``T_v``) in N per metre of thickness (N/m),
  so that ``T/B`` and ``T/H`` are stresses in Pa,
* the bag width ``B`` and height ``H`` in m, ``m = B/H``,
* angles (``delta_deg``, ``phi_deg``) in degrees.

``delta`` is the angle between the major principal stress sigma_1 and the short
axis of the bag; ``phi`` is the friction angle of the wrapped soil (the paper's
phi_s) and ``c_s`` its cohesion.

Equations, with the paper's numbers:

* Eq. (1)  sigma_01 = 2T/B, sigma_03 = 2T/H
* Eq. (3)  c_T(0) = T/(B sqrt(K_p)) (m K_p - 1)
* Eq. (4)  c_T = c_T(0) cos 2delta (delta <= 45 deg), 0 beyond  (empirical)
* Eq. (9)  stress of the wrapped soil = external stress + bag stress rotated by delta
* Eq. (11) exact failure condition (Mohr–Coulomb, Eq. 10, applied to Eq. 9)
* Eq. (12) Eq. (11) as a hyperbola in the (p, q) plane
* Eq. (13) its asymptote, q = p sin phi + (m+1)(T/B) sin phi + c_s cos phi
  + (m-1)(T/B) cos 2delta
* Eq. (14) c_T = (m+1)(T/B) tan phi + (m-1)(T/B) cos 2delta / cos phi
* Eq. (16) Eq. (14) with T = lambda T_v (Eq. 15)
* Eq. (17) Eq. (16) at delta = 0 (identical to Eq. 3)
* Eq. (18) lambda = cos 2delta (0 beyond 45 deg, as in Eq. 4)
* Eq. (19) Eq. (16) with Eq. (18)

Here p = (sigma_1 + sigma_3)/2 and q = (sigma_1 - sigma_3)/2 are the external
mean stress and half deviator.

Every public function validates its inputs through :func:`_check` and raises
``ValueError`` with a one-line message naming the parameter, its value and the
accepted range.  Functions accept scalars or numpy arrays (broadcast together);
a scalar result is returned as a Python ``float``.

Command line::

    python3 -m bagmodel.theory --delta 30 --Tv 6400 --B 0.4 --H 0.1 --phi 24 [--cs 0]
"""

from __future__ import annotations

import math
import sys

import numpy as np

from .cli import OneLineParser

__all__ = [
    "passive_coefficient",
    "additional_stresses",
    "apparent_cohesion_vertical",
    "apparent_cohesion_empirical",
    "failure_condition_residual",
    "hyperbola_residual",
    "asymptote_q",
    "apparent_cohesion",
    "reduction_factor",
    "apparent_cohesion_lambda",
    "apparent_cohesion_vertical_eq17",
    "apparent_cohesion_inclined",
    "failure_sigma1",
    "wrapped_soil_stress",
    "slip_deviator",
    "nonpersistent_plane",
    "stack_failure_sigma1",
    "governing_mechanism_closed_form",
]

_INF = math.inf

# Accepted ranges: name -> (low, high, low_open, high_open, unit).
_RANGES = {
    "phi_deg": (0.0, 90.0, True, True, "degrees"),
    "delta_deg": (0.0, 90.0, False, False, "degrees"),
    "B": (0.0, _INF, True, True, "m"),
    "H": (0.0, _INF, True, True, "m"),
    "T": (0.0, _INF, False, True, "N/m"),
    "T_v": (0.0, _INF, False, True, "N/m"),
    "c_s": (0.0, _INF, False, True, "Pa"),
    "lam": (0.0, _INF, False, True, "(-)"),
    "sigma1": (-_INF, _INF, True, True, "Pa"),
    "sigma3": (-_INF, _INF, True, True, "Pa"),
    "p": (-_INF, _INF, True, True, "Pa"),
    "axis_deg": (-180.0, 180.0, False, False, "degrees"),
}


def _fmt_bound(x):
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:g}"


def _range_text(lo, hi, lo_open, hi_open, unit):
    return (("(" if lo_open else "[") + _fmt_bound(lo) + ", " + _fmt_bound(hi)
            + (")" if hi_open else "]") + " " + unit)


def _check(name, value, rng=None):
    """Validate one input and return it as float (scalar) or float array.

    ``rng`` overrides the default range of ``name`` from ``_RANGES``.  NaN and
    infinities are always rejected.  The message names the parameter, the
    first offending value and the accepted range.
    """
    lo, hi, lo_open, hi_open, unit = rng if rng is not None else _RANGES[name]
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a number") from None
    bad = ~np.isfinite(arr)
    bad |= (arr <= lo) if lo_open else (arr < lo)
    bad |= (arr >= hi) if hi_open else (arr > hi)
    if np.any(bad):
        v = float(arr.flat[int(np.argmax(bad.ravel()))])
        raise ValueError(f"{name}={v!r} is outside the accepted range "
                         f"{_range_text(lo, hi, lo_open, hi_open, unit)}")
    return float(arr) if arr.ndim == 0 else arr


def _out(x):
    """Return 0-d results as Python floats, arrays unchanged."""
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


def _geometry(T, B, H):
    """Return (T/H + T/B, T/H - T/B) in Pa: the mean and deviatoric parts of Eq. (1)."""
    return T / H + T / B, T / H - T / B


def _cos2d(delta_deg):
    return np.cos(np.radians(2.0 * np.asarray(delta_deg, dtype=float)))


# --------------------------------------------------------------------------
# Section 2: delta = 0
# --------------------------------------------------------------------------

def passive_coefficient(phi_deg):
    """Passive earth-pressure coefficient K_p = (1 + sin phi)/(1 - sin phi) (text under Eq. 2).

    phi_deg : friction angle of the wrapped soil, degrees, in (0, 90).
    Returns K_p (dimensionless, > 1).
    """
    phi = np.radians(_check("phi_deg", phi_deg))
    s = np.sin(phi)
    return _out((1.0 + s) / (1.0 - s))


def additional_stresses(T, B, H):
    """Additional stresses produced by the bag tension, Eq. (1).

    sigma_01 = 2T/B (along the bag's short axis, i.e. normal to the width B),
    sigma_03 = 2T/H (along the long axis).

    T : bag tension, N/m (>= 0);  B, H : bag width and height, m (> 0).
    Returns (sigma_01, sigma_03) in Pa.
    """
    T = _check("T", T)
    B = _check("B", B)
    H = _check("H", H)
    return _out(2.0 * T / B), _out(2.0 * T / H)


def apparent_cohesion_vertical(T, B, H, phi_deg):
    """Apparent cohesion at delta = 0, Eq. (3): c_T = T/(B sqrt(K_p)) (m K_p - 1), m = B/H.

    T : bag tension, N/m;  B, H : m;  phi_deg : degrees in (0, 90).
    Returns c_T in Pa.
    """
    T = _check("T", T)
    B = _check("B", B)
    H = _check("H", H)
    kp = np.asarray(passive_coefficient(phi_deg))
    return _out(T / (B * np.sqrt(kp)) * (B / H * kp - 1.0))


def apparent_cohesion_empirical(delta_deg, T, B, H, phi_deg):
    """Empirical apparent cohesion under inclined loads, Eq. (4) (Matsuoka and Liu, 2006).

    c_T(delta) = c_T(0) cos 2delta for 0 <= delta <= 45 deg, 0 for 45 < delta <= 90 deg,
    with c_T(0) from Eq. (3) evaluated with T = T_v, the tension at delta = 0.

    delta_deg : degrees in [0, 90];  T : T_v, N/m;  B, H : m;  phi_deg : degrees.
    Returns c_T in Pa.
    """
    lam = np.asarray(reduction_factor(delta_deg))
    return _out(lam * np.asarray(apparent_cohesion_vertical(T, B, H, phi_deg)))


# --------------------------------------------------------------------------
# Section 3: exact failure condition and its approximations
# --------------------------------------------------------------------------

def _soil_params(delta_deg, T, B, H, phi_deg, c_s):
    delta = _check("delta_deg", delta_deg)
    T = _check("T", T)
    B = _check("B", B)
    H = _check("H", H)
    phi = np.radians(_check("phi_deg", phi_deg))
    c_s = _check("c_s", c_s)
    return delta, T, B, H, phi, c_s


def failure_condition_residual(sigma1, sigma3, delta_deg, T, B, H, phi_deg, c_s=0.0):
    """Exact failure condition, Eq. (11): returns LHS - RHS in Pa^2.

    LHS = q^2 - 2q D cos 2delta + D^2 (the squared Mohr radius of the wrapped
    soil's stress, Eq. 9), RHS = [(p + T/H + T/B) sin phi + c_s cos phi]^2, with
    q = (sigma1 - sigma3)/2, p = (sigma1 + sigma3)/2, D = T/H - T/B.

    Negative: safe; zero: on the failure surface; positive: beyond failure --
    provided the bracket of the RHS is >= 0.  Because the RHS is a square, the
    residual also vanishes on the non-physical branch where the Mohr radius
    equals minus the Mohr–Coulomb strength; :func:`failure_sigma1` excludes it.

    sigma1, sigma3 : external principal stresses, Pa;  delta_deg : degrees in
    [0, 90];  T : N/m;  B, H : m;  phi_deg : degrees;  c_s : Pa (>= 0).
    """
    s1 = _check("sigma1", sigma1)
    s3 = _check("sigma3", sigma3)
    delta, T, B, H, phi, c_s = _soil_params(delta_deg, T, B, H, phi_deg, c_s)
    S, D = _geometry(T, B, H)
    q = 0.5 * (s1 - s3)
    p = 0.5 * (s1 + s3)
    lhs = q * q - 2.0 * q * D * _cos2d(delta) + D * D
    rhs = ((p + S) * np.sin(phi) + c_s * np.cos(phi)) ** 2
    return _out(lhs - rhs)


def hyperbola_residual(sigma1, sigma3, delta_deg, T, B, H, phi_deg, c_s=0.0):
    """Eq. (12), the hyperbolic standard form of Eq. (11): returns LHS - 1 (dimensionless).

    [p + T/H + T/B + c_s cot phi]^2 / (sin^2 2delta D^2 / sin^2 phi)
      - [q - D cos 2delta]^2 / (sin^2 2delta D^2) - 1,      D = T/H - T/B.

    Zero on the failure envelope (both branches of Eq. 11); positive inside
    the right-hand branch (safe states), negative outside.  Eq. (12) is
    undefined where its denominators vanish: at delta = 0 and delta = 90 deg
    (sin 2delta = 0; the hyperbola degenerates into the two straight lines of
    Eq. 13, which are then exact), for T = 0, and for a square bag B = H.
    These inputs raise ValueError; use :func:`failure_condition_residual`
    there.  delta = 45 deg is *not* degenerate: the hyperbola is then centred
    on q = 0.

    sigma1, sigma3 : Pa;  delta_deg : degrees in (0, 90);  T : N/m (> 0);
    B, H : m (B != H);  phi_deg : degrees;  c_s : Pa.
    """
    s1 = _check("sigma1", sigma1)
    s3 = _check("sigma3", sigma3)
    delta = _check("delta_deg", delta_deg,
                   (0.0, 90.0, True, True,
                    "degrees (Eq. 12 degenerates at 0 and 90 degrees)"))
    T = _check("T", T, (0.0, _INF, True, True, "N/m (Eq. 12 degenerates at T=0)"))
    B = _check("B", B)
    H = _check("H", H)
    phi = np.radians(_check("phi_deg", phi_deg))
    c_s = _check("c_s", c_s)
    if np.any(np.asarray(B) == np.asarray(H)):
        raise ValueError(f"H={float(np.max(H))!r} equals B: Eq. (12) degenerates "
                         "for a square bag (B = H); accepted: H != B")
    S, D = _geometry(T, B, H)
    q = 0.5 * (s1 - s3)
    p = 0.5 * (s1 + s3)
    c2 = _cos2d(delta)
    sin2 = 1.0 - c2 * c2
    P = p + S + c_s / np.tan(phi)
    out = (P * P * np.sin(phi) ** 2 - (q - D * c2) ** 2) / (sin2 * D * D) - 1.0
    return _out(out)


def asymptote_q(p, delta_deg, T, B, H, phi_deg, c_s=0.0):
    """Asymptote of the hyperbola, Eq. (13): (sigma1 - sigma3)/2 as a function of (sigma1 + sigma3)/2.

    q = p sin phi + (m+1)(T/B) sin phi + c_s cos phi + (m-1)(T/B) cos 2delta,  m = B/H.

    Exact (coincides with Eq. 11) at delta = 0; an upper bound of the exact
    envelope otherwise.

    p : external mean stress (sigma1 + sigma3)/2, Pa;  delta_deg : degrees in
    [0, 90];  T : N/m;  B, H : m;  phi_deg : degrees;  c_s : Pa.
    Returns q in Pa.
    """
    p = _check("p", p)
    delta, T, B, H, phi, c_s = _soil_params(delta_deg, T, B, H, phi_deg, c_s)
    m = B / H
    return _out(p * np.sin(phi) + (m + 1.0) * T / B * np.sin(phi)
                + c_s * np.cos(phi) + (m - 1.0) * T / B * _cos2d(delta))


def apparent_cohesion(delta_deg, T, B, H, phi_deg):
    """Apparent cohesion under inclined loads, Eq. (14), with T the tension at that delta.

    c_T = (m+1)(T/B) tan phi + (m-1)(T/B) cos 2delta / cos phi,  m = B/H.

    Defined for all delta in [0, 90] deg; for delta > 45 deg the second term is
    negative and c_T may become negative (Eq. 14 itself does not clip).

    delta_deg : degrees;  T : N/m;  B, H : m;  phi_deg : degrees.  Returns Pa.
    """
    delta = _check("delta_deg", delta_deg)
    T = _check("T", T)
    B = _check("B", B)
    H = _check("H", H)
    phi = np.radians(_check("phi_deg", phi_deg))
    m = B / H
    return _out((m + 1.0) * T / B * np.tan(phi)
                + (m - 1.0) * T / B * _cos2d(delta) / np.cos(phi))


def reduction_factor(delta_deg):
    """Reduction factor of the bag tension, Eq. (18): lambda = cos 2delta for delta <= 45 deg, 0 beyond.

    (The paper fits cos 2delta on 0–45 deg; as in Eq. 4, lambda = 0 beyond 45 deg.)

    delta_deg : degrees in [0, 90].  Returns lambda (dimensionless, in [0, 1]),
    exactly 0 at and beyond 45 deg.
    """
    delta = np.asarray(_check("delta_deg", delta_deg))
    return _out(np.where(delta < 45.0, _cos2d(delta), 0.0))


def apparent_cohesion_lambda(delta_deg, T_v, lam, B, H, phi_deg):
    """Apparent cohesion with a given reduction factor, Eq. (16): Eq. (14) with T = lambda T_v (Eq. 15).

    c_T = (m+1)(lambda T_v/B) tan phi + (m-1)(lambda T_v/B) cos 2delta / cos phi.

    delta_deg : degrees in [0, 90];  T_v : tension at delta = 0, N/m;
    lam : lambda >= 0 (the paper's range is [0, 1]; a measured ratio
    T(delta)/T(0) slightly above 1 is accepted);  B, H : m;  phi_deg : degrees.
    Returns Pa.
    """
    T_v = _check("T_v", T_v)
    lam = _check("lam", lam)
    return apparent_cohesion(delta_deg, np.asarray(lam) * np.asarray(T_v), B, H, phi_deg)


def apparent_cohesion_vertical_eq17(T_v, B, H, phi_deg):
    """Apparent cohesion at delta = 0 written as Eq. (17).

    c_T = (m+1)(T_v/B) tan phi + (m-1)(T_v/B) / cos phi; identical to Eq. (3).

    T_v : N/m;  B, H : m;  phi_deg : degrees.  Returns Pa.
    """
    T_v = _check("T_v", T_v)
    B = _check("B", B)
    H = _check("H", H)
    phi = np.radians(_check("phi_deg", phi_deg))
    m = B / H
    return _out((m + 1.0) * T_v / B * np.tan(phi) + (m - 1.0) * T_v / B / np.cos(phi))


def apparent_cohesion_inclined(delta_deg, T_v, B, H, phi_deg):
    """Apparent cohesion under inclined loads, Eq. (19): Eq. (16) with lambda from Eq. (18).

    c_T = (m+1)(T_v cos 2delta / B) tan phi + (m-1)(T_v/B) cos^2 2delta / cos phi
    for delta <= 45 deg; 0 for delta >= 45 deg (lambda = 0 there).

    delta_deg : degrees in [0, 90];  T_v : N/m;  B, H : m;  phi_deg : degrees.
    Returns Pa.
    """
    T_v = _check("T_v", T_v)
    lam = reduction_factor(delta_deg)
    return apparent_cohesion(delta_deg, np.asarray(lam) * np.asarray(T_v), B, H, phi_deg)


def wrapped_soil_stress(sigma1, sigma3, axis_deg, T, B, H):
    """Stress of the soil wrapped in the bag, Eq. (9): sigma_s = sigma + sigma_T (Eqs. 5–8).

    The external stress is sigma = diag(sigma3, sigma1) in (x, y), sigma1 along y; the bag's
    stress diag(2T/H, 2T/B) acts along its long axis xi and short axis eta (Eq. 7), and xi
    lies at ``axis_deg`` from x, counter-clockwise (the paper's delta for a bag turned that
    way; a bag that has rotated during the test has its current axis here).  So, with
    a = 2T/H and b = 2T/B (Eq. 8):

        sigma_s,xx = sigma3 + a cos^2 d + b sin^2 d
        sigma_s,yy = sigma1 + a sin^2 d + b cos^2 d
        sigma_s,xy = (a - b) sin d cos d

    sigma1, sigma3 : external principal stresses, Pa (compression positive);
    axis_deg : the long axis from x, degrees in [-180, 180];  T : N/m;  B, H : m.
    Returns (sigma_xx, sigma_yy, sigma_xy) in Pa.
    """
    s1, s3 = _check("sigma1", sigma1), _check("sigma3", sigma3)
    d = np.radians(_check("axis_deg", axis_deg))
    T, B, H = _check("T", T), _check("B", B), _check("H", H)
    a, b = 2.0 * T / H, 2.0 * T / B
    c, s = np.cos(d), np.sin(d)
    return (_out(s3 + a * c * c + b * s * s), _out(s1 + a * s * s + b * c * c), _out((a - b) * s * c))


def failure_sigma1(sigma3, delta_deg, T, B, H, phi_deg, c_s=0.0):
    """External major principal stress at failure: the largest sigma1 satisfying Eq. (11).

    With q = (sigma1 - sigma3)/2, D = T/H - T/B and
    A = (sigma3 + T/H + T/B) sin phi + c_s cos phi, Eq. (11) on its physical
    branch reads sqrt(q^2 - 2qD cos 2delta + D^2) = A + q sin phi (>= 0).
    Squaring gives the quadratic

        q^2 cos^2 phi - 2q (D cos 2delta + A sin phi) + (D^2 - A^2) = 0,

    whose larger root is taken (computed without cancellation) and
    sigma1 = sigma3 + 2q.  The left side is convex in q and grows faster
    than the right side in both directions, so the safe states form one
    interval between the two roots of the physical branch; the larger root is
    failure in compression along sigma1.  Valid for every delta in [0, 90] deg
    (including 0 and 45) and c_s >= 0; at delta = 0 it reduces to
    sigma1 = K_p sigma3 + 2 (c_T + c_s) sqrt(K_p) with c_T from Eq. (3).

    Returns NaN where no stress state on the path sigma3 = const is safe (no
    real root, or the root lies on the non-physical branch A + q sin phi < 0):
    the bag tension alone then exceeds the soil strength, e.g. at low sigma3
    for delta near 45 deg.  A result below sigma3 means that the isotropic
    state sigma1 = sigma3 already violates Eq. (11).

    sigma3 : external minor principal stress, Pa;  delta_deg : degrees in
    [0, 90];  T : N/m;  B, H : m;  phi_deg : degrees;  c_s : Pa.
    Returns sigma1 in Pa (float, or array when inputs are arrays).
    """
    s3 = _check("sigma3", sigma3)
    delta, T, B, H, phi, c_s = _soil_params(delta_deg, T, B, H, phi_deg, c_s)
    S, D = _geometry(T, B, H)
    sphi, cphi = np.sin(phi), np.cos(phi)
    c2 = _cos2d(delta)
    A = (s3 + S) * sphi + c_s * cphi
    a = cphi * cphi
    b = D * c2 + A * sphi                       # half the linear coefficient
    # discriminant/4 = b^2 - a (D^2 - A^2), rearranged to avoid cancellation
    disc = A * A + 2.0 * A * D * c2 * sphi + D * D * (c2 * c2 - a)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        # larger root: (b + r)/a; if b < 0 use the product of roots (D^2 - A^2)/a
        q = np.where(b >= 0.0, (b + r) / a, (D * D - A * A) / (b - r))
        strength = A + q * sphi
        scale = np.abs(A) + np.abs(D) + np.abs(q) * sphi
        ok = np.isfinite(q) & (strength >= -1e-12 * scale)
        s1 = np.where(ok, s3 + 2.0 * q, np.nan)
    return _out(s1)


# --------------------------------------------------------------------------
# Beyond the paper: the bag interfaces as a plane of weakness
# --------------------------------------------------------------------------
#
# The paper's assumption (ii) ignores slip between bags.  The interfaces of a
# stack inclined at delta form a plane whose normal lies at delta from sigma1
# (at delta = 0 the bags lie flat and the interfaces are normal to sigma1).
# phi_i and c_i are the friction angle and cohesion of that plane.

_RANGES.update({
    "phi_i_deg": (0.0, 90.0, False, True, "degrees"),
    "c_i": (0.0, _INF, False, True, "Pa"),
    "phi_fill_deg": (0.0, 90.0, False, True, "degrees"),
    "c_fill": (0.0, _INF, False, True, "Pa"),
    "persistence": (0.0, 1.0, False, False, "(-)"),
})


def slip_deviator(sigma3, delta_deg, phi_i_deg, c_i=0.0):
    """Deviator sigma1 - sigma3 at which the bag interfaces slip (Jaeger's single plane of weakness).

    On the plane whose normal lies at delta from sigma1, with p = (sigma1 + sigma3)/2
    and q = (sigma1 - sigma3)/2, sigma_n = p + q cos 2delta and tau = q sin 2delta.
    Slip needs tau = c_i + sigma_n tan phi_i; with p = sigma3 + q and
    1 + cos 2delta = sin 2delta cot delta this is linear in q:

        sigma1 - sigma3 = 2 (c_i + sigma3 tan phi_i) / ((1 - tan phi_i cot delta) sin 2delta)

    for phi_i < delta < 90 deg.  Returns +inf where slip is impossible: delta <= phi_i
    (the denominator is <= 0) and delta = 90 deg (the plane carries no shear).  For
    c_i = 0 the least sigma1/sigma3 is (1 + sin phi_i)/(1 - sin phi_i), at
    delta = 45 + phi_i/2 deg.  A negative result means the isotropic state already
    lies beyond the slip line (sigma3 < -c_i cot phi_i).

    sigma3 : external minor principal stress, Pa;  delta_deg : degrees in [0, 90];
    phi_i_deg : interface friction angle, degrees in [0, 90);  c_i : interface
    cohesion, Pa (>= 0).  Returns sigma1 - sigma3 in Pa.
    """
    s3 = _check("sigma3", sigma3)
    delta = np.asarray(_check("delta_deg", delta_deg))
    phi_i = np.asarray(_check("phi_i_deg", phi_i_deg))
    c_i = _check("c_i", c_i)
    d, f = np.radians(delta), np.radians(phi_i)
    tf = np.tan(f)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = (1.0 - tf / np.tan(d)) * np.sin(2.0 * d)
        dev = 2.0 * (c_i + s3 * tf) / denom
    possible = (delta > phi_i) & (delta < 90.0) & (denom > 0.0)
    return _out(np.where(possible, dev, _INF))


def nonpersistent_plane(phi_i_deg, phi_fill_deg, persistence, c_i=0.0, c_fill=0.0):
    """Strength of a plane that is interface over a fraction k of its length and fill elsewhere.

    Jennings' criterion for a non-persistent joint: where the bag interfaces end inside the
    specimen, a plane through them runs on through the fill to the walls, and sliding on it
    mobilises the interface over the interface's share k of its length (the persistence) and
    the fill over the rest.  With both parts at failure at the same sigma_n,

        tau = k (c_i + sigma_n tan phi_i) + (1 - k) (c_fill + sigma_n tan phi_fill),

    a plane of weakness with

        c_eff = k c_i + (1 - k) c_fill,   tan phi_eff = k tan phi_i + (1 - k) tan phi_fill,

    to be used in :func:`slip_deviator` (docs/model.md, "Where the closed form holds").
    k = 1 is the through-going plane (phi_eff = phi_i); k = 0 is the fill alone.

    phi_i_deg, phi_fill_deg : degrees in [0, 90);  persistence : k in [0, 1];
    c_i, c_fill : Pa (>= 0).  Returns (c_eff in Pa, phi_eff in degrees).
    """
    phi_i = np.radians(_check("phi_i_deg", phi_i_deg))
    phi_f = np.radians(_check("phi_fill_deg", phi_fill_deg))
    k = _check("persistence", persistence)
    c_i, c_f = _check("c_i", c_i), _check("c_fill", c_fill)
    c_eff = k * c_i + (1.0 - k) * c_f
    phi_eff = np.degrees(np.arctan(k * np.tan(phi_i) + (1.0 - k) * np.tan(phi_f)))
    return _out(c_eff), _out(phi_eff)


def stack_failure_sigma1(sigma3, delta_deg, T, B, H, phi_deg, phi_i_deg, c_s=0.0, c_i=0.0):
    """Closed-form strength of the stack: sigma1 at failure = min(Eq. 11, interface slip).

    sigma1_f = min( failure_sigma1(sigma3, delta, T, B, H, phi, c_s),
                    sigma3 + slip_deviator(sigma3, delta, phi_i, c_i) ),

    the lesser of the wrapped soil's failure (:func:`failure_sigma1`, Eq. 11) and
    slip on the bag interfaces (:func:`slip_deviator`).  NaN where Eq. (11) has no
    safe state (the wrapped soil fails whatever the interfaces do).

    sigma3 : Pa;  delta_deg : degrees in [0, 90];  T : N/m;  B, H : m;
    phi_deg : wrapped soil, degrees in (0, 90);  phi_i_deg : interfaces, degrees
    in [0, 90);  c_s, c_i : Pa (>= 0).  Returns sigma1 in Pa.
    """
    soil = np.asarray(failure_sigma1(sigma3, delta_deg, T, B, H, phi_deg, c_s))
    slip = np.asarray(sigma3) + np.asarray(slip_deviator(sigma3, delta_deg, phi_i_deg, c_i))
    return _out(np.minimum(soil, slip))


def governing_mechanism_closed_form(sigma3, delta_deg, T, B, H, phi_deg, phi_i_deg,
                                    c_s=0.0, c_i=0.0):
    """Which mechanism gives :func:`stack_failure_sigma1`: "wrapped_soil" or "interface_slip".

    "interface_slip" where sigma3 + slip_deviator < failure_sigma1 (Eq. 11);
    "wrapped_soil" otherwise, ties and a NaN Eq. (11) (no safe state) included.

    Scalar inputs only (units as in :func:`stack_failure_sigma1`).  Returns a str.
    """
    args = dict(sigma3=sigma3, delta_deg=delta_deg, T=T, B=B, H=H, phi_deg=phi_deg,
                phi_i_deg=phi_i_deg, c_s=c_s, c_i=c_i)
    for name, value in args.items():
        if np.ndim(value) != 0:
            raise ValueError(f"{name} has shape {np.shape(value)}: "
                             "governing_mechanism_closed_form takes scalars only")
    soil = failure_sigma1(sigma3, delta_deg, T, B, H, phi_deg, c_s)
    slip = _check("sigma3", sigma3) + slip_deviator(sigma3, delta_deg, phi_i_deg, c_i)
    return "interface_slip" if slip < soil else "wrapped_soil"


# --------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------

def _build_parser():
    p = OneLineParser(
        prog="python3 -m bagmodel.theory", error_prefix="error: ",
        description="Apparent cohesion of a soilbag under inclined loads "
                    "(Eqs. 4, 14, 18, 19). SI inputs; cohesions printed in kPa.")
    p.add_argument("--delta", type=float, required=True,
                   help="inclination delta of the bag, degrees in [0, 90]")
    p.add_argument("--Tv", type=float, required=True,
                   help="bag tension at delta = 0, N per metre of thickness")
    p.add_argument("--B", type=float, default=0.4, help="bag width, m (default 0.4)")
    p.add_argument("--H", type=float, default=0.1, help="bag height, m (default 0.1)")
    p.add_argument("--phi", type=float, default=24.0,
                   help="friction angle of the wrapped soil, degrees (default 24)")
    p.add_argument("--cs", type=float, default=0.0,
                   help="cohesion of the wrapped soil, kPa (default 0)")
    p.add_argument("--sigma3", type=float, default=None,
                   help="optional confining stress, kPa: also print sigma1 at "
                        "failure by Eq. (11) and by the asymptote Eq. (13)")
    return p


def _report(args):
    d, Tv, B, H, phi = args.delta, args.Tv, args.B, args.H, args.phi
    # validate up front so that errors name the command-line options
    cs = _check("--cs", args.cs, (0.0, _INF, False, True, "kPa")) * 1e3
    _check("--delta", d, _RANGES["delta_deg"])
    _check("--Tv", Tv, _RANGES["T_v"])
    _check("--B", B, _RANGES["B"])
    _check("--H", H, _RANGES["H"])
    _check("--phi", phi, _RANGES["phi_deg"])
    kp = passive_coefficient(phi)
    lam = reduction_factor(d)
    T = lam * Tv
    c14 = apparent_cohesion(d, T, B, H, phi)
    c19 = apparent_cohesion_inclined(d, Tv, B, H, phi)
    c4 = apparent_cohesion_empirical(d, Tv, B, H, phi)
    lines = [
        f"inputs: delta = {d:g} deg, T_v = {Tv:g} N/m, B = {B:g} m, H = {H:g} m, "
        f"phi = {phi:g} deg, c_s = {cs / 1e3:g} kPa",
        f"K_p                                = {kp:.4f} (-)",
        f"m = B/H                            = {B / H:.4f} (-)",
        f"lambda = cos 2delta (Eq. 18)       = {lam:.4f} (-)",
        f"T = lambda*T_v (Eq. 15)            = {T:.2f} N/m",
        f"c_T Eq. (14) with T = lambda*T_v   = {c14 / 1e3:.3f} kPa",
        f"c_T Eq. (19)                       = {c19 / 1e3:.3f} kPa",
        f"c_T Eq. (4) (empirical)            = {c4 / 1e3:.3f} kPa",
    ]
    if cs > 0.0:
        lines.append(f"c_s + c_T Eq. (19)                 = {(cs + c19) / 1e3:.3f} kPa")
    if args.sigma3 is not None:
        s3 = _check("--sigma3", args.sigma3, (-_INF, _INF, True, True, "kPa")) * 1e3
        s1 = failure_sigma1(s3, d, T, B, H, phi, cs)
        # asymptote: q = p sin phi + k  with p = s3 + q  ->  q = (s3 sin phi + k)/(1 - sin phi)
        sphi = math.sin(math.radians(phi))
        k = asymptote_q(0.0, d, T, B, H, phi, cs)
        q_as = (s3 * sphi + k) / (1.0 - sphi)
        lines.append(f"sigma1 at failure, Eq. (11), T = lambda*T_v = {s1 / 1e3:.3f} kPa"
                     + ("  (no safe state)" if math.isnan(s1) else ""))
        lines.append(f"sigma1 at failure, Eq. (13), T = lambda*T_v = "
                     f"{(s3 + 2.0 * q_as) / 1e3:.3f} kPa")
    return "\n".join(lines)


def main(argv=None):
    parser = _build_parser()
    args = parser.parse_args(argv)
    try:
        text = _report(args)
    except ValueError as exc:
        parser.error(str(exc))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
