"""Tests of bagmodel.links: the tension-only bag-link kernel (docs/design.md, "The bag and its link law").

Expected values are computed by hand in the comments (Pythagorean triples so that
lengths and unit vectors are exact decimals).  Float tolerance: rel 1e-12 (abs
1e-12 N for values that must vanish) unless stated.
"""

import math

import numpy as np
import pytest

from bagmodel import links
from bagmodel.links import chain_indices, check_links, link_forces

REL = 1e-12
ABS = 1e-12


def run(pos, vel, first, second, L0, k, eta, strength=math.inf, intact=None):
    pos, vel = np.asarray(pos, float), np.asarray(vel, float)
    first, second = np.asarray(first), np.asarray(second)
    if intact is None:
        intact = np.ones(len(first), bool)
    T, F, nb = link_forces(pos, vel, first, second, np.asarray(L0, float), k, eta, strength, intact)
    return T, F, nb, intact


# ---------------------------------------------------------------- hand-computed tension

def test_two_particles_2d_spring_plus_dashpot():
    # d = (3, 4): L = 5, n = (0.6, 0.8); L0 = 4.9 -> stretch 0.1
    # relative velocity (0.3, 0.4) -> dL/dt = 0.18 + 0.32 = 0.5
    # F = 100*0.1 + 10*0.5 = 15 N; on particle 0: +15 n = (9, 12); on 1: (-9, -12)
    T, F, nb, intact = run([[0, 0], [3, 4]], [[0, 0], [0.3, 0.4]], [0], [1], [4.9], 100.0, 10.0)
    assert T[0] == pytest.approx(15.0, rel=REL)
    np.testing.assert_allclose(F, [[9.0, 12.0], [-9.0, -12.0]], rtol=REL, atol=ABS)
    assert not nb.any() and intact.all()


def test_two_particles_2d_translation_invariant():
    # same geometry shifted and with a common velocity added: same tension
    shift, common = np.array([10.0, -7.0]), np.array([2.0, 5.0])
    pos = np.array([[0, 0], [3, 4]], float) + shift
    vel = np.array([[0, 0], [0.3, 0.4]], float) + common
    T, F, _, _ = run(pos, vel, [0], [1], [4.9], 100.0, 10.0)
    assert T[0] == pytest.approx(15.0, rel=1e-10)
    np.testing.assert_allclose(F, [[9.0, 12.0], [-9.0, -12.0]], rtol=1e-10)


