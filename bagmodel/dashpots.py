"""What the contact dashpots mean physically: damping ratio, restitution, viscous share.

Table 1 gives every pair a dashpot η but no rule for it.  Seven of its nine non-zero
η are critical damping, η = 2√(m k): five for a mass of 0.150-0.174 kg per metre of
thickness, a disc of about 9 mm at 2700 kg/m³ in the middle of the 4-16 mm fill, and
two for the 0.9 mm bag particle (:func:`critical_mass`; docs/model.md, "The dashpots").  The presets scale every η
by ``damping_scale``, and coarsening and contact softening change the masses and
springs the dashpots act on.  This module turns a preset's dashpots into the two
numbers that decide what they do:

- the damping ratio ζ of a pair, and the restitution e it gives a collision
  (:func:`restitution`, YADE's no-attraction dashpot);
- the viscous share Π = η ε̇ / σ (:func:`viscous_share`): the dashpot's force between
  neighbours that close at the shear's rate, over the contact force at the stress
  they carry.  Π ≪ 1 is the quasi-static condition on the dashpots.

Plain numpy-free Python; ``python3 -m bagmodel.dashpots --preset fast`` prints the
table for one preset.
"""
from __future__ import annotations

import math
import sys

from .cli import OneLineParser
from .contacts import disc_mass, oscillators, pair_table
from .parameters import ParameterError, load_preset, preset_names


def damping_ratio(k, eta, m_eff):
    """ζ = η / (2√(k m_eff)) (dimensionless); k in N/m, η in N s/m, m_eff in kg."""
    return eta / (2.0 * math.sqrt(k * m_eff))


def critical_mass(k, eta):
    """The effective mass (kg, or kg/m with per-thickness k and η) at which η is
    critical damping: ζ = 1  <=>  m = η² / (4k)."""
    return eta ** 2 / (4.0 * k)


def restitution(zeta):
    """Coefficient of restitution of a linear spring-dashpot collision whose force
    may not pull (YADE's ViscElPhys sets a negative normal force to zero), so the
    contact ends when k x + η ẋ reaches 0, before the overlap does:

        e = exp(-ζ (π - 2 asin ζ) / √(1 - ζ²))          for ζ < 1,
        e = exp(-2)                                     for ζ = 1,
        e = exp(-2 ζ acosh ζ / √(ζ² - 1))               for ζ > 1.

    Derivation: x(t) = (v0/ω_d) e^{-ζω0 t} sin ω_d t; the force vanishes at
    ω_d t = π - 2 asin ζ, where ẋ = -v0 e^{-ζω0 t}; the overdamped branch is the
    same expression continued past ζ = 1.  Without the no-pull rule the textbook
    e = exp(-πζ/√(1-ζ²)) would apply; it is lower.
    """
    if zeta < 0:
        raise ValueError(f"zeta={zeta!r}: a damping ratio is >= 0")
    if zeta == 0:
        return 1.0
    if abs(zeta - 1.0) < 1e-9:
        return math.exp(-2.0)
    if zeta < 1.0:
        return math.exp(-zeta * (math.pi - 2.0 * math.asin(zeta)) / math.sqrt(1.0 - zeta ** 2))
    return math.exp(-2.0 * zeta * math.acosh(zeta) / math.sqrt(zeta ** 2 - 1.0))


def viscous_share(eta_per_area, strain_rate, stress):
    """Π = η ε̇ / σ (dimensionless).

    Two neighbours a distance d apart in a specimen deforming at ε̇ close at about
    ε̇ d, so their dashpot pushes with η ε̇ d; at stress σ the contact carries about
    σ d.  η in N s/m per m of thickness (N s/m²), ε̇ in 1/s, σ in Pa.
    """
    return eta_per_area * strain_rate / stress


def reference_disc(contacts):
    """(mass kg/m, diameter m) of the disc at whose mass Table 1's particle-particle
    η_n is critical damping (η = 2√(m k)); ``contacts`` are Table 1's, unscaled."""
    pp = contacts.particle_particle
    m = critical_mass(pp.kn, pp.eta_n)
    return m, 2.0 * math.sqrt(m / (contacts.density_kg_per_m3 * math.pi))


def reference_pair_zeta(preset):
    """ζ of the particle-particle normal dashpot between two of the preset's reference
    discs (Table 1's reference disc, diameter x size_scale), with the preset's k and η;
    and the same for Table 1 unscaled on the unscaled disc.  Returns (preset, table1)."""
    m_ref, d_ref = reference_disc(preset.table1)
    rho, t = preset.contacts.density_kg_per_m3, preset.geometry.thickness_m
    m = disc_mass(d_ref * preset.numerics.size_scale / 2, rho, t)
    p = pair_table(preset.contacts, t)["particle_particle"]
    q = pair_table(preset.table1, t)["particle_particle"]
    return (damping_ratio(p["kn"], p["eta_n"], m / 2),
            damping_ratio(q["kn"], q["eta_n"], disc_mass(d_ref / 2, rho, t) / 2))


