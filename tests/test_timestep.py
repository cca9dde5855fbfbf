"""Tests of the time-step rule and the pair table of bagmodel.contacts.

Reference method for stability: an explicit leapfrog integration of the damped
oscillator m x'' = -k x - eta x', in the form YADE uses (the dashpot sees the
mid-step velocity):

    v_{n+1/2} = v_{n-1/2} + dt * (-k x_n - eta v_{n-1/2}) / m
    x_{n+1}   = x_n + dt * v_{n+1/2}

Table 1 values are typed in from the paper (Table 1), not read from the code.
"""

import math

import numpy as np
import pytest

from bagmodel.contacts import (PAIR_KINDS, critical_dt, disc_mass, oscillators, pair_table, series,
                               stable_dt, time_step)
from bagmodel.parameters import load_preset

# Table 1 of the paper, per unit thickness
TABLE1_KN = {"particle_particle": 9.0e9, "bag_bag": 9.0e8, "particle_bag": 9.0e8,
             "particle_wall": 1.8e10, "bag_wall": 1.8e9}
TABLE1_ETA_N = {"particle_particle": 7.9e4, "bag_bag": 4.3e3, "particle_bag": 2.5e3,
                "particle_wall": 1.1e5, "bag_wall": 3.5e4}
RHO = 2700.0


def leapfrog_amplitudes(k, eta, m, dt, n_steps, x0=1.0, blowup=1e12):
    """|x_n| of the leapfrog oscillator started at rest at x0; stops early past blowup."""
    x, v = x0, 0.0
    out = np.empty(n_steps)
    for i in range(n_steps):
        v += dt * (-k * x - eta * v) / m
        x += dt * v
        out[i] = abs(x)
        if not math.isfinite(x) or abs(x) > blowup * abs(x0):
            return out[: i + 1]
    return out


def amplification_radius(k, eta, m, dt):
    """Spectral radius of the one-step map (x_n, v_{n-1/2}) -> (x_{n+1}, v_{n+1/2})."""
    a = np.array([[1.0 - dt * dt * k / m, dt * (1.0 - dt * eta / m)],
                  [-dt * k / m, 1.0 - dt * eta / m]])
    return max(abs(np.linalg.eigvals(a)))


# ---------------------------------------------------------------- stable_dt vs simulation

@pytest.mark.parametrize("zeta", [0.0, 0.5, 2.45, 3.2, 9.95])
@pytest.mark.parametrize("k, m", [(1.0, 1.0), (9.0e8, 8.6e-4)])
def test_stable_dt_bounds_leapfrog(zeta, k, m):
    eta = 2.0 * zeta * math.sqrt(k * m)
    dt = stable_dt(k, eta, m)
    n = 3000
    # 0.98 x stable_dt: bounded for all n, and decaying when damped
    amp = leapfrog_amplitudes(k, eta, m, 0.98 * dt, n)
    assert len(amp) == n and np.all(np.isfinite(amp))
    assert amp.max() < 10.0                                 # undamped: 1/sqrt(1-0.98^2) ~ 5
    assert amp[-500:].max() <= 1.001 * amp[:500].max()      # no growth
    if zeta > 0:
        assert amp[-1] < 1e-3
    # 1.05 x stable_dt: grows without bound
    amp = leapfrog_amplitudes(k, eta, m, 1.05 * dt, n)
    assert amp[-1] > 1e6


@pytest.mark.parametrize("zeta", [0.0, 0.5, 2.45])
def test_stable_dt_is_the_sharp_threshold(zeta):
    # eigenvalues of the one-step map: |lambda| <= 1 just below, > 1 just above
    k, m = 4.0, 0.25
    eta = 2.0 * zeta * math.sqrt(k * m)
    dt = stable_dt(k, eta, m)
    assert amplification_radius(k, eta, m, 0.999 * dt) <= 1.0 + 1e-12
    assert amplification_radius(k, eta, m, 1.001 * dt) > 1.0 + 1e-6


def test_undamped_limit():
    for k, m in [(1.0, 1.0), (9e9, 0.017), (1.8e9, 1.7e-3)]:
        assert stable_dt(k, 0.0, m) == pytest.approx(2.0 * math.sqrt(m / k), rel=1e-14)
        # continuous as eta -> 0, and damping only lowers it
        assert stable_dt(k, 1e-9 * math.sqrt(k * m), m) == pytest.approx(2 * math.sqrt(m / k), rel=1e-8)
        assert stable_dt(k, 0.1 * math.sqrt(k * m), m) < 2.0 * math.sqrt(m / k)
    assert stable_dt(0.0, 1.0, 1.0) == math.inf


