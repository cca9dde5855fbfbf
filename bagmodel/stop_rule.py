"""A stop rule for the shear: end a run once its answer is fixed (issue "Precision you can order").

A run shears to ε1 = eps1_max (15 %), yet its strength is often fixed long before: at δ = 0°
the bags break at ε1 ≈ 2–5 %.  The rule, checked after every record on the records so far:

    stop at record i when  ε1_i ≥ eps1_floor,
                           ε1_i − ε1_f ≥ strain_margin,
                           and q̄_j ≤ (1 − drop_fraction) q̄_f for every record j after f
                           with ε1_j ≥ ε1_i − strain_margin,

where f is the failure record of the records so far (bagmodel.strength.failure_state: the
project's failure rule on the running mean q̄ of the deviator, window STRAIN_WINDOW): the
curve has stayed a stated fraction below its failure point over the last stated strain.  The floor keeps
the tension profiles up to 8 %.  λ takes a run's T up to the failure strain of the δ = 0° run at
the same σ3 (analysis/tension.py), which may lie past the floor (9.8 % in one `fast` run): that
is why a rule is certified per preset by replaying its runs, λ included
(analysis/stop_rule_check.py), before it is used.

This module only decides.  A preset turns the rule on with its ``stop_drop_fraction`` (0: off,
every preset file's default), ``stop_strain_margin`` and ``stop_eps1_floor``
(:func:`from_numerics`); the shear (yade_scripts/shear.py) asks :func:`fires_at_last` after
every record.  :func:`replay` applies the rule to a finished series (the evidence that it
changes no result: analysis/stop_rule_check.py).  Plain numpy.
Index: StopRule, parse, from_numerics, as_overrides, as_record, fires_at_last, stop_index, replay.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .strength import STRAIN_WINDOW, failure_state, running_mean


@dataclass(frozen=True)
class StopRule:
    """drop_fraction: how far below the failure point's q̄ the curve must stay (fraction);
    strain_margin: over how much ε1 after it (fraction); eps1_floor: the least ε1 of a stop."""
    drop_fraction: float = 0.25
    strain_margin: float = 0.03
    eps1_floor: float = 0.08

    def __post_init__(self):
        # the presets' ranges of stop_drop_fraction (> 0: on), stop_strain_margin, stop_eps1_floor
        for name, lo, hi, lo_open, hi_open in (("drop_fraction", 0.0, 1.0, True, True),
                                               ("strain_margin", 0.0, 0.5, True, False),
                                               ("eps1_floor", 0.0, 0.5, False, False)):
            v = getattr(self, name)
            if not ((lo < v if lo_open else lo <= v) and (v < hi if hi_open else v <= hi)):
                raise ValueError(f"stop_rule.{name}={v} is outside the accepted range "
                                 f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}")


def parse(text, name="--stop-rule"):
    """A rule from its command-line form ``DROP,MARGIN,FLOOR`` (e.g. ``0.25,0.03,0.08``), as
    ``make cost STOP_RULE=`` and ``study run --stop-rule`` take it.  ValueError with one line
    naming ``name`` for anything else or a value out of range."""
    try:
        parts = [float(x) for x in str(text).split(",")]
        if len(parts) != 3:
            raise ValueError
    except ValueError:
        raise ValueError(f"{name}={text!r} is not three numbers DROP,MARGIN,FLOOR (e.g. 0.25,0.03,0.08)") from None
    try:
        return StopRule(*parts)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def from_numerics(numerics):
    """The preset's rule (bagmodel.parameters.Numerics: stop_drop_fraction, stop_strain_margin,
    stop_eps1_floor), or None when stop_drop_fraction is 0 (the shear runs to eps1_max)."""
    if numerics.stop_drop_fraction <= 0.0:
        return None
    return StopRule(drop_fraction=numerics.stop_drop_fraction, strain_margin=numerics.stop_strain_margin,
                    eps1_floor=numerics.stop_eps1_floor)


def as_overrides(rule):
    """The preset keys that turn ``rule`` on, as ``KEY=VALUE`` overrides (--set): the inverse
    of :func:`from_numerics`."""
    return [f"stop_drop_fraction={rule.drop_fraction!r}", f"stop_strain_margin={rule.strain_margin!r}",
            f"stop_eps1_floor={rule.eps1_floor!r}"]


def as_record(rule):
    """The rule as the summary records it: dict(drop_fraction, strain_margin, eps1_floor), or
    None for no rule."""
    if rule is None:
        return None
    return dict(drop_fraction=rule.drop_fraction, strain_margin=rule.strain_margin, eps1_floor=rule.eps1_floor)


def _fires(e, q, f, i, rule, window):
    if e[i] < rule.eps1_floor or e[i] - e[f] < rule.strain_margin:
        return False
    qs = running_mean(e[: i + 1], q[: i + 1], window)
    last = e[: i + 1] >= e[i] - rule.strain_margin
    last[: f + 1] = False
    return bool(last.any() and np.all(qs[last] <= (1.0 - rule.drop_fraction) * qs[f]))


def fires_at_last(series, rule, window=STRAIN_WINDOW):
    """True when ``rule`` stops the run at the last record of ``series`` (dict column -> list
    or array: eps1, deviator_kPa, broken_links, as the shear records them), judged on the
    records so far; the test :func:`stop_index` applies at each record."""
    e = np.asarray(series["eps1"], float)
    i = len(e) - 1
    if i < 0 or e[i] < rule.eps1_floor:
        return False
    part = {k: np.asarray(v, float) for k, v in series.items() if len(v) == len(e)}
    f = failure_state(part, window)["failure_index"]
    return _fires(e, np.asarray(series["deviator_kPa"], float), f, i, rule, window)


def stop_index(series, rule=StopRule(), window=STRAIN_WINDOW):
    """The first record at which ``rule`` stops the run, judged at each record on the records
    up to it (as a running scene would), or None when it never fires.  ``series``: dict
    column -> array with eps1, deviator_kPa, broken_links (as series.csv)."""
    e = np.asarray(series["eps1"], float)
    q = np.asarray(series["deviator_kPa"], float)
    for i in range(len(e)):
        if e[i] < rule.eps1_floor:
            continue
        part = {k: np.asarray(v)[: i + 1] for k, v in series.items() if np.ndim(v) == 1 and len(v) == len(e)}
        f = failure_state(part, window)["failure_index"]
        if _fires(e, q, f, i, rule, window):
            return i
    return None


def replay(series, rule=StopRule(), window=STRAIN_WINDOW):
    """The rule applied to a finished run: dict(stop_index, eps1_stop, eps1_final,
    shear_fraction_saved (1 − ε1_stop/ε1_final; 0 when it never fires), cut (the series up to
    and with the stop record, or the whole series), same (dict key -> bool: strength_kPa,
    failure, eps1_at_failure, T_mid_at_failure_N_per_m, T_bags_at_failure_N_per_m equal to
    the last bit between the cut and the whole series))."""
    e = np.asarray(series["eps1"], float)
    i = stop_index(series, rule, window)
    cut = series if i is None else {k: (np.asarray(v)[: i + 1] if np.ndim(v) == 1 and len(v) == len(e) else v)
                                    for k, v in series.items()}
    full_f, cut_f = failure_state(series, window), failure_state(cut, window)
    keys = ("strength_kPa", "failure", "eps1_at_failure", "T_mid_at_failure_N_per_m", "T_bags_at_failure_N_per_m")
    same = {k: full_f.get(k) == cut_f.get(k) for k in keys}
    stop = float(e[i]) if i is not None else float(e[-1])
    return dict(stop_index=i, eps1_stop=stop, eps1_final=float(e[-1]),
                shear_fraction_saved=(1.0 - stop / float(e[-1])) if i is not None and e[-1] > 0 else 0.0,
                cut=cut, same=same)
