"""Tests of bagmodel.parameters: loading, coarsening and error paths of presets.toml.

Expected values come from the presets file read independently with tomllib (or
typed in where stated).  Bad presets files are made by copying the real file to
tmp_path and editing one line of its text.
"""

import math
import re
import tomllib

import pytest

from bagmodel import parameters as P
from bagmodel.parameters import ParameterError, load_preset, preset_names

with open(P.PRESETS_FILE, "rb") as _fh:
    RAW = tomllib.load(_fh)
TEXT = open(P.PRESETS_FILE).read()
PAIRS = ("particle_particle", "bag_bag", "particle_bag", "particle_wall", "bag_wall")


# ---------------------------------------------------------------- helpers for bad files

def edit(section, key, new_line, text=TEXT):
    """Replace the line `key = ...` inside [section] by new_line (None: delete it)."""
    out, current, done = [], None, False
    for line in text.splitlines(keepends=True):
        m = re.match(r"\s*\[([^\]]+)\]", line)
        if m:
            current = m.group(1).strip()
        if current == section and re.match(rf"\s*{re.escape(key)}\s*=", line) and not done:
            done = True
            if new_line is not None:
                out.append(new_line + "\n")
            continue
        out.append(line)
    assert done, f"{section}.{key} not in presets file"
    return "".join(out)


def insert_after_header(section, new_line, text=TEXT):
    out = []
    for line in text.splitlines(keepends=True):
        out.append(line)
        if line.strip() == f"[{section}]":
            out.append(new_line + "\n")
    assert len(out) > len(text.splitlines()), section
    return "".join(out)


def write(tmp_path, text):
    path = tmp_path / "presets.toml"
    path.write_text(text)
    return str(path)


def error_of(path, name="smoke", **kw):
    with pytest.raises(ParameterError) as info:
        load_preset(name, path=path, **kw)
    msg = str(info.value)
    assert "\n" not in msg            # one line, fit to print
    return msg


# ---------------------------------------------------------------- loading

def test_all_presets_load():
    names = preset_names()
    assert set(names) == set(RAW["presets"])
    assert {"smoke", "fast", "paper"} <= set(names)
    for name in names:
        p = load_preset(name)
        assert p.name == name
        assert p.numerics.description == RAW["presets"][name]["description"]
        assert p.numerics.servo in ("pi", "tsc")
        assert isinstance(p.geometry.discs_per_bag, int)
        d = p.as_dict()
        assert d["numerics"]["size_scale"] == RAW["presets"][name]["size_scale"]


def test_copy_of_real_file_loads_identically(tmp_path):
    path = write(tmp_path, TEXT)
    assert load_preset("fast", path=path) == load_preset("fast")


def test_table1_kept_unscaled():
    for name in preset_names():
        t1 = load_preset(name).table1
        assert t1.density_kg_per_m3 == RAW["contacts"]["density_kg_per_m3"]
        for pair in PAIRS:
            for key, val in RAW["contacts"][pair].items():
                assert getattr(getattr(t1, pair), key) == pytest.approx(val, rel=1e-15)
    # and those are the paper's Table 1 k_n (typed in from the paper)
    t1 = load_preset("paper").table1
    assert [getattr(t1, p).kn for p in PAIRS] == [9.0e9, 9.0e8, 9.0e8, 1.8e10, 1.8e9]


# ---------------------------------------------------------------- coarsening and scaling

@pytest.mark.parametrize("name", ["smoke", "fast", "paper"])
def test_size_coarsening(name):
    g0, k = RAW["geometry"], RAW["presets"][name]["size_scale"]
    g = load_preset(name).geometry
    assert g.d_min_m == pytest.approx(g0["d_min_m"] * k, rel=1e-14)
    assert g.d_max_m == pytest.approx(g0["d_max_m"] * k, rel=1e-14)
    assert g.bag_particle_diameter_m == pytest.approx(g0["bag_particle_diameter_m"] * k, rel=1e-14)
    assert g.discs_per_bag == round(g0["discs_per_bag"] / k ** 2)
    assert g.bag_particles == round(g0["bag_particles"] / k)
    # unchanged by coarsening
    for key in ("bag_width_m", "bag_height_m", "corner_radius_m", "specimen_width_m",
                "specimen_height_m", "min_clearance_m", "size_exponent", "fill_area_fraction",
                "growth_start", "thickness_m"):
        assert getattr(g, key) == pytest.approx(g0[key], rel=1e-15), key


