"""Load a preset's results folder into case records (the output contract: docs/design.md).

A preset's folder ``results/<preset>/`` holds one sub-folder per case:

* ``d<delta>_s<sigma3>``  three bags inclined by delta (deg) at confining stress
  sigma3 (kPa); the middle bag is bag 1;
* ``calib_s<sigma3>``     the unbagged calibration of the fill (n_bags = 0).

Each case folder has ``summary.json`` (read at once), ``series.csv``,
``profiles.csv`` and ``contacts_final.npz`` (read on first use and cached on
the :class:`Case`).  Other folders (``analysis/``, ``d30_s100_bags1``, ...)
are not cases of the matrix and are ignored.

Nothing is dropped silently: :func:`load_results` returns every *expected*
case -- the matrix (delta in 0, 5, 15, 30, 45 deg; sigma3 in 100, 200, 300 kPa;
the calibration) together with any other delta or sigma3 found on disk --
with a ``status``:

``complete``    summary.json says so and the strength is a finite number;
``blowup``      the run stopped on a blow-up (partial outputs kept);
``incomplete``  the folder exists but has no summary.json (killed, crashed or
                still running);
``failed``      summary.json unreadable, status not 'complete', or a complete
                summary without a finite strength;
``stale``       complete, but its recorded identity is not what its own request gives
                today: the preset it names has been edited since (or a key of its
                overrides means something else now), bagmodel.case_identity.
                stale_against_its_preset.  It is listed, not pooled with the current runs;
                the study runner's RUNFLAGS=--rerun-stale moves it aside and runs it again;
``missing``     no folder at all.

Only ``complete`` cases enter the analysis; :meth:`ResultSet.problems` lists the
others with their log paths.  Units are those of the files (kPa, N/m, strain as
a fraction); the analysis modules convert to SI where they compute.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from bagmodel.case_identity import stale_against_its_preset
from bagmodel.cases import DELTAS, SIGMA3S, bag_count_of, case_name, parse_case, parse_case_name, seed_sort_key
from bagmodel.records import read_csv
from bagmodel.strength import STRAIN_WINDOW, failure_summary

__all__ = ["Case", "ResultSet", "load_results", "parse_case_name", "COMPLETE"]

COMPLETE = "complete"

# the record columns without which a case cannot be analysed (failure point, envelopes,
# tension; names and units from bagmodel.series); figures use others where present
ANALYSED_COLUMNS = ("eps1", "sigma1_kPa", "sigma3_kPa", "deviator_kPa", "T_mid_N_per_m", "broken_links")


def _finite(x):
    try:
        return x is not None and math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


@dataclass
class Case:
    """One case folder.  ``summary`` is the parsed summary.json (None if absent).

    name        folder name (``d30_s100_seed2``, ``calib_s200_seed1``; ``d30_s100`` in older runs)
    folder      its path
    kind        'bagged' or 'calib'
    delta_deg   inclination of the bags, deg (None for the calibration)
    sigma3_kPa  nominal confining stress, kPa
    status      see the module docstring
    message     why a case is not complete (empty when it is)
    seed        the packing seed its folder names (None for a folder without one)
    """

    name: str
    folder: str
    kind: str
    delta_deg: float | None
    sigma3_kPa: float
    status: str
    message: str = ""
    summary: dict | None = None
    seed: int | None = None
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def ok(self):
        return self.status == COMPLETE

    @property
    def log_path(self):
        """The case's log: run.log if present, else stdout.log, else where run.log would be;
        None when there is no case folder at all."""
        if not os.path.isdir(self.folder):
            return None
        for name in ("run.log", "stdout.log"):
            p = os.path.join(self.folder, name)
            if os.path.exists(p):
                return p
        return os.path.join(self.folder, "run.log")

    def _csv(self, filename):
        if filename not in self._cache:
            path = os.path.join(self.folder, filename)
            self._cache[filename] = read_csv(path) if os.path.exists(path) else None
        return self._cache[filename]

    @property
    def series(self):
        """series.csv as dict column -> array (eps1, eps_v fractions; stresses kPa; T N/m), or None."""
        return self._csv("series.csv")

    @property
    def profiles(self):
        """profiles.csv as dict column -> array, or None."""
        return self._csv("profiles.csv")

    @property
    def contacts(self):
        """contacts_final.npz as dict name -> array, or None when the file is absent."""
        if "contacts" not in self._cache:
            path = os.path.join(self.folder, "contacts_final.npz")
            data = None
            if os.path.exists(path):
                with np.load(path, allow_pickle=False) as z:
                    data = {k: z[k] for k in z.files}
            self._cache["contacts"] = data
        return self._cache["contacts"]

    def get(self, key, default=math.nan):
        """A summary value, or ``default`` when there is no summary or no such key."""
        if not self.summary:
            return default
        v = self.summary.get(key, default)
        return default if v is None else v


@dataclass
class ResultSet:
    """All expected cases of one preset.

    root     the preset's results folder
    preset   its name (from the summaries, else the folder name)
    cases    dict name -> Case, every expected case (missing ones included)
    deltas   expected inclinations, deg, sorted
    sigma3s  expected confining stresses, kPa, sorted
    ignored  names of sub-folders that are not matrix cases
    seeds    the seeds of the case folders (None: folders without a seed, as older runs
             wrote them); every case is expected at every seed
    """

    root: str
    preset: str
    cases: dict
    deltas: tuple
    sigma3s: tuple
    ignored: tuple = ()
    seeds: tuple = (None,)
    bags: int = 3             # the stack's bag count (3: the paper's; a user's study may differ)

    def bagged(self, delta_deg, complete_only=True):
        """Bagged cases at ``delta_deg`` of every seed, sorted by sigma3, then seed."""
        out = [c for c in self.cases.values() if c.kind == "bagged"
               and abs(c.delta_deg - float(delta_deg)) < 1e-9 and (c.ok or not complete_only)]
        return sorted(out, key=lambda c: (c.sigma3_kPa, seed_sort_key(c.seed)))

    def calibration(self, complete_only=True):
        """Calibration cases of every seed, sorted by sigma3, then seed."""
        out = [c for c in self.cases.values() if c.kind == "calib" and (c.ok or not complete_only)]
        return sorted(out, key=lambda c: (c.sigma3_kPa, seed_sort_key(c.seed)))

    def case(self, delta_deg, sigma3_kPa, bags=None, seed=None):
        """The Case of (delta, sigma3) at ``seed``, or None if it is not an expected case.
        seed None: the folder without a seed if there is one, else the lowest seed's;
        bags None: the study's own bag count."""
        bags = self.bags if bags is None else bags
        if seed is not None or None in self.seeds:
            return self.cases.get(case_name(delta_deg, sigma3_kPa, bags, seed))
        return self.cases.get(case_name(delta_deg, sigma3_kPa, bags, min(self.seeds)))

    def complete(self):
        return [c for c in self.cases.values() if c.ok]

    def deltas_available(self):
        """Inclinations with at least one complete case, deg."""
        return tuple(d for d in self.deltas if self.bagged(d))

    def problems(self):
        """Cases that are not complete: list of (name, status, message, log_path)."""
        out = [(c.name, c.status, c.message, c.log_path)
               for c in self.cases.values() if not c.ok]
        return sorted(out, key=lambda t: _sort_key(t[0], self.bags))


