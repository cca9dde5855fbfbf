"""The biaxial driver end to end: a tiny case per the output contract, and bad input.

The tiny case runs once per module (fixture, ~20 s on this machine) in a
`yade -n -x` subprocess, exactly as a user would start it.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
from bagmodel import series  # noqa: E402
from bagmodel.records import read_csv  # noqa: E402
from tests.shared_runs import run_once, stability_command  # noqa: E402

YADE = shutil.which("yade")
pytestmark = pytest.mark.skipif(YADE is None, reason="yade is not installed")
SCRIPT = os.path.join(ROOT, "yade_scripts", "biaxial.py")

SUMMARY_KEYS = ("delta_deg", "sigma3_kPa", "preset", "strength_kPa", "eps1_at_failure", "failure",
                "T_mid_at_failure_N_per_m", "steps", "dt_s", "wall_s", "n_bodies", "inertial_number",
                "seed", "yade_version", "git_rev", "parameters", "sigma3_error_max_pct",
                "broken_links_final")


def run(args, interactive_form=False, timeout=600, interpreter=None):
    """The driver as a user starts it, `yade -n -x biaxial.py ...` (or `yade -n biaxial.py` with
    ``interactive_form``); with ``interpreter`` (e.g. /usr/bin/python3) the same script under that
    Python instead, which reads and checks its command line exactly as under YADE, before
    anything imports YADE, without YADE's 3 s of start-up."""
    cmd = ([interpreter] if interpreter else [YADE, "-n"] + ([] if interactive_form else ["-x"])) + [SCRIPT] + args
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env,
                          stdin=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def tiny_case(tmp_path_factory):
    """One uninterrupted tiny case, δ = 0°, σ3 = 100 kPa: the stability study's δ = 0°
    extreme, run once for both files (tests/shared_runs.py).  The output contract is the
    same at every preset, and tiny is the cheapest scene whose physics the checks below
    can hold to."""
    code, stdout, stderr, out, _ran = run_once(tmp_path_factory, stability_command("delta0"))
    return subprocess.CompletedProcess([], code, stdout, stderr), out


@pytest.fixture(scope="module")
def plumbing_vtk_case(tmp_path_factory):
    """One uninterrupted plumbing case with --vtk: it checkpoints every 5 records and shears
    10, so its VTK writes straddle checkpoint reloads."""
    out = tmp_path_factory.mktemp("plumbing") / "d30_s100"
    p = run(PLUMBING_VTK + ["--out", str(out)])
    assert p.returncode == 0, p.stdout[-1500:] + p.stderr[-1500:]
    return out


PLUMBING_VTK = ["--delta", "30", "--sigma3", "100", "--preset", "plumbing", "--vtk"]


@pytest.mark.parametrize("args, needle", [
    (["--delta", "95", "--sigma3", "100"], "--delta=95 is outside the accepted range [0, 90]"),
    (["--delta", "abc", "--sigma3", "100"], "--delta='abc' is not a number"),
    (["--delta", "0", "--sigma3", "-5"], "--sigma3=-5 is outside the accepted range"),
    (["--delta", "0", "--sigma3", "100", "--preset", "nope"], "--preset='nope' is not defined"),
    (["--delta", "0", "--sigma3", "100", "--bags", "7"], "--bags=7 is not accepted (accepted: 0, 1, 2, 3, 4, 5, 6)"),
    (["--delta", "0", "--sigma3", "100", "--seed", "1.5"], "--seed='1.5' is not an integer"),
    (["--delta", "0", "--sigma3", "0", "--bags", "0"], "--sigma3=0 with --bags=0"),
    (["--delta", "0", "--sigma3", "100", "--out", "/proc/forbidden"], "cannot be written"),
    (["--delta", "0", "--sigma3", "100", "--set", "dt_safety=7"], "dt_safety=7.0 is outside"),
    (["--delta", "0", "--sigma3", "100", "--set", "colour=1"], "colour is not a preset key"),
    (["--delta", "0", "--sigma3", "100", "--bags", "5", "--set", "spec.geometry.stack_columns=2"],
     "--bags=5 does not make whole courses of 2 bags, two or more (accepted for geometry.stack_columns=2: 4, 6)"),
    (["--delta", "0", "--sigma3", "100", "--set", "spec.geometry.stack_columns=4"],
     "geometry.stack_columns=4 is not accepted (accepted: an integer in [1, 3]"),
])
def test_bad_input_one_line_exit_2(args, needle, tmp_path):
    """The command line is read and checked before anything imports YADE (biaxial.parse), so
    the table runs the script under Debian's Python; the two tests below run it under YADE
    itself, with and without -x, and check that YADE passes the one line and the exit 2 on."""
    check_bad_input(args, needle, tmp_path, interactive_form=False, interpreter=sys.executable)