def test_size_coarsening_hand_values():
    # smoke, k = 2.5: 921/6.25 = 147.4 -> 147 discs; 480/2.5 = 192 bag particles of 2.25 mm
    g = load_preset("smoke").geometry
    assert (g.discs_per_bag, g.bag_particles) == (147, 192)
    assert g.bag_particle_diameter_m == pytest.approx(2.25e-3, rel=1e-12)
    assert (g.d_min_m, g.d_max_m) == (pytest.approx(0.010), pytest.approx(0.040))
    # fast, k = 1.5: 921/2.25 = 409.3 -> 409; 480/1.5 = 320
    g = load_preset("fast").geometry
    assert (g.discs_per_bag, g.bag_particles) == (409, 320)
    # paper: unchanged
    g = load_preset("paper").geometry
    assert (g.discs_per_bag, g.bag_particles, g.d_min_m) == (921, 480, 0.004)


def test_bag_gap_keeps_its_ratio_to_smallest_disc():
    # gap = perimeter/n_bp - d_bp; perimeter = 2(B+H) - (8 - 2 pi) rc
    def ratio(g):
        per = 2 * (g.bag_width_m + g.bag_height_m) - (8 - 2 * math.pi) * g.corner_radius_m
        return (per / g.bag_particles - g.bag_particle_diameter_m) / g.d_min_m
    r0 = ratio(load_preset("paper").geometry)
    for name in ("smoke", "fast"):
        assert ratio(load_preset(name).geometry) == pytest.approx(r0, rel=0.01), name


@pytest.mark.parametrize("name", ["smoke", "fast", "paper"])
def test_stiffness_and_damping_scaling(name):
    p = load_preset(name)
    fs, fd = RAW["presets"][name]["stiffness_scale"], RAW["presets"][name]["damping_scale"]
    for pair in PAIRS:
        raw, got = RAW["contacts"][pair], getattr(p.contacts, pair)
        assert got.kn == pytest.approx(raw["kn"] * fs, rel=1e-14)
        assert got.ks == pytest.approx(raw["ks"] * fs, rel=1e-14)
        assert got.eta_n == pytest.approx(raw["eta_n"] * fd, rel=1e-14)
        assert got.eta_s == pytest.approx(raw["eta_s"] * fd, rel=1e-14)
        assert got.mu == raw["mu"]
    assert p.contacts.density_kg_per_m3 == RAW["contacts"]["density_kg_per_m3"]
    # the bag is a material: stiffness_scale leaves J and the strength alone
    assert p.bag.axial_stiffness_N_per_m == pytest.approx(RAW["bag"]["axial_stiffness_N_per_m"], rel=1e-14)
    assert p.bag.link_kn * p.bag.link_rest_length_m == pytest.approx(
        RAW["bag"]["axial_stiffness_N_per_m"], rel=1e-12)
    assert p.bag.link_eta_n * p.bag.link_rest_length_m == pytest.approx(
        RAW["bag"]["axial_damping_N_s_per_m"] * fd, rel=1e-12)
    assert p.bag.tensile_strength_N_per_m == RAW["bag"]["tensile_strength_N_per_m"]


def test_bag_J_is_table1_on_the_paper_outline():
    # Table 1 bag-bag k_n = 9e8 N/m/m on 480 links of L0 = perimeter/480 (2.0476 mm)
    p = load_preset("paper")
    per = 2 * (0.4 + 0.1) - (8 - 2 * math.pi) * 0.01
    assert p.bag.link_rest_length_m == pytest.approx(per / 480, rel=1e-12)
    assert p.bag.link_kn == pytest.approx(9.0e8, rel=1e-3)
    assert p.bag.axial_stiffness_N_per_m == pytest.approx(1.84e6, rel=0.01)


