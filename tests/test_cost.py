"""analysis.cost: per-phase costs read from summaries, and the floor at I <= 1e-3."""
import json
import math
import os

import pytest

from analysis import cost


def write(folder, **kw):
    os.makedirs(folder, exist_ok=True)
    s = dict(status="complete", wall_s=100.0, n_bodies=1000, inertial_number=5e-4,
             phase_wall_s={"growth": 5.0, "consolidation": 15.0, "shear": 80.0},
             phase_steps={"growth": 1000, "consolidation": 3000, "shear": 40000},
             phase_engine_ms_per_step={"shear": {"InteractionLoop": 1.2, "bagLinkEngine": 0.5}})
    s.update(kw)
    with open(os.path.join(folder, "summary.json"), "w") as fh:
        json.dump(s, fh)


def test_floor_scales_shear_steps_by_the_inertial_number(tmp_path):
    """I = 5e-4 at failure: at I = 1e-3 half the shear steps, at 2 ms each (80 s / 40000),
    plus the 20 s of preparation."""
    write(str(tmp_path / "ref" / "d0_s100"))
    c = cost.case_costs(str(tmp_path))
    assert len(c) == 1 and c[0]["name"] == os.path.join("ref", "d0_s100")
    assert c[0]["shear_ms_per_step"] == pytest.approx(2.0)
    n, f = cost.shear_floor(c[0], 1e-3)
    assert n == pytest.approx(20000) and f == pytest.approx(20.0 + 40.0)
    s = cost.study_floor(c + c, 1e-3, cores=2)
    assert s["floor_on_cores_s"] == pytest.approx(60.0) and s["measured_on_cores_s"] == pytest.approx(100.0)
    assert s["phase_share"]["shear"] == pytest.approx(0.8)


