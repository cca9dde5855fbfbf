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
