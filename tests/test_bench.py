"""`make bench` end to end on the tiny preset (a few turns only, ~20 s): the output contract
of results/bench/step_cost.json, and that the optimised link engine and the reference
engine it replaced leave identical scenes after the same steps."""
import json
import os
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
YADE = shutil.which("yade")
pytestmark = pytest.mark.skipif(YADE is None, reason="yade is not installed")

KEYS = ("ms_per_step", "ratio_python_vs_native", "ratio_python_vs_nolinks", "breakdown_ms_per_step",
        "preset", "n_bodies", "n_links", "machine", "yade_version", "git_rev", "cpu_ms_per_step",
        "python_engine_pieces_us", "by_preset", "run_call_overhead_ms")


def test_bench_tiny_writes_contract(tmp_path):
    cmd = [YADE, "-n", "-x", os.path.join(ROOT, "yade_scripts", "bench.py"), "--preset", "tiny",
           "--chunk", "20", "--rounds", "2", "--warmup", "5", "--out", str(tmp_path), "--no-docs",
           "--set", "consolidation_max_steps=1500", "--set", "growth_steps=900"]   # a prepared scene, not a converged one
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    r = json.loads((tmp_path / "step_cost.json").read_text())
    for k in KEYS:
        assert k in r, k
    assert set(r["ms_per_step"]) == {"nolinks", "python_reference", "python", "native"}
    assert all(v > 0 for v in r["ms_per_step"].values())
    assert r["ratio_python_vs_native"] == pytest.approx(r["ms_per_step"]["python"] /
                                                        r["ms_per_step"]["native"])
    assert r["breakdown_ms_per_step"]["native"]["bagLinkEngine"] == 0.0      # dead PyRunner
    assert r["breakdown_ms_per_step"]["python"]["bagLinkEngine"] > 0.0
    assert r["python_identical_to_reference"] is True
    assert r["machine"]["nproc"] >= 1 and r["machine"]["cpu_model"]
    assert r["by_preset"]["tiny"]["n_links"] == r["n_links"] > 0
    # native links are real interactions: one per link more than the Python scene holds
    assert r["real_interactions"]["native"] > r["real_interactions"]["python"]


def test_study_section_sets_all_runs_beside_those_still_to_run(tmp_path):
    """The projection of analysis.cost --json, as benchmarks.md shows it: hours on the cores,
    every run against those neither finished nor copied; nothing when it was not written."""
    import json
    from yade_scripts import bench_doc
    assert bench_doc.study_section(str(tmp_path / "none.json")) == []
    p = dict(label="`study run matrix --preset fast --seeds 3`", measured_from=str(tmp_path), git_rev="abc",
             inertial_max=1e-3, cores=2, n_priced=54, all_s=3.3 * 3600, all_floor_s=2.0 * 3600, n_finished=4,
             n_copied=12, n_to_run=38, to_run_s=2.2 * 3600, to_run_floor_s=1.4 * 3600, unpriced={})
    path = tmp_path / "study_projection.json"
    path.write_text(json.dumps(p))
    lines = bench_doc.study_section(str(path))
    assert lines[0] == "## A study's wall time"
    assert "| every run computed | 54 | 3.3 | 2.0 |" in lines
    assert "| without the 4 finished and 12 copied from identical runs (`yade_scripts/reuse.py`) | 38 | 2.2 | 1.4 |" \
        in lines
    assert any("docs/results.md" in x for x in lines)
    done = dict(p, n_finished=54, n_copied=0, n_to_run=0, to_run_s=0.0, to_run_floor_s=0.0)
    path.write_text(json.dumps(done))
    lines = bench_doc.study_section(str(path))
    assert "| every run computed | 54 | 3.3 | 2.0 |" in lines
    assert not any(x.startswith("| without") for x in lines)
    assert any(x.startswith("None is left to run: 54 are finished and 0 would be copied") for x in lines)
