"""yade-batch runs the same script from a table (the format of yade_scripts/matrix.table)."""
import json
import os
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pytestmark = pytest.mark.skipif(shutil.which("yade-batch") is None, reason="yade-batch is not installed")


def test_matrix_table_format_runs_under_yade_batch(tmp_path):
    with open(os.path.join(ROOT, "yade_scripts", "matrix.table")) as fh:
        header = next(ln for ln in fh if ln.strip() and not ln.startswith("#"))
    table = tmp_path / "t.table"
    table.write_text(header + "ybatch_d0_s100  0  100  'plumbing'  3  1\n")
    # run in a copy of the scripts' parent so that results/ lands in tmp_path
    work = tmp_path / "repo"
    shutil.copytree(ROOT, work, ignore=shutil.ignore_patterns("results", ".git", "tests"))
    p = subprocess.run(["yade-batch", "-j", "1", str(table), "yade_scripts/biaxial.py"], cwd=work,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-2000:]
    assert "done    (exit status 0)" in p.stdout, p.stdout[-2000:]
    s = json.loads((work / "results" / "plumbing" / "d0_s100_seed1" / "summary.json").read_text())
    assert s["status"] == "complete" and s["preset"] == "plumbing" and s["delta_deg"] == 0
