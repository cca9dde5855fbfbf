"""Where a case's time goes, and the least time a study could take at I ≤ 1e-3.

    /usr/bin/python3 -m analysis.cost results/accuracy [--inertial-max 1e-3] [--cores 2] [--doc docs/cost.md]

Reads every ``summary.json`` below a folder (a preset's results, a study's, the accuracy
map) and reports, per case, the wall time of each phase (growth, consolidation, shear;
``phase_wall_s``), the YADE execTime of each engine per shear step
(``phase_engine_ms_per_step``), and the inertial number at failure.

The floor (:func:`shear_floor`): a quasi-static shear needs I = ε̇ d50 √(ρ/σ3) ≤ I_max.
The shear steps of a run scale as 1/ε̇ and its inertial number as ε̇, so the fewest
shear steps that keep I ≤ I_max are n_shear × I_failure / I_max, and a case cannot
cost less than that many steps at its measured cost per shear step plus its
preparation.  Over a study run on ``cores`` cores at once, the floor is the sum / cores.

The projection (:func:`project`, ``--study matrix --preset fast --seeds 3``): every run
of a study of bagmodel/studies.toml is given the mean measured wall time and floor of
the measured cases of its kind (same δ, bags and parameters, any σ3 and seed), or of
the nearest δ measured with them when its own δ was not, or, for a run whose parameters
no measured case has, of the cases that differ from it only in contact friction (said
in the "priced from" column), and the sums over ``cores``
say how long the study takes as measured and at the floor.  Cases another study
finished with the same parameters are counted apart: the runner copies them
(yade_scripts/reuse.py).  Which runs are finished, stale, copied or still to run is
bagmodel.case_identity.classify, the runner's own sorting.

With the stop rule (:func:`with_stop_rule`, ``--stop-rule 0.25,0.03,0.08``): each measured
case's series is replayed through bagmodel.stop_rule.replay and its shear shortened by the
fraction of shear steps the rule would have saved (the records are at fixed strain steps,
so the strain saved is the steps saved, at any rate); its preparation is unchanged.  The
projection is then priced again from the shortened cases: what the same study costs with
the rule on, as measured and at the floor.

A user's study file (``--file``, ``make cost FILE=...``) has a soilbag no measured case has: its runs
are priced from the measured cases of the nearest δ (with bags, or the calibrations), scaled by
bodies × steps (:func:`specimen_bodies`, :func:`scaled_price`): its specimen is laid, without YADE,
to count its bodies, and its time step is the preset's.

Index: case_costs, shear_floor, study_floor, markdown, project, project_markdown, with_stop_rule,
specimen_bodies, scaled_price.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

from bagmodel.case_identity import CaseRequest, case_key, classify, recorded_parameters, run_key

PHASES = ("growth", "consolidation", "shear")


def case_costs(root):
    """One dict per finished case below ``root``: name (path relative to root), wall_s,
    phase_wall_s, phase_steps, shear_ms_per_step (wall), engine_ms_per_step (shear phase,
    YADE execTime), inertial_number (at failure), n_bodies.  Cases without phase timings
    (run before they were recorded) and copies of another run (``reused_from``) are skipped."""
    out = []
    for folder, _dirs, files in sorted(os.walk(root)):
        if "summary.json" not in files:
            continue
        try:
            with open(os.path.join(folder, "summary.json")) as fh:
                s = json.load(fh)
        except (OSError, ValueError):
            continue
        pw, ps = s.get("phase_wall_s"), s.get("phase_steps")
        if s.get("status") != "complete" or not pw or not ps or not ps.get("shear") or s.get("reused_from"):
            continue                   # a copy's time was spent by its donor (counted where it lies)
        out.append(dict(name=os.path.relpath(folder, root), wall_s=float(s.get("wall_s") or math.nan),
                        phase_wall_s={k: float(pw.get(k, 0.0)) for k in PHASES},
                        phase_steps={k: int(ps.get(k, 0)) for k in PHASES},
                        shear_ms_per_step=1e3 * float(pw.get("shear", 0.0)) / int(ps["shear"]),
                        engine_ms_per_step=dict((s.get("phase_engine_ms_per_step") or {}).get("shear", {})),
                        inertial_number=float(s.get("inertial_number") or math.nan),
                        n_bodies=int(s.get("n_bodies") or 0), dt_s=float(s.get("dt_s") or math.nan),
                        preset=s.get("preset"), overrides=dict(s.get("overrides") or {}), kind=s.get("kind"),
                        delta_deg=s.get("delta_deg"), sigma3_kPa=s.get("sigma3_kPa"), n_bags=s.get("n_bags"),
                        parameters=_recorded_parameters(s)))
    return out


def with_stop_rule(cases, root, rule):
    """The rows of :func:`case_costs` (found below ``root``) as they would have cost with the
    stop rule ``rule`` (bagmodel.stop_rule.StopRule): the shear's wall time, steps and the
    case's wall time cut by the fraction f of the shear the rule saves on the case's own
    series (bagmodel.stop_rule.replay), t_shear (1 − f); each row gains ``stop_saved`` = f.
    A case whose series cannot be read keeps its cost and gets f = 0 and ``stop_unread``."""
    from bagmodel.records import read_csv
    from bagmodel.stop_rule import replay
    out = []
    for c in cases:
        c = dict(c, phase_wall_s=dict(c["phase_wall_s"]), phase_steps=dict(c["phase_steps"]))
        try:
            f = replay(read_csv(os.path.join(root, c["name"], "series.csv")), rule)["shear_fraction_saved"]
        except (OSError, ValueError, KeyError, IndexError):
            f, c["stop_unread"] = 0.0, True
        cut = c["phase_wall_s"]["shear"] * f
        c["phase_wall_s"]["shear"] -= cut
        c["phase_steps"]["shear"] = int(round(c["phase_steps"]["shear"] * (1.0 - f)))
        c["wall_s"] -= cut
        c["stop_saved"] = f
        out.append(c)
    return out


def _recorded_parameters(summary):
    """The summary's parameters as today's presets give them (bagmodel.case_identity), or None."""
    try:
        return recorded_parameters(summary)
    except (KeyError, TypeError, AttributeError):
        return None


def shear_floor(case, inertial_max=1e-3):
    """(shear steps, wall s) of the cheapest quasi-static run of ``case`` (a case_costs row):
    n = n_shear I_failure / I_max steps at the measured wall time per shear step, plus the
    case's preparation (growth + consolidation) as measured.  NaN when I is unknown."""
    I = case["inertial_number"]
    if not (math.isfinite(I) and I > 0 and inertial_max > 0):
        return math.nan, math.nan
    n = case["phase_steps"]["shear"] * I / inertial_max
    prep = case["phase_wall_s"]["growth"] + case["phase_wall_s"]["consolidation"]
    return n, prep + n * case["shear_ms_per_step"] / 1e3


