"""The YADE edge: the only module of bagmodel that imports YADE.

It turns a layout and a preset into YADE bodies (2D discs as plane-confined spheres,
Box walls, ViscElMat contacts), builds the engine list, saves and loads scenes, and
wraps the pure laws as engines that read YADE state and write forces or velocities:

* :class:`BagLinks` -- the link law (:class:`bagmodel.links.BagChains`) on the bag particles;
* :class:`WallStressMeter` -- interval means of wall forces (:class:`bagmodel.control.ForceAverager`);
* :class:`TopWallDriver` -- the top wall's ramped speed (:func:`bagmodel.control.ramp_velocity`);
* :class:`WallServo` -- the PI side-wall servo (:func:`bagmodel.control.servo_displacement`);
* :class:`PythonEngines` -- consecutive Python engines run by one PyRunner.

The YADE library path of Debian's package is put on ``sys.path`` here and nowhere else
(:data:`YADE_PY`), so ``/usr/bin/python3`` can import this module (the tests do).
"""
from __future__ import annotations

import glob
import math
import operator
import os
import sys
import time
from collections import deque
from itertools import chain, repeat


def _yade_python_path():
    """Debian's YADE Python folder (yade-double; its /usr/lib/python3 symlink is broken)."""
    found = sorted(glob.glob("/usr/lib/*/yade-double/py")) or sorted(glob.glob("/usr/lib/*/yade*/py"))
    return found[0] if found else "/usr/lib/x86_64-linux-gnu/yade-double/py"


YADE_PY = _yade_python_path()
if os.path.isdir(YADE_PY) and YADE_PY not in sys.path:
    sys.path.insert(0, YADE_PY)

import numpy as np  # noqa: E402
import yade  # noqa: E402,F401
from yade import Vector3, O  # noqa: E402
from yade.wrapper import (Box, Sphere, Body, State, ViscElMat, ForceResetter, MatchMaker,  # noqa: E402
                          InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Box_Aabb, InteractionLoop,
                          Ig2_Sphere_Sphere_ScGeom, Ig2_Box_Sphere_ScGeom,
                          Ip2_ViscElMat_ViscElMat_ViscElPhys, Law2_ScGeom_ViscElPhys_Basic,
                          NewtonIntegrator, PyRunner, TriaxialStressController)

from . import contacts as ct  # noqa: E402
from .control import ForceAverager, ramp_velocity, servo_displacement, wall_stiffness  # noqa: E402
from .links import BagChains  # noqa: E402

WALL_NAMES = ("left", "right", "bottom", "top", "back", "front")


def yade_version():
    from yade import config
    return str(config.version)


def make_materials(preset, n_bags=1):
    """ViscElMat ids: dict "particle", "bag0" ... "bag<n_bags-1>", "wall" -> material id.

    Values from :func:`bagmodel.contacts.kind_materials` (x thickness); every bag has its
    own bag-particle material with the bag kind's values, so that bag particles of
    different bags (the ``bag_interface`` pair) are a pair of material ids YADE's
    MatchMaker can tell from bag particles of one bag (``bag_bag``).  Each material's own
    ``frictionAngle`` is atan of its kind's μ; the biaxial scene's Ip2 takes each pair's μ
    from :func:`friction_matchmaker` instead (:func:`install_pair_friction`)."""
    t = preset.geometry.thickness_m
    rho = preset.contacts.density_kg_per_m3
    kinds = ct.kind_materials(preset.contacts)
    names = ["particle"] + [f"bag{k}" for k in range(n_bags)] + ["wall"]
    ids = {}
    for name in names:
        kind = _kind_of_name(name)[0]
        m = kinds[kind]
        dens = rho * (preset.numerics.bag_density_scale if kind == "bag" else 1.0)
        mat = ViscElMat(kn=m.kn * t, ks=m.ks * t, cn=m.cn * t, cs=m.cs * t,
                        frictionAngle=math.atan(m.mu), density=dens, label=name)
        ids[name] = O.materials.append(mat)
    return ids


def _kind_of_name(name):
    """("bag", k) for "bag<k>", (name, None) for "particle" and "wall"."""
    if name.startswith("bag") and name[3:].isdigit():
        return "bag", int(name[3:])
    if name in ("particle", "wall"):
        return name, None
    raise KeyError(f"{name!r} is not a material of make_materials")


