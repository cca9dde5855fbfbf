"""The bag-link engine (bagmodel.yade_adapter.BagLinks) inside tiny YADE scenes.

Paper §4.2, docs/design.md ("The bag and its link law"): tension-only links, F = k ΔL + η dL/dt along the line of
centres, never compressive, no shear, breaking for good above the strength.

The scenes run inside the pytest process: ``register`` puts the engine into
``__main__._soilbag_objects`` (under pytest, ``__main__`` is pytest's own
module, which is where PyRunner evaluates its command).  Every scene is built
after ``O.reset()``.  The PyRunner gets ``initRun=True``: a PeriodicEngine skips
the very first iteration it sees otherwise, and "the force after one step"
would be no force.

Conventions checked here: after ``O.step()`` ``O.forces.f(id)`` holds the forces
of that step, computed from the positions at its start (read before the step);
``state.vel`` is then the leapfrog half-step velocity v_{n+1/2}.  The engine
estimates velocities as (x_n - x_{n-1})/dt, so the first step after creation has
no dashpot force.

BagLinks closes every bag into a ring: a two-particle bag has two links, 0->1 and
1->0.  Two-particle scenes give the closing link an unreachable rest length
(``SLACK``) so that exactly one link acts.

Units: SI, per metre of thickness (thickness 1 m).  Link law values from the
"paper" preset.  Tolerances are stated per test.
"""

import math

import numpy as np
import pytest

ya = pytest.importorskip(
    "bagmodel.yade_adapter",
    reason="YADE cannot be imported (needs the Debian yade package and /usr/bin/python3)")

from yade import O, Vector3  # noqa: E402
from yade.wrapper import ViscElMat, PyRunner  # noqa: E402

from bagmodel import contacts as ct  # noqa: E402
from bagmodel.geometry import bag_outline  # noqa: E402
from bagmodel.links import chain_indices, link_forces  # noqa: E402

from link_scene import link_engines  # noqa: E402
from link_law_constants import DT, ETA, K, MASS, P, R, RHO, STRENGTH, T  # noqa: E402,F401
L0 = 5 * R                                  # rest length > 2R: no contact
SLACK = 1.0                                 # rest length no link here ever reaches
DIR = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])   # link direction
PERP = np.array([-DIR[1], DIR[0]])
A0 = np.array([0.01, -0.02])


def build(points, rest, dynamic=True, vel=None, k=K, eta=ETA, strength=STRENGTH, dt=DT,
          bags=None):
    """Scene of discs at ``points``; ``bags`` (lists of indices into points, default one bag
    of all) with ``rest`` (list of rest-length arrays, one per bag).  Returns (ids, links)."""
    O.reset()
    mat = O.materials.append(ViscElMat(kn=2 * K, ks=0.0, cn=0.0, cs=0.0, frictionAngle=0.0,
                                       density=RHO))
    points = np.asarray(points, float)
    dyn = np.broadcast_to(dynamic, (len(points),))
    ids = [ya.add_disc(float(x), float(y), R, mat, RHO, T, dynamic=bool(d))
           for (x, y), d in zip(points, dyn)]
    if vel is not None:
        for i, v in zip(ids, np.asarray(vel, float)):
            O.bodies[i].state.vel = Vector3(v[0], v[1], 0.0)
    if bags is None:
        bags, rest = [list(range(len(ids)))], [np.asarray(rest, float)]
    links = ya.BagLinks([[ids[j] for j in b] for b in bags], rest, k, eta, strength)
    ya.register("bag_links", links)
    O.engines = link_engines()
    O.dt = dt
    return ids, links


def pair(stretch, vel_b=(0.0, 0.0), **kw):
    """A fixed at A0, B kinematic (dynamic False, moving at vel_b) at A0 + (L0+stretch) DIR."""
    b = A0 + (L0 + stretch) * DIR
    return build([A0, b], [L0, SLACK], dynamic=False, vel=[(0.0, 0.0), vel_b], **kw)


