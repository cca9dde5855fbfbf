"""Seeds until the interval is tight: the rule of a precision study, round after round.

A grid study asked for a precision (``make paper PRECISION=25%``, ``study run matrix
--precision 25%``) runs its seeds in rounds.  After each round, per δ, the 95 % interval of c
over seeds is the report's own (analysis.study.seed_uncertainty → analysis.uncertainty.c_interval:
mean ± t_{n−1} s/√n of the per-seed c below 30 seeds, each seed's c at its own calibration φ),
and it is set against the target half-width

    h* = the target in kPa,                  for a target given as a half-width ("20kPa");
    h* = f · c(0°),                          for a target given as a fraction f ("25%", "0.25"),

with c(0°) re-estimated after every round (the study must then include δ = 0°).  A δ whose
half-width is at most h* is done ("met").  Any other δ gets more seeds:

    n_next = min(max_seeds, max(n + 1, min(n_need, 2 n))),

n_need the smallest n with t_{n−1} s/√n ≤ h* at today's spread s
(analysis.uncertainty.seeds_for_precision): never more than twice today's seeds in one
round, because s from a few seeds is itself uncertain.

The budget (core-hours, optional) is spent in the study's order of δ (δ = 0° first, whose c
sets h*).  A round takes a δ's new seeds while the core-hours spent (every finished run of the
study, wall_s × threads) plus the price of the runs taken (the mean measured core-hours of
finished runs of the same kind: δ > 0 bagged, δ = 0 bagged, calibration) stay within it; a
new seed brings its calibration runs too, once.  A δ that cannot get even one seed more stops
with "budget".  Nothing here discards a finished run: a rerun of the same command finds the
finished runs, recomputes the same intervals and goes on where it stopped.

Plain Python (no YADE); yade_scripts/study.py runs the rounds.
Index: PrecisionTarget, parse_precision, Decision, next_round, intervals_by_delta,
measured_core_hours, write_record.
"""
from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field

from . import uncertainty as _unc

MAX_SEEDS = 60            # default cap on the seeds of one δ


class PrecisionError(ValueError):
    """A precision or budget that cannot be used; the message is one line naming it."""


@dataclass(frozen=True)
class PrecisionTarget:
    """Either ``half_width_kPa`` (kPa) or ``fraction_of_c0`` (of c at δ = 0°), not both."""
    half_width_kPa: float | None = None
    fraction_of_c0: float | None = None

    def half_width_at(self, c0_kPa):
        """h* (kPa): the half-width, or the fraction × c(0°); None when c(0°) is not a
        positive finite number (a fraction of it means nothing then)."""
        if self.half_width_kPa is not None:
            return self.half_width_kPa
        if c0_kPa is None or not math.isfinite(c0_kPa) or c0_kPa <= 0.0:
            return None
        return self.fraction_of_c0 * c0_kPa

    def text(self):
        if self.half_width_kPa is not None:
            return f"±{self.half_width_kPa:g} kPa"
        return f"±{100 * self.fraction_of_c0:g} % of c(0°)"


_KPA = re.compile(r"^\s*([0-9.eE+-]+)\s*kPa\s*$")
_PCT = re.compile(r"^\s*([0-9.eE+-]+)\s*%\s*$")


def parse_precision(text):
    """A precision as written by a user: "20kPa" (a half-width, kPa), "25%" or "0.25" (a
    fraction of c(0°), in (0, 1)).  PrecisionError otherwise, naming the value."""
    s = str(text)
    accepted = "accepted: a half-width such as 20kPa, or a fraction of c(0 deg) such as 25% or 0.25, in (0, 1)"
    for pattern, kind in ((_KPA, "kPa"), (_PCT, "pct")):
        m = pattern.match(s)
        if m:
            try:
                v = float(m.group(1))
            except ValueError:
                raise PrecisionError(f"precision={s!r} is not a number ({accepted})") from None
            if kind == "kPa":
                if not (math.isfinite(v) and v > 0):
                    raise PrecisionError(f"precision={s!r}: the half-width must be > 0 kPa ({accepted})")
                return PrecisionTarget(half_width_kPa=v)
            v /= 100.0
            break
    else:
        try:
            v = float(s)
        except ValueError:
            raise PrecisionError(f"precision={s!r} is not understood ({accepted})") from None
    if not (math.isfinite(v) and 0.0 < v < 1.0):
        raise PrecisionError(f"precision={s!r} is outside the accepted range ({accepted})")
    return PrecisionTarget(fraction_of_c0=v)