def material_kinds(mat_ids):
    """{material id: (kind, bag index or None)} of :func:`make_materials`' ids."""
    return {mid: _kind_of_name(name) for name, mid in mat_ids.items()}


def pair_of_materials(mat_ids):
    """A function (material id, material id) -> the contact pair of
    :data:`bagmodel.contacts.PAIR_KINDS` (``bag_bag`` within one bag, ``bag_interface``
    between two); None for two walls, which never touch (no Ig2 for two boxes)."""
    kinds = material_kinds(mat_ids)
    table = {}
    for a, (ka, ba) in kinds.items():
        for b, (kb, bb) in kinds.items():
            table[(a, b)] = None if ka == kb == "wall" else ct.contact_pair(ka, kb, same_bag=(ba == bb))

    def pair(a, b):
        return table[(a, b)]
    return pair


def friction_matchmaker(mat_ids, contacts, on=True):
    """YADE MatchMaker of the friction angle of every pair of material ids (each pair once,
    a material with itself included): atan μ of its contact pair (bagmodel.contacts.pair_table)
    when ``on``, else 0.  YADE's Ip2_ViscElMat_ViscElMat_ViscElPhys calls it without the
    materials' own angles and takes tan of what it returns; a pair missing from it would
    stop the run (no fallback values), so none is missing (wall with wall: 0)."""
    mu = {pair: v["mu"] for pair, v in ct.pair_table(contacts).items()}
    mu[None] = 0.0
    pair = pair_of_materials(mat_ids)
    ids = sorted(mat_ids.values())
    matches = [(a, b, math.atan(mu[pair(a, b)]) if on else 0.0) for i, a in enumerate(ids) for b in ids[i:]]
    return MatchMaker(matches=matches)


def contact_law():
    """The Ip2_ViscElMat_ViscElMat_ViscElPhys of the current scene's InteractionLoop."""
    for e in O.engines:
        if isinstance(e, InteractionLoop):
            for f in e.physDispatcher.functors:
                if isinstance(f, Ip2_ViscElMat_ViscElMat_ViscElPhys):
                    return f
    raise LookupError("the scene has no InteractionLoop with Ip2_ViscElMat_ViscElMat_ViscElPhys")


FRICTION_SWITCH_LABEL = "frictionSwitch"


def install_pair_friction(mat_ids, contacts):
    """Give the current scene per-pair friction: the Ip2's ``frictAngle`` becomes
    :func:`friction_matchmaker` (on).  The preparation switches it off and on through
    :meth:`FrictionSwitch.switch`."""
    contact_law().frictAngle = friction_matchmaker(mat_ids, contacts, on=True)


class FrictionSwitch:
    """Per-pair friction, switched off and on.

    The scene's preparation (yade_scripts/prepare.py, ``set_friction``) turns friction off
    and back on between steps by calling :meth:`switch`, which gives the Ip2 the
    MatchMaker of every pair's μ (:func:`friction_matchmaker`), or of zeros when off, and
    every existing contact its pair's μ (or 0).  So new and old contacts of every pair, bag
    particles included, are frictionless in the preparation's frictionless stage and carry
    their pair's μ after it.  (Until Dec 2026 a PyRunner ran :meth:`step` first in every
    preparation step and called the switch when the fill's material angles changed; the
    direct call acts at the same point, between two steps, and costs no PyRunner, about
    0.07 ms a step.  :meth:`step` stays for scenes saved with that PyRunner.)
    ``mat_ids``: :func:`make_materials`' ids; ``contacts``: the preset's
    (bagmodel.parameters.Contacts; μ is the same in its preparation's)."""

    def __init__(self, mat_ids, contacts):
        self.mat_ids = dict(mat_ids)
        self.mu = {pair: v["mu"] for pair, v in ct.pair_table(contacts).items()}
        self.law = contact_law()
        self.matchmakers = {True: friction_matchmaker(mat_ids, contacts, on=True),
                            False: friction_matchmaker(mat_ids, contacts, on=False)}
        self._fill = (O.materials[self.mat_ids["particle"]], O.materials[self.mat_ids["wall"]])
        self.seen = self._angles()

    def _angles(self):
        return (self._fill[0].frictionAngle, self._fill[1].frictionAngle)

    def step(self):
        """The PyRunner of scenes saved before the direct call: follows the fill's material
        angles (friction on if either is non-zero) and stops once friction is back on."""
        a = self._angles()
        if a != self.seen:
            was_off, self.seen = self.seen == (0.0, 0.0), a
            on = a != (0.0, 0.0)
            self.switch(on)
            if on and was_off:
                runner = engine(FRICTION_SWITCH_LABEL)
                if runner is not None:
                    runner.dead = True

    def switch(self, on):
        """Friction on (every pair its μ) or off (0), for new contacts and existing ones."""
        self.seen = self._angles()
        self.law.frictAngle = self.matchmakers[bool(on)]
        pair = pair_of_materials(self.mat_ids)
        bodies = O.bodies
        for it in O.interactions:
            if not it.isReal:
                continue
            it.phys.tangensOfFrictionAngle = (
                self.mu[pair(bodies[it.id1].material.id, bodies[it.id2].material.id)] if on else 0.0)


