"""Run one biaxial case and write its outputs (called by biaxial.py).

The case's phases (yade_scripts/scene.py), its checkpoints (:class:`Checkpointer`),
the lock on its folder, and the files of the output contract (docs/design.md,
"Output contract"): series.csv, summary.json, profiles.csv, contacts_final.npz.
"""
import hashlib
import json
import math
import os
import pickle
import sys
import time

import numpy as np

from bagmodel import contacts as ct
from bagmodel import stop_rule
from bagmodel.case_identity import case_key, stale_reason
from bagmodel.records import MECHANICS_SOURCES, code_hash, git_revision, write_csv, write_json
from bagmodel import interfaces, series
from bagmodel.bag_stress import wrapped_soil_at
from bagmodel.strength import failure_summary

# exit status of biaxial.py: 0 ok (or nothing to do), 1 unexpected error, 2 bad input,
# 3 blow-up (partial outputs kept), 4 --out locked by another run
EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_BLOWUP, EXIT_LOCKED = 0, 1, 2, 3, 4


class Logger:
    """Prints timestamped lines to stdout and appends them to <out>/run.log."""

    def __init__(self, out):
        self.path = os.path.join(out, "run.log") if out else None   # None: stdout only
        self.t0 = time.time()

    def __call__(self, msg):
        line = f"[{time.time() - self.t0:8.1f} s] {msg}"
        print(line, flush=True)
        if self.path is None:
            return
        with open(self.path, "a") as fh:
            fh.write(line + "\n")


# measured on this project's 2-core machine: smoke (1754 bodies) 470 steps/s and
# fast (4251 bodies) 215 steps/s, i.e. about 1.2 µs per body and step
COST_PER_BODY_STEP_S = 1.2e-6


def estimate_cost(test, preset):
    """(steps, wall seconds) expected for the whole run: growth + consolidation + shear."""
    from yade import O
    n = preset.numerics
    shear = n.eps1_max / (n.axial_strain_rate_per_s * ct.time_step(preset))   # the test's dt
    growth, consolidation = preset.preparation_budgets()
    steps = int(growth + 0.5 * consolidation + shear)
    return steps, steps * len(O.bodies) * COST_PER_BODY_STEP_S


def code_revision(args):
    """(git revision, dirty) of the code this process runs, read once when the case starts and
    kept on ``args``: a run that finishes after a later commit still names the code it ran.
    The hash of its mechanics sources (bagmodel.records.code_hash) is read at the same time,
    and that of the mechanics and this driver, which the checkpoints' fingerprint uses."""
    if getattr(args, "_git", None) is None:
        args._git = git_revision()
        args._code_hash = code_hash()
        args._resume_hash = code_hash(sources=RESUME_SOURCES)
    return args._git


# A checkpoint is resumed by code whose mechanics and driver are those that wrote it: a
# commit that touches neither (docs, analysis, studies) leaves a run resumable.
RESUME_SOURCES = MECHANICS_SOURCES + ("yade_scripts/run_case.py",)


