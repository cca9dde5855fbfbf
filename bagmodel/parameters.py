"""Parameters as frozen dataclasses, loaded from the one presets file.

``load_preset(name)`` returns a :class:`Preset`: the shared physics (geometry,
Table 1 contacts, bag law) with the preset's explicit coarsening applied, and the
preset's numerical settings.  Every value is checked; a missing, unknown,
mistyped or out-of-range key raises :class:`ParameterError` with one line naming
the key, the value and what is accepted.
"""
from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass, fields

PRESETS_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "presets.toml")
SPECIMENS = ("fitted", "square")
BAG_PARTICLE_SPACINGS = ("paper", "touching")
# "touching": the bag particles' centre spacing along the outline, in diameters
TOUCHING_PITCH = 1.05
# keys of earlier presets files, and what replaced them
_RENAMED = {
    "loading_rate_m_per_s": "loading is an axial strain rate: set axial_strain_rate_per_s (1/s)",
}
TABLE1_PAIRS = ("particle_particle", "bag_bag", "particle_bag", "particle_wall", "bag_wall")
# every pair of the presets file: Table 1's five and the interface between bags (not in Table 1)
PAIRS = TABLE1_PAIRS + ("bag_interface",)
PAIR_KEYS = {**{pair: ("kn", "ks", "eta_n", "eta_s", "mu") for pair in TABLE1_PAIRS},
             "bag_interface": ("ks", "eta_s", "mu")}


MAX_STACK_COLUMNS = 3        # running bond: at most 3 bags per course (6 bags in 2 courses)


class ParameterError(ValueError):
    """Bad parameter: the message is one line, fit to print as it is."""


@dataclass(frozen=True)
class Geometry:
    bag_width_m: float
    bag_height_m: float
    corner_radius_m: float
    discs_per_bag: int
    d_min_m: float
    d_max_m: float
    size_exponent: float
    bag_particles: int
    bag_particle_diameter_m: float
    bag_particle_spacing: str
    specimen: str
    wall_clearance_m: float
    specimen_width_m: float
    specimen_height_m: float
    min_clearance_m: float
    fill_area_fraction: float
    growth_start: float
    thickness_m: float
    stack_columns: int = 1        # 1: the paper's column; >= 2: running bond (bagmodel.geometry)

    # short names used by bagmodel.geometry
    bag_width = property(lambda s: s.bag_width_m)
    bag_height = property(lambda s: s.bag_height_m)
    corner_radius = property(lambda s: s.corner_radius_m)
    d_min = property(lambda s: s.d_min_m)
    d_max = property(lambda s: s.d_max_m)
    bag_particle_diameter = property(lambda s: s.bag_particle_diameter_m)
    specimen_width = property(lambda s: s.specimen_width_m)
    specimen_height = property(lambda s: s.specimen_height_m)
    min_clearance = property(lambda s: s.min_clearance_m)
    wall_clearance = property(lambda s: s.wall_clearance_m)


@dataclass(frozen=True)
class PairContact:
    """Linear spring-dashpot + Coulomb contact of one pair of kinds (per unit thickness)."""
    kn: float      # N/m/m
    ks: float      # N/m/m
    eta_n: float   # N s/m/m
    eta_s: float   # N s/m/m
    mu: float      # friction coefficient


@dataclass(frozen=True)
class InterfaceContact:
    """The contact between bag particles of different bags (not a pair of Table 1): its
    normal spring and dashpot are bag_bag's; these are its shear spring, shear dashpot and
    friction (per unit thickness).  ks and eta_s reach YADE only with mu > 0
    (bagmodel.contacts.kind_materials)."""
    ks: float      # N/m/m
    eta_s: float   # N s/m/m
    mu: float      # friction coefficient


@dataclass(frozen=True)
class Contacts:
    density_kg_per_m3: float
    particle_particle: PairContact
    bag_bag: PairContact          # bag particles of one bag
    particle_bag: PairContact
    particle_wall: PairContact
    bag_wall: PairContact
    bag_interface: InterfaceContact   # bag particles of different bags