def set_contact_stiffness(mat_ids, contacts, before, thickness):
    """Give the scene the contact stiffnesses of ``contacts`` (bagmodel.parameters.Contacts)
    when it has those of ``before``: the materials' k_n, k_s (contacts made from now on)
    and every existing contact's, multiplied by :func:`bagmodel.contacts.step_factors`
    (YADE fixes a contact's k when it is made).  ``mat_ids``: :func:`make_materials`' ids.
    Returns the number of contacts changed."""
    kinds = ct.kind_materials(contacts)
    for mid, (kind, _bag) in material_kinds(mat_ids).items():
        O.materials[mid].kn = kinds[kind].kn * thickness
        O.materials[mid].ks = kinds[kind].ks * thickness
    factor = ct.step_factors(before, contacts, thickness)
    pair_of = pair_of_materials(mat_ids)
    n = 0
    for it in O.interactions:
        if not it.isReal:
            continue
        pair = pair_of(O.bodies[it.id1].material.id, O.bodies[it.id2].material.id)
        it.phys.kn *= factor[pair]["kn"]
        it.phys.ks *= factor[pair]["ks"]
        n += 1
    return n


def add_disc(x, y, radius, material, density, thickness, dynamic=True):
    """A sphere confined to the x-y plane with the mass and inertia of a disc."""
    b = Body()
    b.shape = Sphere(radius=radius, color=(0.7, 0.6, 0.4))
    b.material = O.materials[material]
    st = State()
    st.pos = Vector3(x, y, 0.0)
    m = ct.disc_mass(radius, density, thickness)
    st.mass = m
    i = ct.disc_inertia(m, radius)
    st.inertia = Vector3(i, i, i)
    b.state = st
    # In YADE, setting "dynamic" rewrites blockedDOFs (all or none): set it first.
    b.dynamic = dynamic
    if dynamic:
        b.state.blockedDOFs = "zXY"
    return O.bodies.append(b)


def set_disc_radius(body, radius, density, thickness):
    """Resize a disc and give it the mass and inertia of its new size."""
    body.shape.radius = radius
    m = ct.disc_mass(radius, density, thickness)
    body.state.mass = m
    i = ct.disc_inertia(m, radius)
    body.state.inertia = Vector3(i, i, i)


def add_walls(width, height, wall_mat, sides=True, wall_thickness=0.05, depth=1.0):
    """Six Box walls around [-w/2, w/2] x [-h/2, h/2] x [-depth/2, depth/2].

    Front and back walls stand clear of the discs (z = ±depth/2) and take no part.
    Returns dict name -> body id (left/right absent when ``sides`` is False).
    """
    half_t = wall_thickness / 2
    big = max(width, height) * 4
    spec = {
        "left": ((-width / 2 - half_t, 0, 0), (half_t, big, depth)),
        "right": ((width / 2 + half_t, 0, 0), (half_t, big, depth)),
        "bottom": ((0, -height / 2 - half_t, 0), (big, half_t, depth)),
        "top": ((0, height / 2 + half_t, 0), (big, half_t, depth)),
        "back": ((0, 0, -depth / 2 - half_t), (big, big, half_t)),
        "front": ((0, 0, depth / 2 + half_t), (big, big, half_t)),
    }
    ids = {}
    for name in WALL_NAMES:
        if not sides and name in ("left", "right"):
            continue
        c, e = spec[name]
        ids[name] = add_box(c, e, wall_mat)
    return ids


