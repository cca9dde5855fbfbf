"""All analysis steps of one preset's results, held together (no I/O beyond reading).

    study = analyse("results/fast")
    study.envelopes[30.0].primary.c_Pa, study.lambda_summary[30.0].mean, ...

Steps (each in its own module):

1. ``load.load_results``            every expected case, with its status;
2. ``envelopes``                    calibration phi (fill, phi free) and per-delta
                                    envelopes, phi free and phi fixed at the
                                    calibration phi (the paper's 24 deg when there is
                                    no calibration, stated in ``phi_source``); also
                                    phi fixed at the paper's 24 deg;
3. ``tension``                      lambda(eps1) per (delta, sigma3), plateaus,
                                    mean over sigma3, fit against cos 2delta;
4. ``compare``                      c by Eqs. (14), (19), (4) with the measured tensions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import compare as _compare
from . import envelopes as _env
from . import tension as _tension
from .load import ResultSet, load_results

__all__ = ["Study", "analyse", "study_from_results"]


@dataclass(frozen=True)
class Study:
    results: ResultSet
    calibration: _env.EnvelopeResult     # fill, phi free
    phi_calibration_deg: float           # NaN when there is no calibration fit
    phi_fixed_deg: float                 # phi of the fixed fits and of Eqs. 14/19/4
    phi_source: str                      # where phi_fixed_deg comes from
    envelopes: dict                      # delta -> EnvelopeResult (phi fixed at phi_fixed_deg)
    envelopes_paper_phi: dict            # delta -> EnvelopeResult (phi fixed at 24 deg)
    lambda_table: dict                   # (delta, sigma3, seed) -> (LambdaSeries, Plateau)
    lambda_skipped: list                 # (delta, sigma3, reason)
    lambda_summary: dict                 # delta -> LambdaSummary
    cos_fit: _tension.CosFit
    comparison: dict                     # delta -> Comparison
    settings: dict                       # the choices made (start fraction, band, ...)


def study_from_results(results, start_fraction=_tension.START_FRACTION, band=_tension.BAND,
                       min_plateau=_tension.MIN_PLATEAU, use_measured_sigma3=True,
                       lambda_cut=_tension.CUTS[0]):
    """Run steps 2–4 on a loaded :class:`ResultSet`."""
    cal = _env.calibration_envelope(results, use_measured_sigma3)
    phi_cal = cal.free.phi_deg if cal.free is not None else math.nan
    if math.isfinite(phi_cal):
        phi_fix, phi_source = phi_cal, "calibration (fill, phi free)"
    else:
        phi_fix, phi_source = _env.PAPER_PHI_DEG, "paper's 24 deg (no calibration fit)"
    states = {d: _env.failure_states(results.bagged(d), use_measured_sigma3) for d in results.deltas}
    envs = {d: _env.fit_states(st, phi_fix, d) for d, st in states.items()}
    envs24 = {d: _env.fit_states(st, _env.PAPER_PHI_DEG, d) for d, st in states.items()}
    table, skipped = _tension.lambda_table(results, start_fraction, band, min_plateau, cut=lambda_cut)
    lsum = _tension.lambda_by_delta(table, results.deltas)
    cos_fit = _tension.fit_cos2delta(lsum)
    lam_sim = {d: s.mean for d, s in lsum.items()}
    comp = _compare.compare(results, phi_fix, lam_sim, phi_source)
    settings = dict(start_fraction=start_fraction, band=band, min_plateau=min_plateau,
                    use_measured_sigma3=use_measured_sigma3, n_grid=_tension.N_GRID,
                    lambda_cut=lambda_cut)
    return Study(results=results, calibration=cal, phi_calibration_deg=phi_cal,
                 phi_fixed_deg=phi_fix, phi_source=phi_source, envelopes=envs,
                 envelopes_paper_phi=envs24, lambda_table=table, lambda_skipped=skipped,
                 lambda_summary=lsum, cos_fit=cos_fit, comparison=comp, settings=settings)


def analyse(root, deltas=None, sigma3s=None, **kw):
    """Load ``root`` (results/<preset>) and run every step; keyword arguments go to
    :func:`study_from_results`."""
    return study_from_results(load_results(root, deltas=deltas, sigma3s=sigma3s), **kw)
