"""The thin YADE adapter: the only module of bagmodel that imports YADE.

It turns a :class:`bagmodel.geometry.SpecimenLayout` and a preset into a YADE
scene (2D discs as plane-confined spheres, Box walls, ViscElMat contacts) and
applies the bag-link kernel each step through a PyRunner.
"""
from __future__ import annotations

import math
import operator
import sys
from collections import deque
from itertools import chain, repeat

YADE_PY = "/usr/lib/x86_64-linux-gnu/yade-double/py"
if YADE_PY not in sys.path:
    sys.path.insert(0, YADE_PY)

import numpy as np  # noqa: E402
import yade  # noqa: E402,F401
from yade import Vector3, Quaternion, O  # noqa: E402
from yade.wrapper import (Box, Sphere, Body, State, ViscElMat, ForceResetter,  # noqa: E402
                          InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Box_Aabb, InteractionLoop,
                          Ig2_Sphere_Sphere_ScGeom, Ig2_Box_Sphere_ScGeom,
                          Ip2_ViscElMat_ViscElMat_ViscElPhys, Law2_ScGeom_ViscElPhys_Basic,
                          NewtonIntegrator, PyRunner)

from . import contacts as ct  # noqa: E402
from .links import check_links, link_forces  # noqa: E402

WALL_NAMES = ("left", "right", "bottom", "top", "back", "front")


def yade_version():
    from yade import config
    return str(config.version)


def make_materials(preset):
    """ViscElMat ids per kind, from :func:`bagmodel.contacts.kind_materials` (x thickness)."""
    t = preset.geometry.thickness_m
    rho = preset.contacts.density_kg_per_m3
    ids = {}
    for kind, m in ct.kind_materials(preset.contacts).items():
        dens = rho * (preset.numerics.bag_density_scale if kind == "bag" else 1.0)
        mat = ViscElMat(kn=m.kn * t, ks=m.ks * t, cn=m.cn * t, cs=m.cs * t,
                        frictionAngle=math.atan(m.mu), density=dens, label=kind)
        ids[kind] = O.materials.append(mat)
    return ids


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
        b = Body()
        b.shape = Box(extents=Vector3(*e), wire=True)
        b.material = O.materials[wall_mat]
        b.state = State()
        b.state.pos = Vector3(*c)
        b.dynamic = False
        b.state.blockedDOFs = "xyzXYZ"
        ids[name] = O.bodies.append(b)
    return ids


