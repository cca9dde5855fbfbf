"""A soilbag as a specification (bagmodel/soilbag.py) and a user's study from a file
(`study run-file`, `make study FILE=`): every key checked, the paper's bag as the default,
the counts carried to another bag, the values reaching the preset and YADE."""
import math
import os
import subprocess
import sys

import pytest

from bagmodel import soilbag as sb
from bagmodel.case_identity import parse_overrides
from bagmodel.parameters import load_preset, preset_names, read_presets

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = sys.executable

STUDY = {"deltas_deg": [0, 30, 45], "sigma3s_kPa": [100, 200, 300], "seeds": 3, "preset": "fast",
         "results": "out"}


def toml_value(v):
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    return repr(v)


def write(tmp_path, soilbag=None, study=None, name="study.toml"):
    lines = []
    for part, table in (soilbag or {}).items():
        lines.append(f"[soilbag.{part}]")
        lines += [f"{k} = {toml_value(v)}" for k, v in table.items()]
    if study is not False:
        lines.append("[study]")
        lines += [f"{k} = {toml_value(v)}" for k, v in (STUDY if study is None else study).items()]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return str(path)


# ------------------------------------------------------------------ the paper's bag is the default

def paper_spec_written_out():
    raw = read_presets()
    g, c, b = raw["geometry"], raw["contacts"], raw["bag"]
    return {"bag": {"width_m": g["bag_width_m"], "height_m": g["bag_height_m"], "corner_radius_m": g["corner_radius_m"],
                    "axial_stiffness_N_per_m": b["axial_stiffness_N_per_m"],
                    "tensile_strength_N_per_m": b["tensile_strength_N_per_m"],
                    "axial_damping_N_s_per_m": b["axial_damping_N_s_per_m"],
                    "filling_pressure_Pa": b["filling_pressure_Pa"], "particle_spacing": "paper"},
            "fill": {"d_min_m": g["d_min_m"], "d_max_m": g["d_max_m"], "size_exponent": g["size_exponent"],
                     "density_kg_per_m3": c["density_kg_per_m3"], "mu": c["particle_particle"]["mu"]},
            "contacts": {**{p: dict(c[p]) for p in ("bag_bag", "particle_bag", "particle_wall", "bag_wall",
                                                    "bag_interface")},
                         # its mu is fill.mu
                         "particle_particle": {k: v for k, v in c["particle_particle"].items() if k != "mu"}},
            "stack": {"bags": 3, "arrangement": "column"}}


@pytest.mark.parametrize("spec", [{}, paper_spec_written_out()], ids=["empty", "written-out"])
def test_the_papers_bag_as_a_specification_is_the_preset_as_written(tmp_path, spec):
    us = sb.read_study(write(tmp_path, spec))
    assert us.soilbag.bag_particles == 480 and us.soilbag.discs_per_bag == 921 and us.soilbag.bags == 3
    assert sb.overrides(us.soilbag) == {} and sb.set_args(us.soilbag) == []
    for name in preset_names():
        assert load_preset(name, overrides=sb.overrides(us.soilbag)).as_dict() == load_preset(name).as_dict()


def test_the_papers_bag_from_a_file_runs_the_same_commands_as_the_built_in_matrix(tmp_path):
    """So its runs are the built-in study's bit for bit: the same biaxial.py arguments, case by case."""
    from bagmodel import studies as S
    us = sb.read_study(write(tmp_path, {}, dict(STUDY, preset="tiny", deltas_deg=[0, 45])))
    mine = {os.path.basename(r.folder): r.args[:-2] for r in S.expand(us.as_study(), "tiny", "/")}
    built = {os.path.basename(r.folder): r.args[:-2]
             for r in S.expand("matrix", "tiny", "/r", deltas=[0, 45], n_seeds=3)}
    assert mine == built and len(mine) == 27


# ------------------------------------------------------------------ another bag

