"""The optimised BagLinks engine gives the kernel's numbers exactly (bit for bit).

BagLinks.step (bagmodel/yade_adapter.py) reads positions through
Vector3.__getinitargs__, runs the law on 1-D arrays and skips the addF of particles
whose net force is zero (docs/benchmarks.md).  None of that may change a result: on a
three-bag scene with every regime of the law present at once (taut, slack, taut but
clipped by a closing dashpot, broken before, breaking during the run), the forces YADE
holds after each step must be *equal* to bagmodel.links.link_forces on the positions
read before the step and the engine's velocities (x_n - x_{n-1})/dt -- no tolerance.
Likewise tensions, intact flags, break counts and the tension sums.

Scene: kinematic discs (they move at fixed random velocities), links far from contact
(no contact forces: YADE's force is the link force alone), paper link law.
"""
import math

import numpy as np
import pytest

ya = pytest.importorskip(
    "bagmodel.yade_adapter",
    reason="YADE cannot be imported (needs the Debian yade package and /usr/bin/python3)")

from yade import O, Vector3  # noqa: E402
from yade.wrapper import ViscElMat  # noqa: E402

from bagmodel.geometry import bag_outline  # noqa: E402
from bagmodel.links import link_forces  # noqa: E402

from link_scene import link_engines  # noqa: E402
from link_law_constants import DT, ETA, K, MASS, P, R, RHO, STRENGTH, T  # noqa: E402,F401


def pos(ids):
    return np.array([[O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]] for i in ids])


def forces3(ids):
    return np.array([tuple(O.forces.f(i)) for i in ids])


def three_bags(seed=3):
    """Three 480-particle bags: stretched 0.1 %, compressed 0.05 %, stretched 0.05 %, each
    with position noise of the order of the stretch and velocities whose dashpot force is
    of the order of the spring force."""
    rng = np.random.default_rng(seed)
    outline, spacing = bag_outline(480, 0.4, 0.1, 0.01)
    assert spacing > 2 * R * 1.5
    rest = np.hypot(*(np.roll(outline, -1, axis=0) - outline).T)
    pts, bags, rests = [], [], []
    for b, (e, c) in enumerate(zip((1e-3, -5e-4, 5e-4), ((0, 0), (0.02, 0.2), (-0.03, 0.4)))):
        p = np.asarray(c) + (1 + e) * outline + rng.normal(scale=1e-6, size=outline.shape)
        bags.append(list(range(b * 480, (b + 1) * 480)))
        pts.append(p)
        rests.append(rest)
    pts = np.concatenate(pts)
    vel = rng.normal(scale=0.2, size=pts.shape)
    O.reset()
    mat = O.materials.append(ViscElMat(kn=2 * K, ks=0.0, cn=0.0, cs=0.0, frictionAngle=0.0,
                                       density=RHO))
    ids = [ya.add_disc(float(x), float(y), R, mat, RHO, T, dynamic=False) for x, y in pts]
    for i, v in zip(ids, vel):
        O.bodies[i].state.vel = Vector3(float(v[0]), float(v[1]), 0.0)
    # a strength inside the range of the tensions: some links break during the run
    links = ya.BagLinks([[ids[j] for j in b] for b in bags], rests, K, ETA, 1.2e3)
    links.intact[[5, 6, 700, 1300]] = False
    ya.register("bag_links", links)
    O.engines = link_engines()
    O.dt = DT
    return ids, links


def test_read_equals_component_reads():
    ids, links = three_bags()
    x = links.read()
    assert x.shape == (1440, 2) and x.dtype == np.float64 and x.flags.c_contiguous
    assert np.array_equal(x, pos(ids))


def test_engine_equals_kernel_bit_for_bit():
    ids, links = three_bags()
    first, second, rest = links.first.copy(), links.second.copy(), links.rest.copy()
    intact = links.intact.copy()
    tsum = np.zeros(len(rest))
    breaks = 0
    seen = dict(taut=0, slack=0, clipped=0, broken_before=int((~intact).sum()), breaking=0)
    prev = None
    for step in range(30):
        x = pos(ids)
        v = np.zeros_like(x) if prev is None else (x - prev) / DT
        prev = x
        d = x[second] - x[first]
        L = np.sqrt((d * d).sum(axis=1))
        rate = ((v[second] - v[first]) * (d / L[:, None])).sum(axis=1)
        seen["clipped"] += int(((L > rest) & (K * (L - rest) + ETA * rate < 0) & intact).sum())
        seen["slack"] += int(((L <= rest) & intact).sum())
        O.step()
        tension, f_kernel, new = link_forces(x, v, first, second, rest, K, ETA, links.strength,
                                             intact)
        breaks += int(new.sum())
        tsum += tension
        seen["taut"] += int((tension > 0).sum())
        seen["breaking"] += int(new.sum())
        f = forces3(ids)
        assert np.array_equal(f[:, :2], f_kernel), f"step {step}"
        assert np.all(f[:, 2] == 0.0)
        assert np.array_equal(links.tension, tension)
        assert np.array_equal(links.intact, intact)
        assert links.new_breaks == breaks
        assert np.array_equal(links.tension_sum, tsum)
        assert np.array_equal(links.prev_pos, x)
    assert not any(i.isReal for i in O.interactions)      # the forces are the links' alone
    for k, n in seen.items():                               # every regime was exercised
        assert n > 0, k
    assert links.n_sum == 30


def test_state_restore_round_trip_continues_identically():
    """state()/restore() into a fresh BagLinks mid-run: the next steps match exactly."""
    ids, links = three_bags(seed=5)
    O.run(5, True)
    st = links.state()
    ref = []
    for _ in range(3):
        O.step()
        ref.append(forces3(ids))
    # replay from the saved engine state with the positions of step 5
    ids, fresh = three_bags(seed=5)
    O.run(5, True)
    again = ya.BagLinks([ids[b * 480:(b + 1) * 480] for b in range(3)], [fresh.rest[:480]] * 3,
                        K, ETA, fresh.strength)
    again.restore(st)
    ya.register("bag_links", again)
    for r in ref:
        O.step()
        assert np.array_equal(forces3(ids), r)
    assert math.isclose(again.mean_tension().sum(), links.mean_tension().sum(), rel_tol=0,
                        abs_tol=0)
