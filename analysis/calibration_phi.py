"""The fill's friction angle three ways: the paper's frictional box, a smooth box, no walls.

The paper calibrates φ in a biaxial box of the fill alone, with Table 1's particle–wall
friction (μ = 0.29).  Wall friction carries part of the load, so that φ is not the fill's
own.  Beside it the analysis reads, where they were run:

* ``frictional_box``: the calibration runs of the results folder itself (calib_s<σ3>),
  the envelope of their failure states with φ free (analysis.envelopes);
* ``smooth_box``: the same box with frictionless walls, the study ``calibration-smooth``
  in the sibling folder ``<results>-smooth`` (same preset, ``contacts.particle_wall.mu=0``);
* ``periodic``: a wall-free periodic cell of the fill (``periodic_s<σ3>_seed<N>`` folders
  in the results folder, yade_scripts/periodic.py): the mean over its runs of the peak φ,
  asin(q/(2σ3 + q)) (the fill is cohesionless), with the φ-free envelope and the
  critical-state φ beside it.

Which one enters the envelopes and Eq. (14) (PHI_USED, and why): the envelopes and the
Eqs. (14), (19), (4) columns keep the paper's procedure, φ of the frictional box, so that
c_sim stays comparable with the paper's c; the theory's own test uses the φ the wrapped
soil mobilised in the run (analysis.theory_inputs), because Eq. (14)'s φ_s is the wrapped
soil's.  The two wall-free measures say how far the box's walls move φ.
"""
from __future__ import annotations

import json
import math
import os
import re

from . import envelopes as _env
from .load import load_results

PHI_USED = "frictional_box"
PHI_USED_WHY = ("the paper's procedure (a biaxial box of the fill with Table 1's walls), so that c_sim "
                "compares with the paper's c; Eq. (14)'s own test takes the wrapped soil's measured φ")
PERIODIC_RE = re.compile(r"^periodic_s(\d+(?:\.\d+)?)(?:_seed(\d+))?$")


def smooth_box_folder(root):
    """The smooth-wall calibration's folder beside a results folder: <root>-smooth."""
    return os.path.normpath(root) + "-smooth"


def smooth_box_phi(root):
    """(φ in deg, number of runs) of the smooth-walled calibration beside ``root``, or (None, 0)."""
    folder = smooth_box_folder(root)
    if not os.path.isdir(folder):
        return None, 0
    rs = load_results(folder, deltas=(), sigma3s=())
    cal = _env.calibration_envelope(rs)
    if cal is None or cal.free is None:
        return None, len(rs.calibration())
    return float(cal.free.phi_deg), cal.states.n


def periodic_states(root):
    """[(name, σ3 Pa, σ1 at peak Pa, critical-state φ deg or None)] of the complete periodic
    runs in ``root`` (their summary.json: ``sigma3_at_peak_kPa``, ``sigma1_at_peak_kPa``,
    ``phi_critical_deg``)."""
    out = []
    if not os.path.isdir(root):
        return out
    for name in sorted(os.listdir(root)):
        if not PERIODIC_RE.match(name):
            continue
        try:
            with open(os.path.join(root, name, "summary.json")) as fh:
                s = json.load(fh)
        except (OSError, ValueError):
            continue
        if s.get("status") != "complete":
            continue
        s3, s1 = s.get("sigma3_at_peak_kPa"), s.get("sigma1_at_peak_kPa")
        if s3 is None or s1 is None:
            continue
        out.append((name, float(s3) * 1e3, float(s1) * 1e3, s.get("phi_critical_deg")))
    return out


def periodic_phi(root):
    """dict(phi_deg (envelope of the peak states, φ free), phi_critical_deg (mean), n) of the
    periodic runs in ``root``, or None where there are none."""
    st = periodic_states(root)
    if not st:
        return None
    import numpy as np
    states = _env.FailureStates(names=tuple(x[0] for x in st), sigma3_Pa=np.array([x[1] for x in st]),
                                sigma1_Pa=np.array([x[2] for x in st]), failure=tuple("peak" for _ in st))
    fit = _env.fit_states(states, None, None).free
    envelope = float(fit.phi_deg) if fit is not None else None
    # the fill is cohesionless: its φ is the mean of the runs' own asin(q/(2σ3 + q)) at peak,
    # as the box's φ at one σ3 is quoted; the φ-free envelope is kept beside it
    per_run = [math.degrees(math.asin((s1 - s3) / (s1 + s3))) for _, s3, s1, _ in st]
    crit = [x[3] for x in st if x[3] is not None]
    return dict(phi_deg=float(np.mean(per_run)), phi_envelope_deg=envelope,
                phi_critical_deg=float(np.mean(crit)) if crit else None, n=len(st))


def calibration_phis(root, phi_frictional_deg):
    """{"periodic": φ or None, "smooth_box": φ or None, "frictional_box": φ} in degrees, with
    "phi_used" naming the one the envelopes take and "phi_used_why"; "n_runs" per source."""
    per = periodic_phi(root)
    smooth, n_smooth = smooth_box_phi(root)
    fr = phi_frictional_deg if phi_frictional_deg is not None and math.isfinite(phi_frictional_deg) else None
    return dict(periodic=per["phi_deg"] if per else None,
                periodic_critical=per["phi_critical_deg"] if per else None,
                periodic_envelope=per["phi_envelope_deg"] if per else None,
                smooth_box=smooth, frictional_box=fr, phi_used=PHI_USED, phi_used_why=PHI_USED_WHY,
                n_runs=dict(periodic=per["n"] if per else 0, smooth_box=n_smooth))