def paper_damping_scale(preset):
    """The ``damping_scale`` that gives the preset Table 1's damping ratio between two
    reference discs: damping_scale x ζ_Table1 / ζ_preset = size_scale x √stiffness_scale
    for a preset whose disc density is the paper's."""
    z_preset, z_table1 = reference_pair_zeta(preset)
    return preset.numerics.damping_scale * z_table1 / z_preset


def paper_rate_for_share(paper_rate_per_s, damping_scale):
    """The strain rate (1/s) at which dashpots of Table 1 x ``damping_scale`` have the
    viscous share Π that Table 1's own have at the paper's rate: Π ∝ η ε̇, so
    ε̇ = paper_rate / damping_scale (Π does not depend on the masses or springs)."""
    return paper_rate_per_s / damping_scale


def dashpot_table(preset, sigma3_Pa):
    """Rows (dict) per pair and the bag link: k and η as the scene uses them (N/m, N s/m),
    m_eff of the lightest bodies (kg), ζ there, the restitution, and Π at the preset's
    strain rate and ``sigma3_Pa``; and the mass (kg/m) at which Table 1's own k_n, η_n of
    that pair are critical (nan for the bag link, which is not a Table 1 column)."""
    rate = preset.numerics.axial_strain_rate_per_s
    t = preset.geometry.thickness_m
    rows = []
    for name, (k, eta, m_eff, _dt) in oscillators(preset).items():
        z = damping_ratio(k, eta, m_eff)
        t1 = getattr(preset.table1, name, None)     # Table 1 as printed (YADE's pairs differ: docs/model.md)
        m_crit = critical_mass(t1.kn, t1.eta_n) if t1 is not None else math.nan
        rows.append(dict(oscillator=name, kn_N_per_m=k, eta_n_N_s_per_m=eta, m_eff_kg=m_eff,
                         zeta=z, restitution=restitution(z),
                         viscous_share=viscous_share(eta / t, rate, sigma3_Pa),
                         table1_critical_mass_kg_per_m=m_crit))
    return rows


def main(argv=None):
    names = preset_names()
    ap = OneLineParser(prog="python3 -m bagmodel.dashpots", error_prefix="bagmodel.dashpots: ",
                       description="The dashpots of a preset: damping ratio, restitution and viscous share "
                             "per pair, and what Table 1's dashpots would need (docs/model.md, 'The dashpots').")
    ap.add_argument("--preset", default="fast", help=f"one of {', '.join(names)} (default fast)")
    ap.add_argument("--sigma3-kPa", type=float, default=100.0, help="stress for the viscous share (kPa, > 0)")
    ap.add_argument("--paper-rate", type=float, default=0.029,
                    help="the paper's strain rate (1/s): 1 cm/s on the 0.343 m specimen at δ = 0°")
    args = ap.parse_args(argv)
    if args.preset not in names:
        ap.error(f"--preset={args.preset!r} is not defined (accepted: {', '.join(names)})")
    if not args.sigma3_kPa > 0 or not math.isfinite(args.sigma3_kPa):
        ap.error(f"--sigma3-kPa={args.sigma3_kPa!r} must be > 0")
    if not args.paper_rate > 0 or not math.isfinite(args.paper_rate):
        ap.error(f"--paper-rate={args.paper_rate!r} must be > 0")
    try:
        p = load_preset(args.preset)
    except ParameterError as e:
        ap.error(f"{e}")
    s = args.sigma3_kPa * 1e3
    print(f"preset {p.name}: damping_scale {p.numerics.damping_scale:g}, strain rate "
          f"{p.numerics.axial_strain_rate_per_s:g} /s, sigma3 {args.sigma3_kPa:g} kPa")
    print(f"{'oscillator':<18} {'zeta':>7} {'e':>6} {'Pi':>8} {'m_eff kg':>10} {'T1 m_crit kg/m':>15}")
    for r in dashpot_table(p, s):
        print(f"{r['oscillator']:<18} {r['zeta']:7.3f} {r['restitution']:6.3f} {r['viscous_share']:8.4f} "
              f"{r['m_eff_kg']:10.3g} {r['table1_critical_mass_kg_per_m']:15.3g}")
    m_ref, d_ref = reference_disc(p.table1)
    z_p, z_1 = reference_pair_zeta(p)
    f = paper_damping_scale(p)
    print(f"Table 1's particle-particle eta_n is critical for a disc of {m_ref:.3f} kg/m "
          f"(d = {d_ref * 1e3:.1f} mm); between two such discs zeta = {z_1:.2f} (e = {restitution(z_1):.3f})")
    print(f"this preset, two reference discs of {d_ref * p.numerics.size_scale * 1e3:.1f} mm: zeta = {z_p:.3f} "
          f"(e = {restitution(z_p):.3f})")
    pp1 = p.table1.particle_particle.eta_n
    print(f"Table 1's zeta there needs damping_scale {f:.3f}; Table 1's viscous share at the paper's rate "
          f"{args.paper_rate:g} /s (Pi = {viscous_share(pp1, args.paper_rate, s):.4f}) then needs "
          f"a strain rate of {paper_rate_for_share(args.paper_rate, f):.3g} /s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
