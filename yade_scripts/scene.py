"""The biaxial test on stacked soilbags as a YADE scene (paper §4.3; docs/design.md, "The test and the specimen").

:class:`BiaxialTest` runs one case, in phases that each live in their own module:

=====================  ==========================================================
``build.py``           the scene: walls, discs, bag particles, engines
``prepare.py``         bags filled, fill grown, bags released, consolidation to σ3,
                       contacts stiffened to the test's (if prepared soft)
``shear.py``           shear at the axial strain rate, records, profiles, VTK
``checks.py``          blow-up checks (:class:`BlowUp`)
=====================  ==========================================================

What a checkpoint must carry besides the YADE scene file is one dataclass,
:class:`CaseState`; the Python engines (servo, links, meter, top-wall driver) are
rebuilt from it and restored from their own ``state()`` after a reload.

    test = BiaxialTest(preset, delta_deg=30, sigma3_kPa=100)
    test.build(); test.grow(); test.consolidate(); test.stiffen(); test.start_shear(); test.shear()
    test.state.records["deviator_kPa"]
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from bagmodel import control, series
from bagmodel.geometry import interface_pairs
from bagmodel import yade_adapter as ya
from bagmodel.strength import failure_state

from yade import O

from .build import WALL_THICKNESS, BuildPhase
from .checks import BlowUp, SceneChecks
from .prepare import PreparePhase
from .shear import PROFILE_STRAINS, ShearPhase

__all__ = ["BiaxialTest", "BlowUp", "CaseState", "PROFILE_STRAINS", "WALL_THICKNESS"]


@dataclass
class CaseState:
    """The Python side of a case that a checkpoint saves beside the YADE scene.

    Units SI; ids are YADE body ids.  None means "not reached yet"."""
    records: dict                                # series.csv columns -> values (bagmodel.series)
    profiles: list = field(default_factory=list)  # per-link tension profiles at PROFILE_STRAINS
    phase_steps: dict = field(default_factory=dict)  # steps run per phase
    phase_wall_s: dict = field(default_factory=dict)  # wall time (s) of the steps of each phase
    phase_engine_s: dict = field(default_factory=dict)  # phase -> engine label -> YADE execTime (s)
    phase_collider_runs: dict = field(default_factory=dict)  # phase -> times the collider really collided
    phase_done: str | None = None                # last finished phase: "consolidation", "shear"
    # build
    dt: float | None = None                      # time step (s)
    layout: object = None                        # bagmodel.geometry.SpecimenLayout
    mats: dict | None = None                     # kind -> YADE material id
    rho_bag: float | None = None                 # bag particle density (kg/m3) after density scaling
    walls: dict | None = None                    # wall name -> body id
    disc_ids: list = field(default_factory=list)  # all discs (bags' first, then the fill)
    disc_radius: list = field(default_factory=list)  # full-size radius (m) of each disc
    bag_disc_ids: list = field(default_factory=list)  # per bag, its discs
    fill_ids: list = field(default_factory=list)
    bag_particle_ids: list = field(default_factory=list)  # per bag, its bag particles in ring order
    d50_m: float | None = None
    bag_owner: object = None                     # body id -> bag (bag particles and wrapped discs), −1 else
    bag_centroids0: list | None = None           # per bag, its bag particles' centroid at the start of shear (m)
    # preparation
    interior_paths: bool | None = None           # True once the bags are released (escape check on)
    growth_scale: dict | None = None             # group -> final radius scale
    growth_pressure_kPa: dict | None = None      # group -> boundary pressure at the end of growth
    consolidation_error: float | None = None     # relative stress error at the end
    consolidation_unbalanced: float | None = None
    fill_state_frictionless: dict | None = None  # steps, stress error, unbalanced of the frictionless stage
    stiffening: dict | None = None               # PreparePhase.stiffen(): what it did (None: not run yet)
    soft_prepared_state: dict | None = None      # preparation_state() before stiffening (prepared soft)
    prepared_state: dict | None = None           # ShearPhase.preparation_state() at the start of shear
    # shear
    w0: float | None = None                      # box width and height (m) at the start of shear
    h0: float | None = None
    area0: float | None = None
    strain_rate: float | None = None             # 1/s
    shear_total: int | None = None               # steps to eps1_max
    shear_done: int = 0
    next_profile: int = 0
    broken_at_start: int | None = None
    stopped_at_eps1: float | None = None         # ε1 where the preset's stop rule ended the shear

    @property
    def built(self):
        return self.layout is not None


class BiaxialTest(BuildPhase, PreparePhase, ShearPhase, SceneChecks):
    """One case: δ (degrees), σ3 (kPa; 0 = unconfined), n_bags (3, the paper's stack; 1 to 6; or 0 for the
    unbagged calibration), the packing seed.  ``log`` takes one line of text;
    ``vtk_dir`` turns on legacy VTK output at records."""

    def __init__(self, preset, delta_deg, sigma3_kPa, n_bags=3, seed=1, log=print, vtk_dir=None):
        self.p = preset
        self.delta = float(delta_deg)
        self.sigma3 = float(sigma3_kPa) * 1e3          # Pa
        self.n_bags = int(n_bags)
        self.seed = int(seed)
        self.log = log
        self.vtk_dir = vtk_dir
        self.unconfined = self.sigma3 == 0.0
        # the bag-to-bag interfaces (a, b, "bed" | "head"): a column's (j, j + 1), running bond's
        # by course (bagmodel.geometry.interface_pairs); series.csv has one set of columns each
        self.interface_pairs = interface_pairs(preset.geometry, self.n_bags) if self.n_bags > 1 else []
        self.state = CaseState(records=series.empty_records(self.n_bags, len(self.interface_pairs)))
        self.wall_start = time.time()

    # ------------------------------------------------------------------ checkpoints
    def checkpoint_state(self):
        """What a checkpoint pickles beside the YADE scene: the CaseState and the engines' state."""
        return {"case": self.state, "iter": O.iter, "engines": {
            "links": self.links.state() if self.links else None,
            "servo": self.servo.state() if self.servo else None,
            "meter": self.meter.state(),
            "top_velocity": self.top_driver.velocity,
            "top_ramp": (self.top_driver.ramp_steps, self.top_driver.steps),
        }}

    def restore_state(self, st):
        """Continue from :meth:`checkpoint_state` after the YADE scene it belongs to was loaded."""
        self.state = st["case"]
        self.make_python_engines()
        e = st["engines"]
        if self.links and e["links"] is not None:
            self.links.restore(e["links"])
        if self.servo and e["servo"] is not None:
            self.servo.restore(e["servo"])
        self.meter.restore(e["meter"])
        self.top_driver.velocity = e["top_velocity"]
        self.top_driver.ramp_steps, self.top_driver.steps = e["top_ramp"]

    # ------------------------------------------------------------------ measurements
    def wall_pos(self, name):
        return O.bodies[self.state.walls[name]].state.pos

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
        xs = [O.bodies[i].state.pos[0] for ids in self.state.bag_particle_ids for i in ids]
        return max(xs) - min(xs)

    def stresses(self):
        """(σ1, σ3_left, σ3_right) in Pa from the wall forces of this step (compression positive)."""
        f = O.forces.f
        w = self.state.walls
        F = {"top": f(w["top"])[1], "bottom": -f(w["bottom"])[1]}
        if not self.unconfined:
            F.update(left=-f(w["left"])[0], right=f(w["right"])[0])
        width, height = self.box()
        return control.wall_stresses(F, width, height, self.p.geometry.thickness_m,
                                     confined=not self.unconfined)

    def mean_stresses(self):
        """(σ1, σ3_left, σ3_right) in Pa averaged over the steps since the last call."""
        F = self.meter.take_mean_forces()
        if F is None:
            return self.stresses()
        w, h = self.box()
        return control.wall_stresses(F, w, h, self.p.geometry.thickness_m, confined=not self.unconfined)

    def run(self, n, phase):
        """Run n steps in this thread and count them to ``phase``.

        A loop of O.step(), not O.run(n, True): O.run returns on YADE's 40 ms polling
        grid, so a call costs at least 40 ms whatever n (measured: 11 steps of an empty
        scene 40.8 ms by O.run, 0.02 ms by O.step; docs/benchmarks.md).  The engines and
        their order are the same, and so are the results (tests/test_preparation.py)."""
        st = self.state
        step = O.step
        O.timingEnabled = True            # execTime per engine: where a case's time goes
        before = ya.engine_clock()
        collider = ya.engine("collider")
        sorts = collider.numAction if collider is not None else 0
        t0 = time.perf_counter()
        for _ in range(int(n)):
            step()
        if collider is not None:
            runs = st.__dict__.setdefault("phase_collider_runs", {})     # absent in older checkpoints
            runs[phase] = runs.get(phase, 0) + max(collider.numAction - sorts, 0)
        st.phase_wall_s[phase] = st.phase_wall_s.get(phase, 0.0) + time.perf_counter() - t0
        per = st.phase_engine_s.setdefault(phase, {})
        for label, ns in ya.engine_clock().items():
            per[label] = per.get(label, 0.0) + max(ns - before.get(label, 0), 0) * 1e-9
        st.phase_steps[phase] = st.phase_steps.get(phase, 0) + int(n)

    def failure(self):
        """(index, kind) of the quasi-static failure point (bagmodel/strength.py)."""
        f = failure_state({k: np.asarray(v, float) for k, v in self.state.records.items()})
        return f["failure_index"], f["failure"]

    def contact_snapshot(self):
        """Bodies and contact forces at the current state (for the force-network figure)."""
        ids = self.state.disc_ids + [i for ids in self.state.bag_particle_ids for i in ids]
        kind = np.array(["fill"] * len(self.state.disc_ids) + ["bag_particle"] * (len(ids) - len(self.state.disc_ids)),
                        dtype=object)
        bag_of = np.full(len(ids), -1)
        index = {b: j for j, b in enumerate(ids)}
        for k, dids in enumerate(self.state.bag_disc_ids):
            for d in dids:
                kind[index[d]] = "bag_disc"
                bag_of[index[d]] = k
        off = len(self.state.disc_ids)
        for k, bids in enumerate(self.state.bag_particle_ids):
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
                    walls=dict(self.state.walls))