def check_budget(text):
    """The budget in core-hours (a number > 0), or None for no budget."""
    if text is None:
        return None
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise PrecisionError(f"budget={text!r} is not a number (accepted: core-hours > 0)") from None
    if not (math.isfinite(v) and v > 0.0):
        raise PrecisionError(f"budget={text!r} is outside the accepted range (core-hours > 0)")
    return v


@dataclass
class Decision:
    """What the rule decided after a round: ``seeds`` δ -> seeds to have after the next round;
    ``status`` δ -> "met" | "more" | "budget" | "max_seeds" | "no_target" (c(0°) ≤ 0 or
    unknown, so a fraction of it means nothing) | "no_interval" (fewer than 2 seeds with a c) |
    "no_progress" (set by the runner: a round gave that δ no complete seed);
    ``half_width_kPa`` δ -> today's half-width (None without an interval); ``target_kPa``: h*;
    ``price_core_h``: the price of the next round's runs; ``spent_core_h``."""
    seeds: dict
    status: dict
    half_width_kPa: dict
    target_kPa: float | None
    price_core_h: float = 0.0
    spent_core_h: float = 0.0
    notes: list = field(default_factory=list)

    @property
    def done(self):
        return all(s != "more" for s in self.status.values())


def half_width(interval):
    """Half the width (kPa) of a c_interval's c_ci95_kPa, or None."""
    ci = (interval or {}).get("c_ci95_kPa")
    if not ci or any(v is None or not math.isfinite(v) for v in ci):
        return None
    return 0.5 * (ci[1] - ci[0])


def next_round(intervals, seeds_now, target, max_seeds=MAX_SEEDS, budget_core_h=None, spent_core_h=0.0,
               run_price_core_h=None, runs_per_seed=3, calib_seeds=0, calib_runs_per_seed=3):
    """The decision after a round (module docstring).

    intervals: δ -> analysis.uncertainty.c_interval (c_kPa, c_ci95_kPa, per_seed_c_kPa);
    seeds_now: δ -> seeds run so far; target: PrecisionTarget; budget_core_h: None or
    core-hours; spent_core_h: core-hours spent; run_price_core_h: dict with the core-hours of
    one run of each kind, "bagged" and "calibration" (or a δ); runs_per_seed: bagged runs a
    seed adds to one δ (its σ3 count); calib_seeds: seeds whose calibration runs exist;
    calib_runs_per_seed: the calibration runs of one more seed."""
    c0 = (intervals.get(0.0) or {}).get("c_kPa")
    h = target.half_width_at(c0)
    status, hw, seeds = {}, {}, dict(seeds_now)
    price = 0.0
    calib_have = int(calib_seeds)
    prices = run_price_core_h or {}
    notes = []
    for d in sorted(seeds_now):
        w = half_width(intervals.get(d))
        hw[d] = w
        n = int(seeds_now[d])
        if h is None:
            status[d] = "no_target"
            continue
        if w is not None and w <= h:
            status[d] = "met"
            continue
        per = [v for v in ((intervals.get(d) or {}).get("per_seed_c_kPa") or []) if v is not None]
        if w is None and len(per) >= 2:
            status[d] = "no_interval"
            continue
        need = _unc.seeds_for_precision(per, h) if len(per) >= 2 else None
        want = n + 1 if need is None else max(n + 1, min(need, 2 * n))
        want = min(int(max_seeds), want)
        if want <= n:
            status[d] = "max_seeds"
            continue
        if budget_core_h is not None:
            run = prices.get(d, prices.get("bagged"))
            cal = prices.get("calibration", 0.0)
            if run is None:
                notes.append(f"δ = {d:g}°: no measured run to price a seed by; the budget is not checked for it")
            else:
                take = n
                for k in range(n + 1, want + 1):
                    extra = runs_per_seed * run + (calib_runs_per_seed * cal if k > calib_have else 0.0)
                    if spent_core_h + price + extra > budget_core_h + 1e-12:
                        break
                    price += extra
                    take = k
                    calib_have = max(calib_have, k)
                if take == n:
                    status[d] = "budget"
                    continue
                want = take
        else:
            calib_have = max(calib_have, want)
        seeds[d] = want
        status[d] = "more"
    return Decision(seeds=seeds, status=status, half_width_kPa=hw, target_kPa=h, price_core_h=price,
                    spent_core_h=spent_core_h, notes=notes)


