"""Table 1 contact parameters mapped onto YADE's materials, per pair, and the time step.

YADE's ``Ip2_ViscElMat_ViscElMat_ViscElPhys`` builds a pair's k_n, k_s, η_n, η_s from the
two materials: k = k1 k2 / (k1 + k2) (springs in series), where a material value of 0
means "this side adds no compliance" so the pair takes the other side's value.  With
three kinds (particle P, bag particle B, wall W) and five pairs, Table 1 cannot be
reproduced everywhere: we choose per-kind values that reproduce the pairs that matter
most exactly (particle-particle, bag-bag, particle-wall and bag-wall k_n; particle-particle
η) and compute -- not guess -- what YADE then uses for every pair (:func:`pair_table`);
docs/model.md lists both.

Friction is set per pair, as written: the scene gives each bag its own bag-particle
material (so bag particles of different bags are a pair YADE can tell apart) and the
Ip2 a ``MatchMaker`` of friction angles on material ids (bagmodel.yade_adapter), one
per pair of :data:`PAIR_KINDS`, including ``bag_interface`` (bag particles of
different bags; not in Table 1).  The interface's shear spring can reach YADE only
through the bag material's k_s, which also acts within a bag, on particle-bag and on
bag-wall pairs; :func:`kind_materials` gives the bag material k_s only when the
interface has friction, and :func:`unreachable` refuses an override that the mapping
cannot deliver as written.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

KINDS = ("particle", "bag", "wall")
# Table 1's pairs: the time-step rule and the dashpot tables run over these
TABLE1_PAIR_KINDS = {"particle_particle": ("particle", "particle"), "bag_bag": ("bag", "bag"),
                     "particle_bag": ("particle", "bag"), "particle_wall": ("particle", "wall"),
                     "bag_wall": ("bag", "wall")}
# every pair YADE tells apart: bag_bag is two bag particles of one bag, bag_interface two of
# different bags (contact_pair)
PAIR_KINDS = {**TABLE1_PAIR_KINDS, "bag_interface": ("bag", "bag")}
# relative tolerance of "as written" (the series rule rounds)
REL_TOL = 1e-12


@dataclass(frozen=True)
class KindMaterial:
    """Per-kind material values handed to YADE's ViscElMat (per unit thickness).

    ``mu`` is the material's own friction coefficient (its ``frictionAngle`` = atan μ): the
    biaxial scene's Ip2 takes each pair's μ from its MatchMaker instead (:func:`pair_table`),
    a scene without one (yade_scripts/periodic.py) takes the smaller of the two."""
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


def interface_has_friction(contacts):
    """True when bag particles of different bags have friction (contacts.bag_interface.mu > 0)."""
    return contacts.bag_interface.mu > 0.0


def kind_materials(contacts):
    """Per-kind material values (dict kind -> KindMaterial) from Table 1 pairs.

    particle = 2 x particle-particle; bag = 2 x bag-bag in k_n and η_n; wall = 0 (rigid:
    the pair takes the other side's value).  The bag's k_s and η_s are 0 (frictionless
    bags, as Table 1), unless the interface has friction: then 2 x bag_interface's, so two
    bag particles of different bags get the interface's k_s, η_s (series of two equal
    bag materials).  The same material then gives bag particles of one bag k_s/2 among
    themselves, which carries no force there (μ = 0: YADE's law caps the shear force at
    0), and enters particle-bag and bag-wall k_s (:func:`pair_table`).  Each bag has its
    own material with these values (bagmodel.yade_adapter.make_materials).  ``mu``:
    particle and wall take their pairs' μ, bag 0 (the materials' own angles, used by a
    scene without the pair MatchMaker).
    """
    pp, bb, pw, bi = contacts.particle_particle, contacts.bag_bag, contacts.particle_wall, contacts.bag_interface
    on = interface_has_friction(contacts)
    return {
        "particle": KindMaterial(kn=2 * pp.kn, ks=2 * pp.ks, cn=2 * pp.eta_n, cs=2 * pp.eta_s, mu=pp.mu),
        "bag": KindMaterial(kn=2 * bb.kn, ks=2 * bi.ks if on else 0.0, cn=2 * bb.eta_n,
                            cs=2 * bi.eta_s if on else 0.0, mu=0.0),
        "wall": KindMaterial(kn=0.0, ks=0.0, cn=0.0, cs=0.0, mu=pw.mu),
    }


def pair_table(contacts, thickness=1.0):
    """What YADE uses per pair (dict pair -> dict kn, ks, eta_n, eta_s, mu; N/m, N s/m):
    k and η from the kinds' materials (:func:`kind_materials`) by YADE's series rule, μ the
    pair's own (the MatchMaker of bagmodel.yade_adapter.friction_matchmaker), for every
    pair of :data:`PAIR_KINDS`.  The scene's materials and MatchMaker are built from
    this function's inputs; the summary records its output (``contact_pairs_used``)."""
    mats = kind_materials(contacts)
    out = {}
    for pair, (a, b) in PAIR_KINDS.items():
        ma, mb = mats[a], mats[b]
        out[pair] = dict(kn=series(ma.kn, mb.kn) * thickness, ks=series(ma.ks, mb.ks) * thickness,
                         eta_n=series(ma.cn, mb.cn) * thickness, eta_s=series(ma.cs, mb.cs) * thickness,
                         mu=getattr(contacts, pair).mu)
    return out


