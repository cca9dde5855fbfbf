"""Native bag links: YADE's WirePM law between the linked bag-particle pairs
(docs/design.md, "The bag and its link law").

An *option*, never a silent substitute for the Python link engine
(``bagmodel.yade_adapter.BagLinks``).  :func:`install` gives every intact link of a
built :class:`scene.BiaxialTest` (or any scene with a ``BagLinks``) a real YADE
interaction with :class:`WirePhys` physics, computed in C++ by
:class:`Law2_ScGeom_WirePhys_WirePM` inside the InteractionLoop, and switches the
Python engine off.

The law it gives (WirePM with a one-segment force-displacement curve), with
L the centre distance, L0 the link's rest length and k the link stiffness:

    F = k (L - L0)   if L > L0        (tension only; F = 0 if L <= L0)
    the link breaks for good when k (L - L0) > S (strength), i.e. L - L0 > S/k

What it leaves out, compared with the Python engine (the reference law):

* **no dashpot**: the η dL/dt term of the link is absent;
* **no bag-bag push between linked neighbours**: a pair joined by a link has one
  YADE interaction, the link, so two linked neighbours pressed together overlap
  freely: the Table 1 bag-bag contact (k_n, η_n) between them is absent.  After a
  link breaks, its pair gets ordinary contacts again.
* breaking compares the spring force alone (no dashpot) with the strength.
* forces are applied at the contact point: the torque they carry is zero to
  round-off (the force is along the line of centres) and bag particles do not
  rotate during shear anyway.

Their measured effect on strength and T: ``docs/benchmarks.md``.

How the interaction persists when the spheres do not touch: a *real* interaction
(geometry and physics present) is always recomputed by ``Ig2_Sphere_Sphere_ScGeom``
(its distance check, scaled by ``interactionDetectionFactor``, applies only to
interactions that are not real yet), and the InsertionSortCollider never erases
real interactions.  The interactions are made by ``utils.createInteraction`` (which
forces the geometry functor) while the bag particles temporarily wear a WireMat and
the InteractionLoop holds ``Ip2_WireMat_WireMat_WirePhys``, so that YADE's C++ creates
the WirePhys (one made in Python would be freed by the simulation thread without the
GIL when the link breaks, which aborts YADE); the bag particles get their own
material back at once, and the InteractionLoop never calls an Ip2 functor on an
interaction that already has physics.  The bag particles get WireStates (WirePM
counts broken links there).  When WirePM breaks a link it returns false and the
interaction is erased.

Configured WirePhys (tension negative in WirePM's sign convention):
``initD = r1 + r2 - L0`` (the rest penetration depth), ``kn = k``,
``displForceValues = [(0, 0), (-S/k, -S)]``, ``stiffnessValues = [k]``,
``isLinked = True``.  WirePM then computes D = penetrationDepth - initD = L0 - L,
F_n = k D for D <= 0 (clipped to 0 for D > 0) and breaks when D < -S/k.
"""
from __future__ import annotations

import os
import sys


import numpy as np  # noqa: E402

from bagmodel import yade_adapter as ya  # noqa: E402
from yade import O, Vector2, utils  # noqa: E402
from yade.wrapper import (InteractionLoop, Ip2_WireMat_WireMat_WirePhys,  # noqa: E402
                          Law2_ScGeom_WirePhys_WirePM, WireMat, WirePhys, WireState)

HELP = ("native bag links (YADE WirePM, C++): tension-only spring k(L-L0), breaking at "
        "k(L-L0) > strength; leaves out the link dashpot (eta dL/dt) and the bag-bag "
        "contact between linked neighbours (measured effect: docs/benchmarks.md)")


def wire_phys_attrs(k, rest_length, r1, r2, strength):
    """WirePhys attributes of one linear tension-only link (law: module docstring)."""
    d_break = strength / k
    return dict(kn=float(k), ks=0.0, tangensOfFrictionAngle=0.0,
                initD=float(r1 + r2 - rest_length), isLinked=True,
                displForceValues=[Vector2(0.0, 0.0), Vector2(-d_break, -float(strength))],
                stiffnessValues=[float(k)])


def interaction_loop():
    for e in O.engines:
        if isinstance(e, InteractionLoop):
            return e
    raise RuntimeError("the scene has no InteractionLoop")


def add_wire_law():
    """Append Law2_ScGeom_WirePhys_WirePM to the InteractionLoop's laws (once)."""
    il = interaction_loop()
    laws = list(il.lawDispatcher.functors)
    if not any(isinstance(f, Law2_ScGeom_WirePhys_WirePM) for f in laws):
        il.lawDispatcher.functors = laws + [Law2_ScGeom_WirePhys_WirePM(label="wireLaw")]


def use_wire_states(ids):
    """Give bodies ``ids`` a WireState holding a copy of their State (all attributes).

    WirePM counts broken links in the WireState of both bodies and dereferences it
    without a check: a plain State crashes YADE (segmentation fault) at the first
    break.  Objects that cached the old State (e.g. BagLinks._states) see it no more.
    """
    for i in ids:
        b = O.bodies[int(i)]
        if isinstance(b.state, WireState):
            continue
        ws = WireState()
        ws.updateAttrs(b.state.dict())
        b.state = ws