@dataclass(frozen=True)
class BagMaterial:
    """The bag as a material ([bag] of the presets file), per metre of thickness.

    T = J ε + C dε/dt along the bag (tension only), breaking at the tensile strength.
    """
    axial_stiffness_N_per_m: float   # J: tension per unit strain (N/m per m thickness)
    axial_damping_N_s_per_m: float   # C: tension per unit strain rate (N s/m per m thickness)
    tensile_strength_N_per_m: float  # tension (N/m per m thickness) at which a link breaks
    filling_pressure_Pa: float       # a bag is filled until its discs press on it this hard


@dataclass(frozen=True)
class BagLaw:
    """The bag law as the scene applies it, after the preset's numerics.

    One link of rest length L0 is a spring k = J/L0 and a dashpot η = C/L0 (per
    unit thickness): a chain of such links stretched uniformly carries
    T = k ΔL = J ΔL/L0 whatever L0 the preset's bag-particle count gives.
    """
    axial_stiffness_N_per_m: float   # J as used = [bag] J x bag_stiffness_scale
    axial_damping_N_s_per_m: float   # C as used = [bag] C x damping_scale
    tensile_strength_N_per_m: float
    filling_pressure_Pa: float
    link_rest_length_m: float        # nominal L0 = outline perimeter / bag particles
    link_kn: float                   # J / L0, N/m/m
    link_eta_n: float                # C / L0, N s/m/m

    def link_constants(self, rest_length_m, thickness_m):
        """(k, η) of links of rest length L0 (m, scalar or array) in a slice of thickness t:
        k = J t / L0 (N/m), η = C t / L0 (N s/m).  The scene gives every link its own L0;
        ``link_kn``/``link_eta_n`` are the same rule at the nominal L0 (time-step rule)."""
        return (self.axial_stiffness_N_per_m * thickness_m / rest_length_m,
                self.axial_damping_N_s_per_m * thickness_m / rest_length_m)


@dataclass(frozen=True)
class Numerics:
    description: str
    size_scale: float
    bag_density_scale: float
    damping_scale: float
    stiffness_scale: float
    prep_stiffness_scale: float      # 0: prepare at stiffness_scale; else prepare at it, shear at stiffness_scale
    bag_stiffness_scale: float
    dt_safety: float
    dt_s: float
    axial_strain_rate_per_s: float
    eps1_max: float
    record_every: int
    checkpoint_every_records: int
    growth_steps: int
    growth_stop_fraction: float
    prep_local_damping: float
    consolidation_max_steps: int
    unbalanced_tol: float
    stress_tol: float
    servo: str
    servo_tau_steps: int
    servo_max_vel_m_per_s: float
    shear_local_damping: float
    progress_s: float
    stop_drop_fraction: float      # the shear's stop rule (bagmodel/stop_rule.py); 0: off
    stop_strain_margin: float
    stop_eps1_floor: float


@dataclass(frozen=True)
class Preset:
    name: str
    geometry: Geometry        # after coarsening
    contacts: Contacts        # after stiffness/damping scaling: the contacts of the test
    bag: BagLaw               # the link law as used (J/L0, C/L0 after the numerics)
    numerics: Numerics
    table1: Contacts          # the paper's values, unscaled, for the record
    bag_material: BagMaterial  # [bag] as written, unscaled, for the record
    prep_contacts: Contacts | None = None   # contacts while the specimen is prepared, if not ``contacts``
    budget_dt_s: float = 0.0  # s: the time step the file's step budgets are counted at (0: this preset's own)

    def as_dict(self):
        return dataclasses.asdict(self)

    def budget_steps(self, steps, dt_s):
        """A step budget of the presets file (``growth_steps``, ``consolidation_max_steps``)
        as steps at the time step ``dt_s`` (s) the scene runs with: the same physical time,
        steps x budget_dt_s / dt_s, rounded (at least 1).  ``budget_dt_s`` is the preparation's
        time step of the preset as written, so the preset itself runs exactly the file's
        steps and a knob that changes the time step (dt_safety, dt_s, stiffness_scale,
        damping_scale, size_scale, bag_density_scale) gets the same physical time."""
        if self.budget_dt_s <= 0.0 or dt_s <= 0.0:
            return int(steps)
        return max(1, int(round(steps * (self.budget_dt_s / dt_s))))

    def preparation_budgets(self):
        """(growth steps, consolidation steps at most) at the preparation's own time step:
        :meth:`budget_steps` of the file's ``growth_steps`` and ``consolidation_max_steps``."""
        from .contacts import time_step
        dt = time_step(self.preparation())
        n = self.numerics
        return self.budget_steps(n.growth_steps, dt), self.budget_steps(n.consolidation_max_steps, dt)

    def preparation(self):
        """The preset as the specimen is prepared: ``contacts`` replaced by ``prep_contacts``
        (``prep_stiffness_scale`` x Table 1 stiffnesses), or the preset itself when the
        preparation uses the test's contacts."""
        if self.prep_contacts is None:
            return self
        return dataclasses.replace(self, contacts=self.prep_contacts, prep_contacts=None)