def contact_pair(kind_a, kind_b, same_bag=False):
    """The pair (a key of :data:`PAIR_KINDS`) of a contact between bodies of kinds ``kind_a``
    and ``kind_b`` ("particle", "bag", "wall"); two bag particles are ``bag_bag`` when
    ``same_bag``, else ``bag_interface``."""
    ab = {kind_a, kind_b}
    if ab == {"bag"}:
        return "bag_bag" if same_bag else "bag_interface"
    for pair, kinds in TABLE1_PAIR_KINDS.items():
        if set(kinds) == ab:
            return pair
    raise ValueError(f"no contact pair between {kind_a!r} and {kind_b!r}")


# how each pair's k and η come out of the materials: why an override of it cannot be given
_MAPPING = {
    ("particle_bag", "kn"): "particle-bag k_n is the series of the particle material's "
                            "(2 x particle_particle) and the bag material's (2 x bag_bag)",
    ("particle_bag", "eta_n"): "particle-bag eta_n is the series of the particle material's "
                               "(2 x particle_particle) and the bag material's (2 x bag_bag)",
    ("particle_bag", "ks"): "particle-bag k_s is the series of the particle material's (2 x particle_particle) "
                            "and the bag material's (0, or 2 x bag_interface.ks when bag_interface.mu > 0)",
    ("particle_bag", "eta_s"): "particle-bag eta_s is the series of the particle material's (2 x particle_particle) "
                               "and the bag material's (0, or 2 x bag_interface.eta_s when bag_interface.mu > 0)",
    ("particle_wall", None): "the wall material is rigid, so particle-wall takes the particle material's "
                             "value, 2 x particle_particle",
    ("bag_wall", "kn"): "the wall material is rigid, so bag-wall takes the bag material's value, 2 x bag_bag",
    ("bag_wall", "eta_n"): "the wall material is rigid, so bag-wall takes the bag material's value, 2 x bag_bag",
    ("bag_wall", None): "the wall material is rigid, so bag-wall takes the bag material's value: "
                        "0, or 2 x bag_interface's when bag_interface.mu > 0",
    ("bag_interface", None): "the interface's shear spring and dashpot are the bag material's, "
                             "which are 0 unless contacts.bag_interface.mu > 0",
}


def unreachable(contacts, overrides):
    """Why an override of a contact value cannot reach YADE as written, as one line, or None.

    ``contacts``: the contacts as the preset gives them (bagmodel.parameters.Contacts, the
    overrides applied); ``overrides``: {(pair, key): value}.  An override of k_n, k_s, η_n
    or η_s must be what YADE then uses for its pair (:func:`pair_table`, to REL_TOL); an
    override of μ > 0 needs a shear spring there (k_s as used > 0), or it would do
    nothing; bag particles of one bag stay frictionless and shear-free among themselves
    (bag_bag μ, k_s, η_s: only 0)."""
    used = pair_table(contacts)
    for (pair, key), value in overrides.items():
        name = f"contacts.{pair}.{key}={value}"
        if pair == "bag_bag" and key in ("mu", "ks", "eta_s"):
            if value != 0.0:
                return (f"{name} cannot reach YADE as written: bag particles of one bag are frictionless "
                        f"and carry no shear among themselves, as their links (accepted: 0; friction "
                        f"between bags is contacts.bag_interface.mu)")
            continue
        if key == "mu":
            if value > 0.0 and used[pair]["ks"] <= 0.0:
                why = (" (give the interface a shear spring, contacts.bag_interface.ks > 0)"
                       if pair == "bag_interface" else
                       " (the bag material has a shear spring only when contacts.bag_interface.mu > 0)"
                       if pair == "bag_wall" else "")
                return (f"{name} would do nothing: the pair's k_s as YADE uses it is 0, so it carries no "
                        f"friction{why} (accepted: 0)")
            continue
        u = used[pair][key]
        if not math.isclose(u, value, rel_tol=REL_TOL, abs_tol=0.0):
            why = _MAPPING.get((pair, key)) or _MAPPING.get((pair, None), "")
            return (f"{name} cannot reach YADE as written: {why} (accepted: {u:.12g}, "
                    f"the value YADE uses)")
    return None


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
    bag_density_scale).  Pairs: the five Table 1 pairs as YADE combines them (the
    interface between bags has bag_bag's normal spring and dashpot), and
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
    # the interface's normal oscillator is bag_bag's (same k_n, η_n and masses)
    for pair, (a, b) in TABLE1_PAIR_KINDS.items():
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
        pairs[pair] = dataclasses.replace(t, **{k: geo(getattr(s, k), getattr(t, k))
                                                for k in ("kn", "ks") if hasattr(t, k)})
    return dataclasses.replace(stiff, **pairs)


def step_factors(before, after, thickness=1.0):
    """{pair: {"kn": f, "ks": f}}: what multiplies an existing contact's k_n and k_s when
    the contacts go from ``before`` to ``after`` (ratio of :func:`pair_table` values, 1
    where ``before`` has none).  YADE fixes a contact's k when the contact is made, so a
    change of materials reaches only new contacts; the old ones are scaled by these."""
    b, a = pair_table(before, thickness), pair_table(after, thickness)
    return {pair: {k: (a[pair][k] / b[pair][k] if b[pair][k] > 0 else 1.0) for k in ("kn", "ks")}
            for pair in PAIR_KINDS}
