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