def test_a_60_by_15_bag_keeps_the_papers_spacing_and_area_fraction_and_is_coarsened_by_the_preset(tmp_path):
    us = sb.read_study(write(tmp_path, {"bag": {"width_m": 0.6, "height_m": 0.15, "corner_radius_m": 0.015}}))
    bag = us.soilbag
    from bagmodel.geometry import outline_perimeter
    per = outline_perimeter(0.6, 0.15, 0.015)
    per0 = outline_perimeter(0.4, 0.1, 0.01)
    assert bag.bag_particles == round(480 * per / per0) == 720
    inner = 0.6 * 0.15 - (4 - math.pi) * 0.015 ** 2
    inner0 = 0.4 * 0.1 - (4 - math.pi) * 0.01 ** 2
    assert bag.discs_per_bag == round(921 * inner / inner0) == 2072
    p = load_preset("fast", overrides=sb.overrides(bag))
    assert p.geometry.bag_width_m == 0.6 and p.geometry.bag_height_m == 0.15
    assert p.geometry.discs_per_bag == round(2072 / 1.5 ** 2) and p.geometry.bag_particles == round(720 / 1.5)
    assert p.bag.axial_stiffness_N_per_m == load_preset("fast").bag.axial_stiffness_N_per_m   # J is the bag's
    assert p.bag.link_rest_length_m == pytest.approx(load_preset("fast").bag.link_rest_length_m, rel=2e-3)


def test_contact_and_fill_values_are_material_values_the_preset_scales(tmp_path):
    us = sb.read_study(write(tmp_path, {"fill": {"mu": 0.4, "density_kg_per_m3": 2000.0, "d_min_m": 0.005},
                                        "contacts": {"particle_bag": {"mu": 0.5, "kn": 1.0e9},
                                                     "bag_interface": {"mu": 0.5}}}))
    p = load_preset("fast", overrides=sb.overrides(us.soilbag))
    assert p.contacts.particle_particle.mu == 0.4 and p.contacts.density_kg_per_m3 == 2000.0
    assert p.contacts.particle_bag.mu == 0.5 and p.contacts.bag_interface.mu == 0.5
    assert p.contacts.particle_bag.kn == pytest.approx(1.0e9 * 0.1, rel=1e-12)      # x stiffness_scale
    assert p.table1.particle_bag.kn == 1.0e9
    assert p.geometry.d_min_m == pytest.approx(0.005 * 1.5, rel=1e-12)              # x size_scale


def test_a_specification_keeps_the_presets_step_budgets_at_its_own_time_step(tmp_path):
    """A soilbag is a material: the growth and consolidation budgets stay the presets file's
    step counts at the specification's own time step (a lighter fill has a longer dt), while
    a numerical knob on top of it keeps the physical time (half dt_safety: twice the steps)."""
    us = sb.read_study(write(tmp_path, {"fill": {"density_kg_per_m3": 1000.0, "d_min_m": 0.006}}))
    o = sb.overrides(us.soilbag)
    base = load_preset("fast").preparation_budgets()
    assert load_preset("fast", overrides=o).preparation_budgets() == base
    g, c = load_preset("fast", overrides=dict(o, dt_safety=0.25)).preparation_budgets()
    assert (g, c) == (2 * base[0], 2 * base[1])


def test_the_set_texts_read_back_as_the_same_values(tmp_path):
    us = sb.read_study(write(tmp_path, {"bag": {"width_m": 0.6, "height_m": 0.15, "particle_spacing": "touching"},
                                        "fill": {"mu": 0.35}, "stack": {"bags": 4}}))
    assert parse_overrides(sb.set_args(us.soilbag)) == sb.overrides(us.soilbag)
    assert us.soilbag.bags == 4


# ------------------------------------------------------------------ every key checked