def pos(ids):
    return np.array([[O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]] for i in ids])


def vel(ids):
    return np.array([[O.bodies[i].state.vel[0], O.bodies[i].state.vel[1]] for i in ids])


def forces(ids):
    """(n, 2) forces of the last step; the out-of-plane force and all torques must be 0."""
    out = []
    for i in ids:
        f, t = O.forces.f(i), O.forces.t(i)
        assert f[2] == 0.0 and tuple(t) == (0.0, 0.0, 0.0)
        out.append((f[0], f[1]))
    return np.array(out)


def no_contacts():
    return not any(i.isReal for i in O.interactions)


def set_pos(i, p):
    O.bodies[i].state.pos = Vector3(float(p[0]), float(p[1]), 0.0)


# ---------------------------------------------------------------- pull / push / shear

@pytest.mark.parametrize("eta", [0.0, ETA])
def test_pull_static_gives_k_dl(eta):
    """Both ends held, link stretched by ΔL: +kΔL n on A, -kΔL n on B (rel 1e-9), every step."""
    dl = 1e-5
    ids, links = pair(dl, eta=eta)
    F = K * dl
    assert F < STRENGTH
    for _ in range(3):
        O.step()
        fa, fb = forces(ids)
        assert np.linalg.norm(fa - F * DIR) <= 1e-9 * F
        assert np.linalg.norm(fb + F * DIR) <= 1e-9 * F
        assert links.tension[0] == pytest.approx(F, rel=1e-9)
        assert links.tension[1] == 0.0                   # the closing link is slack
    assert no_contacts() and links.broken() == 0


def test_pull_moving_apart_adds_dashpot():
    """B moves away along the link at v: step 1 (no velocity history) gives kΔL; step 2 gives
    k(ΔL + v dt) + η v (rel 1e-9); the engine's velocity (x_n - x_{n-1})/dt matches v and its
    dashpot force η v (rel 1e-6)."""
    dl, v = 1e-5, 1.0
    ids, links = pair(dl, vel_b=v * DIR)
    x1 = pos(ids)
    O.step()
    assert np.linalg.norm(forces(ids)[0] - K * dl * DIR) <= 1e-9 * K * dl
    x2 = pos(ids)                                         # positions the engine reads next
    stretch = np.linalg.norm(x2[1] - x2[0]) - L0
    assert stretch == pytest.approx(dl + v * DT, rel=1e-9)
    O.step()
    assert np.array_equal(links.prev_pos, x2)
    assert ((x2[1] - x1[1]) / DT) @ DIR == pytest.approx(v, rel=1e-6)
    F = K * stretch + ETA * v
    fa, fb = forces(ids)
    assert np.linalg.norm(fa - F * DIR) <= 1e-9 * F
    assert np.linalg.norm(fb + F * DIR) <= 1e-9 * F
    assert links.tension[0] - K * stretch == pytest.approx(ETA * v, rel=1e-6)
    assert ETA * v > 1e-3 * F                            # the dashpot part is visible


def test_push_gives_no_force():
    """Compressed links carry nothing (exact 0): static; moving apart with η v > k|ΔL| (still
    slack); and stretched but closing so fast that kΔL + η rate < 0 (no compression)."""
    # static, L < L0
    ids, links = pair(-1e-5)
    for _ in range(2):
        O.step()
        assert np.all(forces(ids) == 0.0) and links.tension[0] == 0.0
    # slack but opening fast: k ΔL + η v > 0, still no force (needs η > k dt: a larger η)
    eta, v = 50 * K * DT, 1.0
    ids, links = pair(-1e-5, vel_b=v * DIR, eta=eta)
    O.step()
    O.step()
    stretch = np.linalg.norm(links.prev_pos[1] - links.prev_pos[0]) - L0
    assert stretch < 0 and K * stretch + eta * v > 0
    assert np.all(forces(ids) == 0.0) and links.tension[0] == 0.0
    # stretched but closing fast: kΔL + η rate < 0 -> clipped to 0
    v, dl = -1.0, 1e-5
    ids, links = pair(dl, vel_b=v * DIR, eta=eta)
    O.step()
    assert np.linalg.norm(forces(ids)[1] + K * dl * DIR) <= 1e-9 * K * dl   # control
    O.step()
    stretch = np.linalg.norm(links.prev_pos[1] - links.prev_pos[0]) - L0
    assert stretch > 0 and K * stretch + eta * v < 0
    assert np.all(forces(ids) == 0.0) and links.tension[0] == 0.0
    assert no_contacts()


