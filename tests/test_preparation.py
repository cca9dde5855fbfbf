"""Bags made before the test, and loading by strain rate, in tiny YADE scenes.

- A bag is filled inside its fixed outline to the bag's own filling pressure,
  before the fill and σ3 exist: its state after filling must not depend on σ3
  (0, 100, 300 kPa) or on the test it goes into.
- The top wall is driven at ε̇ h0: one bag (unconfined) and three bags (confined)
  are sheared at the same axial strain rate, measured from the wall positions.

Scenes run inside the pytest process (see tests/test_yade_links.py); `tiny`
preset, consolidation shortened (the tests need a prepared scene, not a converged one).
"""
import math
import os
import sys

import numpy as np
import pytest

ya = pytest.importorskip(
    "bagmodel.yade_adapter",
    reason="YADE cannot be imported (needs the Debian yade package and /usr/bin/python3)")

from yade_scripts.scene import BiaxialTest  # noqa: E402

from bagmodel.parameters import load_preset  # noqa: E402

TINY = load_preset("tiny", overrides={"consolidation_max_steps": 1500, "growth_steps": 900})


def filled(sigma3, n_bags, delta=0.0):
    """(scale, area fraction) of each bag after filling: disc area / outline polygon area."""
    t = BiaxialTest(TINY, delta, sigma3, n_bags=n_bags, seed=1, log=lambda m: None)
    t.build()
    t.grow()
    out = []
    for k, ids in enumerate(t.state.bag_disc_ids):
        from yade import O
        xy = t.state.layout.bags[k].outline
        x, y = xy[:, 0], xy[:, 1]
        area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        discs = sum(math.pi * O.bodies[i].shape.radius ** 2 for i in ids)
        out.append((t.state.growth_scale[f"bag{k}"], discs / area))
    return out


def test_bag_fill_does_not_depend_on_sigma3():
    ref = filled(100, 3)
    assert all(0.3 < f < 0.9 for _, f in ref)
    for s3 in (0, 300):
        got = filled(s3, 3)
        # σ3 never enters the filling stage: the same state to round-off
        for (s_ref, f_ref), (s, f) in zip(ref, got):
            assert s == s_ref, (s3, s, s_ref)
            assert f == pytest.approx(f_ref, rel=1e-12), s3


def test_bag_fill_same_in_one_bag_and_three_bag_tests():
    # the single bag is another random packing of the same discs: its filled state
    # matches the three-bag stack's bags within their spread (area fraction ± 0.03)
    three = [f for _, f in filled(100, 3)]
    one = [f for _, f in filled(0, 1)]
    assert abs(one[0] - np.mean(three)) < max(0.03, 2 * np.std(three)), (one, three)


def sheared(sigma3, n_bags, steps=600):
    """(strain rate asked, strain rate measured from the top wall) after the ramp."""
    from yade import O
    t = BiaxialTest(TINY, 0.0, sigma3, n_bags=n_bags, seed=1, log=lambda m: None)
    t.build()
    t.grow()
    t.consolidate()
    t.start_shear()
    t.run(t.top_driver.ramp_steps + 5, "shear")
    h1 = t.box()[1]
    t.run(steps, "shear")
    h2 = t.box()[1]
    return t.state.strain_rate, (h1 - h2) / (t.state.h0 * steps * O.dt), t.state.h0


def test_one_bag_and_three_bags_are_sheared_at_the_same_strain_rate():
    asked = TINY.numerics.axial_strain_rate_per_s
    r1, m1, h1 = sheared(0, 1)
    r3, m3, h3 = sheared(100, 3)
    assert r1 == r3 == asked
    # the two specimens differ in height by a factor of about three ...
    assert h3 / h1 > 2.0
    # ... yet the wall moves at ε̇ h0 in both: measured rates within 1e-9 of ε̇
    assert m1 == pytest.approx(asked, rel=1e-9)
    assert m3 == pytest.approx(asked, rel=1e-9)


# consolidated to equilibrium (the stiffening must not be mistaken for more consolidation)
SOFT = load_preset("tiny", overrides={"consolidation_max_steps": 6000, "growth_steps": 900})
SOFT_THEN_STIFF = load_preset("tiny", overrides={"consolidation_max_steps": 6000, "growth_steps": 900,
                                                 "stiffness_scale": 1.0, "prep_stiffness_scale": 0.1})


def prepared(preset):
    from yade import O
    t = BiaxialTest(preset, 0.0, 100, n_bags=3, seed=1, log=lambda m: None)
    t.build()
    t.grow()
    t.consolidate()
    xy = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in t.state.disc_ids])
    return t, xy


