"""The biaxial test on stacked soilbags as a YADE scene (paper §4.3, DESIGN §1).

``BiaxialTest`` builds the scene for one case and runs its phases: the bags are
made (their discs grow inside the fixed outlines to the bag's filling pressure),
the fill grows around them inside the walls (fitted to the rotated stack, paper
Fig. 7), the bags are released, the specimen is consolidated isotropically to σ3
with frictionless discs until it is in equilibrium, friction is restored, then
shear: bottom wall fixed, top wall lowered at the preset's axial strain rate,
side walls held at σ3 by the PI wall servo (or YADE's TriaxialStressController
with servo = "tsc").  Records follow the output contract of the README.
"""
from __future__ import annotations

import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402
from matplotlib.path import Path  # noqa: E402

from bagmodel import contacts as ct  # noqa: E402
from bagmodel import geometry  # noqa: E402
from bagmodel import yade_adapter as ya  # noqa: E402
from bagmodel.bag_stress import polygon_area  # noqa: E402
from bagmodel.strength import failure_state  # noqa: E402

from yade import O, Vector3, utils  # noqa: E402
from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,  # noqa: E402
                          Bo1_Box_Aabb, InteractionLoop, Ig2_Sphere_Sphere_ScGeom,
                          Ig2_Box_Sphere_ScGeom, Ip2_ViscElMat_ViscElMat_ViscElPhys,
                          Law2_ScGeom_ViscElPhys_Basic, NewtonIntegrator, PyRunner,
                          TriaxialStressController)

PROFILE_STRAINS = (0.02, 0.04, 0.08, 0.15)
KE_SURGE = 100.0           # blow-up when kinetic energy > 100 x 1/2 M v_max^2
RAMP_EPS1 = 0.005          # the top wall reaches full speed over the first 0.5 % of ε1
WALL_THICKNESS = 0.05


class BlowUp(RuntimeError):
    """The simulation became unphysical; the message says how."""