def test_bad_input_under_yade_is_one_line_and_exit_2(tmp_path):
    check_bad_input(["--delta", "0", "--sigma3", "100", "--set", "colour=1"], "colour is not a preset key",
                    tmp_path, interactive_form=False)


def test_bad_input_exit_status_without_x(tmp_path):
    """Plain `yade -n script.py` (no -x) must also exit non-zero, not drop into the shell."""
    check_bad_input(["--delta", "95", "--sigma3", "100"], "--delta=95", tmp_path, interactive_form=True)


def check_bad_input(args, needle, tmp_path, interactive_form, interpreter=None):
    p = run(args + ([] if "--out" in args else ["--out", str(tmp_path / "o")]),
            interactive_form=interactive_form, timeout=60, interpreter=interpreter)
    assert p.returncode == 2, (p.returncode, p.stderr[-500:])
    errors = [ln for ln in p.stderr.splitlines() if "error" in ln]
    assert len(errors) == 1 and needle in errors[0], p.stderr
    assert "Traceback" not in p.stderr + p.stdout
    assert not (tmp_path / "o" / "summary.json").exists()


def test_help_lists_options_with_units():
    p = run(["--help"], timeout=60)
    assert p.returncode == 0
    for opt in ("--delta", "--sigma3", "--preset", "--bags", "--seed", "--out", "--set"):
        assert opt in p.stdout
    assert "degrees" in p.stdout and "kPa" in p.stdout


def read_legacy_vtk(path):
    """Parse a legacy ASCII VTK file as YADE's VTKExporter writes it, and assert it is complete:
    the POINTS, CELLS and data blocks hold as many values as their headers announce.
    Returns dict(points=n, cells=n, fields={name: values})."""
    lines = path.read_text().split("\n")
    assert lines[0].startswith("# vtk DataFile"), path
    words = " ".join(lines[1:]).split()
    out = dict(points=0, cells=0, fields={})
    pos = [0]
    n_data = [None]

    def take(k):
        i = pos[0]
        vals = words[i:i + k]
        assert len(vals) == k, (path.name, "truncated")
        pos[0] = i + k
        return [float(v) for v in vals]
    while pos[0] < len(words):
        i = pos[0]
        w = words[i]
        if w == "POINTS":
            n = int(words[i + 1])
            pos[0] = i + 3
            take(3 * n)
            out["points"] = n
        elif w in ("CELLS", "POLYGONS", "LINES"):
            n, size = int(words[i + 1]), int(words[i + 2])
            pos[0] = i + 3
            take(size)
            out["cells"] = n
        elif w == "CELL_TYPES":
            pos[0] = i + 2
            take(int(words[i + 1]))
        elif w in ("POINT_DATA", "CELL_DATA"):
            n_data[0] = int(words[i + 1])
            pos[0] = i + 2
        elif w == "SCALARS":
            name = words[i + 1]
            pos[0] = i + 3
            if words[pos[0]] == "1":
                pos[0] += 1
            if words[pos[0]] == "LOOKUP_TABLE":
                pos[0] += 2
            out["fields"][name] = take(n_data[0])
        elif w == "VECTORS":
            name = words[i + 1]
            pos[0] = i + 3
            out["fields"][name] = take(3 * n_data[0])
        else:
            pos[0] = i + 1
    return out


def check_vtk_folder(folder, n_bodies):
    """Every file a run wrote parses completely: spheres with one point per body and a radius
    each, contacts with one force per contact cell; spheres and contacts pair up by step."""
    spheres = sorted(folder.glob("soilbag-spheres-*.vtk"))
    intrs = sorted(folder.glob("soilbag-intrs-*.vtk"))
    assert len(spheres) >= 3 and len(intrs) == len(spheres)
    assert not [f for f in folder.iterdir() if f.name.startswith(".")], "temporary files left"
    for f in spheres:
        v = read_legacy_vtk(f)
        assert v["points"] == n_bodies and len(v["fields"]["radius_m"]) == n_bodies, f
    for f in intrs:
        v = read_legacy_vtk(f)
        assert v["cells"] > 0 and len(v["fields"]["fn_N"]) == v["cells"], f
    return [f.name for f in spheres + intrs]


