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
    write(folder, wall_s=wall, delta_deg=delta, sigma3_kPa=sigma3, n_bags=bags, seed=seed, parameters=params, **kw)


def test_projection_prices_every_run_from_its_kind_and_counts_copies_apart(tmp_path):
    """demo with tiny: δ 0 and 45 × 3 σ3 + 3 calibrations.  Measured: one calibration
    (100 s) and δ = 0° at two σ3 (200 and 400 s, mean 300); δ = 45° has no measurement and
    is priced from δ = 0°.  One calibration is finished elsewhere and would be copied."""
    from bagmodel import studies
    m = tmp_path / "measured"
    measured(str(m / "calib_s100"), 0.0, 0, 100.0)
    measured(str(m / "d0_s100"), 0.0, 3, 200.0)
    measured(str(m / "d0_s200"), 0.0, 3, 400.0, sigma3=200.0)
    measured(str(m / "copy"), 0.0, 3, 9999.0, reused_from="x")          # a copy is no measurement
    measured(str(m / "other"), 45.0, 3, 9999.0, preset="smoke")           # other parameters
    res = tmp_path / "res"
    measured(str(res / "elsewhere" / "calib_s200"), 0.0, 0, 50.0, sigma3=200.0)   # a donor
    runs = studies.expand(studies.get("demo"), "tiny", str(res), None, None, 1)
    p = cost.project(cost.case_costs(str(m)), runs, 1e-3, cores=2, reuse_from=str(res))
    assert p["n_runs"] == 9 and p["n_priced"] == 9 and p["n_copied"] == 1 and not p["unpriced"]
    by = {r["name"]: r for r in p["rows"]}
    assert by["d45_s300_seed1"]["from_delta"] == 0.0 and by["d45_s300_seed1"]["wall_s"] == pytest.approx(300.0)
    assert by["d0_s100_seed1"]["from_delta"] is None and by["d0_s100_seed1"]["n_measured"] == 2
    assert by["calib_s200_seed1"]["copied"] and by["calib_s200_seed1"]["wall_s"] == pytest.approx(100.0)
    assert p["all_measured_on_cores_s"] == pytest.approx((6 * 300.0 + 3 * 100.0) / 2)
    assert p["measured_on_cores_s"] == pytest.approx((6 * 300.0 + 2 * 100.0) / 2)
    # floor: I = 5e-4, half the 80 s of shear plus 20 s of preparation, per case: 60 s
    assert p["floor_on_cores_s"] == pytest.approx(8 * 60.0 / 2)
    text = "\n".join(cost.project_markdown(p, "demo"))
    assert "| δ = 45° | 3 | 0 | δ = 0° | 2 | 300 | 60 |" in text and "| calibration (no bags) | 3 | 1 |" in text