class BagLinks:
    """Applies the link kernel to the bag particles of all bags each step.

    State that must survive a checkpoint: ``intact`` (broken links) -- see
    :meth:`state` / :meth:`restore`.
    """

    def __init__(self, bag_ids, rest_lengths, k, eta, strength):
        self.ids = np.concatenate([np.asarray(b, int) for b in bag_ids])
        self.n_per_bag = [len(b) for b in bag_ids]
        firsts, seconds, off = [], [], 0
        for n in self.n_per_bag:
            f = np.arange(n) + off
            firsts.append(f)
            seconds.append(np.roll(f, -1))
            off += n
        self.first = np.concatenate(firsts)
        self.second = np.concatenate(seconds)
        self.rest = np.concatenate(rest_lengths)
        check_links(len(self.ids), self.first, self.second)
        self.k, self.eta, self.strength = k, eta, strength
        self.intact = np.ones(len(self.rest), bool)
        self.tension = np.zeros(len(self.rest))
        self.bag_of_link = np.repeat(np.arange(len(self.n_per_bag)), self.n_per_bag)
        self._states = [O.bodies[int(i)].state for i in self.ids]
        self._ids_list = [int(i) for i in self.ids]
        self.active = True
        self.new_breaks = 0
        self.prev_pos = None
        self.tension_sum = np.zeros(len(self.rest))
        self.n_sum = 0
        self.tension_max = 0.0

    def take_max_tension(self):
        """Largest link tension (N/m) of any link at any step since the last call (then reset).

        A link breaks when its tension passes the strength, so a run whose largest
        tension stays below S would run identically with any strength above S."""
        m = self.tension_max
        self.tension_max = 0.0
        return float(m)

    def slack(self):
        """Number of intact links that carry no tension (slack or compressed) at this step."""
        return int(((self.tension <= 0.0) & self.intact).sum())

    def take_mean_tension(self):
        """Mean link tension of each bag (N/m) averaged over the steps since the last call."""
        if self.n_sum == 0:
            return self.mean_tension()
        per_link = self.tension_sum / self.n_sum
        self.tension_sum[:] = 0.0
        self.n_sum = 0
        return np.bincount(self.bag_of_link, weights=per_link) / np.asarray(self.n_per_bag)

    # The hot path (docs/benchmarks.md).  Per bag particle and step it costs one
    # State.pos read, one Vector3.__getinitargs__ (x, y, z in a single call instead
    # of two indexings) and one O.forces.addF, each mapped from C (no Python loop);
    # the arithmetic runs on 1-D arrays and is, operation for operation, that of
    # bagmodel.links.link_forces (bitwise equal: tests/test_yade_links_fast.py).
    _POS = staticmethod(operator.attrgetter("pos"))
    _XYZ = staticmethod(Vector3.__getinitargs__)

    def read(self):
        """Positions (n, 2) of the bag particles, and the time step they belong to."""
        n = len(self._states)
        xyz = np.fromiter(chain.from_iterable(map(self._XYZ, map(self._POS, self._states))),
                          float, 3 * n)
        return xyz.reshape(n, 3)[:, :2].copy()

    def _ring_forces(self, pos, vel):
        """link_forces(pos, vel, first, second, rest, k, eta, strength, intact) on 1-D
        arrays: the same floating-point operations in the same order, hence the same
        bits.  BagLinks' rings have first = 0..n-1 and second a permutation of it, so
        x[first] is x itself and the scatter force[second] -= f is the gather
        f[prev] (prev the inverse of second); other layouts take the general route.
        Returns (tension, fx, fy, newly_broken)."""
        first, second = self.first, self.second
        ring = self.__dict__.get("_ring")
        if ring is None or ring[0] is not first or ring[1] is not second:
            n = len(first)
            ident = bool(np.array_equal(first, np.arange(n)) and
                         np.array_equal(np.sort(second), np.arange(n)))
            prev = np.empty(n, np.int64)
            if ident:
                prev[second] = np.arange(n)
            ring = self._ring = (first, second, ident, prev)
        ident, prev = ring[2], ring[3]
        x, y = pos[:, 0], pos[:, 1]
        vx, vy = vel[:, 0], vel[:, 1]
        if ident:
            xf, yf, vxf, vyf = x, y, vx, vy
        else:
            xf, yf, vxf, vyf = x[first], y[first], vx[first], vy[first]
        dx = x[second] - xf
        dy = y[second] - yf
        length = np.sqrt(dx * dx + dy * dy)
        ux = dx / length
        uy = dy / length
        rate = (vx[second] - vxf) * ux + (vy[second] - vyf) * uy
        stretch = length - self.rest
        tension = self.k * stretch + self.eta * rate
        tension[(stretch <= 0.0) | (tension < 0.0) | ~self.intact] = 0.0
        newly_broken = tension > self.strength
        if newly_broken.any():
            self.intact[newly_broken] = False
            tension[newly_broken] = 0.0
        flx = tension * ux
        fly = tension * uy
        if ident:
            # kernel: force = 0; force[first] += f; force[second] -= f
            fx = (flx + 0.0) - flx[prev]
            fy = (fly + 0.0) - fly[prev]
        else:
            n = len(x)
            fx = np.zeros(n)
            fy = np.zeros(n)
            fx[first] += flx
            fy[first] += fly
            fx[second] -= flx
            fy[second] -= fly
        return tension, fx, fy, newly_broken

    def step(self):
        """One application of the kernel: read positions, compute, add forces.

        Velocities are (x_n - x_{n-1})/dt, which in YADE's leapfrog scheme is the
        stored velocity v_{n-1/2} to round-off, and costs no second read.
        Particles whose net link force is exactly zero get no addF call (adding ±0
        changes no force).
        """
        if not self.active:
            return
        pos = self.read()
        if self.prev_pos is None:
            vel = np.zeros_like(pos)
        else:
            vel = (pos - self.prev_pos) / O.dt
        self.prev_pos = pos
        tension, fx, fy, new = self._ring_forces(pos, vel)
        self.tension = tension
        self.tension_sum += tension
        self.n_sum += 1
        if tension.size:
            mx = tension.max()
            if mx > self.tension_max:
                self.tension_max = mx
        if new.any():
            self.new_breaks += int(new.sum())
            self.tension_max = max(self.tension_max, float(np.max(self.strength)))
        self._add_forces(fx, fy)

    def _add_forces(self, fx, fy):
        """O.forces.addF(id, (fx, fy, 0)) for every bag particle with a nonzero force."""
        nz = np.flatnonzero((fx != 0.0) | (fy != 0.0))
        if nz.size:
            ids = self.__dict__.get("_ids_array")
            if ids is None:
                ids = self._ids_array = np.asarray(self._ids_list, dtype=np.int64)
            # zip makes the (fx, fy, 0.0) tuples (and may recycle them): no per-particle
            # Python code runs, only the addF calls
            deque(map(O.forces.addF, ids[nz].tolist(),
                      zip(fx[nz].tolist(), fy[nz].tolist(), repeat(0.0))), 0)

    def mean_tension(self):
        """Mean link tension (N per m thickness) of each bag; broken/slack links count 0."""
        return np.bincount(self.bag_of_link, weights=self.tension) / np.asarray(self.n_per_bag)

    def broken(self):
        return int((~self.intact).sum())

    def state(self):
        return {"intact": self.intact.copy(), "active": self.active,
                "prev_pos": None if self.prev_pos is None else self.prev_pos.copy(),
                "tension": self.tension.copy(), "tension_sum": self.tension_sum.copy(),
                "n_sum": self.n_sum, "new_breaks": self.new_breaks, "tension_max": self.tension_max}

    def restore(self, state):
        self.intact = np.asarray(state["intact"], bool).copy()
        self.active = bool(state["active"])
        self.prev_pos = None if state["prev_pos"] is None else np.asarray(state["prev_pos"]).copy()
        self.tension = np.asarray(state["tension"]).copy()
        self.tension_sum = np.asarray(state["tension_sum"]).copy()
        self.n_sum = int(state["n_sum"])
        self.new_breaks = int(state["new_breaks"])
        self.tension_max = float(state.get("tension_max", 0.0))