class BiaxialTest:
    def __init__(self, preset, delta_deg, sigma3_kPa, n_bags=3, seed=1, log=print, vtk_dir=None):
        self.p = preset
        self.delta = float(delta_deg)
        self.sigma3 = float(sigma3_kPa) * 1e3          # Pa
        self.n_bags = int(n_bags)
        self.seed = int(seed)
        self.log = log
        self.vtk_dir = vtk_dir
        self.unconfined = self.sigma3 == 0.0
        self.records = {k: [] for k in (
            "step", "time_s", "eps1", "eps_v", "sigma1_kPa", "sigma3_kPa", "sigma3_left_kPa",
            "sigma3_right_kPa", "deviator_kPa", "T_mid_N_per_m", "broken_links",
            "unbalanced_force", "inertial_number", "kinetic_energy_J", "T_link_max_N_per_m",
            "slack_links")}
        for k in range(self.n_bags):
            self.records[f"T_bag{k}_N_per_m"] = []
        self.profiles = []
        self.phase_steps = {}
        self.wall_start = time.time()

    # ------------------------------------------------------------------ build
    def build(self):
        p, g = self.p, self.p.geometry
        O.reset()
        self.dt = ct.time_step(p)
        with_fill = not self.unconfined
        self.layout = geometry.build_specimen(g, self.n_bags, self.delta, self.seed, with_fill=with_fill)
        L = self.layout
        mats = ya.make_materials(p)
        self.mats = mats
        t = g.thickness_m
        rho = p.contacts.density_kg_per_m3
        self.rho_bag = rho * p.numerics.bag_density_scale
        self.walls = ya.add_walls(L.width, L.height, mats["wall"], sides=not self.unconfined,
                                  wall_thickness=WALL_THICKNESS, depth=t)
        s = L.growth_start
        self.disc_ids, self.disc_radius = [], []
        self.bag_disc_ids = []
        for b in L.bags:
            ids = [ya.add_disc(x, y, r * s, mats["particle"], rho, t) for (x, y), r in zip(b.discs, b.disc_radii)]
            self.bag_disc_ids.append(ids)
            self.disc_ids += ids
            self.disc_radius += list(b.disc_radii)
        self.fill_ids = [ya.add_disc(x, y, r * s, mats["particle"], rho, t)
                         for (x, y), r in zip(L.fill, L.fill_radii)]
        self.disc_ids += self.fill_ids
        self.disc_radius += list(L.fill_radii)
        self.bag_particle_ids = []
        for b in L.bags:
            ids = [ya.add_disc(x, y, L.bag_particle_radius, mats["bag"], self.rho_bag, t, dynamic=False)
                   for x, y in b.outline]
            self.bag_particle_ids.append(ids)
        engines = [
            ForceResetter(),
            InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], label="collider"),
            InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                            [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                            [Law2_ScGeom_ViscElPhys_Basic()]),
        ]
        self.tsc = None
        if not self.unconfined and p.numerics.servo == "pi":
            engines.append(PyRunner(command="_soilbag_objects['servo'].step()", iterPeriod=1, label="servo"))
        elif not self.unconfined:
            w = self.walls
            self.tsc = TriaxialStressController(
                wall_left_id=w["left"], wall_right_id=w["right"], wall_bottom_id=w["bottom"],
                wall_top_id=w["top"], wall_back_id=w["back"], wall_front_id=w["front"],
                wall_back_activated=False, wall_front_activated=False,
                thickness=WALL_THICKNESS, internalCompaction=False, stressMask=3,
                goal1=-self.sigma3, goal2=-self.sigma3, goal3=0.0,
                max_vel=p.numerics.servo_max_vel_m_per_s, computeStressStrainInterval=1,
                label="tsc", dead=True)
            engines.append(self.tsc)
        if self.n_bags:
            engines.append(PyRunner(command="_soilbag_objects['bag_links'].step()", iterPeriod=1,
                                    label="bagLinkEngine"))
        engines.append(PyRunner(command="_soilbag_objects['top_wall'].step()", iterPeriod=1,
                                label="topWallDriver"))
        # after the interaction loop the forces of this step are complete
        engines.insert(3, PyRunner(command="_soilbag_objects['meter'].step()", iterPeriod=1, label="meter"))
        self.newton = NewtonIntegrator(damping=p.numerics.prep_local_damping, gravity=(0, 0, 0),
                                       label="newton")
        engines.append(self.newton)
        # VTK output is written from Python at records (write_vtk), not by a VTKRecorder
        # engine: YADE 2023.02's VTKRecorder segfaults in its first write after a
        # checkpoint reload (O.load), and a Python exporter survives reloads
        O.engines = engines
        O.dt = self.dt
        self.make_python_engines()
        self.interior_paths = None
        n_bp = sum(len(i) for i in self.bag_particle_ids)
        self.log(f"scene: {len(self.disc_ids)} discs ({len(self.fill_ids)} fill), {n_bp} bag particles, "
                 f"{self.n_bags} bags, delta={self.delta:g} deg, sigma3={self.sigma3 / 1e3:g} kPa; "
                 f"area fraction bag {L.area_fraction_bag:.3f} fill {L.area_fraction_fill:.3f}; "
                 f"dt={self.dt:.3e} s")

    def make_python_engines(self):
        """(Re)create the Python objects the scene's PyRunners call, and register them.

        Called after build() and after a checkpoint is loaded: a saved scene keeps
        its PyRunner commands but not the Python objects behind them.
        """
        p, g = self.p, self.p.geometry
        t = g.thickness_m
        self.servo = None
        if not self.unconfined and p.numerics.servo == "pi":
            w = self.walls
            loaded = {"left": self.loaded_height, "right": self.loaded_height,
                      "top": self.loaded_width, "bottom": self.loaded_width}
            self.servo = ya.WallServo(
                {"left": (w["left"], 0, -1), "right": (w["right"], 0, 1),
                 "bottom": (w["bottom"], 1, -1), "top": (w["top"], 1, 1)},
                goal_Pa=self.sigma3, tau_steps=p.numerics.servo_tau_steps,
                max_vel=p.numerics.servo_max_vel_m_per_s, length_of=lambda n: loaded[n](),
                thickness=t, kn_min=ct.pair_table(p.contacts, t)["particle_wall"]["kn"])
            self.servo.active = {n: False for n in self.servo.walls}
            ya.register("servo", self.servo)
        self.links = None
        if self.n_bags:
            # every link carries the bag's J and C: k_i = J/L0_i, η_i = C/L0_i (per unit thickness)
            rests = [b.link_rest_length for b in self.layout.bags]
            rest = np.concatenate(rests)
            self.links = ya.BagLinks(self.bag_particle_ids, rests,
                                     p.bag.axial_stiffness_N_per_m * t / rest,
                                     p.bag.axial_damping_N_s_per_m * t / rest,
                                     p.bag.tensile_strength_N_per_m * t)
            self.links.active = False
            ya.register("bag_links", self.links)
        meter_walls = {"top": (self.walls["top"], 1, 1), "bottom": (self.walls["bottom"], 1, -1)}
        if not self.unconfined:
            meter_walls.update(left=(self.walls["left"], 0, -1), right=(self.walls["right"], 0, 1))
        self.meter = ya.WallStressMeter(meter_walls)
        ya.register("meter", self.meter)
        self.top_driver = ya.TopWallDriver(self.walls["top"])
        ya.register("top_wall", self.top_driver)
        for e in O.engines:
            if e.label == "newton":
                self.newton = e
            elif e.label == "tsc":
                self.tsc = e

    # ------------------------------------------------------------------ checkpoints
    _SAVED = ("dt", "layout", "mats", "rho_bag", "walls", "disc_ids", "disc_radius", "bag_disc_ids",
              "fill_ids", "bag_particle_ids", "records", "profiles", "phase_steps", "interior_paths",
              "growth_scale", "growth_pressure_kPa", "consolidation_error", "consolidation_unbalanced",
              "w0", "h0", "area0", "strain_rate", "shear_total", "shear_done", "next_profile",
              "broken_at_start", "phase_done", "_d50", "prepared_state",
              "fill_state_frictionless")

    def checkpoint_state(self):
        st = {k: getattr(self, k) for k in self._SAVED if hasattr(self, k)}
        st["iter"] = O.iter
        st["engines"] = {
            "links": self.links.state() if self.links else None,
            "servo": self.servo.state() if self.servo else None,
            "meter": self.meter.state(),
            "top_velocity": self.top_driver.velocity,
            "top_ramp": (self.top_driver.ramp_steps, self.top_driver.steps),
        }
        return st

    def restore_state(self, st):
        for k in self._SAVED:
            if k in st:
                setattr(self, k, st[k])
        self.make_python_engines()
        e = st["engines"]
        if self.links and e["links"] is not None:
            self.links.restore(e["links"])
        if self.servo and e["servo"] is not None:
            self.servo.restore(e["servo"])
        self.meter.restore(e["meter"])
        self.top_driver.velocity = e["top_velocity"]
        self.top_driver.ramp_steps, self.top_driver.steps = e["top_ramp"]

    # ------------------------------------------------------------------ helpers
    def wall_pos(self, name):
        return O.bodies[self.walls[name]].state.pos

    def box(self):
        """(width, height) in m between the inner faces of the walls (or the bag extent)."""
        h = self.wall_pos("top")[1] - self.wall_pos("bottom")[1] - WALL_THICKNESS
        if self.unconfined:
            w = self.free_width()
        else:
            w = self.wall_pos("right")[0] - self.wall_pos("left")[0] - WALL_THICKNESS
        return w, h

    def loaded_height(self):
        return self.box()[1]

    def loaded_width(self):
        return self.box()[0]

    def free_width(self):
        xs = [O.bodies[i].state.pos[0] for ids in self.bag_particle_ids for i in ids]
        return max(xs) - min(xs)

    def stresses(self):
        """(σ1, σ3_left, σ3_right) in Pa from the wall forces (compression positive)."""
        t = self.p.geometry.thickness_m
        w, h = self.box()
        f_top = O.forces.f(self.walls["top"])[1]
        f_bot = O.forces.f(self.walls["bottom"])[1]
        s1 = 0.5 * (f_top - f_bot) / (w * t)
        if self.unconfined:
            return s1, 0.0, 0.0
        sl = -O.forces.f(self.walls["left"])[0] / (h * t)
        sr = O.forces.f(self.walls["right"])[0] / (h * t)
        return s1, sl, sr

    def mean_stresses(self):
        """(σ1, σ3_left, σ3_right) in Pa averaged over the steps since the last call."""
        F = self.meter.take_mean_forces()
        if F is None:
            return self.stresses()
        t = self.p.geometry.thickness_m
        w, h = self.box()
        s1 = 0.5 * (F["top"] + F["bottom"]) / (w * t)
        if self.unconfined:
            return s1, 0.0, 0.0
        return s1, F["left"] / (h * t), F["right"] / (h * t)

    def grow(self):
        """Make the bags, then pack the fill around them (walls and bag outlines fixed, frictionless).

        Stage 1, the bags: the discs of every bag grow from growth_start·r towards r
        inside its fixed outline until they press on it with the bag's own
        filling_pressure_Pa ([bag]) or reach full size.  Nothing else touches a bag's
        outline while it is filled, so a bag is made the same way whatever test it
        goes into (σ3, δ, one or three bags, confined or not).  Stage 2, the fill:
        the discs around the bags grow until their wall pressure passes
        growth_stop_fraction x σ3 or they reach full size.  The final scale of each
        group is reported (growth_scale in the summary).
        """
        self.set_friction(False)
        groups = [("bag%d" % k, ids) for k, ids in enumerate(self.bag_disc_ids)]
        scale = {g: self.layout.growth_start for g, _ in groups}
        if groups:
            self._grow_groups(groups, scale, self.p.bag.filling_pressure_Pa)
        if self.fill_ids:
            scale["fill"] = self.layout.growth_start
            self._grow_groups([("fill", self.fill_ids)], scale,
                              self.p.numerics.growth_stop_fraction * self.sigma3)
        self.growth_scale = scale
        self.growth_pressure_kPa = {g: self.group_pressure(g) / 1e3 for g in scale}
        self.log("growth: final scale " + ", ".join(f"{g} {v:.3f}" for g, v in scale.items()) +
                 "; boundary pressure " + ", ".join(f"{g} {v:.1f} kPa" for g, v in
                                                    self.growth_pressure_kPa.items()))
        self.check_sane("growth")

    def _grow_groups(self, groups, scale, p_stop):
        """Grow each group by 40 equal increments until its boundary pressure passes p_stop (Pa)."""
        p = self.p.numerics
        n_inc = 40
        s0 = self.layout.growth_start
        t, rho = self.p.geometry.thickness_m, self.p.contacts.density_kg_per_m3
        radius = dict(zip(self.disc_ids, self.disc_radius))
        growing = {g: True for g, _ in groups}
        per = max(1, p.growth_steps // (n_inc + 5))
        for k in range(1, n_inc + 1):
            for g, ids in groups:
                if not growing[g]:
                    continue
                scale[g] = s0 + (1 - s0) * k / n_inc
                for i in ids:
                    ya.set_disc_radius(O.bodies[i], radius[i] * scale[g], rho, t)
            # the collider does not see radius changes: force new bounds and a full sort
            O.engines[1].doSort = True
            # pressure = the least of three samples: rattling impacts are spikes, jamming persists
            samples = {g: [] for g, _ in groups}
            for _ in range(3):
                self.run(max(1, per // 3), "growth")
                for g, _ids in groups:
                    if growing[g]:
                        samples[g].append(self.group_pressure(g))
            for g, _ids in groups:
                if growing[g]:
                    pg = min(samples[g])
                    if os.environ.get("SOILBAG_DEBUG"):
                        self.log(f"growth {k} {g} scale {scale[g]:.3f} p {pg:.0f} Pa")
                    growing[g] = pg <= p_stop
            if not any(growing.values()):
                break
        self.run(per * 5, "growth")

    def group_pressure(self, group):
        """Mean pressure (Pa) of a group of discs on its fixed boundary.

        A bag: Σ|F| on its bag particles / (outline length · t).  The fill: mean
        normal stress on the four walls.
        """
        t = self.p.geometry.thickness_m
        if group == "fill":
            s1, sl, sr = self.stresses()
            return (s1 + 0.5 * (sl + sr)) / 2
        k = int(group[3:])
        ids = self.bag_particle_ids[k]
        f = sum(O.forces.f(i).norm() for i in ids)
        return f / (float(np.sum(self.layout.bags[k].link_rest_length)) * t)

    def set_friction(self, on):
        """Friction of discs and walls: their kinds' μ (on; Table 1: 0.29 for both) or zero
        (preparation).  Existing contacts take the pair's μ, the smaller of the two kinds'
        (YADE's rule for new ones); contacts with a bag particle stay frictionless."""
        kinds = ct.kind_materials(self.p.contacts)
        mu = {k: (kinds[k].mu if on else 0.0) for k in ("particle", "wall")}
        for kind in ("particle", "wall"):
            O.materials[self.mats[kind]].frictionAngle = math.atan(mu[kind])
        bag_ids = set(i for ids in self.bag_particle_ids for i in ids)
        wall_ids = set(self.walls.values())
        tan_pp, tan_pw = mu["particle"], min(mu["particle"], mu["wall"])
        for i in O.interactions:
            if not i.isReal:
                continue
            if i.id1 in bag_ids or i.id2 in bag_ids:
                continue
            wall = i.id1 in wall_ids or i.id2 in wall_ids
            i.phys.tangensOfFrictionAngle = tan_pw if wall else tan_pp

    def release_bags(self):
        for ids in self.bag_particle_ids:
            for i in ids:
                b = O.bodies[i]
                b.dynamic = True
                b.state.blockedDOFs = "zXYZ"
                b.state.vel = Vector3(0, 0, 0)
        if self.links:
            self.links.active = True
        # interior discs are inside their own bag's polygon: checked during the run
        self.interior_paths = True

    def run(self, n, phase):
        O.run(int(n), True)
        self.phase_steps[phase] = self.phase_steps.get(phase, 0) + int(n)

    # ------------------------------------------------------------------ phases
    def consolidate(self):
        """Isotropic consolidation to σ3 (frictionless), then friction restored."""
        p = self.p.numerics
        if self.n_bags:
            self.release_bags()
        if self.unconfined:
            self.seat_unconfined()
            return
        if self.tsc is not None:
            self.tsc.dead = False
            self.tsc.stressMask = 3
        else:
            self.servo.active = {n: True for n in self.servo.walls}
        chunk = 500
        done = 0
        friction_on = False
        self.meter.take_mean_forces()
        while True:
            self.run(chunk, "consolidation")
            done += chunk
            s1, sl, sr = self.mean_stresses()     # means over the chunk, not snapshots
            err = max(abs(s1 - self.sigma3), abs(sl - self.sigma3), abs(sr - self.sigma3)) / self.sigma3
            unb = utils.unbalancedForce()
            self.check_sane("consolidation")
            # frictionless stage: the stress target and equilibrium (a dense packing);
            # it may take up to half the step budget, then friction is restored anyway
            if err < p.stress_tol and (unb < p.unbalanced_tol or
                                       (not friction_on and done >= p.consolidation_max_steps // 2)):
                if friction_on:
                    break
                self.set_friction(True)
                friction_on = True
                self.fill_state_frictionless = dict(steps=done, stress_error=err, unbalanced=unb)
                self.log(f"consolidated (frictionless) after {done} steps: stress error {err:.3%}, "
                         f"unbalanced {unb:.3g}; friction restored")
                continue
            if done >= p.consolidation_max_steps:
                if not friction_on:
                    self.set_friction(True)
                self.log(f"warning: consolidation stopped at {done} steps with stress error {err:.2%}, "
                         f"unbalanced force {unb:.3g} (targets {p.stress_tol:.2%}, {p.unbalanced_tol})")
                break
        self.consolidation_error = err
        self.consolidation_unbalanced = unb
        self.log(f"consolidation done after {done} steps: sigma1={s1 / 1e3:.2f} kPa "
                 f"sigma3={0.5 * (sl + sr) / 1e3:.2f} kPa unbalanced={unb:.3g}")

    def seat_unconfined(self):
        """Unconfined test: bring top and bottom walls to the bags, no side support."""
        self.set_friction(True)
        ys = [O.bodies[i].state.pos[1] for ids in self.bag_particle_ids for i in ids]
        r = self.layout.bag_particle_radius
        top, bot = O.bodies[self.walls["top"]], O.bodies[self.walls["bottom"]]
        top.state.pos = Vector3(0, max(ys) + r + WALL_THICKNESS / 2, 0)
        bot.state.pos = Vector3(0, min(ys) - r - WALL_THICKNESS / 2, 0)
        self.run(max(500, self.p.numerics.growth_steps // 4), "consolidation")
        self.check_sane("consolidation")

    def start_shear(self):
        """Switch to shear: bottom fixed, top wall lowered at the preset rate, sides hold σ3."""
        p = self.p.numerics
        self.newton.damping = p.shear_local_damping
        if self.servo is not None:
            self.servo.active["top"] = self.servo.active["bottom"] = False
            for name in ("top", "bottom"):
                O.bodies[self.walls[name]].state.vel = Vector3(0, 0, 0)
        if self.tsc is not None:
            self.tsc.stressMask = 1
            self.tsc.wall_top_activated = False
            self.tsc.wall_bottom_activated = False
            for name in ("top", "bottom"):
                O.bodies[self.walls[name]].state.vel = Vector3(0, 0, 0)
        if self.links:
            self.links.new_breaks = 0
            self.broken_at_start = self.links.broken()
        self.w0, self.h0 = self.box()
        self.area0 = self.w0 * self.h0
        self.strain_rate = p.axial_strain_rate_per_s
        v = self.strain_rate * self.h0
        self.top_driver.velocity = v
        ramp = int(math.ceil(RAMP_EPS1 * self.h0 / (v * self.dt)))
        self.top_driver.ramp_steps = ramp
        self.top_driver.steps = 0
        # the ramp covers half the distance of full speed over its steps
        self.shear_total = int(math.ceil(p.eps1_max * self.h0 / (v * self.dt) + ramp / 2))
        self.shear_done = 0
        self.next_profile = 0
        self.log(f"shear: h0={self.h0:.4f} m w0={self.w0:.4f} m, strain rate {self.strain_rate:.3g}/s "
                 f"(top wall {v:.3g} m/s), {self.shear_total} steps to eps1={p.eps1_max:.0%}")
        self.prepared_state = self.preparation_state()
        ps = self.prepared_state
        self.log("prepared: bag area fraction " + ", ".join(f"{x:.3f}" for x in ps["bag_area_fraction"]) +
                 (f", fill {ps['fill_area_fraction']:.3f}" if ps["fill_area_fraction"] is not None else "") +
                 "; mean link tension " + ", ".join(f"{x:.0f}" for x in ps["T_start_N_per_m"]) +
                 " N/m; slack links " + ", ".join(f"{x:.1%}" for x in ps["slack_link_fraction"]))
        self.meter.take_mean_forces()
        if self.links:
            self.links.take_mean_tension()
        self.record()

    def shear(self, checkpoint=None):
        """Run (or continue) shear to ε1 = eps1_max.  checkpoint(): called between records."""
        p = self.p.numerics
        t_last = t_start = time.time()
        done0 = self.shear_done
        n_total = self.shear_total
        while self.shear_done < n_total:
            n = min(p.record_every, n_total - self.shear_done)
            self.run(n, "shear")
            self.shear_done += n
            self.record()
            eps1 = self.records["eps1"][-1]
            while self.next_profile < len(PROFILE_STRAINS) and \
                    eps1 >= PROFILE_STRAINS[self.next_profile] - 1e-9:
                self.save_profile(PROFILE_STRAINS[self.next_profile])
                self.next_profile += 1
            self.check_sane("shear")
            now = time.time()
            if now - t_last >= p.progress_s or self.shear_done >= n_total:
                rate = (self.shear_done - done0) / max(now - t_start, 1e-9)
                eta = (n_total - self.shear_done) / max(rate, 1e-9)
                self.log(f"progress: eps1={eps1:.4f} deviator={self.records['deviator_kPa'][-1]:.1f} kPa "
                         f"T_mid={self.records['T_mid_N_per_m'][-1]:.1f} N/m "
                         f"broken={self.records['broken_links'][-1]} "
                         f"{rate:.0f} steps/s ETA {eta:.0f} s")
                t_last = now
            if checkpoint is not None and self.shear_done < n_total:
                checkpoint()
        if self.next_profile < len(PROFILE_STRAINS):
            self.save_profile(self.records["eps1"][-1])
            self.next_profile = len(PROFILE_STRAINS)

    # ------------------------------------------------------------------ records
    def record(self):
        """One row of series.csv: wall stresses and tensions are means over the interval."""
        w, h = self.box()
        s1, sl, sr = self.mean_stresses()
        s3 = 0.5 * (sl + sr)
        eps1 = (self.h0 - h) / self.h0
        eps_v = (self.area0 - w * h) / self.area0
        T = self.links.take_mean_tension() if self.links else np.zeros(0)
        R = self.records
        R["step"].append(O.iter)
        R["time_s"].append(O.time)
        R["eps1"].append(eps1)
        R["eps_v"].append(eps_v)
        R["sigma1_kPa"].append(s1 / 1e3)
        R["sigma3_kPa"].append(s3 / 1e3)
        R["sigma3_left_kPa"].append(sl / 1e3)
        R["sigma3_right_kPa"].append(sr / 1e3)
        R["deviator_kPa"].append((s1 - s3) / 1e3)
        mid = self.n_bags // 2
        R["T_mid_N_per_m"].append(float(T[mid]) if self.n_bags else 0.0)
        for k in range(self.n_bags):
            R[f"T_bag{k}_N_per_m"].append(float(T[k]))
        R["broken_links"].append(self.links.broken() if self.links else 0)
        R["T_link_max_N_per_m"].append(self.links.take_max_tension() if self.links else 0.0)
        R["slack_links"].append(self.links.slack() if self.links else 0)
        unb = utils.unbalancedForce()
        # no contact force anywhere (a free bag before the walls touch it): 0/0 in YADE,
        # recorded as 0 -- nothing is out of balance
        R["unbalanced_force"].append(unb if math.isfinite(unb) else 0.0)
        stress_ref = self.sigma3 if self.sigma3 > 0 else max(0.5 * (s1 + s3), 1.0)
        R["inertial_number"].append(self.strain_rate * self.d50() * math.sqrt(
            self.p.contacts.density_kg_per_m3 / stress_ref))
        R["kinetic_energy_J"].append(utils.kineticEnergy())
        if self.vtk_dir and (len(R["step"]) - 1) % self.VTK_EVERY_RECORDS == 0:
            self.write_vtk()

    def preparation_state(self):
        """The specimen as prepared, at the start of shear: per bag its area fraction
        (disc area / area of the polygon of its bag particles), mean link tension
        (N/m) and fraction of slack intact links; the fill's area fraction (fill disc
        area / (box − bag polygons)); the bags' share of the box."""
        w, h = self.box()
        bag_frac, T0, slack, bag_area = [], [], [], 0.0
        if self.links:
            bp = self.links.read()
            T = self.links.tension
            off = 0
            for k, ids in enumerate(self.bag_disc_ids):
                n_bp = len(self.bag_particle_ids[k])
                area = polygon_area(bp[off:off + n_bp])
                bag_area += area
                discs = sum(math.pi * O.bodies[i].shape.radius ** 2 for i in ids)
                bag_frac.append(discs / area)
                intact = self.links.intact[off:off + n_bp]
                T0.append(float(T[off:off + n_bp].mean()))
                slack.append(float(((T[off:off + n_bp] <= 0.0) & intact).sum() / max(intact.sum(), 1)))
                off += n_bp
        fill = None
        if self.fill_ids and not self.unconfined:
            fill_area = sum(math.pi * O.bodies[i].shape.radius ** 2 for i in self.fill_ids)
            fill = fill_area / (w * h - bag_area)
        return dict(bag_area_fraction=bag_frac, T_start_N_per_m=T0, slack_link_fraction=slack,
                    fill_area_fraction=fill,
                    bag_area_fraction_of_specimen=(bag_area / (w * h)) if not self.unconfined else None)

    VTK_EVERY_RECORDS = 5

    def write_vtk(self):
        """Spheres (radius, kind) and sphere–sphere contacts (normal force, N) as legacy VTK
        files <vtk_dir>/soilbag-{spheres,intrs}-<step>.vtk, for ParaView."""
        from yade.export import VTKExporter
        os.makedirs(self.vtk_dir, exist_ok=True)
        ex = VTKExporter(os.path.join(self.vtk_dir, "soilbag"))
        ids = self.disc_ids + [i for b in self.bag_particle_ids for i in b]
        ex.exportSpheres(ids=ids, what={"radius_m": "b.shape.radius", "is_bag_particle": "b.material.label == 'bag'"},
                         numLabel=O.iter)
        idset = set(ids)
        pairs = [(i.id1, i.id2) for i in O.interactions if i.isReal and i.id1 in idset and i.id2 in idset]
        if pairs:
            ex.exportInteractions(ids=pairs, what={"fn_N": "i.phys.normalForce.norm()"}, numLabel=O.iter)

    def d50(self):
        if not hasattr(self, "_d50"):
            self._d50 = 2 * float(np.median(self.disc_radius))
        return self._d50

    def save_profile(self, target):
        """Per-link tension around each bag at the current ε1 (target: the nominal ε1)."""
        if not self.links:
            return
        pos = self.links.read()
        mid = 0.5 * (pos[self.links.first] + pos[self.links.second])
        self.profiles.append(dict(eps1_target=float(target), eps1=float(self.records["eps1"][-1]),
                                  bag=self.links.bag_of_link.copy(), mid=mid,
                                  tension=self.links.tension.copy(), intact=self.links.intact.copy()))

    # ------------------------------------------------------------------ checks
    def check_sane(self, phase):
        """Raise BlowUp on NaN, a kinetic-energy surge, a body outside the walls or an escaped disc."""
        ke = utils.kineticEnergy()
        if not math.isfinite(ke):
            raise BlowUp(f"{phase}: kinetic energy is {ke} at step {O.iter}")
        s1, sl, sr = self.stresses()
        if not all(math.isfinite(x) for x in (s1, sl, sr)):
            raise BlowUp(f"{phase}: wall stress is not finite at step {O.iter}")
        # a surge: kinetic energy far above that of the whole mass moving at the
        # fastest speed the loading imposes (top wall or servo cap)
        if not hasattr(self, "_mass"):
            self._mass = sum(b.state.mass for b in O.bodies if b.dynamic)
        v = max(self.p.numerics.axial_strain_rate_per_s * self.box()[1],
                self.p.numerics.servo_max_vel_m_per_s)
        ke_ref = 0.5 * self._mass * v * v
        if ke > KE_SURGE * ke_ref:
            raise BlowUp(f"{phase}: kinetic energy {ke:.3g} J exceeds {KE_SURGE:g} x 1/2 M v^2 "
                         f"({KE_SURGE * ke_ref:.3g} J) at step {O.iter}")
        pos = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in self.disc_ids])
        if not np.all(np.isfinite(pos)):
            raise BlowUp(f"{phase}: NaN particle position at step {O.iter}")
        ytop = self.wall_pos("top")[1] - WALL_THICKNESS / 2
        ybot = self.wall_pos("bottom")[1] + WALL_THICKNESS / 2
        tol = self.p.geometry.d_max_m
        out = (pos[:, 1] > ytop + tol) | (pos[:, 1] < ybot - tol)
        if not self.unconfined:
            xl = self.wall_pos("left")[0] + WALL_THICKNESS / 2
            xr = self.wall_pos("right")[0] - WALL_THICKNESS / 2
            out |= (pos[:, 0] > xr + tol) | (pos[:, 0] < xl - tol)
        if out.any():
            raise BlowUp(f"{phase}: {int(out.sum())} particles outside the walls at step {O.iter}")
        if self.links and self.interior_paths:
            bp = self.links.read()
            off = 0
            for k, ids in enumerate(self.bag_disc_ids):
                n_bp = len(self.bag_particle_ids[k])
                links_k = self.links.intact[off:off + n_bp]
                outline = bp[off:off + n_bp]
                off += n_bp
                if not links_k.all():
                    continue  # the bag is open: discs may leave, and broken_links says so
                inside = Path(outline).contains_points(self._positions(ids))
                if not inside.all():
                    raise BlowUp(f"{phase}: {int((~inside).sum())} discs escaped intact bag {k} "
                                 f"at step {O.iter} (bag particles too far apart or time step too large)")

    def _positions(self, ids):
        return np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in ids])

    # ------------------------------------------------------------------ results
    def failure(self):
        """(index, kind) of the quasi-static failure point (bagmodel/strength.py)."""
        f = failure_state({k: np.asarray(v, float) for k, v in self.records.items()})
        return f["failure_index"], f["failure"]

    def contact_snapshot(self):
        """Bodies and contact forces at the current state (for the force-network figure)."""
        ids = self.disc_ids + [i for ids in self.bag_particle_ids for i in ids]
        kind = np.array(["fill"] * len(self.disc_ids) + ["bag_particle"] * (len(ids) - len(self.disc_ids)),
                        dtype=object)
        bag_of = np.full(len(ids), -1)
        index = {b: j for j, b in enumerate(ids)}
        for k, dids in enumerate(self.bag_disc_ids):
            for d in dids:
                kind[index[d]] = "bag_disc"
                bag_of[index[d]] = k
        off = len(self.disc_ids)
        for k, bids in enumerate(self.bag_particle_ids):
            bag_of[off:off + len(bids)] = k
            off += len(bids)
        xy = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in ids])
        r = np.array([O.bodies[i].shape.radius for i in ids])
        pairs, fn, fs = [], [], []
        for it in O.interactions:
            if not it.isReal:
                continue
            pairs.append((it.id1, it.id2))
            fn.append(it.phys.normalForce.norm())
            fs.append(it.phys.shearForce.norm())
        return dict(body_id=np.array(ids), kind=kind.astype(str), bag=bag_of, x_m=xy[:, 0], y_m=xy[:, 1],
                    r_m=r, pairs=np.array(pairs).reshape(-1, 2), fn_N=np.array(fn), fs_N=np.array(fs),
                    walls=dict(self.walls))