def test_bag_J_and_strength_do_not_change_with_numerical_knobs():
    """J = k L0 and the strength are the same in every preset and under every
    numerical override (contact stiffness, coarsening, bag-particle count, density)."""
    ref = load_preset("paper").bag
    variants = [load_preset(n) for n in ("tiny", "smoke", "fast", "paper")]
    variants += [load_preset("fast", overrides=o) for o in (
        {"stiffness_scale": 1.0}, {"stiffness_scale": 0.01}, {"size_scale": 3.0},
        {"bag_density_scale": 1.0}, {"geometry.bag_particles": 777}, {"dt_safety": 0.25})]
    for p in variants:
        J = p.bag.link_kn * p.bag.link_rest_length_m
        assert J == pytest.approx(ref.axial_stiffness_N_per_m, rel=1e-12), p.numerics
        assert p.bag.tensile_strength_N_per_m == ref.tensile_strength_N_per_m
    # the link k itself scales as 1/L0: fewer, longer links are softer springs
    fast = load_preset("fast").bag
    assert fast.link_kn / ref.link_kn == pytest.approx(ref.link_rest_length_m / fast.link_rest_length_m,
                                                       rel=1e-12)
    # only the separately named knob softens the bag
    soft = load_preset("fast", overrides={"bag_stiffness_scale": 0.25}).bag
    assert soft.axial_stiffness_N_per_m == pytest.approx(0.25 * ref.axial_stiffness_N_per_m, rel=1e-12)


def test_renamed_loading_rate_is_refused_with_its_replacement():
    with pytest.raises(ParameterError, match="axial_strain_rate_per_s"):
        load_preset("fast", overrides={"loading_rate_m_per_s": 0.25})


def test_specimen_kind_is_checked():
    assert load_preset("fast").geometry.specimen == "fitted"
    assert load_preset("fast", overrides={"geometry.specimen": "square"}).geometry.specimen == "square"
    with pytest.raises(ParameterError, match=r"geometry.specimen='round'.*fitted, square"):
        load_preset("fast", overrides={"geometry.specimen": "round"})


def test_smoke_scaling_hand_values():
    # smoke: stiffness x 0.1, damping x 0.05
    c = load_preset("smoke").contacts
    assert c.particle_particle.kn == pytest.approx(9.0e8, rel=1e-14)
    assert c.particle_wall.eta_n == pytest.approx(5.5e3, rel=1e-14)


def test_overrides():
    p = load_preset("smoke", overrides={"stiffness_scale": 0.3, "damping_scale": 0.7, "dt_s": 1e-6})
    assert p.numerics.dt_s == 1e-6
    assert p.contacts.bag_wall.kn == pytest.approx(1.8e9 * 0.3, rel=1e-14)
    assert p.bag.link_eta_n * p.bag.link_rest_length_m == pytest.approx(
        RAW["bag"]["axial_damping_N_s_per_m"] * 0.7, rel=1e-12)
    with pytest.raises(ParameterError, match="bogus"):
        load_preset("smoke", overrides={"bogus": 1})
    with pytest.raises(ParameterError, match=r"dt_safety=2\.0"):
        load_preset("smoke", overrides={"dt_safety": 2})


# ---------------------------------------------------------------- error paths

def test_unknown_preset():
    msg = error_of(P.PRESETS_FILE, name="nonexistent")
    assert "preset='nonexistent'" in msg
    assert "smoke" in msg and "paper" in msg           # what is accepted


@pytest.mark.parametrize("section, key, where", [
    ("geometry", "d_min_m", "geometry.d_min_m"),
    ("contacts.bag_wall", "eta_s", "contacts.bag_wall.eta_s"),
    ("bag", "tensile_strength_N_per_m", "bag.tensile_strength_N_per_m"),
    ("presets.smoke", "servo_tau_steps", "presets.smoke.servo_tau_steps"),
])
def test_missing_key(tmp_path, section, key, where):
    msg = error_of(write(tmp_path, edit(section, key, None)))
    assert where in msg and "missing" in msg


def test_missing_section(tmp_path):
    msg = error_of(write(tmp_path, TEXT.replace("[bag]\n", "[bagz]\n")))
    assert "[bag]" in msg and "missing" in msg


@pytest.mark.parametrize("section, where", [
    ("geometry", "geometry.colour_m"),
    ("contacts.particle_bag", "contacts.particle_bag.colour_m"),
    ("presets.smoke", "presets.smoke.colour_m"),
])
def test_unknown_key(tmp_path, section, where):
    msg = error_of(write(tmp_path, insert_after_header(section, "colour_m = 0.123")))
    assert where in msg and "not a known key" in msg
    assert "accepted" in msg


def test_unknown_key_message_gives_value(tmp_path):
    msg = error_of(write(tmp_path, insert_after_header("geometry", "colour_m = 0.123")))
    assert "0.123" in msg


