"""yade_scripts/slurm_matrix.sh: its table reading and skip logic (always, with a stub
yade and no SLURM), and a real job array on a one-node SLURM (opt-in).

The opt-in part runs only with SOILBAG_SLURM_TEST=1.  It installs Debian's
`slurm-wlm` and `munge` with apt-get if they are missing (as root, or with sudo),
starts munged, slurmctld and slurmd on localhost from a slurm.conf written to a
temporary folder (free ports, its own munge socket: nothing system-wide is
touched), submits a two-line table with the tiny preset, checks both cases
finished, that a resubmission skips them, and that SOILBAG_PRESET reaches the
case; then stops the three daemons it started.  About 1 minute.

    SOILBAG_SLURM_TEST=1 /usr/bin/python3 -m pytest -q tests/test_slurm.py
"""
import json
import os
import shutil
import socket
import subprocess
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "yade_scripts", "slurm_matrix.sh")
TWO_LINES = """# two cases of the matrix, tiny preset
description  delta sigma3 preset bags seed
d0_s100      0     100    tiny   3    1
calib_s100   =     =      =      0    =
"""


def task(n, *args, env=None):
    e = dict(os.environ, SLURM_ARRAY_TASK_ID=str(n), **(env or {}))
    e.pop("SLURM_SUBMIT_DIR", None)
    return subprocess.run(["bash", SCRIPT, *args], capture_output=True, text=True, env=e, timeout=120)


# ------------------------------------------------------------ without SLURM (always)

@pytest.fixture()
def stub(tmp_path):
    """A fake yade that writes into --out a summary.json recording the case it was asked for
    (as biaxial.py does) and exits with $STUB_CODE."""
    path = tmp_path / "fake-yade"
    record = ("import json, sys; sys.path.insert(0, %r); from bagmodel.case_identity import CaseRequest; "
              "r = CaseRequest.from_args(sys.argv[3:])[0]; print(json.dumps(dict(status='complete', "
              "delta_deg=r.delta_deg, sigma3_kPa=r.sigma3_kPa, n_bags=r.n_bags, seed=r.seed, preset=r.preset, "
              "parameters=r.load_preset().as_dict())))" % ROOT)
    path.write_text('#!/bin/bash\nall=("$@")\nwhile [ $# -gt 0 ]; do [ "$1" = --out ] && out=$2; shift; done\n'
                    '[ "${STUB_CODE:-0}" = 0 ] && /usr/bin/python3 -c "%s" "${all[@]}" > "$out/summary.json"\n'
                    'exit ${STUB_CODE:-0}\n' % record)
    path.chmod(0o755)
    table = tmp_path / "two.table"
    table.write_text(TWO_LINES)
    return dict(yade=str(path), table=str(table), res=str(tmp_path / "res"))


