"""One YADE run per command line and test session, shared by every test file and worker.

Two test files that need the same case (the stability study's δ = 0° extreme and the
driver's output-contract checks) get one run between them: the first caller runs it,
any other caller, in its own xdist worker or not, waits on a file lock and reads the
result.  The folder lives in the session's temporary directory, so nothing carries over
from one `pytest` session to the next.
"""
import fcntl
import hashlib
import json
import os
import shutil
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIAXIAL = os.path.join(ROOT, "yade_scripts", "biaxial.py")


def stability_command(name):
    """The command line of one case of the `stability` study (bagmodel/studies.toml), as a
    user would type it, without its --out."""
    from bagmodel import studies
    study = studies.get("stability")
    c = study.cases[name]
    cmd = [shutil.which("yade"), "-n", "-x", BIAXIAL, "--delta", str(c["delta"]), "--sigma3", str(c["sigma3"]),
           "--bags", str(c["bags"]), "--preset", study.preset]
    for s in c["set"]:
        cmd += ["--set", s]
    return cmd


def session_root(tmp_path_factory):
    """The temporary folder of this test session, shared by its xdist workers."""
    base = tmp_path_factory.getbasetemp()
    # under xdist each worker's basetemp is <session>/popen-gwN
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def run_once(tmp_path_factory, cmd, out_flag="--out", timeout=900):
    """Run ``cmd`` (a list; its output folder is appended after ``out_flag``) once per session.

    Returns (returncode, stdout, stderr, out folder as a pathlib.Path, ran): ``ran`` is True
    for the one caller that ran it."""
    key = hashlib.sha256("\0".join(map(str, cmd)).encode()).hexdigest()[:16]
    root = session_root(tmp_path_factory) / "shared-runs"
    root.mkdir(parents=True, exist_ok=True)
    out = root / key / "case"
    done = root / key / "result.json"
    ran = False
    with open(root / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            ran = True
            out.parent.mkdir(parents=True, exist_ok=True)
            p = subprocess.run(list(cmd) + [out_flag, str(out)], capture_output=True, text=True,
                               timeout=timeout, stdin=subprocess.DEVNULL,
                               env=dict(os.environ, OMP_NUM_THREADS="1"))
            done.write_text(json.dumps(dict(returncode=p.returncode, stdout=p.stdout, stderr=p.stderr)))
    r = json.loads(done.read_text())
    return r["returncode"], r["stdout"], r["stderr"], out, ran