def fingerprint(args, preset):
    """Hash of everything that defines a case: a checkpoint is resumed only by the same case,
    run by the same mechanics and driver (RESUME_SOURCES; the git revision when they cannot be
    read)."""
    code_revision(args)
    code = getattr(args, "_resume_hash", None) or args._git[0]
    blob = json.dumps(dict(delta=args.delta, sigma3=args.sigma3, bags=args.bags, seed=args.seed,
                           parameters=preset.as_dict(), code=code),
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


class Checkpointer:
    """Checkpoints in <out>/checkpoint/ every N records: a YADE save plus the Python-side state.

    Two slots are written alternately; the pointer file checkpoint.json names the
    last complete slot and is replaced atomically last, so a kill at any moment
    leaves a consistent checkpoint behind.  After saving, the running case
    reloads what it saved: a resumed run then follows exactly the path of an
    uninterrupted one (a reloaded YADE scene sorts its interactions afresh,
    which changes round-off; reloading in both cases makes them identical).
    Checkpoints fall on fixed records, never on wall-clock time, so runs stay
    reproducible.
    """

    def __init__(self, out, fp, every_records, log):
        self.folder = os.path.join(out, "checkpoint")
        self.pointer = os.path.join(self.folder, "checkpoint.json")
        self.fp = fp
        self.every = int(every_records)
        self.log = log

    def load(self):
        """(scene path, state) of the last checkpoint of this case, or None; state is
        BiaxialTest.checkpoint_state() as saved (its "case" a CaseState)."""
        try:
            with open(self.pointer) as fh:
                ptr = json.load(fh)
        except (OSError, ValueError):
            return None
        if ptr.get("fingerprint") != self.fp:
            self.log("checkpoint belongs to other parameters: ignored, starting afresh")
            return None
        scene = os.path.join(self.folder, ptr["scene"])
        try:
            with open(os.path.join(self.folder, ptr["state"]), "rb") as fh:
                state = pickle.load(fh)
        except (OSError, pickle.UnpicklingError, EOFError):
            return None
        if not os.path.exists(scene) or state.get("iter") != ptr.get("iter"):
            return None
        if not isinstance(state, dict) or "case" not in state:
            self.log("checkpoint written by an older version of the code (no CaseState): ignored, "
                     "starting afresh")
            return None
        return scene, state

    def due(self, test):
        return self.every > 0 and (len(test.state.records["step"]) - 1) % self.every == 0

    def save(self, test, wall_elapsed, force=False):
        """Save (when due or forced), then reload what was saved into the running scene."""
        from bagmodel import yade_adapter as ya
        if self.every <= 0 or not (force or self.due(test)):
            return
        os.makedirs(self.folder, exist_ok=True)
        try:
            with open(self.pointer) as fh:
                slot = "b" if json.load(fh).get("slot") == "a" else "a"
        except (OSError, ValueError):
            slot = "a"
        scene, state = f"scene_{slot}.yade.gz", f"state_{slot}.pkl"
        ya.save_scene(os.path.join(self.folder, scene))
        st = test.checkpoint_state()
        st["wall_elapsed"] = wall_elapsed
        tmp = os.path.join(self.folder, f".tmp-{state}")
        with open(tmp, "wb") as fh:
            pickle.dump(st, fh, protocol=4)
        os.replace(tmp, os.path.join(self.folder, state))
        write_json(self.pointer, dict(slot=slot, scene=scene, state=state, iter=st["iter"],
                                      fingerprint=self.fp, phase=st["case"].phase_done))
        scene_path, state = self.load()
        ya.load_scene(scene_path)
        test.restore_state(state)

    def clear(self):
        import shutil
        shutil.rmtree(self.folder, ignore_errors=True)


def lock_case(out):
    """Hold an exclusive lock on <out>/.lock for the life of the process, or None if taken.

    Two runs writing into one case folder would corrupt each other's checkpoints;
    the second one refuses to start instead.
    """
    import fcntl
    fh = open(os.path.join(out, ".lock"), "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        return None
    fh.seek(0)
    fh.truncate()
    fh.write(str(os.getpid()))
    fh.flush()
    return fh


def finished_summary(out):
    """The parsed summary.json of a finished (complete) run in <out>, else None."""
    path = os.path.join(out, "summary.json")
    try:
        with open(path) as fh:
            s = json.load(fh)
    except (OSError, ValueError):
        return None
    return s if isinstance(s, dict) and s.get("status") == "complete" else None


# dt / dt_critical above which a physics preset is refused: the stability tests
# (tests/test_stability.py, docs/stability.md) show 0.5 safe and 1.0 breaking links
SAFE_DT_FRACTION = 0.5
GUARDED_PRESETS = ("fast", "paper")


def unsafe_dt_message(preset):
    """The one-line refusal of a fast/paper run above the safe time step, or None."""
    dt = ct.time_step(preset)
    dtc, limiting = ct.critical_dt(preset)
    if preset.name in GUARDED_PRESETS and dt > SAFE_DT_FRACTION * dtc * (1 + 1e-9):
        return (f"dt={dt:.3g} s is {dt / dtc:.2f} x the critical step {dtc:.3g} s ({limiting}); preset "
                f"{preset.name} accepts at most {SAFE_DT_FRACTION} x critical (docs/stability.md); "
                f"pass --allow-unsafe-dt to run it anyway")
    return None


def estimate_only(args, preset):
    """--estimate: build the scene and print the time step and cost; the folder is not touched."""
    from yade_scripts.scene import BiaxialTest
    log = Logger(None)
    test = BiaxialTest(preset, args.delta, args.sigma3, n_bags=args.bags, seed=args.seed, log=log)
    test.build()
    dtc, limiting = ct.critical_dt(preset)
    steps_est, wall_est = estimate_cost(test, preset)
    log(f"preset {preset.name}: dt={test.state.dt:.3e} s (critical {dtc:.3e} s, limited by {limiting}); "
        f"estimated {steps_est:.3g} steps, {wall_est / 3600:.3g} h of wall time at one thread")
    return EXIT_OK


def run_case(args, preset):
    if getattr(args, "estimate", False):
        return estimate_only(args, preset)
    msg = unsafe_dt_message(preset)
    if msg and not getattr(args, "allow_unsafe_dt", False):
        print(f"biaxial.py: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    done = finished_summary(args.out)
    if done is not None and not getattr(args, "rerun", False):
        # the one identity the study runner and the donor search use (bagmodel.case_identity)
        why = stale_reason(done, case_key(args.delta, args.sigma3, args.bags, args.seed, preset.as_dict()), args.out)
        if why is None:
            print(f"biaxial.py: --out={args.out!r} already holds this case, complete "
                  f"(strength {done.get('strength_kPa')} kPa); nothing to do (--rerun runs it again)",
                  flush=True)
            return EXIT_OK
        print(f"biaxial.py: error: --out={args.out!r} holds a finished run of another case or other "
              f"settings ({why}); choose another --out, or pass --rerun to replace it", file=sys.stderr)
        return EXIT_BAD_INPUT
    lock = lock_case(args.out)
    if lock is None:
        print(f"biaxial.py: error: --out={args.out!r} is in use by another run of this case "
              f"(lock {os.path.join(args.out, '.lock')}); wait for it or stop it", file=sys.stderr)
        return EXIT_LOCKED
    args._lock = lock
    from yade_scripts.scene import BiaxialTest, BlowUp
    from bagmodel import yade_adapter as ya
    from yade import O

    out = args.out
    log = Logger(out)
    path = os.path.join(out, "summary.json")
    if os.path.exists(path):
        os.unlink(path)     # a rerun replaces the old result; never mix two runs
    every = args.checkpoint_records if getattr(args, "checkpoint_records", None) is not None \
        else preset.numerics.checkpoint_every_records
    ck = Checkpointer(out, fingerprint(args, preset), every, log)
    vtk = os.path.join(out, "vtk") if getattr(args, "vtk", False) else None
    test = BiaxialTest(preset, args.delta, args.sigma3, n_bags=args.bags, seed=args.seed, log=log,
                       vtk_dir=vtk)
    status, message, code = "complete", "", EXIT_OK
    t0 = time.time()
    wall_before = 0.0
    try:
        found = ck.load()
        if found:
            scene, state = found
            ya.load_scene(scene)
            test.restore_state(state)
            wall_before = state.get("wall_elapsed", 0.0)
            cs = test.state
            log(f"resumed from checkpoint at step {O.iter} (phase done: {cs.phase_done}, "
                f"shear {cs.shear_done}/{cs.shear_total} steps)")
        else:
            test.build()
            dtc, limiting = ct.critical_dt(preset)
            steps_est, wall_est = estimate_cost(test, preset)
            soft = "" if preset.preparation() is preset else \
                f" while prepared with soft contacts, {ct.time_step(preset):.3e} s once stiffened"
            log(f"preset {preset.name}: dt={test.state.dt:.3e} s{soft} (critical {dtc:.3e} s, limited by "
                f"{limiting}); estimated {steps_est:.3g} steps, {wall_est / 3600:.3g} h of wall time at one thread")
            test.grow()
            test.consolidate()
            test.stiffen()
            test.start_shear()
            test.state.phase_done = "consolidation"
            ck.save(test, time.time() - t0, force=True)
        test.shear(checkpoint=lambda: ck.save(test, wall_before + time.time() - t0))
        test.state.phase_done = "shear"
    except BlowUp as exc:
        status, message, code = "blowup", str(exc), EXIT_BLOWUP
        log(f"BLOW-UP: {exc}")
    wall = wall_before + time.time() - t0
    summary = summarise(test, preset, args, status, message, wall)
    summary["yade_version"] = ya.yade_version()
    summary["resumed"] = wall_before > 0
    write_outputs(test, out, summary)
    if status == "complete":
        ya.save_scene(os.path.join(out, "final.yade.gz"))   # open with `yade final.yade.gz` to inspect
        ck.clear()
    log(f"{status}: strength {summary.get('strength_kPa')} kPa ({summary.get('failure')}), "
        f"T_mid at failure {summary.get('T_mid_at_failure_N_per_m')} N/m, "
        f"sigma3 error max {summary.get('sigma3_error_max_pct')} %, wall {wall:.0f} s, "
        f"steps {O.iter}; outputs in {out}")
    return code


def summarise(test, preset, args, status, message, wall):
    from bagmodel import yade_adapter as ya
    from yade import O
    st = test.state
    R = {k: np.asarray(v, float) for k, v in st.records.items()}
    rev, dirty = code_revision(args)
    s = dict(delta_deg=args.delta, sigma3_kPa=args.sigma3, preset=preset.name, n_bags=args.bags,
             seed=args.seed, status=status, message=message, steps=int(O.iter),
             dt_s=st.dt, wall_s=wall, git_rev=rev, git_dirty=dirty, code_sha256=getattr(args, "_code_hash", None),
             checkpoint_records=int(args.checkpoint_records if getattr(args, "checkpoint_records", None) is not None
                                    else preset.numerics.checkpoint_every_records),
             threads=int(os.environ.get("OMP_NUM_THREADS", "1")),
             overrides=getattr(args, "overrides", {}), parameters=preset.as_dict(),
             phase_steps=st.phase_steps, growth_scale=st.growth_scale,
             phase_wall_s=st.phase_wall_s,
             phase_engine_ms_per_step={ph: {k: 1e3 * v / max(st.phase_steps.get(ph, 0), 1) for k, v in per.items()}
                                       for ph, per in st.phase_engine_s.items()},
             allow_unsafe_dt=bool(getattr(args, "allow_unsafe_dt", False)),
             bag_axial_stiffness_N_per_m=preset.bag.axial_stiffness_N_per_m,
             bag_tensile_strength_N_per_m=preset.bag.tensile_strength_N_per_m,
             bag_link_kn_N_per_m2=preset.bag.link_kn, bag_link_rest_length_m=preset.bag.link_rest_length_m,
             axial_strain_rate_per_s=preset.numerics.axial_strain_rate_per_s,
             specimen=preset.geometry.specimen,
             stop_rule=stop_rule.as_record(stop_rule.from_numerics(preset.numerics)),
             stopped_at_eps1=st.stopped_at_eps1)
    if st.built:
        L = st.layout
        col = ya.engine("collider")
        runs = st.__dict__.get("phase_collider_runs") or {}
        if col is not None:
            # how often the collider really collides (it is called every step, but sorts and
            # pairs only when a body has left its bounds, enlarged by the Verlet distance)
            s["collider"] = dict(verlet_dist_m=float(col.verletDist), full_runs=dict(runs),
                                 steps_per_full_run={ph: st.phase_steps.get(ph, 0) / n for ph, n in runs.items() if n})
        s["n_bodies"] = len(O.bodies)
        s["n_discs"] = len(st.disc_ids)
        s["n_fill_discs"] = len(st.fill_ids)
        s["n_bag_particles"] = sum(len(i) for i in st.bag_particle_ids)
        s["area_fraction_bag"] = L.area_fraction_bag
        s["area_fraction_fill"] = L.area_fraction_fill
        s["specimen_width_m"], s["specimen_height_m"] = L.width, L.height
        s["specimen_height_at_shear_m"] = st.h0
        # the box and the bags where the shear starts, after consolidation (the slip beyond the
        # box and the joints' persistence are judged from these, not from the layout)
        if getattr(st, "w0", None) is not None:
            s["specimen_width_at_shear_m"] = st.w0
        if getattr(st, "bag_centroids0", None):
            s["bag_centroids_at_shear_m"] = [list(map(float, c)) for c in st.bag_centroids0]
        ps = st.prepared_state
        # the bags' share of the specimen: as prepared (start of shear), else as laid out
        s["bag_area_fraction_of_specimen"] = (
            ps["bag_area_fraction_of_specimen"] if ps and ps.get("bag_area_fraction_of_specimen") is not None
            else L.bag_area_fraction_of_specimen)
        if ps:
            s["prepared"] = ps
            s["bag_area_fraction_after_preparation"] = ps["bag_area_fraction"]
            s["fill_area_fraction_after_consolidation"] = ps["fill_area_fraction"]
            s["T_start_of_shear_N_per_m"] = ps["T_start_N_per_m"]
            s["slack_link_fraction_start_of_shear"] = ps["slack_link_fraction"]
        s["fill_frictionless_stage"] = st.fill_state_frictionless
        if st.stiffening is not None:        # prepared soft, sheared at the test's contacts
            s["stiffening"] = st.stiffening
            s["prepared_soft"] = st.soft_prepared_state
        dtc, limiting = ct.critical_dt(preset)
        s["dt_critical_s"], s["dt_limited_by"] = dtc, limiting
        growth, consolidation = preset.preparation_budgets()
        s["preparation_budgets"] = dict(          # the file's budgets in physical time (Preset.budget_steps)
            counted_at_dt_s=preset.budget_dt_s, dt_s=ct.time_step(preset.preparation()),
            growth_steps=growth, consolidation_max_steps=consolidation)
        s["contact_pairs_used"] = ct.pair_table(preset.contacts, preset.geometry.thickness_m)
    if R["eps1"].size:
        f = failure_summary(R)                # the one failure rule, bagmodel/strength.py
        i_f = f.pop("failure_index")
        s.update(f)
        s["failure"] = f["failure"] if status == "complete" else "blowup"
        s.update(theory_inputs_at_failure(R, i_f, s["failure"], args.bags, preset, st.h0, args.delta,
                                          getattr(st, "bag_centroids0", None)))
        s["broken_links_final"] = int(R["broken_links"][-1])
        if "T_link_max_N_per_m" in R and R["T_link_max_N_per_m"].size:
            s["T_link_max_N_per_m"] = float(R["T_link_max_N_per_m"].max())
        if "slack_links" in R and s.get("n_bag_particles"):
            k2 = int(np.searchsorted(R["eps1"], 0.02))
            if k2 < R["eps1"].size:
                s["slack_link_fraction_at_eps1_2pct"] = float(R["slack_links"][k2]) / s["n_bag_particles"]
        s["eps1_final"] = R["eps1"][-1]
        s["inertial_number_max"] = R["inertial_number"].max()
        if args.sigma3 > 0:
            err = np.maximum(np.abs(R["sigma3_left_kPa"] - args.sigma3),
                             np.abs(R["sigma3_right_kPa"] - args.sigma3)) / args.sigma3 * 100
            s["sigma3_error_max_pct"] = err[1:].max() if err.size > 1 else err.max()
            s["sigma3_mean_error_max_pct"] = (np.abs(R["sigma3_kPa"] - args.sigma3) / args.sigma3 * 100)[1:].max() \
                if err.size > 1 else None
        else:
            s["sigma3_error_max_pct"] = None
        warnings = []
        if s["inertial_number"] is not None and s["inertial_number"] > 1e-3:
            warnings.append(f"inertial number {s['inertial_number']:.2g} > 1e-3: not quasi-static")
        dtc = s.get("dt_critical_s")
        if dtc and s["dt_s"] > 0.5 * dtc * (1 + 1e-9):
            warnings.append(f"dt = {s['dt_s'] / dtc:.2f} x critical: above the 0.5 the stability "
                            f"tests support (docs/stability.md)")
        if warnings:
            s["warnings"] = warnings
            s["warning"] = "; ".join(warnings)
    else:
        s.update(strength_kPa=None, eps1_at_failure=None, failure="blowup" if status != "complete" else None,
                 T_mid_at_failure_N_per_m=None, inertial_number=None, sigma3_error_max_pct=None)
    return s


def theory_inputs_at_failure(R, index, failure, n_bags, preset, h0, delta_deg, centroids0=None):
    """The summary's measured theory inputs at the failure record ``index`` (docs/design.md,
    "summary.json"): each bag's wrapped soil (principal stresses, direction, mobilised φ),
    the middle bag against Eq. (9), each interface's forces and slip, the governing mechanism,
    and the interface and soil–fabric friction the run used.  ``centroids0``: the bags'
    centroids at the start of shear (m), from which the joints' offsets are taken when given
    (bagmodel.interfaces.centroid_offsets), else the layout's."""
    out = {}
    g = preset.geometry
    ws = wrapped_soil_at(R, index, n_bags, g.bag_width_m, g.bag_height_m)
    if ws is not None:
        out["wrapped_soil_at_failure"] = ws["bags"]
        out["phi_mobilised_at_failure_deg"] = [b["phi_mobilised_deg"] for b in ws["bags"]]
        out["eq9_residual_at_failure"] = ws["eq9"]["relative_residual"]
        out["eq9_principal_angle_at_failure_deg"] = ws["eq9"]["principal_angle_deg"]
        out["eq9_at_failure"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in ws["eq9"].items()}
    if n_bags > 1 and series.interface_columns(0)[0] in R:
        offsets = interfaces.centroid_offsets(centroids0, interfaces.joint_offsets(
            delta_deg, n_bags, g.stack_columns, g.bag_width_m, g.bag_height_m,
            g.bag_particle_diameter_m))[:series.interface_count(R)]
        per, slips = [], []
        for j, (d0, (a, b, joint)) in enumerate(offsets):
            normal, shear, slip, fabric = (float(R[c][index]) for c in series.interface_columns(j))
            raw = R[series.interface_columns(j)[2]]
            # judged beyond the box's own homogeneous deformation (bagmodel.interfaces.box_slip)
            slips.append(interfaces.recorded_slip_beyond_box(R, j, d0, a, b, joint))
            per.append(dict(bags=[a, b], joint=joint, normal_kN_per_m=normal, shear_kN_per_m=shear, slip_m=slip,
                            mobilised_tau_over_sigma_n=shear / normal if normal > 0 else None,
                            fabric_share_of_normal=fabric / normal if normal > 0 else None,
                            slip_rate_per_m_shortening=interfaces.slip_rate(R["eps1"], raw, index, h0),
                            slip_rate_beyond_box_per_m_shortening=interfaces.slip_rate(R["eps1"], slips[-1], index, h0)))
        out["interfaces_at_failure"] = per
        out["governing_mechanism"] = interfaces.governing_mechanism(failure, R["eps1"], slips, index, h0)
        out["failure_path"] = interfaces.failure_path(
            [p["joint"] for p in per], [p["slip_rate_beyond_box_per_m_shortening"] for p in per])
    elif failure == "bag_break":
        out["governing_mechanism"] = "bag_break"
    c = preset.contacts
    out["soil_fabric_mu"] = c.particle_bag.mu
    interface = getattr(c, "bag_interface", None)
    out["interface_mu"] = interface.mu if interface is not None else c.bag_bag.mu
    return out


def write_outputs(test, out, summary):
    """series.csv, profiles.csv, contacts_final.npz and summary.json (last) into ``out``."""
    st = test.state
    if st.records["step"]:
        write_csv(os.path.join(out, "series.csv"), st.records)
    if st.profiles:
        cols = {k: [] for k in ("eps1_target", "eps1", "bag", "link", "s_m", "x_m", "y_m",
                                "T_N_per_m", "intact")}
        for pr in st.profiles:
            for k in np.unique(pr["bag"]):
                m = pr["bag"] == k
                mid = pr["mid"][m]
                seg = np.hypot(*np.diff(mid, axis=0).T)
                sc = np.concatenate([[0.0], np.cumsum(seg)])
                for j in range(m.sum()):
                    cols["eps1_target"].append(pr["eps1_target"])
                    cols["eps1"].append(pr["eps1"])
                    cols["bag"].append(int(k))
                    cols["link"].append(j)
                    cols["s_m"].append(sc[j])
                    cols["x_m"].append(mid[j, 0])
                    cols["y_m"].append(mid[j, 1])
                    cols["T_N_per_m"].append(pr["tension"][m][j])
                    cols["intact"].append(int(pr["intact"][m][j]))
        write_csv(os.path.join(out, "profiles.csv"), cols)
    if st.built:
        try:
            snap = test.contact_snapshot()
            tmp = os.path.join(out, ".tmp-contacts_final.npz")
            walls = snap.pop("walls")
            np.savez_compressed(tmp, wall_names=np.array(list(walls)), wall_ids=np.array(list(walls.values())),
                                **snap)
            os.replace(tmp, os.path.join(out, "contacts_final.npz"))
        except Exception as exc:  # the snapshot is a by-product; never lose the summary for it
            summary["snapshot_error"] = str(exc)
    write_json(os.path.join(out, "summary.json"), summary)