def _sort_key(name, bags=3):
    p = parse_case(name, bags)
    if p is None:
        return (2, 0.0, 0.0, -1, name)
    kind, d, s, seed = p
    return (0 if kind == "bagged" else 1, d if d is not None else 0.0, s, seed_sort_key(seed), name)


def _read_case(root, name, kind, delta, sigma3, seed=None):
    folder = os.path.join(root, name)
    base = dict(name=name, folder=folder, kind=kind, delta_deg=delta, sigma3_kPa=sigma3, seed=seed)
    if not os.path.isdir(folder):
        return Case(status="missing", message="no case folder", **base)
    spath = os.path.join(folder, "summary.json")
    if not os.path.exists(spath):
        return Case(status="incomplete",
                    message="no summary.json (run killed, crashed or still running)", **base)
    try:
        with open(spath) as fh:
            summary = json.load(fh)
    except (OSError, ValueError) as exc:
        return Case(status="failed", message=f"summary.json unreadable: {exc}", **base)
    status = str(summary.get("status", "failed"))
    msg = str(summary.get("message", "") or "")
    if status == COMPLETE:
        if not _finite(summary.get("strength_kPa")):
            status, msg = "failed", "summary says complete but strength_kPa is not a number"
        elif not os.path.exists(os.path.join(folder, "series.csv")):
            status, msg = "failed", "summary says complete but series.csv is absent"
        else:
            msg = ""
            # the summary's own delta/sigma3 must agree with the folder name
            sd, ss = summary.get("delta_deg"), summary.get("sigma3_kPa")
            if _finite(ss) and abs(float(ss) - sigma3) > 1e-6:
                msg = f"summary sigma3_kPa={ss} differs from the folder name"
            if kind == "bagged" and _finite(sd) and abs(float(sd) - delta) > 1e-6:
                msg = f"summary delta_deg={sd} differs from the folder name"
            if msg:
                status = "failed"
            else:
                why = stale_against_its_preset(summary)
                if why is not None:
                    status = "stale"
                    msg = (f"its parameters are not those of preset {summary.get('preset')!r} as written today "
                           f"({why}); RUNFLAGS=--rerun-stale runs it again")
    elif not msg:
        msg = f"summary status {status!r}"
    case = Case(status=status, message=msg, summary=summary, **base)
    if case.ok:
        # the failure point is always recomputed from series.csv, so that every run, also one
        # recorded under an older definition (the raw largest record, or an earlier version
        # of bagmodel/strength.py), is read with the one definition of bagmodel/strength.py
        missing = [c for c in ANALYSED_COLUMNS if case.series is not None and c not in case.series]
        if missing:
            return Case(status="failed", message=f"series.csv lacks the columns {missing} "
                        f"(bagmodel/series.py defines them)", summary=summary, **base)
        try:
            f = failure_summary(case.series, STRAIN_WINDOW) if case.series is not None else {}
        except (KeyError, ValueError) as exc:
            return Case(status="failed", message=f"series.csv cannot give the failure point: {exc}",
                        summary=summary, **base)
        if f:
            f.pop("failure_index")
            changed = not math.isclose(float(summary.get("strength_kPa") or math.nan), f["strength_kPa"],
                                       rel_tol=1e-12)
            case.summary = dict(summary, **f, strength_recomputed_from_series=changed)
    return case


