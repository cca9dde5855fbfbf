"""The native (WirePM) bag-link option, yade_scripts/native_links.py, in tiny YADE scenes.

What it must give (a faster backend is an option whose accuracy cost is measured, never a silent
substitute: docs/design.md, "The bag and its link law"):
k ΔL in tension along the line of centres, exactly 0 in compression, breaking for good
at k ΔL > S, an interaction that persists while the spheres are far apart, and the
kernel's forces when the kernel has no dashpot (η = 0).  What it leaves out (no
dashpot) is checked too, so that the documentation stays true.

Scenes as in test_yade_links.py (kinematic discs, ViscElMat contacts, thickness 1 m,
link law of the "paper" preset).  Two-particle bags are rings 0->1->0: the closing
link is marked broken before install() (a pair carries one interaction).
"""
import math
import os
import sys

import numpy as np
import pytest

ya = pytest.importorskip(
    "bagmodel.yade_adapter",
    reason="YADE cannot be imported (needs the Debian yade package and /usr/bin/python3)")

from yade_scripts import native_links as nl  # noqa: E402
from yade import O, Vector3  # noqa: E402
from yade.wrapper import ViscElMat, WirePhys  # noqa: E402

from bagmodel.geometry import bag_outline  # noqa: E402
from bagmodel.links import link_forces  # noqa: E402

from link_scene import link_engines  # noqa: E402
from link_law_constants import DT, ETA, K, MASS, P, R, RHO, STRENGTH, T  # noqa: E402,F401
L0 = 5 * R
DIR = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])
A0 = np.array([0.01, -0.02])


def build(points, rests, dynamic=False, vel=None, bags=None, eta=ETA):
    O.reset()
    mat = O.materials.append(ViscElMat(kn=2 * K, ks=0.0, cn=0.0, cs=0.0, frictionAngle=0.0,
                                       density=RHO))
    ids = [ya.add_disc(float(x), float(y), R, mat, RHO, T, dynamic=dynamic) for x, y in points]
    if vel is not None:
        for i, v in zip(ids, vel):
            O.bodies[i].state.vel = Vector3(float(v[0]), float(v[1]), 0.0)
    bags = bags or [list(range(len(ids)))]
    links = ya.BagLinks([[ids[j] for j in b] for b in bags], rests, K, eta, STRENGTH)
    ya.register("bag_links", links)
    O.engines = link_engines(label="bagLinkEngine")
    O.dt = DT
    return ids, links


def pair(stretch, vel_b=(0.0, 0.0)):
    """A at A0, B kinematic at A0 + (L0 + stretch) DIR moving at vel_b; native link A-B."""
    ids, links = build([A0, A0 + (L0 + stretch) * DIR], [np.array([L0, 1.0])],
                       vel=[(0.0, 0.0), vel_b])
    links.intact[1] = False                          # the closing link 1->0: same pair
    assert nl.install(links) == 1
    return ids, links


def forces(ids):
    return np.array([(O.forces.f(i)[0], O.forces.f(i)[1]) for i in ids])


def link_of(ids):
    return O.interactions[ids[0], ids[1]]


def test_pull_gives_k_dl_every_step():
    dl = 1e-5
    ids, links = pair(dl)
    for _ in range(3):
        O.step()
        fa, fb = forces(ids)
        assert np.linalg.norm(fa - K * dl * DIR) <= 1e-9 * K * dl
        assert np.linalg.norm(fb + K * dl * DIR) <= 1e-9 * K * dl
        assert isinstance(link_of(ids).phys, WirePhys)
    assert links.active is False and O.engines[3].dead


def test_compression_gives_exact_zero():
    ids, _ = pair(-1e-5)
    for _ in range(3):
        O.step()
        assert np.all(forces(ids) == 0.0)
        assert link_of(ids).isReal                  # slack, not broken


def test_no_dashpot():
    """B moves away at 1 m/s: the force is k(L - L0) of the positions at the step start,
    with no η dL/dt term (the Python engine would add η v, which is > 1e-3 of it)."""
    dl, v = 1e-5, 1.0
    ids, _ = pair(dl, vel_b=v * DIR)
    O.step()
    x = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in ids])
    stretch = np.linalg.norm(x[1] - x[0]) - L0
    O.step()
    fa, _ = forces(ids)
    assert fa @ DIR == pytest.approx(K * stretch, rel=1e-9)
    assert ETA * v > 1e-3 * K * stretch