BAD = [
    ({"bag": {"width_m": 0.0}}, "soilbag.bag.width_m=0 is outside the accepted range [0.05, 2]"),
    ({"bag": {"width_m": "wide"}}, "soilbag.bag.width_m='wide' must be a number"),
    ({"bag": {"height_m": 3.0}}, "soilbag.bag.height_m=3 is outside the accepted range"),
    ({"bag": {"corner_radius_m": -0.1}}, "soilbag.bag.corner_radius_m=-0.1 is outside"),
    ({"bag": {"axial_stiffness_N_per_m": 0}}, "soilbag.bag.axial_stiffness_N_per_m=0 is outside the accepted range (0"),
    ({"bag": {"tensile_strength_N_per_m": -1}}, "soilbag.bag.tensile_strength_N_per_m=-1 is outside"),
    ({"bag": {"axial_damping_N_s_per_m": -1}}, "soilbag.bag.axial_damping_N_s_per_m=-1 is outside"),
    ({"bag": {"filling_pressure_Pa": 0}}, "soilbag.bag.filling_pressure_Pa=0 is outside"),
    ({"bag": {"particle_spacing": "loose"}}, "soilbag.bag.particle_spacing='loose' is not accepted (accepted: paper, touching)"),
    ({"bag": {"colour": "white"}}, "soilbag.bag.colour: unknown key"),
    ({"fill": {"d_min_m": 0.0}}, "soilbag.fill.d_min_m=0 is outside"),
    ({"fill": {"d_max_m": 1.0}}, "soilbag.fill.d_max_m=1 is outside"),
    ({"fill": {"size_exponent": 1.0}}, "soilbag.fill.size_exponent=1 is outside the accepted range (1, 10]"),
    ({"fill": {"density_kg_per_m3": 5}}, "soilbag.fill.density_kg_per_m3=5 is outside"),
    ({"fill": {"mu": -0.1}}, "soilbag.fill.mu=-0.1 is outside"),
    ({"fill": {"shape": "round"}}, "soilbag.fill.shape: unknown key"),
    ({"contacts": {"bag_soil": {"mu": 0.5}}}, "soilbag.contacts.bag_soil: unknown key"),
    ({"contacts": {"particle_bag": {"friction": 0.5}}}, "soilbag.contacts.particle_bag.friction: unknown key"),
    ({"contacts": {"bag_interface": {"kn": 1e9}}}, "soilbag.contacts.bag_interface.kn: unknown key (accepted: ks, eta_s, mu)"),
    ({"contacts": {"particle_bag": {"mu": -1}}}, "soilbag.contacts.particle_bag.mu=-1 is outside"),
    ({"contacts": {"particle_particle": {"kn": 0}}}, "soilbag.contacts.particle_particle.kn=0 is outside"),
    ({"stack": {"bags": 7}}, "soilbag.stack.bags=7 is not accepted (accepted: an integer in [1, 6])"),
    ({"stack": {"bags": 2.5}}, "soilbag.stack.bags=2.5 is not accepted"),
    ({"stack": {"arrangement": "running-bond"}},
     "soilbag.stack.bags=3 does not make two or more whole courses of 2 bags (accepted with columns=2: 4, 6)"),
    ({"stack": {"arrangement": "running-bond", "bags": 6, "columns": 4}},
     "soilbag.stack.columns=4 is not accepted (accepted: an integer in [2, 3]"),
    ({"stack": {"arrangement": "running-bond", "bags": 4, "columns": 3}},
     "soilbag.stack.bags=4 does not make two or more whole courses of 3 bags (accepted with columns=3: 6)"),
    ({"stack": {"bags": 4, "columns": 2}}, "soilbag.stack.columns is for running bond only"),
    ({"stack": {"arrangement": "pyramid"}},
     "soilbag.stack.arrangement='pyramid' is not accepted (accepted: column, running-bond)"),
    ({"stack": {"delta_deg": 30}}, "soilbag.stack.delta_deg: unknown key"),
    ({"wall": {}}, "soilbag.wall: unknown key"),
    # parts that do not fit
    ({"bag": {"height_m": 0.05}}, "soilbag.bag.height_m=0.05 is under 4 of the largest discs (4 x soilbag.fill.d_max_m = 0.064 m"),
    ({"bag": {"height_m": 0.5, "width_m": 0.4}}, "soilbag.bag.height_m=0.5 is above soilbag.bag.width_m=0.4"),
    ({"bag": {"corner_radius_m": 0.05}}, "soilbag.bag.corner_radius_m=0.05 is not below half the bag's height"),
    ({"fill": {"d_min_m": 0.02}}, "soilbag.fill.d_min_m=0.02 is not below soilbag.fill.d_max_m=0.016"),
    ({"fill": {"d_min_m": 0.001}}, "soilbag.fill.d_min_m=0.001 does not exceed the gap between bag particles (0.00115 m)"),
    ({"fill": {"mu": 0.4}, "contacts": {"particle_particle": {"mu": 0.29}}},
     "soilbag.contacts.particle_particle.mu and soilbag.fill.mu are the same value, given twice"),
]


@pytest.mark.parametrize("spec, needle", BAD, ids=[n[:40] for _, n in BAD])
def test_a_bad_soilbag_key_is_refused_in_one_line_naming_it(tmp_path, spec, needle):
    with pytest.raises(sb.SpecError) as e:
        sb.read_study(write(tmp_path, spec))
    assert needle in str(e.value) and "\n" not in str(e.value)


