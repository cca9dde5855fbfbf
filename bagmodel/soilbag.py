"""A soilbag as a specification, and a user's study of it, from one TOML file.

    [soilbag.bag]        width_m, height_m, corner_radius_m, axial_stiffness_N_per_m (J),
                         tensile_strength_N_per_m, axial_damping_N_s_per_m (C), filling_pressure_Pa,
                         particle_spacing ("paper" | "touching")
    [soilbag.fill]       d_min_m, d_max_m, size_exponent, density_kg_per_m3, mu
    [soilbag.contacts]   <pair> = {kn, ks, eta_n, eta_s, mu}: Table 1 values replaced, at full
                         scale (pairs: particle_particle, bag_bag, particle_bag, particle_wall,
                         bag_wall; bag_interface = {ks, eta_s, mu})
    [soilbag.stack]      bags (1-6), arrangement ("column" | "running-bond"), columns (running bond:
                         bags per course, 2 or 3; default 2)
    [study]              deltas_deg, sigma3s_kPa, seeds, preset, results (a folder, relative to the file), stop_rule (optional)

Every [soilbag] key is optional: a missing one is the paper's (the presets file's [geometry],
[contacts] and [bag]), so an empty [soilbag] is the paper's bag.  Every [study] key but
``seeds`` (default 1) is required.  An unknown key, a value out of its range or parts that
do not fit (a bag lower than four of its largest discs, bag particles whose gap lets the
smallest disc through, a corner radius over half the bag) give one line naming the key, the
value and the accepted range (:class:`SpecError`).

The counts follow the bag: the bag particles keep the paper's spacing along the outline
(480 × perimeter / the paper's perimeter), or touch ("touching"); the discs in a bag keep the
paper's area fraction (921 × inner area / the paper's, × the paper's mean disc area / this
fill's).  :func:`overrides` gives the specification as ``spec.`` overrides of the presets
file (bagmodel.parameters.load_preset), which the preset then coarsens and scales as it does
the paper's: the paper's bag gives exactly the preset as written.  Plain Python.
Index: SpecError, Soilbag, UserStudy, read_study, soilbag_from_table, overrides, set_args.
"""
from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass

from . import geometry as geo
from .parameters import PAIR_KEYS, PAIRS, ParameterError, preset_names, read_presets

ARRANGEMENTS = ("column", "running-bond")
PLANNED_ARRANGEMENTS = ()
SPACINGS = ("paper", "touching")
MAX_BAGS = 6

# key -> (presets-file section, its key there, lo, hi, lo_open, hi_open), units in the names
BAG_KEYS = {
    "width_m": ("geometry", "bag_width_m", 0.05, 2.0, False, False),
    "height_m": ("geometry", "bag_height_m", 0.02, 1.0, False, False),
    "corner_radius_m": ("geometry", "corner_radius_m", 0.0, 0.5, False, False),
    "axial_stiffness_N_per_m": ("bag", "axial_stiffness_N_per_m", 0.0, 1e10, True, False),
    "tensile_strength_N_per_m": ("bag", "tensile_strength_N_per_m", 0.0, 1e8, True, False),
    "axial_damping_N_s_per_m": ("bag", "axial_damping_N_s_per_m", 0.0, 1e6, False, False),
    "filling_pressure_Pa": ("bag", "filling_pressure_Pa", 0.0, 1e7, True, False),
}
FILL_KEYS = {
    "d_min_m": ("geometry", "d_min_m", 0.0005, 0.1, False, False),
    "d_max_m": ("geometry", "d_max_m", 0.0005, 0.2, False, False),
    "size_exponent": ("geometry", "size_exponent", 1.0, 10.0, True, False),
    "density_kg_per_m3": ("contacts", "density_kg_per_m3", 100.0, 2.0e4, False, False),
    "mu": ("contacts.particle_particle", "mu", 0.0, 10.0, False, False),
}
CONTACT_RANGE = {"kn": (0.0, 1e13, True), "ks": (0.0, 1e13, False), "eta_n": (0.0, 1e9, False),
                 "eta_s": (0.0, 1e9, False), "mu": (0.0, 10.0, False)}
STACK_KEYS = ("bags", "arrangement", "columns")
STUDY_KEYS = ("deltas_deg", "sigma3s_kPa", "seeds", "preset", "results", "stop_rule")
REQUIRED_STUDY_KEYS = ("deltas_deg", "sigma3s_kPa", "preset", "results")