def study_floor(cases, inertial_max=1e-3, cores=2):
    """dict: measured wall (sum of cases, s), floor wall (sum of shear_floor, s), both divided
    by ``cores`` (cases run side by side), and the shares of the measured time by phase."""
    walls = [c["wall_s"] for c in cases]
    floors = [shear_floor(c, inertial_max)[1] for c in cases]
    tot = {ph: sum(c["phase_wall_s"][ph] for c in cases) for ph in PHASES}
    t = sum(tot.values()) or math.nan
    return dict(n_cases=len(cases), measured_s=sum(walls), floor_s=sum(floors),
                measured_on_cores_s=sum(walls) / cores, floor_on_cores_s=sum(floors) / cores,
                phase_share={ph: tot[ph] / t for ph in PHASES}, cores=cores, inertial_max=inertial_max)


def markdown(cases, inertial_max=1e-3, cores=2):
    """A table per case and the study's floor, as markdown lines."""
    engines = sorted({e for c in cases for e in c["engine_ms_per_step"]},
                     key=lambda e: -sum(c["engine_ms_per_step"].get(e, 0.0) for c in cases))[:5]
    L = ["| case | bodies | wall (s) | growth / consolidation / shear (s) | shear steps | ms per shear step | "
         + " | ".join(f"{e} (ms)" for e in engines) + f" | I at failure | shear steps at I = {inertial_max:g} "
         "| floor (s) |",
         "|---|---|---|---|---|---|" + "---|" * len(engines) + "---|---|---|"]
    for c in cases:
        n, f = shear_floor(c, inertial_max)
        pw = c["phase_wall_s"]
        L.append(f"| `{c['name']}` | {c['n_bodies']} | {c['wall_s']:.0f} | {pw['growth']:.0f} / "
                 f"{pw['consolidation']:.0f} / {pw['shear']:.0f} | {c['phase_steps']['shear']} | "
                 f"{c['shear_ms_per_step']:.2f} | "
                 + " | ".join(f"{c['engine_ms_per_step'].get(e, 0.0):.2f}" for e in engines)
                 + f" | {c['inertial_number']:.2g} | {n:.0f} | {f:.0f} |")
    s = study_floor(cases, inertial_max, cores)
    L += ["", f"{s['n_cases']} cases: measured {s['measured_s']:.0f} s of wall "
          f"({s['measured_on_cores_s'] / 60:.0f} min on {cores} cores); at I = {inertial_max:g} the floor is "
          f"{s['floor_s']:.0f} s ({s['floor_on_cores_s'] / 60:.0f} min on {cores} cores). Share of the measured "
          "time: " + ", ".join(f"{ph} {100 * v:.0f} %" for ph, v in s["phase_share"].items()) + "."]
    return L