def test_unfinished_or_untimed_cases_are_skipped_and_cli_errors(tmp_path, capsys):
    write(str(tmp_path / "a"), status="blowup")
    write(str(tmp_path / "b"), phase_wall_s=None)
    assert cost.case_costs(str(tmp_path)) == []
    assert cost.main([str(tmp_path)]) == 1
    assert cost.main([str(tmp_path / "nope")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    write(str(tmp_path / "c"), inertial_number=None)
    assert all(math.isnan(x) for x in cost.shear_floor(cost.case_costs(str(tmp_path))[0]))
    assert cost.main([str(tmp_path)]) == 0


def measured(folder, delta, bags, wall, sigma3=100.0, seed=1, preset="tiny", **kw):
    from bagmodel.parameters import load_preset
    params = json.loads(json.dumps(load_preset(preset).as_dict(), default=str))
    write(folder, wall_s=wall, delta_deg=delta, sigma3_kPa=sigma3, n_bags=bags, seed=seed, parameters=params,
          preset=preset, **kw)


def test_projection_prices_every_run_from_its_kind_and_counts_copies_apart(tmp_path):
    """demo with tiny: δ 0 and 45 × 3 σ3 + 3 calibrations.  Measured: one calibration
    (100 s) and δ = 0° at two σ3 (200 and 400 s, mean 300); δ = 45° has no measurement and
    is priced from δ = 0°.  One calibration is finished elsewhere and would be copied, one
    δ = 0° case is finished already; a copy and a run with other parameters are no
    measurement of this kind."""
    from bagmodel import studies
    m = tmp_path / "measured"
    measured(str(m / "calib_s100"), 0.0, 0, 100.0)
    measured(str(m / "d0_s100"), 0.0, 3, 200.0)
    measured(str(m / "d0_s200"), 0.0, 3, 400.0, sigma3=200.0)
    measured(str(m / "copy"), 0.0, 3, 9999.0, reused_from="x")          # a copy is no measurement
    measured(str(m / "other"), 45.0, 3, 9999.0, preset="smoke")           # other parameters
    res = tmp_path / "res"
    measured(str(res / "elsewhere" / "calib_s200"), 0.0, 0, 50.0, sigma3=200.0,
             code_sha256=__import__("bagmodel.records", fromlist=["x"]).code_hash())    # a donor
    measured(str(res / "tiny" / "d0_s300_seed1"), 0.0, 3, 1.0, sigma3=300.0)           # finished
    runs = studies.expand(studies.get("demo"), "tiny", str(res), None, None, 1)
    p = cost.project(cost.case_costs(str(m)), runs, 1e-3, cores=2, reuse_from=str(res))
    assert p["n_runs"] == 9 and p["n_priced"] == 9 and p["n_copied"] == 1 and p["n_finished"] == 1
    assert p["n_to_run"] == 7 and not p["unpriced"]
    by = {r["name"]: r for r in p["rows"]}
    assert by["d45_s300_seed1"]["from_delta"] == 0.0 and by["d45_s300_seed1"]["wall_s"] == pytest.approx(300.0)
    assert by["d0_s100_seed1"]["from_delta"] is None and by["d0_s100_seed1"]["n_measured"] == 2
    assert by["calib_s200_seed1"]["copied"] and by["calib_s200_seed1"]["wall_s"] == pytest.approx(100.0)
    assert by["d0_s300_seed1"]["finished"] and not by["d0_s300_seed1"]["copied"]
    assert p["all_s"] == pytest.approx((6 * 300.0 + 3 * 100.0) / 2)
    assert p["to_run_s"] == pytest.approx((5 * 300.0 + 2 * 100.0) / 2)
    # floor: I = 5e-4, half the 80 s of shear plus 20 s of preparation, per case: 60 s
    assert p["to_run_floor_s"] == pytest.approx(7 * 60.0 / 2)
    text = "\n".join(cost.project_markdown(p, "demo"))
    assert "| δ = 45° | 3 | 0 | 0 | δ = 0° | 2 | 300 | 60 |" in text
    assert "| calibration (no bags) | 3 | 0 | 1 | its own | 1 | 100 | 60 |" in text
    assert "| δ = 0° | 3 | 1 | 0 | its own | 2 | 300 | 60 |" in text


def test_projection_keeps_parameter_sets_apart_and_says_why_a_run_is_unpriced(tmp_path):
    """The accuracy map: the reference and each knob are kinds of their own; runs of a knob
    nobody measured, and the link comparison, are unpriced, with their reason."""
    from bagmodel import studies
    m = tmp_path / "measured"
    measured(str(m / "ref_d0"), 0.0, 3, 300.0, preset="fast")
    measured(str(m / "ref_calib"), 0.0, 0, 100.0, preset="fast")
    from bagmodel.parameters import load_preset
    fast2 = json.loads(json.dumps(load_preset("fast", overrides={"axial_strain_rate_per_s": 0.8}).as_dict(),
                                  default=str))
    write(str(m / "x2_d0"), wall_s=150.0, delta_deg=0.0, sigma3_kPa=100.0, n_bags=3, seed=1, parameters=fast2)
    runs = studies.expand(studies.get("accuracy"), "fast", str(tmp_path / "res"), None, None, None)
    p = cost.project(cost.case_costs(str(m)), runs, 1e-3, cores=1)
    by = {r["name"]: r for r in p["rows"]}
    assert by["ref/d0_s100"]["wall_s"] == pytest.approx(300.0)
    assert by["rate_x2/d0_s100"]["wall_s"] == pytest.approx(150.0)
    assert by["rate_x2/d45_s100"]["from_delta"] == 0.0 and by["rate_x2/d45_s100"]["wall_s"] == pytest.approx(150.0)
    assert by["ref/d30_s100"]["wall_s"] == pytest.approx(300.0)
    assert p["unpriced"]["link_backend"] == "not a biaxial case"
    assert p["unpriced"]["size_1.0/d0_s100"] == "no measured case with its bags and parameters"
    assert "rate_x2/calib_s100" in p["unpriced"]
    text = "\n".join(cost.project_markdown(p, "accuracy"))
    assert "| δ = 0°, axial_strain_rate_per_s=0.8 | 3 | 0 | 0 | its own | 1 | 150 |" in text
    assert f"Not priced ({len(p['unpriced'])}): " in text


def test_runs_measured_before_the_physical_time_budgets_price_their_preset_but_not_a_dt_knob(tmp_path):
    """A summary without budget_dt_s (written before the budgets were physical time) ran the
    file's steps at its own time step: it prices today's run of its preset as written
    (whose budget is that step), and no longer prices a knob that changes the time step."""
    from bagmodel import studies
    from bagmodel.contacts import time_step
    from bagmodel.parameters import load_preset

    def old_summary(folder, preset, wall):
        d = json.loads(json.dumps(preset.as_dict(), default=str))
        for key in ("budget_dt_s", "prep_contacts"):
            d.pop(key)
        d["numerics"].pop("prep_stiffness_scale")
        write(folder, wall_s=wall, delta_deg=0.0, sigma3_kPa=100.0, n_bags=3, seed=1, parameters=d,
              dt_s=time_step(preset))

    m = tmp_path / "measured"
    old_summary(str(m / "ref_d0"), load_preset("fast"), 300.0)
    old_summary(str(m / "dt_d0"), load_preset("fast", overrides={"dt_safety": 0.25}), 1200.0)
    runs = studies.expand(studies.get("accuracy"), "fast", str(tmp_path / "res"), None, None, None)
    p = cost.project(cost.case_costs(str(m)), runs, 1e-3, cores=1)
    by = {r["name"]: r for r in p["rows"]}
    assert by["ref/d0_s100"]["wall_s"] == pytest.approx(300.0) and by["ref/d0_s100"]["n_measured"] == 1
    assert p["unpriced"]["dt_0.25/d0_s100"] == "no measured case with its bags and parameters"


def test_a_friction_setting_nobody_ran_is_priced_from_the_frictionless_runs_and_says_so(tmp_path):
    """The interface study: runs that differ from the measured ones only in contact friction
    take their time per kind, marked in the 'priced from' column; a knob that changes the
    run's cost (the strain rate) is still not priced from them."""
    from bagmodel import studies
    m = tmp_path / "measured"
    measured(str(m / "d0"), 0.0, 3, 300.0, preset="fast")
    measured(str(m / "d45"), 45.0, 3, 500.0, preset="fast")
    runs = studies.expand(studies.get("interfaces-both"), "fast", str(tmp_path / "res"), None, None, None)
    p = cost.project(cost.case_costs(str(m)), runs, 1e-3, cores=1)
    by = {r["name"]: r for r in p["rows"]}
    assert len(by) == 21 and not p["unpriced"]
    assert by["d0_s100_seed1"]["wall_s"] == pytest.approx(300.0) and by["d0_s100_seed1"]["priced_from_other_friction"]
    assert by["d45_s300_seed3"]["wall_s"] == pytest.approx(500.0)
    assert by["d30_s100_seed2"]["from_delta"] == 45.0                 # the nearest measured δ
    assert p["all_s"] == pytest.approx(3 * 300.0 + 18 * 500.0)
    text = "\n".join(cost.project_markdown(p, "interfaces-both"))
    assert "| its own, runs of other friction | 1 | 300 |" in text
    rate = studies.expand(studies.get("accuracy"), "fast", str(tmp_path / "res"), None, None, None)
    q = cost.project(cost.case_costs(str(m)), [r for r in rate if r.name.startswith("rate_x2/d0")], 1e-3, cores=1)
    assert "rate_x2/d0_s100" in q["unpriced"]


def test_part_of_a_grid_study_is_priced_as_make_would_run_it(tmp_path, capsys):
    """--deltas / --sigma3s price only the runs `make matrix DELTAS= SIGMA3S=` would run; a
    list that is no list of numbers is one line naming the option, exit 2."""
    measured(str(tmp_path / "m" / "d0_s100_seed1"), 0.0, 3, 200.0)
    measured(str(tmp_path / "m" / "calib_s100_seed1"), 0.0, 0, 100.0)
    out = str(tmp_path / "p.json")
    assert cost.main([str(tmp_path / "m"), "--study", "matrix", "--preset", "tiny", "--seeds", "2",
                      "--deltas", "0", "--sigma3s", "100,200", "--results", str(tmp_path / "none"),
                      "--json", out]) == 0
    p = json.load(open(out))
    assert p["n_runs"] == 2 * (2 + 2)                 # seeds x (δ = 0° and the calibration) x 2 σ3
    assert '--deltas "0"' in p["label"]
    assert cost.main([str(tmp_path / "m"), "--study", "matrix", "--deltas", "0 x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["cost.py: error: --deltas='0 x' is not a list of numbers (e.g. \"0 45\")"]


def _series_csv(folder, q):
    """A series.csv on ε1 0-15 % in 301 records with the deviator q (kPa)."""
    import numpy as np
    from bagmodel.records import write_csv
    e = np.linspace(0.0, 0.15, len(q))
    write_csv(os.path.join(folder, "series.csv"),
              dict(eps1=e, deviator_kPa=np.asarray(q, float), broken_links=np.zeros(len(q)),
                   sigma1_kPa=np.asarray(q, float) + 100, sigma3_kPa=np.full(len(q), 100.0),
                   T_mid_N_per_m=1000 * e))


def test_the_stop_rule_shortens_each_case_by_the_shear_it_saves_on_its_own_series(tmp_path, capsys):
    """A run that collapses after a peak at 4 % is cut where bagmodel.stop_rule.replay stops
    it: shear time and steps × (1 − f), preparation unchanged; a hardening run keeps its
    cost; the projection priced from the cut cases costs less by exactly the shear saved."""
    import numpy as np
    from bagmodel.stop_rule import StopRule, replay
    E = np.linspace(0.0, 0.15, 301)
    collapse = np.where(E < 0.04, 400 * E / 0.04, np.maximum(400 - 8000 * (E - 0.04), 200))
    hardening = 400 * E / 0.15
    measured(str(tmp_path / "m" / "d0_s100_seed1"), 0.0, 3, 100.0)
    _series_csv(str(tmp_path / "m" / "d0_s100_seed1"), collapse)
    measured(str(tmp_path / "m" / "calib_s100_seed1"), 0.0, 0, 100.0)
    _series_csv(str(tmp_path / "m" / "calib_s100_seed1"), hardening)
    rule = StopRule()
    f = replay(dict(eps1=E, deviator_kPa=collapse, broken_links=np.zeros(301)), rule)["shear_fraction_saved"]
    assert 0.3 < f < 0.5
    cases = {c["name"]: c for c in cost.with_stop_rule(cost.case_costs(str(tmp_path / "m")), str(tmp_path / "m"), rule)}
    d0, cal = cases["d0_s100_seed1"], cases["calib_s100_seed1"]
    assert d0["stop_saved"] == pytest.approx(f) and cal["stop_saved"] == 0.0
    assert d0["phase_wall_s"]["shear"] == pytest.approx(80.0 * (1 - f))
    assert d0["wall_s"] == pytest.approx(100.0 - 80.0 * f)
    assert d0["phase_steps"]["shear"] == round(40000 * (1 - f))
    assert d0["phase_wall_s"]["consolidation"] == 15.0 and cal["wall_s"] == 100.0
    # the floor scales with the shear steps left: its shear part × (1 − f)
    assert cost.shear_floor(d0)[1] == pytest.approx(20.0 + 40.0 * (1 - f), rel=1e-4)
    out = str(tmp_path / "p.json")
    assert cost.main([str(tmp_path / "m"), "--study", "matrix", "--preset", "tiny", "--seeds", "1",
                      "--deltas", "0", "--sigma3s", "100", "--results", str(tmp_path / "none"),
                      "--stop-rule", "0.25,0.03,0.08", "--json", out]) == 0
    p = json.load(open(out))
    assert p["stop_rule"] == dict(drop_fraction=0.25, strain_margin=0.03, eps1_floor=0.08)
    assert p["all_s"] - p["with_stop_rule"]["all_s"] == pytest.approx(80.0 * f / 2)    # on 2 cores
    assert "With the stop rule (0.25 drop" in capsys.readouterr().out


@pytest.mark.parametrize("rule, needle", [
    ("0.25,0.03", "--stop-rule='0.25,0.03' is not three numbers DROP,MARGIN,FLOOR"),
    ("1.5,0.03,0.08", "stop_rule.drop_fraction=1.5 is outside the accepted range (0, 1)"),
])
def test_a_bad_stop_rule_is_one_line_and_exit_2(rule, needle, tmp_path, capsys):
    measured(str(tmp_path / "m" / "d0_s100_seed1"), 0.0, 3, 100.0)
    assert cost.main([str(tmp_path / "m"), "--study", "matrix", "--preset", "tiny", "--stop-rule", rule]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_a_specimen_is_counted_as_yade_builds_it():
    """specimen_bodies lays the specimen without YADE: its bag particles, discs, fill and 6
    walls are the n_bodies the smoke fixtures' runs recorded from their YADE scenes, and its
    dt is the preset's; a bag twice as wide holds about twice the bodies."""
    from bagmodel.contacts import time_step
    from bagmodel.parameters import load_preset
    here = os.path.join(os.path.dirname(__file__), "fixtures", "smoke")
    for case, bags, delta in (("d45_s100", 3, 45), ("calib_s100", 0, 0)):
        with open(os.path.join(here, case, "summary.json")) as fh:
            n = json.load(fh)["n_bodies"]
        args = ["--delta", str(delta), "--sigma3", "100", "--preset", "smoke", "--bags", str(bags), "--seed", "1",
                "--out", "x"]
        assert cost.specimen_bodies(args) == (n, time_step(load_preset("smoke")))
    from bagmodel import soilbag
    base = ["--delta", "0", "--sigma3", "100", "--preset", "smoke", "--bags", "3", "--seed", "1", "--out", "x"]
    wide = base + [a for v in soilbag.set_args(soilbag.soilbag_from_table({"bag": {"width_m": 0.8}}))
                   for a in ("--set", v)]
    assert 1.6 < cost.specimen_bodies(wide)[0] / cost.specimen_bodies(base)[0] < 2.2


def test_a_user_soilbag_is_priced_from_the_nearest_measured_runs_scaled_by_bodies_and_steps(tmp_path):
    """A run whose soilbag no measured case has costs the measured cases' time with every phase
    times f_b = bodies / theirs and the shear also times f_dt = their dt / its dt (its
    preparation budgets are its own steps), from the nearest δ with bags (calibrations from
    calibrations, unconfined from unconfined), of its own preset only, the plain runs first;
    a periodic cell and an interface test are no reference; without a case of its preset it
    stays unpriced (None)."""
    m = tmp_path / "m"
    ph = lambda g, c, sh: dict(phase_wall_s={"growth": g, "consolidation": c, "shear": sh})
    measured(str(m / "d0"), 0.0, 3, 400.0, preset="fast", n_bodies=2000, dt_s=4e-6, **ph(40.0, 60.0, 300.0))
    measured(str(m / "d0b"), 0.0, 3, 600.0, preset="fast", n_bodies=2000, dt_s=4e-6, **ph(60.0, 90.0, 450.0))
    measured(str(m / "d0mu"), 0.0, 3, 5000.0, preset="fast", n_bodies=2000, dt_s=4e-6,
             overrides={"contacts.bag_interface.mu": 0.5})
    measured(str(m / "d0tiny"), 0.0, 3, 9000.0, preset="tiny", n_bodies=500, dt_s=4e-6)
    measured(str(m / "d0free"), 0.0, 3, 50.0, sigma3=0.0, preset="fast", n_bodies=1000, dt_s=4e-6,
             **ph(5.0, 5.0, 40.0))
    measured(str(m / "d45"), 45.0, 3, 900.0, preset="fast", n_bodies=3000, dt_s=4e-6, **ph(100.0, 100.0, 700.0))
    measured(str(m / "calib"), 0.0, 0, 100.0, preset="fast", n_bodies=1000, dt_s=4e-6, **ph(10.0, 10.0, 80.0))
    measured(str(m / "periodic"), 0.0, 0, 7000.0, preset="fast", n_bodies=900, dt_s=4e-6, kind="periodic")
    cases = cost.case_costs(str(m))
    x = cost.scaled_price(cases, 10.0, 3, 4000, 2e-6, "fast")
    assert x["from_delta"] == 0.0 and x["n_measured"] == 2 and x["dt_ratio"] == pytest.approx(2.0)
    assert x["wall_s"] == pytest.approx(((100 * 2 + 300 * 4) + (150 * 2 + 450 * 4)) / 2)
    # the floor: half the shear steps at I = 1e-3 (I = 5e-4 at failure), the same scaling
    assert x["floor_s"] == pytest.approx(((100 * 2 + 150 * 4) + (150 * 2 + 225 * 4)) / 2)
    assert cost.scaled_price(cases, 40.0, 6, 3000, 4e-6, "fast")["wall_s"] == pytest.approx(900.0)
    c = cost.scaled_price(cases, 0.0, 0, 2000, 4e-6, "fast")
    assert c["wall_s"] == pytest.approx(200.0) and c["n_measured"] == 1
    free = cost.scaled_price(cases, 0.0, 3, 2000, 4e-6, "fast", unconfined=True)
    assert free["wall_s"] == pytest.approx(100.0) and free["n_measured"] == 1
    assert cost.scaled_price(cases, 0.0, 3, 2000, 4e-6, "paper") is None            # no case of its preset
    assert cost.scaled_price(cost.case_costs(str(m / "d45")), 0.0, 0, 2000, 4e-6, "fast") is None


def test_an_unconfined_run_is_counted_without_fill_and_side_walls():
    """σ3 = 0: the bags alone and 4 walls, as build.py lays an unconfined stack."""
    base = ["--delta", "0", "--preset", "smoke", "--bags", "3", "--seed", "1", "--out", "x"]
    free, _ = cost.specimen_bodies(base + ["--sigma3", "0"])
    held, _ = cost.specimen_bodies(base + ["--sigma3", "100"])
    from bagmodel.geometry import build_specimen
    from bagmodel.parameters import load_preset
    lay = build_specimen(load_preset("smoke").geometry, 3, 0.0, 1, with_fill=False)
    assert free == sum(len(b.outline) + len(b.discs) for b in lay.bags) + 4
    full = build_specimen(load_preset("smoke").geometry, 3, 0.0, 1)
    assert held == sum(len(b.outline) + len(b.discs) for b in full.bags) + len(full.fill) + 6 and len(full.fill) > 0


def test_make_cost_prices_a_user_study_file(tmp_path, capsys):
    """`analysis.cost --file` (make cost FILE=...) prices every run of a user's study, the
    calibration included, from measured runs scaled by their specimens, and marks those its
    folder holds finished; a bad file or --file with --study is one line and exit 2."""
    m = tmp_path / "m"
    for d in (0.0, 30.0):
        measured(str(m / f"d{d:g}"), d, 3, 300.0 + d, preset="smoke", n_bodies=1500, dt_s=8.879186889917844e-06)
    measured(str(m / "calib"), 0.0, 0, 100.0, preset="smoke", n_bodies=565, dt_s=8.879186889917844e-06)
    study = tmp_path / "my-study.toml"
    study.write_text('[soilbag.bag]\nwidth_m = 0.5\n[soilbag.stack]\nbags = 3\n'
                     '[study]\ndeltas_deg = [0, 30]\nsigma3s_kPa = [100]\nseeds = 2\npreset = "smoke"\n'
                     'results = "out"\n')
    assert cost.main([str(m), "--file", str(study)]) == 0
    out = capsys.readouterr().out
    assert f"Projection of `make study FILE={study}`" in out
    assert "6 of 6 runs priced." in out, out
    assert "δ = 30° runs of other parameters, scaled by bodies × steps (1500 → " in out
    assert "calibrations of other parameters, scaled by bodies × steps (565 → " in out
    assert cost.main([str(m), "--file", str(study), "--study", "matrix"]) == 2
    assert "give --study or --file, not both" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text('[soilbag.bag]\nwidth_m = -1\n[study]\ndeltas_deg = [0]\nsigma3s_kPa = [100]\npreset = "smoke"\nresults = "out"\n')
    assert cost.main([str(m), "--file", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cost.py: error: ") and "width_m" in err[0], err
