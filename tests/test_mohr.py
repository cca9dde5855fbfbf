"""Tests of analysis.mohr (Mohr–Coulomb envelope fits and plotting helpers). Pa throughout."""

import math

import numpy as np
import pytest
from scipy import stats

from analysis.mohr import EnvelopeFit, envelope_c_phi, envelope_in_pq, envelope_line, fit_envelope, mohr_circle


def kp_of(phi_deg):
    s = math.sin(math.radians(phi_deg))
    return (1 + s) / (1 - s)


def envelope(sigma3, c, phi_deg):
    kp = kp_of(phi_deg)
    return kp * np.asarray(sigma3, float) + 2 * c * math.sqrt(kp)


SIGMA3 = np.array([100e3, 200e3, 300e3])


# ---------------------------------------------------------------- exact data

@pytest.mark.parametrize("c,phi", [(88e3, 24.0), (5e3, 24.0), (0.0, 35.0), (250e3, 10.0)])
def test_exact_recovery(c, phi):
    fit = fit_envelope(SIGMA3, envelope(SIGMA3, c, phi))
    assert isinstance(fit, EnvelopeFit)
    assert fit.phi_deg == pytest.approx(phi, rel=1e-9)
    assert fit.c_Pa == pytest.approx(c, rel=1e-9, abs=1e-9 * 1e5)
    assert fit.n == 3 and not fit.phi_fixed
    assert fit.residual_std_Pa < 1e-9 * 1e5
    assert fit.c_stderr_Pa < 1e-6 and fit.phi_stderr_deg < 1e-9
    np.testing.assert_allclose(fit.sigma1(SIGMA3), envelope(SIGMA3, c, phi), rtol=1e-12)


def test_fixed_phi_recovers_c():
    fit = fit_envelope(SIGMA3, envelope(SIGMA3, 25e3, 24.0), phi_deg=24.0)
    assert fit.phi_fixed and fit.phi_deg == 24.0 and fit.phi_stderr_deg == 0.0
    assert fit.c_Pa == pytest.approx(25e3, rel=1e-9)
    assert fit.c_stderr_Pa < 1e-6


def test_fixed_phi_single_pair_has_nan_stderr():
    fit = fit_envelope([200e3], envelope([200e3], 40e3, 24.0), phi_deg=24.0)
    assert fit.c_Pa == pytest.approx(40e3, rel=1e-9)
    assert math.isnan(fit.c_stderr_Pa) and math.isnan(fit.residual_std_Pa)


def test_two_pairs_free_phi_exact_with_nan_stderr():
    s3 = SIGMA3[:2]
    fit = fit_envelope(s3, envelope(s3, 30e3, 30.0))
    assert fit.phi_deg == pytest.approx(30.0, rel=1e-9)
    assert fit.c_Pa == pytest.approx(30e3, rel=1e-9)
    assert math.isnan(fit.c_stderr_Pa) and math.isnan(fit.phi_stderr_deg)


# ---------------------------------------------------------------- noisy data

def test_stderr_matches_scipy_linregress():
    rng = np.random.default_rng(0)
    s3 = np.linspace(50e3, 500e3, 8)
    y = envelope(s3, 60e3, 28.0) + rng.normal(0, 5e3, s3.size)
    fit = fit_envelope(s3, y)
    lr = stats.linregress(s3, y)
    a, b = lr.slope, lr.intercept
    assert fit.phi_deg == pytest.approx(math.degrees(math.asin((a - 1) / (a + 1))), rel=1e-10)
    assert fit.c_Pa == pytest.approx(b / (2 * math.sqrt(a)), rel=1e-10)
    # phi depends on the slope only: se(phi) = |dphi/da| se(a)  (rtol 1e-9)
    assert fit.phi_stderr_deg == pytest.approx(
        math.degrees(lr.stderr / ((a + 1) * math.sqrt(a))), rel=1e-9)


def test_stderr_matches_monte_carlo_spread():
    # 400 seeds; the spread of the fitted c and phi must match the mean reported
    # standard error within 15 % (sampling error of a std over 400 draws ~ 3.5 %).
    # c large against the sigma3 range so that the slope-intercept covariance term
    # of the delta method matters (~30 % of se(c)) and is therefore tested.
    c_true, phi_true, noise = 150e3, 26.0, 4e3
    s3 = np.linspace(50e3, 300e3, 12)
    y0 = envelope(s3, c_true, phi_true)
    cs, ces, phis, phies, cfix, cfixes = [], [], [], [], [], []
    for seed in range(400):
        y = y0 + np.random.default_rng(seed).normal(0, noise, s3.size)
        f = fit_envelope(s3, y)
        cs.append(f.c_Pa); ces.append(f.c_stderr_Pa)
        phis.append(f.phi_deg); phies.append(f.phi_stderr_deg)
        g = fit_envelope(s3, y, phi_deg=phi_true)
        cfix.append(g.c_Pa); cfixes.append(g.c_stderr_Pa)
    for est, se in ((cs, ces), (phis, phies), (cfix, cfixes)):
        est, se = np.array(est), np.array(se)
        assert np.std(est, ddof=1) == pytest.approx(np.mean(se), rel=0.15)
    # unbiased to within 4 standard errors of the mean
    assert abs(np.mean(cs) - c_true) < 4 * np.std(cs) / math.sqrt(400)
    assert abs(np.mean(phis) - phi_true) < 4 * np.std(phis) / math.sqrt(400)
    assert abs(np.mean(cfix) - c_true) < 4 * np.std(cfix) / math.sqrt(400)


