"""Tests of bagmodel.theory (closed-form strength of soilbags, paper Eqs. 1-19).

Tolerances are stated per test.  The reference for the exact failure
condition is an independent computation: the wrapped-soil stress tensor of
Eq. (9) is built explicitly, its principal stresses are taken with
numpy.linalg.eigvalsh, and Mohr–Coulomb Eq. (10) is evaluated on them.
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from bagmodel import theory as th

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"


# ---------------------------------------------------------------- helpers

def soil_stress(sigma1, sigma3, delta_deg, T, B, H):
    """Eq. (9) assembled directly: external stress + bag stress (Eq. 7) rotated by delta."""
    d = math.radians(delta_deg)
    ext = np.diag([sigma3, sigma1])                       # Eq. (6), (x, y)
    bag_local = np.diag([2 * T / H, 2 * T / B])           # Eq. (7), (xi, eta)
    # xi is x rotated by delta; columns of R are the xi, eta axes in (x, y)
    R = np.array([[math.cos(d), -math.sin(d)], [math.sin(d), math.cos(d)]])
    return ext + R @ bag_local @ R.T


def mc_excess(sigma1, sigma3, delta_deg, T, B, H, phi_deg, c_s):
    """Eq. (10) evaluated on the eigenvalues of Eq. (9): (s1s - s3s)/2 - strength, Pa (>0 = failure)."""
    ev = np.linalg.eigvalsh(soil_stress(sigma1, sigma3, delta_deg, T, B, H))
    s3s, s1s = ev[0], ev[1]
    phi = math.radians(phi_deg)
    return 0.5 * (s1s - s3s) - (0.5 * (s1s + s3s) * math.sin(phi) + c_s * math.cos(phi))


def random_state(rng, delta=None):
    B = rng.uniform(0.2, 0.8)
    return dict(
        delta_deg=rng.uniform(0.0, 90.0) if delta is None else delta,
        T=rng.uniform(0.0, 3000.0),
        B=B,
        H=rng.uniform(0.05, 0.95 * B),
        phi_deg=rng.uniform(15.0, 45.0),
        c_s=rng.uniform(0.0, 30e3) if rng.random() < 0.7 else 0.0,
    )


def check_failure_point(sigma3, st):
    """failure_sigma1 is on Eq. (10); slightly above fails, slightly below is safe."""
    s1 = th.failure_sigma1(sigma3, **st)
    scale = abs(s1) + abs(sigma3) + st["T"] / st["H"] + st["c_s"] + 1.0
    assert math.isfinite(s1)
    assert abs(mc_excess(s1, sigma3, **st)) <= 1e-9 * scale
    eps = 1e-6 * scale
    assert mc_excess(s1 + eps, sigma3, **st) > 0.0
    assert mc_excess(s1 - eps, sigma3, **st) < 0.0
    # and Eq. (11) residual (Pa^2) vanishes there
    assert abs(th.failure_condition_residual(s1, sigma3, **st)) <= 1e-9 * scale ** 2
    return s1


# ---------------------------------------------------------------- worked numbers

def test_passive_coefficient_known_values():
    # phi = 30 deg: K_p = 3 exactly (rtol 1e-12)
    assert th.passive_coefficient(30.0) == pytest.approx(3.0, rel=1e-12)
    assert th.passive_coefficient(24.0) == pytest.approx(
        (1 + math.sin(math.radians(24))) / (1 - math.sin(math.radians(24))), rel=1e-12)


def test_additional_stresses_eq1():
    s01, s03 = th.additional_stresses(30.0, 0.4, 0.1)
    assert s01 == pytest.approx(150.0, rel=1e-12)   # 2T/B
    assert s03 == pytest.approx(600.0, rel=1e-12)   # 2T/H


def test_eq17_gives_88_kPa_for_6400_N_per_m():
    # docs/design.md, "The paper's inconsistency": T_v ~ 6.4 kN/m gives the paper's c = 88 kPa (B = 0.4, m = 4, phi = 24).
    # Hand value: 16000 Pa * (5 tan 24 + 3 / cos 24) = 88160.7 Pa (rtol 1e-5).
    c = th.apparent_cohesion_vertical_eq17(6400.0, 0.4, 0.1, 24.0)
    assert c == pytest.approx(88160.7, rel=1e-5)


# ---------------------------------------------------------------- identities

def test_eq17_equals_eq3_random():
    rng = np.random.default_rng(17)
    for _ in range(2000):
        T, B = rng.uniform(0, 1e4), rng.uniform(0.05, 2.0)
        H, phi = rng.uniform(0.01, 2.0), rng.uniform(1.0, 80.0)
        assert th.apparent_cohesion_vertical_eq17(T, B, H, phi) == pytest.approx(
            th.apparent_cohesion_vertical(T, B, H, phi), rel=1e-12, abs=1e-9)


def test_eq14_at_delta0_equals_eq3_random():
    rng = np.random.default_rng(14)
    for _ in range(1000):
        T, B = rng.uniform(0, 1e4), rng.uniform(0.05, 2.0)
        H, phi = rng.uniform(0.01, 2.0), rng.uniform(1.0, 80.0)
        assert th.apparent_cohesion(0.0, T, B, H, phi) == pytest.approx(
            th.apparent_cohesion_vertical(T, B, H, phi), rel=1e-12, abs=1e-9)


def test_eq16_with_cos2delta_equals_eq19():
    rng = np.random.default_rng(16)
    for _ in range(1000):
        d = rng.uniform(0.0, 45.0)
        Tv, B = rng.uniform(0, 1e4), rng.uniform(0.05, 2.0)
        H, phi = rng.uniform(0.01, 2.0), rng.uniform(1.0, 80.0)
        lam = math.cos(math.radians(2 * d))
        assert th.apparent_cohesion_lambda(d, Tv, lam, B, H, phi) == pytest.approx(
            th.apparent_cohesion_inclined(d, Tv, B, H, phi), rel=1e-12, abs=1e-9)


def test_eq19_vanishes_at_and_beyond_45():
    args = (6400.0, 0.4, 0.1, 24.0)
    assert th.apparent_cohesion_inclined(45.0, *args) == 0.0
    for d in (50.0, 60.0, 90.0):
        assert th.apparent_cohesion_inclined(d, *args) == 0.0
    c0 = th.apparent_cohesion_inclined(0.0, *args)
    # continuous approach: c_T(45 - 1e-4 deg) / c_T(0) < 1e-5
    assert 0.0 < th.apparent_cohesion_inclined(45.0 - 1e-4, *args) < 1e-5 * c0
    # Eq. (19) at 0 is Eq. (3)
    assert c0 == pytest.approx(th.apparent_cohesion_vertical(*args), rel=1e-12)


@pytest.mark.parametrize("delta,expected", [(0, 1.0), (30, 0.5), (45, 0.0), (60, 0.0), (90, 0.0)])
def test_reduction_factor_values(delta, expected):
    assert th.reduction_factor(delta) == pytest.approx(expected, abs=1e-15)


def test_reduction_factor_array():
    lam = th.reduction_factor(np.array([0.0, 30.0, 45.0, 80.0]))
    np.testing.assert_allclose(lam, [1.0, 0.5, 0.0, 0.0], atol=1e-15)


def test_eq4_is_eq3_times_cos2delta():
    args = (6400.0, 0.4, 0.1, 24.0)
    c0 = th.apparent_cohesion_vertical(*args)
    assert th.apparent_cohesion_empirical(0.0, *args) == pytest.approx(c0, rel=1e-12)
    assert th.apparent_cohesion_empirical(30.0, *args) == pytest.approx(0.5 * c0, rel=1e-12)
    assert th.apparent_cohesion_empirical(45.0, *args) == 0.0
    assert th.apparent_cohesion_empirical(70.0, *args) == 0.0


# ---------------------------------------------------------------- exact failure condition

def test_failure_sigma1_matches_eigen_computation_random():
    rng = np.random.default_rng(2024)
    n_ok = n_nan = 0
    for _ in range(400):
        st = random_state(rng)
        # mostly compressive sigma3; some tensile ones exercise the no-safe-state and
        # the non-physical-branch paths (squared Eq. 11 has real roots there)
        s3 = rng.uniform(20e3, 400e3) if rng.random() < 0.8 else rng.uniform(-60e3, 0.0)
        s1 = th.failure_sigma1(s3, **st)
        if math.isnan(s1):
            # no safe state must exist on this stress path (grid check)
            scale = s3 + st["T"] / st["H"] + st["c_s"]
            for x in np.linspace(s3 - 20 * scale, s3 + 20 * scale, 1001):
                assert mc_excess(x, s3, **st) > 0.0
            n_nan += 1
        else:
            check_failure_point(s3, st)
            n_ok += 1
    assert n_ok >= 250 and n_nan >= 10, (n_ok, n_nan)


@pytest.mark.parametrize("delta", [0.0, 45.0, 90.0])
def test_failure_sigma1_degenerate_deltas_match_eigen(delta):
    rng = np.random.default_rng(int(delta) + 7)
    for _ in range(100):
        st = random_state(rng, delta=delta)
        # keep sigma3 large enough for a safe state to exist
        s3 = rng.uniform(2.0, 20.0) * (st["T"] / st["H"]) + rng.uniform(1e3, 1e5)
        check_failure_point(s3, st)


def test_failure_sigma1_delta0_is_eq2_eq3():
    # delta = 0, c_s = 0: sigma1 = K_p sigma3 + 2 c sqrt(K_p), c from Eq. (3)  (rtol 1e-12)
    rng = np.random.default_rng(3)
    for _ in range(500):
        T, B = rng.uniform(0, 1e4), rng.uniform(0.2, 1.0)
        H, phi = rng.uniform(0.05, B), rng.uniform(10.0, 50.0)
        s3 = rng.uniform(1e3, 5e5)
        kp = th.passive_coefficient(phi)
        c = th.apparent_cohesion_vertical(T, B, H, phi)
        expected = kp * s3 + 2 * c * math.sqrt(kp)
        assert th.failure_sigma1(s3, 0.0, T, B, H, phi) == pytest.approx(expected, rel=1e-12)
        # with c_s the cohesions add
        cs = rng.uniform(0, 5e4)
        assert th.failure_sigma1(s3, 0.0, T, B, H, phi, cs) == pytest.approx(
            kp * s3 + 2 * (c + cs) * math.sqrt(kp), rel=1e-12)


def test_failure_sigma1_no_bag_is_plain_mohr_coulomb():
    # T = 0: any delta gives sigma1 = K_p sigma3 + 2 c_s sqrt(K_p)  (rtol 1e-12)
    kp = th.passive_coefficient(30.0)
    for d in (0.0, 20.0, 45.0, 90.0):
        assert th.failure_sigma1(1e5, d, 0.0, 0.4, 0.1, 30.0, 1e4) == pytest.approx(
            kp * 1e5 + 2e4 * math.sqrt(kp), rel=1e-12)


def test_failure_sigma1_array_input_matches_scalar():
    s3 = np.linspace(1e4, 3e5, 7)
    arr = th.failure_sigma1(s3, 30.0, 500.0, 0.4, 0.1, 24.0, 1e3)
    for x, y in zip(s3, arr):
        assert y == th.failure_sigma1(float(x), 30.0, 500.0, 0.4, 0.1, 24.0, 1e3)


def test_failure_sigma1_no_safe_state_gives_nan():
    # delta = 45, sigma3 = 0, T = 30 N/m, phi = 24: the bag tension alone exceeds the
    # strength (hyperbola vertex at p ~ 178 Pa lies right of the path q = p).
    st = dict(delta_deg=45.0, T=30.0, B=0.4, H=0.1, phi_deg=24.0, c_s=0.0)
    assert math.isnan(th.failure_sigma1(0.0, **st))
    for x in np.linspace(-5e3, 5e3, 2001):
        assert mc_excess(x, 0.0, **st) > 0.0


def test_failure_sigma1_rejects_nonphysical_branch():
    # Pure Mohr-Coulomb (T = 0, c_s = 0) under tension sigma3 < 0: the squared Eq. (11)
    # has the real root q = -sigma3 sin(phi)/(1 + sin(phi)), on which the bracketed
    # strength is negative -- not a failure state; there is no safe state at all.
    st = dict(delta_deg=30.0, T=0.0, B=0.4, H=0.1, phi_deg=24.0, c_s=0.0)
    assert math.isnan(th.failure_sigma1(-1e4, **st))
    phi = math.radians(24.0)
    q_np = 1e4 * math.sin(phi) / (1 + math.sin(phi))
    assert th.failure_condition_residual(-1e4 + 2 * q_np, -1e4, **st) == pytest.approx(0.0, abs=1e-6)
    for x in np.linspace(-1e5, 1e5, 2001):
        assert mc_excess(x, -1e4, **st) > 0.0


def test_eq11_sign_convention():
    st = dict(delta_deg=30.0, T=3200.0, B=0.4, H=0.1, phi_deg=24.0, c_s=0.0)
    s3 = 1e5
    s1 = th.failure_sigma1(s3, **st)
    assert th.failure_condition_residual(0.9 * s1, s3, **st) < 0.0   # safe
    assert th.failure_condition_residual(1.1 * s1, s3, **st) > 0.0   # failed


def test_hyperbola_eq12_zero_on_exact_envelope():
    rng = np.random.default_rng(12)
    for _ in range(300):
        st = random_state(rng)
        st["delta_deg"] = rng.uniform(5.0, 85.0)
        st["T"] = rng.uniform(50.0, 3000.0)
        s3 = rng.uniform(2.0, 20.0) * (st["T"] / st["H"])
        s1 = th.failure_sigma1(s3, **st)
        assert abs(th.hyperbola_residual(s1, s3, **st)) < 1e-7
        # inside (safe) positive, beyond failure negative
        q = 0.5 * (s1 - s3)
        assert th.hyperbola_residual(s1 - 0.2 * q, s3, **st) > 0.0
        assert th.hyperbola_residual(s1 + 0.2 * q, s3, **st) < 0.0


@pytest.mark.parametrize("delta", [5.0, 30.0, 45.0, 60.0])
def test_exact_envelope_approaches_asymptote(delta):
    st = dict(delta_deg=delta, T=30.0, B=0.4, H=0.1, phi_deg=24.0, c_s=500.0)
    gaps, rel = [], []
    for s3 in np.geomspace(1e3, 1e9, 13):
        s1 = th.failure_sigma1(s3, **st)
        p, q = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
        qa = th.asymptote_q(p, **st)
        assert qa >= q - 1e-9 * q            # asymptote is an upper bound
        gaps.append(qa - q)
        rel.append((qa - q) / q)
    assert all(g2 <= g1 * (1 + 1e-6) for g1, g2 in zip(gaps, gaps[1:]))   # shrinking gap
    assert rel[-1] < 1e-9                     # relative gap -> 0 at large mean stress
    assert gaps[-1] < 1e-2 * gaps[0]


def test_asymptote_at_delta0_is_exact():
    st = dict(delta_deg=0.0, T=300.0, B=0.4, H=0.1, phi_deg=24.0, c_s=1e3)
    for s3 in (1e3, 1e4, 1e5):
        s1 = th.failure_sigma1(s3, **st)
        p, q = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
        assert th.asymptote_q(p, **st) == pytest.approx(q, rel=1e-12)


def test_asymptote_intercept_is_eq14_cohesion():
    # q = p sin phi + c cos phi with c = c_T (Eq. 14) + c_s
    d, T, B, H, phi, cs = 30.0, 3200.0, 0.4, 0.1, 24.0, 2e3
    c = th.apparent_cohesion(d, T, B, H, phi) + cs
    assert th.asymptote_q(0.0, d, T, B, H, phi, cs) == pytest.approx(
        c * math.cos(math.radians(phi)), rel=1e-12)


@pytest.mark.parametrize("kw", [dict(delta_deg=0.0), dict(delta_deg=90.0), dict(T=0.0)])
def test_hyperbola_degenerate_inputs_raise(kw):
    base = dict(sigma1=3e5, sigma3=1e5, delta_deg=30.0, T=30.0, B=0.4, H=0.1, phi_deg=24.0)
    base.update(kw)
    (name, value), = kw.items()
    with pytest.raises(ValueError, match=rf"{name}={value!r} .*degenerates"):
        th.hyperbola_residual(**base)


def test_hyperbola_square_bag_raises():
    with pytest.raises(ValueError, match=r"H=0\.4 .*square bag"):
        th.hyperbola_residual(3e5, 1e5, 30.0, 30.0, 0.4, 0.4, 24.0)


# ---------------------------------------------------------------- input validation

GOOD = dict(sigma1=3e5, sigma3=1e5, p=2e5, delta_deg=30.0, T=300.0, T_v=6400.0,
            lam=0.5, B=0.4, H=0.1, phi_deg=24.0, c_s=0.0)
SIGNATURES = {
    "passive_coefficient": ["phi_deg"],
    "additional_stresses": ["T", "B", "H"],
    "apparent_cohesion_vertical": ["T", "B", "H", "phi_deg"],
    "apparent_cohesion_empirical": ["delta_deg", "T", "B", "H", "phi_deg"],
    "failure_condition_residual": ["sigma1", "sigma3", "delta_deg", "T", "B", "H", "phi_deg", "c_s"],
    "hyperbola_residual": ["sigma1", "sigma3", "delta_deg", "T", "B", "H", "phi_deg", "c_s"],
    "asymptote_q": ["p", "delta_deg", "T", "B", "H", "phi_deg", "c_s"],
    "apparent_cohesion": ["delta_deg", "T", "B", "H", "phi_deg"],
    "reduction_factor": ["delta_deg"],
    "apparent_cohesion_lambda": ["delta_deg", "T_v", "lam", "B", "H", "phi_deg"],
    "apparent_cohesion_vertical_eq17": ["T_v", "B", "H", "phi_deg"],
    "apparent_cohesion_inclined": ["delta_deg", "T_v", "B", "H", "phi_deg"],
    "failure_sigma1": ["sigma3", "delta_deg", "T", "B", "H", "phi_deg", "c_s"],
}
BAD = {
    "phi_deg": [math.nan, 0.0, 90.0, -5.0, 120.0, math.inf],
    "delta_deg": [math.nan, -1.0, 95.0, math.inf],
    "T": [math.nan, -1.0, math.inf],
    "T_v": [math.nan, -1.0, math.inf],
    "lam": [math.nan, -0.1, math.inf],
    "B": [math.nan, 0.0, -0.1, math.inf],
    "H": [math.nan, 0.0, -0.1, math.inf],
    "c_s": [math.nan, -1.0, math.inf],
    "sigma1": [math.nan, math.inf, -math.inf],
    "sigma3": [math.nan, math.inf, -math.inf],
    "p": [math.nan, math.inf, -math.inf],
}
CASES = [(f, name, v) for f, params in SIGNATURES.items() for name in params for v in BAD[name]]


def test_signatures_match_module():
    import inspect
    for f, params in SIGNATURES.items():
        assert list(inspect.signature(getattr(th, f)).parameters) == params, f


@pytest.mark.parametrize("func,name,value", CASES,
                         ids=[f"{f}-{n}-{v}" for f, n, v in CASES])
def test_bad_input_raises_with_clear_message(func, name, value):
    kwargs = {k: GOOD[k] for k in SIGNATURES[func]}
    kwargs[name] = value
    with pytest.raises(ValueError) as exc:
        getattr(th, func)(**kwargs)
    msg = str(exc.value)
    assert f"{name}={float(value)!r}" in msg
    assert "accepted range" in msg
    assert "\n" not in msg


def test_delta_message_format_and_array_input():
    with pytest.raises(ValueError, match=r"^delta_deg=95\.0 is outside the accepted range \[0, 90\] degrees$"):
        th.reduction_factor(95.0)
    with pytest.raises(ValueError, match=r"delta_deg=95\.0 "):
        th.reduction_factor(np.array([0.0, 30.0, 95.0]))


def test_non_numeric_input_raises_valueerror():
    with pytest.raises(ValueError, match=r"phi_deg='abc' is not a number"):
        th.passive_coefficient("abc")


# ---------------------------------------------------------------- command line

def run_cli(*args):
    return subprocess.run([PY, "-m", "bagmodel.theory", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)


def cli_value(out, prefix):
    for line in out.splitlines():
        if line.startswith(prefix):
            return float(line.split("=")[-1].split()[0])
    raise AssertionError(f"no line starting with {prefix!r} in:\n{out}")


@pytest.mark.parametrize("delta", [0.0, 30.0, 45.0])
def test_cli_prints_expected_cohesions(delta):
    Tv, B, H, phi = 6400.0, 0.4, 0.1, 24.0
    r = run_cli("--delta", str(delta), "--Tv", str(Tv), "--B", str(B), "--H", str(H),
                "--phi", str(phi))
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    out = r.stdout
    lam = th.reduction_factor(delta)
    # printed with 3 decimals in kPa, 4 for dimensionless: compare to half a last digit
    assert cli_value(out, "K_p") == pytest.approx(th.passive_coefficient(phi), abs=5e-5)
    assert cli_value(out, "m = B/H") == pytest.approx(4.0, abs=5e-5)
    assert cli_value(out, "lambda") == pytest.approx(lam, abs=5e-5)
    assert cli_value(out, "T = lambda") == pytest.approx(lam * Tv, abs=5e-3)
    assert cli_value(out, "c_T Eq. (14)") == pytest.approx(
        th.apparent_cohesion(delta, lam * Tv, B, H, phi) / 1e3, abs=5e-4)
    assert cli_value(out, "c_T Eq. (19)") == pytest.approx(
        th.apparent_cohesion_inclined(delta, Tv, B, H, phi) / 1e3, abs=5e-4)
    assert cli_value(out, "c_T Eq. (4)") == pytest.approx(
        th.apparent_cohesion_empirical(delta, Tv, B, H, phi) / 1e3, abs=5e-4)
    assert "kPa" in out and "N/m" in out


@pytest.mark.parametrize("args", [
    ["--delta", "95", "--Tv", "6400"],
    ["--delta", "abc", "--Tv", "6400"],
    ["--delta", "nan", "--Tv", "6400"],
    ["--Tv", "6400"],
    ["--delta", "30", "--Tv", "-5"],
    ["--delta", "30", "--Tv", "6400", "--phi", "90"],
    ["--delta", "30", "--Tv", "6400", "--B", "0"],
    ["--delta", "30", "--Tv", "6400", "--cs", "-1"],
    ["--delta", "30", "--Tv", "6400", "--bogus", "1"],
])
def test_cli_bad_arguments_exit_2_one_line(args):
    r = run_cli(*args)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in r.stderr


# ---------------------------------------------------------------- Eq. (9), the wrapped soil's stress

def test_wrapped_soil_stress_eq9_against_eq1_and_a_rotation():
    """At δ = 0 Eq. (9) is Eq. (1) added to the applied stress; at any δ it is diag(2T/H, 2T/B)
    rotated by δ (its trace and determinant are those of the bag's stress plus the applied one),
    and its failure condition is Eq. (11)."""
    from bagmodel.theory import failure_sigma1, wrapped_soil_stress
    T, B, H, s1, s3 = 6400.0, 0.4, 0.1, 400e3, 100e3
    xx, yy, xy = wrapped_soil_stress(s1, s3, 0.0, T, B, H)
    assert (xx, yy, xy) == pytest.approx((s3 + 2 * T / H, s1 + 2 * T / B, 0.0), rel=1e-15, abs=1e-9)
    for d in (15.0, 30.0, 45.0, -30.0, 90.0):
        xx, yy, xy = wrapped_soil_stress(0.0, 0.0, d, T, B, H)
        r = np.radians(d)
        R = np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]])
        np.testing.assert_allclose([[xx, xy], [xy, yy]], R @ np.diag([2 * T / H, 2 * T / B]) @ R.T,
                                   rtol=1e-12, atol=1e-6)
    xx, yy, xy = wrapped_soil_stress(0.0, 0.0, 90.0, T, B, H)           # turned upright: axes swap
    assert (xx, yy) == pytest.approx((2 * T / B, 2 * T / H), rel=1e-12)
    # at Eq. (11)'s failure sigma1 the principal stresses of Eq. (9) mobilise exactly phi
    phi = 24.0
    for d in (0.0, 15.0, 30.0):
        f = failure_sigma1(s3, d, T, B, H, phi)
        xx, yy, xy = wrapped_soil_stress(f, s3, d, T, B, H)
        c, rad = 0.5 * (xx + yy), math.hypot(0.5 * (xx - yy), xy)
        assert math.degrees(math.asin(rad / c)) == pytest.approx(phi, rel=1e-9)
    with pytest.raises(ValueError, match="axis_deg"):
        wrapped_soil_stress(s1, s3, 200.0, T, B, H)


# ---------------------------------------------------------------- beyond the paper: interface slip
#
# Reference for slip_deviator: the plane-of-weakness condition solved numerically on the
# stress tensor diag(sigma3, sigma1) in (x, y), resolved onto the plane whose unit normal
# n = (sin delta, cos delta) lies at delta from sigma1 (y).

def plane_excess(sigma1, sigma3, delta_deg, phi_i_deg, c_i):
    """tau - (c_i + sigma_n tan phi_i) on the plane with normal n at delta from y, Pa (> 0 = slip)."""
    d = math.radians(delta_deg)
    n = np.array([math.sin(d), math.cos(d)])
    t = np.diag([sigma3, sigma1]) @ n                    # traction on the plane
    sn = float(n @ t)
    tau = float(np.linalg.norm(t - sn * n))
    return tau - (c_i + sn * math.tan(math.radians(phi_i_deg)))


def test_slip_impossible_for_delta_up_to_phi_i_and_at_90():
    for phi_i in (0.0, 10.0, 30.0, 44.0, 60.0, 89.0):
        for d in np.linspace(0.0, phi_i, 7):
            assert th.slip_deviator(1e5, d, phi_i, 5e3) == math.inf
        assert th.slip_deviator(1e5, 90.0, phi_i, 5e3) == math.inf
        assert th.slip_deviator(1e5, 90.0, phi_i) == math.inf
    arr = th.slip_deviator(1e5, np.array([0.0, 20.0, 30.0, 50.0, 90.0]), 30.0)
    assert np.isinf(arr[:3]).all() and np.isfinite(arr[3]) and arr[3] > 0 and np.isinf(arr[4])


def test_frictionless_cohesionless_plane_carries_no_deviator():
    # phi_i = 0, c_i = 0: zero slip strength for every 0 < delta < 90 (abs 1e-9 Pa)
    for d in np.linspace(0.01, 89.99, 500):
        assert th.slip_deviator(1e5, d, 0.0, 0.0) == pytest.approx(0.0, abs=1e-9)
    # with cohesion alone: tau = c_i, so sigma1 - sigma3 = 2 c_i / sin 2delta (rtol 1e-12)
    for d in (10.0, 45.0, 80.0):
        assert th.slip_deviator(1e5, d, 0.0, 2e3) == pytest.approx(
            4e3 / math.sin(math.radians(2 * d)), rel=1e-12)


def test_slip_at_45_degrees_ratio():
    # delta = 45, c_i = 0: sigma1/sigma3 = (1 + tan phi_i)/(1 - tan phi_i)  (rtol 1e-12)
    for phi_i in (1.0, 10.0, 20.0, 30.0, 40.0, 44.0):
        s3 = 1.3e5
        t = math.tan(math.radians(phi_i))
        ratio = (s3 + th.slip_deviator(s3, 45.0, phi_i)) / s3
        assert ratio == pytest.approx((1 + t) / (1 - t), rel=1e-12)


def test_slip_q_over_p_is_sin_phi_over_sin_2delta_minus_phi():
    # c_i = 0: q/p = sin phi_i / sin(2 delta - phi_i)  (rtol 1e-12)
    rng = np.random.default_rng(51)
    for _ in range(500):
        phi_i = rng.uniform(0.0, 60.0)
        d = rng.uniform(phi_i + 0.1, 89.9)
        s3 = rng.uniform(1e3, 1e6)
        dev = th.slip_deviator(s3, d, phi_i)
        q, p = 0.5 * dev, s3 + 0.5 * dev
        f, dd = math.radians(phi_i), math.radians(d)
        assert q / p == pytest.approx(math.sin(f) / math.sin(2 * dd - f), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("phi_i", [5.0, 15.0, 25.0, 35.0, 50.0, 70.0])
def test_slip_easiest_at_45_plus_half_phi_i(phi_i):
    # Scan delta in steps of 1e-3 deg: the least sigma1/sigma3 lies within one step of
    # 45 + phi_i/2 and equals (1 + sin phi_i)/(1 - sin phi_i) to rtol 1e-8 (the minimum is
    # quadratic, so one grid step in delta changes the ratio by < 1e-8 relative).
    s3 = 1e5
    deltas = np.arange(phi_i + 1e-3, 90.0, 1e-3)
    ratio = (s3 + th.slip_deviator(s3, deltas, phi_i)) / s3
    i = int(np.argmin(ratio))
    s = math.sin(math.radians(phi_i))
    assert abs(deltas[i] - (45.0 + phi_i / 2)) <= 1e-3
    assert ratio[i] == pytest.approx((1 + s) / (1 - s), rel=1e-8)
    assert (s3 + th.slip_deviator(s3, 45.0 + phi_i / 2, phi_i)) / s3 == pytest.approx(
        (1 + s) / (1 - s), rel=1e-12)


def test_slip_deviator_matches_numerically_solved_plane_of_weakness():
    from scipy.optimize import brentq
    rng = np.random.default_rng(52)
    for _ in range(300):
        phi_i = rng.uniform(0.0, 60.0)
        d = rng.uniform(phi_i + 0.5, 89.5)
        c_i = rng.uniform(0.0, 5e4) if rng.random() < 0.7 else 0.0
        s3 = rng.uniform(1e3, 5e5)
        # bracket independently of the code: no slip at sigma1 = sigma3, slip for large sigma1
        lo, hi = s3, 2.0 * s3 + c_i
        assert plane_excess(lo, s3, d, phi_i, c_i) <= 0.0
        while plane_excess(hi, s3, d, phi_i, c_i) <= 0.0:
            hi *= 2.0
        s1 = brentq(plane_excess, lo, hi, args=(s3, d, phi_i, c_i), xtol=1e-12, rtol=1e-15,
                    maxiter=500)
        assert th.slip_deviator(s3, d, phi_i, c_i) == pytest.approx(s1 - s3, rel=1e-9)


def test_stack_failure_is_the_lesser_mechanism():
    rng = np.random.default_rng(53)
    seen = set()
    for _ in range(400):
        st = random_state(rng)
        st["phi_i_deg"] = rng.uniform(0.0, 40.0)
        st["c_i"] = rng.uniform(0.0, 2e4) if rng.random() < 0.5 else 0.0
        s3 = rng.uniform(20e3, 400e3)
        soil = th.failure_sigma1(s3, **{k: st[k] for k in
                                        ("delta_deg", "T", "B", "H", "phi_deg", "c_s")})
        slip = s3 + th.slip_deviator(s3, st["delta_deg"], st["phi_i_deg"], st["c_i"])
        s1 = th.stack_failure_sigma1(s3, **st)
        mech = th.governing_mechanism_closed_form(s3, **st)
        if math.isnan(soil):
            assert math.isnan(s1) and mech == "wrapped_soil"
            continue
        assert s1 == min(soil, slip)
        assert mech == ("interface_slip" if slip < soil else "wrapped_soil")
        seen.add(mech)
    assert seen == {"wrapped_soil", "interface_slip"}


def test_stack_without_slip_is_the_wrapped_soil():
    # delta <= phi_i: the interfaces cannot slip, the stack is Eq. (11) exactly
    rng = np.random.default_rng(54)
    for _ in range(200):
        st = random_state(rng)
        phi_i = rng.uniform(0.0, 89.0)
        st["delta_deg"] = rng.uniform(0.0, phi_i)
        s3 = rng.uniform(20e3, 400e3)
        soil = th.failure_sigma1(s3, **st)
        for c_i in (0.0, 1e3):
            s1 = th.stack_failure_sigma1(s3, phi_i_deg=phi_i, c_i=c_i, **st)
            assert s1 == soil or (math.isnan(soil) and math.isnan(s1))
            assert th.governing_mechanism_closed_form(s3, phi_i_deg=phi_i, c_i=c_i, **st) == \
                "wrapped_soil"
    # phi_i >= 45 deg: no slip anywhere in the paper's range 0 <= delta <= 45
    for phi_i in (45.0, 50.0, 70.0):
        for d in np.linspace(0.0, 45.0, 10):
            assert th.stack_failure_sigma1(1e5, d, 3000.0, 0.4, 0.1, 24.0, phi_i) == \
                th.failure_sigma1(1e5, d, 3000.0, 0.4, 0.1, 24.0)
    # the other limit: a frictionless, cohesionless interface (mu = 0) carries no deviator
    for d in (10.0, 45.0, 80.0):
        assert th.stack_failure_sigma1(1e5, d, 6400.0, 0.4, 0.1, 24.0, 0.0) == pytest.approx(
            1e5, rel=1e-12)
        assert th.governing_mechanism_closed_form(1e5, d, 6400.0, 0.4, 0.1, 24.0, 0.0) == \
            "interface_slip"
    # delta = 0 and 90: no slip whatever phi_i
    for d in (0.0, 90.0):
        assert th.governing_mechanism_closed_form(1e5, d, 6400.0, 0.4, 0.1, 24.0, 0.0) == \
            "wrapped_soil"


def test_stack_array_input_matches_scalar():
    d = np.array([0.0, 20.0, 45.0, 60.0, 90.0])
    arr = th.stack_failure_sigma1(1e5, d, 3000.0, 0.4, 0.1, 24.0, 15.0, 0.0, 1e3)
    for x, y in zip(d, arr):
        assert y == th.stack_failure_sigma1(1e5, float(x), 3000.0, 0.4, 0.1, 24.0, 15.0, 0.0, 1e3)


@pytest.mark.parametrize("func,kw,name,value", [
    ("slip_deviator", {}, "phi_i_deg", 95.0),
    ("slip_deviator", {}, "phi_i_deg", 90.0),
    ("slip_deviator", {}, "phi_i_deg", -1.0),
    ("slip_deviator", {}, "c_i", -1.0),
    ("slip_deviator", {}, "delta_deg", 95.0),
    ("slip_deviator", {}, "sigma3", math.nan),
    ("stack_failure_sigma1", dict(T=300.0, B=0.4, H=0.1, phi_deg=24.0), "phi_i_deg", 95.0),
    ("stack_failure_sigma1", dict(T=300.0, B=0.4, H=0.1, phi_deg=24.0), "c_i", math.inf),
    ("governing_mechanism_closed_form", dict(T=300.0, B=0.4, H=0.1, phi_deg=24.0),
     "phi_i_deg", 95.0),
])
def test_slip_bad_input_one_line_error(func, kw, name, value):
    args = dict(sigma3=1e5, delta_deg=30.0, phi_i_deg=20.0, c_i=0.0, **kw)
    args[name] = value
    with pytest.raises(ValueError) as exc:
        getattr(th, func)(**args)
    msg = str(exc.value)
    assert msg.startswith(f"{name}={float(value)!r} ")
    assert "accepted range" in msg and "\n" not in msg


def test_slip_phi_i_message_format():
    with pytest.raises(ValueError, match=r"^phi_i_deg=95\.0 is outside the accepted range "
                                         r"\[0, 90\) degrees$"):
        th.slip_deviator(1e5, 45.0, 95.0)


def test_governing_mechanism_rejects_arrays():
    with pytest.raises(ValueError, match=r"^delta_deg has shape \(2,\): .*scalars only$"):
        th.governing_mechanism_closed_form(1e5, np.array([10.0, 20.0]), 300.0, 0.4, 0.1, 24.0, 10.0)


def test_new_names_exported():
    for name in ("slip_deviator", "stack_failure_sigma1", "governing_mechanism_closed_form"):
        assert name in th.__all__ and callable(getattr(th, name))


# ---------------------------------------------------------------- the non-persistent plane

def test_nonpersistent_plane_is_the_interface_at_k_1_and_the_fill_at_k_0():
    assert th.nonpersistent_plane(9.8, 24.0, 1.0, c_i=2e3, c_fill=5e3) == pytest.approx((2e3, 9.8), rel=1e-12)
    assert th.nonpersistent_plane(9.8, 24.0, 0.0, c_i=2e3, c_fill=5e3) == pytest.approx((5e3, 24.0), rel=1e-12)
    c, phi = th.nonpersistent_plane(10.0, 30.0, 0.5, c_i=1e3, c_fill=3e3)
    t = 0.5 * (math.tan(math.radians(10.0)) + math.tan(math.radians(30.0)))
    assert c == pytest.approx(2e3, rel=1e-12) and phi == pytest.approx(math.degrees(math.atan(t)), rel=1e-12)


def test_nonpersistent_slip_lies_between_the_interface_and_the_fill_and_grows_with_the_fill():
    """At δ = 45° the plane's σ1/σ3 = (1 + tan φ_eff)/(1 − tan φ_eff) falls from the fill's to
    the interface's as k goes 0 → 1, and tan φ_eff is linear in k (Jennings' criterion)."""
    s3 = 1e5
    ks = np.linspace(0.0, 1.0, 11)
    ratios = [(s3 + th.slip_deviator(s3, 45.0, th.nonpersistent_plane(9.8, 24.0, k)[1])) / s3 for k in ks]
    assert all(a > b for a, b in zip(ratios, ratios[1:]))
    t_i, t_f = math.tan(math.radians(9.8)), math.tan(math.radians(24.0))
    assert ratios[0] == pytest.approx((1 + t_f) / (1 - t_f), rel=1e-12)
    assert ratios[-1] == pytest.approx((1 + t_i) / (1 - t_i), rel=1e-12)
    tans = [math.tan(math.radians(th.nonpersistent_plane(9.8, 24.0, k)[1])) for k in ks]
    assert np.allclose(np.diff(tans), (t_i - t_f) / 10, rtol=1e-12)


@pytest.mark.parametrize("kw,name,value", [(dict(persistence=1.2), "persistence", 1.2),
                                           (dict(persistence=-0.1), "persistence", -0.1),
                                           (dict(phi_fill_deg=90.0), "phi_fill_deg", 90.0),
                                           (dict(c_fill=-1.0), "c_fill", -1.0)])
def test_nonpersistent_plane_bad_input_is_one_line(kw, name, value):
    args = dict(phi_i_deg=9.8, phi_fill_deg=24.0, persistence=0.6)
    args.update(kw)
    with pytest.raises(ValueError, match=rf"^{name}={value!r} is outside the accepted range .*$"):
        th.nonpersistent_plane(**args)
