"""Tests of bagmodel.records (atomic files, CSV/JSON, provenance) and of the raw failure point."""

import json
import math
import os
import re
import subprocess

import numpy as np
import pytest

from bagmodel import records as R
from bagmodel import strength as S


# ---------------------------------------------------------------- failure_point

def test_peak_without_breaks():
    dev = [0, 40, 80, 100, 95, 90, 92]
    assert S.failure_point(dev, [0] * 7) == (3, "peak")


def test_bag_break_with_drop_never_recovering():
    # links break at record 4 (deviator 120, still rising), deviator then drops for good
    dev = [0, 50, 90, 110, 120, 60, 55, 70, 80]
    brk = [0, 0, 0, 0, 3, 10, 12, 12, 15]
    assert S.failure_point(dev, brk) == (4, "bag_break")


def test_bag_break_after_the_peak_reports_the_pre_break_maximum():
    # deviator peaks at record 2, falls a little, a bag breaks at record 4, then collapses
    dev = [0, 80, 100, 97, 96, 40, 30]
    brk = [0, 0, 0, 0, 1, 5, 9]
    assert S.failure_point(dev, brk) == (2, "bag_break")


def test_break_then_deviator_keeps_rising_is_peak():
    # a few links break at record 3 but the bag holds: the deviator keeps rising
    dev = [0, 50, 80, 90, 100, 120, 130, 125]
    brk = [0, 0, 0, 2, 2, 3, 3, 3]
    assert S.failure_point(dev, brk) == (6, "peak")


def test_break_at_last_record_is_bag_break():
    dev = [0, 50, 80, 90]
    brk = [0, 0, 0, 4]
    assert S.failure_point(dev, brk) == (3, "bag_break")


def test_links_broken_from_the_start_do_not_count():
    # the count is cumulative: only an increase after record 0 is a break during the run
    dev = [0, 50, 80, 70]
    assert S.failure_point(dev, [2, 2, 2, 2]) == (2, "peak")


def test_empty_series():
    assert S.failure_point([], []) == (None, None)


def test_numpy_inputs_and_int_index():
    i, kind = S.failure_point(np.array([1.0, 3.0, 2.0]), np.zeros(3, int))
    assert (i, kind) == (1, "peak") and type(i) is int


# ---------------------------------------------------------------- atomic writes

def test_atomic_write_text_creates_replaces_and_leaves_no_temp(tmp_path):
    path = tmp_path / "sub" / "out.txt"          # folder created on demand
    R.atomic_write_text(str(path), "first\n")
    assert path.read_text() == "first\n"
    R.atomic_write_text(str(path), "second")
    assert path.read_text() == "second"
    assert os.listdir(path.parent) == ["out.txt"]


def test_atomic_write_text_failure_keeps_old_content(tmp_path):
    path = tmp_path / "out.txt"
    R.atomic_write_text(str(path), "old")
    with pytest.raises(TypeError):
        R.atomic_write_text(str(path), 12345)     # write() of a non-string fails mid-way
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["out.txt"]


# ---------------------------------------------------------------- CSV and JSON

def test_csv_round_trip_header_first(tmp_path):
    """series.csv begins with its header row: csv.DictReader and numpy.genfromtxt(names=True)
    read it as written, and read_csv gives the exact floats back."""
    import csv
    path = str(tmp_path / "series.csv")
    cols = {"eps1": np.linspace(0, 0.15, 7), "deviator_kPa": np.array([0, 1 / 3, 2e-17, 1e12, -5.5, 7, math.pi]),
            "broken_links": np.array([0, 0, 1, 1, 2, 3, 3])}
    R.write_csv(path, cols)
    lines = open(path).read().splitlines()
    assert lines[0] == "eps1,deviator_kPa,broken_links"
    assert len(lines) == 1 + 7
    back = R.read_csv(path)
    assert list(back) == list(cols)
    for name in ("eps1", "deviator_kPa"):
        assert np.array_equal(back[name], cols[name])            # repr(float): exact round trip
    np.testing.assert_array_equal(back["broken_links"], [0, 0, 1, 1, 2, 3, 3])
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(cols) and len(rows) == 7
    assert float(rows[3]["deviator_kPa"]) == 1e12
    arr = np.genfromtxt(path, names=True, delimiter=",")
    assert arr.dtype.names == tuple(cols) and arr.shape == (7,)
    np.testing.assert_array_equal(arr["eps1"], cols["eps1"])
    assert not [f for f in os.listdir(tmp_path) if f != "series.csv"]