def study_bag_count(names):
    """The stack's bag count of a results folder from its case folder names: 3 (the paper's)
    where any three-bag folder is present or none is, else the one other count present (a
    user's study of 1, 2, 4, 5 or 6 bags); 3 when several other counts are present."""
    counts = {bag_count_of(n) for n in names} - {None, 0}
    if not counts or 3 in counts or len(counts) > 1:
        return 3
    return counts.pop()


def load_results(root, deltas=None, sigma3s=None, include_present=True, bags=None):
    """Read every expected case of the results folder ``root`` (``results/<preset>``).

    deltas, sigma3s : expected inclinations (deg) and confining stresses (kPa);
        default the paper's matrix (0, 5, 15, 30, 45 deg; 100, 200, 300 kPa).
        ``deltas="present"`` expects only the inclinations found on disk.
    include_present : also expect any other delta / sigma3 found on disk.
    bags : the stack's bag count; default :func:`study_bag_count` of the folders.

    Every combination delta x sigma3 and every calib_s<sigma3> (σ3 > 0: an unconfined
    stack has no calibration) is returned as a :class:`Case`, whatever became of it.
    Raises FileNotFoundError if ``root`` is not a folder.
    """
    if not os.path.isdir(root):
        raise FileNotFoundError(f"results folder {root!r} does not exist")
    found, ignored = [], []
    names = sorted(n for n in os.listdir(root) if os.path.isdir(os.path.join(root, n)))
    bags = study_bag_count(names) if bags is None else int(bags)
    for name in names:
        p = parse_case(name, bags)
        if p is None:
            if name not in ("analysis", "stale") and not name.startswith(".") and not name.startswith("periodic_"):
                ignored.append(name)      # periodic cells are read by analysis.calibration_phi
            continue
        found.append((name, p))
    if any(p[3] is None for _, p in found) and any(p[3] is not None for _, p in found):
        # folders without a seed (older runs) beside seed-named ones: the seed-named study is
        # read, the older folders are listed as ignored (their δ and σ3 are not expected)
        # rather than pooled as another packing
        ignored += [n for n, p in found if p[3] is None]
        found = [(n, p) for n, p in found if p[3] is not None]
    found_d = {p[1] for _, p in found if p[0] == "bagged"}
    found_s = {p[2] for _, p in found}
    seeds = tuple(sorted({p[3] for _, p in found}, key=seed_sort_key)) or (None,)
    if isinstance(deltas, str) and deltas == "present":
        exp_d = set(found_d)
    else:
        exp_d = {float(d) for d in (DELTAS if deltas is None else deltas)}
        if include_present:
            exp_d |= found_d
    exp_s = {float(s) for s in (SIGMA3S if sigma3s is None else sigma3s)}
    if include_present:
        exp_s |= found_s
    cases = {}
    for seed in seeds:
        for d in sorted(exp_d):
            for s in sorted(exp_s):
                name = case_name(d, s, bags=bags, seed=seed)
                cases[name] = _read_case(root, name, "bagged", d, s, seed)
        for s in sorted(x for x in exp_s if x > 0):
            name = case_name(0, s, bags=0, seed=seed)
            cases[name] = _read_case(root, name, "calib", None, s, seed)
    presets = {c.summary.get("preset") for c in cases.values() if c.summary and c.summary.get("preset")}
    preset = presets.pop() if len(presets) == 1 else (
        "+".join(sorted(presets)) if presets else os.path.basename(os.path.normpath(root)))
    return ResultSet(root=root, preset=preset, cases=cases, deltas=tuple(sorted(exp_d)),
                     sigma3s=tuple(sorted(exp_s)), ignored=tuple(ignored), seeds=seeds, bags=bags)
