"""The study of record as reference data: the file says what docs/results.md says, and a
study's report sets its own numbers beside it with what its preset gives up."""
import os
import re
import shutil

import pytest

from analysis import reference, run

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join(ROOT, "tests", "fixtures", "smoke")


def test_reference_data_is_the_table_of_docs_results():
    """Every row of analysis/reference/study_of_record_fast.csv is the row of docs/results.md's
    table of c, φ and λ (value, interval, per seed, paper), to the digits the page prints."""
    rows, provenance = reference.read_reference()
    assert "make paper PRESET=fast SEEDS=3" in provenance and "432af21" in provenance
    text = open(os.path.join(ROOT, "docs", "results.md")).read()
    names = {("c", 0.0): "c(0°)", ("c", 30.0): "c(30°)", ("c", 45.0): "c(45°)",
             ("phi_fill", None): "φ of the fill (calibration)", ("lambda", 30.0): "λ(30°)", ("lambda", 45.0): "λ(45°)"}
    assert len(rows) == len(names)
    for r in rows:
        label = names[(r["quantity"], r["delta_deg"])]
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| {label} |"))
        nums = [float(x.replace("−", "-")) for x in re.findall(r"[−-]?\d+\.?\d*", line.split("|", 2)[2])]
        assert nums[:3] == [r["value"], r["ci95_low"], r["ci95_high"]], (label, nums)
        assert nums[3:6] == r["seeds"] and nums[6] == r["paper"], (label, nums)


def test_a_bad_reference_file_names_its_row(tmp_path):
    p = tmp_path / "ref.csv"
    p.write_text("# x\nquantity,delta_deg,value,ci95_low,ci95_high,seed1,seed2,seed3,paper,unit\nc,0,abc,1,2,,,,,kPa\n")
    with pytest.raises(ValueError, match="data row 1"):
        reference.read_reference(str(p))


def test_the_smoke_report_sets_itself_beside_the_study_of_record(tmp_path):
    root = str(tmp_path / "smoke")
    shutil.copytree(FIXTURES, root)
    assert run.main([root, "--no-figures"]) == 0
    text = open(os.path.join(root, "analysis", "report.md")).read()
    sec = text.split("## Beside the study of record", 1)[1].split("\n## ", 1)[0]
    assert "`smoke` makes the discs and bag particles 2.5 times" in sec and "ran 1 packing" in sec
    from analysis.envelopes import as_kPa
    from analysis.study import analyse
    c0 = as_kPa(analyse(root).envelopes[0.0].primary)["c_kPa"]          # this study's own c(0°)
    assert f"| c(0°) (kPa) | {c0:.1f} | – | 89.1 | [15.2, 164.2] | 88 |" in sec