@pytest.mark.parametrize("eta", [0.0, ETA])
def test_transverse_sliding_gives_no_shear(eta):
    """B slides perpendicular to the link at 1 m/s: the force stays on the current line of
    centres (perpendicular part <= 1e-12 kΔL) with magnitude k(L-L0) + η v·n (rel 1e-9)."""
    dl, v = 1e-5, 1.0
    ids, links = pair(dl, vel_b=v * PERP, eta=eta)
    O.step()
    fa, fb = forces(ids)
    assert np.linalg.norm(fb + K * dl * DIR) <= 1e-9 * K * dl
    for _ in range(5):
        x = pos(ids)
        d = x[1] - x[0]
        L = np.linalg.norm(d)
        n = d / L
        t = np.array([-n[1], n[0]])
        O.step()
        fa, fb = forces(ids)
        F = K * (L - L0) + eta * (v * PERP) @ n
        assert abs(fa @ t) <= 1e-12 * K * dl and abs(fb @ t) <= 1e-12 * K * dl
        assert fa @ n == pytest.approx(F, rel=1e-9)
        assert fb @ n == pytest.approx(-F, rel=1e-9)
    assert no_contacts()


# ---------------------------------------------------------------- breaking

def test_breaking_at_strength_is_permanent():
    """0.99 S holds; 1.01 S breaks (force 0 from that step on); back within range, then
    stretched again: still 0 (exact).  η = 0, so teleporting B adds no dashpot force."""
    ids, links = pair(0.99 * STRENGTH / K, eta=0.0)
    O.step()
    assert links.broken() == 0
    assert np.linalg.norm(forces(ids)[0]) == pytest.approx(0.99 * STRENGTH, rel=1e-9)
    set_pos(ids[1], A0 + (L0 + 1.01 * STRENGTH / K) * DIR)
    O.step()
    assert links.broken() == 1 and links.new_breaks == 1 and not links.intact[0]
    assert np.all(forces(ids) == 0.0)
    for stretch in (0.5, -0.5, 0.1, 0.9, 0.99):
        set_pos(ids[1], A0 + (L0 + stretch * STRENGTH / K) * DIR)
        for _ in range(2):
            O.step()
            assert np.all(forces(ids) == 0.0) and links.tension[0] == 0.0
    assert links.broken() == 1 and links.new_breaks == 1
    assert no_contacts()


def test_breaking_counts_the_dashpot():
    """Spring part below the strength, spring + dashpot above it: the link breaks
    (η = 50 k dt so that the dashpot force is large at a small stretch per step)."""
    eta = 50 * K * DT
    dl = 0.9 * STRENGTH / K
    v = 0.3 * STRENGTH / eta
    ids, links = pair(dl, vel_b=v * DIR, eta=eta)
    O.step()
    assert links.broken() == 0                            # no velocity history yet: 0.9 S
    O.step()
    stretch = np.linalg.norm(links.prev_pos[1] - links.prev_pos[0]) - L0
    assert K * stretch < STRENGTH < K * stretch + eta * v
    assert links.broken() == 1 and np.all(forces(ids) == 0.0)


# ---------------------------------------------------------------- energy

