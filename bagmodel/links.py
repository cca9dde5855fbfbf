"""The tension-only bag-link law (paper §4.2; docs/design.md, "The bag and its link law").

A bag is a closed chain of bag particles; link i joins particle ``i`` and particle
``nxt[i]``.  With L the current centre distance, L0 the rest length and
n = (x_j - x_i)/L:

    F = k (L - L0) + η dL/dt     if L > L0, clipped at F >= 0   (never compressive)
    F = 0                        if L <= L0                     (slack: no force)

acting along the line of centres only (no tangential component, zero friction):
+F n on particle i, -F n on particle j.  When F exceeds the tensile strength the
link breaks for good.  Forces are per metre of thickness (N/m) when k and η are
per unit thickness and the scene thickness is 1 m.

Two forms of one law, bit for bit (tests/test_links.py):

* :func:`link_forces` -- any set of chains or rings, (n, dim) arrays;
* :func:`ring_forces` -- the fast form for closed rings (first = 0..n-1, second a
  permutation), on 1-D x/y arrays, used by every step of a scene.

:class:`BagChains` holds the links of all bags of a scene and their bookkeeping
(tension sums for interval means, the largest tension, breaks, checkpoint state); the
YADE engine (``bagmodel.yade_adapter.BagLinks``) only reads positions and adds the
forces it returns.

The law is written once (``_law``); the two forms only shape its input and output.

Index: link_forces, ring_forces, ring_plan, BagChains, check_links, chain_indices.
"""
from __future__ import annotations

import numpy as np


def _law(x, v, first, second, plan, rest_length, k, eta, strength, intact):
    """The law itself, written once: x, v are lists of 1-D arrays, one per coordinate.

    Returns (tension, [force per coordinate], newly_broken); updates intact in place."""
    is_ring, prev = plan
    if is_ring:
        xf, vf = x, v
    else:
        xf, vf = [c[first] for c in x], [c[first] for c in v]
    d = [c[second] - cf for c, cf in zip(x, xf)]
    sq = d[0] * d[0]
    for dj in d[1:]:
        sq = sq + dj * dj
    length = np.sqrt(sq)
    unit = [dj / length for dj in d]
    rate = (v[0][second] - vf[0]) * unit[0]
    for c, cf, u in zip(v[1:], vf[1:], unit[1:]):
        rate = rate + (c[second] - cf) * u
    stretch = length - rest_length
    tension = k * stretch + eta * rate
    tension[(stretch <= 0.0) | (tension < 0.0) | ~intact] = 0.0
    newly_broken = tension > strength
    if newly_broken.any():
        intact[newly_broken] = False
        tension[newly_broken] = 0.0
    forces = []
    for u in unit:
        f_link = tension * u
        if is_ring:
            # force = 0; force[first] += f; force[second] -= f, as a gather
            forces.append((f_link + 0.0) - f_link[prev])
        else:
            f = np.zeros(len(x[0]))
            f[first] += f_link          # indices unique within first, and within second
            f[second] -= f_link
            forces.append(f)
    return tension, forces, newly_broken


def link_forces(pos, vel, first, second, rest_length, k, eta, strength, intact):
    """Link tensions and nodal forces of a set of links (2D or 3D coordinates).

    pos, vel: (n_particles, dim) positions (m) and velocities (m/s).
    first, second: (n_links,) particle indices of each link's ends; a particle may
    appear at most once in ``first`` and at most once in ``second`` (chains and
    rings of bag particles; see :func:`chain_indices`).
    rest_length: (n_links,) L0 (m).  k (N/m), eta (N s/m): scalars or (n_links,).
    strength: tension (N) above which a link breaks.
    intact: (n_links,) bool, updated in place (False = broken, permanently).

    Returns (tension (n_links,) in N, force (n_particles, dim) in N,
    newly_broken (n_links,) bool).  Broken and slack links carry zero tension.

    Example: two particles 1.001 m apart with L0 = 1 m, k = 1000 N/m, at rest: T = 1 N,
    +1 N along the link on the first particle, −1 N on the second.
    """
    pos, vel = np.asarray(pos, float), np.asarray(vel, float)
    dim = pos.shape[1]
    tension, f, newly_broken = _law([pos[:, j] for j in range(dim)], [vel[:, j] for j in range(dim)],
                                    first, second, (False, None), rest_length, k, eta, strength, intact)
    return tension, np.column_stack(f).reshape(pos.shape), newly_broken


def check_links(n_particles, first, second):
    """Raise ValueError unless first/second index a valid set of chains (see link_forces)."""
    first, second = np.asarray(first), np.asarray(second)
    if first.shape != second.shape:
        raise ValueError("first and second must have the same length")
    for name, idx in (("first", first), ("second", second)):
        if idx.size and (idx.min() < 0 or idx.max() >= n_particles):
            raise ValueError(f"{name} holds an index outside [0, {n_particles})")
        if np.unique(idx).size != idx.size:
            raise ValueError(f"a particle appears twice in {name}: links must form chains or rings")
    if np.any(first == second):
        raise ValueError("a link joins a particle to itself")


