"""A grid study run in rounds of seeds until its c intervals meet a precision
(``study run <grid study> --precision 25% [--budget-core-h 20] [--max-seeds 60]``,
``make paper PRECISION=25% BUDGET=20``).

Each round runs the study's runs for today's seeds per δ with the ordinary runner
(:func:`yade_scripts.study.run_all`: skip the finished, copy the identical, resume from
checkpoints), then asks the rule of analysis/precision.py which δ needs more seeds, prints one
line per δ, and writes <study root>/precision.json.  A study stopped part-way is resumed by
the same command: the finished runs are skipped, the intervals come out the same, and the
rounds go on.  Plain Python: it never imports yade.
"""
from __future__ import annotations

import os

from analysis import precision as P
from bagmodel import studies as S
from yade_scripts.study import _summary     # the runner's own reading of a run's summary.json


def runs_for(study, preset, results, sigma3s, seeds):
    """The runs of ``study`` with ``seeds[δ]`` seeds at each δ (each with its seeds'
    calibration runs), in the study's order, every folder once."""
    out, seen = [], set()
    for d in sorted(seeds):
        for r in S.expand(study, preset, results, [d], sigma3s, int(seeds[d])):
            if r.folder not in seen:
                seen.add(r.folder)
                out.append(r)
    return out


def _kind(run):
    a = dict(zip(run.args[::2], run.args[1::2]))
    if a.get("--bags") == "0":
        return "calibration"
    return 0.0 if float(a.get("--delta", 0)) == 0.0 else "bagged"


def check_first_round(runs, budget_core_h, say=print):
    """Price the first round before it starts: the core-hours its finished runs spent plus its
    unfinished runs at the mean measured run of their kind.  ValueError (one line) when that
    is over the budget; a note when no run of some kind is measured yet (then the budget
    governs the later rounds only)."""
    done = [s for s in _summaries(runs) if s.get("status") == "complete"]
    spent, prices = P.measured_core_hours(done)
    finished = {r.folder for r in runs if _finished(r)}
    todo = [r for r in runs if r.folder not in finished]
    unpriced = sorted({str(_kind(r)) for r in todo if _kind(r) not in prices})
    price = sum(prices.get(_kind(r), 0.0) for r in todo)
    if unpriced:
        say(f"note: the first round's {len(todo)} unfinished runs cannot all be priced (no finished run of kind "
            f"{', '.join(unpriced)} yet): the budget governs the rounds after it")
    elif spent + price > budget_core_h + 1e-12:
        raise ValueError(f"--budget-core-h={budget_core_h:g} is below the first round: {spent:.2f} core-h spent and "
                         f"{price:.2f} to go for its {len(todo)} unfinished runs (accepted: at least "
                         f"{spent + price:.2f}, or fewer --seeds)")


def _finished(run):
    return (_summary(run) or {}).get("status") == "complete"


def _summaries(runs):
    return [s for s in (_summary(r) for r in runs) if s is not None]


def run_rounds(study, preset, results, deltas, sigma3s, n_seeds, target, budget_core_h=None,
               max_seeds=P.MAX_SEEDS, run_all=None, say=print, **run_kw):
    """Run ``study`` (a grid Study) in rounds until every δ's interval meets ``target`` (an
    analysis.precision.PrecisionTarget), the budget is spent or a δ reaches ``max_seeds``.
    ``run_all(runs, **run_kw)``: the runner (yade_scripts.study.run_all).  Returns the exit
    status: the runner's when it was interrupted (130, 143) or failed to start (2), else 1
    if any run failed or a stale run was kept in any round, else 0."""
    preset = preset or study.preset
    deltas = [float(d) for d in (study.deltas if deltas is None else deltas)]
    sigma3s = [float(s) for s in (study.sigma3s if sigma3s is None else sigma3s)]
    if target.fraction_of_c0 is not None and 0.0 not in deltas:
        raise ValueError(f"precision {target.text()} needs delta 0 among the study's deltas "
                         f"(got {', '.join(f'{d:g}' for d in deltas)}); give a half-width in kPa instead")
    if study.seeds_per_preset is None:
        raise ValueError(f"study {study.name!r} runs the fixed seeds {list(study.seeds)}: "
                         "--precision needs a study whose seeds are counted (seeds_per_preset)")
    n0 = len(S.study_seeds(study, preset, n_seeds))
    if n0 < 2:
        raise ValueError(f"--seeds={n0} is not accepted with --precision (accepted: 2 or more, "
                         "the fewest an interval over seeds is computed from)")
    if max_seeds < n0:
        raise ValueError(f"--max-seeds={max_seeds} is not accepted (accepted: at least the first round's {n0} seeds)")
    seeds = {d: n0 for d in deltas}
    root = study.root(preset, results)
    record = os.path.join(root, "precision.json")
    rounds, worst = [], 0
    say(f"precision {target.text()}" + (f", budget {budget_core_h:g} core-h" if budget_core_h else "") +
        f": round 1 with {n0} seeds per delta")
    runs = runs_for(study, preset, results, sigma3s, seeds)
    if budget_core_h is not None:
        check_first_round(runs, budget_core_h, say)
    attempted, prev_complete = set(), {}
    while True:
        runs = runs_for(study, preset, results, sigma3s, seeds)
        folders = {r.folder for r in runs}
        # a run this command started once (finished, or failed without a summary) is not
        # started again in a later round
        code = run_all([r for r in runs if r.folder not in attempted], **run_kw)
        attempted |= folders
        if code not in (0, 1):
            return code
        worst = max(worst, code)
        intervals = P.intervals_by_delta(root, deltas, sigma3s)
        complete = {d: int((intervals.get(d) or {}).get("n_seeds") or 0) for d in seeds}
        # seeds finished beyond today's (an earlier round or study) count: none is discarded
        for d in seeds:
            seeds[d] = max(seeds[d], complete[d])
        rounds.append(dict(seeds))
        spent, prices = P.measured_core_hours(_summaries(runs))
        dec = P.next_round(intervals, seeds, target, max_seeds=max_seeds, budget_core_h=budget_core_h,
                           spent_core_h=spent, run_price_core_h=prices, runs_per_seed=len(sigma3s),
                           calib_seeds=max(seeds.values()) if study.calibration else 10 ** 9,
                           calib_runs_per_seed=len(sigma3s) if study.calibration else 0)
        if not dec.done and \
                {r.folder for r in runs_for(study, preset, results, sigma3s, dec.seeds)} <= folders:
            # the study caps a δ's seeds (seeds_at_most): more seeds would add no run
            for d in dec.status:
                if dec.status[d] == "more":
                    dec.status[d] = "max_seeds"
            dec.notes.append("the study's seeds_at_most caps the seeds: a next round would add no run")
        for d in dec.status:
            if dec.status[d] == "more" and d in prev_complete and complete[d] <= prev_complete[d]:
                dec.status[d] = "no_progress"        # its last round gave no complete seed
                dec.seeds[d] = seeds[d]
        prev_complete = complete
        for line in P.describe(dec, seeds, intervals):
            say(line)
        say(f"round {len(rounds)}: {spent:.2f} core-h spent by the study's finished runs" +
            (f"; next round priced at {dec.price_core_h:.2f} core-h" if not dec.done and budget_core_h else ""))
        for n in dec.notes:
            say(f"note: {n}")
        os.makedirs(root, exist_ok=True)
        P.write_record(record, target, budget_core_h, rounds, dec, finished=dec.done, intervals=intervals)
        if dec.done:
            say(f"precision study done: {record}")
            return worst
        seeds = dec.seeds