class SpecError(ValueError):
    """A specification that cannot be used; the message is one line naming the key."""


@dataclass(frozen=True)
class Soilbag:
    """A soilbag as specified, at full scale (SI): the bag, the fill, the contact values
    replaced ((pair, key) -> value) and the stack."""
    width_m: float
    height_m: float
    corner_radius_m: float
    axial_stiffness_N_per_m: float
    tensile_strength_N_per_m: float
    axial_damping_N_s_per_m: float
    filling_pressure_Pa: float
    particle_spacing: str
    d_min_m: float
    d_max_m: float
    size_exponent: float
    density_kg_per_m3: float
    mu: float
    contacts: tuple          # ((pair, key, value), ...)
    bags: int
    arrangement: str
    bag_particles: int       # full scale, derived
    discs_per_bag: int       # full scale, derived
    columns: int = 1         # bags per course: 1 for a column, 2 or 3 for running bond


@dataclass(frozen=True)
class UserStudy:
    """A user's study: the soilbag, δ list (deg), σ3 list (kPa), seeds 1..N, preset, results
    folder (absolute), the file it came from, and the stop rule its runs use
    (bagmodel.stop_rule.StopRule, or None: the preset's)."""
    soilbag: Soilbag
    deltas_deg: tuple
    sigma3s_kPa: tuple
    seeds: int
    preset: str
    results: str
    path: str
    stop_rule: object = None

    def set_args(self):
        """Every run's --set values: the soilbag's, then the stop rule's (its three preset keys)."""
        from .stop_rule import as_overrides
        return list(set_args(self.soilbag)) + (as_overrides(self.stop_rule) if self.stop_rule is not None else [])

    def as_study(self):
        """The grid study (bagmodel.studies.Study) this file declares: its δ and σ3 lists, its
        bags, seeds 1..N, the soilbag (and the file's stop rule) as --set overrides of every
        run, the calibration of the fill at every σ3 > 0, into the file's results folder.  The
        runner (`study run-file`) runs it and `analysis.cost --file` prices it."""
        from .studies import Study
        return Study(name=f"file:{os.path.basename(self.path)}", kind="grid",
                     description=f"the study of {self.path}", preset=self.preset, folder=self.results,
                     set=tuple(self.set_args()), calibration_set=self.calibration_box_args(),
                     deltas=self.deltas_deg, sigma3s=self.sigma3s_kPa,
                     calibration=True, bags=self.soilbag.bags, seeds_per_preset={"default": self.seeds})

    def calibration_box_args(self):
        """The --set values that put the calibration (the fill alone) in the stack's own box at
        δ = 0°, so that fill and soilbags are tested between the same walls: () where that box
        is the three-bag column's, which the calibration takes anyway (bagmodel.geometry.
        fitted_box with no bags); else the fixed box (geometry.specimen = "square") of the
        stack's fitted width and height (m), for a running-bond stack with its arrangement
        dropped (geometry.stack_columns = 1: a calibration has no bags to arrange).  A squat box strengthens the fill through its
        platens' friction: in the 2 × 3 running-bond wall's box (1.04 × 0.34 m) the fill is
        stronger than in the column's (0.44 × 0.34 m), docs/results.md."""
        from .case_identity import CaseRequest
        from .studies import case_args
        if self.soilbag.bags == 0:
            return ()
        g, g0 = (CaseRequest.from_args(list(case_args(0, 100, self.preset, n, 1, self.set_args())))[0]
                 .load_preset().geometry for n in (self.soilbag.bags, 0))
        if g.specimen != "fitted":
            return ()
        box = geo.fitted_box(g, 0.0, self.soilbag.bags)
        if box == geo.fitted_box(g0, 0.0, 0):
            return ()
        # a fixed box takes a column only: the fill has no arrangement (BAGS_ONLY)
        column = ("geometry.stack_columns=1",) if g.stack_columns != 1 else ()
        return column + ("geometry.specimen=square", f"geometry.specimen_width_m={box[0]!r}",
                         f"geometry.specimen_height_m={box[1]!r}")


def _fmt_range(lo, hi, lo_open, hi_open):
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def _number(name, v, lo, hi, lo_open=False, hi_open=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SpecError(f"{name}={v!r} must be a number (accepted: {_fmt_range(lo, hi, lo_open, hi_open)})")
    v = float(v)
    bad = not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi)
    if bad:
        raise SpecError(f"{name}={v:g} is outside the accepted range {_fmt_range(lo, hi, lo_open, hi_open)}")
    return v


