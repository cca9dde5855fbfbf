"""The fill's friction angle without walls: a periodic 2D biaxial test (one run).

    yade -n -x yade_scripts/periodic.py --sigma3 100 --preset fast --seed 1 --out results/fast/periodic_s100_seed1
    yade -n -x yade_scripts/periodic.py --help

The same discs as the unbagged calibration box (the preset's size distribution and
coarsening; the same seed draws the same diameters, bagmodel.periodic.fill_diameters),
made 2D the same way (YADE spheres with blockedDOFs 'zXY' and the mass and inertia of a
disc of thickness t, bagmodel.yade_adapter.add_disc), with the same Table 1
particle–particle contact (bagmodel.yade_adapter.make_materials: ViscElMat, the pair YADE
builds is bagmodel.contacts.pair_table's particle_particle), the same time step
(bagmodel.contacts.time_step) and the same local damping in each phase, but no walls:
a periodic cell held by YADE's PeriTriaxController.

1. **Loose packing**: the box's number of discs (bagmodel.periodic.calibration_disc_count,
   or --discs) placed by periodic RSA in a square cell at the area fraction the box's fill
   starts at (growth_start² × fill_area_fraction = 0.51).
2. **Isotropic compaction to σ3**, both in-plane axes stress-controlled (stressMask 0b011),
   z untouched (strain goal 0, maxStrainRate 0), as the box is consolidated: frictionless
   until the interval-mean stresses are within stress_tol of σ3 and the unbalanced force
   below unbalanced_tol (at most half of consolidation_max_steps), then friction restored
   (material and existing contacts) until both hold again.
3. **Biaxial shear**: σ_xx = σ3 held (stress), ε_yy compressive (strain) at the preset's
   axial_strain_rate_per_s of engineering strain (the box's top wall speed ε̇ h0: the
   cell's strain-rate cap is reset to ε̇ h0/h at every record) up to eps1_max.

Records every record_every steps (interval means of the stresses, every step): series.csv
(bagmodel.periodic.COLUMNS), then summary.json with the peak φ (the project's failure rule
on the deviator, bagmodel.strength) and the critical-state φ (the last
bagmodel.periodic.CRITICAL_WINDOW of ε_yy), and contacts_final.npz (the contacts at the end
with YADE's raw stress beside, for the stress-unit check).  Stresses are per metre of
thickness: YADE's cell stress × (−L_z/t) (bagmodel.periodic, module docstring).

Exit status: 0 complete (or the folder already holds this run), 1 unexpected error, 2 bad
input (one line), 3 blow-up (partial outputs kept), 4 --out locked by another run.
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
from bagmodel import periodic as pr  # noqa: E402
from bagmodel.cli import OneLineParser, argument_type  # noqa: E402
from yade_scripts.one_run import (EXIT_BLOWUP, EXIT_OK, add_run_options, add_warnings,  # noqa: E402
                                  claim_folder, make_out, parse_run,
                                  run_main, unsafe_dt_refused)

KIND = "periodic"
MIN_DISCS = 16
# the lateral (stress-controlled) axis's strain-rate cap in shear, as a multiple of the axial
# rate (the isotropic compaction's cap: PeriodicBiaxial.compaction_rate)
LATERAL_RATE_FACTOR = 10.0
# In shear σ_xx is held by a dynamic cell (dynCell: the cell's strain rate integrates
# (goal − σ_xx)/mass, no standing error while the cell widens at a steady rate) with the mass
# that gives it a period of CELL_PERIOD_STEPS steps on the packing's affine stiffness at the
# start of shear (stable below ~π steps; the stiffness only falls in shear) and growDamping 0.
# Measured in tiny at σ3 = 100 kPa (records after the third): the stiffness-based control
# (dynCell False, a proportional control of the cell's strain rate) sat 13 % above σ3, since
# widening at ~2.5/s needs a standing error; dynCell with a 150-, 50-, 20-step period:
# up to 104 %, 10 %, 2.8 % off; Cundall's growDamping 0.25 biases σ_xx by +0.7 to +1.2 %
# (its damping is sign-dependent while the cell widens steadily); period 10, growDamping 0:
# mean 100.000 kPa, std 0.08 kPa, largest 0.17 %.
CELL_PERIOD_STEPS = 10
# The compaction starts with the stiffness-based control (a gas has no stiffness to set a
# mass by) and, once the stresses are first within stress_tol of σ3, goes on with a dynamic
# cell of period COMPACTION_CELL_PERIOD_STEPS and YADE's default growDamping 0.25.  The
# stiffness-based control changes the cell's strain rate every step by the stress noise,
# and YADE hands each change to every particle (Cell.homoDeform: Δv = Δ∇v x): measured in
# fast at σ3 = 100 kPa, seed 1, it kept the unbalanced force at 0.10 through 86 000 steps
# (target 0.02), and so did a dynamic cell of period 10 (0.13-0.2); with period 100 the
# frictionless packing went on densifying and, friction restored, the unbalanced force fell
# to 0.002 within 500 steps.  (No steady motion here, so growDamping's bias does not arise.)
COMPACTION_CELL_PERIOD_STEPS = 100
COMPACTION_GROW_DAMPING = 0.25
CHUNK = 500                  # steps per equilibrium check of the compaction (as the box's consolidation)
SKIP_RECORDS = 3             # records at the start of shear left out of sigma3_error_max_pct
# the files that decide a periodic run's mechanics (summary's code_sha256)
SOURCES = ("bagmodel/contacts.py", "bagmodel/geometry.py", "bagmodel/parameters.py", "bagmodel/presets.toml",
           "bagmodel/periodic.py", "bagmodel/strength.py", "bagmodel/yade_adapter.py", "yade_scripts/periodic.py")


def folder_name(sigma3, seed):
    """periodic_s<σ3>_seed<N> (σ3 in kPa, written as bagmodel.cases writes numbers)."""
    from bagmodel.cases import _num
    return f"periodic_s{_num(sigma3)}_seed{int(seed)}"


def make_parser():
    ap = OneLineParser(prog="yade -n -x yade_scripts/periodic.py", error_prefix="periodic.py: error: ",
                       description="Periodic 2D biaxial test of the fill (no walls): its peak and "
                                   "critical-state friction angle.",
                       epilog="exit status: 0 complete or nothing to do; 1 unexpected error (traceback); "
                              "2 bad input (one line) or --out holding another finished run; 3 blow-up "
                              "(partial outputs kept); 4 another run holds --out")
    s_lo, s_hi = ci.SIGMA3_RANGE_KPA
    ap.add_argument("--sigma3", type=argument_type(ci.number, "--sigma3", lo=s_lo, hi=s_hi, lo_open=True),
                    required=True, help=f"confining stress σ3 = σ_xx, kPa in ({s_lo:g}, {s_hi:g}]")
    ap.add_argument("--discs", type=argument_type(ci.integer, "--discs", lo=MIN_DISCS), default=None,
                    help="number of discs (default: the calibration box's count for the preset, "
                         "about 1500 in fast)")
    ap.add_argument("--cell-period", dest="cell_period", default=CELL_PERIOD_STEPS,
                    type=argument_type(ci.integer, "--cell-period", lo=4),
                    help=f"the dynamic cell's period in shear, steps (default {CELL_PERIOD_STEPS}); a larger one "
                         f"is a heavier cell, slower to hold sigma_xx (a check that phi does not depend on it)")
    add_run_options(ap, out_help="output folder (default results/<preset>/periodic_s<σ3>_seed<N>)",
                    set_help="override one key of the preset (as biaxial.py --set); recorded in summary.json")
    return ap


def parse(argv):
    ap = make_parser()
    args, preset = parse_run(ap, argv)
    g = preset.geometry
    n = args.discs if args.discs is not None else pr.calibration_disc_count(g)
    # the sheared cell must stay wider than the periodic collider's 2.1 x the largest Aabb
    from bagmodel.geometry import expected_disc_area
    dense = math.sqrt(n * expected_disc_area(g.d_min, g.d_max, g.size_exponent) / 0.9)
    if dense * (1.0 - preset.numerics.eps1_max) < 2.5 * 1.125 * g.d_max:
        ap.error(f"--discs={n} is too few: the cell (about {dense:.3g} m) would be narrower than the periodic "
                 f"collider's 2.1 x the largest disc's Aabb (d_max = {g.d_max:g} m); use more discs")
    args.n_discs = n
    make_out(ap, args, folder_name(args.sigma3, args.seed))
    return args, preset


def identity(args, preset):
    """What a finished run must record to be this run (summary.json keys)."""
    from bagmodel.records import _clean
    import json
    return dict(kind=KIND, sigma3_kPa=float(args.sigma3), preset=preset.name, seed=int(args.seed),
                n_discs=int(args.n_discs), cell_period_steps=int(args.cell_period),
                parameters=json.loads(json.dumps(_clean(preset.as_dict()), sort_keys=True)))


class Meter:
    """Interval means of the cell stress: every step it adds PeriTriaxController's stress
    tensor (YADE units, computed from this step's contacts: globUpdate = 1)."""

    def __init__(self, triax):
        self.triax = triax
        self.reset()

    def reset(self):
        self.sum = np.zeros(3)
        self.n = 0

    def step(self):
        s = self.triax.stressTensor
        self.sum += (s[0, 0], s[1, 1], s[0, 1])
        self.n += 1

    def take_mean(self):
        """Mean (σ_xx, σ_yy, σ_xy) in YADE units since the last call (then reset)."""
        if self.n == 0:
            s = self.triax.stressTensor
            m = np.array([s[0, 0], s[1, 1], s[0, 1]])
        else:
            m = self.sum / self.n
        self.reset()
        return m


class BlowUp(RuntimeError):
    pass


class PeriodicBiaxial:
    """One periodic biaxial test: build, compact, shear, records (SI units; stresses in the
    records in kPa per metre of thickness, compression positive)."""

    def __init__(self, preset, sigma3_kPa, seed, n_discs, log=print, cell_period=None):
        self.p = preset
        self.cell_period = CELL_PERIOD_STEPS if cell_period is None else int(cell_period)
        self.sigma3_kPa = float(sigma3_kPa)
        self.sigma3 = 1e3 * self.sigma3_kPa
        self.seed = int(seed)
        self.n_discs = int(n_discs)
        self.log = log
        self.records = {c: [] for c in pr.COLUMNS}
        self.phase_steps, self.phase_wall_s = {}, {}
        self.info = {}

    # ---------------------------------------------------------------- build
    def build(self):
        from bagmodel import contacts as ct
        from bagmodel import yade_adapter as ya
        from yade import O, Vector3, Matrix3
        from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                                  Ig2_Sphere_Sphere_ScGeom, Ip2_ViscElMat_ViscElMat_ViscElPhys,
                                  Law2_ScGeom_ViscElPhys_Basic, PeriTriaxController, NewtonIntegrator, PyRunner)
        p, g = self.p, self.p.geometry
        O.reset()
        self.t = g.thickness_m
        self.rho = p.contacts.density_kg_per_m3
        self.dt = ct.time_step(p)
        rng = np.random.default_rng(self.seed)
        d = pr.fill_diameters(g, self.n_discs, rng)
        loose = g.growth_start ** 2 * g.fill_area_fraction
        side = pr.loose_side(d / 2, loose)
        xy, r = pr.periodic_rsa(d / 2, side, rng)
        self.Lz = pr.cell_depth(g.d_max)
        self.radii = r
        self.d50 = float(np.median(d))
        O.periodic = True
        O.cell.hSize = Matrix3(side, 0, 0, 0, side, 0, 0, 0, self.Lz)
        self.mats = ya.make_materials(p)
        self.mat = O.materials[self.mats["particle"]]
        self.ids = []
        for (x, y), rad in zip(xy, r):
            i = ya.add_disc(x, y, rad, self.mats["particle"], self.rho, self.t)
            O.bodies[i].state.pos = Vector3(x, y, 0.5 * self.Lz)
            self.ids.append(i)
        self.triax = PeriTriaxController(
            label="triax", dynCell=False, globUpdate=1, stressMask=0b011,
            goal=(self.goal(), self.goal(), 0.0),
            maxStrainRate=(self.compaction_rate(), self.compaction_rate(), 0.0),
            maxUnbalanced=p.numerics.unbalanced_tol, relStressTol=p.numerics.stress_tol, doneHook="")
        self.meter = Meter(self.triax)
        ya.register("periodic_meter", self.meter)
        self.newton = NewtonIntegrator(damping=p.numerics.prep_local_damping, gravity=(0, 0, 0), label="newton")
        O.engines = [
            ForceResetter(),
            InsertionSortCollider([Bo1_Sphere_Aabb()], label="collider"),
            InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                            [Law2_ScGeom_ViscElPhys_Basic()]),
            self.triax,
            PyRunner(command="_soilbag_objects['periodic_meter'].step()", iterPeriod=1, label="meter"),
            self.newton,
        ]
        O.dt = self.dt
        self.set_friction(False)
        dtc, limiting = ct.critical_dt(p)
        self.info.update(dt_s=self.dt, dt_critical_s=dtc, dt_limited_by=limiting, cell_depth_m=self.Lz,
                         stress_factor=pr.stress_factor(self.Lz, self.t), thickness_m=self.t,
                         n_discs=len(self.ids), d50_m=self.d50, loose_side_m=side,
                         area_fraction_loose=self.area_fraction(),
                         contact_pair_used=ct.pair_table(p.contacts, self.t)["particle_particle"])
        self.log(f"periodic cell: {len(self.ids)} discs d {g.d_min * 1e3:g}-{g.d_max * 1e3:g} mm, loose side "
                 f"{side:.4f} m (area fraction {self.info['area_fraction_loose']:.3f}), L_z {self.Lz:.4f} m, "
                 f"stress factor L_z/t {self.info['stress_factor']:.4g}; dt {self.dt:.3e} s "
                 f"(critical {dtc:.3e} s, {limiting})")

    def compaction_rate(self):
        """The isotropic compaction's strain-rate cap (1/s): the cell may shrink by the box's
        growth, a factor growth_start in length (from the loose area fraction to full size),
        in the box's growth time (growth_steps at the preparation's time step)."""
        growth_steps = self.p.preparation_budgets()[0]
        return -math.log(self.p.geometry.growth_start) / (growth_steps * self.dt)

    def goal(self):
        """PeriTriaxController's stress goal for σ3 (YADE units)."""
        return pr.yade_goal(self.sigma3, self.Lz, self.t)

    def set_friction(self, on):
        """The particle material's friction (Table 1's μ, or 0), and every existing contact's."""
        from yade import O
        mu = self.p.contacts.particle_particle.mu if on else 0.0
        self.mat.frictionAngle = math.atan(mu)
        for it in O.interactions:
            if it.isReal:
                it.phys.tangensOfFrictionAngle = mu

    # ---------------------------------------------------------------- measures
    def cell(self):
        from yade import O
        s = O.cell.size
        return float(s[0]), float(s[1])

    def area_fraction(self):
        lx, ly = self.cell()
        return float(np.pi * np.sum(self.radii ** 2) / (lx * ly))

    def coordination(self):
        from yade import O
        n = sum(1 for it in O.interactions if it.isReal)
        return 2.0 * n / len(self.ids)

    def mean_stress_2d(self):
        """(σ_xx, σ_yy, σ_xy) in Pa per metre of thickness, means since the last call."""
        return pr.stress_2d(self.meter.take_mean(), self.Lz, self.t)

    def run(self, n, phase):
        from yade import O
        t0 = time.perf_counter()
        step = O.step
        for _ in range(int(n)):
            step()
        self.phase_wall_s[phase] = self.phase_wall_s.get(phase, 0.0) + time.perf_counter() - t0
        self.phase_steps[phase] = self.phase_steps.get(phase, 0) + int(n)

    def check_sane(self, phase, stresses):
        from yade import O, utils
        ke = utils.kineticEnergy()
        if not (math.isfinite(ke) and all(math.isfinite(x) for x in stresses)):
            raise BlowUp(f"{phase}: kinetic energy {ke} or cell stress {tuple(stresses)} not finite at step {O.iter}")
        lx, ly = self.cell()
        if not (math.isfinite(lx) and math.isfinite(ly)):
            raise BlowUp(f"{phase}: cell size not finite at step {O.iter}")

    # ---------------------------------------------------------------- compaction
    def compact(self):
        """Isotropic compaction to σ3: frictionless, then friction restored (as the box)."""
        from yade import utils
        n = self.p.numerics
        growth, consolidation = self.p.preparation_budgets()
        # the box's budgets: its growth, then its consolidation, of which the frictionless
        # stage may take half
        budget, frictionless_budget = growth + consolidation, growth + consolidation // 2
        done, friction_on = 0, False
        self.meter.reset()
        while True:
            self.run(CHUNK, "compaction")
            done += CHUNK
            sxx, syy, _ = s = self.mean_stress_2d()
            self.check_sane("compaction", s)
            err = max(abs(sxx - self.sigma3), abs(syy - self.sigma3)) / self.sigma3
            unb = utils.unbalancedForce()
            unb = unb if math.isfinite(unb) else 1.0
            if not self.triax.dynCell and err < n.stress_tol:
                self.info["compaction_cell"] = self.dynamic_cell(COMPACTION_CELL_PERIOD_STEPS,
                                                                 COMPACTION_GROW_DAMPING)
                continue
            if err < n.stress_tol and (unb < n.unbalanced_tol or (not friction_on and done >= frictionless_budget)):
                if friction_on:
                    break
                self.set_friction(True)
                friction_on = True
                self.info["frictionless_stage"] = dict(steps=done, stress_error=err, unbalanced=unb,
                                                       area_fraction=self.area_fraction(),
                                                       coordination=self.coordination())
                self.log(f"compacted (frictionless) after {done} steps: stress error {err:.3%}, unbalanced "
                         f"{unb:.3g}, area fraction {self.area_fraction():.4f}; friction restored")
                continue
            if done >= budget:
                if not friction_on:
                    self.set_friction(True)
                self.log(f"warning: compaction stopped at {done} steps with stress error {err:.2%}, unbalanced "
                         f"{unb:.3g} (targets {n.stress_tol:.2%}, {n.unbalanced_tol})")
                break
        lx, ly = self.cell()
        self.info["prepared"] = dict(steps=done, stress_error=err, unbalanced=unb, converged=bool(
            err < n.stress_tol and unb < n.unbalanced_tol), sigma_xx_kPa=sxx / 1e3, sigma_yy_kPa=syy / 1e3,
            area_fraction=self.area_fraction(), coordination=self.coordination(), cell_m=[lx, ly])
        self.log(f"compaction done after {done} steps: sigma_xx {sxx / 1e3:.2f} kPa sigma_yy {syy / 1e3:.2f} kPa, "
                 f"unbalanced {unb:.3g}, area fraction {self.area_fraction():.4f}, cell {lx:.4f} x {ly:.4f} m, "
                 f"coordination {self.coordination():.2f}")

    # ---------------------------------------------------------------- shear
    def start_shear(self):
        from yade import O, Matrix3
        n = self.p.numerics
        self.newton.damping = n.shear_local_damping
        O.cell.trsf = Matrix3.Identity           # strains from here
        self.w0, self.h0 = self.cell()
        self.rate = n.axial_strain_rate_per_s
        self.lateral_cap = LATERAL_RATE_FACTOR * self.rate
        self.triax.stressMask = 0b001            # x: stress σ3; y: strain; z: strain 0 at rate 0
        # a dynamic cell (its strain rate integrates the stress error) whose mass gives it a
        # period of CELL_PERIOD_STEPS on the packing's affine stiffness, undamped
        self.info["shear_cell"] = self.dynamic_cell(self.cell_period, 0.0)
        self.triax.goal = (self.goal(), math.log(1.0 - n.eps1_max) - 0.05, 0.0)
        self.set_axial_rate()
        self.info.update(axial_strain_rate_per_s=self.rate, lateral_strain_rate_cap_per_s=self.lateral_cap,
                         compaction_strain_rate_cap_per_s=self.compaction_rate(), w0_m=self.w0, h0_m=self.h0)
        self.log(f"shear: cell {self.w0:.4f} x {self.h0:.4f} m, eps_yy at {self.rate:g}/s (engineering), "
                 f"sigma_xx held at {self.sigma3_kPa:g} kPa, to eps_yy = {n.eps1_max:.0%}")
        self.meter.reset()
        self.record()

    def set_axial_rate(self):
        """The y axis's strain-rate cap ε̇ h0/h: the cell shortens at ε̇ h0 (engineering ε̇)."""
        from yade import Vector3
        h = self.cell()[1]
        self.triax.maxStrainRate = Vector3(self.lateral_cap, self.rate * self.h0 / h, 0.0)

    def dynamic_cell(self, period_steps, grow_damping):
        """Switch PeriTriaxController to a dynamic cell (dynCell) whose mass gives it a period
        of ``period_steps`` on the packing's affine stiffness now; returns what was set."""
        c = self.affine_modulus()
        self.triax.mass = c * (self.dt * period_steps / (2 * math.pi)) ** 2
        self.triax.dynCell = True
        self.triax.growDamping = grow_damping
        self.log(f"dynamic cell: affine modulus {c:.4g} (YADE units), mass {self.triax.mass:.4g}, "
                 f"period {period_steps} steps, growDamping {grow_damping:g}")
        return dict(mass=self.triax.mass, period_steps=period_steps, grow_damping=grow_damping,
                    affine_modulus_yade=c, step=self.step_now())

    def step_now(self):
        from yade import O
        return int(O.iter)

    def affine_modulus(self):
        """dσ_xx/dε_xx of an affine deformation in YADE units: Σ_c k_n (l_x n_x)² / V."""
        from yade import O
        H = np.array(O.cell.hSize)
        tot = 0.0
        for it in O.interactions:
            if not it.isReal:
                continue
            l = (np.array(O.bodies[it.id2].state.pos) + H @ np.array(it.cellDist, float)
                 - np.array(O.bodies[it.id1].state.pos))
            nx = l[0] / np.linalg.norm(l)
            tot += it.phys.kn * (l[0] * nx) ** 2
        return tot / O.cell.volume

    def eps_yy(self):
        return 1.0 - self.cell()[1] / self.h0

    def shear(self):
        n = self.p.numerics
        t_last = time.time()
        while True:
            left = n.eps1_max - self.eps_yy()
            steps = int(math.ceil(left / (self.rate * self.dt) - 1e-9))
            if steps <= 0:
                break
            self.run(min(n.record_every, steps), "shear")
            self.record()
            self.set_axial_rate()
            if time.time() - t_last >= n.progress_s:
                R = self.records
                self.log(f"progress: eps_yy {R['eps_yy'][-1]:.4f} sigma_xx {R['sigma_xx_kPa'][-1]:.2f} kPa "
                         f"deviator {R['deviator_kPa'][-1]:.1f} kPa phi {R['phi_mob_deg'][-1]:.2f} deg "
                         f"eps_v {R['eps_v'][-1]:.4f}")
                t_last = time.time()

    def record(self):
        from bagmodel import control
        from yade import O, utils
        lx, ly = self.cell()
        sxx, syy, sxy = s = self.mean_stress_2d()
        self.check_sane("shear", s)
        unb = utils.unbalancedForce()
        row = dict(step=O.iter, time_s=O.time, eps_yy=1.0 - ly / self.h0, eps_xx=1.0 - lx / self.w0,
                   eps_v=1.0 - lx * ly / (self.w0 * self.h0), sigma_xx_kPa=sxx / 1e3, sigma_yy_kPa=syy / 1e3,
                   sigma_xy_kPa=sxy / 1e3, deviator_kPa=(syy - sxx) / 1e3,
                   phi_mob_deg=float(pr.mobilised_phi_deg(syy, sxx)),
                   unbalanced_force=unb if math.isfinite(unb) else 0.0,
                   inertial_number=control.inertial_number(self.rate, self.d50, self.rho, self.sigma3),
                   kinetic_energy_J=utils.kineticEnergy(), area_fraction=self.area_fraction(),
                   coordination=self.coordination(), cell_x_m=lx, cell_y_m=ly)
        for k in pr.COLUMNS:
            self.records[k].append(row[k])

    # ---------------------------------------------------------------- outputs
    def snapshot(self):
        """The contacts now, for the stress check: per contact the branch vectors from each
        body's centre to the contact point (m) and the force on each body (N), with YADE's
        raw cell stress of the same state and the driver's 2D stress of it."""
        from yade import O, utils
        b1, b2, f1, ids = [], [], [], []
        H = np.array(O.cell.hSize)
        for it in O.interactions:
            if not it.isReal:
                continue
            x1 = np.array(O.bodies[it.id1].state.pos)
            x2 = np.array(O.bodies[it.id2].state.pos) + H @ np.array(it.cellDist, float)
            xc = np.array(it.geom.contactPoint)
            f = np.array(it.phys.normalForce + it.phys.shearForce)     # on id2; id1 gets −f
            b1.append((xc - x1)[:2])
            b2.append((xc - x2)[:2])
            f1.append(-f[:2])
            ids.append((it.id1, it.id2))
        raw = np.array(utils.getStress())
        f1 = np.array(f1).reshape(-1, 2)
        pos = np.array([tuple(O.bodies[i].state.pos)[:2] for i in self.ids])
        lx, ly = self.cell()
        return dict(pairs=np.array(ids, int).reshape(-1, 2), branch1_m=np.array(b1).reshape(-1, 2),
                    branch2_m=np.array(b2).reshape(-1, 2), force1_N=f1, force2_N=-f1,
                    x_m=pos[:, 0], y_m=pos[:, 1], r_m=self.radii.copy(),
                    cell_m=np.array([lx, ly, self.Lz]), thickness_m=np.array(self.t),
                    stress_yade=raw, stress_2d_Pa=pr.stress_2d(raw, self.Lz, self.t))


