"""The Love–Weber stress of bagmodel.bag_stress against closed forms."""
import math

import numpy as np
import pytest

from bagmodel.bag_stress import (love_weber_stress, mobilised_friction_deg, polygon_area,
                                 principal_stresses)


@pytest.mark.parametrize("n", [3, 8, 64])
def test_disc_under_uniform_pressure_gives_that_pressure(n):
    # one disc of radius r loaded by n equal inward contact forces p (2 pi r / n):
    # Σ r n ⊗ (−p 2πr/n n) = −p π r² I, so over the disc's own area σ = p I (exact)
    r, p = 0.01, 2.5e5
    ang = 2 * np.pi * (np.arange(n) + 0.3) / n
    nrm = np.column_stack([np.cos(ang), np.sin(ang)])
    s = love_weber_stress(r * nrm, -p * 2 * np.pi * r / n * nrm, np.pi * r * r)
    np.testing.assert_allclose(s, p * np.eye(2), rtol=1e-12, atol=1e-9 * p)


def test_diametral_compression_and_principal_axes():
    # two opposite forces F along a direction θ on a disc: σ_major = 2 F r / A along θ, minor 0
    r, F, A, th = 0.02, 100.0, 1e-3, math.radians(30)
    n = np.array([math.cos(th), math.sin(th)])
    s = love_weber_stress([r * n, -r * n], [-F * n, F * n], A, thickness=0.5)
    s1, s3, ang = principal_stresses(s)
    assert s1 == pytest.approx(2 * F * r / (A * 0.5), rel=1e-12)
    assert s3 == pytest.approx(0.0, abs=1e-9)
    assert ang == pytest.approx(30.0, abs=1e-9)


def test_mobilised_friction_and_polygon_area():
    kp = (1 + math.sin(math.radians(24))) / (1 - math.sin(math.radians(24)))
    assert mobilised_friction_deg(kp * 100.0, 100.0) == pytest.approx(24.0, rel=1e-12)
    assert polygon_area([(0, 0), (0.4, 0), (0.4, 0.1), (0, 0.1)]) == pytest.approx(0.04, rel=1e-12)
