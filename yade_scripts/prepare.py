"""Phase 2 of a biaxial case: prepare the specimen (make the bags, pack the fill, consolidate).

:class:`PreparePhase` is one part of :class:`yade_scripts.scene.BiaxialTest`.  The
bags are made first and the same way whatever test they go into: their discs grow
inside the fixed outlines to the bag's filling pressure.  The fill then grows around
them inside the walls, the bags are released (their links switched on), and the
specimen is consolidated isotropically to σ3 with frictionless discs until it is in
equilibrium; friction is then restored (docs/design.md, "The bag is a material").
An unconfined test (σ3 = 0) only seats the top and bottom walls on the bags.
"""
from __future__ import annotations

import math
import os

import numpy as np

from bagmodel import contacts as ct
from bagmodel import yade_adapter as ya

from yade import O, Vector3, utils

from .build import WALL_THICKNESS

STIFFEN_INCREMENTS = 20    # the contact k rises by (k_test / k_prep)^(1/20) per increment
STIFFEN_CHUNK = 500        # steps per increment, and per equilibrium check after the last


class PreparePhase:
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
        groups = [("bag%d" % k, ids) for k, ids in enumerate(self.state.bag_disc_ids)]
        scale = {g: self.state.layout.growth_start for g, _ in groups}
        if groups:
            self._grow_groups(groups, scale, self.p.bag.filling_pressure_Pa)
        if self.state.fill_ids:
            scale["fill"] = self.state.layout.growth_start
            self._grow_groups([("fill", self.state.fill_ids)], scale,
                              self.p.numerics.growth_stop_fraction * self.sigma3)
        self.state.growth_scale = scale
        self.state.growth_pressure_kPa = {g: self.group_pressure(g) / 1e3 for g in scale}
        self.log("growth: final scale " + ", ".join(f"{g} {v:.3f}" for g, v in scale.items()) +
                 "; boundary pressure " + ", ".join(f"{g} {v:.1f} kPa" for g, v in
                                                    self.state.growth_pressure_kPa.items()))
        self.check_sane("growth")

    def _grow_groups(self, groups, scale, p_stop):
        """Grow each group by 40 equal increments until its boundary pressure passes p_stop (Pa)."""
        p = self.p.numerics
        n_inc = 40
        s0 = self.state.layout.growth_start
        t, rho = self.p.geometry.thickness_m, self.p.contacts.density_kg_per_m3
        radius = dict(zip(self.state.disc_ids, self.state.disc_radius))
        growing = {g: True for g, _ in groups}
        per = max(1, self.p.preparation_budgets()[0] // (n_inc + 5))
        for k in range(1, n_inc + 1):
            for g, ids in groups:
                if not growing[g]:
                    continue
                scale[g] = s0 + (1 - s0) * k / n_inc
                for i in ids:
                    ya.set_disc_radius(O.bodies[i], radius[i] * scale[g], rho, t)
            # the collider does not see radius changes: force new bounds and a full sort
            ya.engine("collider").doSort = True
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
        ids = self.state.bag_particle_ids[k]
        f = sum(O.forces.f(i).norm() for i in ids)
        return f / (float(np.sum(self.state.layout.bags[k].link_rest_length)) * t)

    def set_friction(self, on):
        """Friction on (every pair its μ, bagmodel.contacts.pair_table; Table 1: 0.29 for
        discs and walls) or off (the preparation's frictionless stage), for new contacts
        and existing ones (:meth:`bagmodel.yade_adapter.FrictionSwitch.switch`).  The disc
        and wall materials' angles say which, for a scene saved and loaded."""
        kinds = ct.kind_materials(self.p.contacts)
        for kind in ("particle", "wall"):
            O.materials[self.state.mats[kind]].frictionAngle = math.atan(kinds[kind].mu if on else 0.0)
        self.friction.switch(on)

    def release_bags(self):
        for ids in self.state.bag_particle_ids:
            for i in ids:
                b = O.bodies[i]
                b.dynamic = True
                b.state.blockedDOFs = "zXYZ"
                b.state.vel = Vector3(0, 0, 0)
        if self.links:
            self.links.active = True
        # interior discs are inside their own bag's polygon: checked during the run
        self.state.interior_paths = True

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
        budget = self.p.preparation_budgets()[1]
        done = 0
        friction_on = False
        self.meter.take_mean_forces()
        while True:
            err, unb, (s1, sl, sr) = self.hold(chunk, "consolidation")
            done += chunk
            # frictionless stage: the stress target and equilibrium (a dense packing);
            # it may take up to half the step budget, then friction is restored anyway
            if err < p.stress_tol and (unb < p.unbalanced_tol or
                                       (not friction_on and done >= budget // 2)):
                if friction_on:
                    break
                self.set_friction(True)
                friction_on = True
                self.state.fill_state_frictionless = dict(steps=done, stress_error=err, unbalanced=unb)
                self.log(f"consolidated (frictionless) after {done} steps: stress error {err:.3%}, "
                         f"unbalanced {unb:.3g}; friction restored")
                continue
            if done >= budget:
                if not friction_on:
                    self.set_friction(True)
                self.log(f"warning: consolidation stopped at {done} steps with stress error {err:.2%}, "
                         f"unbalanced force {unb:.3g} (targets {p.stress_tol:.2%}, {p.unbalanced_tol})")
                break
        self.state.consolidation_error = err
        self.state.consolidation_unbalanced = unb
        self.log(f"consolidation done after {done} steps: sigma1={s1 / 1e3:.2f} kPa "
                 f"sigma3={0.5 * (sl + sr) / 1e3:.2f} kPa unbalanced={unb:.3g}")

    def stress_error(self, stresses):
        """Largest relative deviation of wall stresses (σ_top, σ_left, σ_right; Pa) from σ3."""
        return max(abs(s - self.sigma3) for s in stresses) / self.sigma3

    def hold(self, steps, phase):
        """Run ``steps`` with the servo on; then (stress error, unbalanced force, the
        interval-mean wall stresses (Pa)) of that interval.  A blow-up stops the run."""
        self.run(steps, phase)
        stresses = self.mean_stresses()     # means over the interval, not snapshots
        err = self.stress_error(stresses)
        unb = utils.unbalancedForce()
        self.check_sane(phase)
        return err, unb, stresses

    def stiffen(self):
        """Raise the contact stiffness from the preparation's to the test's, at σ3.

        Only for a preset that prepares with other contacts (``prep_stiffness_scale``,
        :meth:`bagmodel.parameters.Preset.preparation`); otherwise nothing happens.  The
        specimen is grown and consolidated with the preparation's contacts, whose overlaps
        let the discs reach full size at the density the preset is meant to have.  Then,
        friction on and the servo holding σ3 on all four walls, every contact's k_n and k_s
        (existing contacts and the materials new ones take) go geometrically from the
        preparation's to the test's in STIFFEN_INCREMENTS increments of STIFFEN_CHUNK steps
        each, at the test's stable time step; the specimen is then held until the wall
        stresses (means over STIFFEN_CHUNK steps) and the unbalanced force are back within
        stress_tol and unbalanced_tol, for at most consolidation_max_steps more steps (its
        physical time: Preset.budget_steps).  Overlaps shrink by the stiffness ratio; the packing,
        the bags' fill and the links are those of the preparation.  The state before and
        after is kept (soft_prepared_state, then prepared_state at the start of shear).
        """
        soft = self.p.preparation()
        if soft is self.p:
            return
        st, p = self.state, self.p.numerics
        t = self.p.geometry.thickness_m
        st.soft_prepared_state = self.preparation_state()
        dt_prep = st.dt
        st.dt = ct.time_step(self.p)
        O.dt = st.dt
        n, chunk = STIFFEN_INCREMENTS, STIFFEN_CHUNK
        if self.servo is not None:
            self.servo.active = {w: True for w in self.servo.walls}
        before = soft.contacts
        for j in range(1, n + 1):
            now = ct.between(soft.contacts, self.p.contacts, j / n)
            ya.set_contact_stiffness(st.mats, now, before, t)
            before = now
            self.run(chunk, "stiffening")
            self.check_sane("stiffening")
        if self.servo is not None:
            self.servo.kn_min = ct.wall_kn_min(self.p.contacts, t)
        held = 0
        budget = self.p.budget_steps(p.consolidation_max_steps, st.dt)
        self.meter.take_mean_forces()
        while True:
            err, unb, _ = self.hold(chunk, "stiffening")
            held += chunk
            if (err < p.stress_tol and unb < p.unbalanced_tol) or held >= budget:
                break
        done = n * chunk + held
        ratio = self.p.contacts.particle_particle.kn / soft.contacts.particle_particle.kn
        st.stiffening = dict(steps=done, stress_error=err, unbalanced=unb, dt_prep_s=dt_prep, dt_s=st.dt,
                             kn_ratio=ratio, hold_budget_steps=budget,
                             converged=bool(err < p.stress_tol and unb < p.unbalanced_tol))
        self.log(f"stiffened: contact k x {ratio:g} in {n} increments, dt {dt_prep:.3e} -> {st.dt:.3e} s, "
                 f"held {done} steps: stress error {err:.3%}, unbalanced {unb:.3g}"
                 + ("" if st.stiffening["converged"] else " (warning: step budget reached before equilibrium)"))

    def seat_unconfined(self):
        """Unconfined test: bring top and bottom walls to the bags, no side support."""
        self.set_friction(True)
        ys = [O.bodies[i].state.pos[1] for ids in self.state.bag_particle_ids for i in ids]
        r = self.state.layout.bag_particle_radius
        top, bot = O.bodies[self.state.walls["top"]], O.bodies[self.state.walls["bottom"]]
        top.state.pos = Vector3(0, max(ys) + r + WALL_THICKNESS / 2, 0)
        bot.state.pos = Vector3(0, min(ys) - r - WALL_THICKNESS / 2, 0)
        self.run(max(500, self.p.preparation_budgets()[0] // 4), "consolidation")
        self.check_sane("consolidation")