def _kind_key(delta, bags, parameters):
    k = case_key(delta, 0.0, bags, 0, parameters)
    return (k[0], k[2], k[4])                      # δ, bags, parameters


FRICTION_KEYS = ("mu",)     # pair keys that change what a run costs too little to price apart


def _without_friction(parameters_json):
    """A canonical parameter text without the contacts' friction and the interface pair: runs
    that differ only there take about the same time per step and the same steps."""
    import json
    p = json.loads(parameters_json)
    for section in ("contacts", "prep_contacts", "table1"):
        c = p.get(section)
        if isinstance(c, dict):
            c.pop("bag_interface", None)
            for pair in c.values():
                if isinstance(pair, dict):
                    for k in FRICTION_KEYS:
                        pair.pop(k, None)
    return json.dumps(p, sort_keys=True)


def _overrides(args):
    """The --set values of a run's command line, as one label."""
    return ", ".join(args[i + 1] for i, a in enumerate(args) if a == "--set" and i + 1 < len(args))


WALLS = 6          # the scene's walls: left, right, bottom, top, back, front (yade_scripts/build.py)
SIDE_WALLS = 2     # left and right, which an unconfined run (σ3 = 0) has not


def specimen_bodies(args):
    """(bodies, time step in s) of the biaxial run whose command line is ``args``: its specimen
    as laid (bagmodel.geometry.build_specimen at the run's δ, bags, seed and preset with its
    overrides: the bag particles, the discs they wrap, the fill and the 6 walls, front and back
    included; an unconfined run, σ3 = 0, has no fill and no side walls, as yade_scripts/build.py
    lays it) and its time step (bagmodel.contacts.time_step).  Plain numpy, no YADE: a few
    seconds for a `fast` specimen.  A step costs in proportion to the bodies; the shear's steps
    go as 1/dt at a fixed strain rate (:func:`scaled_price`)."""
    from bagmodel.case_identity import CaseRequest
    from bagmodel.contacts import time_step
    from bagmodel.geometry import build_specimen
    req = CaseRequest.from_args(list(args))[0]
    preset = req.load_preset()
    unconfined = req.sigma3_kPa == 0
    lay = build_specimen(preset.geometry, req.n_bags, req.delta_deg, req.seed, with_fill=not unconfined)
    walls = WALLS - (SIDE_WALLS if unconfined else 0)
    return sum(len(b.outline) + len(b.discs) for b in lay.bags) + len(lay.fill) + walls, float(time_step(preset))


