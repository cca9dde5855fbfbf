"""Phase 3 of a biaxial case: shear and record.

:class:`ShearPhase` is one part of :class:`yade_scripts.scene.BiaxialTest`.  Bottom
wall fixed, top wall lowered at the preset's axial strain rate (reached over a short
ramp), side walls held at σ3.  Every ``record_every`` steps one row of the record
(:mod:`bagmodel.series`) is appended: wall stresses and bag tensions are means over the
interval, not snapshots.  Per-link tension profiles are kept at fixed strains, and
legacy VTK files are written from Python when asked (they survive checkpoint reloads).
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from bagmodel import control, interfaces, series, stop_rule
from bagmodel import yade_adapter as ya
from bagmodel.bag_stress import bag_axis_deg, polygon_area, stress_from_branch_force_sum

from yade import O, Vector3, utils

PROFILE_STRAINS = (0.02, 0.04, 0.08, 0.15)   # nominal ε1 of the per-link tension profiles
RAMP_EPS1 = 0.005          # the top wall reaches full speed over the first 0.5 % of ε1
VTK_EVERY_RECORDS = 5


class ShearPhase:
    def start_shear(self):
        """Switch to shear: bottom fixed, top wall lowered at the preset rate, sides hold σ3."""
        p = self.p.numerics
        self.newton.damping = p.shear_local_damping
        if self.servo is not None:
            self.servo.active["top"] = self.servo.active["bottom"] = False
            for name in ("top", "bottom"):
                O.bodies[self.state.walls[name]].state.vel = Vector3(0, 0, 0)
        if self.tsc is not None:
            self.tsc.stressMask = 1
            self.tsc.wall_top_activated = False
            self.tsc.wall_bottom_activated = False
            for name in ("top", "bottom"):
                O.bodies[self.state.walls[name]].state.vel = Vector3(0, 0, 0)
        if self.links:
            self.links.new_breaks = 0
            self.state.broken_at_start = self.links.broken()
        self.state.w0, self.state.h0 = self.box()
        self.state.area0 = self.state.w0 * self.state.h0
        self.state.strain_rate = p.axial_strain_rate_per_s
        v = self.state.strain_rate * self.state.h0
        self.top_driver.velocity = v
        ramp = int(math.ceil(RAMP_EPS1 * self.state.h0 / (v * self.state.dt)))
        self.top_driver.ramp_steps = ramp
        self.top_driver.steps = 0
        # the ramp covers half the distance of full speed over its steps
        self.state.shear_total = int(math.ceil(p.eps1_max * self.state.h0 / (v * self.state.dt) + ramp / 2))
        self.state.shear_done = 0
        self.state.next_profile = 0
        self.log(f"shear: h0={self.state.h0:.4f} m w0={self.state.w0:.4f} m, strain rate {self.state.strain_rate:.3g}/s "
                 f"(top wall {v:.3g} m/s), {self.state.shear_total} steps to eps1={p.eps1_max:.0%}")
        self.state.prepared_state = self.preparation_state()
        ps = self.state.prepared_state
        self.log("prepared: bag area fraction " + ", ".join(f"{x:.3f}" for x in ps["bag_area_fraction"]) +
                 (f", fill {ps['fill_area_fraction']:.3f}" if ps["fill_area_fraction"] is not None else "") +
                 "; mean link tension " + ", ".join(f"{x:.0f}" for x in ps["T_start_N_per_m"]) +
                 " N/m; slack links " + ", ".join(f"{x:.1%}" for x in ps["slack_link_fraction"]))
        self.meter.take_mean_forces()
        if self.links:
            self.links.take_mean_tension()
        self.state.bag_centroids0 = [ya.positions_xy(ids).mean(axis=0).tolist()
                                     for ids in self.state.bag_particle_ids]
        self.record()

    def shear(self, checkpoint=None):
        """Run (or continue) shear to ε1 = eps1_max, or until the preset's stop rule
        (bagmodel/stop_rule.py) fires after a record.  checkpoint(): called between records."""
        p = self.p.numerics
        rule = stop_rule.from_numerics(p)
        t_last = t_start = time.time()
        done0 = self.state.shear_done
        n_total = self.state.shear_total
        while self.state.shear_done < n_total:
            n = min(p.record_every, n_total - self.state.shear_done)
            self.run(n, "shear")
            self.state.shear_done += n
            self.record()
            eps1 = self.state.records["eps1"][-1]
            while self.state.next_profile < len(PROFILE_STRAINS) and \
                    eps1 >= PROFILE_STRAINS[self.state.next_profile] - 1e-9:
                self.save_profile(PROFILE_STRAINS[self.state.next_profile])
                self.state.next_profile += 1
            self.check_sane("shear")
            stop = rule is not None and stop_rule.fires_at_last(self.state.records, rule)
            if stop:
                self.state.stopped_at_eps1 = float(eps1)
                self.log(f"stop rule: the running mean has stayed {rule.drop_fraction:.0%} below failure "
                         f"over {rule.strain_margin:.0%} of eps1; shear ends at eps1={eps1:.4f} "
                         f"({self.state.shear_done}/{n_total} steps)")
            now = time.time()
            if now - t_last >= p.progress_s or self.state.shear_done >= n_total or stop:
                rate = (self.state.shear_done - done0) / max(now - t_start, 1e-9)
                eta = (n_total - self.state.shear_done) / max(rate, 1e-9)
                self.log(f"progress: eps1={eps1:.4f} deviator={self.state.records['deviator_kPa'][-1]:.1f} kPa "
                         f"T_mid={self.state.records['T_mid_N_per_m'][-1]:.1f} N/m "
                         f"broken={self.state.records['broken_links'][-1]} "
                         f"{rate:.0f} steps/s ETA {eta:.0f} s")
                t_last = now
            if stop:
                break
            if checkpoint is not None and self.state.shear_done < n_total:
                checkpoint()
        if self.state.next_profile < len(PROFILE_STRAINS):
            self.save_profile(self.state.records["eps1"][-1])
            self.state.next_profile = len(PROFILE_STRAINS)

    def record(self):
        """Append one row of series.csv (columns: bagmodel.series.COLUMNS, in that order)."""
        st = self.state
        w, h = self.box()
        s1, sl, sr = self.mean_stresses()
        s3 = 0.5 * (sl + sr)
        eps1, eps_v = series.shear_strains(w, h, st.w0, st.h0)
        T = self.links.take_mean_tension() if self.links else np.zeros(0)
        unb = utils.unbalancedForce()
        # the inertial number at σ3 (the mean stress where there is no confinement)
        stress_ref = self.sigma3 if self.sigma3 > 0 else max(0.5 * (s1 + s3), 1.0)
        row = dict(
            step=O.iter, time_s=O.time, eps1=eps1, eps_v=eps_v,
            sigma1_kPa=s1 / 1e3, sigma3_kPa=s3 / 1e3, sigma3_left_kPa=sl / 1e3, sigma3_right_kPa=sr / 1e3,
            deviator_kPa=(s1 - s3) / 1e3,
            T_mid_N_per_m=float(T[self.n_bags // 2]) if self.n_bags else 0.0,
            broken_links=self.links.broken() if self.links else 0,
            # no contact force anywhere (a free bag before the walls touch it): 0/0 in
            # YADE, recorded as 0 -- nothing is out of balance
            unbalanced_force=unb if math.isfinite(unb) else 0.0,
            inertial_number=control.inertial_number(st.strain_rate, self.d50(),
                                                    self.p.contacts.density_kg_per_m3, stress_ref),
            kinetic_energy_J=utils.kineticEnergy(),
            T_link_max_N_per_m=self.links.take_max_tension() if self.links else 0.0,
            slack_links=self.links.slack() if self.links else 0)
        for k in range(self.n_bags):
            row[series.bag_tension_column(k)] = float(T[k])
        if self.n_bags:
            row.update(self.wrapped_soil_row())
        R = st.records
        if not R["step"]:
            series.check_row(row, self.n_bags, len(self.interface_pairs))
        for name, value in row.items():
            R[name].append(value)
        if self.vtk_dir and (len(R["step"]) - 1) % VTK_EVERY_RECORDS == 0:
            self.write_vtk()

    def wrapped_soil_row(self):
        """The per-bag and per-interface columns of a record (bagmodel.series.BAG_COLUMNS,
        INTERFACE_COLUMNS) at the current state: each bag's wrapped soil (Love–Weber stress of
        its discs over its bag-particle polygon) and long axis; each interface's normal and
        shear force, its fabric-on-fabric part and the slip of its bags.  It only reads the
        scene.  Its wall time is counted as the pseudo-engine ``record_wrapped_soil``."""
        t0 = time.perf_counter()
        st = self.state
        t = self.p.geometry.thickness_m
        xy = [ya.positions_xy(ids) for ids in st.bag_particle_ids]
        axes = [bag_axis_deg(p) for p in xy]
        sums = ya.branch_force_sums(st.bag_disc_ids)
        row = {}
        for k in range(self.n_bags):
            sxx, syy, sxy = stress_from_branch_force_sum(sums[k], polygon_area(xy[k]), t)
            for name, v in zip(series.bag_columns(k), (sxx / 1e3, syy / 1e3, sxy / 1e3, axes[k])):
                row[name] = v
        if self.n_bags > 1:
            if st.bag_owner is None:
                owner = np.full(len(O.bodies), -1, int)
                for k in range(self.n_bags):
                    owner[np.asarray(st.bag_particle_ids[k], int)] = k
                    owner[np.asarray(st.bag_disc_ids[k], int)] = k
                st.bag_owner = owner
            particles = [i for ids in st.bag_particle_ids for i in ids]
            pairs = self.interface_pairs
            total, fabric = ya.forces_between_bags(st.bag_owner, particles, [(a, b) for a, b, _ in pairs])
            c = [p.mean(axis=0) for p in xy]
            c0 = st.bag_centroids0 or c
            for j, (a, b, joint) in enumerate(pairs):
                # a bed joint lies along the bags' long axis; a head joint along their short
                # axis, its normal along the long axis from bag a to bag b
                ax = interfaces.joint_axis_deg(axes[a], axes[b], joint)
                normal, shear = interfaces.resolve(total[j], ax, t)
                normal_fabric, _ = interfaces.resolve(fabric[j], ax, t)
                values = (normal / 1e3, shear / 1e3, interfaces.slip(c[a], c[b], c0[a], c0[b], ax),
                          normal_fabric / 1e3)
                for name, v in zip(series.interface_columns(j), values):
                    row[name] = v
        per = st.phase_engine_s.setdefault("shear", {})
        per["record_wrapped_soil"] = per.get("record_wrapped_soil", 0.0) + time.perf_counter() - t0
        return row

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
            for k, ids in enumerate(self.state.bag_disc_ids):
                n_bp = len(self.state.bag_particle_ids[k])
                area = polygon_area(bp[off:off + n_bp])
                bag_area += area
                discs = sum(math.pi * O.bodies[i].shape.radius ** 2 for i in ids)
                bag_frac.append(discs / area)
                intact = self.links.intact[off:off + n_bp]
                T0.append(float(T[off:off + n_bp].mean()))
                slack.append(float(((T[off:off + n_bp] <= 0.0) & intact).sum() / max(intact.sum(), 1)))
                off += n_bp
        fill = None
        if self.state.fill_ids and not self.unconfined:
            fill_area = sum(math.pi * O.bodies[i].shape.radius ** 2 for i in self.state.fill_ids)
            fill = fill_area / (w * h - bag_area)
        return dict(bag_area_fraction=bag_frac, T_start_N_per_m=T0, slack_link_fraction=slack,
                    fill_area_fraction=fill,
                    bag_area_fraction_of_specimen=(bag_area / (w * h)) if not self.unconfined else None)

    def write_vtk(self):
        """Spheres (radius, kind) and sphere–sphere contacts (normal force, N) as legacy VTK
        files <vtk_dir>/soilbag-{spheres,intrs}-<step>.vtk, for ParaView.

        Each file is written in a hidden temporary folder and renamed into place, so a file
        in vtk_dir is always complete, also after a kill (a resumed run rewrites the
        records after its checkpoint, the same files with the same bytes)."""
        import shutil
        import tempfile
        from yade.export import VTKExporter
        os.makedirs(self.vtk_dir, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=".tmp-", dir=self.vtk_dir)
        try:
            ex = VTKExporter(os.path.join(tmp, "soilbag"))
            ids = self.state.disc_ids + [i for b in self.state.bag_particle_ids for i in b]
            ex.exportSpheres(ids=ids, what={"radius_m": "b.shape.radius",
                                            "is_bag_particle": "b.material.label == 'bag'"},
                             numLabel=O.iter)
            idset = set(ids)
            pairs = [(i.id1, i.id2) for i in O.interactions if i.isReal and i.id1 in idset and i.id2 in idset]
            if pairs:
                ex.exportInteractions(ids=pairs, what={"fn_N": "i.phys.normalForce.norm()"}, numLabel=O.iter)
            for name in sorted(os.listdir(tmp)):
                os.replace(os.path.join(tmp, name), os.path.join(self.vtk_dir, name))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def d50(self):
        """Median disc diameter d50 (m) of the scene's discs at full size."""
        if self.state.d50_m is None:
            self.state.d50_m = 2 * float(np.median(self.state.disc_radius))
        return self.state.d50_m

    def save_profile(self, target):
        """Per-link tension around each bag at the current ε1 (target: the nominal ε1)."""
        if not self.links:
            return
        pos = self.links.read()
        mid = 0.5 * (pos[self.links.first] + pos[self.links.second])
        self.state.profiles.append(dict(eps1_target=float(target), eps1=float(self.state.records["eps1"][-1]),
                                  bag=self.links.bag_of_link.copy(), mid=mid,
                                  tension=self.links.tension.copy(), intact=self.links.intact.copy()))

