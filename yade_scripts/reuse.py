"""Finished runs of the same case, copied instead of run again.

Studies share cases. The accuracy map's reference at seed N is the paper matrix's case
at σ3 = 100 kPa and seed N (`fast`, no override), and a folder written before folders
named their seed is seed 1. A biaxial run is determined by its case (δ, σ3, bags,
seed) and its parameters: the same case run at revisions 1ebe969 and e3cea4c of this
repository wrote identical series rows (docs/benchmarks.md, "Runs shared between
studies"). So before a study runs a case, the runner looks for a complete run of the
same case with the same parameters anywhere under the results folder and copies it.

A run is reused only if every one of its arguments is one of IDENTITY_FLAGS (a run
asked for with --vtk or --eps1-stop is always run), its folder holds nothing yet, and
the donor's summary.json says "complete" with equal δ, σ3, bags, seed and parameters
(the preset's description aside). The copy's summary.json gains ``reused_from`` (the
donor's folder, relative to the results folder) and keeps the donor's provenance
(``git_rev``, ``yade_version``, ``wall_s``): it names the code that computed it.

Plain Python: it never imports yade.
"""
from __future__ import annotations

import json
import os
import shutil

IDENTITY_FLAGS = ("--delta", "--sigma3", "--preset", "--bags", "--seed", "--set", "--out")
NOT_PHYSICS = (("numerics", "description"),)     # keys of `parameters` that do not change a run


def _canonical(parameters):
    """The parameters as JSON text, without the keys that do not change a run."""
    p = json.loads(json.dumps(parameters, sort_keys=True, default=str))
    for section, key in NOT_PHYSICS:
        p.get(section, {}).pop(key, None)
    return json.dumps(p, sort_keys=True)


def case_key(delta_deg, sigma3_kPa, n_bags, seed, parameters):
    """What decides a run's outputs: (δ, σ3, bags, seed, parameters)."""
    return (round(float(delta_deg), 9), round(float(sigma3_kPa), 9), int(n_bags), int(seed),
            _canonical(parameters))


def run_key(args):
    """case_key of a biaxial.py command line, or None when it carries any other flag or
    does not parse (such a run is always run)."""
    flags = [a for a in args if a.startswith("--")]
    if any(f not in IDENTITY_FLAGS for f in flags):
        return None
    from bagmodel.parameters import ParameterError, load_preset
    from yade_scripts.biaxial import make_parser, parse_overrides
    try:
        ns = make_parser().parse_args(list(args))
        preset = load_preset(ns.preset, overrides=parse_overrides(ns.set))
    except (SystemExit, ParameterError, Exception):    # bad input is the run's to report, as it runs
        return None
    return case_key(ns.delta, ns.sigma3, ns.bags, ns.seed, preset.as_dict())


def summary_key(summary):
    """case_key of a complete run's summary.json, or None."""
    try:
        if summary.get("status") != "complete":
            return None
        return case_key(summary["delta_deg"], summary["sigma3_kPa"], summary["n_bags"], summary["seed"],
                        summary["parameters"])
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def donors(results):
    """{case_key: folder} of every complete run under ``results`` (the first found, in
    sorted order, when several hold one case)."""
    found = {}
    for top, dirs, files in os.walk(results):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        if "summary.json" not in files:
            continue
        try:
            with open(os.path.join(top, "summary.json")) as fh:
                key = summary_key(json.load(fh))
        except (OSError, ValueError):
            continue
        if key is not None:
            found.setdefault(key, top)
    return found


def _empty(folder):
    return not os.path.exists(folder) or not os.listdir(folder)


def copy_run(donor, folder, results):
    """Copy the files of run ``donor`` into ``folder`` (sub-folders such as vtk/ and
    checkpoints are left behind), summary.json last, with ``reused_from``."""
    os.makedirs(folder, exist_ok=True)
    for name in sorted(os.listdir(donor)):
        src = os.path.join(donor, name)
        if name == "summary.json" or name.startswith(".") or not os.path.isfile(src):
            continue
        shutil.copy2(src, os.path.join(folder, name))
    with open(os.path.join(donor, "summary.json")) as fh:
        summary = json.load(fh)
    summary["reused_from"] = os.path.relpath(donor, results)
    tmp = os.path.join(folder, ".summary.json.tmp")
    with open(tmp, "w") as fh:
        json.dump(summary, fh, indent=1, sort_keys=True)
    os.replace(tmp, os.path.join(folder, "summary.json"))
    return summary


def find_donor(run, index):
    """The folder of a finished run of the same case as ``run`` (bagmodel.studies.Run),
    or None: not a case, folder not empty, another flag, or no such run."""
    if not run.is_case or not _empty(run.folder):
        return None
    key = run_key(run.args)
    donor = index.get(key) if key is not None else None
    if donor is None or os.path.abspath(donor) == os.path.abspath(run.folder):
        return None
    return donor