def test_read_csv_skips_comment_lines_of_older_runs(tmp_path):
    path = tmp_path / "old.csv"
    path.write_text("# preset=smoke\nx,y\n1.0,2.0\n")
    back = R.read_csv(str(path))
    assert back["x"].tolist() == [1.0] and back["y"].tolist() == [2.0]


def test_csv_without_comment_and_nan(tmp_path):
    path = str(tmp_path / "s.csv")
    R.write_csv(path, {"x": [1.0, float("nan")]})
    assert open(path).readline().strip() == "x"
    back = R.read_csv(path)
    assert back["x"][0] == 1.0 and math.isnan(back["x"][1])


def test_write_json_nan_inf_to_null_and_numpy_types(tmp_path):
    path = str(tmp_path / "summary.json")
    R.write_json(path, {"strength_kPa": float("nan"), "T": np.float64(np.inf), "steps": np.int64(7),
                        "eps": np.array([0.1, np.nan]), "nested": {"a": [1.5, -math.inf]}, "s": "peak"})
    text = open(path).read()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)
    assert data == {"strength_kPa": None, "T": None, "steps": 7, "eps": [0.1, None],
                    "nested": {"a": [1.5, None]}, "s": "peak"}
    assert type(data["steps"]) is int


# ---------------------------------------------------------------- provenance

def test_git_revision_in_this_repo():
    rev, dirty = R.git_revision()
    assert re.fullmatch(r"[0-9a-f]{40}", rev)
    head = subprocess.run(["git", "-C", R.REPO, "rev-parse", "HEAD"], capture_output=True,
                          text=True).stdout.strip()
    assert rev == head
    assert isinstance(dirty, bool)


def test_a_run_names_the_code_it_started_with(monkeypatch):
    """The git revision is read once, when the case starts: the fingerprint of its checkpoints
    and its summary name the same code even if HEAD moves while it runs."""
    import types

    from yade_scripts import run_case as rc
    args = types.SimpleNamespace()
    monkeypatch.setattr(rc, "git_revision", lambda: ("a" * 40, False))
    first = rc.code_revision(args)
    monkeypatch.setattr(rc, "git_revision", lambda: ("b" * 40, True))
    assert rc.code_revision(args) == first == ("a" * 40, False)


def test_a_checkpoint_survives_a_commit_that_leaves_mechanics_and_driver_alone(monkeypatch):
    """The fingerprint names the hash of the mechanics sources and run_case.py, not the git
    revision: moving HEAD (docs, analysis) keeps it, a change to those sources does not."""
    import types

    from bagmodel.parameters import load_preset
    from yade_scripts import run_case as rc
    preset = load_preset("tiny")

    def args():
        return types.SimpleNamespace(delta=0.0, sigma3=100.0, bags=3, seed=1)
    monkeypatch.setattr(rc, "git_revision", lambda: ("a" * 40, False))
    first = rc.fingerprint(args(), preset)
    monkeypatch.setattr(rc, "git_revision", lambda: ("b" * 40, True))
    assert rc.fingerprint(args(), preset) == first
    monkeypatch.setattr(rc, "code_hash", lambda rev=None, sources=R.MECHANICS_SOURCES: "c" * 64)
    assert rc.fingerprint(args(), preset) != first
    assert "yade_scripts/run_case.py" in rc.RESUME_SOURCES and set(R.MECHANICS_SOURCES) < set(rc.RESUME_SOURCES)