def test_prepared_soft_then_stiffened_keeps_the_packing_and_has_the_test_contacts(monkeypatch):
    """prep_stiffness_scale: the specimen is prepared exactly as with the soft preset
    (same dt, same positions to round-off), then every contact and material carries the
    test's k (Table 1 here) at the test's time step, σ3 held, the packing kept."""
    from yade import O
    from bagmodel import contacts as ct
    from yade_scripts import prepare
    monkeypatch.setattr(prepare, "STIFFEN_CHUNK", 100)   # 20 x 100 steps: enough for a tiny scene
    _, xy_soft = prepared(SOFT)                       # tiny: stiffness_scale 0.1
    t, xy = prepared(SOFT_THEN_STIFF)
    assert t.state.dt == ct.time_step(SOFT)
    assert np.array_equal(xy, xy_soft)
    t.stiffen()
    thick = SOFT_THEN_STIFF.geometry.thickness_m
    table = ct.pair_table(SOFT_THEN_STIFF.contacts, thick)
    kinds = ct.kind_materials(SOFT_THEN_STIFF.contacts)
    for mid, (kind, _bag) in ya.material_kinds(t.state.mats).items():
        assert O.materials[mid].kn == pytest.approx(kinds[kind].kn * thick, rel=1e-12)
    pair_of = ya.pair_of_materials(t.state.mats)
    n = 0
    for it in O.interactions:
        if not it.isReal:
            continue
        pair = pair_of(O.bodies[it.id1].material.id, O.bodies[it.id2].material.id)
        assert it.phys.kn == pytest.approx(table[pair]["kn"], rel=1e-9), pair
        assert it.phys.ks == pytest.approx(table[pair]["ks"], rel=1e-9, abs=1e-12), pair
        n += 1
    assert n > 100
    assert table["particle_particle"]["kn"] == pytest.approx(10 * ct.pair_table(SOFT.contacts, thick)
                                                             ["particle_particle"]["kn"], rel=1e-12)
    assert O.dt == t.state.dt == ct.time_step(SOFT_THEN_STIFF) < ct.time_step(SOFT)
    s = t.state.stiffening
    assert s["kn_ratio"] == pytest.approx(10.0) and s["dt_prep_s"] == ct.time_step(SOFT)
    # σ3 held: wall stresses (means over the last chunk) back within 5 % of 100 kPa
    assert s["stress_error"] < 0.05, s
    assert s["converged"] == (s["stress_error"] < SOFT_THEN_STIFF.numerics.stress_tol and
                              s["unbalanced"] < SOFT_THEN_STIFF.numerics.unbalanced_tol)
    # the packing is kept: the bags' and the fill's area fractions move by less than 0.01
    before, after = t.state.soft_prepared_state, t.preparation_state()
    for a, b in zip(before["bag_area_fraction"], after["bag_area_fraction"]):
        assert abs(a - b) < 0.01
    assert abs(before["fill_area_fraction"] - after["fill_area_fraction"]) < 0.01


def test_a_preset_prepared_with_its_own_contacts_is_not_stiffened():
    from yade import O
    t, _ = prepared(TINY)
    kn = [it.phys.kn for it in O.interactions if it.isReal]
    t.stiffen()
    assert t.state.stiffening is None and t.state.soft_prepared_state is None
    assert [it.phys.kn for it in O.interactions if it.isReal] == kn


def test_touching_bag_particles_reach_the_scene_with_the_bag_of_before():
    """geometry.bag_particle_spacing=touching, as YADE builds it: each bag has the preset's
    count of bag particles, neighbours 5 % of a diameter apart (surface to surface, 1e-9 m),
    and the links the scene runs keep the bag's J (k L0 = J, 1e-12)."""
    from yade import O
    from bagmodel.parameters import TOUCHING_PITCH
    p = load_preset("tiny", overrides={"consolidation_max_steps": 1500, "growth_steps": 900,
                                       "geometry.bag_particle_spacing": "touching"})
    t = BiaxialTest(p, 0.0, 100, n_bags=3, seed=1, log=lambda m: None)
    t.build()
    d = p.geometry.bag_particle_diameter_m
    for ids in t.state.bag_particle_ids:
        assert len(ids) == p.geometry.bag_particles
        xy = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in ids])
        r = np.array([O.bodies[i].shape.radius for i in ids])
        assert np.allclose(r, d / 2, rtol=0, atol=1e-12)
        gap = np.hypot(*(np.roll(xy, -1, axis=0) - xy).T) - d
        assert gap.max() <= (TOUCHING_PITCH - 1) * d + 1e-9
    links = t.links
    J = p.bag.axial_stiffness_N_per_m * p.geometry.thickness_m
    assert np.allclose(np.asarray(links.k, float) * links.rest, J, rtol=1e-12)