@pytest.mark.parametrize("section, key, line, expect", [
    ("presets.smoke", "size_scale", 'size_scale = "2.5"', ["presets.smoke.size_scale", "'2.5'",
                                                           "must be a number"]),
    ("geometry", "d_min_m", 'd_min_m = "4 mm"', ["geometry.d_min_m", "'4 mm'", "number"]),
    ("geometry", "discs_per_bag", "discs_per_bag = 921.5", ["geometry.discs_per_bag", "921.5",
                                                            "integer"]),
    ("presets.smoke", "dt_safety", "dt_safety = true", ["presets.smoke.dt_safety", "True",
                                                        "number"]),
    ("presets.smoke", "servo", "servo = 1", ["presets.smoke.servo", "1", "string"]),
])
def test_mistyped_value(tmp_path, section, key, line, expect):
    msg = error_of(write(tmp_path, edit(section, key, line)))
    for part in expect:
        assert part in msg, (part, msg)


@pytest.mark.parametrize("pair, value", [("particle_particle", "0.0"), ("bag_wall", "-1.8e9")])
def test_non_positive_table1_stiffness(tmp_path, pair, value):
    msg = error_of(write(tmp_path, edit(f"contacts.{pair}", "kn", f"kn = {value}")))
    assert f"contacts.{pair}.kn={float(value)}" in msg and "> 0" in msg


def test_negative_shear_stiffness_and_zero_link_stiffness(tmp_path):
    msg = error_of(write(tmp_path, edit("contacts.particle_wall", "ks", "ks = -1.0")))
    assert "contacts.particle_wall.ks=-1.0" in msg and ">= 0" in msg
    msg = error_of(write(tmp_path, edit("bag", "axial_stiffness_N_per_m",
                                        "axial_stiffness_N_per_m = 0.0")))
    assert "bag.axial_stiffness_N_per_m=0.0" in msg


def test_zero_shear_stiffness_is_accepted(tmp_path):
    # bag-bag has k_s = 0 in Table 1; 0 must stay legal for ks, eta_s, eta_n
    text = edit("contacts.particle_particle", "eta_s", "eta_s = 0.0")
    assert load_preset("smoke", path=write(tmp_path, text)).contacts.particle_particle.eta_s == 0.0


@pytest.mark.parametrize("section, key, line, expect", [
    ("presets.smoke", "dt_safety", "dt_safety = 2", "presets.smoke.dt_safety=2.0"),
    ("presets.smoke", "dt_safety", "dt_safety = 0.0", "presets.smoke.dt_safety=0.0"),
    ("presets.fast", "size_scale", "size_scale = 0.5", "presets.fast.size_scale=0.5"),
    ("geometry", "growth_start", "growth_start = 0.2", "geometry.growth_start=0.2"),
    ("contacts.particle_particle", "mu", "mu = -0.1", "contacts.particle_particle.mu=-0.1"),
])
def test_out_of_range(tmp_path, section, key, line, expect):
    name = section.split(".")[1] if section.startswith("presets.") else "smoke"
    msg = error_of(write(tmp_path, edit(section, key, line)), name=name)
    assert expect in msg and "outside the accepted range" in msg


def test_range_upper_bound_inclusive(tmp_path):
    # dt_safety accepted range (0, 1.5]
    p = load_preset("smoke", path=write(tmp_path, edit("presets.smoke", "dt_safety", "dt_safety = 1.5")))
    assert p.numerics.dt_safety == 1.5


def test_bad_servo(tmp_path):
    msg = error_of(write(tmp_path, edit("presets.smoke", "servo", 'servo = "bangbang"')))
    assert "presets.smoke.servo='bangbang'" in msg and "pi" in msg and "tsc" in msg


def test_error_only_in_the_preset_asked_for(tmp_path):
    # a bad value in [presets.fast] does not stop [presets.smoke] from loading
    path = write(tmp_path, edit("presets.fast", "servo", 'servo = "bangbang"'))
    assert load_preset("smoke", path=path).name == "smoke"
    assert "presets.fast.servo" in error_of(path, name="fast")


def test_invalid_toml(tmp_path):
    path = write(tmp_path, edit("geometry", "d_min_m", "d_min_m = = 0.004"))
    msg = error_of(path)
    assert "not valid TOML" in msg and str(path) in msg
    with pytest.raises(ParameterError, match="not valid TOML"):
        preset_names(path)


