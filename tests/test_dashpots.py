"""The dashpots' physical reading (bagmodel.dashpots) against integration and Table 1.

Reference for the restitution: a leapfrog integration of one collision of the linear
spring-dashpot with YADE's no-attraction rule (ViscElPhys: a negative normal force is
set to zero), at 20 000 steps per undamped period.
"""
import math
import subprocess
import sys

import pytest

from bagmodel.dashpots import (critical_mass, damping_ratio, dashpot_table, paper_damping_scale,
                               reference_disc, reference_pair_zeta, restitution, viscous_share)
from bagmodel.parameters import load_preset

# Table 1 of the paper (per unit thickness), typed in from the paper: (k, eta) per pair and direction
TABLE1 = {("particle_particle", "n"): (9.0e9, 7.9e4), ("particle_particle", "s"): (1.2e8, 9.0e3),
          ("bag_bag", "n"): (9.0e8, 4.3e3),
          ("particle_bag", "n"): (9.0e8, 2.5e3), ("particle_bag", "s"): (1.4e7, 1.2e4),
          ("particle_wall", "n"): (1.8e10, 1.1e5), ("particle_wall", "s"): (2.4e8, 1.2e4),
          ("bag_wall", "n"): (1.8e9, 3.5e4), ("bag_wall", "s"): (2.8e7, 4.3e2)}


def collide(zeta, steps_per_period=20000):
    """Exit over entry speed of one leapfrog collision (k = m = 1), force clipped at 0."""
    k = m = 1.0
    eta = 2.0 * zeta * math.sqrt(k * m)
    dt = 2.0 * math.pi / steps_per_period
    v = -1.0                  # velocity of the gap; approaching
    overlap = 0.0
    while True:
        force = max(0.0, k * overlap + eta * (-v))     # pushes the bodies apart
        v += dt * force / m
        overlap -= dt * v
        if overlap <= 0.0:
            return v / 1.0


@pytest.mark.parametrize("zeta", [0.02, 0.16, 0.5, 0.9, 1.0, 1.5, 3.2, 10.0])
def test_restitution_matches_an_integrated_collision(zeta):
    # the integration agrees to < 1e-4 absolute; 1 % relative also holds where e is small
    assert restitution(zeta) == pytest.approx(collide(zeta), rel=1e-2, abs=1e-4)


def test_restitution_is_above_the_textbook_value_that_lets_the_dashpot_pull():
    for zeta in (0.05, 0.2, 0.5, 0.8):
        textbook = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
        assert restitution(zeta) > textbook
    # small damping: both -> 1 - π ζ
    assert restitution(1e-4) == pytest.approx(1 - math.pi * 1e-4, rel=1e-6)
    # continuous through critical damping
    assert restitution(1 - 1e-6) == pytest.approx(math.exp(-2), rel=1e-4)
    assert restitution(1 + 1e-6) == pytest.approx(math.exp(-2), rel=1e-4)
    with pytest.raises(ValueError, match="zeta"):
        restitution(-0.1)


def test_critical_mass_is_where_the_damping_ratio_is_one():
    for k, eta in TABLE1.values():
        assert damping_ratio(k, eta, critical_mass(k, eta)) == pytest.approx(1.0, rel=1e-12)


def test_table1_dashpots_are_critical_damping_at_the_mass_of_a_disc_or_a_bag_particle():
    """docs/model.md ("The dashpots"): seven of Table 1's nine non-zero η are 2√(m k),
    five for m = 0.150-0.173 kg/m (a disc of 8.4-9.0 mm at 2700 kg/m³) and two for the
    0.9 mm bag particle's 0.0017 kg/m; bag-bag η_n and particle-bag η_s are not."""
    masses = {key: critical_mass(k, eta) for key, (k, eta) in TABLE1.items()}
    disc = {key for key, m in masses.items() if 0.149 <= m <= 0.175}
    assert disc == {("particle_particle", "n"), ("particle_particle", "s"), ("particle_wall", "n"),
                    ("particle_wall", "s"), ("bag_wall", "n")}
    m_bag_particle = 2700 * math.pi * 0.00045 ** 2
    bag = {key for key, m in masses.items() if abs(m / m_bag_particle - 1) < 0.05}
    assert bag == {("particle_bag", "n"), ("bag_wall", "s")}
    m_ref, d_ref = reference_disc(load_preset("paper").table1)
    assert m_ref == pytest.approx(7.9e4 ** 2 / (4 * 9.0e9), rel=1e-12)
    assert 8.9e-3 < d_ref < 9.1e-3
    d = [2 * math.sqrt(masses[k] / (2700 * math.pi)) for k in disc]
    assert 8.3e-3 < min(d) and max(d) < 9.1e-3