# accepted ranges: (lo, hi, lo_open, hi_open)
_RANGES = {
    "size_scale": (1.0, 10.0, False, False),
    "bag_density_scale": (0.0, 1e4, True, False),
    "damping_scale": (0.0, 10.0, False, False),
    "stiffness_scale": (0.0, 10.0, True, False),
    "prep_stiffness_scale": (0.0, 10.0, False, False),
    "bag_stiffness_scale": (0.0, 1.0, True, False),
    "axial_strain_rate_per_s": (0.0, 100.0, True, False),
    "wall_clearance_m": (0.0, 1.0, False, False),
    "filling_pressure_Pa": (0.0, 1e7, True, False),
    "dt_safety": (0.0, 1.5, True, False),
    "dt_s": (0.0, 1e-3, False, False),
    "eps1_max": (0.0, 0.5, True, False),
    "prep_local_damping": (0.0, 0.95, False, False),
    "unbalanced_tol": (0.0, 1.0, True, False),
    "stress_tol": (0.0, 0.5, True, False),
    "servo_max_vel_m_per_s": (0.0, 100.0, True, False),
    "shear_local_damping": (0.0, 0.95, False, False),
    "progress_s": (0.0, 3600.0, True, False),
    "stop_drop_fraction": (0.0, 1.0, False, True),
    "stop_strain_margin": (0.0, 0.5, True, False),
    "stop_eps1_floor": (0.0, 0.5, False, False),
    "fill_area_fraction": (0.0, 0.9, False, False),
    "growth_start": (0.3, 1.0, False, False),
    "growth_stop_fraction": (0.0, 10.0, True, False),
    "size_exponent": (1.0, 10.0, True, False),
    "mu": (0.0, 10.0, False, False),
}


def _check_value(where, key, value, typ):
    name = f"{where}.{key}"
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"{name}={value!r} must be an integer")
        if value <= 0:
            raise ParameterError(f"{name}={value} must be a positive integer")
        return value
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{name}={value!r} must be a number")
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(f"{name}={value} must be finite")
        if key in _RANGES:
            lo, hi, lo_open, hi_open = _RANGES[key]
            bad = value < lo or value > hi or (lo_open and value == lo) or (hi_open and value == hi)
            if bad:
                lb, rb = ("(" if lo_open else "["), (")" if hi_open else "]")
                raise ParameterError(f"{name}={value} is outside the accepted range {lb}{lo}, {hi}{rb}")
        elif key in ("ks", "eta_n", "eta_s", "axial_damping_N_s_per_m"):
            if value < 0:
                raise ParameterError(f"{name}={value} must be >= 0")
        elif value <= 0:
            raise ParameterError(f"{name}={value} must be > 0")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise ParameterError(f"{name}={value!r} must be a string")
        return value
    raise TypeError(typ)


def _build(cls, table, where):
    if not isinstance(table, dict):
        raise ParameterError(f"{where} must be a table of keys, got {table!r}")
    names = [f.name for f in fields(cls)]
    for key in table:
        if key not in names:
            raise ParameterError(f"{where}.{key}={table[key]!r}: {key} is not a known key "
                                 f"(accepted: {', '.join(names)})")
    kw = {}
    for f in fields(cls):
        if f.name not in table:
            raise ParameterError(f"{where}.{f.name} is missing from the presets file")
        typ = {"float": float, "int": int, "str": str, "PairContact": PairContact,
               "InterfaceContact": InterfaceContact}[f.type]
        if typ in (PairContact, InterfaceContact):
            kw[f.name] = _build(typ, table[f.name], f"{where}.{f.name}")
        else:
            kw[f.name] = _check_value(where, f.name, table[f.name], typ)
    return cls(**kw)