def add_box(centre, half_extents, material):
    """A fixed Box wall (it moves only at the velocity given to it) at ``centre`` with
    ``half_extents`` (m); returns its body id."""
    b = Body()
    b.shape = Box(extents=Vector3(*half_extents), wire=True)
    b.material = O.materials[material]
    b.state = State()
    b.state.pos = Vector3(*centre)
    b.dynamic = False
    b.state.blockedDOFs = "xyzXYZ"
    return O.bodies.append(b)


class BagLinks(BagChains):
    """The engine of the bag links: each step it reads the bag particles' positions, asks
    :meth:`BagChains.update` for the link forces and adds them to YADE's force container.

    bag_ids: per bag, the body ids of its bag particles in ring order; other arguments
    as :class:`bagmodel.links.BagChains`.
    """

    def __init__(self, bag_ids, rest_lengths, k, eta, strength):
        super().__init__([len(b) for b in bag_ids], rest_lengths, k, eta, strength)
        self.ids = np.concatenate([np.asarray(b, int) for b in bag_ids])
        self._states = [O.bodies[int(i)].state for i in self.ids]
        self._ids_list = [int(i) for i in self.ids]

    # The hot path (docs/benchmarks.md).  Per bag particle and step it costs one
    # State.pos read, one Vector3.__getinitargs__ (x, y, z in a single call instead
    # of two indexings) and one O.forces.addF, each mapped from C (no Python loop).
    _POS = staticmethod(operator.attrgetter("pos"))
    _XYZ = staticmethod(Vector3.__getinitargs__)

    def read(self):
        """Positions (n, 2) of the bag particles (m)."""
        n = len(self._states)
        xyz = np.fromiter(chain.from_iterable(map(self._XYZ, map(self._POS, self._states))),
                          float, 3 * n)
        return xyz.reshape(n, 3)[:, :2].copy()

    def step(self):
        """Read positions, compute the link forces, add them.  Velocities are
        (x_n − x_{n−1})/dt, which in YADE's leapfrog scheme is the stored velocity
        v_{n−1/2} to round-off, and costs no second read."""
        if not self.active:
            return
        fx, fy = self.update(self.read(), O.dt)
        self._add_forces(fx, fy)

    def _add_forces(self, fx, fy):
        """O.forces.addF(id, (fx, fy, 0)) for every bag particle with a nonzero force
        (adding ±0 changes no force)."""
        nz = np.flatnonzero((fx != 0.0) | (fy != 0.0))
        if nz.size:
            ids = self.__dict__.get("_ids_array")
            if ids is None:
                ids = self._ids_array = np.asarray(self._ids_list, dtype=np.int64)
            # zip makes the (fx, fy, 0.0) tuples (and may recycle them): no per-particle
            # Python code runs, only the addF calls
            deque(map(O.forces.addF, ids[nz].tolist(),
                      zip(fx[nz].tolist(), fy[nz].tolist(), repeat(0.0))), 0)


class WallStressMeter(ForceAverager):
    """Adds every step the outward-positive force of each wall, sign·F[axis] (N).

    walls: dict name -> (body id, axis, sign).  Means: :meth:`take_mean_forces`."""

    def __init__(self, walls):
        super().__init__(walls)
        self.walls = walls

    def step(self):
        f = O.forces.f
        for name, (i, axis, sign) in self.walls.items():
            self.add(name, sign * f(i)[axis])
        self.count_step()

    def take_mean_forces(self):
        """Mean outward-positive wall force (N) of each wall since the last call (then reset)."""
        return self.take_mean()


class TopWallDriver:
    """Drives the top wall down at ``velocity``, reached by a linear ramp over ``ramp_steps``
    (:func:`bagmodel.control.ramp_velocity`)."""

    def __init__(self, wall_id):
        self.state = O.bodies[wall_id].state
        self.velocity = None      # None: leave the wall to others (consolidation)
        self.ramp_steps = 0
        self.steps = 0

    def step(self):
        if self.velocity is not None:
            self.steps += 1
            self.state.vel = (0.0, -ramp_velocity(self.velocity, self.steps, self.ramp_steps), 0.0)


