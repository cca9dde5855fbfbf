"""The tension-only bag-link law (paper §4.2, DESIGN §1), one pure-numpy kernel.

A bag is a closed chain of bag particles; link i joins particle ``i`` and particle
``nxt[i]``.  With L the current centre distance, L0 the rest length and
n = (x_j - x_i)/L:

    F = k (L - L0) + η dL/dt     if L > L0, clipped at F >= 0   (never compressive)
    F = 0                        if L <= L0                     (slack: no force)

acting along the line of centres only (no tangential component, zero friction):
+F n on particle i, -F n on particle j.  When F exceeds the tensile strength the
link breaks for good.  Forces are per metre of thickness (N/m) when k and η are
per unit thickness and the scene thickness is 1 m.
"""
from __future__ import annotations

import numpy as np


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
    """
    d = pos[second] - pos[first]
    length = np.sqrt((d * d).sum(axis=1))
    unit = d / length[:, None]
    rate = ((vel[second] - vel[first]) * unit).sum(axis=1)
    stretch = length - rest_length
    tension = k * stretch + eta * rate
    tension[(stretch <= 0.0) | (tension < 0.0) | ~intact] = 0.0
    newly_broken = tension > strength
    if newly_broken.any():
        intact[newly_broken] = False
        tension[newly_broken] = 0.0
    f_link = tension[:, None] * unit
    force = np.zeros_like(pos)
    force[first] += f_link          # indices unique within first, and within second
    force[second] -= f_link
    return tension, force, newly_broken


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