def scaled_price(cases, delta, bags, bodies, dt, preset, inertial_max=1e-3, unconfined=False):
    """A run no measured case shares the parameters of (a user's own soilbag), priced from the
    measured biaxial cases of ``preset`` (a preset's numerics set its strain rate, strain and
    budgets, which bodies and dt do not scale) at the nearest δ, with bags (or, for a
    calibration, without), unconfined (σ3 = 0) where the run is and such cases exist, and of
    those the ones without overrides where there are any.  Each case's time is scaled by
    f_b = bodies / N_ref in every phase, and its shear also by f_dt = dt_ref / dt (at a fixed
    strain rate the shear's steps go as 1/dt; the preparation's step budgets of a soilbag are
    its own steps, bagmodel.parameters: budget_dt_s):

        wall = (wall_ref − shear_ref) f_b + shear_ref f_b f_dt,

    and the floor (:func:`shear_floor`) likewise, its preparation by f_b and its shear by
    f_b f_dt; their means over the cases.  ``bodies`` and ``dt`` (s): :func:`specimen_bodies`.
    Returns dict(wall_s, floor_s, from_delta, n_measured, bodies, bodies_ref, dt_ratio), or
    None without a usable measured case of the preset."""
    ok = [c for c in cases if ((c.get("n_bags") or 0) > 0) == (bags > 0) and c.get("preset") == preset]
    ok = [c for c in ok if c.get("n_bodies") and math.isfinite(c.get("dt_s", math.nan))
          and c.get("delta_deg") is not None and not c.get("kind")]       # biaxial cases only
    for prefer in (lambda c: (c.get("sigma3_kPa") == 0) == unconfined, lambda c: not c.get("overrides")):
        if any(prefer(c) for c in ok):
            ok = [c for c in ok if prefer(c)]
    if not ok:
        return None
    near = min({float(c["delta_deg"]) for c in ok}, key=lambda d: (abs(d - delta), d))
    cs = [c for c in ok if float(c["delta_deg"]) == near]
    walls, floors = [], []
    for c in cs:
        fb, fdt = bodies / c["n_bodies"], c["dt_s"] / dt
        sh = c["phase_wall_s"]["shear"]
        walls.append((c["wall_s"] - sh) * fb + sh * fb * fdt)
        prep = c["phase_wall_s"]["growth"] + c["phase_wall_s"]["consolidation"]
        floors.append(prep * fb + (shear_floor(c, inertial_max)[1] - prep) * fb * fdt)
    return dict(wall_s=sum(walls) / len(cs), floor_s=sum(floors) / len(cs), from_delta=near, n_measured=len(cs),
                bodies=bodies, bodies_ref=sum(c["n_bodies"] for c in cs) / len(cs),
                dt_ratio=sum(c["dt_s"] for c in cs) / len(cs) / dt)


