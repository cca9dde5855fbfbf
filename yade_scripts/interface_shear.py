"""The interface shear test: two soilbags, one sliding over the other, under a normal stress.

    yade -n -x yade_scripts/interface_shear.py --sigma-n 100 --preset fast --seed 1 \\
        --out results/fast/interface_s100_seed1
    yade -n -x yade_scripts/interface_shear.py --help

The interface's own friction angle φ_i, measured in the same DEM as the biaxial runs, as the
calibration measures the fill's φ (bagmodel/interface_shear.py states what is measured).
The scene is the biaxial scene's (yade_scripts/scene.py, BiaxialTest) with two bags, no fill
and no side walls, so the bags are made exactly as in every run (the preset's discs, bag
particles, links, Table 1 contacts and the pair values of ``--set contacts.<pair>.<key>``):

1. **Bags filled** in their fixed outlines (PreparePhase.grow), released, seated between the
   top and bottom walls (friction on).
2. **The shear box.** Four short side walls (the wall material: frictionless on the fabric,
   Table 1's bag–wall μ = 0) go up against the bags' ends: a lower frame from the bottom
   wall to H/4 below the interface, an upper frame from H/4 above it past the top wall
   (frame_boxes).  The top wall is held by the PI wall servo at σn over the bag width B;
   frictionless until the wall stress is within stress_tol of σn and the unbalanced force
   below unbalanced_tol (at most half of consolidation_max_steps), then friction restored
   until both hold again.
3. **Shear.** The upper frame moves along +x at bagmodel.interface_shear.shear_speed
   (ramped over the first 2 % of the travel) to target_displacement (0.1 B); the lower frame
   and the bottom wall stay.  Every record_every steps a record: the interface's normal and
   shear force, its fabric-on-fabric part and the slip of the two bags' centroids
   (ShearPhase.wrapped_soil_row, the biaxial runs' interface columns), the x force of the
   upper frame on its bag (the push) and of the lower frame on its bag (the hold), σn on the
   top wall, link tension, unbalanced force, inertial number; each a mean of
   SAMPLES_PER_RECORD snapshots over the interval.  In quasi-static sliding the push, the
   hold and the interface shear are one force (tests/test_interface_shear.py).  The shear
   force is the resistance: positive against the drive.  Local damping is the preset's
   shear_local_damping (0), as in the biaxial shear: a damping force would take part of the
   drive off the interface.

Outputs in --out: series.csv (bagmodel.interface_shear.COLUMNS), summary.json (φ_i peak and
sliding, the fabric share of the normal force, the state after preparation, provenance), run.log.
Exit status: as yade_scripts/one_run.py (0 complete or nothing to do, 2 bad input, 3 blow-up).
"""
import math
import os
import sys
import time

_here = __file__ if __file__.endswith(".py") else sys.argv[0]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(_here)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

from bagmodel import case_identity as ci  # noqa: E402
from bagmodel import interface_shear as ish  # noqa: E402
from bagmodel.cli import OneLineParser, argument_type  # noqa: E402
from bagmodel.control import ramp_velocity  # noqa: E402
from yade_scripts.one_run import (EXIT_BLOWUP, EXIT_OK, add_run_options, add_warnings,  # noqa: E402
                                  claim_folder, make_out, parse_run,
                                  run_main, unsafe_dt_refused)

KIND = "interface_shear"
PROG = "interface_shear.py"
SIGMA_N_RANGE_KPA = (0.0, 1000.0)        # (open, closed]
SAMPLES_PER_RECORD = 5                   # snapshots of the interface forces averaged per record
RAMP_FRACTION = 0.02                     # of the travel: the driven row's speed ramps up over it
SKIP_RECORDS = 3                         # records at the start of shear left out of sigma_n_error_max_pct
SOURCES = ("bagmodel/contacts.py", "bagmodel/geometry.py", "bagmodel/parameters.py", "bagmodel/presets.toml",
           "bagmodel/links.py", "bagmodel/interfaces.py", "bagmodel/interface_shear.py", "bagmodel/strength.py",
           "bagmodel/yade_adapter.py", "yade_scripts/build.py", "yade_scripts/prepare.py", "yade_scripts/shear.py",
           "yade_scripts/scene.py", "yade_scripts/interface_shear.py")