BAD_STUDY = [
    (dict(STUDY, deltas_deg=[0, 95]), "study.deltas_deg[1]=95 is outside the accepted range [0, 90]"),
    (dict(STUDY, deltas_deg=[]), "study.deltas_deg=[] must be a non-empty list"),
    (dict(STUDY, deltas_deg=[0, 0]), "lists a value twice"),
    (dict(STUDY, sigma3s_kPa=[-100]), "study.sigma3s_kPa[0]=-100 is outside"),
    (dict(STUDY, seeds=0), "study.seeds=0 is not accepted (accepted: an integer in [1, 1000])"),
    (dict(STUDY, preset="quick"), "study.preset='quick' is not a preset (accepted: "),
    (dict(STUDY, results=""), "study.results='' must be a folder name"),
    (dict(STUDY, email="me"), "study.email: unknown key"),
    ({k: v for k, v in STUDY.items() if k != "preset"}, "study.preset is missing"),
    ({k: v for k, v in STUDY.items() if k != "deltas_deg"}, "study.deltas_deg is missing"),
    (False, "the [study] table is missing"),
    (dict(STUDY, stop_rule=[0.25, 0.03]), "study.stop_rule=[0.25, 0.03] must be [drop_fraction, strain_margin, eps1_floor]"),
    (dict(STUDY, stop_rule=[1.5, 0.03, 0.08]), "study.stop_rule.drop_fraction=1.5 is outside the accepted range (0, 1)"),
]


@pytest.mark.parametrize("study, needle", BAD_STUDY, ids=[n[:40] for _, n in BAD_STUDY])
def test_a_bad_study_key_is_refused_in_one_line_naming_it(tmp_path, study, needle):
    with pytest.raises(sb.SpecError) as e:
        sb.read_study(write(tmp_path, {}, study))
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_a_stop_rule_in_the_file_reaches_every_run_as_the_presets_three_keys(tmp_path):
    """study.stop_rule = [drop, margin, floor]: every run of the file, the calibration too,
    carries --set stop_drop_fraction, stop_strain_margin and stop_eps1_floor, and the preset it
    loads has the rule on (bagmodel.stop_rule.from_numerics); without the key, none does."""
    from bagmodel import stop_rule
    from bagmodel.case_identity import CaseRequest
    from yade_scripts import study as ys
    from bagmodel import studies
    for rule, want in (([0.25, 0.03, 0.08], stop_rule.StopRule(0.25, 0.03, 0.08)), (None, None)):
        st = dict(STUDY, preset="tiny", **({"stop_rule": rule} if rule else {}))
        us = sb.read_study(write(tmp_path, {"bag": {"width_m": 0.6}}, st))
        runs = studies.expand(us.as_study(), None, str(tmp_path / "res"), None, None, None)
        assert runs
        for r in runs:
            req = CaseRequest.from_args(list(r.args))[0]
            assert stop_rule.from_numerics(req.load_preset().numerics) == want, r.name
            assert req.load_preset().geometry.bag_width_m == 0.6