def test_mechanics_hash_ignores_descriptions_comments_and_layout_of_the_presets():
    base = b'[presets.a]\ndescription = "one"\nx = 1.0   # a comment\n[geometry]\nd = 0.004\n'
    same = b'# a new comment\n[geometry]\nd = 0.004\n\n[presets.a]\ndescription = "reworded"\nx = 1.0\n'
    other = b'[presets.a]\ndescription = "one"\nx = 1.5\n[geometry]\nd = 0.004\n'
    assert R.canonical_toml(base) == R.canonical_toml(same)
    assert R.canonical_toml(base) != R.canonical_toml(other)
    assert R.canonical_toml(b"not = [toml") == b"not = [toml"       # unparsable: hashed as is
    # only a preset's description is dropped: a preset named "description" still counts
    named = b'[presets.description]\nx = 1.0\n'
    assert R.canonical_toml(named) != R.canonical_toml(b'[presets.other]\nx = 1.0\n')
    assert b"description" in R.canonical_toml(named)
    # the real presets file parses, so its hash is of its values
    with open(os.path.join(R.REPO, "bagmodel", "presets.toml"), "rb") as fh:
        text = fh.read()
    assert json.loads(R.canonical_toml(text))["presets"]["fast"]["size_scale"] == 1.5
    assert "description" not in json.loads(R.canonical_toml(text))["presets"]["fast"]


def test_a_finished_run_is_the_same_case_whatever_its_description_or_budget_record():
    """case_identity.stale_reason: a summary written before the budgets were physical time (no
    budget_dt_s) stands for the case when the file's steps at its own time step are the
    budget asked for, and so does one with another description of its preset; a value that
    changes the run does not, nor an older run of a knob that changes the time step (it
    counted the file's steps at its smaller step, a shorter preparation than asked now)."""
    import dataclasses
    from bagmodel.case_identity import case_key, stale_reason
    from bagmodel.contacts import time_step
    from bagmodel.parameters import load_preset
    p = load_preset("fast")
    base = dict(delta_deg=0.0, sigma3_kPa=100.0, n_bags=3, seed=1)

    def _same_case(summary, _args, preset):      # what biaxial.py asks of a finished --out
        return stale_reason(summary, case_key(0.0, 100.0, 3, 1, preset.as_dict())) is None
    args = None

    def before_budgets(preset):            # a summary of the code before budget_dt_s
        d = preset.as_dict()               # and before the soft preparation's keys
        for key in ("budget_dt_s", "prep_contacts"):
            d.pop(key)
        d["numerics"].pop("prep_stiffness_scale")
        d["numerics"]["description"] = "an earlier wording"
        return dict(base, parameters=json.loads(json.dumps(d)), dt_s=time_step(preset))

    old = before_budgets(p)
    assert _same_case(old, args, p)
    assert not _same_case(dict(old, dt_s=None), args, p)      # its budget not on record
    assert _same_case(dict(base, parameters=json.loads(json.dumps(p.as_dict()))), args, p)
    other = json.loads(json.dumps(p.as_dict()))
    other["numerics"]["damping_scale"] = 0.1
    assert not _same_case(dict(base, parameters=other), args, p)
    assert not _same_case(dict(old, seed=2), args, p)
    q = dataclasses.replace(p, budget_dt_s=p.budget_dt_s / 2)        # a new run's budget differs
    assert not _same_case(dict(base, parameters=json.loads(json.dumps(p.as_dict()))), args, q)
    knob = load_preset("fast", overrides={"dt_safety": 0.25})
    assert knob.budget_dt_s == p.budget_dt_s and time_step(knob) == pytest.approx(0.5 * time_step(p))
    assert _same_case(dict(base, parameters=json.loads(json.dumps(knob.as_dict()))), args, knob)
    assert not _same_case(before_budgets(knob), args, knob)
    # an older run prepared soft (prep_contacts kept) is no case of today's code, even where
    # its test step equals today's budget step: its stiffening hold was counted in steps
    soft = load_preset("fast", overrides={"prep_stiffness_scale": 0.01})
    assert time_step(soft) == soft.budget_dt_s
    d = json.loads(json.dumps(soft.as_dict()))
    d.pop("budget_dt_s")
    assert not _same_case(dict(base, parameters=d, dt_s=time_step(soft)), args, soft)
    assert not _same_case(dict(base, parameters=None, dt_s=time_step(p)), args, p)     # no crash