class WallServo:
    """The PI servo holding the normal stress on walls (:func:`bagmodel.control.servo_displacement`).

    Each step, for each active wall: its stress from YADE's wall force, the wall
    stiffness K from its contacts (:func:`bagmodel.control.wall_stiffness`, refreshed
    every ``stiffness_every`` steps), and the wall velocity d/dt along its axis.
    Walls: dict name -> (body id, axis 0|1, outward sign ±1).
    """

    def __init__(self, walls, goal_Pa, tau_steps, max_vel, length_of, thickness, kn_min,
                 stiffness_every=10):
        self.walls = walls
        self.goal = goal_Pa
        self.alpha_i = 1.0 / tau_steps
        self.max_vel = max_vel
        self.length_of = length_of      # callable(name) -> loaded length (m)
        self.t = thickness
        self.kn_min = kn_min
        self.every = stiffness_every
        self.integral = {n: 0.0 for n in walls}
        self.K = {n: kn_min for n in walls}
        self.count = 0
        self.active = {n: True for n in walls}
        self._states = {n: O.bodies[i].state for n, (i, _, _) in walls.items()}

    def stress(self, name):
        i, axis, sign = self.walls[name]
        return sign * O.forces.f(i)[axis] / (self.length_of(name) * self.t)

    def step(self):
        dt = O.dt
        refresh = self.count % self.every == 0
        self.count += 1
        cap = self.max_vel * dt
        for name, (i, axis, sign) in self.walls.items():
            if not self.active[name]:
                continue
            if refresh:
                self.K[name] = wall_stiffness(((it.phys.kn, it.phys.cn) for it in O.bodies[i].intrs()
                                               if it.isReal), dt, self.kn_min)
            d, self.integral[name] = servo_displacement(
                self.stress(name), self.goal, self.length_of(name), self.t, self.K[name],
                self.integral[name], self.alpha_i, cap)
            v = [0.0, 0.0, 0.0]
            v[axis] = sign * d / dt
            self._states[name].vel = tuple(v)

    def state(self):
        return {"integral": dict(self.integral), "K": dict(self.K), "count": self.count,
                "active": dict(self.active), "goal": self.goal}

    def restore(self, st):
        self.integral = dict(st["integral"])
        self.K = dict(st["K"])
        self.count = int(st["count"])
        self.active = dict(st["active"])
        self.goal = float(st["goal"])


# The labels the Python engines' own time is reported under (summary.json's
# phase_engine_ms_per_step, docs/benchmarks.md), by registered name.
ENGINE_LABELS = {"meter": "meter", "servo": "servo", "bag_links": "bagLinkEngine", "top_wall": "topWallDriver"}
# PyRunner label -> registered name of its PythonEngines (a scene has one run of
# Python engines, or two when YADE's TriaxialStressController stands between them)
PYTHON_RUNNERS = {"pythonEngines": "python_engines", "pythonEngines2": "python_engines2"}


def _registry():
    import __main__
    return __main__.__dict__.setdefault("_soilbag_objects", {})


def register(name, obj):
    """Make obj reachable from PyRunner commands as _soilbag_objects[name].

    PyRunner evaluates its command in __main__; this dict is the one place the
    scene's Python-side engines live.
    """
    _registry()[name] = obj


class PythonEngines:
    """Consecutive Python engines of a step, run by one PyRunner in their order.

    A PyRunner costs about 0.07 ms a step of its own whatever it runs (YADE runs its
    command string through the interpreter every step; docs/benchmarks.md), as much as a
    ``tiny`` scene's whole top-wall driver, so the Python engines that follow one another
    in a step share one.  ``names``: registered objects (:func:`register`), each with a
    ``step()``, called in this order every step; one in ``dead`` is skipped.  Each one's
    own time is kept (``ns``, nanoseconds by name), so a scene reports its cost per engine
    as before (:func:`engine_clock`).  The objects are looked up by name at every step, so
    one registered in place of another (yade_scripts/native_links.py) takes over its turn."""

    def __init__(self, names):
        self.names = tuple(names)
        self.ns = dict.fromkeys(self.names, 0)
        self.dead = set()
        self._objects = _registry()

    def step(self):
        objects, ns, clock = self._objects, self.ns, time.perf_counter_ns
        for name in self.names:
            if name not in self.dead:
                t0 = clock()
                objects[name].step()
                ns[name] += clock() - t0