def _table(name, v):
    if not isinstance(v, dict):
        raise SpecError(f"{name}={v!r} must be a table")
    return v


def _unknown(name, table, accepted):
    for k in table:
        if k not in accepted:
            raise SpecError(f"{name}.{k}: unknown key (accepted: {', '.join(accepted)})")


def _paper():
    """The presets file's physics: (geometry, contacts, bag) tables."""
    raw = read_presets()
    return raw["geometry"], raw["contacts"], raw["bag"]


def _inner_area(width, height, r):
    return width * height - (4.0 - math.pi) * r * r


def soilbag_from_table(t, where="soilbag"):
    """The :class:`Soilbag` of a ``[soilbag]`` table (dict), the paper's values where a key
    is missing; SpecError on an unknown key, a bad value or parts that do not fit."""
    t = _table(where, t if t is not None else {})
    _unknown(where, t, ("bag", "fill", "contacts", "stack"))
    geom0, contacts0, bag0 = _paper()
    sections = {"geometry": geom0, "bag": bag0, "contacts": contacts0,
                "contacts.particle_particle": contacts0["particle_particle"]}
    vals = {}
    for part, keys, extra in (("bag", BAG_KEYS, ("particle_spacing",)), ("fill", FILL_KEYS, ())):
        sub = _table(f"{where}.{part}", t.get(part, {}))
        _unknown(f"{where}.{part}", sub, tuple(keys) + extra)
        for k, (sec, fk, lo, hi, lo_open, hi_open) in keys.items():
            vals[k] = _number(f"{where}.{part}.{k}", sub.get(k, sections[sec][fk]), lo, hi, lo_open, hi_open)
    spacing = t.get("bag", {}).get("particle_spacing", geom0["bag_particle_spacing"])
    if spacing not in SPACINGS:
        raise SpecError(f"{where}.bag.particle_spacing={spacing!r} is not accepted (accepted: {', '.join(SPACINGS)})")
    B, H, r = vals["width_m"], vals["height_m"], vals["corner_radius_m"]
    dmin, dmax = vals["d_min_m"], vals["d_max_m"]
    if H > B:
        raise SpecError(f"{where}.bag.height_m={H:g} is above {where}.bag.width_m={B:g} "
                        "(accepted: a bag lying flat, height <= width)")
    if not r < 0.5 * H:
        raise SpecError(f"{where}.bag.corner_radius_m={r:g} is not below half the bag's height "
                        f"(accepted: [0, {0.5 * H:g}))")
    if not dmin < dmax:
        raise SpecError(f"{where}.fill.d_min_m={dmin:g} is not below {where}.fill.d_max_m={dmax:g} "
                        "(accepted: d_min_m < d_max_m)")
    if H < 4.0 * dmax:
        raise SpecError(f"{where}.bag.height_m={H:g} is under 4 of the largest discs "
                        f"(4 x {where}.fill.d_max_m = {4 * dmax:g} m; accepted: height_m >= {4 * dmax:g})")
    # contacts
    ct = _table(f"{where}.contacts", t.get("contacts", {}))
    _unknown(f"{where}.contacts", ct, PAIRS)
    replaced = []
    for pair, sub in ct.items():
        sub = _table(f"{where}.contacts.{pair}", sub)
        _unknown(f"{where}.contacts.{pair}", sub, PAIR_KEYS[pair])
        for k, v in sub.items():
            lo, hi, lo_open = CONTACT_RANGE[k]
            replaced.append((pair, k, _number(f"{where}.contacts.{pair}.{k}", v, lo, hi, lo_open)))
    if "mu" in t.get("fill", {}) and "mu" in ct.get("particle_particle", {}):
        raise SpecError(f"{where}.contacts.particle_particle.mu and {where}.fill.mu are the same value, given "
                        "twice (accepted: one of the two)")
    # stack
    st = _table(f"{where}.stack", t.get("stack", {}))
    _unknown(f"{where}.stack", st, STACK_KEYS)
    bags = st.get("bags", geo.STACK_BAGS)
    if isinstance(bags, bool) or not isinstance(bags, int) or not 1 <= bags <= MAX_BAGS:
        raise SpecError(f"{where}.stack.bags={bags!r} is not accepted (accepted: an integer in [1, {MAX_BAGS}])")
    arr = st.get("arrangement", "column")
    if arr in PLANNED_ARRANGEMENTS:
        raise SpecError(f"{where}.stack.arrangement={arr!r} is not built yet (accepted: {', '.join(ARRANGEMENTS)})")
    if arr not in ARRANGEMENTS:
        raise SpecError(f"{where}.stack.arrangement={arr!r} is not accepted (accepted: {', '.join(ARRANGEMENTS)})")
    if arr == "column":
        if "columns" in st:
            raise SpecError(f"{where}.stack.columns is for running bond only (accepted: with "
                            f"{where}.stack.arrangement='running-bond')")
        columns = 1
    else:
        from .parameters import MAX_STACK_COLUMNS
        columns = st.get("columns", 2)
        if isinstance(columns, bool) or not isinstance(columns, int) or not 2 <= columns <= MAX_STACK_COLUMNS:
            raise SpecError(f"{where}.stack.columns={columns!r} is not accepted (accepted: an integer in "
                            f"[2, {MAX_STACK_COLUMNS}], the bags of one course)")
        if bags % columns or bags // columns < 2:
            ok = [columns * c for c in range(2, MAX_BAGS + 1) if columns * c <= MAX_BAGS]
            raise SpecError(f"{where}.stack.bags={bags} does not make two or more whole courses of "
                            f"{columns} bags (accepted with columns={columns}: {', '.join(map(str, ok))})")
    # counts at full scale: the paper's spacing and area fraction carried to this bag
    d_bp = float(geom0["bag_particle_diameter_m"])
    per0 = geo.outline_perimeter(geom0["bag_width_m"], geom0["bag_height_m"], geom0["corner_radius_m"])
    per = geo.outline_perimeter(B, H, r)
    if spacing == "paper":
        n_bp = max(8, int(round(geom0["bag_particles"] * per / per0)))
    else:
        from .parameters import TOUCHING_PITCH
        n_bp = int(math.ceil(per / (TOUCHING_PITCH * d_bp)))
    gap = per / n_bp - d_bp
    if gap >= dmin:
        raise SpecError(f"{where}.fill.d_min_m={dmin:g} does not exceed the gap between bag particles "
                        f"({gap:.3g} m): the smallest disc would pass through the bag (accepted: d_min_m > {gap:.3g})")
    a0 = geo.expected_disc_area(geom0["d_min_m"], geom0["d_max_m"], geom0["size_exponent"])
    a = geo.expected_disc_area(dmin, dmax, vals["size_exponent"])
    n_discs = int(round(geom0["discs_per_bag"] * _inner_area(B, H, r) /
                        _inner_area(geom0["bag_width_m"], geom0["bag_height_m"], geom0["corner_radius_m"]) * a0 / a))
    if n_discs < 10:
        raise SpecError(f"{where}: the bag holds {n_discs} discs of the fill (accepted: at least 10; "
                        "a smaller d_max_m or a larger bag)")
    bag = Soilbag(particle_spacing=spacing, contacts=tuple(replaced), bags=bags, arrangement=arr,
                  bag_particles=n_bp, discs_per_bag=n_discs, columns=columns, **vals)
    if columns > 1:
        _check_no_overlap(bag, where)
    return bag