def test_vtk_output_survives_checkpoint_reloads(plumbing_vtk_case):
    """--vtk through checkpoint reloads: the run completes and every VTK file it wrote is
    complete and readable (YADE's VTKRecorder engine segfaulted at its first write after
    a checkpoint reload; the files are now written from Python, each via a rename)."""
    s = json.loads((plumbing_vtk_case / "summary.json").read_text())
    check_vtk_folder(plumbing_vtk_case / "vtk", s["n_discs"] + s["n_bag_particles"])


def test_kill_and_resume_matches_uninterrupted(plumbing_vtk_case, tmp_path):
    """SIGKILL in mid-shear, rerun the same command: it resumes and ends as the uninterrupted
    run: records, summary and VTK files alike.

    Checkpoints fall on fixed records and the running case reloads each one, so at one
    thread the resumed run is identical to the uninterrupted one, not merely close
    (docs/troubleshooting.md: resume).  Plumbing, so at the plumbing preset (the tiny scene
    prepared short and sheared to 6 %, which still spans two checkpoints).
    """
    import signal
    import time
    ref = plumbing_vtk_case
    out = tmp_path / "d30_s100"
    args = PLUMBING_VTK + ["--out", str(out)]
    cmd = [YADE, "-n", "-x", SCRIPT] + args
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=dict(os.environ, OMP_NUM_THREADS="1"), start_new_session=True)
    pointer = out / "checkpoint" / "checkpoint.json"
    first_iter, killed = None, False
    deadline = time.time() + 400
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
        try:
            it = json.loads(pointer.read_text())["iter"]
        except (OSError, ValueError, KeyError):
            continue
        if first_iter is None:
            first_iter = it
        elif it > first_iter:          # a mid-shear checkpoint exists: kill now
            os.killpg(proc.pid, signal.SIGKILL)
            killed = True
            break
    proc.wait()
    assert killed, "the run ended before a mid-shear checkpoint could be seen"
    assert not (out / "summary.json").exists()
    p = run(args)
    assert p.returncode == 0, p.stdout[-2000:]
    assert "resumed from checkpoint" in (out / "run.log").read_text()
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((ref / "summary.json").read_text())
    assert a["resumed"] is True
    for k in ("strength_kPa", "T_mid_at_failure_N_per_m", "eps1_at_failure", "steps",
              "broken_links_final", "failure"):
        assert a[k] == b[k], (k, a[k], b[k])
    A, B = read_csv(out / "series.csv"), read_csv(ref / "series.csv")
    assert list(A) == list(B)
    for col in A:
        np.testing.assert_array_equal(A[col], B[col], err_msg=col)
    assert not (out / "checkpoint").exists()          # cleared after completion
    names = check_vtk_folder(out / "vtk", a["n_discs"] + a["n_bag_particles"])
    assert names == check_vtk_folder(ref / "vtk", b["n_discs"] + b["n_bag_particles"])
    for n in names:                                    # the resumed run rewrote the same files
        assert (out / "vtk" / n).read_bytes() == (ref / "vtk" / n).read_bytes(), n


def test_second_run_on_same_folder_refuses(tmp_path):
    """Two runs of one case folder would corrupt each other's checkpoints: the second exits 4."""
    import signal
    import time
    out = tmp_path / "d0_s100"
    args = ["--delta", "0", "--sigma3", "100", "--preset", "tiny", "--out", str(out)]
    first = subprocess.Popen([YADE, "-n", "-x", SCRIPT] + args, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True,
                             env=dict(os.environ, OMP_NUM_THREADS="1"))
    try:
        for _ in range(120):
            if (out / "run.log").exists():
                break
            time.sleep(0.5)
        p = run(args, timeout=60)
        assert p.returncode == 4, p.stderr
        assert "is in use by another run" in p.stderr
    finally:
        os.killpg(first.pid, signal.SIGKILL)
        first.wait()


# ---------------------------------------------------------------- the tiny case
# Last in the file: the stability study runs the same case, in the other worker, first
# (tests/shared_runs.py), so by the time these tests ask for it it is there or nearly.