def test_an_unknown_top_level_table_and_a_file_that_is_not_toml_are_refused(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[soilbags]\nx = 1\n")
    with pytest.raises(sb.SpecError, match="soilbags: unknown key"):
        sb.read_study(str(p))
    p.write_text("[study\n")
    with pytest.raises(sb.SpecError, match="is not valid TOML"):
        sb.read_study(str(p))
    with pytest.raises(sb.SpecError, match="no such file"):
        sb.read_study(str(tmp_path / "absent.toml"))


# ------------------------------------------------------------------ the command

def run_file(*args, env=None):
    return subprocess.run([PY, "-m", "yade_scripts.study", "run-file", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, env=env)


def test_a_bad_file_exits_2_with_one_line_and_writes_nothing(tmp_path):
    path = write(tmp_path, {"bag": {"height_m": 0.05}})
    p = run_file(path)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.strip().count("\n") == 0 and "soilbag.bag.height_m=0.05" in p.stderr
    assert sorted(os.listdir(tmp_path)) == ["study.toml"]


def test_the_file_study_lists_its_runs_in_its_own_folder_with_the_soilbag_on_every_run(tmp_path):
    path = write(tmp_path, {"bag": {"width_m": 0.6, "height_m": 0.15}, "stack": {"bags": 4}},
                 dict(STUDY, sigma3s_kPa=[0, 100], seeds=2, preset="tiny"))
    p = run_file(path, "--dry-run")
    assert p.returncode == 0, p.stderr
    names = [ln.split()[0] for ln in p.stdout.splitlines()[:-1]]
    # σ3 = 0 is an unconfined stack: no calibration of loose fill there
    assert sorted(names) == sorted([f"d{d}_s{s}_bags4_seed{k}" for d in (0, 30, 45) for s in (0, 100) for k in (1, 2)] +
                                   [f"calib_s100_seed{k}" for k in (1, 2)])
    root = run_file(path, "--print-root").stdout.strip()
    assert root == str(tmp_path / "out")
    from bagmodel import studies as S
    runs = S.expand(sb.read_study(path).as_study(), "tiny", "/")
    bagged = [r for r in runs if "--bags" in r.args and r.args[r.args.index("--bags") + 1] == "4"]
    assert len(bagged) == 12
    for r in runs:
        assert "spec.geometry.bag_width_m=0.6" in r.args and r.folder.startswith(root)


def test_a_user_bag_reaches_yade_as_specified(tmp_path):
    """Built by YADE (tiny): four bags of 0.6 x 0.15 m, each with the preset's count of bag
    particles round its outline, whose centres span the bag (B x H, 0.1 %)."""
    pytest.importorskip("bagmodel.yade_adapter", reason="YADE cannot be imported")
    import numpy as np
    from yade import O
    from yade_scripts.scene import BiaxialTest
    us = sb.read_study(write(tmp_path, {"bag": {"width_m": 0.6, "height_m": 0.15}, "stack": {"bags": 4}},
                             dict(STUDY, preset="tiny")))
    p = load_preset("tiny", overrides=sb.overrides(us.soilbag))
    t = BiaxialTest(p, 0.0, 100, n_bags=us.soilbag.bags, seed=1, log=lambda m: None)
    t.build()
    assert len(t.state.bag_particle_ids) == 4
    d = p.geometry.bag_particle_diameter_m
    for ids in t.state.bag_particle_ids:
        assert len(ids) == p.geometry.bag_particles == round(us.soilbag.bag_particles / 4.0)
        xy = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in ids])
        w, h = xy.max(axis=0) - xy.min(axis=0)
        assert w == pytest.approx(0.6, rel=1e-3) and h == pytest.approx(0.15, rel=1e-3)   # centres on B x H
    assert sum(len(ids) for ids in t.state.bag_disc_ids) == 4 * p.geometry.discs_per_bag


