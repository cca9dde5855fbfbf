"""The study runner's two file moves: a finished run copied instead of run again, and a
stale run moved aside before its case is run.

Which folder gets which is decided in one place, :func:`bagmodel.case_identity.classify`
(finished, stale, copy or run).  Studies share cases: the accuracy map's reference at
seed N is the paper matrix's case at σ3 = 100 kPa and seed N (`fast`, no override).  A run
is copied from a donor when (bagmodel.case_identity.donor_key, find_donor):

* every argument of the new run is one of its IDENTITY_FLAGS (a run asked for with --vtk,
  --checkpoint-records or --allow-unsafe-dt is always run), and its folder is empty;
* the donor's summary.json says "complete", with equal δ, σ3, bags, seed and parameters
  (the preset's description aside; keys added since the donor ran are read as what its
  code did, ``recorded_parameters``), the preset's checkpoint interval, and no unsafe
  time step;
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

import json
import os
import shutil

from bagmodel.case_identity import stale_destination


def move_aside(folder):
    """Move the stale run in ``folder`` to <parent>/stale/<name> (numbered when taken), so
    nothing finished is lost and the case can run in ``folder``; returns where it went."""
    dest = stale_destination(folder)
    os.makedirs(os.path.dirname(dest), exist_ok=True)
    os.rename(folder, dest)
    return dest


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