def test_missing_file(tmp_path):
    path = str(tmp_path / "nowhere.toml")
    msg = error_of(path)
    assert path in msg and "does not exist" in msg


def test_contact_override_is_an_experiment_on_one_pair():
    p = load_preset("fast", overrides={"contacts.particle_wall.mu": 0})
    assert p.contacts.particle_wall.mu == 0.0
    assert p.table1.particle_wall.mu == 0.29          # the record of Table 1 is untouched
    assert p.contacts.particle_particle.mu == 0.29
    with pytest.raises(ParameterError, match=r"contacts\.<pair>\.<kn\|ks\|eta_n\|eta_s\|mu>"):
        load_preset("fast", overrides={"contacts.particle_wal.mu": 0})
    with pytest.raises(ParameterError, match=r"contacts.particle_wall.mu=-1.0 is outside"):
        load_preset("fast", overrides={"contacts.particle_wall.mu": -1})


def test_prep_stiffness_scale_prepares_with_soft_contacts_and_tests_with_the_presets():
    from bagmodel import contacts as ct
    p = load_preset("fast", overrides={"stiffness_scale": 1.0, "prep_stiffness_scale": 0.1})
    soft = load_preset("fast")                                   # stiffness_scale 0.1
    assert p.preparation().contacts == soft.contacts              # prepared as `fast`
    assert p.contacts == load_preset("fast", overrides={"stiffness_scale": 1.0}).contacts
    assert p.preparation().prep_contacts is None and p.preparation().bag == p.bag   # J stays the bag's
    for off in (0.0, 1.0):                                        # 0, or the test's own scale: no stiffening
        q = load_preset("fast", overrides={"stiffness_scale": 1.0, "prep_stiffness_scale": off})
        assert q.prep_contacts is None and q.preparation() is q
    with pytest.raises(ParameterError, match=r"prep_stiffness_scale=-0.1 is outside the accepted range \[0.0, 10.0\]"):
        load_preset("fast", overrides={"prep_stiffness_scale": -0.1})
    # the stiffening walk: its ends are the two contact sets, and the factors of its steps
    # multiply to the ratio of the pair stiffnesses (what an old contact must end with)
    assert ct.between(soft.contacts, p.contacts, 0.0) == soft.contacts
    assert ct.between(soft.contacts, p.contacts, 1.0).particle_particle.kn == pytest.approx(
        p.contacts.particle_particle.kn, rel=1e-12)
    n, total = 20, {}
    before = soft.contacts
    for j in range(1, n + 1):
        now = ct.between(soft.contacts, p.contacts, j / n)
        for pair, f in ct.step_factors(before, now).items():
            for k, v in f.items():
                total[(pair, k)] = total.get((pair, k), 1.0) * v
        before = now
    a, b = ct.pair_table(soft.contacts), ct.pair_table(p.contacts)
    for (pair, k), v in total.items():
        want = b[pair][k] / a[pair][k] if a[pair][k] > 0 else 1.0
        assert v == pytest.approx(want, rel=1e-9), (pair, k)
    assert total[("particle_particle", "kn")] == pytest.approx(10.0, rel=1e-9)


def test_step_budgets_are_physical_time_counted_at_the_preset_as_written():
    """Preset.budget_steps: the preset itself runs the file's steps exactly; a knob that
    changes the time step keeps the physical time (steps x dt) of the budget."""
    from bagmodel.contacts import time_step
    from bagmodel.parameters import preset_names
    for name in preset_names():                 # every preset as written runs the file's steps
        p = load_preset(name)
        d = time_step(p.preparation())
        assert p.budget_dt_s == d
        assert p.budget_steps(p.numerics.growth_steps, d) == p.numerics.growth_steps
        assert p.budget_steps(p.numerics.consolidation_max_steps, d) == p.numerics.consolidation_max_steps
    fast = load_preset("fast")
    dt = time_step(fast.preparation())
    n = fast.numerics
    assert fast.budget_steps(n.growth_steps, dt) == n.growth_steps
    assert fast.budget_steps(n.consolidation_max_steps, dt) == n.consolidation_max_steps
    for overrides in ({"dt_safety": 0.25}, {"damping_scale": 0.2}, {"stiffness_scale": 1.0},
                      {"size_scale": 2.0}):
        q = load_preset("fast", overrides=overrides)
        assert q.budget_dt_s == dt                       # counted at fast's own step
        dq = time_step(q.preparation())
        steps = q.budget_steps(n.growth_steps, dq)
        assert steps * dq == pytest.approx(n.growth_steps * dt, rel=1 / n.growth_steps), overrides
    # dt_safety 0.25 halves fast's step: twice the steps
    q = load_preset("fast", overrides={"dt_safety": 0.25})
    assert q.budget_steps(6000, time_step(q)) == 12000
    # prepared soft: the preparation's step is fast's, so the growth keeps fast's steps
    soft = load_preset("fast", overrides={"stiffness_scale": 1.0, "prep_stiffness_scale": 0.1})
    assert soft.budget_steps(n.growth_steps, time_step(soft.preparation())) == n.growth_steps