def summarise(test, preset, args, status, message, wall):
    from bagmodel import yade_adapter as ya
    from bagmodel.records import git_revision
    from yade import O
    R = {k: np.asarray(v, float) for k, v in test.records.items()}
    rev, dirty = getattr(args, "git", None) or git_revision()
    s = dict(identity(args, preset), status=status, message=message, overrides=args.overrides,
             steps=int(O.iter), phase_steps=test.phase_steps, phase_wall_s=test.phase_wall_s, wall_s=wall,
             git_rev=rev, git_dirty=dirty, yade_version=ya.yade_version(), code_sha256=getattr(args, "code_sha256", None),
             threads=int(os.environ.get("OMP_NUM_THREADS", "1")), record_every=preset.numerics.record_every,
             eps1_max=preset.numerics.eps1_max, critical_window=pr.CRITICAL_WINDOW)
    s.update(test.info)
    if R["eps_yy"].size:
        s.update(pr.phi_summary(R, eps_end=preset.numerics.eps1_max))
        s.pop("peak_index", None)
        s["eps_yy_final"] = float(R["eps_yy"][-1])
        s["inertial_number"] = float(R["inertial_number"].max())
        emax, emean = pr.sigma3_error_pct(R["sigma_xx_kPa"], args.sigma3, skip=SKIP_RECORDS)
        s.update(sigma3_error_max_pct=emax, sigma3_error_mean_pct=emean, sigma3_error_skip_records=SKIP_RECORDS)
        short = status == "complete" and s["eps_yy_final"] < preset.numerics.eps1_max - 1e-3
        add_warnings(s, s["inertial_number"], [f"sheared to eps_yy {s['eps_yy_final']:.4f} only" if short else ""])
    if status != "complete":
        s["failure"] = "blowup"
    return s