def centred_energy(xs, vs, rest, first, second, m=MASS):
    """Energies at x_n, n = 1..N-1: (product form ½m v_{n-1/2}·v_{n+1/2} + U, centred
    ½m ((v_{n-1/2}+v_{n+1/2})/2)² + U).  xs[n] is x_n, vs[n] is v_{n+1/2}."""
    d = xs[:, second] - xs[:, first]
    L = np.sqrt((d * d).sum(axis=2))
    U = 0.5 * K * (np.maximum(L - rest, 0.0) ** 2).sum(axis=1)
    prod = 0.5 * m * (vs[:-1] * vs[1:]).sum(axis=(1, 2)) + U[1:]
    vc = 0.5 * (vs[:-1] + vs[1:])
    centred = 0.5 * m * (vc * vc).sum(axis=(1, 2)) + U[1:]
    return prod, centred, L


class Recorder:
    """Post-step positions and velocities, collected by a PyRunner after NewtonIntegrator."""

    def __init__(self, ids):
        self.states = [O.bodies[i].state for i in ids]
        self.xs, self.vs = [], []

    def step(self):
        self.xs.append([(s.pos[0], s.pos[1]) for s in self.states])
        self.vs.append([(s.vel[0], s.vel[1]) for s in self.states])


def record(ids, n_steps):
    """Run n_steps steps; return x_n (positions before step n) and v_{n+1/2} (after it).

    One O.run(n, True) with a recording PyRunner: looping O.step() from Python costs ms
    per call (and O.run(1, True) tens of ms), O.run far less."""
    rec = Recorder(ids)
    ya.register("recorder", rec)
    x0 = pos(ids)
    O.engines = O.engines + [PyRunner(command="_soilbag_objects['recorder'].step()",
                                      iterPeriod=1, initRun=True)]
    O.run(n_steps, True)
    O.engines = O.engines[:-1]
    assert len(rec.xs) == n_steps
    xs = np.concatenate([x0[None], np.array(rec.xs[:-1])])
    return xs, np.array(rec.vs)


def test_energy_free_pair_undamped():
    """Two free particles, η = 0, link stretched by 5 % and spinning so that the tension-only
    link stays taut (a non-spinning pair goes slack and flies into contact: it does not
    oscillate).  dt = 0.3 stable_dt(k, 0, m/2), ~50 radial periods.  Centred total energy
    within 1 % (observed ~0.2 %), no drift (first vs last period means within 0.1 %),
    total momentum 0 (1e-12 m u)."""
    w0 = math.sqrt(K / (MASS / 2))
    dt = 0.3 * ct.stable_dt(K, 0.0, MASS / 2)
    L0p = 4 * R
    s = 0.05 * L0p
    u = 0.12 / math.sqrt(2) * w0 * L0p               # per particle, tangential
    a = np.array([-(L0p + s) / 2, 0.0])
    ids, links = build([a, -a], [L0p, SLACK], vel=[(0.0, -u), (0.0, u)], eta=0.0,
                       strength=math.inf, dt=dt)
    period = 2 * math.pi / w0
    n = int(50 * period / dt)
    xs, vs = record(ids, n)
    _, E, L = centred_energy(xs, vs, links.rest, links.first, links.second)
    assert np.all(L[:, 0] > L0p) and no_contacts()       # always taut, never touching
    assert L[:, 0].max() - L[:, 0].min() > 0.5 * s        # and it does oscillate
    E0 = E[0]
    assert np.ptp(E) / E0 < 1e-2
    per = int(period / dt)
    assert abs(E[-per:].mean() - E[:per].mean()) / E0 < 1e-3
    p = MASS * vs.sum(axis=1)
    assert np.abs(p).max() <= 1e-12 * MASS * u