# ---------------------------------------------------------------- errors

@pytest.mark.parametrize("s3,s1,kw,pattern", [
    ([100e3], [400e3], {}, r"at least two"),
    ([], [], {"phi_deg": 24.0}, r"at least one"),
    ([100e3, 100e3, 100e3], [300e3, 310e3, 320e3], {}, r"all sigma3 are equal"),
    ([100e3, 200e3], [300e3, 350e3], {}, r"slope .*<= 1"),
    ([100e3, 200e3], [300e3, 250e3], {}, r"slope .*<= 1"),
    ([100e3, math.nan], [300e3, 500e3], {}, r"sigma3\[1\]=nan is not a finite number"),
    ([100e3, 200e3], [300e3, math.inf], {}, r"sigma1f\[1\]=inf is not a finite number"),
    ([100e3, 200e3, 300e3], [300e3, 500e3], {}, r"different lengths \(3 and 2\)"),
    ([100e3, 200e3], [300e3, 150e3], {}, r"sigma1f\[1\]=150000\.0 Pa is below sigma3\[1\]"),
    ([100e3, 200e3], [300e3, 500e3], {"phi_deg": 95.0}, r"phi_deg=95\.0 is outside"),
    ([100e3, 200e3], [300e3, 500e3], {"phi_deg": math.nan}, r"phi_deg=nan is outside"),
])
def test_errors(s3, s1, kw, pattern):
    with pytest.raises(ValueError, match=pattern) as exc:
        fit_envelope(s3, s1, **kw)
    assert "\n" not in str(exc.value)
    assert envelope_c_phi(np.asarray(s3, float), np.asarray(s1, float), **kw) is None   # where it raises


def test_the_bootstrap_s_fit_gives_fit_envelope_s_numbers_to_the_last_bit():
    """envelope_c_phi, the refit of every bootstrap resample, against fit_envelope on 2000
    random samples of 1 to 9 tests, phi free and fixed, with unfittable ones among them
    (one test, equal sigma3, a slope <= 1): the same c and phi exactly, or None where
    fit_envelope raises."""
    rng = np.random.default_rng(7)
    seen = {"fit": 0, "none": 0}
    for _ in range(2000):
        n = int(rng.integers(1, 10))
        x = rng.choice([100e3, 200e3, 300e3], n) if rng.random() < 0.9 else np.full(n, 200e3)
        y = x * rng.uniform(0.9, 3.5) + rng.normal(0, 60e3, n) + rng.uniform(0, 150e3)
        for phi in (None, float(rng.uniform(5, 45))):
            try:
                f = fit_envelope(x, y, phi_deg=phi)
                want = (f.c_Pa, f.phi_deg)
            except ValueError:
                want = None
            got = envelope_c_phi(x, y, phi)
            assert got == want, (x, y, phi, got, want)
            seen["none" if want is None else "fit"] += 1
    assert seen["fit"] > 1000 and seen["none"] > 100, seen


# ---------------------------------------------------------------- plotting helpers

def test_mohr_circle_geometry():
    s3, s1 = 100e3, 420e3
    sig, tau = mohr_circle(s3, s1, n=181)
    assert sig.shape == tau.shape == (181,)
    assert (sig[0], tau[0]) == (s3, 0.0)
    assert (sig[-1], tau[-1]) == (s1, 0.0)
    centre, radius = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
    np.testing.assert_allclose(np.hypot(sig - centre, tau), radius, rtol=1e-12)
    assert np.all(tau >= 0.0)
    assert tau.max() == pytest.approx(radius, rel=1e-12)


@pytest.mark.parametrize("c,phi", [(88e3, 24.0), (0.0, 30.0), (5e3, 40.0)])
def test_envelope_tangent_to_circles_of_perfect_fit(c, phi):
    s3 = np.array([100e3, 200e3, 300e3])
    s1 = envelope(s3, c, phi)
    fit = fit_envelope(s3, s1)
    sig, tau = envelope_line(fit.c_Pa, fit.phi_deg, sigma_max=1.2 * s1.max())
    # line through the two returned points: alpha*sigma + beta*tau + gamma = 0
    (x0, x1), (y0, y1) = sig[[0, -1]], tau[[0, -1]]
    alpha, beta = y1 - y0, -(x1 - x0)
    gamma = -(alpha * x0 + beta * y0)
    for a3, a1 in zip(s3, s1):
        cs, cr = mohr_circle(a3, a1)
        centre, radius = 0.5 * (a1 + a3), 0.5 * (a1 - a3)
        dist = abs(alpha * centre + gamma) / math.hypot(alpha, beta)
        assert dist == pytest.approx(radius, rel=1e-9)
        # no circle point lies above the envelope (to rounding)
        assert np.all(cr <= fit.c_Pa + cs * math.tan(math.radians(fit.phi_deg)) + 1e-6 * radius)
    # in (p, q): q = p sin phi + c cos phi holds on the failure states
    p, q = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
    np.testing.assert_allclose(envelope_in_pq(fit.c_Pa, fit.phi_deg, p), q, rtol=1e-9)
