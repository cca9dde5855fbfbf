"""Mohr–Coulomb envelopes of the simulated tests, per inclination (paper §4.4, Fig. 9).

For each delta the failure states (sigma3f, sigma1f) of its confining stresses
are fitted with sigma1f = K_p sigma3f + 2c sqrt(K_p) (``analysis.mohr``), with

* phi free (c and phi fitted together), and
* phi fixed at the calibration phi, as the paper does (it fixes phi = 24 deg,
  the friction angle of the unbagged fill).

The calibration phi is the phi-free fit of the unbagged ``calib_s*`` cases;
their cohesion should be near zero and is reported too.

Failure state of one run: sigma3f = the measured confining stress at failure
(``sigma3_at_failure_kPa``; the nominal sigma3 if absent -- the servo holds it
within a few per cent) and sigma1f = sigma3f + strength, the strength being the
deviator at failure (``strength_kPa``: peak, or at the bag break).

Inputs in kPa from the summaries are converted to Pa for the fit; results are
returned in Pa inside :class:`EnvelopeResult` and by :func:`as_kPa` in kPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .mohr import EnvelopeFit, fit_envelope

__all__ = ["FailureStates", "EnvelopeResult", "failure_states", "fit_states",
           "calibration_envelope", "delta_envelopes", "as_kPa", "PAPER_PHI_DEG"]

PAPER_PHI_DEG = 24.0     # paper §4.4: phi of the fill, held fixed in Fig. 9

_KPA = 1e3


@dataclass(frozen=True)
class FailureStates:
    """Failure states of a set of runs (Pa).  ``names`` are the case folders."""

    names: tuple
    sigma3_Pa: np.ndarray
    sigma1_Pa: np.ndarray
    failure: tuple        # 'peak' | 'bag_break' per run

    @property
    def n(self):
        return len(self.names)


@dataclass(frozen=True)
class EnvelopeResult:
    """Envelopes of one group of runs (one delta, or the calibration).

    free   phi-free fit (EnvelopeFit, Pa) or None when it cannot be made
    fixed  phi-fixed fit at ``phi_fixed_deg`` or None
    notes  why a fit is missing (empty tuple when both exist)
    """

    delta_deg: float | None
    states: FailureStates
    free: EnvelopeFit | None
    fixed: EnvelopeFit | None
    phi_fixed_deg: float | None
    notes: tuple = ()

    @property
    def primary(self):
        """The envelope reported as c, phi: phi fixed when available (the paper's way), else phi free."""
        return self.fixed if self.fixed is not None else self.free

    @property
    def primary_method(self):
        if self.fixed is not None:
            return f"phi fixed at {self.phi_fixed_deg:.2f} deg"
        if self.free is not None:
            return "phi free"
        return "none"


def failure_states(cases, use_measured_sigma3=True):
    """(sigma3f, sigma1f) in Pa of complete cases, sorted by sigma3.

    sigma3f = sigma3_at_failure_kPa when ``use_measured_sigma3`` and finite,
    else the nominal sigma3_kPa; sigma1f = sigma3f + strength_kPa.
    """
    rows = []
    for c in cases:
        if not c.ok:
            continue
        s3 = float(c.get("sigma3_at_failure_kPa")) if use_measured_sigma3 else math.nan
        if not math.isfinite(s3):
            s3 = float(c.sigma3_kPa)
        q = float(c.get("strength_kPa"))
        rows.append((s3, s3 + q, c.name, str(c.get("failure", "?"))))
    rows.sort()
    return FailureStates(names=tuple(r[2] for r in rows),
                         sigma3_Pa=np.array([r[0] for r in rows]) * _KPA,
                         sigma1_Pa=np.array([r[1] for r in rows]) * _KPA,
                         failure=tuple(r[3] for r in rows))


def _try_fit(states, phi_deg):
    try:
        return fit_envelope(states.sigma3_Pa, states.sigma1_Pa, phi_deg=phi_deg), None
    except ValueError as exc:
        return None, str(exc)


def fit_states(states, phi_fixed_deg=None, delta_deg=None):
    """Fit phi-free and (if ``phi_fixed_deg`` is given) phi-fixed envelopes to ``states``."""
    notes = []
    free, err = _try_fit(states, None) if states.n >= 2 else (None, f"{states.n} failure state(s): "
                                                                     "phi-free fit needs >= 2")
    if err:
        notes.append(f"phi free: {err}")
    fixed = None
    if phi_fixed_deg is None or not math.isfinite(phi_fixed_deg):
        notes.append("phi fixed: no calibration phi")
    elif states.n < 1:
        notes.append("phi fixed: no failure state")
    else:
        fixed, err = _try_fit(states, phi_fixed_deg)
        if err:
            notes.append(f"phi fixed: {err}")
    return EnvelopeResult(delta_deg=delta_deg, states=states, free=free, fixed=fixed,
                          phi_fixed_deg=phi_fixed_deg if fixed is not None else None,
                          notes=tuple(notes))


def calibration_envelope(results, use_measured_sigma3=True):
    """phi-free fit of the unbagged calibration (expected c ~ 0); EnvelopeResult with delta None."""
    states = failure_states(results.calibration(), use_measured_sigma3)
    res = fit_states(states, None, None)
    # the calibration has no phi-fixed fit by design: keep only the phi-free notes
    return EnvelopeResult(delta_deg=None, states=states, free=res.free, fixed=None, phi_fixed_deg=None,
                          notes=tuple(n for n in res.notes if n.startswith("phi free")))


def delta_envelopes(results, phi_fixed_deg=None, use_measured_sigma3=True):
    """dict delta_deg -> EnvelopeResult for every expected delta (fits None where impossible).

    phi_fixed_deg : phi for the fixed fit; default the calibration phi
        (phi-free fit of the calib cases); if that is unavailable no fixed fit
        is made (noted).
    """
    if phi_fixed_deg is None:
        cal = calibration_envelope(results, use_measured_sigma3)
        phi_fixed_deg = cal.free.phi_deg if cal.free is not None else None
    return {d: fit_states(failure_states(results.bagged(d), use_measured_sigma3),
                          phi_fixed_deg, d)
            for d in results.deltas}


def as_kPa(fit):
    """An EnvelopeFit as a dict in kPa / deg (NaN entries for a missing fit)."""
    if fit is None:
        return {"c_kPa": math.nan, "c_stderr_kPa": math.nan, "phi_deg": math.nan,
                "phi_stderr_deg": math.nan, "n": 0, "residual_std_kPa": math.nan}
    return {"c_kPa": fit.c_Pa / _KPA, "c_stderr_kPa": fit.c_stderr_Pa / _KPA,
            "phi_deg": fit.phi_deg, "phi_stderr_deg": fit.phi_stderr_deg, "n": fit.n,
            "residual_std_kPa": fit.residual_std_Pa / _KPA}