def make_parser():
    lo, hi = SIGMA_N_RANGE_KPA
    ap = OneLineParser(prog="yade -n -x yade_scripts/interface_shear.py", error_prefix=f"{PROG}: error: ",
                       description="Interface shear test of two soilbags: the interface's friction angle phi_i.",
                       epilog="exit status: 0 complete or nothing to do; 1 unexpected error (traceback); "
                              "2 bad input (one line) or --out holding another finished run; 3 blow-up "
                              "(partial outputs kept); 4 another run holds --out")
    ap.add_argument("--sigma-n", dest="sigma_n", required=True,
                    type=argument_type(ci.number, "--sigma-n", lo=lo, hi=hi, lo_open=True),
                    help=f"normal stress on the interface, kPa in ({lo:g}, {hi:g}]")
    add_run_options(ap, out_help="output folder (default results/<preset>/interface_s<σn>_seed<N>)",
                    set_help="override one key of the preset (as biaxial.py --set), e.g. "
                             "contacts.bag_interface.mu=0.5; recorded in summary.json")
    return ap


def parse(argv):
    ap = make_parser()
    args, preset = parse_run(ap, argv)
    make_out(ap, args, ish.folder_name(args.sigma_n, args.seed))
    return args, preset


def identity(args, preset):
    """What a finished run must record to be this run (summary.json keys)."""
    import json
    from bagmodel.records import _clean
    return dict(kind=KIND, sigma_n_kPa=float(args.sigma_n), preset=preset.name, seed=int(args.seed),
                parameters=json.loads(json.dumps(_clean(preset.as_dict()), sort_keys=True)))


class NormalLoad:
    """The top-wall servo at σn, and the upper frame driven along x (ramped to ``speed``),
    in the scene's Python-engine turn of the top-wall driver ("top_wall")."""

    def __init__(self, servo, frame_states, ramp_steps):
        self.servo = servo
        self.frame = frame_states
        self.speed = 0.0
        self.ramp_steps = max(int(ramp_steps), 1)
        self.steps = 0

    def step(self):
        self.servo.step()
        if self.speed:
            self.steps += 1
            vx = ramp_velocity(self.speed, self.steps, self.ramp_steps)
            for s in self.frame:
                s.vel = (vx, 0.0, 0.0)


def frame_boxes(lower_xy, upper_xy, radius, bottom_y, top_y, thickness, wall_thickness, gap):
    """The shear box: {name: (centre, half extents)} of four side walls, a lower frame
    holding the lower bag's two ends and an upper frame holding the upper bag's, their inner
    faces touching the outermost bag particles.  The lower frame reaches from the bottom
    wall to ``gap`` below the interface (midway between the lower bag's top and the upper
    bag's bottom), the upper frame from ``gap`` above it to beyond the top wall.  Positions
    in m; ``*_xy``: (n, 2) bag-particle centres of each bag."""
    y_i = 0.5 * (lower_xy[:, 1].max() + upper_xy[:, 1].min())
    half_w = 0.5 * wall_thickness
    out = {}
    for name, xy, y0, y1 in (("lower", lower_xy, bottom_y - wall_thickness, y_i - gap),
                             ("upper", upper_xy, y_i + gap, top_y + 4 * gap)):
        hy = 0.5 * (y1 - y0)
        yc = 0.5 * (y0 + y1)
        out[f"{name}_left"] = ((xy[:, 0].min() - radius - half_w, yc, 0.0), (half_w, hy, thickness))
        out[f"{name}_right"] = ((xy[:, 0].max() + radius + half_w, yc, 0.0), (half_w, hy, thickness))
    return out, y_i