def _check_no_overlap(bag, where):
    """A running-bond stack whose bags come closer than one bag-particle diameter at any of
    0°, 30°, 45°, 90° cannot be built: SpecError (bagmodel.geometry.min_outline_gap)."""
    from .parameters import load_preset
    g = load_preset("paper", overrides=overrides(bag)).geometry
    for d in (0.0, 30.0, 45.0, 90.0):
        gap, pair = geo.min_outline_gap(geo.stack_outlines(g, bag.bags, d))
        if gap < g.bag_particle_diameter * (1 - 1e-9):
            raise SpecError(f"{where}.stack: bags {pair[0]} and {pair[1]} overlap at delta={d:g} "
                            f"(gap {gap:.3g} m between bag-particle centres; accepted: at least one "
                            f"bag-particle diameter, {g.bag_particle_diameter:.3g} m)")


def overrides(bag):
    """The ``spec.`` overrides (key -> value) that make the presets file's physics this
    soilbag's (bagmodel.parameters.load_preset applies them before the preset's coarsening).
    Only values that differ from the presets file are given, so the paper's bag gives none."""
    geom0, contacts0, bag0 = _paper()
    sections = {"geometry": geom0, "bag": bag0, "contacts": contacts0,
                "contacts.particle_particle": contacts0["particle_particle"]}
    out = {}

    def put(section, key, value):
        if sections[section][key] != value:
            out[f"spec.{section}.{key}"] = value
    for k, (sec, fk, *_rest) in {**BAG_KEYS, **FILL_KEYS}.items():
        put(sec, fk, getattr(bag, k))
    put("geometry", "bag_particle_spacing", bag.particle_spacing)
    if bag.particle_spacing == "paper":
        put("geometry", "bag_particles", bag.bag_particles)
    put("geometry", "discs_per_bag", bag.discs_per_bag)
    put("geometry", "stack_columns", bag.columns)
    for pair, k, v in bag.contacts:
        if contacts0[pair][k] != v:
            out[f"spec.contacts.{pair}.{k}"] = v
    return out