def test_link_persists_far_from_contact():
    """Centres 5 R apart (the spheres' bounds are 3 R apart: the collider alone would
    never pair them), stretched to half the strength: the interaction stays real and
    pulls, step after step."""
    dl = 0.5 * STRENGTH / K
    assert L0 + dl > 2 * R * 2
    ids, _ = pair(dl)
    for _ in range(50):
        O.step()
    assert link_of(ids).isReal
    assert np.linalg.norm(forces(ids)[0]) == pytest.approx(0.5 * STRENGTH, rel=1e-9)


def test_breaks_for_good_at_strength():
    ids, _ = pair(0.99 * STRENGTH / K)
    O.step()
    assert np.linalg.norm(forces(ids)[0]) == pytest.approx(0.99 * STRENGTH, rel=1e-9)
    O.bodies[ids[1]].state.pos = Vector3(*(A0 + (L0 + 1.01 * STRENGTH / K) * DIR), 0.0)
    O.step()
    assert np.all(forces(ids) == 0.0)
    for s in (0.5, 0.9, 0.99):
        O.bodies[ids[1]].state.pos = Vector3(*(A0 + (L0 + s * STRENGTH / K) * DIR), 0.0)
        O.step()
        assert np.all(forces(ids) == 0.0)
    assert not (O.interactions.has(ids[0], ids[1]) and
                isinstance(link_of(ids).phys, WirePhys))


def test_wire_states_change_nothing():
    """Swapping States for WireStates (needed by WirePM) keeps every attribute, and a
    free pair in contact then moves exactly as before (bitwise)."""
    def run(swap):
        ids, links = build([A0, A0 + 1.9 * R * DIR], [np.array([3 * R, 3 * R])], dynamic=True,
                           vel=[(0.1, 0.0), (-0.1, 0.2)])
        links.active = False
        if swap:
            before = [O.bodies[i].state.dict() for i in ids]
            nl.use_wire_states(ids)
            after = [O.bodies[i].state.dict() for i in ids]
            for b, a in zip(before, after):
                assert a.pop("numBrokenLinks") == 0
                assert a == b
        O.run(200, True)
        return [tuple(O.bodies[i].state.pos) + tuple(O.bodies[i].state.vel) for i in ids]
    assert run(False) == run(True)


def test_bag_outline_matches_kernel_without_dashpot():
    """480-particle bag expanded by 0.1 % (every link taut): native forces equal
    link_forces(η = 0) (rel 1e-9 of the largest force), and the monitor's tensions too."""
    outline, _ = bag_outline(480, 0.4, 0.1, 0.01)
    rest = np.hypot(*(np.roll(outline, -1, axis=0) - outline).T)
    pts = 1.001 * outline
    ids, links = build(pts, [rest])
    first, second = links.first.copy(), links.second.copy()
    assert nl.install(links) == 480
    mon = nl.NativeLinkMonitor.from_links(links)
    ya.register("bag_links", mon)
    O.engines[3].dead = False                      # the monitor measures, applies nothing
    mon.attach()
    O.step()
    x = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in ids])
    tension, f_kernel, _ = link_forces(x, np.zeros_like(x), first, second, rest, K, 0.0,
                                       STRENGTH, np.ones(480, bool))
    f = forces(ids)
    scale = np.abs(f_kernel).max()
    assert np.abs(f - f_kernel).max() <= 1e-9 * scale
    assert np.abs(mon.tension - tension).max() <= 1e-9 * tension.max()
    assert mon.broken() == 0


def test_break_inside_run_is_safe():
    """A link that breaks inside O.run (the simulation thread) frees its physics there:
    it must be C++-owned (a Python-made WirePhys aborts YADE: 'PyThreadState_Get ... GIL
    released').  B moves away and passes the strength during the run."""
    v = 1.0
    ids, _ = pair(0.9 * STRENGTH / K, vel_b=v * DIR)
    n = int(math.ceil(0.2 * STRENGTH / K / (v * DT))) + 5
    O.run(n, True)
    assert np.all(forces(ids) == 0.0)
    assert not (O.interactions.has(ids[0], ids[1]) and
                isinstance(link_of(ids).phys, WirePhys))
    assert O.bodies[ids[0]].state.numBrokenLinks == 1