def register(name, obj):
    """Make obj reachable from PyRunner commands as _soilbag_objects[name].

    PyRunner evaluates its command in __main__; this dict is the one place the
    scene's Python-side engines live.
    """
    import __main__
    if not hasattr(__main__, "_soilbag_objects"):
        __main__._soilbag_objects = {}
    __main__._soilbag_objects[name] = obj


class WallStressMeter:
    """Sums the wall forces every step, so that records carry interval means, not snapshots.

    walls: dict name -> (body id, axis, sign); stress = sign·F[axis]/(length·t).
    """

    def __init__(self, walls):
        self.walls = walls
        self.sums = {n: 0.0 for n in walls}
        self.n = 0

    def step(self):
        f = O.forces.f
        for name, (i, axis, sign) in self.walls.items():
            self.sums[name] += sign * f(i)[axis]
        self.n += 1

    def take_mean_forces(self):
        """Mean outward-positive wall force (N) of each wall since the last call (then reset)."""
        if self.n == 0:
            return None
        out = {k: v / self.n for k, v in self.sums.items()}
        self.sums = {n: 0.0 for n in self.walls}
        self.n = 0
        return out

    def state(self):
        return {"sums": dict(self.sums), "n": self.n}

    def restore(self, st):
        self.sums = dict(st["sums"])
        self.n = int(st["n"])


class TopWallDriver:
    """Drives the top wall down at ``velocity``, reached by a linear ramp over ``ramp_steps``.

    A sudden start at full speed sends a stress wave through the specimen (the
    deviator of a smoke run swung to −30 kPa); the ramp avoids it.
    """

    def __init__(self, wall_id):
        self.state = O.bodies[wall_id].state
        self.velocity = None      # None: leave the wall to others (consolidation)
        self.ramp_steps = 0
        self.steps = 0

    def step(self):
        if self.velocity is not None:
            self.steps += 1
            f = min(1.0, self.steps / self.ramp_steps) if self.ramp_steps > 0 else 1.0
            self.state.vel = (0.0, -self.velocity * f, 0.0)


class WallServo:
    """PI servo holding the normal stress on walls (2D, per metre of thickness).

    Per step, for each controlled wall, the force error is turned into the wall
    displacement that would cancel it at once, e = (σ − σ_goal)·A / K, with
    A = loaded length × thickness and K = Σ (k_n + c_n/dt) over the wall's
    contacts -- the one-step stiffness the wall sees, dashpots included (a servo
    that ignores c_n chatters when c_n/dt is comparable to k_n).  The outward
    displacement per step is d = α_p e + I, I += α_i e (α_p = 0.5,
    α_i = 1/tau_steps): the integral keeps the wall moving with a dilating
    specimen without the standing error of a proportional servo.  For a purely
    elastic wall contact the loop z² − (2 − α_p − α_i) z + (1 − α_p) is stable
    for α_i < 2.  |d|/dt is capped at ``max_vel``.
    Walls: dict name -> (body id, axis 0|1, outward sign ±1).
    """

    ALPHA_P = 0.5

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
                k = 0.0
                for it in O.bodies[i].intrs():
                    if it.isReal:
                        k += it.phys.kn + it.phys.cn / dt
                self.K[name] = max(k, self.kn_min)
            e = (self.stress(name) - self.goal) * self.length_of(name) * self.t / self.K[name]
            I = self.integral[name] + self.alpha_i * e
            I = min(max(I, -cap), cap)
            self.integral[name] = I
            d = min(max(self.ALPHA_P * e + I, -cap), cap)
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