def _engine_plan(side_control, with_links):
    """The biaxial step after the interaction loop, in order: registered Python engine
    names, and "tsc" for YADE's TriaxialStressController."""
    plan = ["meter"]
    if side_control in ("pi", "tsc"):
        plan.append("servo" if side_control == "pi" else "tsc")
    if with_links:
        plan.append("bag_links")
    plan.append("top_wall")
    return plan


def python_engine_groups(side_control, with_links):
    """[(PyRunner label, registered name, engine names)]: the runs of consecutive Python
    engines of :func:`biaxial_engines`, each run by one PyRunner (:class:`PythonEngines`)."""
    groups, run = [], []
    for item in _engine_plan(side_control, with_links) + ["tsc"]:
        if item != "tsc":
            run.append(item)
        elif run:
            label = list(PYTHON_RUNNERS)[len(groups)]
            groups.append((label, PYTHON_RUNNERS[label], tuple(run)))
            run = []
    return groups


def register_python_engines(side_control, with_links):
    """Register the :class:`PythonEngines` of :func:`python_engine_groups` (after the
    engines themselves are registered; again after a checkpoint is loaded)."""
    for _label, name, names in python_engine_groups(side_control, with_links):
        register(name, PythonEngines(names))


def python_engines_running(name):
    """The registered PythonEngines whose turn includes the engine ``name``, or None."""
    for group_name in PYTHON_RUNNERS.values():
        group = _registry().get(group_name)
        if isinstance(group, PythonEngines) and name in group.names:
            return group
    return None


def engine_clock():
    """{label: ns} of the current scene's engines so far: YADE's execTime of each engine
    (counted while ``O.timingEnabled``) by label (else class name); for a PyRunner of
    :class:`PythonEngines`, each of its engines' own time under that engine's label
    (:data:`ENGINE_LABELS`) and the rest of the PyRunner's time (the call itself) under
    its own label.  Differences of two calls give the time spent between them."""
    out = {}
    for e in O.engines:
        label = e.label or type(e).__name__
        group = _registry().get(PYTHON_RUNNERS.get(label, ""), None)
        if isinstance(e, PyRunner) and isinstance(group, PythonEngines):
            own = 0
            for name, ns in group.ns.items():
                sub = ENGINE_LABELS.get(name, name)
                out[sub] = out.get(sub, 0) + ns
                own += ns
            out[label] = out.get(label, 0) + max(e.execTime - own, 0)
        else:
            out[label] = out.get(label, 0) + e.execTime
    return out


def biaxial_engines(side_control, with_links, tsc_kwargs=None, damping=0.0):
    """The engine list of a biaxial scene, in execution order.

    ForceResetter, collider, interaction loop (ViscEl contacts), the wall stress meter
    (after the loop: the forces of the step are complete), the side-wall control
    (``side_control``: "pi" for :class:`WallServo`, "tsc" for YADE's
    TriaxialStressController built from ``tsc_kwargs``, None for an unconfined test),
    the bag links when ``with_links``, the top-wall driver, Newton's integrator
    (local damping ``damping``; gravity off).  The Python engines are the objects
    registered under "meter", "servo", "bag_links", "top_wall"; consecutive ones share
    one PyRunner (:func:`python_engine_groups`; register them with
    :func:`register_python_engines`)."""
    engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], label="collider"),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                        [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                        [Law2_ScGeom_ViscElPhys_Basic()]),
    ]
    groups = iter(python_engine_groups(side_control, with_links))
    previous_python = False
    for item in _engine_plan(side_control, with_links):
        if item == "tsc":
            engines.append(TriaxialStressController(label="tsc", dead=True, **(tsc_kwargs or {})))
            previous_python = False
        elif not previous_python:
            label, name, _names = next(groups)
            engines.append(PyRunner(command=f"_soilbag_objects['{name}'].step()", iterPeriod=1, label=label))
            previous_python = True
    engines.append(NewtonIntegrator(damping=damping, gravity=(0, 0, 0), label="newton"))
    return engines


def engine(label):
    """The engine of the current scene with this label, or None."""
    for e in O.engines:
        if e.label == label:
            return e
    return None