def read_presets(path=PRESETS_FILE):
    """The raw presets file as a dict (TOML)."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"presets file {path} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"presets file {path} is not valid TOML: {exc}") from None


def preset_names(path=PRESETS_FILE):
    return sorted(read_presets(path).get("presets", {}))


def touching_bag_particles(geom):
    """The number of bag particles along a bag's outline at which neighbours nearly touch:
    the least n whose spacing, perimeter / n (bagmodel.geometry.outline_perimeter), is at most
    TOUCHING_PITCH bag-particle diameters, so the gap (5 % of a diameter) is far narrower than
    another bag's particle and two touching outlines cannot interleave.  ``geom``: a Geometry
    (its bag size and, as coarsened, its bag-particle diameter in m)."""
    from .geometry import outline_perimeter
    per = outline_perimeter(geom.bag_width_m, geom.bag_height_m, geom.corner_radius_m)
    return int(math.ceil(per / (TOUCHING_PITCH * geom.bag_particle_diameter_m)))


SPEC_PREFIX = "spec."


def _apply_spec_override(raw, bag_table, key, value):
    """A soilbag specification's value (bagmodel/soilbag.py) as the presets file would hold it,
    before the preset coarsens and scales it: ``spec.geometry.<key>``, ``spec.bag.<key>``,
    ``spec.contacts.density_kg_per_m3``, ``spec.contacts.<pair>.<key>``.  The file's
    sections are edited in place (copies made by load_preset); the values are checked when
    the sections are built."""
    parts = key[len(SPEC_PREFIX):].split(".")
    accepted = ("spec.geometry.<key>, spec.bag.<key>, spec.contacts.density_kg_per_m3, "
                "spec.contacts.<pair>.<key>")
    if len(parts) == 2 and parts[0] == "geometry":
        if parts[1] not in raw["geometry"]:
            raise ParameterError(f"override {key}={value!r}: {parts[1]} is not a key of [geometry]")
        raw["geometry"][parts[1]] = float(value) if isinstance(value, int) and \
            isinstance(raw["geometry"][parts[1]], float) else value
    elif len(parts) == 2 and parts[0] == "bag":
        if parts[1] not in bag_table:
            raise ParameterError(f"override {key}={value!r}: {parts[1]} is not a key of [bag]")
        bag_table[parts[1]] = float(value) if isinstance(value, int) else value
    elif parts == ["contacts", "density_kg_per_m3"]:
        raw["contacts"]["density_kg_per_m3"] = float(value) if isinstance(value, int) else value
    elif len(parts) == 3 and parts[0] == "contacts" and parts[1] in PAIRS and parts[2] in PAIR_KEYS[parts[1]]:
        raw["contacts"][parts[1]][parts[2]] = float(value) if isinstance(value, int) else value
    else:
        raise ParameterError(f"override {key}={value!r} is not accepted (accepted: {accepted})")


def load_preset(name, path=PRESETS_FILE, overrides=None):
    """Load preset ``name``; ``overrides``: dict of Numerics keys, "bag.<key>" or
    "geometry.<key>" (the latter applied after coarsening) to replace, or "spec.<section>..."
    keys of a soilbag specification, which replace the presets file's own physics before the
    preset coarsens and scales it (:func:`_apply_spec_override`).

    Coarsening by ``size_scale`` k: disc and bag-particle diameters x k, discs per
    bag / k², bag particles / k (the gap between bag particles keeps its ratio to
    the smallest disc).  ``stiffness_scale`` multiplies every contact k,
    ``damping_scale`` every η.  ``prep_stiffness_scale`` > 0 (and unlike
    ``stiffness_scale``) prepares the specimen with contact k x it (``prep_contacts``,
    :meth:`Preset.preparation`); the scene then raises k to the test's before shear.  The bag keeps its axial stiffness J and strength
    (:func:`bag_law`).
    """
    raw = read_presets(path)
    presets = raw.get("presets", {})
    if name not in presets:
        raise ParameterError(f"preset={name!r} is not defined (accepted: {', '.join(sorted(presets))})")
    for section in ("geometry", "contacts", "bag"):
        if section not in raw:
            raise ParameterError(f"[{section}] is missing from the presets file {path}")
    table = dict(presets[name])
    raw = dict(raw, geometry=dict(raw["geometry"]),
               contacts={k: (dict(v) if isinstance(v, dict) else v) for k, v in raw["contacts"].items()})
    bag_table = dict(raw.get("bag", {}))
    geom_overrides, contact_overrides = {}, {}
    for k, v in (overrides or {}).items():
        if k.startswith(SPEC_PREFIX):
            _apply_spec_override(raw, bag_table, k, v)
            continue
        if k.startswith("contacts."):
            parts = k.split(".")
            if len(parts) != 3 or parts[1] not in PAIRS or parts[2] not in PAIR_KEYS[parts[1]]:
                raise ParameterError(f"override {k}={v!r}: expected contacts.<pair>.<kn|ks|eta_n|eta_s|mu> "
                                     f"(accepted pairs: {', '.join(TABLE1_PAIRS)}), or "
                                     f"contacts.bag_interface.<ks|eta_s|mu> (its k_n and eta_n are bag_bag's)")
            contact_overrides[(parts[1], parts[2])] = _check_value(f"contacts.{parts[1]}", parts[2],
                                                                   float(v) if isinstance(v, int) else v, float)
            continue
        if k.startswith("geometry."):
            key = k[9:]
            if key not in raw.get("geometry", {}):
                raise ParameterError(f"override {k}={v!r}: {key} is not a key of [geometry]")
            geom_overrides[key] = v
            continue
        if k.startswith("bag."):
            key = k[4:]
            if key not in bag_table:
                raise ParameterError(f"override {k}={v!r}: {key} is not a key of [bag] "
                                     f"(accepted: {', '.join('bag.' + b for b in sorted(bag_table))})")
            bag_table[key] = float(v) if isinstance(v, int) else v
            continue
        if k in _RENAMED:
            raise ParameterError(f"override {k}={v!r}: {k} is no longer a preset key; {_RENAMED[k]}")
        if k not in table:
            raise ParameterError(f"override {k}={v!r}: {k} is not a preset key "
                                 f"(accepted: {', '.join(sorted(table))})")
        if isinstance(table[k], float) and isinstance(v, int):
            v = float(v)
        table[k] = v
    for k in table:
        if k in _RENAMED:
            raise ParameterError(f"presets.{name}.{k}: {k} is no longer a preset key; {_RENAMED[k]}")
    num = _build(Numerics, table, f"presets.{name}")
    if num.servo not in ("pi", "tsc"):
        raise ParameterError(f"presets.{name}.servo={num.servo!r} is not accepted (accepted: pi, tsc)")
    geom = _build(Geometry, raw["geometry"], "geometry")
    table1 = _build(Contacts, raw["contacts"], "contacts")
    material = _build(BagMaterial, bag_table, "bag")
    k = num.size_scale
    geom = dataclasses.replace(
        geom,
        d_min_m=geom.d_min_m * k, d_max_m=geom.d_max_m * k,
        discs_per_bag=max(1, int(round(geom.discs_per_bag / k ** 2))),
        bag_particles=max(8, int(round(geom.bag_particles / k))),
        bag_particle_diameter_m=geom.bag_particle_diameter_m * k)
    if geom_overrides:
        # applied after coarsening: they set the value the scene uses
        table_g = dataclasses.asdict(geom)
        table_g.update(geom_overrides)
        geom = _build(Geometry, table_g, "geometry (with overrides)")
    if geom.bag_particle_spacing not in BAG_PARTICLE_SPACINGS:
        raise ParameterError(f"geometry.bag_particle_spacing={geom.bag_particle_spacing!r} is not accepted "
                             f"(accepted: {', '.join(BAG_PARTICLE_SPACINGS)})")
    if geom.bag_particle_spacing == "touching":
        if "bag_particles" in geom_overrides:
            raise ParameterError("geometry.bag_particles cannot be set with geometry.bag_particle_spacing=touching "
                                 "(which gives the count; accepted: one of the two)")
        geom = dataclasses.replace(geom, bag_particles=touching_bag_particles(geom))
    if isinstance(geom.stack_columns, bool) or not isinstance(geom.stack_columns, int) or \
            not 1 <= geom.stack_columns <= MAX_STACK_COLUMNS:
        raise ParameterError(f"geometry.stack_columns={geom.stack_columns!r} is not accepted (accepted: an "
                             f"integer in [1, {MAX_STACK_COLUMNS}]: 1 a column, 2 or more running bond)")
    if geom.stack_columns > 1 and geom.specimen != "fitted":
        raise ParameterError(f"geometry.stack_columns={geom.stack_columns} needs geometry.specimen='fitted' "
                             f"(accepted: running bond in the fitted box; the square fits a column only)")
    if geom.specimen not in SPECIMENS:
        raise ParameterError(f"geometry.specimen={geom.specimen!r} is not accepted "
                             f"(accepted: {', '.join(SPECIMENS)})")
    contacts = _scaled_contacts(table1, num.stiffness_scale, num.damping_scale, contact_overrides)
    prep = None
    if num.prep_stiffness_scale > 0 and num.prep_stiffness_scale != num.stiffness_scale:
        prep = _scaled_contacts(table1, num.prep_stiffness_scale, num.damping_scale, contact_overrides)
    if contact_overrides:
        # an override must reach YADE as written (bagmodel.contacts.unreachable), not be
        # recorded and ignored
        from .contacts import unreachable
        for c in (contacts,) if prep is None else (contacts, prep):
            why = unreachable(c, contact_overrides)
            if why:
                raise ParameterError(why)
    bag = bag_law(material, geom, num)
    preset = Preset(name=name, geometry=geom, contacts=contacts, bag=bag, numerics=num, table1=table1,
                    bag_material=material, prep_contacts=prep)
    # the step budgets are counted at the preparation's time step of the preset as written,
    # for the soilbag as specified: a specification (spec. keys) is a material, so the preset's
    # budgets keep their steps at its own time step, while a numerical knob keeps the time
    from .contacts import time_step
    spec = {k: v for k, v in (overrides or {}).items() if k.startswith(SPEC_PREFIX)}
    written = preset if len(spec) == len(overrides or {}) else load_preset(name, path, overrides=spec)
    return dataclasses.replace(preset, budget_dt_s=time_step(written.preparation()))


def _scaled_contacts(table1, fs, fd, contact_overrides):
    """Table 1 with every contact k x ``fs`` and every η x ``fd``; then the contact
    overrides, which give the value as used (an experiment on one pair)."""
    scaled = {}
    for p in PAIRS:
        c = getattr(table1, p)
        scale = {"kn": fs, "ks": fs, "eta_n": fd, "eta_s": fd}
        scaled[p] = dataclasses.replace(c, **{k: getattr(c, k) * scale[k] for k in PAIR_KEYS[p] if k in scale})
    for (pair, key), v in contact_overrides.items():
        scaled[pair] = dataclasses.replace(scaled[pair], **{key: v})
    return Contacts(density_kg_per_m3=table1.density_kg_per_m3, **scaled)


def bag_law(material, geom, num):
    """The link law of a preset: k = J/L0, η = C/L0 with L0 = outline perimeter / bag particles.

    J and the strength are the bag's: ``stiffness_scale`` (contacts), ``size_scale``
    (which sets L0) and density scaling leave them unchanged.  Only the separately
    named ``bag_stiffness_scale`` softens J (a speed knob the accuracy map must
    measure); ``damping_scale`` scales C as it scales every dashpot.
    """
    from .geometry import outline_perimeter
    L0 = outline_perimeter(geom.bag_width_m, geom.bag_height_m, geom.corner_radius_m) / geom.bag_particles
    J = material.axial_stiffness_N_per_m * num.bag_stiffness_scale
    C = material.axial_damping_N_s_per_m * num.damping_scale
    return BagLaw(axial_stiffness_N_per_m=J, axial_damping_N_s_per_m=C,
                  tensile_strength_N_per_m=material.tensile_strength_N_per_m,
                  filling_pressure_Pa=material.filling_pressure_Pa,
                  link_rest_length_m=L0, link_kn=J / L0, link_eta_n=C / L0)


# the bag_interface pair as the presets file introduced it: frictionless, so a run recorded
# before the pair existed (whose bags were frictionless between them) is that run
INTERFACE_INTRODUCED = {"ks": 1.4e7, "eta_s": 0.0, "mu": 0.0}