def chain(stretch, amplitude, eta, dt):
    """A and C held, B free between them on the line; links A-B and B-C pre-stretched by
    ``stretch``, B displaced by ``amplitude`` (< stretch: both links stay taut), the ring's
    closing link C-A slack.  A linear oscillator with ω² = 2k/m, i.e. k/(m/2)."""
    a = A0
    b = A0 + (L0 + stretch + amplitude) * DIR
    c = A0 + 2 * (L0 + stretch) * DIR
    return build([a, b, c], [L0, L0, SLACK], dynamic=[False, True, False], eta=eta,
                 strength=math.inf, dt=dt)


def test_energy_taut_chain_exact_leapfrog_invariant():
    """Undamped linear oscillator (fixed-free-fixed chain), dt = 0.3 stable_dt(k, 0, m/2),
    50 periods.  Leapfrog with forces from the positions at the start of each step conserves
    ½m v_{n-1/2}·v_{n+1/2} + U(x_n) exactly: within 1e-9 here (a force one step late, or
    computed after the move, breaks this by orders of magnitude).  The centred energy is not
    conserved: it oscillates by q/(1-q) of the oscillation energy, q = (ω dt)²/4 (9 % here),
    as theory says (checked within 0.9x..1.0001x)."""
    dt = 0.3 * ct.stable_dt(K, 0.0, MASS / 2)
    w = math.sqrt(2 * K / MASS)
    stretch = 1e-5
    ids, links = chain(stretch, 0.5 * stretch, 0.0, dt)
    n = int(50 * 2 * math.pi / w / dt)
    xs, vs = record(ids, n)
    Q, E, L = centred_energy(xs, vs, links.rest, links.first, links.second)
    assert np.all(L[:, :2] > L0) and no_contacts()
    assert np.ptp(Q) / Q[0] < 1e-9
    q = (w * dt) ** 2 / 4
    Q_osc = Q[0] - K * stretch ** 2                      # above the pre-stressed rest state
    assert Q_osc == pytest.approx(K * (0.5 * stretch) ** 2, rel=1e-9)
    bound = q / (1 - q) * Q_osc
    assert 0.9 * bound < np.ptp(E) <= 1.0001 * bound


def test_energy_damped_chain_decays():
    """Same chain with η > 0 (ζ = 2η/(2 sqrt(2k m)) = 0.02), 20 periods.  The trajectory is
    the leapfrog recurrence with the engine's backward-difference velocity,
    x_{n+1} = (2 - (ω dt)² - c) x_n - (1 - c) x_{n-1}, c = 2η dt/m (1e-9 of the amplitude);
    the energy sampled once a period decreases every period (by at least half the
    continuous-time loss), and follows exp(-2η t/m) within 5 % at every step."""
    eta = 0.02 * math.sqrt(2 * K * MASS) / 2
    dt = 0.3 * ct.stable_dt(2 * K, 2 * eta, MASS)
    w = math.sqrt(2 * K / MASS)
    s, amp = 1e-5, 0.5e-5
    ids, links = chain(s, amp, eta, dt)
    per = int(round(2 * math.pi / w / dt))
    n = 20 * per + 1
    xs, vs = record(ids, n)
    x = (xs[:, 1] - xs[:, 0]) @ DIR - (L0 + s)
    c = 2 * eta / MASS * dt
    ref = np.empty(n)
    ref[:2] = x[0], x[0] * (1 - (w * dt) ** 2)        # first step: no velocity history
    for i in range(1, n - 1):
        ref[i + 1] = (2 - (w * dt) ** 2 - c) * ref[i] - (1 - c) * ref[i - 1]
    assert np.abs(x - ref).max() <= 1e-9 * amp
    Q, _, _ = centred_energy(xs, vs, links.rest, links.first, links.second)
    Q = Q - K * s ** 2                                   # energy above the pre-stressed rest
    sampled = Q[::per]
    loss = 1 - math.exp(-2 * eta / MASS * per * dt)
    assert np.all(np.diff(sampled) < -0.5 * loss * sampled[:-1])
    ratio = Q / np.exp(-c * np.arange(1, n))
    assert np.ptp(ratio) / ratio.mean() < 0.05
    assert sampled[-1] / sampled[0] < 0.1