def save_scene(path):
    """Save the current YADE scene (bodies, interactions, engines) to ``path`` (.yade.gz)."""
    O.save(path)


def load_scene(path):
    """Replace the current YADE scene by the one saved at ``path``."""
    O.load(path)


# ---------------------------------------------------------------- measurements of the scene

def positions_xy(ids):
    """(n, 2) array of the bodies' centres (m)."""
    bodies = O.bodies
    return np.array([(bodies[i].state.pos[0], bodies[i].state.pos[1]) for i in ids], float).reshape(-1, 2)


def branch_force_sums(groups):
    """Per group of body ids, Σ over the bodies and their contacts of force ⊗ branch (3x3, N m;
    the transpose of branch ⊗ force), from YADE's per-body stress (``utils.bodyStressTensors``:
    each body's Σ over its contacts divided by its sphere volume 4/3 π r³, which is multiplied
    back here).  Its symmetric part gives the group's Love–Weber stress,
    bagmodel.bag_stress.stress_from_branch_force_sum; tests compare it with a sum over the
    interactions done in Python.

    Each Matrix3 is read as its nine numbers in one call (``__getinitargs__``, mapped from C)
    and the products are added body by body in the order of ``ids``, as a loop of ``m +=``
    would: a record costs a few ms, not the 77 ms of one numpy conversion per body
    (docs/benchmarks.md)."""
    from yade import utils
    bst = utils.bodyStressTensors()
    bodies = O.bodies
    nine = type(bst[0]).__getinitargs__ if len(bst) else None
    out = []
    for ids in groups:
        ids = [int(i) for i in ids]
        if not ids:
            out.append(np.zeros((3, 3)))
            continue
        m = np.fromiter(chain.from_iterable(map(nine, map(bst.__getitem__, ids))), float, 9 * len(ids))
        vol = np.array([4.0 / 3.0 * math.pi * bodies[i].shape.radius ** 3 for i in ids])
        terms = m.reshape(-1, 9) * vol[:, None]
        acc = np.zeros(9)
        for row in terms:                     # body by body, as the loop it replaces
            acc += row
        out.append(acc.reshape(3, 3))
    return out


def forces_between_bags(owner, particle_ids, pairs):
    """Per interface (a, b) of ``pairs`` (bagmodel.geometry.interface_pairs; an int n gives a
    column's pairs (j, j + 1) of n bags): the resultant force (N, x–y) that bag a exerts on
    bag b through every contact between one of its bodies and one of bag b's, and the part of
    it carried by bag particle on bag particle.  ``owner``: array body id -> bag (−1 for
    none), covering bag particles and the discs each bag wraps; ``particle_ids``: every bag
    particle.  Contacts between two discs of different bags (possible only through an opened
    bag) are not counted: every contact seen has a bag particle on one side."""
    if isinstance(pairs, (int, np.integer)):
        pairs = [(j, j + 1) for j in range(max(int(pairs) - 1, 0))]
    index = {}
    for j, pr in enumerate(pairs):
        index[(int(pr[0]), int(pr[1]))] = (j, 1.0)       # force on b (the second)
        index[(int(pr[1]), int(pr[0]))] = (j, -1.0)
    total = np.zeros((len(pairs), 2))
    fabric = np.zeros_like(total)
    is_particle = np.zeros(len(owner), bool)
    is_particle[np.asarray(particle_ids, int)] = True
    bodies = O.bodies
    for b in particle_ids:
        ob = owner[b]
        for it in bodies[b].intrs():
            if not it.isReal:
                continue
            other = it.id2 if it.id1 == b else it.id1
            oo = owner[other] if 0 <= other < len(owner) else -1
            if oo < 0 or oo == ob:
                continue
            hit = index.get((int(ob), int(oo)))
            if hit is None:
                continue
            both = is_particle[other]
            if both and other < b:
                continue                                     # counted from the other particle
            j, to_second = hit
            f = it.phys.normalForce + it.phys.shearForce     # YADE's force on id2 (id1 gets −f)
            # the force on b's side of the pair: on ``other`` when other is bag pairs[j][1]
            on = other if to_second > 0 else b
            sign = 1.0 if on == it.id2 else -1.0
            total[j] += (sign * f[0], sign * f[1])
            if both:
                fabric[j] += (sign * f[0], sign * f[1])
    return total, fabric
