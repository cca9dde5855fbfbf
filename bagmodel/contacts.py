"""Table 1 contact parameters mapped onto per-kind YADE materials, and the time step.

YADE's ``Ip2_ViscElMat_ViscElMat_ViscElPhys`` builds a pair's parameters from the
two materials: k = k1 k2 / (k1 + k2) (springs in series), the same for η, where a
material value of 0 means "this side adds no compliance" so the pair takes the
other side's value; the friction angle is the smaller of the two.  With three
kinds (particle P, bag particle B, wall W) and five pairs, Table 1 cannot be
reproduced everywhere.  We choose per-kind values that reproduce the pairs that
matter most exactly (particle-particle, bag-bag, particle-wall and bag-wall k_n;
particle-particle η) and compute -- not guess -- what YADE then uses for every
pair (:func:`pair_table`); docs/model.md lists both.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

KINDS = ("particle", "bag", "wall")
PAIR_KINDS = {"particle_particle": ("particle", "particle"), "bag_bag": ("bag", "bag"),
              "particle_bag": ("particle", "bag"), "particle_wall": ("particle", "wall"),
              "bag_wall": ("bag", "wall")}


@dataclass(frozen=True)
class KindMaterial:
    """Per-kind material values handed to YADE's ViscElMat (per unit thickness)."""
    kn: float
    ks: float
    cn: float
    cs: float
    mu: float


def series(a, b):
    """YADE's pair rule for stiffness and damping: a b/(a+b); 0 on one side -> the other."""
    if a == 0.0:
        return b
    if b == 0.0:
        return a
    return a * b / (a + b)


def kind_materials(contacts):
    """Per-kind material values (dict kind -> KindMaterial) from Table 1 pairs.

    particle = 2 x particle-particle; bag = 2 x bag-bag (ks = cs = 0: frictionless);
    wall = 0 (rigid: the pair takes the other side's value).  Friction: particle and
    wall take Table 1's 0.29, bag 0, so every pair with a bag particle is frictionless.
    """
    pp, bb, pw = contacts.particle_particle, contacts.bag_bag, contacts.particle_wall
    return {
        "particle": KindMaterial(kn=2 * pp.kn, ks=2 * pp.ks, cn=2 * pp.eta_n, cs=2 * pp.eta_s, mu=pp.mu),
        "bag": KindMaterial(kn=2 * bb.kn, ks=0.0, cn=2 * bb.eta_n, cs=0.0, mu=bb.mu),
        "wall": KindMaterial(kn=0.0, ks=0.0, cn=0.0, cs=0.0, mu=pw.mu),
    }


def pair_table(contacts, thickness=1.0):
    """What YADE uses per pair (dict pair -> dict kn, ks, eta_n, eta_s, mu; N/m, N s/m)."""
    mats = kind_materials(contacts)
    out = {}
    for pair, (a, b) in PAIR_KINDS.items():
        ma, mb = mats[a], mats[b]
        out[pair] = dict(kn=series(ma.kn, mb.kn) * thickness, ks=series(ma.ks, mb.ks) * thickness,
                         eta_n=series(ma.cn, mb.cn) * thickness, eta_s=series(ma.cs, mb.cs) * thickness,
                         mu=min(ma.mu, mb.mu))
    return out


def wall_kn_min(contacts, thickness=1.0):
    """The least stiffness (N/m) the wall servo divides by: one particle-wall contact's k_n,
    as YADE combines the pair (:func:`pair_table`), so a wall without contacts does not
    make the servo's step unbounded."""
    return pair_table(contacts, thickness)["particle_wall"]["kn"]


def disc_mass(radius, density, thickness=1.0):
    """Mass of a disc (kg): m = ρ π r² t."""
    return density * math.pi * radius ** 2 * thickness


def disc_inertia(mass, radius):
    """Polar moment of inertia of a disc (kg m²): I = m r²/2."""
    return 0.5 * mass * radius ** 2