def project(cases, runs, inertial_max=1e-3, cores=2, reuse_from=None, scale=None):
    """The study ``runs`` (bagmodel.studies.Run) priced from measured ``cases`` (case_costs).

    Each run of a biaxial case gets the mean wall time and floor (:func:`shear_floor`) of
    the measured cases with its δ, bags and parameters; failing that, those of the nearest
    measured δ with its bags and parameters (``from_delta`` names it).  A run already
    finished is ``finished``; with ``reuse_from`` (a results folder), a run the runner
    would copy is ``copied``; the rest are still to run, a stale run among them (``stale``:
    the runner keeps it until ``--rerun-stale``, which runs it).  Returns dict(rows, n_runs,
    n_priced, n_finished, n_copied, n_to_run, to_run_s, to_run_floor_s, all_s, all_floor_s
    (the latter four on ``cores``), cores, unpriced {name: reason}, inertial_max), and
    n_stale where a run is stale.

    ``scale``: a function of a run's arguments giving its (bodies, dt) (:func:`specimen_bodies`);
    with it, a run whose parameters no measured case has, not even but for friction, is priced
    by :func:`scaled_price` (``scaled``: its bodies against the measured ones'), once per δ,
    bags and parameters."""
    kinds = {}
    for c in cases:
        try:
            kinds.setdefault(_kind_key(c["delta_deg"], c["n_bags"], c["parameters"]), []).append(c)
        except (TypeError, ValueError, AttributeError, KeyError):
            continue                           # a summary without its case or parameters
    planned = classify(runs, reuse_from or None)          # as `study run` sorts them
    rows, unpriced, scaled = [], {}, {}
    for r, plan in zip(runs, planned):
        if not r.is_case:
            unpriced[r.name] = "not a biaxial case"
            continue
        key = run_key(r.args)
        if key is None:
            unpriced[r.name] = "its arguments are not a plain case (extra flags, or bad input)"
            continue
        delta, _s3, bags, _seed, params = key
        same = [k for k in kinds if k[1] == bags and k[2] == params]
        proxy = None
        if not same:                 # priced from runs that differ only in contact friction
            loose = _without_friction(params)
            same = [k for k in kinds if k[1] == bags and _without_friction(k[2]) == loose]
            proxy = "other friction" if same else None
        extra = {"priced_from_other_friction": True} if proxy else {}
        if not same and scale is not None:     # a soilbag nobody measured: scaled by its specimen
            preset = CaseRequest.from_args(list(r.args))[0].preset
            kind = (delta, bags, params, _s3 == 0)
            if kind not in scaled:
                bodies, dt = scale(r.args)
                scaled[kind] = scaled_price(cases, delta, bags, bodies, dt, preset, inertial_max, unconfined=_s3 == 0)
            x = scaled[kind]
            if x is None:
                unpriced[r.name] = f"no measured case of preset {preset} to scale from"
                continue
            wall, floor, from_delta, n_measured = x["wall_s"], x["floor_s"], x["from_delta"], x["n_measured"]
            extra = {"scaled": dict(bodies=x["bodies"], bodies_ref=x["bodies_ref"], dt_ratio=x["dt_ratio"],
                                    unconfined=_s3 == 0)}
        elif not same:
            unpriced[r.name] = "no measured case with its bags and parameters"
            continue
        else:
            near = min(same, key=lambda k: (abs(k[0] - delta), k[0]))
            cs = kinds[near]
            wall = sum(c["wall_s"] for c in cs) / len(cs)
            floor = sum(shear_floor(c, inertial_max)[1] for c in cs) / len(cs)
            from_delta, n_measured = near[0], len(cs)
        rows.append(dict(name=r.name, delta_deg=delta, bags=bags, overrides=_overrides(r.args),
                         from_delta=None if from_delta == delta else from_delta, n_measured=n_measured, **extra,
                         finished=plan.kind == "finished", copied=plan.kind == "copy",
                         **({"stale": True} if plan.kind == "stale" else {}), wall_s=wall, floor_s=floor))
    todo = [x for x in rows if not (x["finished"] or x["copied"])]
    n_stale = sum(bool(x.get("stale")) for x in rows)
    return dict(**({"n_stale": n_stale} if n_stale else {}), rows=rows, n_runs=len(runs), n_priced=len(rows), n_finished=sum(x["finished"] for x in rows),
                n_copied=sum(x["copied"] for x in rows), n_to_run=len(todo),
                to_run_s=sum(x["wall_s"] for x in todo) / cores, to_run_floor_s=sum(x["floor_s"] for x in todo) / cores,
                all_s=sum(x["wall_s"] for x in rows) / cores, all_floor_s=sum(x["floor_s"] for x in rows) / cores,
                cores=cores, unpriced=unpriced, inertial_max=inertial_max)


def project_markdown(p, label):
    """The projection as markdown lines: one row per kind of run (δ or calibration, with its
    overrides), then the totals."""
    groups = {}
    for x in p["rows"]:
        sc = x.get("scaled")
        g = groups.setdefault((x["bags"] == 0, x["delta_deg"], x["overrides"], x["from_delta"],
                               bool(x.get("priced_from_other_friction")),
                               None if sc is None else (round(sc["bodies_ref"]), sc["bodies"], round(sc["dt_ratio"], 3),
                                                        sc["unconfined"])),
                              dict(n=0, finished=0, copied=0, wall=x["wall_s"], floor=x["floor_s"],
                                   m=x["n_measured"]))
        g["n"] += 1
        g["finished"] += x["finished"]
        g["copied"] += x["copied"]
    L = [f"Projection of {label} from the measured cases (mean per kind: same δ, bags and parameters):", "",
         "| case kind | runs | finished | to copy | priced from | measured cases | wall per run (s) "
         "| floor per run (s) |",
         "|---|---|---|---|---|---|---|---|"]
    for (calib, d, ov, fr, other, sc), g in sorted(groups.items(), key=lambda kv: (kv[0][2], kv[0][0], kv[0][1])):
        kind = ("calibration (no bags)" if calib else f"δ = {d:g}°") + \
            (", unconfined (σ3 = 0)" if sc and sc[3] else "") + (f", {ov}" if ov else "")
        if sc:
            src = ("calibrations" if calib else f"δ = {d if fr is None else fr:g}° runs") + \
                f" of other parameters, scaled by bodies × steps ({sc[0]} → {sc[1]} bodies, " + \
                ("the same dt)" if abs(sc[2] - 1) < 5e-3 else f"dt {1 / sc[2]:.3g} × theirs)")
        else:
            src = ("its own" if fr is None else f"δ = {fr:g}°") + (", runs of other friction" if other else "")
        L.append(f"| {kind} | {g['n']} | {g['finished']} | {g['copied']} | "
                 f"{src} | {g['m']} | {g['wall']:.0f} | {g['floor']:.0f} |")
    c = p["cores"]
    L += ["", f"{p['n_priced']} of {p['n_runs']} runs priced. On {c} cores the {p['n_priced']} take "
          f"{p['all_s'] / 3600:.1f} h as measured, {p['all_floor_s'] / 3600:.1f} h at the floor "
          f"(I = {p['inertial_max']:g}). Of them {p['n_finished']} are finished and {p['n_copied']} would be "
          f"copied; the {p['n_to_run']} still to run take {p['to_run_s'] / 3600:.1f} h as measured, "
          f"{p['to_run_floor_s'] / 3600:.1f} h at the floor."
          + (f" {p['n_stale']} of those are stale (their folders hold runs of another case or other parameters; "
             "the runner keeps them until RUNFLAGS=--rerun-stale)." if p.get("n_stale") else "")]
    if p["unpriced"]:
        L.append(f"Not priced ({len(p['unpriced'])}): " + "; ".join(f"{k} ({v})" for k, v in p["unpriced"].items())
                 + ". The totals leave them out.")
    return L