def intervals_by_delta(root, deltas, sigma3s):
    """δ -> c_interval of the finished runs under ``root`` (the report's rule,
    analysis.study.seed_uncertainty); its ``n_seeds`` counts the seeds with a c."""
    from . import envelopes as _env
    from .load import load_results
    from .study import seed_uncertainty
    results = load_results(root, deltas=list(deltas), sigma3s=list(sigma3s), include_present=False)
    cal = _env.calibration_envelope(results)
    phi_cal = cal.free.phi_deg if cal is not None and cal.free is not None else math.nan
    states = {d: _env.failure_states(results.bagged(d)) for d in results.deltas}
    unc, _, _, _ = seed_uncertainty(states, cal.states if cal is not None else None, phi_cal, {})
    return unc


def measured_core_hours(summaries):
    """(spent, price) from the summaries of a study's finished runs: spent = Σ wall_s × threads
    / 3600 (core-hours); price: kind -> mean core-hours of one run, kinds "bagged" (δ > 0),
    0.0 (δ = 0°) and "calibration"."""
    spent, by = 0.0, {}
    for s in summaries:
        if not s or s.get("status") != "complete":
            continue
        ch = float(s.get("wall_s") or 0.0) * float(s.get("threads") or 1) / 3600.0
        spent += ch
        if int(s.get("n_bags") or 0) == 0:
            kind = "calibration"
        else:
            kind = 0.0 if float(s.get("delta_deg") or 0.0) == 0.0 else "bagged"
        by.setdefault(kind, []).append(ch)
    return spent, {k: sum(v) / len(v) for k, v in by.items()}


def write_record(path, target, budget_core_h, rounds, decision, finished, intervals=None):
    """<study root>/precision.json: the target, the budget, each round's seeds per δ and the
    last decision (status, c and its interval, half-width, h*, core-hours spent), written
    atomically."""
    intervals = intervals or {}
    rec = dict(target=target.text(), target_half_width_kPa=target.half_width_kPa,
               target_fraction_of_c0=target.fraction_of_c0, budget_core_h=budget_core_h,
               rounds=[{f"{d:g}": n for d, n in r.items()} for r in rounds],
               status={f"{d:g}": s for d, s in decision.status.items()},
               half_width_kPa={f"{d:g}": w for d, w in decision.half_width_kPa.items()},
               c_kPa={f"{d:g}": c_of(intervals.get(d)) for d in decision.status},
               c_ci95_kPa={f"{d:g}": (intervals.get(d) or {}).get("c_ci95_kPa") for d in decision.status},
               h_star_kPa=decision.target_kPa, spent_core_h=decision.spent_core_h, finished=bool(finished),
               notes=decision.notes)
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(rec, fh, indent=1)
    os.replace(tmp, path)
    return rec


REASONS = {"met": "interval met the target", "more": "more seeds",
           "budget": "budget spent", "max_seeds": "seed cap reached",
           "no_target": "c(0°) is not positive: a fraction of it gives no target",
           "no_interval": "no interval from the seeds so far",
           "no_progress": "its last round gave no complete seed (failed runs: see their run.log)"}


def c_of(interval):
    """c (kPa) of an interval: the fit on all points, else the mean of the per-seed c (the
    centre of the t-interval), else None."""
    u = interval or {}
    if u.get("c_kPa") is not None:
        return u["c_kPa"]
    per = [v for v in (u.get("per_seed_c_kPa") or []) if v is not None]
    return sum(per) / len(per) if per else None


def describe(decision, seeds_now, intervals):
    """One line per δ: its seeds, c, half-width against h* and why it stopped or goes on."""
    lines = []
    h = decision.target_kPa
    for d in sorted(decision.status):
        c = c_of(intervals.get(d))
        w = decision.half_width_kPa.get(d)
        st = decision.status[d]
        nxt = f" -> {decision.seeds[d]} seeds" if st == "more" else ""
        lines.append(f"delta {d:g} deg: {seeds_now[d]} seeds, c = "
                     f"{'?' if c is None else f'{c:.1f}'} kPa, half-width "
                     f"{'?' if w is None else f'{w:.1f}'} kPa against {'?' if h is None else f'{h:.1f}'} kPa: "
                     f"{REASONS[st]}{nxt}")
    return lines
