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
4. ``compare``                      c by Eqs. (14), (19), (4) with the measured tensions;
5. ``uncertainty``                  95 % intervals of c, the calibration phi and lambda over
                                    packing seeds, and the seeds a +-10 % interval needs;
6. ``calibration_phi``, ``theory_inputs``  the fill's phi three ways; the wrapped soil's
                                    phi, Eq. (9) and Eq. (14) with the runs' own inputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import compare as _compare
from . import envelopes as _env
from . import theory_inputs as _inputs
from .calibration_phi import calibration_phis
from .interface_phi import phi_i_of_study
from . import tension as _tension
from . import uncertainty as _unc
from .load import ResultSet, load_results
from bagmodel.cases import bag_count_of, parse_case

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
    uncertainty: dict = None             # delta -> analysis.uncertainty.c_interval over seeds
    lambda_uncertainty: dict = None      # delta -> analysis.uncertainty.lambda_ci over seeds
    phi_uncertainty: dict = None         # the calibration phi over seeds (seed_t_ci of per-seed fits)
    seeds_for_10pct: dict = None         # delta -> seeds for a c interval of +-10 % of c(0 deg)
    calibration_phis: dict = None        # the fill's phi three ways (analysis.calibration_phi)
    theory_inputs: dict = None           # delta -> the measured theory inputs (analysis.theory_inputs)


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
    unc, lam_unc, phi_unc, need = seed_uncertainty(states, cal.states if cal is not None else None,
                                                   phi_cal, lsum)
    phis = calibration_phis(results.root, phi_cal)
    inputs = _inputs.by_delta(results, {k: phis[k] for k in ("periodic", "smooth_box", "frictional_box")},
                              phi_i_deg=phi_i_of_study(results.root))
    return Study(results=results, calibration=cal, phi_calibration_deg=phi_cal,
                 phi_fixed_deg=phi_fix, phi_source=phi_source, envelopes=envs,
                 envelopes_paper_phi=envs24, lambda_table=table, lambda_skipped=skipped,
                 lambda_summary=lsum, cos_fit=cos_fit, comparison=comp, settings=settings,
                 uncertainty=unc, lambda_uncertainty=lam_unc, phi_uncertainty=phi_unc,
                 seeds_for_10pct=need, calibration_phis=phis, theory_inputs=inputs)


def _seed_points(states):
    """(seed, sigma3_kPa, sigma1f_kPa) of failure states; the seed is the one the case folder
    names (None for a folder without one: all such cases form one packing group)."""
    out = []
    for name, s3, s1 in zip(states.names, states.sigma3_Pa, states.sigma1_Pa):
        p = parse_case(name, bag_count_of(name) or 3)
        out.append((p[3] if p else None, float(s3) / 1e3, float(s1) / 1e3))
    return out


def seed_uncertainty(states, calib_states, phi_cal_deg, lambda_summary, random_state=12345):
    """95 % intervals over packings (analysis/uncertainty.py), per delta.

    c: the envelope with phi calibrated from the unbagged runs; each seed's c is fitted at
    its own seed's calibration phi, so the interval carries the scatter of both.  Without
    calibration runs, phi is fixed at ``phi_cal_deg`` (or the paper's 24 deg).  lambda:
    the per-seed stabilised lambda.  Seeds needed: the smallest n with
    t_{n-1} s/sqrt(n) <= 10 % of c(0 deg), from the spread s of the per-seed c at each delta.
    Returns (c by delta, lambda by delta, calibration phi, seeds needed by delta)."""
    calib = _seed_points(calib_states) if (calib_states is not None and calib_states.n
                                           and math.isfinite(phi_cal_deg)) else None
    phi_fixed = None if calib else (phi_cal_deg if math.isfinite(phi_cal_deg) else _env.PAPER_PHI_DEG)
    unc = {}
    for d, st in states.items():
        pts = _seed_points(st)
        if not pts:
            continue
        try:
            unc[d] = _unc.c_interval(pts, phi_deg=phi_fixed, calib_points=calib, random_state=random_state)
        except ValueError as exc:
            unc[d] = dict(c_ci95_kPa=None, c_ci95_method=None, n_seeds=0, notes=[str(exc)])
    phi_unc = None
    if calib:
        fit = _unc.envelope_by_seed(calib)
        phi_unc = dict(_unc.seed_t_ci(fit["per_seed_phi_deg"]), phi_deg=fit["phi_deg"],
                       per_seed_phi_deg={str(p["seed"]): p["phi_deg"] for p in fit["per_seed"]},
                       n_seeds=fit["n_seeds"])
    lam_unc = {}
    for d, s in lambda_summary.items():
        if d == 0 or not s.per_seed:
            continue
        lam_unc[d] = _unc.lambda_ci(list(s.per_seed.values()), random_state=random_state)
    need = {}
    c0 = unc.get(0.0, {}).get("c_kPa")
    for d, u in unc.items():
        per = [v for v in (u.get("per_seed_c_kPa") or []) if v is not None]
        if c0 is not None and math.isfinite(c0) and c0 > 0 and len(per) >= 2:
            need[d] = _unc.seeds_for_precision(per, 0.10 * c0)
    return unc, lam_unc, phi_unc, need


def analyse(root, deltas=None, sigma3s=None, **kw):
    """Load ``root`` (results/<preset>) and run every step; keyword arguments go to
    :func:`study_from_results`."""
    return study_from_results(load_results(root, deltas=deltas, sigma3s=sigma3s), **kw)
