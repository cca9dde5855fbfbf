"""Mohr–Coulomb strength envelopes from biaxial test results.

Units: stresses and cohesions in Pa throughout (convert kPa tables before
calling), angles in degrees, compression positive.

The envelope is fitted in principal-stress form, as in the paper (§2 and
Fig. 9):

    sigma1f = K_p sigma3 + 2 c sqrt(K_p),   K_p = (1 + sin phi)/(1 - sin phi),

i.e. a straight line sigma1f = a sigma3 + b with slope a = K_p and intercept
b = 2c sqrt(K_p), fitted by ordinary least squares.  Standard errors of c and
phi are propagated from the OLS covariance of (a, b) by the delta method
(first-order Taylor expansion), so they are accurate when the relative
uncertainty of the slope is small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EnvelopeFit", "fit_envelope", "mohr_circle", "envelope_line",
           "envelope_in_pq"]


@dataclass(frozen=True)
class EnvelopeFit:
    """Result of :func:`fit_envelope` (stresses in Pa, angles in degrees).

    c_Pa, c_stderr_Pa   : cohesion and its standard error
    phi_deg             : friction angle (fitted, or the fixed value)
    phi_stderr_deg      : its standard error (0.0 when phi is fixed)
    n                   : number of (sigma3, sigma1f) pairs
    residual_std_Pa     : residual standard deviation of sigma1f,
                          sqrt(RSS / (n - p)) with p = 2 (phi free) or 1 (fixed);
                          NaN when there are no degrees of freedom
    phi_fixed           : True when phi was held at a given value
    """

    c_Pa: float
    c_stderr_Pa: float
    phi_deg: float
    phi_stderr_deg: float
    n: int
    residual_std_Pa: float
    phi_fixed: bool

    @property
    def K_p(self) -> float:
        """Passive coefficient (1 + sin phi)/(1 - sin phi) of the fit."""
        s = math.sin(math.radians(self.phi_deg))
        return (1.0 + s) / (1.0 - s)

    def sigma1(self, sigma3):
        """Envelope sigma1f at ``sigma3`` (Pa): K_p sigma3 + 2c sqrt(K_p)."""
        kp = self.K_p
        return kp * np.asarray(sigma3, dtype=float) + 2.0 * self.c_Pa * math.sqrt(kp)


def _as_finite_1d(name, x):
    try:
        arr = np.atleast_1d(np.asarray(x, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of numbers, got {x!r}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ValueError(f"{name}[{i}]={arr[i]!r} is not a finite number")
    return arr


def fit_envelope(sigma3, sigma1f, phi_deg=None):
    """Fit the Mohr–Coulomb envelope sigma1f = K_p sigma3 + 2c sqrt(K_p) (Pa).

    sigma3, sigma1f : confining stresses and major principal stresses at
        failure, Pa, one pair per test.
    phi_deg : None to fit phi and c together (OLS on slope and intercept);
        a friction angle in (0, 90) degrees to hold phi fixed (the paper fixes
        phi = 24 deg) and fit only c.

    phi free: the OLS covariance s^2 (X^T X)^-1, s^2 = RSS/(n - 2), is
    propagated to c = b/(2 sqrt(a)) and phi = asin((a - 1)/(a + 1)) by the
    delta method.  With n = 2 the line is determined exactly and the standard
    errors are NaN.

    phi fixed: b = mean(sigma1f - K_p sigma3), c = b/(2 sqrt(K_p)),
    se(c) = s/(2 sqrt(K_p n)) with s^2 = RSS/(n - 1); phi_stderr_deg = 0.
    With n = 1, c is determined but its standard error (and residual_std_Pa)
    is NaN.

    Raises ValueError for: mismatched lengths, NaN/inf, fewer than two pairs
    (phi free) or none (phi fixed), all sigma3 equal (phi free), a fitted
    slope <= 1 (no valid phi), any sigma1f < sigma3, phi_deg outside (0, 90).
    Returns an :class:`EnvelopeFit`.
    """
    x = _as_finite_1d("sigma3", sigma3)
    y = _as_finite_1d("sigma1f", sigma1f)
    if x.size != y.size:
        raise ValueError(f"sigma3 and sigma1f have different lengths ({x.size} and {y.size})")
    n = int(x.size)
    below = y < x
    if np.any(below):
        i = int(np.argmax(below))
        raise ValueError(f"sigma1f[{i}]={y[i]!r} Pa is below sigma3[{i}]={x[i]!r} Pa; "
                         "sigma1f must be >= sigma3")

    if phi_deg is not None:
        phi = float(phi_deg)
        if not (math.isfinite(phi) and 0.0 < phi < 90.0):
            raise ValueError(f"phi_deg={phi!r} is outside the accepted range (0, 90) degrees")
        if n < 1:
            raise ValueError("need at least one (sigma3, sigma1f) pair with phi fixed, got 0")
        s = math.sin(math.radians(phi))
        kp = (1.0 + s) / (1.0 - s)
        r = y - kp * x
        b = float(np.mean(r))
        c = b / (2.0 * math.sqrt(kp))
        if n > 1:
            res_std = float(np.sqrt(np.sum((r - b) ** 2) / (n - 1)))
            c_se = res_std / math.sqrt(n) / (2.0 * math.sqrt(kp))
        else:
            res_std = c_se = math.nan
        return EnvelopeFit(c_Pa=c, c_stderr_Pa=c_se, phi_deg=phi, phi_stderr_deg=0.0,
                           n=n, residual_std_Pa=res_std, phi_fixed=True)

    if n < 2:
        raise ValueError(f"need at least two (sigma3, sigma1f) pairs to fit phi and c, got {n}")
    xm = float(np.mean(x))
    sxx = float(np.sum((x - xm) ** 2))
    if sxx <= (1e-12 * max(1.0, abs(xm))) ** 2 * n:
        raise ValueError(f"all sigma3 are equal ({xm!r} Pa): phi cannot be fitted; "
                         "give phi_deg to fix it")
    ym = float(np.mean(y))
    a = float(np.sum((x - xm) * (y - ym)) / sxx)
    b = ym - a * xm
    if not a > 1.0:
        raise ValueError(f"fitted slope K_p={a!r} is <= 1: no valid friction angle")
    dof = n - 2
    rss = float(np.sum((y - (a * x + b)) ** 2))
    if dof > 0:
        s2 = rss / dof
        var_a = s2 / sxx
        var_b = s2 * (1.0 / n + xm * xm / sxx)
        cov_ab = -s2 * xm / sxx
        res_std = math.sqrt(s2)
    else:
        var_a = var_b = cov_ab = res_std = math.nan

    sa = math.sqrt(a)
    c = b / (2.0 * sa)
    phi = math.degrees(math.asin((a - 1.0) / (a + 1.0)))
    # delta method: gradients of c(a, b) and phi(a)
    dc_da = -b / (4.0 * a * sa)
    dc_db = 1.0 / (2.0 * sa)
    dphi_da = 1.0 / ((a + 1.0) * sa)            # radians per unit slope
    var_c = dc_da ** 2 * var_a + 2.0 * dc_da * dc_db * cov_ab + dc_db ** 2 * var_b
    c_se = math.sqrt(max(var_c, 0.0)) if math.isfinite(var_c) else math.nan
    phi_se = math.degrees(abs(dphi_da) * math.sqrt(var_a)) if math.isfinite(var_a) else math.nan
    return EnvelopeFit(c_Pa=c, c_stderr_Pa=c_se, phi_deg=phi, phi_stderr_deg=phi_se,
                       n=n, residual_std_Pa=res_std, phi_fixed=False)


def envelope_c_phi(sigma3, sigma1f, phi_deg=None):
    """(c in Pa, phi in degrees) of :func:`fit_envelope`, the same numbers to the last bit, or
    None where :func:`fit_envelope` raises: the fit without its standard errors and its
    messages, for the many refits of a bootstrap.  Equation as :func:`fit_envelope`:
    sigma1f = K_p sigma3 + 2c sqrt(K_p), Pa.  ``sigma3``, ``sigma1f``: float arrays."""
    try:
        x, y = np.atleast_1d(np.asarray(sigma3, dtype=float)), np.atleast_1d(np.asarray(sigma1f, dtype=float))
    except (TypeError, ValueError):
        return None
    n = int(x.size)
    if x.ndim != 1 or y.shape != x.shape or not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))) \
            or np.any(y < x):
        return None
    if phi_deg is not None:
        phi = float(phi_deg)
        if n < 1 or not (math.isfinite(phi) and 0.0 < phi < 90.0):
            return None
        s = math.sin(math.radians(phi))
        kp = (1.0 + s) / (1.0 - s)
        return float(np.mean(y - kp * x)) / (2.0 * math.sqrt(kp)), phi
    if n < 2:
        return None
    xm = float(np.mean(x))
    sxx = float(np.sum((x - xm) ** 2))
    if sxx <= (1e-12 * max(1.0, abs(xm))) ** 2 * n:
        return None
    ym = float(np.mean(y))
    a = float(np.sum((x - xm) * (y - ym)) / sxx)
    if not a > 1.0:
        return None
    b = ym - a * xm
    return b / (2.0 * math.sqrt(a)), math.degrees(math.asin((a - 1.0) / (a + 1.0)))


def mohr_circle(sigma3, sigma1, n=181):
    """Points of the Mohr circle of a 2D stress state (Pa), upper half, for plotting.

    Runs from (sigma3, 0) to (sigma1, 0) through the top point
    ((sigma1 + sigma3)/2, (sigma1 - sigma3)/2).
    Returns (sigma_n, tau), two arrays of length n >= 2, Pa.
    """
    s3 = float(sigma3)
    s1 = float(sigma1)
    if not (math.isfinite(s3) and math.isfinite(s1)):
        raise ValueError(f"sigma3={s3!r}, sigma1={s1!r}: both must be finite")
    n = int(n)
    if n < 2:
        raise ValueError(f"n={n} must be >= 2")
    centre, radius = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
    theta = np.linspace(0.0, math.pi, n)
    sig = centre - radius * np.cos(theta)
    tau = np.abs(radius) * np.sin(theta)
    sig[0], sig[-1] = s3, s1
    tau[0] = tau[-1] = 0.0
    return sig, tau


def envelope_line(c_Pa, phi_deg, sigma_max, sigma_min=0.0, n=2):
    """Mohr–Coulomb line tau = c + sigma tan(phi) on [sigma_min, sigma_max] (Pa), for plotting.

    Returns (sigma, tau), arrays of length n >= 2, Pa.
    """
    c, phi = float(c_Pa), float(phi_deg)
    if not (math.isfinite(c) and math.isfinite(phi) and 0.0 <= phi < 90.0):
        raise ValueError(f"c_Pa={c!r}, phi_deg={phi!r}: need finite c and phi in [0, 90) degrees")
    sig = np.linspace(float(sigma_min), float(sigma_max), max(int(n), 2))
    return sig, c + sig * math.tan(math.radians(phi))


def envelope_in_pq(c_Pa, phi_deg, p):
    """The Mohr–Coulomb envelope in the (p, q) plane (Pa): q = p sin(phi) + c cos(phi).

    p = (sigma1 + sigma3)/2 and q = (sigma1 - sigma3)/2.  Returns q (Pa).
    """
    phi = math.radians(float(phi_deg))
    return np.asarray(p, dtype=float) * math.sin(phi) + float(c_Pa) * math.cos(phi)