def test_a_four_bag_file_study_runs_and_is_analysed_end_to_end(tmp_path):
    """With a stub yade whose runs follow a known envelope (tests/test_precision.py): run-file
    runs every case of a four-bag study into the file's folder, a second call runs nothing,
    and the analysis reads the four-bag cases (d<δ>_s<σ3>_bags4_seed<N>) with their
    calibration, none missing."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("stub_source", os.path.join(ROOT, "tests", "test_precision.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    STUB = mod.STUB
    stub = tmp_path / "fake-yade"
    stub.write_text(STUB)
    stub.chmod(0o755)
    path = write(tmp_path, {"bag": {"width_m": 0.6, "height_m": 0.15}, "stack": {"bags": 4}},
                 dict(STUDY, deltas_deg=[0, 45], sigma3s_kPa=[100, 200], seeds=1, preset="tiny"))
    env = dict(os.environ, YADE=str(stub))
    p = run_file(path, "--jobs", "2", env=env)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert "6 cases: 6 complete, 0 failed" in p.stdout
    p = run_file(path, env=env)
    assert p.returncode == 0 and "6 of 6 finished already, skipped" in p.stdout, p.stdout
    root = str(tmp_path / "out")
    from analysis.load import load_results
    res = load_results(root, deltas="present", sigma3s=[100, 200])
    assert res.bags == 4 and res.deltas == (0.0, 45.0) and not res.problems()
    assert len(res.complete()) == 6
    a = subprocess.run([PY, "-m", "analysis.run", root, "--deltas", "present", "--sigma3s", "100,200",
                        "--no-figures"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert a.returncode == 0, a.stderr[-2000:]
    assert "6 of 6 expected cases complete" in a.stdout


def test_running_bond_is_a_stack_of_whole_courses_that_reaches_the_geometry(tmp_path):
    """Two columns of three bags: the specification gives geometry.stack_columns = 2 and
    nothing else beyond the paper's bag, and the preset's stack is laid in three courses."""
    from bagmodel import geometry as geo
    study = sb.read_study(write(tmp_path, {"stack": {"bags": 6, "arrangement": "running-bond"}}))
    assert (study.soilbag.bags, study.soilbag.columns) == (6, 2)
    assert sb.overrides(study.soilbag) == {"spec.geometry.stack_columns": 2}
    g = load_preset("fast", overrides=sb.overrides(study.soilbag)).geometry
    assert g.stack_columns == 2
    assert [j for *_, j in geo.interface_pairs(g, 6)].count("head") == 3


@pytest.mark.parametrize("name", sorted(os.listdir(os.path.join(ROOT, "docs", "examples"))))
def test_the_worked_examples_are_valid_studies(name):
    """Every file under docs/examples reads as a study; the running-bond one is two columns of
    three bags, the 60 x 15 cm one a column of three."""
    study = sb.read_study(os.path.join(ROOT, "docs", "examples", name))
    assert study.preset == "fast" and study.deltas_deg == (0.0, 30.0, 45.0) and study.seeds == 3
    if "running-bond" in name:
        assert (study.soilbag.bags, study.soilbag.arrangement, study.soilbag.columns) == (6, "running-bond", 2)
    else:
        assert (study.soilbag.width_m, study.soilbag.height_m, study.soilbag.columns) == (0.6, 0.15, 1)


def test_the_fill_is_calibrated_between_the_stacks_own_walls(tmp_path):
    """Fill and soilbags are tested in the same box: a stack whose box at δ = 0° is not the
    three-bag column's (a 2 × 3 running-bond wall, six bags in a column) has its calibration
    runs, and only those, in a fixed box of the stack's fitted width and height (m, to the
    bit); a three-bag column of any bag keeps the column's fitted box and no extra --set."""
    from bagmodel import geometry as geo
    from bagmodel import studies as S
    from bagmodel.case_identity import CaseRequest
    for soil, want_box in (({"stack": {"bags": 6, "arrangement": "running-bond", "columns": 2}}, True),
                           ({"stack": {"bags": 6}}, True),
                           ({"bag": {"width_m": 0.6, "height_m": 0.15, "corner_radius_m": 0.015}}, False)):
        us = sb.read_study(write(tmp_path, soil, dict(STUDY, preset="tiny", deltas_deg=[0, 30], seeds=1)))
        runs = S.expand(us.as_study(), "tiny", "/")
        bagged = next(r for r in runs if "d0_" in r.name)
        box = geo.fitted_box(CaseRequest.from_args(list(bagged.args))[0].load_preset().geometry, 0.0, us.soilbag.bags)
        for r in runs:
            req = CaseRequest.from_args(list(r.args))[0]
            g = req.load_preset().geometry
            if req.n_bags == 0:
                if want_box:
                    assert g.specimen == "square" and g.stack_columns == 1, r.name
                    assert (g.specimen_width, g.specimen_height) == box, r.name
                else:
                    assert g.specimen == "fitted" and "geometry.specimen=square" not in r.args, r.name
            else:
                assert g.specimen == "fitted", r.name
    assert sb.read_study(write(tmp_path, {}, dict(STUDY, preset="tiny"))).calibration_box_args() == ()


def test_a_calibration_ignores_the_arrangement_it_has_no_bags_for():
    """--bags 0 with a running-bond key lays the fill as any calibration does (was: a traceback,
    three bags not making whole courses of two)."""
    from bagmodel import geometry as geo
    from bagmodel.case_identity import CaseRequest
    from bagmodel.parameters import load_preset
    r = CaseRequest(0.0, 100.0, 0, 1, "fast", overrides=(("spec.geometry.stack_columns", 2),))
    g = r.load_preset().geometry
    assert g.stack_columns == 1
    assert geo.fitted_box(g, 0.0, 0) == geo.fitted_box(load_preset("fast").geometry, 0.0, 0)
    assert r.key() == CaseRequest(0.0, 100.0, 0, 1, "fast").key()