def test_count_is_the_number_of_data_lines(stub):
    p = subprocess.run(["bash", SCRIPT, "--count"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "54", p.stderr   # 18 cases x 3 seeds
    p = subprocess.run(["bash", SCRIPT, "--count", stub["table"]], capture_output=True, text=True)
    assert p.stdout.strip() == "2", p.stderr


def test_task_runs_its_line_into_the_case_folder_then_skips_it(stub):
    env = dict(YADE=stub["yade"])
    p = task(2, stub["table"], stub["res"], env=env)       # '=' repeats the line above
    assert p.returncode == 0, p.stdout + p.stderr
    case = os.path.join(stub["res"], "tiny", "calib_s100_seed1")
    assert os.path.exists(os.path.join(case, "summary.json"))
    assert os.path.exists(os.path.join(case, "stdout.log"))
    p = task(2, stub["table"], stub["res"], env=dict(env, STUB_CODE="1"))
    assert p.returncode == 0 and "skipped" in p.stdout, p.stdout + p.stderr
    p = task(1, stub["table"], stub["res"], env=dict(env, SOILBAG_PRESET="smoke"))
    assert p.returncode == 0
    assert os.path.exists(os.path.join(stub["res"], "smoke", "d0_s100_seed1", "summary.json"))


def test_task_keeps_a_stale_run_and_says_so(stub):
    """A folder whose summary.json records another preset's run is stale, as the study runner
    sorts it: the task runs nothing there, keeps it, and exits 2 naming the difference."""
    env = dict(YADE=stub["yade"])
    assert task(2, stub["table"], stub["res"], env=env).returncode == 0
    case = os.path.join(stub["res"], "tiny", "calib_s100_seed1")
    with open(os.path.join(case, "summary.json")) as fh:
        s = json.load(fh)
    s["parameters"]["numerics"]["axial_strain_rate_per_s"] /= 2          # as if the preset was edited since
    with open(os.path.join(case, "summary.json"), "w") as fh:
        json.dump(s, fh)
    before = open(os.path.join(case, "summary.json")).read()
    p = task(2, stub["table"], stub["res"], env=env)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "slurm_matrix.sh: error:" in p.stderr and "stale (numerics.axial_strain_rate_per_s" in p.stderr, p.stderr
    assert open(os.path.join(case, "summary.json")).read() == before


def test_task_exits_with_the_case_status_and_rejects_bad_ids(stub):
    env = dict(YADE=stub["yade"], STUB_CODE="3")
    p = task(1, stub["table"], stub["res"], env=env)
    assert p.returncode == 3 and "failed (exit 3)" in p.stdout, p.stdout + p.stderr
    for bad in ("3", "0", "x"):
        p = task(bad, stub["table"], stub["res"], env=env)
        assert p.returncode == 2 and "slurm_matrix.sh: error:" in p.stderr, (bad, p.stderr)


# ------------------------------------------------------------ slurm_study.sh: any study, one run per task

STUDY_SCRIPT = os.path.join(ROOT, "yade_scripts", "slurm_study.sh")


def study_task(n, *args, env=None):
    e = dict(os.environ, SLURM_ARRAY_TASK_ID=str(n), **(env or {}))
    e.pop("SLURM_SUBMIT_DIR", None)
    return subprocess.run(["bash", STUDY_SCRIPT, *args], capture_output=True, text=True, env=e, timeout=120)


def test_the_study_array_lists_every_case_and_seed_once_and_a_rerun_task_skips(stub, tmp_path):
    args = ["demo", "--preset", "tiny", "--seeds", "2", "--sigma3s", "100", "--results", stub["res"]]
    p = subprocess.run(["bash", STUDY_SCRIPT, "--count", *args], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "6", p.stderr         # (2 bagged + 1 calib) x 2 seeds
    listed = subprocess.run(["/usr/bin/python3", "-m", "yade_scripts.study", "list", *args], cwd=ROOT,
                            capture_output=True, text=True).stdout.split()
    env = dict(YADE=stub["yade"])
    for i in range(1, 7):
        p = study_task(i, *args, env=env)
        assert p.returncode == 0, p.stdout + p.stderr
        assert f"task {i} of 6: {listed[i - 1]}" in p.stdout
    done = sorted(os.path.join(stub["res"], "tiny", n) for n in os.listdir(os.path.join(stub["res"], "tiny")))
    assert done == sorted(listed) and len(set(listed)) == 6
    # a requeued task: its run is finished, so it is skipped and the case is not run again
    p = study_task(5, *args, env=dict(env, STUB_CODE="3"))
    assert p.returncode == 0 and "finished already, skipped" in p.stdout, p.stdout + p.stderr


def test_the_study_array_takes_a_users_file_and_refuses_a_bad_task(stub, tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('[soilbag.bag]\nwidth_m = 0.6\nheight_m = 0.15\n[study]\ndeltas_deg = [0]\n'
                 'sigma3s_kPa = [100]\nseeds = 1\npreset = "tiny"\nresults = "out"\n')
    p = subprocess.run(["bash", STUDY_SCRIPT, "--count", "--file", str(f)], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "2", p.stderr                   # d0_s100, calib_s100
    p = study_task(1, "--file", str(f), env=dict(YADE=stub["yade"]))
    assert p.returncode == 0, p.stdout + p.stderr
    assert os.path.exists(tmp_path / "out" / "d0_s100_seed1" / "summary.json")
    for bad in ("3", "0"):
        p = study_task(bad, "--file", str(f), env=dict(YADE=stub["yade"]))
        assert p.returncode == 2 and p.stderr.count("\n") == 1 and "--index=" in p.stderr, p.stderr
    p = study_task("x", "--file", str(f))
    assert p.returncode == 2 and "slurm_study.sh: error: SLURM_ARRAY_TASK_ID='x'" in p.stderr


# ------------------------------------------------------------ a real SLURM (opt-in)

slurm = pytest.mark.skipif(
    os.environ.get("SOILBAG_SLURM_TEST") != "1",
    reason="opt-in: set SOILBAG_SLURM_TEST=1 to start a one-node SLURM on localhost (apt-get installs "
           "slurm-wlm and munge if missing) and run yade_scripts/slurm_matrix.sh on it")
DEBS = {"sbatch": "slurm-wlm", "slurmctld": "slurm-wlm", "slurmd": "slurm-wlm", "munged": "munge"}


def which(name):
    return shutil.which(name) or shutil.which(name, path="/usr/sbin:/usr/bin:/sbin:/bin")


def install_missing():
    missing = sorted({deb for exe, deb in DEBS.items() if which(exe) is None})
    if not missing:
        return
    sudo = [] if os.geteuid() == 0 else ["sudo", "-n"]
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", *missing]):
        p = subprocess.run(sudo + cmd, capture_output=True, text=True, env=env, timeout=900)
        if p.returncode:
            pytest.fail(f"cannot install {' '.join(missing)} ({' '.join(cmd)}): {p.stderr[-1500:]}")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(cond, timeout, what):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if cond():
            return
        time.sleep(0.5)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    if shutil.which("yade") is None:
        pytest.skip("yade is not installed")
    install_missing()
    d = tmp_path_factory.mktemp("slurm")
    for sub in ("munge", "state", "spool"):
        (d / sub).mkdir(mode=0o700)
    key, sock = d / "munge" / "munge.key", d / "munge" / "sock"
    key.write_bytes(os.urandom(128))
    key.chmod(0o600)
    pidfiles = []

    def start(cmd, pidfile, env=None):
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=60)
        if p.returncode:
            raise AssertionError(f"{' '.join(map(str, cmd))} failed: {p.stdout}{p.stderr}")
        wait_for(lambda: pidfile.exists() and pidfile.read_text().strip(), 20, f"{pidfile}")
        pidfiles.append(pidfile)

    conf = d / "slurm.conf"
    user = "root" if os.geteuid() == 0 else os.environ.get("USER", "root")
    conf.write_text(f"""ClusterName=soilbagtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
SlurmUser={user}
AuthType=auth/munge
AuthInfo=socket={sock}
CredType=cred/munge
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool/slurmd-%n
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/slurmctld.log
SlurmdLogFile={d}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
NodeName=localhost NodeAddr=127.0.0.1 CPUs={min(2, os.cpu_count() or 1)} State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
""")
    env = dict(os.environ, SLURM_CONF=str(conf))
    try:
        start([which("munged"), "--force", f"--socket={sock}", f"--key-file={key}",
               f"--log-file={d}/munge/log", f"--pid-file={d}/munge/pid", f"--seed-file={d}/munge/seed"],
              d / "munge" / "pid")
        start([which("slurmctld"), "-i"], d / "slurmctld.pid", env)
        start([which("slurmd"), "-N", "localhost"], d / "slurmd.pid", env)

        def idle():
            p = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, env=env)
            return p.stdout.strip() == "idle"
        wait_for(idle, 60, "the node to be idle (see slurmctld.log, slurmd.log in %s)" % d)
        yield dict(dir=d, env=env)
    finally:
        for pf in reversed(pidfiles):            # only the daemons this fixture started
            try:
                pid = int(pf.read_text().split()[0])
                os.kill(pid, 15)
                wait_for(lambda: not os.path.exists(f"/proc/{pid}"), 20, f"pid {pid} to stop")
            except (OSError, ValueError, AssertionError):
                pass


def sbatch(cluster, table, res, n, extra_env=None, timeout=600):
    """Submit the array and wait (sbatch --wait): returns the CompletedProcess."""
    env = dict(cluster["env"], **(extra_env or {}))
    cmd = ["sbatch", "--wait", f"--array=1-{n}", f"--output={res}/slurm-%A_%a.log", SCRIPT, table, res]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=timeout)


def logs(res, job):
    return {n: open(os.path.join(res, f"slurm-{job}_{n}.log")).read() for n in (1, 2)}


@slurm
def test_job_array_runs_the_table_and_resubmission_skips(cluster, tmp_path):
    table, res = tmp_path / "two.table", str(tmp_path / "results")
    table.write_text(TWO_LINES)
    os.makedirs(res)
    n = subprocess.run(["bash", SCRIPT, "--count", str(table)], capture_output=True, text=True).stdout.strip()
    assert n == "2"
    p = sbatch(cluster, str(table), res, n)
    assert p.returncode == 0, p.stdout + p.stderr + open(cluster["dir"] / "slurmctld.log").read()[-2000:]
    job = p.stdout.split()[-1]
    for case in ("d0_s100_seed1", "calib_s100_seed1"):
        with open(os.path.join(res, "tiny", case, "summary.json")) as fh:
            s = json.load(fh)
        assert s["status"] == "complete" and s["preset"] == "tiny", case
    first = logs(res, job)
    assert "d0_s100" in first[1] and "complete" in first[1], first
    assert "calib_s100" in first[2] and "complete" in first[2], first
    mtimes = {c: os.stat(os.path.join(res, "tiny", c, "summary.json")).st_mtime_ns
              for c in ("d0_s100_seed1", "calib_s100_seed1")}

    # resubmit: both finished, so both tasks skip and nothing is rewritten
    p = sbatch(cluster, str(table), res, n, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    again = logs(res, p.stdout.split()[-1])
    assert all("skipped" in t for t in again.values()), again
    assert mtimes == {c: os.stat(os.path.join(res, "tiny", c, "summary.json")).st_mtime_ns for c in mtimes}

    # SOILBAG_PRESET reaches the case (an undefined preset: bad input, exit 2, fast)
    p = sbatch(cluster, str(table), res, 1, extra_env=dict(SOILBAG_PRESET="nosuch"), timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    with open(os.path.join(res, "nosuch", "d0_s100_seed1", "stdout.log")) as fh:
        assert "--preset='nosuch' is not defined" in fh.read()


@slurm
def test_study_array_runs_a_users_file_on_slurm_and_resubmission_skips(cluster, tmp_path):
    """slurm_study.sh on the real one-node SLURM: a user's study file (a 0.6 x 0.15 m bag at
    tiny, δ = 0, σ3 = 100 kPa, one seed: the stack and its calibration) as a two-task array;
    both runs complete with the soilbag in their overrides, and a resubmission skips both."""
    f = tmp_path / "mine.toml"
    f.write_text('[soilbag.bag]\nwidth_m = 0.6\nheight_m = 0.15\n[study]\ndeltas_deg = [0]\n'
                 'sigma3s_kPa = [100]\nseeds = 1\npreset = "tiny"\nresults = "out"\n')
    res = tmp_path / "out"
    script = os.path.join(ROOT, "yade_scripts", "slurm_study.sh")
    n = subprocess.run(["bash", script, "--count", "--file", str(f)], capture_output=True, text=True).stdout.strip()
    assert n == "2"

    def submit():
        cmd = ["sbatch", "--wait", f"--array=1-{n}", f"--output={tmp_path}/slurm-%A_%a.log", script, "--file", str(f)]
        return subprocess.run(cmd, capture_output=True, text=True, env=cluster["env"], cwd=ROOT, timeout=600)
    p = submit()
    assert p.returncode == 0, p.stdout + p.stderr + open(cluster["dir"] / "slurmctld.log").read()[-2000:]
    for case in ("d0_s100_seed1", "calib_s100_seed1"):
        with open(res / case / "summary.json") as fh:
            s = json.load(fh)
        assert s["status"] == "complete" and s["parameters"]["geometry"]["bag_width_m"] == 0.6, case
        assert s["overrides"]["spec.geometry.bag_width_m"] == 0.6
    mtimes = {c: os.stat(res / c / "summary.json").st_mtime_ns for c in ("d0_s100_seed1", "calib_s100_seed1")}
    p = submit()
    assert p.returncode == 0, p.stdout + p.stderr
    job = p.stdout.split()[-1]
    for i in (1, 2):
        assert "finished already, skipped" in open(tmp_path / f"slurm-{job}_{i}.log").read()
    assert mtimes == {c: os.stat(res / c / "summary.json").st_mtime_ns for c in mtimes}


@slurm
def test_a_task_requeued_in_mid_shear_resumes_and_ends_as_an_uninterrupted_run(cluster, tmp_path):
    """slurm_study.sh on the real one-node SLURM: a tiny case (δ = 0, σ3 = 100 kPa) is
    requeued with `scontrol requeue` once it has written a mid-shear checkpoint.  SLURM
    sends SIGTERM, the runner stops the case, the task starts again and resumes from the
    checkpoint, and the case ends bit for bit as the same run done without SLURM."""
    script = os.path.join(ROOT, "yade_scripts", "slurm_study.sh")

    def study_file(name, results):
        f = tmp_path / name
        f.write_text(f'[study]\ndeltas_deg = [0]\nsigma3s_kPa = [100]\nseeds = 1\npreset = "tiny"\n'
                     f'results = "{results}"\n')
        return f
    ref_file, f = study_file("ref.toml", "ref"), study_file("mine.toml", "out")
    p = subprocess.run(["/usr/bin/python3", "-m", "yade_scripts.study", "task", "--file", str(ref_file), "--index", "1"],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    case = tmp_path / "out" / "d0_s100_seed1"
    cmd = ["sbatch", "--parsable", "--array=1", f"--output={tmp_path}/slurm-%A_%a.log", script, "--file", str(f)]
    p = subprocess.run(cmd, capture_output=True, text=True, env=cluster["env"], cwd=ROOT, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    job = p.stdout.strip().split(";")[0]
    pointer = case / "checkpoint" / "checkpoint.json"
    seen = []

    def mid_shear():
        try:
            it = json.loads(pointer.read_text())["iter"]
        except (OSError, ValueError, KeyError):
            return False
        if it not in seen:
            seen.append(it)
        return len(seen) >= 2                 # the preparation's checkpoint, then one in the shear
    wait_for(mid_shear, 300, "a mid-shear checkpoint")
    assert not (case / "summary.json").exists()
    r = subprocess.run(["scontrol", "requeue", f"{job}_1"], capture_output=True, text=True, env=cluster["env"])
    assert r.returncode == 0, r.stdout + r.stderr

    def done():
        q = subprocess.run(["squeue", "-h", "-j", job], capture_output=True, text=True, env=cluster["env"])
        return q.returncode == 0 and not q.stdout.strip() and (case / "summary.json").exists()
    wait_for(done, 600, "the requeued task to finish")
    log = (case / "run.log").read_text()
    assert "resumed from checkpoint" in log, log[-2000:]
    # the task's log (--open-mode=append) holds both attempts: stopped by the requeue, then complete
    task_log = (tmp_path / f"slurm-{job}_1.log").read_text()
    stop = task_log.find("interrupted: stopped 1 running case(s): d0_s100_seed1")
    assert 0 <= stop < task_log.find("d0_s100_seed1 complete"), task_log
    a = json.loads((case / "summary.json").read_text())
    b = json.loads((tmp_path / "ref" / "d0_s100_seed1" / "summary.json").read_text())
    assert a["resumed"] is True and b["resumed"] is False
    for k in ("strength_kPa", "T_mid_at_failure_N_per_m", "eps1_at_failure", "steps", "broken_links_final",
              "failure"):
        assert a[k] == b[k], (k, a[k], b[k])
    from bagmodel.records import read_csv
    import numpy as np
    A, B = read_csv(case / "series.csv"), read_csv(tmp_path / "ref" / "d0_s100_seed1" / "series.csv")
    for col in B:
        np.testing.assert_array_equal(A[col], B[col], err_msg=col)
