"""The control and measurement laws of bagmodel.control, without YADE: the PI wall servo
against its formula and in a closed loop with an elastic wall, the wall stiffness, the
top wall's ramp, interval means of wall forces, wall stresses, the inertial number."""
import math

import pytest

from bagmodel import control


def test_servo_displacement_formula():
    """e = (σ − σ_goal) A / K; I ← I + α_i e; d = α_p e + I (no clipping here)."""
    d, i = control.servo_displacement(110e3, 100e3, 0.3, 1.0, 3e6, 0.0, 0.01, 1.0)
    e = 10e3 * 0.3 / 3e6
    assert e == pytest.approx(1e-3)
    assert i == pytest.approx(0.01 * e, rel=1e-15)
    assert d == pytest.approx(0.5 * e + 0.01 * e, rel=1e-15)


def test_servo_displacement_is_capped_and_integral_too():
    d, i = control.servo_displacement(1e9, 0.0, 1.0, 1.0, 1.0, 0.0, 0.5, cap=1e-6)
    assert d == 1e-6 and i == 1e-6
    d, i = control.servo_displacement(-1e9, 0.0, 1.0, 1.0, 1.0, 0.0, 0.5, cap=1e-6)
    assert d == -1e-6 and i == -1e-6


def _loop(alpha_i, x, steps, cap=1.0):
    """A wall at x pressing on a linear spring (σ = K (0 − x)/A) under the servo; returns the
    relative stress errors."""
    K, A, goal, integral, errs = 4e6, 0.3, 150e3, 0.0, []
    for _ in range(steps):
        sigma = K * (0.0 - x) / A
        d, integral = control.servo_displacement(sigma, goal, A, 1.0, K, integral, alpha_i, cap)
        x += d
        errs.append(abs(sigma - goal) / goal)
    return errs


@pytest.mark.parametrize("alpha_i", [0.001, 0.1, 1.0, 2.9])
@pytest.mark.parametrize("x0", [-0.02, 0.05])
def test_servo_closed_loop_on_elastic_wall_converges(alpha_i, x0):
    """On an elastic wall the loop reaches σ_goal from too loose and too tight, for
    α_i inside the stability bound 4 − 2α_p = 3 (here up to 2.9), to 1e-9 relative."""
    assert _loop(alpha_i, x0, 30000)[-1] < 1e-9


def test_servo_beyond_the_stability_bound_diverges():
    """The bound is the real one: α_i = 3.1 (> 4 − 2α_p) grows without limit."""
    errs = _loop(3.1, -0.01, 200, cap=1e9)
    assert errs[-1] > 1e3 * errs[0]


def test_wall_stiffness_sums_springs_and_dashpots_with_floor():
    assert control.wall_stiffness([(1e6, 2.0), (3e6, 4.0)], 1e-6, 1.0) == pytest.approx(4e6 + 6e6)
    assert control.wall_stiffness([], 1e-6, 5e5) == 5e5


def test_ramp_velocity():
    assert control.ramp_velocity(0.2, 0, 100) == 0.0
    assert control.ramp_velocity(0.2, 25, 100) == pytest.approx(0.05)
    assert control.ramp_velocity(0.2, 100, 100) == 0.2
    assert control.ramp_velocity(0.2, 500, 100) == 0.2
    assert control.ramp_velocity(0.2, 1, 0) == 0.2


def test_force_averager_means_reset_and_state():
    a = control.ForceAverager(["top", "bottom"])
    assert a.take_mean() is None
    for f in (1.0, 2.0, 6.0):
        a.add("top", f)
        a.add("bottom", -f)
        a.count_step()
    saved = a.state()
    assert a.take_mean() == {"top": 3.0, "bottom": -3.0}
    assert a.take_mean() is None
    b = control.ForceAverager(["top", "bottom"])
    b.restore(saved)
    assert b.take_mean() == {"top": 3.0, "bottom": -3.0}


def test_wall_stresses():
    F = {"top": 30e3, "bottom": 34e3, "left": 20e3, "right": 22e3}
    s1, sl, sr = control.wall_stresses(F, 0.4, 0.2, 1.0)
    assert s1 == pytest.approx(32e3 / 0.4) and sl == pytest.approx(1e5) and sr == pytest.approx(1.1e5)
    assert control.wall_stresses(F, 0.4, 0.2, 1.0, confined=False)[1:] == (0.0, 0.0)


def test_inertial_number():
    assert control.inertial_number(0.4, 0.008, 2650.0, 1e5) == pytest.approx(0.4 * 0.008 * math.sqrt(0.0265))