# ---------------------------------------------------------------- bag-particle spacing

def test_touching_spacing_keeps_the_bag_and_closes_the_gap():
    """geometry.bag_particle_spacing=touching: the bag particles' gap is at most 5 % of a
    diameter (the paper's 480 leave 1.28 diameters, room for another bag's particle), the
    particle size is the preset's, and the bag's J and strength are unchanged: k L0 = J."""
    from bagmodel.geometry import outline_perimeter
    from bagmodel.parameters import TOUCHING_PITCH
    for name in ("tiny", "fast", "paper"):
        paper = load_preset(name)
        touch = load_preset(name, overrides={"geometry.bag_particle_spacing": "touching"})
        g, gp = touch.geometry, paper.geometry
        per = outline_perimeter(g.bag_width_m, g.bag_height_m, g.corner_radius_m)
        spacing = per / g.bag_particles
        assert spacing <= TOUCHING_PITCH * g.bag_particle_diameter_m
        assert spacing > per / (g.bag_particles - 1) / 1.1 and g.bag_particles > 2 * gp.bag_particles
        assert per / gp.bag_particles - gp.bag_particle_diameter_m > gp.bag_particle_diameter_m   # paper: wide gap
        assert g.bag_particle_diameter_m == gp.bag_particle_diameter_m
        assert touch.bag.link_kn * touch.bag.link_rest_length_m == pytest.approx(
            paper.bag.link_kn * paper.bag.link_rest_length_m, rel=1e-12)
        assert touch.bag.tensile_strength_N_per_m == paper.bag.tensile_strength_N_per_m


def test_bag_particle_spacing_refuses_bad_values_and_a_second_count():
    with pytest.raises(ParameterError, match=r"geometry.bag_particle_spacing='tight' is not accepted \(accepted: paper, touching\)"):
        load_preset("tiny", overrides={"geometry.bag_particle_spacing": "tight"})
    with pytest.raises(ParameterError, match="geometry.bag_particles cannot be set with geometry.bag_particle_spacing=touching"):
        load_preset("tiny", overrides={"geometry.bag_particle_spacing": "touching", "geometry.bag_particles": 300})


def test_runs_recorded_before_the_spacing_key_are_the_paper_spacing():
    from bagmodel import case_identity as ci
    p = load_preset("fast")
    params = p.as_dict()
    older = {"parameters": {k: (dict(v, **{}) if isinstance(v, dict) else v) for k, v in params.items()}}
    del older["parameters"]["geometry"]["bag_particle_spacing"]
    assert ci.canonical_parameters(ci.recorded_parameters(dict(older, dt_s=1.0))) == \
        ci.canonical_parameters(ci.recorded_parameters(dict({"parameters": params}, dt_s=1.0)))


def test_a_calibration_is_the_same_run_whatever_stack_arrangement_its_study_declares():
    """Without bags geometry.stack_columns builds nothing (geometry.stack_columns_of gives a
    column), so a running-bond study's calibration is the column study's: same identity, and
    the same fitted box.  A bagged case in running bond is another run."""
    from bagmodel import case_identity as ci
    from bagmodel import geometry
    column = load_preset("fast").as_dict()
    bond_preset = load_preset("fast", overrides={"geometry.stack_columns": 2})
    bond = bond_preset.as_dict()
    assert ci.case_key(0, 100, 0, 1, column) == ci.case_key(0, 100, 0, 1, bond)
    assert ci.case_key(0, 100, 6, 1, column) != ci.case_key(0, 100, 6, 1, bond)
    assert geometry.stack_columns_of(bond_preset.geometry, 0) == 1
