"""Finished runs of the same case, copied instead of run again.

Studies share cases. The accuracy map's reference at seed N is the paper matrix's case
at σ3 = 100 kPa and seed N (`fast`, no override). Before a study runs a case, the
runner looks for a finished run of the same case anywhere under the results folder and
copies it, if that run stands for the one it would start:

* every argument of the new run is one of IDENTITY_FLAGS (a run asked for with --vtk,
  --checkpoint-records or --allow-unsafe-dt is always run), and its folder is empty;
* the donor's summary.json says "complete", with equal δ, σ3, bags, seed and parameters
  (the preset's description aside; keys added since the donor ran are read as what its
  code did, :func:`recorded_parameters`), the preset's checkpoint interval, and no
  unsafe time step;
* the donor ran the same mechanics: its ``code_sha256`` (bagmodel.records.code_hash,
  recorded when it started) equals the working tree's; a run older than that record
  counts only if its git revision was clean and its mechanics sources at that revision
  hash the same;
* no process holds the donor's lock (it is not still writing its outputs).

The copy is made in a hidden sibling folder and renamed into place, so a failure leaves
nothing half-copied. Its summary.json gains ``reused_from`` (the donor's folder,
relative to the results folder) and keeps the donor's provenance (``git_rev``,
``yade_version``, ``wall_s``): it names the code and the time that computed it.

Plain Python: it never imports yade.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil

from bagmodel.records import code_hash

IDENTITY_FLAGS = ("--delta", "--sigma3", "--preset", "--bags", "--seed", "--set", "--out")
NOT_PHYSICS = (("numerics", "description"),)     # keys of `parameters` that do not change a run


def canonical_parameters(parameters):
    """The parameters as JSON text, without the keys that do not change a run."""
    p = json.loads(json.dumps(parameters, sort_keys=True, default=str))
    for section, key in NOT_PHYSICS:
        p.get(section, {}).pop(key, None)
    return json.dumps(p, sort_keys=True)


# keys added to the parameters after runs were recorded, with the value that does what the
# code before them did: no soft preparation (prep_stiffness_scale 0, no prep_contacts)
ADDED_KEYS = ((("numerics", "prep_stiffness_scale"), 0.0), (("prep_contacts",), None))


def recorded_parameters(summary):
    """A finished run's ``parameters`` as :meth:`Preset.as_dict` gives them today.

    A key added since the run was recorded (ADDED_KEYS) takes the value that does what the
    code of the run did.  A summary written before the step budgets were counted in
    physical time has no ``budget_dt_s``: that run counted the file's steps at its own
    preparation time step, which is what ``budget_dt_s`` equal to that step means.  Where
    the specimen was prepared with the test's contacts (no ``prep_contacts``) that step is
    the summary's ``dt_s`` (s).  A run prepared soft is left without the key, so it stands
    for no case of today's code: its stiffening hold ran ``consolidation_max_steps`` at the
    test's step, which no single ``budget_dt_s`` reproduces.  So a preset as written
    matches its older runs, and a knob that changes the time step (whose budgets now keep
    the physical time) does not.  A ``parameters`` that is not a dict raises TypeError."""
    params = json.loads(json.dumps(summary["parameters"]))
    if not isinstance(params, dict):
        raise TypeError(f"parameters={params!r} is not a table of parameters")
    for path, value in ADDED_KEYS:
        section = params
        for key in path[:-1]:
            section = section.setdefault(key, {})
        section.setdefault(path[-1], value)
    if "budget_dt_s" in params or params.get("prep_contacts") is not None:
        return params
    dt = summary.get("dt_s")
    if isinstance(dt, (int, float)) and dt > 0:
        params["budget_dt_s"] = float(dt)
    return params


def case_key(delta_deg, sigma3_kPa, n_bags, seed, parameters):
    """What decides a run's outputs, besides the code: (δ, σ3, bags, seed, parameters)."""
    return (round(float(delta_deg), 9), round(float(sigma3_kPa), 9), int(n_bags), int(seed),
            canonical_parameters(parameters))


