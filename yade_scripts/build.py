"""Phase 1 of a biaxial case: build the YADE scene (bodies, engines, Python engines).

:class:`BuildPhase` is one part of :class:`yade_scripts.scene.BiaxialTest`; it
creates the walls (fitted to the rotated stack, or the square of
``geometry.specimen = "square"``), the discs of the bags and of the fill at their
growth-start size, the bag particles (fixed until the bags are released; each bag
its own material), and the engine list of :func:`bagmodel.yade_adapter.biaxial_engines`
with every pair's friction as written (:func:`bagmodel.yade_adapter.install_pair_friction`).
Side walls are held by the PI wall servo (``numerics.servo = "pi"``, every preset) or by YADE's
TriaxialStressController (``"tsc"``); an unconfined test (σ3 = 0) has no side walls.
"""
from __future__ import annotations

import numpy as np

from bagmodel import contacts as ct
from bagmodel import geometry
from bagmodel import yade_adapter as ya

from yade import O

WALL_THICKNESS = 0.05      # m, the Box walls' thickness (their inner faces bound the specimen)


class BuildPhase:
    def build(self):
        """Create the scene of this case from its layout (bagmodel.geometry.build_specimen)."""
        p, g = self.p, self.p.geometry
        st = self.state
        O.reset()
        prep = p.preparation()            # the contacts the specimen is prepared with
        st.dt = ct.time_step(prep)
        st.layout = L = geometry.build_specimen(g, self.n_bags, self.delta, self.seed,
                                                with_fill=not self.unconfined)
        st.mats = mats = ya.make_materials(prep, n_bags=len(L.bags))     # one bag-particle material per bag
        t = g.thickness_m
        rho = p.contacts.density_kg_per_m3
        st.rho_bag = rho * p.numerics.bag_density_scale
        st.walls = ya.add_walls(L.width, L.height, mats["wall"], sides=not self.unconfined,
                                wall_thickness=WALL_THICKNESS, depth=t)
        s = L.growth_start
        st.disc_ids, st.disc_radius, st.bag_disc_ids = [], [], []
        for b in L.bags:
            ids = [ya.add_disc(x, y, r * s, mats["particle"], rho, t) for (x, y), r in zip(b.discs, b.disc_radii)]
            st.bag_disc_ids.append(ids)
            st.disc_ids += ids
            st.disc_radius += list(b.disc_radii)
        st.fill_ids = [ya.add_disc(x, y, r * s, mats["particle"], rho, t)
                       for (x, y), r in zip(L.fill, L.fill_radii)]
        st.disc_ids += st.fill_ids
        st.disc_radius += list(L.fill_radii)
        st.bag_particle_ids = [[ya.add_disc(x, y, L.bag_particle_radius, mats[f"bag{k}"], st.rho_bag, t,
                                            dynamic=False) for x, y in b.outline] for k, b in enumerate(L.bags)]
        side = None if self.unconfined else p.numerics.servo
        tsc = None
        if side == "tsc":
            w = st.walls
            tsc = dict(wall_left_id=w["left"], wall_right_id=w["right"], wall_bottom_id=w["bottom"],
                       wall_top_id=w["top"], wall_back_id=w["back"], wall_front_id=w["front"],
                       wall_back_activated=False, wall_front_activated=False,
                       thickness=WALL_THICKNESS, internalCompaction=False, stressMask=3,
                       goal1=-self.sigma3, goal2=-self.sigma3, goal3=0.0,
                       max_vel=p.numerics.servo_max_vel_m_per_s, computeStressStrainInterval=1)
        # VTK output is written from Python at records (ShearPhase.write_vtk), not by a
        # VTKRecorder engine: YADE 2023.02's VTKRecorder segfaults in its first write
        # after a checkpoint reload (O.load); a Python exporter survives reloads
        O.engines = ya.biaxial_engines(side, bool(self.n_bags), tsc, damping=p.numerics.prep_local_damping)
        # each pair's friction as written: a MatchMaker on the material ids, switched off and on
        # by the preparation (set_friction: ya.FrictionSwitch)
        ya.install_pair_friction(mats, p.contacts)
        O.dt = st.dt
        self.make_python_engines()
        st.interior_paths = None
        n_bp = sum(len(i) for i in st.bag_particle_ids)
        self.log(f"scene: {len(st.disc_ids)} discs ({len(st.fill_ids)} fill), {n_bp} bag particles, "
                 f"{self.n_bags} bags, delta={self.delta:g} deg, sigma3={self.sigma3 / 1e3:g} kPa; "
                 f"area fraction bag {L.area_fraction_bag:.3f} fill {L.area_fraction_fill:.3f}; "
                 f"dt={st.dt:.3e} s")

    def contacts_now(self):
        """The contacts the scene has now: the preparation's until :meth:`stiffen` ran, then the test's."""
        return self.p.contacts if self.state.stiffening is not None else self.p.preparation().contacts

    def make_python_engines(self):
        """(Re)create the Python objects the scene's PyRunners call, and register them.

        Called after build() and after a checkpoint is loaded: a saved scene keeps
        its PyRunner commands but not the Python objects behind them.
        """
        p, st = self.p, self.state
        t = p.geometry.thickness_m
        self.friction = ya.FrictionSwitch(st.mats, p.contacts)
        ya.register("friction", self.friction)
        self.servo = None
        if not self.unconfined and p.numerics.servo == "pi":
            w = st.walls
            loaded = {"left": self.loaded_height, "right": self.loaded_height,
                      "top": self.loaded_width, "bottom": self.loaded_width}
            self.servo = ya.WallServo(
                {"left": (w["left"], 0, -1), "right": (w["right"], 0, 1),
                 "bottom": (w["bottom"], 1, -1), "top": (w["top"], 1, 1)},
                goal_Pa=self.sigma3, tau_steps=p.numerics.servo_tau_steps,
                max_vel=p.numerics.servo_max_vel_m_per_s, length_of=lambda n: loaded[n](),
                thickness=t, kn_min=ct.wall_kn_min(self.contacts_now(), t))
            self.servo.active = {n: False for n in self.servo.walls}
            ya.register("servo", self.servo)
        self.links = None
        if self.n_bags:
            rests = [b.link_rest_length for b in st.layout.bags]
            k, eta = p.bag.link_constants(np.concatenate(rests), t)
            self.links = ya.BagLinks(st.bag_particle_ids, rests, k, eta, p.bag.tensile_strength_N_per_m * t)
            self.links.active = False
            ya.register("bag_links", self.links)
        meter_walls = {"top": (st.walls["top"], 1, 1), "bottom": (st.walls["bottom"], 1, -1)}
        if not self.unconfined:
            meter_walls.update(left=(st.walls["left"], 0, -1), right=(st.walls["right"], 0, 1))
        self.meter = ya.WallStressMeter(meter_walls)
        ya.register("meter", self.meter)
        self.top_driver = ya.TopWallDriver(st.walls["top"])
        ya.register("top_wall", self.top_driver)
        # the PyRunner(s) that run them in turn (bagmodel.yade_adapter.biaxial_engines)
        ya.register_python_engines(None if self.unconfined else p.numerics.servo, bool(self.n_bags))
        self.newton = ya.engine("newton")
        self.tsc = ya.engine("tsc")