# ---------------------------------------------------------------- engine vs kernel

def test_three_particle_ring_matches_kernel():
    """Triangle (ring of 3) of kinematic particles moving at different velocities, links
    stretched unevenly (one slack at first), η > 0: at every step the forces YADE holds equal
    link_forces() on the positions read before the step and the velocities YADE stores
    (0 on the first step: no history) -- abs 1e-9 x max force.  (A free tension-only
    triangle collapses and goes slack within a few steps: it would test little.)"""
    pts = np.array([[0.0, 0.0], [3e-3, 0.0], [1.4e-3, 2.6e-3]])
    first, second = chain_indices(3)
    side = np.linalg.norm(pts[second] - pts[first], axis=1)
    rest = side - np.array([1e-5, 2e-6, -3e-6])            # last link slack at first
    rng = np.random.default_rng(7)
    v0 = rng.normal(scale=0.2, size=(3, 2))
    ids, links = build(pts, rest, dynamic=False, vel=v0, strength=math.inf)
    intact = np.ones(3, bool)
    taut = 0
    for step in range(40):
        x = pos(ids)
        v = np.zeros_like(x) if step == 0 else vel(ids)
        O.step()
        _, f_kernel, _ = link_forces(x, v, first, second, rest, K, ETA, math.inf, intact)
        f = forces(ids)
        scale = np.abs(f_kernel).max()
        taut += scale > 0
        assert np.abs(f - f_kernel).max() <= 1e-9 * scale     # all slack: both exactly 0
    assert taut > 20 and no_contacts()


def test_real_bag_outline_matches_kernel():
    """Two 480-particle bag outlines (0.4 x 0.1 m, corner 0.01 m) expanded by 0.1 % and
    0.2 % about their centres: every link stretched; YADE forces equal the kernel's (rel
    1e-12), and the mean tension of each bag equals k·mean(stretch) (rel 1e-12) and
    k·expansion·mean(L0) (rel 1e-8)."""
    outline, spacing = bag_outline(480, 0.4, 0.1, 0.01)
    assert 2 * R < spacing
    rest = np.hypot(*(np.roll(outline, -1, axis=0) - outline).T)
    centres = [np.array([0.0, 0.0]), np.array([0.05, 0.3])]
    expansions = [1e-3, 2e-3]
    pts = np.concatenate([c + (1 + e) * outline for c, e in zip(centres, expansions)])
    n = len(outline)
    ids, links = build(pts, [rest, rest], dynamic=False, bags=[range(n), range(n, 2 * n)])
    O.step()
    x = pos(ids)
    first = np.concatenate([chain_indices(n)[0], chain_indices(n, n)[0]])
    second = np.concatenate([chain_indices(n)[1], chain_indices(n, n)[1]])
    r2 = np.concatenate([rest, rest])
    tension, f_kernel, _ = link_forces(x, np.zeros_like(x), first, second, r2, K, ETA, STRENGTH,
                                       np.ones(2 * n, bool))
    f = forces(ids)
    assert np.abs(f - f_kernel).max() <= 1e-12 * np.abs(f_kernel).max()
    stretch = np.linalg.norm(x[second] - x[first], axis=1) - r2
    assert np.all(stretch > 0) and np.all(K * stretch < STRENGTH)
    mean = links.mean_tension()
    for b, e in enumerate(expansions):
        sl = slice(b * n, (b + 1) * n)
        assert mean[b] == pytest.approx(K * stretch[sl].mean(), rel=1e-12)
        assert mean[b] == pytest.approx(K * e * rest.mean(), rel=1e-8)
    O.step()
    assert np.allclose(links.take_mean_tension(), mean, rtol=1e-12, atol=0)
    assert links.broken() == 0 and no_contacts()