def set_args(bag):
    """The overrides as ``--set KEY=VALUE`` texts that read back as the same values
    (bagmodel.case_identity.parse_overrides), in a fixed order."""
    out = []
    for k, v in sorted(overrides(bag).items()):
        text = repr(float(v)) if isinstance(v, float) else str(v)
        out.append(f"{k}={text}")
    return out


def _number_list(name, v, lo, hi):
    if not isinstance(v, list) or not v:
        raise SpecError(f"{name}={v!r} must be a non-empty list of numbers in [{lo:g}, {hi:g}]")
    vals = [_number(f"{name}[{i}]", x, lo, hi) for i, x in enumerate(v)]
    if len(set(vals)) != len(vals):
        raise SpecError(f"{name}={v!r} lists a value twice (accepted: distinct values)")
    return tuple(vals)


def study_from_table(t, path):
    """The :class:`UserStudy` of a whole file's table ``t`` read from ``path``."""
    _unknown(os.path.basename(path), t, ("soilbag", "study"))
    if "study" not in t:
        raise SpecError("study: the [study] table is missing (keys: " + ", ".join(REQUIRED_STUDY_KEYS) + ")")
    st = _table("study", t["study"])
    _unknown("study", st, STUDY_KEYS)
    for k in REQUIRED_STUDY_KEYS:
        if k not in st:
            raise SpecError(f"study.{k} is missing (required: {', '.join(REQUIRED_STUDY_KEYS)})")
    bag = soilbag_from_table(t.get("soilbag", {}))
    deltas = _number_list("study.deltas_deg", st["deltas_deg"], 0.0, 90.0)
    sigma3s = _number_list("study.sigma3s_kPa", st["sigma3s_kPa"], 0.0, 1e4)
    seeds = st.get("seeds", 1)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= 1000:
        raise SpecError(f"study.seeds={seeds!r} is not accepted (accepted: an integer in [1, 1000])")
    preset = st["preset"]
    names = preset_names()
    if preset not in names:
        raise SpecError(f"study.preset={preset!r} is not a preset (accepted: {', '.join(names)})")
    res = st["results"]
    if not isinstance(res, str) or not res.strip():
        raise SpecError(f"study.results={res!r} must be a folder name")
    folder = res if os.path.isabs(res) else os.path.join(os.path.dirname(os.path.abspath(path)), res)
    # the preset must accept the soilbag (its coarsening of these parts)
    from .parameters import load_preset
    try:
        load_preset(preset, overrides=overrides(bag))
    except ParameterError as exc:
        raise SpecError(f"soilbag at preset {preset!r}: {exc}") from None
    rule = None
    if "stop_rule" in st:
        from .stop_rule import StopRule
        v = st["stop_rule"]
        if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                          for x in v)):
            raise SpecError(f"study.stop_rule={v!r} must be [drop_fraction, strain_margin, eps1_floor], "
                            "e.g. [0.25, 0.03, 0.08]")
        try:
            rule = StopRule(*(float(x) for x in v))
        except ValueError as exc:
            raise SpecError(f"study.{exc}") from None
    return UserStudy(soilbag=bag, deltas_deg=deltas, sigma3s_kPa=sigma3s, seeds=seeds, preset=preset,
                     results=os.path.normpath(folder), path=os.path.abspath(path), stop_rule=rule)


def read_study(path):
    """The :class:`UserStudy` of the TOML file at ``path``; SpecError for a file that is
    absent, not TOML, or not a valid study."""
    try:
        with open(path, "rb") as fh:
            t = tomllib.load(fh)
    except FileNotFoundError:
        raise SpecError(f"FILE={path}: no such file") from None
    except IsADirectoryError:
        raise SpecError(f"FILE={path} is a folder, not a study file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"FILE={path} is not valid TOML: {exc}") from None
    return study_from_table(t, path)