def _number_list(name, text):
    """A list of numbers written as make writes DELTAS= ("0 45" or "0,45"); ValueError naming
    the option otherwise."""
    try:
        return [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise ValueError(f"{name}={text!r} is not a list of numbers (e.g. \"0 45\")") from None


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.cost", description=__doc__.split("\n\n")[0])
    ap.add_argument("root", help="a folder holding case folders (searched recursively)")
    ap.add_argument("--inertial-max", type=float, default=1e-3, help="quasi-static limit of I (default 1e-3)")
    ap.add_argument("--cores", type=int, default=2, help="cases run side by side (default 2)")
    ap.add_argument("--doc", default=None, help="also write the table as a markdown page (e.g. docs/cost.md)")
    ap.add_argument("--study", default=None, help="also price every run of this study of bagmodel/studies.toml "
                    "from the measured cases (e.g. matrix)")
    ap.add_argument("--file", default=None, help="price a user's study file instead (make study FILE=...; "
                    "bagmodel/soilbag.py): runs of a soilbag no measured case has are priced from the nearest "
                    "measured δ scaled by bodies × steps (specimen_bodies)")
    ap.add_argument("--preset", default=None, help="the study's preset (default: the study's own)")
    ap.add_argument("--seeds", type=int, default=None, help="the study's seeds 1..N (default: the study's)")
    ap.add_argument("--deltas", default=None, help="a grid study's δ list, as make DELTAS= (e.g. \"0 45\"): "
                    "price part of it")
    ap.add_argument("--sigma3s", default=None, help="a grid study's σ3 list (kPa), as make SIGMA3S=")
    ap.add_argument("--results", default="results", help="results folder whose finished runs the runner would "
                    "copy (default results)")
    ap.add_argument("--stop-rule", dest="stop_rule", default=None, metavar="DROP,MARGIN,FLOOR",
                    help="with --study: also price it with this stop rule (bagmodel/stop_rule.py) replayed on "
                    "each measured case's series, e.g. 0.25,0.03,0.08")
    ap.add_argument("--json", default=None, help="with --study: also write the projection as JSON here "
                    "(make bench puts it beside the step costs: results/bench/study_projection.json)")
    args = ap.parse_args(argv)
    if not os.path.isdir(args.root):
        print(f"cost.py: error: {args.root!r} is not a folder", file=sys.stderr)
        return 2
    if not (args.inertial_max > 0) or args.cores < 1:
        print(f"cost.py: error: --inertial-max={args.inertial_max} and --cores={args.cores} must be > 0",
              file=sys.stderr)
        return 2
    rule = None
    if args.stop_rule is not None:
        from bagmodel.stop_rule import parse
        try:
            rule = parse(args.stop_rule)
        except ValueError as exc:
            print(f"cost.py: error: {exc}", file=sys.stderr)
            return 2
        if not (args.study or args.file):
            print("cost.py: error: --stop-rule prices a study: give --study or --file too", file=sys.stderr)
            return 2
    if args.study and args.file:
        print("cost.py: error: give --study or --file, not both", file=sys.stderr)
        return 2
    cases = case_costs(args.root)
    if not cases:
        print(f"cost.py: error: no finished case with phase timings below {args.root!r}", file=sys.stderr)
        return 1
    lines = markdown(cases, args.inertial_max, args.cores)
    if args.study or args.file:
        from bagmodel import studies
        reuse, scale = args.results, None
        try:
            if args.file:
                from bagmodel import soilbag
                if args.deltas or args.sigma3s or args.seeds or args.preset:
                    raise ValueError("--file prices the file's own δ, σ3, seeds and preset: leave out "
                                     "--deltas, --sigma3s, --seeds and --preset")
                us = soilbag.read_study(args.file)
                runs = studies.expand(us.as_study(), us.preset, "/")
                label, reuse, scale = f"`make study FILE={args.file}`", None, specimen_bodies
            else:
                st = studies.get(args.study)
                lists = [None if v is None else _number_list(name, v)
                         for name, v in (("--deltas", args.deltas), ("--sigma3s", args.sigma3s))]
                runs = studies.expand(st, args.preset, args.results, lists[0], lists[1], args.seeds)
        except ValueError as exc:
            print(f"cost.py: error: {exc}", file=sys.stderr)
            return 2
        if not args.file:
            preset = args.preset or st.preset
            seeds = f" --seeds {args.seeds}" if args.seeds else ""
            seeds += (f" --deltas \"{args.deltas}\"" if args.deltas else "") + \
                (f" --sigma3s \"{args.sigma3s}\"" if args.sigma3s else "")
            label = f"`study run {args.study} --preset {preset}{seeds}`"
        proj = project(cases, runs, args.inertial_max, args.cores, reuse_from=reuse, scale=scale)
        lines += [""] + project_markdown(proj, label)
        extra = {}
        if rule is not None:
            cut = with_stop_rule(cases, args.root, rule)
            proj_rule = project(cut, runs, args.inertial_max, args.cores, reuse_from=reuse, scale=scale)
            saved = [c["stop_saved"] for c in cut]
            rule_text = f"{rule.drop_fraction:g} drop, {rule.strain_margin:g} strain margin, {rule.eps1_floor:g} floor"
            unread = [c["name"] for c in cut if c.get("stop_unread")]
            lines += ["", f"With the stop rule ({rule_text}) replayed on the {len(cut)} measured cases' series "
                      f"(mean shear saved {100 * sum(saved) / len(saved):.0f} %"
                      + (f"; priced uncut, their series not a biaxial one: {', '.join(unread)}" if unread else "")
                      + "):", ""] + \
                project_markdown(proj_rule, label + " with the stop rule")
            extra = dict(stop_rule=dict(drop_fraction=rule.drop_fraction, strain_margin=rule.strain_margin,
                                        eps1_floor=rule.eps1_floor),
                         with_stop_rule={k: proj_rule[k] for k in ("all_s", "all_floor_s", "to_run_s",
                                                                   "to_run_floor_s", "n_priced")})
        if args.json:
            from bagmodel.records import git_revision, write_json
            write_json(args.json, dict(proj, **extra, label=label, measured_from=os.path.abspath(args.root),
                                       git_rev=git_revision()[0]))
    print("\n".join(lines))
    if args.doc:
        from bagmodel.records import atomic_write_text, git_revision
        head = ["# Where a case's time goes", "",
                f"Generated by `python3 -m analysis.cost {' '.join(argv if argv is not None else sys.argv[1:])}` "
                "(`make cost`) from the runs' "
                f"`summary.json` (git {git_revision()[0][:12]}). Wall times are per phase; the engine "
                "columns are YADE's execTime per shear step. The floor keeps I at failure at "
                f"{args.inertial_max:g}: the shear steps scale as 1/ε̇ and I as ε̇, so a case needs at least "
                "n_shear × I_failure / I_max shear steps at its measured cost per step, plus its "
                "preparation (`analysis/cost.py`). Runs shared the machine's 2 cores with other work.", ""]
        atomic_write_text(args.doc, "\n".join(head + lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