def run_periodic(args, preset):
    from bagmodel.records import code_hash, git_revision, write_csv, write_json
    from yade_scripts.run_case import Logger
    refused = unsafe_dt_refused("periodic.py", preset, args.allow_unsafe_dt)
    if refused is not None:
        return refused
    code, lock = claim_folder("periodic.py", args.out, identity(args, preset), args.rerun,
                              lambda done: f"phi peak {done.get('phi_peak_deg')} deg",
                              ("summary.json", "series.csv", "contacts_final.npz"))
    if lock is None:
        return code
    out = args.out
    log = Logger(out)
    args.code_sha256 = code_hash(sources=SOURCES)      # the code this run starts with, and its revision
    args.git = git_revision()
    test = PeriodicBiaxial(preset, args.sigma3, args.seed, args.n_discs, log=log, cell_period=args.cell_period)
    status, message, code = "complete", "", EXIT_OK
    t0 = time.time()
    try:
        test.build()
        test.compact()
        test.start_shear()
        test.shear()
    except BlowUp as exc:
        status, message, code = "blowup", str(exc), EXIT_BLOWUP
        log(f"BLOW-UP: {exc}")
    wall = time.time() - t0
    summary = summarise(test, preset, args, status, message, wall)
    if test.records["step"]:
        write_csv(os.path.join(out, "series.csv"), test.records)
    try:
        snap = test.snapshot()
        tmp = os.path.join(out, ".tmp-contacts_final.npz")
        np.savez_compressed(tmp, **snap)
        os.replace(tmp, os.path.join(out, "contacts_final.npz"))
    except Exception as exc:  # a by-product: never lose the summary for it
        summary["snapshot_error"] = str(exc)
    write_json(os.path.join(out, "summary.json"), summary)
    log(f"{status}: phi peak {summary.get('phi_peak_deg')} deg (deviator {summary.get('strength_kPa')} kPa at "
        f"eps_yy {summary.get('eps_yy_at_peak')}), phi critical {summary.get('phi_critical_deg')} deg over eps_yy "
        f"{summary.get('critical_window_eps_yy')}, sigma3 error max {summary.get('sigma3_error_max_pct')} %, "
        f"wall {wall:.0f} s; outputs in {out}")
    return code


def main(argv):
    run_main(parse, run_periodic, argv)


if __name__ == "__main__":
    main(sys.argv[1:])