# ---------------------------------------------------------------- the damping-limited time step table

def _m_disc(d):
    return RHO * math.pi * (d / 2) ** 2 * 1.0


M_BAG = _m_disc(0.0009)        # 2700 pi 0.00045^2 = 1.7177e-3 kg
M_DISC4 = _m_disc(0.004)       # 0.033929 kg

# (Table 1 pair, m_eff, zeta, stable dt, undamped 2 sqrt(m/k)) as printed in docs/design.md,
# "The damping-limited time step"
STABILITY_TABLE_ROWS = [
    ("bag_bag", M_BAG / 2, 2.45, 3.8e-7, 2.0e-6),           # bag link, two 0.9 mm bag particles
    ("particle_particle", M_DISC4 / 2, 3.20, 4.2e-7, 2.7e-6),
    ("particle_wall", M_DISC4, 2.23, 5.9e-7, 2.7e-6),
    ("particle_bag", M_BAG, 1.01, 1.1e-6, 2.8e-6),
    ("bag_wall", M_BAG, 9.95, 9.8e-8, 2.0e-6),
]


def test_bag_particle_mass_by_hand():
    # 2700 * pi * (0.00045)^2 = 2700 * 3.14159 * 2.025e-7 = 1.71767e-3 kg
    assert M_BAG == pytest.approx(1.71767e-3, rel=1e-5)
    assert disc_mass(0.00045, RHO) == pytest.approx(M_BAG, rel=1e-14)


@pytest.mark.parametrize("pair, m_eff, zeta, dt_design, dt0_design", STABILITY_TABLE_ROWS)
def test_design_table_rows(pair, m_eff, zeta, dt_design, dt0_design):
    k, eta = TABLE1_KN[pair], TABLE1_ETA_N[pair]
    z = eta / (2 * math.sqrt(k * m_eff))
    assert z == pytest.approx(zeta, abs=0.006)                     # printed to 2 decimals
    dt = stable_dt(k, eta, m_eff)
    # printed to 2 significant figures: half a unit of the last digit
    assert dt == pytest.approx(dt_design, abs=0.051 * 10 ** math.floor(math.log10(dt_design)))
    assert stable_dt(k, 0.0, m_eff) == pytest.approx(dt0_design, abs=0.051e-6)


@pytest.mark.parametrize("pair, m_eff, stable_at_paper_dt", [
    ("bag_bag", M_BAG / 2, False), ("particle_particle", M_DISC4 / 2, False),
    ("particle_wall", M_DISC4, True), ("particle_bag", M_BAG, True), ("bag_wall", M_BAG, False)])
def test_paper_dt_literal_table1(pair, m_eff, stable_at_paper_dt):
    # docs/design.md, "The damping-limited time step": at dt = 5e-7 s the literal
    # Table 1 oscillators of the bag link, the 4 mm disc pair and the bag-wall pair
    # blow up; disc-wall and bag-disc do not
    amp = leapfrog_amplitudes(TABLE1_KN[pair], TABLE1_ETA_N[pair], m_eff, 5e-7, 4000)
    if stable_at_paper_dt:
        assert len(amp) == 4000 and amp[-1] < 1e-3
    else:
        assert amp[-1] > 1e6
    assert (stable_dt(TABLE1_KN[pair], TABLE1_ETA_N[pair], m_eff) > 5e-7) == stable_at_paper_dt


# ---------------------------------------------------------------- series rule and pair table

def test_series_rule():
    assert series(2.0, 3.0) == pytest.approx(1.2, rel=1e-15)       # 6/5
    assert series(3.0, 2.0) == series(2.0, 3.0)
    assert series(5.0, 5.0) == pytest.approx(2.5, rel=1e-15)
    assert series(0.0, 7.0) == 7.0 and series(7.0, 0.0) == 7.0      # 0: the other side
    assert series(0.0, 0.0) == 0.0