def link_pairs(links):
    """(id1, id2, rest length, k) of every intact link of a BagLinks, as Python values
    (k per link: the bag's J over that link's rest length)."""
    ids = np.asarray(links.ids)
    k = np.broadcast_to(np.asarray(links.k, float), np.shape(links.rest))
    out = []
    for j in np.flatnonzero(links.intact):
        out.append((int(ids[links.first[j]]), int(ids[links.second[j]]), float(links.rest[j]), float(k[j])))
    return out


def install(links, engine_label="bagLinkEngine", kill_engine=True):
    """Give every intact link of ``links`` (a BagLinks) a native WirePM interaction.

    The Python engine is switched off (``links.active = False``) and, with
    ``kill_engine``, taken out of the PyRunner it shares with the other Python engines
    (bagmodel.yade_adapter.PythonEngines; in a scene of before, its own PyRunner
    ``engine_label`` is made dead) so that it costs nothing.  An existing contact between two linked particles is replaced by the
    link.  The bag particles get WireStates (:func:`use_wire_states`): create any
    object that caches their states (e.g. :class:`NativeLinkMonitor`) afterwards.
    Returns the number of links installed.
    """
    add_wire_law()
    use_wire_states(links.ids)
    links.active = False
    if kill_engine:
        group = ya.python_engines_running("bag_links")
        if group is not None:
            group.dead.add("bag_links")
        for e in O.engines:
            if e.label == engine_label:
                e.dead = True
    pairs = link_pairs(links)
    # The WirePhys must be created by YADE's C++ functor, not from Python: a physics
    # object made in Python is owned by Python, and when WirePM breaks the link the
    # simulation thread frees it without the GIL (fatal "PyThreadState_Get" error).
    # So the bag particles wear a WireMat while Ip2_WireMat_WireMat_WirePhys makes
    # the interactions (utils.createInteraction), whose attributes are then set.
    il = interaction_loop()
    ip2_before = list(il.physDispatcher.functors)
    il.physDispatcher.functors = ip2_before + [Ip2_WireMat_WireMat_WirePhys(
        linkThresholdIteration=2 ** 31 - 1)]
    wire_mat = WireMat(diameter=1e-3, type=0, strainStressValues=[(1e-3, 1e6), (2e-3, 2e6)],
                       frictionAngle=0.0)
    touched = sorted({i for a, b, _, _ in pairs for i in (a, b)})
    materials = {i: O.bodies[i].material for i in touched}
    try:
        for i in touched:
            O.bodies[i].material = wire_mat
        for id1, id2, L0, k in pairs:
            if O.interactions.has(id1, id2):
                O.interactions.erase(id1, id2)
            inter = utils.createInteraction(id1, id2)
            if not isinstance(inter.phys, WirePhys):
                raise RuntimeError(f"link {id1}-{id2}: YADE made {type(inter.phys).__name__}, "
                                   "not WirePhys")
            r1, r2 = O.bodies[id1].shape.radius, O.bodies[id2].shape.radius
            inter.phys.updateAttrs(wire_phys_attrs(k, L0, r1, r2, links.strength))
    finally:
        for i, m in materials.items():
            O.bodies[i].material = m
        il.physDispatcher.functors = ip2_before
    return len(pairs)


class NativeLinkMonitor(ya.BagLinks):
    """Measures the native links' tensions with the BagLinks interface (for records).

    Registered in place of the Python engine (same PyRunner command), its step()
    applies no force: it reads the WirePM interactions and keeps tension,
    tension_sum, intact and new_breaks exactly as BagLinks does, so that
    ``BiaxialTest.record()`` and the summaries work unchanged.  It costs a Python
    read of every link per step: use it for accuracy comparisons, never for timing.
    Create it after :func:`install` (it caches the bodies' states, which install
    replaces).
    """

    @classmethod
    def from_links(cls, links):
        off, bag_ids, rests = 0, [], []
        ids = np.asarray(links.ids)
        for n in links.n_per_bag:
            bag_ids.append(ids[off:off + n])
            rests.append(links.rest[off:off + n])
            off += n
        m = cls(bag_ids, rests, links.k, links.eta, links.strength)
        m.restore(links.state())
        m._pairs = [(int(ids[f]), int(ids[s])) for f, s in zip(links.first, links.second)]
        m._intr = [None] * len(m._pairs)
        return m

    def attach(self):
        """Cache the link interactions (call after install())."""
        for j, (a, b) in enumerate(self._pairs):
            self._intr[j] = O.interactions[a, b] if self.intact[j] and O.interactions.has(a, b) else None
        self.active = True

    def step(self):
        if not self.active:
            return
        t = np.zeros(len(self._pairs))
        for j, I in enumerate(self._intr):
            if I is None:
                continue
            ph = I.phys
            if not isinstance(ph, WirePhys) or not ph.isLinked:
                self.intact[j] = False
                self._intr[j] = None
                self.new_breaks += 1
                continue
            t[j] = ph.normalForce.norm()
        self.tension = t
        self.tension_sum += t
        self.n_sum += 1