def test_three_particle_open_chain_3d_per_link_k_eta():
    # link a: 0 -> 1, d = (2, 3, 6), L = 7, n_a = d/7, L0 = 6.5 (stretch 0.5)
    # link b: 1 -> 2, d = (1, 2, 2), L = 3, n_b = d/3, L0 = 2.5 (stretch 0.5)
    # v1 = 0.7 n_a            -> dL_a/dt = 0.7
    # v2 = v1 - 0.3 n_b + w   (w = (2,-1,0) is normal to n_b) -> dL_b/dt = -0.3
    # k = (10, 20), eta = (1, 2):
    #   T_a = 10*0.5 + 1*0.7 = 5.7 ; T_b = 20*0.5 + 2*(-0.3) = 9.4
    na = np.array([2, 3, 6]) / 7.0
    nbv = np.array([1, 2, 2]) / 3.0
    pos = np.array([[0, 0, 0], [2, 3, 6], [3, 5, 8]], float)
    v1 = 0.7 * na
    v2 = v1 - 0.3 * nbv + np.array([2.0, -1.0, 0.0])
    vel = np.array([[0, 0, 0], v1, v2])
    T, F, nb, _ = run(pos, vel, [0, 1], [1, 2], [6.5, 2.5], np.array([10.0, 20.0]),
                      np.array([1.0, 2.0]))
    np.testing.assert_allclose(T, [5.7, 9.4], rtol=REL)
    expected = np.array([5.7 * na, -5.7 * na + 9.4 * nbv, -9.4 * nbv])
    np.testing.assert_allclose(F, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(F.sum(axis=0), 0.0, atol=1e-12)   # Newton's third law
    assert not nb.any()


def test_three_particle_chain_2d_one_slack_link():
    # 0 -> 1: d = (6, 8), L = 10, L0 = 9 -> T = k*1 = 50 (eta = 0)
    # 1 -> 2: d = (0, 2), L = 2, L0 = 3 -> slack, T = 0
    pos = [[0, 0], [6, 8], [6, 10]]
    T, F, _, _ = run(pos, np.zeros((3, 2)), [0, 1], [1, 2], [9.0, 3.0], 50.0, 0.0)
    np.testing.assert_allclose(T, [50.0, 0.0], rtol=REL, atol=ABS)
    np.testing.assert_allclose(F, [[30.0, 40.0], [-30.0, -40.0], [0.0, 0.0]], rtol=REL, atol=ABS)


# ---------------------------------------------------------------- slack and dashpot sign

@pytest.mark.parametrize("L0", [5.0, 5.5])      # L = 5: exactly at rest, and compressed
def test_no_force_when_not_stretched_even_if_separating(L0):
    # separating at 100 m/s: k(L-L0) + eta*rate would be > 0 for L0 = 5.5
    # (100*(-0.5) + 10*100 = 950 N) but L <= L0 means no link force at all
    T, F, nb, intact = run([[0, 0], [3, 4]], [[0, 0], [60.0, 80.0]], [0], [1], [L0], 100.0, 10.0)
    assert T[0] == 0.0
    assert np.all(F == 0.0)
    assert not nb.any() and intact.all()


def test_no_force_when_compressed_and_approaching():
    T, F, _, _ = run([[0, 0], [3, 4]], [[0, 0], [-0.3, -0.4]], [0], [1], [6.0], 100.0, 10.0)
    assert T[0] == 0.0 and np.all(F == 0.0)


def test_dashpot_sign():
    pos, L0, k, eta = [[0, 0], [3, 4]], [4.0], 100.0, 10.0     # stretch 1 -> k*stretch = 100 N
    n = np.array([0.6, 0.8])
    # separating at 2 m/s: 100 + 20 = 120 N
    T_sep, _, _, _ = run(pos, [[0, 0], 2 * n], [0], [1], L0, k, eta)
    # approaching at 2 m/s: 100 - 20 = 80 N
    T_app, F_app, _, _ = run(pos, [[0, 0], -2 * n], [0], [1], L0, k, eta)
    # approaching at 20 m/s: 100 - 200 < 0 -> clipped to 0, never compressive
    T_fast, F_fast, _, _ = run(pos, [[0, 0], -20 * n], [0], [1], L0, k, eta)
    assert T_sep[0] == pytest.approx(120.0, rel=REL)
    assert T_app[0] == pytest.approx(80.0, rel=REL)
    assert T_fast[0] == 0.0
    assert np.all(F_fast == 0.0)
    # the force on particle 0 pulls it towards particle 1 (tension), never pushes it away
    assert np.dot(F_app[0], n) > 0


def test_clip_applies_per_link():
    # ring 0 -> 1 -> 2 -> 0, every link stretched by 0.1 (k*stretch = 10 N), eta = 1
    pos = np.array([[0, 0], [4, 0], [2, 3]], float)
    first, second = chain_indices(3)
    L = np.hypot(*(pos[second] - pos[first]).T)
    vel = np.zeros((3, 2))
    vel[1] = [-20.0, -20.0]
    T, F, _, _ = run(pos, vel, first, second, L - 0.1, 100.0, 1.0)
    # link 0 (0->1): n = (1, 0), rate = -20 -> 10 - 20 < 0 -> clipped to 0
    # link 1 (1->2): n = (-2, 3)/sqrt(13), rel. velocity (20, 20) -> rate = 20/sqrt(13)
    # link 2 (2->0): no relative velocity -> 10
    np.testing.assert_allclose(T, [0.0, 10.0 + 20.0 / math.sqrt(13.0), 10.0], rtol=1e-10, atol=ABS)
    assert np.all(T >= 0.0)
    np.testing.assert_allclose(F.sum(axis=0), 0.0, atol=1e-10)


# ---------------------------------------------------------------- direction of the force

@pytest.mark.parametrize("dim", [2, 3])
def test_no_tangential_component(dim):
    # relative velocity normal to the line of centres: tension = k (L - L0) exactly
    # and the force is parallel to the line of centres
    if dim == 2:
        pos = np.array([[1.0, 2.0], [4.0, 6.0]])           # d = (3, 4), L = 5
        w = np.array([-4.0, 3.0])                          # normal to d
    else:
        pos = np.array([[0.0, 0.0, 0.0], [2.0, 3.0, 6.0]])  # L = 7
        w = np.array([3.0, -2.0, 0.0])                      # normal to d
    vel = np.zeros_like(pos)
    vel[1] = 7.0 * w
    L = np.linalg.norm(pos[1] - pos[0])
    T, F, _, _ = run(pos, vel, [0], [1], [L - 0.25], 40.0, 3.0)
    assert T[0] == pytest.approx(40.0 * 0.25, rel=1e-12)
    d = pos[1] - pos[0]
    # parallel: F x d = 0 (component of F normal to d vanishes)
    perp = F[0] - np.dot(F[0], d) / np.dot(d, d) * d
    assert np.linalg.norm(perp) <= 1e-12 * np.linalg.norm(F[0])
    assert np.linalg.norm(F[0]) == pytest.approx(10.0, rel=1e-12)


def test_newton_third_law_random_ring():
    rng = np.random.default_rng(7)
    n = 40
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pos = np.column_stack([np.cos(ang), np.sin(ang)]) + 0.01 * rng.standard_normal((n, 2))
    vel = rng.standard_normal((n, 2))
    first, second = chain_indices(n)
    L0 = 2 * np.sin(np.pi / n) * np.ones(n)          # rest chord of the unit circle
    T, F, _, _ = run(pos, vel, first, second, L0, 1e3, 5.0)
    assert (T > 0).any() and (T == 0).any()           # a mix of taut and slack links
    np.testing.assert_allclose(F.sum(axis=0), 0.0, atol=1e-9 * np.abs(F).max())
    # torque about the origin also vanishes (central pair forces)
    torque = pos[:, 0] * F[:, 1] - pos[:, 1] * F[:, 0]
    assert abs(torque.sum()) <= 1e-9 * np.abs(F).max()


# ---------------------------------------------------------------- rings via chain_indices

def test_chain_indices_ring_and_offset():
    f, s = chain_indices(4)
    assert f.tolist() == [0, 1, 2, 3] and s.tolist() == [1, 2, 3, 0]
    f, s = chain_indices(3, offset=5)
    assert f.tolist() == [5, 6, 7] and s.tolist() == [6, 7, 5]


def test_uniformly_stretched_ring_pulls_inward():
    # regular n-gon of radius R, rest chord for radius R0 < R:
    # each link T = k (2 R sin(pi/n) - 2 R0 sin(pi/n)); net force on each particle
    # = 2 T sin(pi/n) towards the centre.  Ring placed after 3 unrelated particles.
    n, R, R0, k, off = 12, 1.1, 1.0, 500.0, 3
    ang = 2 * np.pi * np.arange(n) / n
    ring = np.column_stack([R * np.cos(ang), R * np.sin(ang)])
    pos = np.vstack([np.full((off, 2), 50.0), ring])
    f, s = chain_indices(n, offset=off)
    check_links(len(pos), f, s)
    L0 = np.full(n, 2 * R0 * np.sin(np.pi / n))
    T, F, _, _ = run(pos, np.zeros_like(pos), f, s, L0, k, 0.0)
    T_hand = k * 2 * (R - R0) * np.sin(np.pi / n)
    np.testing.assert_allclose(T, T_hand, rtol=1e-12)
    np.testing.assert_allclose(F[:off], 0.0, atol=0)
    inward = -ring / R * (2 * T_hand * np.sin(np.pi / n))
    np.testing.assert_allclose(F[off:], inward, rtol=1e-10, atol=1e-10 * T_hand)


# ---------------------------------------------------------------- breakage

@pytest.mark.parametrize("factor, breaks", [(0.999, False), (1.001, True)])
def test_breakage_threshold(factor, breaks):
    S = 200.0
    k = 1000.0
    stretch = factor * S / k                    # k*stretch = factor*S
    pos = np.array([[0.0, 0.0], [3.0, 4.0]])
    T, F, nb, intact = run(pos, np.zeros((2, 2)), [0], [1], [5.0 - stretch], k, 0.0, strength=S)
    assert nb[0] == breaks
    assert intact[0] == (not breaks)
    if breaks:
        assert T[0] == 0.0 and np.all(F == 0.0)
    else:
        assert T[0] == pytest.approx(factor * S, rel=1e-9)


def test_strength_is_exceeded_not_reached():
    # T = 8 * (2 - 1) = 8 exactly (all binary-exact): equal to the strength -> stays
    pos = np.array([[0.0, 0.0], [2.0, 0.0]])
    T, _, nb, intact = run(pos, np.zeros((2, 2)), [0], [1], [1.0], 8.0, 0.0, strength=8.0)
    assert T[0] == 8.0 and not nb[0] and intact[0]


def test_dashpot_counts_towards_breakage():
    # spring part 150 N < S = 200 N, but separating at 10 m/s adds 10*10 = 100 N -> breaks
    pos = np.array([[0.0, 0.0], [3.0, 4.0]])
    vel = np.array([[0.0, 0.0], [6.0, 8.0]])
    T, _, nb, intact = run(pos, vel, [0], [1], [5.0 - 0.15], 1000.0, 10.0, strength=200.0)
    assert nb[0] and not intact[0] and T[0] == 0.0


def test_breakage_is_permanent_and_in_place():
    S, k = 200.0, 1000.0
    first, second = np.array([0]), np.array([1])
    intact = np.ones(1, bool)
    zero = np.zeros((2, 2))

    def step(L):
        pos = np.array([[0.0, 0.0], [L, 0.0]])
        return link_forces(pos, zero, first, second, np.array([1.0]), k, 0.0, S, intact)

    T, F, nb = step(1.1)                       # 100 N: intact
    assert T[0] == pytest.approx(100.0, rel=1e-9) and intact[0] and not nb[0]
    T, F, nb = step(1.3)                       # 300 N > S: breaks now
    assert nb[0] and not intact[0]             # the caller's array was updated in place
    assert T[0] == 0.0 and np.all(F == 0.0)
    T, F, nb = step(1.3)                       # still stretched: zero, not "newly" broken again
    assert T[0] == 0.0 and not nb[0] and not intact[0]
    T, F, nb = step(0.9)                       # unstretched
    assert T[0] == 0.0 and not intact[0]
    T, F, nb = step(1.05)                      # restretched below strength: stays broken
    assert T[0] == 0.0 and np.all(F == 0.0) and not nb[0] and not intact[0]


def test_only_the_overloaded_link_breaks():
    # open chain 0-1-2 on the x axis, link 0 stretched 0.3 (300 N), link 1 0.1 (100 N)
    pos = np.array([[0.0, 0.0], [1.3, 0.0], [2.4, 0.0]])
    T, F, nb, intact = run(pos, np.zeros((3, 2)), [0, 1], [1, 2], [1.0, 1.0], 1000.0, 0.0,
                           strength=200.0)
    assert nb.tolist() == [True, False] and intact.tolist() == [False, True]
    np.testing.assert_allclose(T, [0.0, 100.0], rtol=1e-9, atol=ABS)
    np.testing.assert_allclose(F, [[0, 0], [100.0, 0], [-100.0, 0]], rtol=1e-9, atol=1e-9)


def test_broken_on_entry_carries_no_force():
    pos = np.array([[0.0, 0.0], [3.0, 4.0]])
    intact = np.array([False])
    T, F, nb, _ = run(pos, np.zeros((2, 2)), [0], [1], [4.0], 100.0, 0.0, intact=intact)
    assert T[0] == 0.0 and np.all(F == 0.0) and not nb[0] and not intact[0]


# ---------------------------------------------------------------- check_links

def test_check_links_accepts_rings_and_chains():
    f1, s1 = chain_indices(5)
    f2, s2 = chain_indices(4, offset=5)
    assert check_links(9, np.r_[f1, f2], np.r_[s1, s2]) is None
    assert check_links(3, [0, 1], [1, 2]) is None        # open chain


@pytest.mark.parametrize("first, second, pattern", [
    ([0, 0, 2], [1, 2, 0], r"appears twice in first"),
    ([0, 1, 2], [1, 1, 0], r"appears twice in second"),
    ([0, 1, 2], [1, 2, 5], r"second holds an index outside \[0, 5\)"),
    ([-1, 1, 2], [1, 2, 3], r"first holds an index outside \[0, 5\)"),
    ([0, 1, 3], [1, 2, 3], r"joins a particle to itself"),
    ([0, 1], [1, 2, 3], r"same length"),
])
def test_check_links_errors(first, second, pattern):
    with pytest.raises(ValueError, match=pattern):
        check_links(5, first, second)


# ---------------------------------------------------------------- the ring form and BagChains

def _three_rings(seed):
    """Three 60-particle rings, each stretched or compressed a little, with noise and
    velocities whose dashpot force is of the order of the spring force."""
    rng = np.random.default_rng(seed)
    ang = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    ring = np.c_[np.cos(ang), 0.3 * np.sin(ang)] * 0.2
    rest = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    pos = np.concatenate([(1 + e) * ring + c for e, c in zip((1e-3, -5e-4, 5e-4), ((0, 0), (0, 0.2), (0, 0.4)))])
    pos += rng.normal(scale=1e-6, size=pos.shape)
    return pos, [rest] * 3, rng


@pytest.mark.parametrize("ring_path", [True, False])
def test_ring_forces_equal_link_forces_bit_for_bit(ring_path):
    """ring_forces through its ring fast path and through the general scatter path (forced):
    equal to link_forces, tensions, forces and breaks, with no tolerance."""
    pos, rests, rng = _three_rings(3)
    ch = links.BagChains([60] * 3, rests, 9e8 * 2e-3, 20.0, 30.0)
    ch.intact[[5, 6, 100]] = False
    plan = links.ring_plan(ch.first, ch.second)
    assert plan[0] is True
    if not ring_path:
        plan = (False, None)
    for _ in range(5):
        x = pos + rng.normal(scale=2e-6, size=pos.shape)
        v = rng.normal(scale=0.3, size=pos.shape)
        intact_ref = ch.intact.copy()
        t_ref, f_ref, new_ref = links.link_forces(x, v, ch.first, ch.second, ch.rest, ch.k, ch.eta,
                                                  ch.strength, intact_ref)
        t, fx, fy, new = links.ring_forces(x[:, 0], x[:, 1], v[:, 0], v[:, 1], ch.first, ch.second,
                                           plan, ch.rest, ch.k, ch.eta, ch.strength, ch.intact)
        assert np.array_equal(t, t_ref) and np.array_equal(new, new_ref)
        assert np.array_equal(fx, f_ref[:, 0]) and np.array_equal(fy, f_ref[:, 1])
        assert np.array_equal(ch.intact, intact_ref)
    assert new_ref.any() or (~ch.intact).sum() > 3       # some links broke during the run


def test_ring_plan_detects_non_rings():
    assert links.ring_plan([0, 1, 2], [1, 2, 0])[0] is True
    assert links.ring_plan([0, 1], [1, 2])[0] is False          # an open chain
    assert links.ring_plan([1, 0, 2], [0, 2, 1])[0] is False    # first not 0..n-1


def test_bag_chains_update_bookkeeping():
    """BagChains.update: velocity (x_n − x_{n−1})/dt (zero at the first call), forces equal to
    link_forces with that velocity, tension sums, interval means per bag, the running
    maximum (reset by take_max_tension), slack and broken counts, state round trip."""
    pos, rests, rng = _three_rings(7)
    k, eta, S, dt = 9e8 * 2e-3, 20.0, 5e3, 1e-6
    ch = links.BagChains([60] * 3, rests, k, eta, S)
    p0 = pos.copy()
    fx, fy = ch.update(p0, dt)
    _, f0, _ = links.link_forces(p0, np.zeros_like(p0), ch.first, ch.second, ch.rest, k, eta, S,
                                 np.ones(180, bool))
    assert np.array_equal(fx, f0[:, 0]) and np.array_equal(fy, f0[:, 1])
    p1 = p0 + rng.normal(scale=1e-7, size=p0.shape)
    t0 = ch.tension.copy()
    saved = ch.state()
    fx, fy = ch.update(p1, dt)
    t_ref, f1, _ = links.link_forces(p1, (p1 - p0) / dt, ch.first, ch.second, ch.rest, k, eta, S,
                                     np.ones(180, bool))
    assert np.array_equal(fx, f1[:, 0]) and np.array_equal(ch.tension, t_ref)
    assert ch.n_sum == 2
    np.testing.assert_allclose(ch.tension_sum, t0 + t_ref, rtol=0, atol=0)
    per_bag = np.array([(t0 + t_ref)[60 * b:60 * (b + 1)].mean() / 2 for b in range(3)])
    assert ch.take_max_tension() == pytest.approx(max(t0.max(), t_ref.max()), rel=0)
    assert ch.take_max_tension() == 0.0
    np.testing.assert_allclose(ch.take_mean_tension(), per_bag, rtol=1e-12)
    assert ch.n_sum == 0
    assert ch.slack() == int((ch.tension <= 0).sum()) and 0 < ch.slack() < 180   # bag 1 is compressed
    assert ch.broken() == 0
    again = links.BagChains([60] * 3, rests, k, eta, S)
    again.restore(saved)
    fx2, _ = again.update(p1, dt)
    assert np.array_equal(fx2, fx)


def test_bag_chains_break_raises_running_max_to_the_strength():
    """A link that breaks mid-interval passed the strength: the interval's maximum is at least S."""
    pos, rests, _ = _three_rings(1)
    ch = links.BagChains([60] * 3, rests, 9e8 * 2e-3, 0.0, 10.0)
    ch.update(pos * 1.01, 1e-6)            # 1 % stretch: far above 10 N
    assert ch.new_breaks > 0 and ch.broken() == ch.new_breaks
    assert ch.take_max_tension() >= 10.0