def test_paper_damping_scale_restores_table1_damping_ratio_between_reference_discs():
    for name in ("fast", "smoke", "paper"):
        p = load_preset(name)
        f = paper_damping_scale(p)
        n = p.numerics
        # the closed form for discs of the paper's density: size_scale x √stiffness_scale
        assert f == pytest.approx(n.size_scale * math.sqrt(n.stiffness_scale), rel=1e-9)
        # and the preset loaded at that scale has Table 1's ζ between its scaled reference
        # discs, computed here from the pair's k, η and the disc mass by hand
        q = load_preset(name, overrides={"damping_scale": f})
        d = 2 * math.sqrt(7.9e4 ** 2 / (4 * 9.0e9) / (2700 * math.pi)) * n.size_scale
        m_eff = 2700 * math.pi * (d / 2) ** 2 / 2
        zq = q.contacts.particle_particle.eta_n / (2 * math.sqrt(q.contacts.particle_particle.kn * m_eff))
        assert zq == pytest.approx(math.sqrt(2), rel=1e-9)      # Table 1: critical for one disc, √2 for a pair


def test_dashpot_table_of_fast():
    p = load_preset("fast")
    rows = {r["oscillator"]: r for r in dashpot_table(p, 100e3)}
    assert set(rows) == {"particle_particle", "bag_bag", "particle_bag", "particle_wall", "bag_wall",
                         "bag_link"}
    # the lightest disc pair by hand: two 6 mm discs (4 mm x 1.5) at 2700 kg/m³, Table 1's
    # particle-particle k x 0.1 and η x 0.05
    m_eff = 2700 * math.pi * 0.003 ** 2 / 2
    zeta = 7.9e4 * 0.05 / (2 * math.sqrt(9.0e9 * 0.1 * m_eff))
    pp = rows["particle_particle"]
    assert pp["zeta"] == pytest.approx(zeta, rel=1e-9)
    assert pp["restitution"] == pytest.approx(restitution(zeta), rel=1e-12)
    # Π = η ε̇ / σ with the scene's particle-particle η (Table 1 x damping_scale)
    assert pp["viscous_share"] == pytest.approx(7.9e4 * 0.05 * 0.4 / 100e3, rel=1e-9)
    assert pp["table1_critical_mass_kg_per_m"] == pytest.approx(7.9e4 ** 2 / (4 * 9.0e9), rel=1e-12)
    assert math.isnan(rows["bag_link"]["table1_critical_mass_kg_per_m"])


def test_viscous_share_is_per_unit_thickness():
    """η per metre of thickness: a slice 0.1 m thick has a tenth of the dashpot and a tenth
    of the force, so Π is the same (dashpot_table divides by the thickness)."""
    p = load_preset("fast")
    q = load_preset("fast", overrides={"geometry.thickness_m": 0.1})
    a = {r["oscillator"]: r for r in dashpot_table(p, 100e3)}
    b = {r["oscillator"]: r for r in dashpot_table(q, 100e3)}
    for name in a:
        assert b[name]["eta_n_N_s_per_m"] == pytest.approx(0.1 * a[name]["eta_n_N_s_per_m"], rel=1e-9)
        assert b[name]["viscous_share"] == pytest.approx(a[name]["viscous_share"], rel=1e-9)
        assert b[name]["zeta"] == pytest.approx(a[name]["zeta"], rel=1e-9)


def test_cli_prints_the_table_and_refuses_bad_input():
    ok = subprocess.run([sys.executable, "-m", "bagmodel.dashpots", "--preset", "fast"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert "needs damping_scale 0.474" in ok.stdout
    assert f"a strain rate of {0.029 / 0.4743:.3g} /s" in ok.stdout      # Π ∝ η ε̇: 0.029 /s x 1/0.474
    for args, word in ((["--preset", "nope"], "--preset='nope'"), (["--sigma3-kPa", "0"], "--sigma3-kPa=0.0"),
                       (["--paper-rate", "-1"], "--paper-rate=-1.0")):
        bad = subprocess.run([sys.executable, "-m", "bagmodel.dashpots", *args], capture_output=True, text=True)
        assert bad.returncode == 2
        lines = bad.stderr.strip().splitlines()
        assert len(lines) == 1 and word in lines[0], bad.stderr
