"""analysis.strength_sweep on synthetic sweeps: the admissible range and its edge cases."""
import json

import numpy as np
import pytest

from analysis import strength_sweep as SW
from bagmodel.records import write_csv


def make_sweep(tmp_path, peaks):
    """peaks: {(seed, sigma3): largest link tension (N/m)}; T_link_max rises linearly to it."""
    for (seed, s3), m in peaks.items():
        d = tmp_path / f"seed{seed}" / f"d0_s{s3}"
        d.mkdir(parents=True)
        eps = np.linspace(0, 0.15, 31)
        q = 2e4 * eps                                 # deviator (kPa) rising with the bag tension
        write_csv(d / "series.csv", {"eps1": eps, "T_link_max_N_per_m": m * eps / 0.15,
                                     "T_mid_N_per_m": 0.6 * m * eps / 0.15, "deviator_kPa": q,
                                     "sigma3_kPa": np.full_like(eps, s3), "sigma1_kPa": q + s3,
                                     "eps_v": np.zeros_like(eps), "broken_links": np.zeros_like(eps)})
        (d / "summary.json").write_text(json.dumps(dict(status="complete", seed=seed, sigma3_kPa=s3,
                                                        bag_tensile_strength_N_per_m=1e12)))
    return tmp_path


def test_range_is_max_of_holding_runs_to_min_of_breaking_runs(tmp_path):
    f = make_sweep(tmp_path, {(1, 100): 150e3, (1, 200): 220e3, (1, 300): 260e3,
                              (2, 100): 160e3, (2, 200): 210e3, (2, 300): 250e3})
    res = SW.summarise(str(f))
    assert (res["low_N_per_m"], res["high_N_per_m"]) == (160e3, 210e3)
    assert res["chosen_N_per_m"] == pytest.approx(185e3)
    # at 185 kN/m: the 100 kPa runs hold, the others break where T_link_max passes it
    by = {(r["seed"], r["sigma3_kPa"]): r["eps1_first_break_at_chosen"] for r in res["runs"]}
    assert by[(1, 100.0)] is None and by[(2, 100.0)] is None
    # linear rise to 210 kN/m at 15 %: first record above 185 kN/m is ε1 = 0.135 (grid step 0.005)
    assert by[(2, 200.0)] == pytest.approx(0.135, abs=1e-12)
    assert SW.main([str(f)]) == 0


def test_empty_range_is_reported_not_invented(tmp_path, capsys):
    f = make_sweep(tmp_path, {(1, 100): 181e3, (1, 200): 180e3, (1, 300): 200e3})
    res = SW.summarise(str(f))
    assert res["chosen_N_per_m"] is None and res["low_N_per_m"] > res["high_N_per_m"]
    assert SW.main([str(f)]) == 1
    assert "no strength reproduces the pattern" in capsys.readouterr().out


def test_missing_stresses_is_a_one_line_error(tmp_path, capsys):
    f = make_sweep(tmp_path, {(1, 200): 180e3})
    assert SW.main([str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sigma3 = 100" in err[0]


def test_strength_at_a_chosen_bag_strength_is_the_pre_break_smoothed_peak(tmp_path):
    # T_link_max reaches 150 kN/m at 15 %: a 100 kN/m bag breaks in the interval ending at
    # ε1 = 0.105 (the first record above 100 kN/m); the deviator 2e4 ε1 smoothed over ±0.5 %
    # (one-sided at the cut) peaks at the last kept record, ε1 = 0.10: (1900 + 2000)/2 + σ3
    f = make_sweep(tmp_path, {(1, 100): 150e3})
    run = SW.read_sweep(str(f))[(1, 100.0)]
    from bagmodel.strength import running_mean
    e = np.linspace(0, 0.15, 31)[:21]
    expected = running_mean(e, 2e4 * e).max() + 100.0
    assert expected == pytest.approx(2050.0, rel=1e-12)
    assert SW.sigma1f_if_strength(run, 100e3) == pytest.approx(expected, rel=1e-9)
    # a bag that never breaks keeps the whole run
    e = np.linspace(0, 0.15, 31)
    assert SW.sigma1f_if_strength(run, 1e9) == pytest.approx(running_mean(e, 2e4 * e).max() + 100.0, rel=1e-9)