def run_key(args):
    """case_key of a biaxial.py command line, or None when it carries any other flag or
    does not parse (such a run is always run, and reports its own bad input)."""
    flags = [a for a in args if a.startswith("--")]
    if any(f not in IDENTITY_FLAGS for f in flags):
        return None
    from bagmodel.parameters import load_preset
    from yade_scripts.biaxial import make_parser, parse_overrides
    try:
        ns = make_parser().parse_args(list(args))
        preset = load_preset(ns.preset, overrides=parse_overrides(ns.set))
    except (SystemExit, Exception):
        return None
    return case_key(ns.delta, ns.sigma3, ns.bags, ns.seed, preset.as_dict())


class CodeCheck:
    """Does a summary's run come from the mechanics of the working tree?  Hashes of older
    revisions are computed once each."""

    def __init__(self, current=None):
        self.current = current if current is not None else code_hash()
        self._at_rev = {}

    def same(self, summary):
        if self.current is None:
            return False
        h = summary.get("code_sha256")
        if h is not None:
            return h == self.current
        rev = summary.get("git_rev")
        if summary.get("git_dirty") is not False or not isinstance(rev, str) or len(rev) < 7:
            return False                       # uncommitted edits of unknown extent
        if rev not in self._at_rev:
            self._at_rev[rev] = code_hash(rev)
        return self._at_rev[rev] == self.current


def summary_key(summary, code=None):
    """case_key of a finished run that can stand for a new one (see the module docstring),
    or None.  ``code``: a CodeCheck (default: against the working tree)."""
    try:
        if summary.get("status") != "complete" or summary.get("allow_unsafe_dt"):
            return None
        params = recorded_parameters(summary)
        ck = summary.get("checkpoint_records")
        if ck is not None and ck != params["numerics"]["checkpoint_every_records"]:
            return None
        if not (code or CodeCheck()).same(summary):
            return None
        return case_key(summary["delta_deg"], summary["sigma3_kPa"], summary["n_bags"], summary["seed"], params)
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def donors(results, code=None):
    """{case_key: folder} of every finished run under ``results`` that can stand for a new
    one (the first found, in sorted order, when several hold one case)."""
    code = code or CodeCheck()
    found = {}
    for top, dirs, files in os.walk(results):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        if "summary.json" not in files:
            continue
        try:
            with open(os.path.join(top, "summary.json")) as fh:
                key = summary_key(json.load(fh), code)
        except (OSError, ValueError):
            continue
        if key is not None:
            found.setdefault(key, top)
    return found


def _empty(folder):
    try:
        return not os.path.exists(folder) or not os.listdir(folder)
    except OSError:
        return False


def _locked(folder):
    """True while a run holds <folder>/.lock (run_case.lock_case)."""
    path = os.path.join(folder, ".lock")
    if not os.path.exists(path):
        return False
    try:
        with open(path, "a+") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return True
            fcntl.flock(fh, fcntl.LOCK_UN)
            return False
    except OSError:
        return True


def copy_run(donor, folder, results):
    """Copy the files of run ``donor`` into ``folder`` (sub-folders such as vtk/ and hidden
    files such as checkpoints and the lock stay behind), with ``reused_from`` in its
    summary.json.  Built in a hidden sibling and renamed into place: on any error nothing
    is left at ``folder``.  Returns the copied summary."""
    parent, name = os.path.split(os.path.abspath(folder))
    os.makedirs(parent, exist_ok=True)
    tmp = os.path.join(parent, f".{name}.copying-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        os.makedirs(tmp)
        for entry in sorted(os.listdir(donor)):
            src = os.path.join(donor, entry)
            if entry == "summary.json" or entry.startswith(".") or not os.path.isfile(src):
                continue
            shutil.copy2(src, os.path.join(tmp, entry))
        with open(os.path.join(donor, "summary.json")) as fh:
            summary = json.load(fh)
        summary["reused_from"] = os.path.relpath(donor, results)
        with open(os.path.join(tmp, "summary.json"), "w") as fh:
            json.dump(summary, fh, indent=1, sort_keys=True)
        if os.path.isdir(folder):
            os.rmdir(folder)                   # empty (find_donor checked), or this raises
        os.rename(tmp, folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary


def find_donor(run, index):
    """The folder of a finished run that can stand for ``run`` (bagmodel.studies.Run), or
    None: not a case, folder not empty, another flag, no such run, or its run still holds
    its lock."""
    if not run.is_case or not _empty(run.folder):
        return None
    key = run_key(run.args)
    donor = index.get(key) if key is not None else None
    if donor is None or os.path.abspath(donor) == os.path.abspath(run.folder) or _locked(donor):
        return None
    return donor