def make_test(preset, sigma_n_kPa, seed, log):
    """The interface shear scene: a BiaxialTest of two bags, unconfined (no fill, no side
    walls), with the shear box and the methods of this test."""
    from yade_scripts.build import WALL_THICKNESS
    from yade_scripts.scene import BiaxialTest

    class InterfaceShear(BiaxialTest):
        def __init__(self):
            super().__init__(preset, 0.0, 0.0, n_bags=2, seed=seed, log=log)
            self.sigma_n = 1e3 * float(sigma_n_kPa)
            self.rec = {c: [] for c in ish.COLUMNS}
            self.info = {}

        def prepare(self):
            """Fill and seat the bags, put up the shear box, load the interface to σn."""
            from bagmodel import contacts as ct
            from bagmodel import yade_adapter as ya
            from yade import O, utils
            g, num = self.p.geometry, self.p.numerics
            self.build()
            self.grow()
            self.consolidate()                 # releases the bags and seats them (friction on)
            st = self.state
            L = st.layout
            rb = L.bag_particle_radius
            t = g.thickness_m
            lower, upper = sorted(range(2), key=lambda k: L.bags[k].centre[1])
            self.lower, self.upper = lower, upper
            w = st.walls
            boxes, y_i = frame_boxes(ya.positions_xy(st.bag_particle_ids[lower]),
                                     ya.positions_xy(st.bag_particle_ids[upper]), rb,
                                     self.wall_pos("bottom")[1] + WALL_THICKNESS / 2,
                                     self.wall_pos("top")[1] - WALL_THICKNESS / 2, t, WALL_THICKNESS,
                                     gap=0.25 * g.bag_height_m)
            self.frame = {name: ya.add_box(c, e, st.mats["wall"]) for name, (c, e) in boxes.items()}
            ya.engine("collider").doSort = True
            self.width = g.bag_width_m
            servo = ya.WallServo({"top": (w["top"], 1, 1)}, goal_Pa=self.sigma_n,
                                 tau_steps=num.servo_tau_steps, max_vel=num.servo_max_vel_m_per_s,
                                 length_of=lambda n: self.width, thickness=t,
                                 kn_min=ct.wall_kn_min(self.p.contacts, t))
            v = ish.shear_speed(num.axial_strain_rate_per_s, g.bag_height_m)
            travel = ish.target_displacement(g.bag_width_m)
            self.speed, self.travel = v, travel
            self.shear_steps = int(math.ceil(travel / v / st.dt))
            self.load = NormalLoad(servo, [O.bodies[self.frame[n]].state for n in ("upper_left", "upper_right")],
                                   ramp_steps=RAMP_FRACTION * self.shear_steps)
            ya.register("top_wall", self.load)
            self.set_friction(False)
            chunk, budget, done, friction_on = 500, self.p.preparation_budgets()[1], 0, False
            while True:
                self.run(chunk, "consolidation")
                done += chunk
                err = abs(self.wall_stress() - self.sigma_n) / self.sigma_n
                unb = utils.unbalancedForce()
                self.check_sane("consolidation")
                if err < num.stress_tol and (unb < num.unbalanced_tol or (not friction_on and done >= budget // 2)):
                    if friction_on:
                        break
                    self.set_friction(True)
                    friction_on = True
                    self.log(f"loaded (frictionless) to sigma_n after {done} steps: error {err:.3%}, "
                             f"unbalanced {unb:.3g}; friction restored")
                    continue
                if done >= budget:
                    if not friction_on:
                        self.set_friction(True)
                    self.log(f"warning: loading stopped at {done} steps with sigma_n error {err:.2%}, unbalanced "
                             f"{unb:.3g} (targets {num.stress_tol:.2%}, {num.unbalanced_tol})")
                    break
            self.info.update(load_steps=done, load_sigma_n_error=err, load_unbalanced=unb,
                             load_converged=bool(err < num.stress_tol and unb < num.unbalanced_tol),
                             prepared=self.preparation_state(), interface_y_m=y_i,
                             frame_gap_m=0.25 * g.bag_height_m, shear_speed_m_per_s=v,
                             target_displacement_m=travel, shear_steps=self.shear_steps, dt_s=st.dt,
                             n_bodies=len(O.bodies), n_discs=len(st.disc_ids),
                             n_bag_particles=sum(len(i) for i in st.bag_particle_ids),
                             contact_pairs_used=ct.pair_table(self.p.contacts, t))
            self.log(f"interface loaded: sigma_n {self.wall_stress() / 1e3:.2f} kPa (goal {self.sigma_n / 1e3:g}) after "
                     f"{done} steps, unbalanced {unb:.3g}; shear at {v:.4g} m/s to {travel * 1e3:.1f} mm "
                     f"({self.shear_steps} steps)")

        def wall_stress(self):
            """σn on the top wall (Pa): its force over B t."""
            return self.load.servo.stress("top")

        def frame_forces(self):
            """(upper, lower) x forces of the two frames on their bags, per metre of thickness
            (N/m): the upper frame's push along the drive, the lower frame's hold against it."""
            from yade import O
            t = self.p.geometry.thickness_m
            up = -sum(O.forces.f(self.frame[n])[0] for n in ("upper_left", "upper_right")) / t
            low = sum(O.forces.f(self.frame[n])[0] for n in ("lower_left", "lower_right")) / t
            return up, low

        def shear(self):
            """Drive the upper frame at the shear speed and record."""
            from bagmodel import yade_adapter as ya
            from yade import O, utils
            st = self.state
            st.bag_centroids0 = [ya.positions_xy(ids).mean(axis=0) for ids in st.bag_particle_ids]
            x0 = O.bodies[self.frame["upper_left"]].state.pos[0]
            self.newton.damping = self.p.numerics.shear_local_damping     # as the biaxial shear
            self.links.new_breaks = 0
            self.links.take_mean_tension()
            self.load.speed = self.speed
            every = self.p.numerics.record_every
            sub = max(every // SAMPLES_PER_RECORD, 1)
            t = self.p.geometry.thickness_m
            rho = self.p.contacts.density_kg_per_m3
            d50 = float(np.median(st.disc_radius)) * 2.0
            rate = self.speed / (2.0 * self.p.geometry.bag_height_m)
            j = min(self.lower, self.upper)
            done = 0
            last_progress = time.time()
            while done < self.shear_steps:
                n = min(every, self.shear_steps - done)
                samples, sigma_wall, frames = [], [], []
                k = 0
                while k < n:
                    m = min(sub, n - k)
                    self.run(m, "shear")
                    k += m
                    samples.append(self.wrapped_soil_row())
                    sigma_wall.append(self.wall_stress())
                    frames.append(self.frame_forces())
                done += n
                self.check_sane("shear")
                mean = {key: float(np.mean([s[key] for s in samples])) for key in samples[0]}
                normal = mean[f"interface_normal_kN_per_m_{j}"]
                # the resistance: the lower bag's pull on the upper against the drive (+x)
                shear = -mean[f"interface_shear_kN_per_m_{j}"]
                push, hold = np.mean(frames, axis=0) / 1e3
                disp = float(O.bodies[self.frame["upper_left"]].state.pos[0] - x0)
                sig = float(np.mean(sigma_wall))
                row = dict(step=O.iter, time_s=O.time, displacement_m=disp,
                           slip_m=mean[f"interface_slip_m_{j}"], normal_kN_per_m=normal, shear_kN_per_m=shear,
                           normal_fabric_kN_per_m=mean[f"interface_normal_fabric_kN_per_m_{j}"],
                           tau_over_sigma_n=(shear / normal) if normal > 0 else float("nan"),
                           sigma_n_kPa=normal / self.width, sigma_n_wall_kPa=sig / 1e3,
                           push_kN_per_m=float(push), hold_kN_per_m=float(hold),
                           T_mean_N_per_m=float(np.mean(self.links.take_mean_tension())) / t,
                           broken_links=self.links.broken(), unbalanced_force=utils.unbalancedForce(),
                           inertial_number=rate * d50 * math.sqrt(rho / max(sig, 1.0)))
                for key, v in row.items():
                    self.rec[key].append(v)
                if time.time() - last_progress > self.p.numerics.progress_s:
                    last_progress = time.time()
                    self.log(f"progress: displacement {disp * 1e3:.2f} mm tau/sigma_n {row['tau_over_sigma_n']:.3f} "
                             f"sigma_n {row['sigma_n_kPa']:.1f} kPa push {push:.2f} kN/m")

    return InterfaceShear()


def summarise(test, preset, args, status, message, wall):
    from bagmodel import yade_adapter as ya
    from bagmodel.records import git_revision
    from yade import O
    R = {k: np.asarray(v, float) for k, v in test.rec.items()}
    rev, dirty = getattr(args, "git", None) or git_revision()
    s = dict(identity(args, preset), status=status, message=message, overrides=args.overrides,
             steps=int(O.iter), phase_steps=test.state.phase_steps, phase_wall_s=test.state.phase_wall_s,
             wall_s=wall, git_rev=rev, git_dirty=dirty, yade_version=ya.yade_version(),
             code_sha256=getattr(args, "code_sha256", None), threads=int(os.environ.get("OMP_NUM_THREADS", "1")),
             record_every=preset.numerics.record_every, bag_width_m=preset.geometry.bag_width_m,
             sliding_window=ish.SLIDING_WINDOW, peak_window_fraction_of_B=ish.PEAK_WINDOW_FRACTION)
    s.update(test.info)
    if R["step"].size:
        try:
            s.update(ish.friction_angles(R["slip_m"], R["shear_kN_per_m"], R["normal_kN_per_m"],
                                         preset.geometry.bag_width_m, R["displacement_m"]))
        except ValueError as exc:
            s["friction_angles_error"] = str(exc)
        late = R["displacement_m"] >= (1 - ish.SLIDING_WINDOW) * R["displacement_m"].max()
        n = R["normal_kN_per_m"][late]
        s["fabric_share_of_normal_sliding"] = float(R["normal_fabric_kN_per_m"][late].sum() / n.sum()) \
            if n.sum() > 0 else None
        sh = R["shear_kN_per_m"][late].sum()
        s["push_over_shear_sliding"] = float(R["push_kN_per_m"][late].sum() / sh) if sh != 0 else None
        s["hold_over_shear_sliding"] = float(R["hold_kN_per_m"][late].sum() / sh) if sh != 0 else None
        wall_n = R["sigma_n_wall_kPa"][late].mean()
        s["normal_over_wall_sliding"] = float(R["sigma_n_kPa"][late].mean() / wall_n) if wall_n > 0 else None
        s["sigma_n_sliding_kPa"] = float(R["sigma_n_kPa"][late].mean())
        e = np.abs(R["sigma_n_wall_kPa"][SKIP_RECORDS:] - args.sigma_n) / args.sigma_n * 100
        s["sigma_n_error_max_pct"] = float(e.max()) if e.size else None
        s["inertial_number"] = float(R["inertial_number"].max())
        s["displacement_final_m"] = float(R["displacement_m"][-1])
        s["broken_links_final"] = int(R["broken_links"][-1])
        add_warnings(s, s["inertial_number"],
                     [f"{s['broken_links_final']} links broke: a bag opened" if s["broken_links_final"] else ""])
    if status != "complete":
        s["failure"] = "blowup"
    return s


def run_interface_shear(args, preset):
    from bagmodel.records import code_hash, git_revision, write_csv, write_json
    from yade_scripts.checks import BlowUp
    from yade_scripts.run_case import Logger
    refused = unsafe_dt_refused(PROG, preset, args.allow_unsafe_dt)
    if refused is not None:
        return refused
    code, lock = claim_folder(PROG, args.out, identity(args, preset), args.rerun,
                              lambda done: f"phi_i peak {done.get('phi_i_peak_deg')} deg",
                              ("summary.json", "series.csv"))
    if lock is None:
        return code
    out = args.out
    log = Logger(out)
    args.code_sha256 = code_hash(sources=SOURCES)
    args.git = git_revision()
    test = make_test(preset, args.sigma_n, args.seed, log)
    status, message, code = "complete", "", EXIT_OK
    t0 = time.time()
    try:
        test.prepare()
        test.shear()
    except BlowUp as exc:
        status, message, code = "blowup", str(exc), EXIT_BLOWUP
        log(f"BLOW-UP: {exc}")
    wall = time.time() - t0
    summary = summarise(test, preset, args, status, message, wall)
    if test.rec["step"]:
        write_csv(os.path.join(out, "series.csv"), {k: test.rec[k] for k in ish.COLUMNS})
    write_json(os.path.join(out, "summary.json"), summary)
    log(f"{status}: phi_i peak {summary.get('phi_i_peak_deg')} deg, sliding {summary.get('phi_i_sliding_deg')} deg "
        f"at sigma_n {summary.get('sigma_n_sliding_kPa')} kPa; fabric share of N "
        f"{summary.get('fabric_share_of_normal_sliding')}; wall {wall:.0f} s; outputs in {out}")
    return code


def main(argv):
    run_main(parse, run_interface_shear, argv)


if __name__ == "__main__":
    main(sys.argv[1:])