def chain_indices(n_particles, offset=0):
    """(first, second) indices of the closed chain offset..offset+n-1 (link i: i -> i+1)."""
    first = np.arange(n_particles) + offset
    second = np.roll(first, -1)
    return first, second


def ring_plan(first, second):
    """(is_ring, prev) for :func:`ring_forces`: is_ring when first = 0..n-1 and second is a
    permutation of it (then x[first] is x itself and the scatter force[second] -= f is the
    gather f[prev], prev the inverse of second)."""
    first, second = np.asarray(first), np.asarray(second)
    n = len(first)
    is_ring = bool(np.array_equal(first, np.arange(n)) and np.array_equal(np.sort(second), np.arange(n)))
    prev = np.empty(n, np.int64)
    if is_ring:
        prev[second] = np.arange(n)
    return is_ring, prev


def ring_forces(x, y, vx, vy, first, second, plan, rest_length, k, eta, strength, intact):
    """:func:`link_forces` in 2D on 1-D coordinate arrays (the same law, hence the same bits),
    fast for rings (``plan`` from :func:`ring_plan`): what a scene runs every step.

    x, y (m), vx, vy (m/s): (n_particles,) arrays; other arguments as in link_forces
    (intact updated in place).  Returns (tension (N), fx (N), fy (N), newly_broken)."""
    tension, (fx, fy), newly_broken = _law([x, y], [vx, vy], first, second, plan, rest_length, k, eta,
                                           strength, intact)
    return tension, fx, fy, newly_broken


class BagChains:
    """The links of all bags of a scene (bag k: a closed ring of its bag particles) and
    their bookkeeping, without YADE.

    n_per_bag: bag particles per bag; rest_lengths: per bag, (n,) L0 (m); k (N/m),
    eta (N s/m), strength (N): scalars or per link.  :meth:`update` takes the positions
    of one step and returns the forces; velocities are (x_n − x_{n−1})/dt.
    """

    def __init__(self, n_per_bag, rest_lengths, k, eta, strength):
        self.n_per_bag = [int(n) for n in n_per_bag]
        firsts, seconds, off = [], [], 0
        for n in self.n_per_bag:
            f, s = chain_indices(n, off)
            firsts.append(f)
            seconds.append(s)
            off += n
        self.first = np.concatenate(firsts) if firsts else np.zeros(0, int)
        self.second = np.concatenate(seconds) if seconds else np.zeros(0, int)
        self.rest = np.concatenate(rest_lengths) if len(rest_lengths) else np.zeros(0)
        check_links(off, self.first, self.second)
        self.k, self.eta, self.strength = k, eta, strength
        self.intact = np.ones(len(self.rest), bool)
        self.tension = np.zeros(len(self.rest))
        self.bag_of_link = np.repeat(np.arange(len(self.n_per_bag)), self.n_per_bag)
        self.active = True
        self.new_breaks = 0
        self.prev_pos = None
        self.tension_sum = np.zeros(len(self.rest))
        self.n_sum = 0
        self.tension_max = 0.0
        self._plan = ring_plan(self.first, self.second)

    def forces(self, pos, vel):
        """(tension, fx, fy, newly_broken) of the links at positions pos (n, 2) and velocities
        vel (n, 2), by :func:`ring_forces`; updates ``intact``, nothing else."""
        return ring_forces(pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1], self.first, self.second,
                           self._plan, self.rest, self.k, self.eta, self.strength, self.intact)

    def update(self, pos, dt):
        """One step: the link forces (fx, fy) in N on each particle at positions pos (n, 2) in m,
        with velocities (pos − previous pos)/dt (zero on the first call); tensions, sums,
        the running maximum and the break count are updated."""
        vel = np.zeros_like(pos) if self.prev_pos is None else (pos - self.prev_pos) / dt
        self.prev_pos = pos
        tension, fx, fy, new = self.forces(pos, vel)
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
        return fx, fy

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

    def mean_tension(self):
        """Mean link tension (N per m thickness) of each bag; broken/slack links count 0."""
        return np.bincount(self.bag_of_link, weights=self.tension) / np.asarray(self.n_per_bag)

    def take_mean_tension(self):
        """Mean link tension of each bag (N/m) averaged over the steps since the last call."""
        if self.n_sum == 0:
            return self.mean_tension()
        per_link = self.tension_sum / self.n_sum
        self.tension_sum[:] = 0.0
        self.n_sum = 0
        return np.bincount(self.bag_of_link, weights=per_link) / np.asarray(self.n_per_bag)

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
