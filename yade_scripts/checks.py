"""Phase checks of a biaxial case: stop a run that has become unphysical.

:class:`SceneChecks` is one part of :class:`yade_scripts.scene.BiaxialTest`.
:meth:`~SceneChecks.check_sane` runs after every growth increment, consolidation chunk
and shear record, and raises :class:`BlowUp` with a message that says what went wrong
(the run then ends with status "blowup" and exit code 3, partial outputs kept).
"""
from __future__ import annotations

import math

import numpy as np
from matplotlib.path import Path

from yade import O, utils

from .build import WALL_THICKNESS

KE_SURGE = 100.0           # blow-up when kinetic energy > 100 x 1/2 M v_max^2


class BlowUp(RuntimeError):
    """The simulation became unphysical; the message says how."""


class SceneChecks:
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
        pos = np.array([(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]) for i in self.state.disc_ids])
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
        if self.links and self.state.interior_paths:
            bp = self.links.read()
            off = 0
            for k, ids in enumerate(self.state.bag_disc_ids):
                n_bp = len(self.state.bag_particle_ids[k])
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