def test_pair_table_reproduces_table1_kn():
    p = load_preset("paper")
    assert p.numerics.stiffness_scale == 1.0          # paper preset: unscaled stiffnesses
    table = pair_table(p.contacts)
    for pair in ("particle_particle", "bag_bag", "particle_wall", "bag_wall"):
        assert table[pair]["kn"] == pytest.approx(TABLE1_KN[pair], rel=1e-14), pair
    # particle-bag cannot be reproduced: series(2 x 9e9, 2 x 9e8)
    #   = 1.8e10 * 1.8e9 / 1.98e10 = 18/11 * 1e9 = 1.63636e9 N/m
    assert table["particle_bag"]["kn"] == pytest.approx(18.0 / 11.0 * 1e9, rel=1e-14)
    assert set(table) == set(PAIR_KINDS)


def test_pair_table_other_entries():
    p = load_preset("paper")
    fd = p.numerics.damping_scale
    table = pair_table(p.contacts)
    # particle-particle eta_n reproduced (scaled by the preset's damping_scale)
    assert table["particle_particle"]["eta_n"] == pytest.approx(7.9e4 * fd, rel=1e-14)
    assert table["particle_particle"]["ks"] == pytest.approx(1.2e8, rel=1e-14)
    # friction: 0.29 where no bag particle is involved, else 0
    assert table["particle_particle"]["mu"] == pytest.approx(0.29)
    assert table["particle_wall"]["mu"] == pytest.approx(0.29)
    for pair in ("bag_bag", "particle_bag", "bag_wall"):
        assert table[pair]["mu"] == 0.0
    assert table["bag_bag"]["ks"] == 0.0
    # per unit thickness: a thicker scene scales every k and eta linearly
    t2 = pair_table(p.contacts, thickness=2.5)
    for pair in table:
        for key in ("kn", "ks", "eta_n", "eta_s"):
            assert t2[pair][key] == pytest.approx(2.5 * table[pair][key], rel=1e-14)
        assert t2[pair]["mu"] == table[pair]["mu"]


# ---------------------------------------------------------------- oscillators, critical_dt

def _independent_oscillators(p):
    g, c = p.geometry, p.contacts
    t = g.thickness_m
    m_disc = RHO * math.pi * (g.d_min_m / 2) ** 2 * t
    m_bag = RHO * p.numerics.bag_density_scale * math.pi * (g.bag_particle_diameter_m / 2) ** 2 * t
    table = pair_table(c, t)
    m_eff = {"particle_particle": m_disc / 2, "bag_bag": m_bag / 2,
             "particle_bag": m_disc * m_bag / (m_disc + m_bag), "particle_wall": m_disc,
             "bag_wall": m_bag}
    out = {pair: (table[pair]["kn"], table[pair]["eta_n"], m_eff[pair]) for pair in m_eff}
    out["bag_link"] = (p.bag.link_kn * t, p.bag.link_eta_n * t, m_bag / 2)
    return out


@pytest.mark.parametrize("name", ["smoke", "fast", "paper"])
def test_oscillators_and_critical_dt(name):
    p = load_preset(name)
    osc = oscillators(p)
    ref = _independent_oscillators(p)
    assert set(osc) == set(ref)
    for key, (k, eta, m) in ref.items():
        assert osc[key][:3] == pytest.approx((k, eta, m), rel=1e-12), key
        assert osc[key][3] == pytest.approx(stable_dt(k, eta, m), rel=1e-12), key
    dts = {key: stable_dt(*v) for key, v in ref.items()}
    lim = min(dts, key=dts.get)
    dt, which = critical_dt(p)
    assert which == lim
    assert dt == pytest.approx(dts[lim], rel=1e-12)
    assert all(dt <= v for v in dts.values())


@pytest.mark.parametrize("name", ["smoke", "fast", "paper"])
def test_preset_time_step_is_stable_for_every_oscillator(name):
    # the run's dt, integrated by leapfrog for each of the scene's oscillators, stays bounded
    p = load_preset(name)
    dt = time_step(p)
    if p.numerics.dt_s > 0:
        assert dt == p.numerics.dt_s
    else:
        assert dt == pytest.approx(p.numerics.dt_safety * critical_dt(p)[0], rel=1e-14)
    for key, (k, eta, m) in _independent_oscillators(p).items():
        amp = leapfrog_amplitudes(k, eta, m, dt, 3000)
        assert len(amp) == 3000 and amp.max() < 10.0, key