def stable_dt(k, eta, m_eff):
    """Largest stable leapfrog step (s) of a damped oscillator (docs/design.md, "The damping-limited time step").

    dt ≤ (2/ω0)(√(1+ζ²) − ζ), ω0 = √(k/m_eff), ζ = η / (2√(k m_eff)).  k in N/m,
    η in N s/m, m_eff in kg.  Returns inf for k = 0.
    """
    if k <= 0.0:
        return math.inf
    w0 = math.sqrt(k / m_eff)
    zeta = eta / (2.0 * math.sqrt(k * m_eff))
    return (2.0 / w0) * (math.sqrt(1.0 + zeta ** 2) - zeta)


def oscillators(preset):
    """The scene's stiffest oscillators: dict name -> (k, η, m_eff, stable dt).

    Lightest bodies: the smallest disc and one bag particle (density x
    bag_density_scale).  Pairs: the five Table 1 pairs as YADE combines them, and
    the bag link (two bag particles, Table 1 bag-bag k_n and η_n).
    """
    g, c = preset.geometry, preset.contacts
    t = g.thickness_m
    rho = c.density_kg_per_m3
    m_disc = disc_mass(g.d_min_m / 2, rho, t)
    m_bag = disc_mass(g.bag_particle_diameter_m / 2, rho * preset.numerics.bag_density_scale, t)
    masses = {"particle": m_disc, "bag": m_bag, "wall": math.inf}
    table = pair_table(c, t)
    out = {}
    for pair, (a, b) in PAIR_KINDS.items():
        ma, mb = masses[a], masses[b]
        m_eff = ma if mb == math.inf else (ma * mb / (ma + mb))
        p = table[pair]
        out[pair] = (p["kn"], p["eta_n"], m_eff, stable_dt(p["kn"], p["eta_n"], m_eff))
    k, eta = preset.bag.link_kn * t, preset.bag.link_eta_n * t
    out["bag_link"] = (k, eta, m_bag / 2, stable_dt(k, eta, m_bag / 2))
    return out


def critical_dt(preset):
    """(dt_crit, limiting oscillator name): the smallest stable step over all oscillators."""
    osc = oscillators(preset)
    name = min(osc, key=lambda n: osc[n][3])
    return osc[name][3], name


def time_step(preset):
    """The run's time step (s): preset dt_s if set, else dt_safety x critical_dt."""
    if preset.numerics.dt_s > 0:
        return preset.numerics.dt_s
    return preset.numerics.dt_safety * critical_dt(preset)[0]


def between(soft, stiff, x):
    """Contacts a fraction ``x`` (0..1) of the way from ``soft`` to ``stiff``, geometrically:
    every k_n, k_s is soft^(1-x) stiff^x (N/m/m); η, μ and the density are ``stiff``'s.
    The stiffening of a specimen prepared with soft contacts (PreparePhase.stiffen) walks
    x = j/n, j = 0..n."""
    def geo(a, b):
        return a if a <= 0.0 or b <= 0.0 else a ** (1.0 - x) * b ** x
    pairs = {}
    for pair in PAIR_KINDS:
        s, t = getattr(soft, pair), getattr(stiff, pair)
        pairs[pair] = dataclasses.replace(t, kn=geo(s.kn, t.kn), ks=geo(s.ks, t.ks))
    return dataclasses.replace(stiff, **pairs)


def step_factors(before, after, thickness=1.0):
    """{pair: {"kn": f, "ks": f}}: what multiplies an existing contact's k_n and k_s when
    the contacts go from ``before`` to ``after`` (ratio of :func:`pair_table` values, 1
    where ``before`` has none).  YADE fixes a contact's k when the contact is made, so a
    change of materials reaches only new contacts; the old ones are scaled by these."""
    b, a = pair_table(before, thickness), pair_table(after, thickness)
    return {pair: {k: (a[pair][k] / b[pair][k] if b[pair][k] > 0 else 1.0) for k in ("kn", "ks")}
            for pair in PAIR_KINDS}