def test_case_exits_zero_and_writes_contract(tiny_case):
    p, out = tiny_case
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    for name in ("series.csv", "summary.json", "profiles.csv", "contacts_final.npz"):
        assert (out / name).exists(), name
    s = json.loads((out / "summary.json").read_text())
    for k in SUMMARY_KEYS:
        assert k in s, k
    assert s["status"] == "complete"
    assert s["preset"] == "tiny" and s["delta_deg"] == 0 and s["sigma3_kPa"] == 100
    assert len(s["git_rev"]) == 40
    assert s["yade_version"].startswith("2023")
    # series.csv: the header row first, exactly the schema's columns in its order
    assert (out / "series.csv").read_text().split("\n", 1)[0].split(",") == series.columns(3)
    R = read_csv(out / "series.csv")
    for c in series.columns(3):
        assert np.all(np.isfinite(R[c])), c
    assert R["eps1"][-1] == pytest.approx(0.15, abs=0.005)   # sheared to 15 %


def test_case_physics(tiny_case):
    """σ3 held, positive strength, bag tension positive and growing, no disc escaped."""
    p, out = tiny_case
    s = json.loads((out / "summary.json").read_text())
    R = read_csv(out / "series.csv")
    # servo: interval-mean σ3 on each side wall; tiny is coarse (a side wall carries ~10
    # contacts): 95 % of records within 5 %, every record within 10 % (fast/paper: 2 %)
    err = np.maximum(abs(R["sigma3_left_kPa"] - 100.0), abs(R["sigma3_right_kPa"] - 100.0))[1:] / 100.0
    assert np.percentile(err, 95) < 0.05 and s["sigma3_error_max_pct"] < 10.0
    assert s["strength_kPa"] > 20.0
    # the deviator is positive once the specimen is loaded (tiny's first 1 % is noisy)
    assert np.all(R["deviator_kPa"][R["eps1"] > 0.02] > 0)
    T = R["T_mid_N_per_m"]
    assert T[0] > 0                                   # consolidation already tensions the bag
    n = len(T)
    assert T[n // 3: n // 3 + 5].mean() > T[:3].mean()   # grows with ε1 at first
    assert "escaped" not in p.stdout
    assert s["resumed"] is False
    # the box and the bags where the shear starts: consolidation narrows tiny's coarse box (by 13 %
    # here; 3 % in fast) and presses its bags closer than the laid pitch (11–13 %), leaving the
    # column standing, bottom bag first (δ = 0°)
    assert 0.75 < s["specimen_width_at_shear_m"] / s["specimen_width_m"] < 1.02
    c = np.asarray(s["bag_centroids_at_shear_m"])
    g = s["parameters"]["geometry"]
    pitch = g["bag_height_m"] + 1.05 * g["bag_particle_diameter_m"]
    assert c.shape == (3, 2) and np.all((0.7 < np.diff(c[:, 1]) / pitch) & (np.diff(c[:, 1]) / pitch <= 1.02)), c
    assert np.all(abs(c[:, 0]) < 0.05 * g["bag_width_m"]), c
    # the profile at 15 % is the mean tension of the middle bag's links
    P = read_csv(out / "profiles.csv")
    last = P["eps1_target"] == P["eps1_target"].max()
    mid = last & (P["bag"] == 1)
    assert mid.sum() == s["n_bag_particles"] // 3


def test_finished_case_is_never_lost(tiny_case, tmp_path):
    """A finished folder survives --estimate, the same command (nothing to do, exit 0) and
    another case or other settings pointed at it (refused with exit 2, files untouched)."""
    import hashlib
    _, ref = tiny_case
    out = tmp_path / "d0_s100"
    shutil.copytree(ref, out)

    def digest():
        return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted(out.iterdir())
                if f.is_file()}
    before = digest()
    base = ["--sigma3", "100", "--bags", "3", "--preset", "tiny", "--out", str(out)]
    p = run(["--delta", "0", "--estimate"] + base, timeout=120)
    assert p.returncode == 0 and "estimated" in p.stdout, p.stderr[-2000:]
    assert digest() == before
    p = run(["--delta", "0"] + base, timeout=120)
    assert p.returncode == 0 and "already holds this case, complete" in p.stdout, p.stdout[-2000:]
    assert digest() == before
    # the folder's case is checked before anything imports YADE: the other cases run the script
    # under Debian's Python (the two runs above are YADE's own)
    for other in (["--delta", "30"], ["--delta", "0", "--set", "dt_safety=0.3"], ["--delta", "0", "--seed", "2"]):
        p = run(other + base, timeout=120, interpreter=sys.executable)
        assert p.returncode == 2, (other, p.stdout[-1000:])
        line = p.stderr.strip().splitlines()[-1]
        assert "holds a finished run of another case or other settings" in line and "--rerun" in line
        assert digest() == before
