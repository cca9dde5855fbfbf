"""The studies of ``bagmodel/studies.toml``: load, validate, expand into runs (stdlib only).

    from bagmodel import studies
    s = studies.get("matrix")
    for run in studies.expand(s, preset="fast", results="results"):
        run.folder, run.args         # results/fast/d0_s100, [--delta 0 --sigma3 100 ... --out ...]

A study expands into :class:`Run` s, one per folder.  Every case folder's name comes
from :func:`bagmodel.cases.case_name`; where a study has several seeds its
``case_folder`` template names the seed (``seed{seed}/{case}``), so a seed dimension
is one more loop over ``seeds``.  Bad input raises a one-line ValueError naming the
key, the value and what is accepted.
"""
from __future__ import annotations

import math
import os
import re
import tomllib
from dataclasses import dataclass, field

from .cases import _num, case_name
from .case_identity import BAG_COUNTS

STUDIES_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "studies.toml")
BIAXIAL = "yade_scripts/biaxial.py"
KINDS = ("grid", "settings", "named")

_COMMON = ("description", "kind", "preset", "folder", "set")
_KEYS = {
    "grid": _COMMON + ("deltas", "sigma3s", "calibration", "bags", "seeds", "seeds_per_preset", "case_folder",
                       "seeds_at_most"),
    "settings": _COMMON + ("sigma3", "reference", "rate_half", "order", "settings", "comparisons"),
    "named": _COMMON + ("cases",),
}
_SETTING_KEYS = ("knob", "seed", "set", "cases", "borrow_calibration")
_COMPARISON_KEYS = ("script", "args", "done")
_NAMED_KEYS = ("delta", "sigma3", "bags", "seed", "set", "must_complete", "in_suite")
_CASE_RE = re.compile(r"^d(\d+(?:\.\d+)?)$")
_SET_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*=\S+$")


@dataclass(frozen=True)
class Run:
    """One run: its folder, the script and its arguments (``--out`` included), and the file
    whose presence means it is finished.

    name     the folder relative to the study's folder (``d0_s100``, ``ref/calib_s100``,
             ``seed2/d0_s100``), the run's label in progress lines
    setting  the accuracy setting it belongs to (None elsewhere)
    """

    name: str
    folder: str
    args: tuple
    script: str = BIAXIAL
    done: str = "summary.json"
    setting: str | None = None
    seed: int | None = None

    @property
    def done_path(self):
        return os.path.join(self.folder, self.done)

    @property
    def is_case(self):
        """A biaxial.py case (it writes summary.json and run.log)."""
        return self.script == BIAXIAL


@dataclass(frozen=True)
class Setting:
    """One setting of a settings study (the accuracy map)."""

    name: str
    knob: str
    seed: int
    set: tuple
    cases: tuple                 # "calib" or "d<δ>", in run order
    borrow_calibration: bool


@dataclass(frozen=True)
class Study:
    name: str
    kind: str
    description: str
    preset: str
    folder: str
    set: tuple = ()
    # grid
    calibration_set: tuple = ()    # --set values of the calibration runs only (after ``set``)
    deltas: tuple = ()
    sigma3s: tuple = ()
    calibration: bool = False
    bags: int = 3
    seeds: tuple = (1,)
    case_folder: str = "{case}"
    seeds_per_preset: dict | None = None     # {preset or "default": N}: seeds 1..N, folders name the seed
    seeds_at_most: dict | None = None        # {δ: N}: that δ runs at seeds 1..min(N, the study's) only
    # settings
    sigma3: float | None = None
    reference: str | None = None
    rate_half: str | None = None
    order: tuple = ()
    settings: dict = field(default_factory=dict)
    comparisons: dict = field(default_factory=dict)
    # named: name -> dict(delta, sigma3, bags, seed, set, must_complete, in_suite)
    cases: dict = field(default_factory=dict)

    def root(self, preset=None, results="results"):
        """The study's folder under ``results``."""
        return os.path.join(results, self.folder.format(preset=preset or self.preset))

    # ---- settings studies
    def role(self, setting):
        """(knob, seed) of a declared setting, None for a name the study does not declare."""
        s = self.settings.get(setting)
        return None if s is None else (s.knob, s.seed)

    def lender(self, setting):
        """The setting whose calibration ``setting`` borrows (the reference at its seed), or None."""
        s = self.settings.get(setting)
        if s is None or not s.borrow_calibration:
            return None
        return next((o.name for o in self.settings.values()
                     if o.knob == self.reference and o.seed == s.seed), None)


# ------------------------------------------------------------------ validation

def _bad(where, key, value, accepted):
    return ValueError(f"{where}: {key} = {value!r} is not accepted ({accepted})")


def _check_keys(where, table, accepted):
    for k in table:
        if k not in accepted:
            raise ValueError(f"{where}: unknown key {k!r} (accepted: {', '.join(accepted)})")


def _str(where, key, v):
    if not isinstance(v, str) or not v:
        raise _bad(where, key, v, "a non-empty string")
    return v


def _bool(where, key, v):
    if not isinstance(v, bool):
        raise _bad(where, key, v, "true or false")
    return v


def _number(where, key, v, lo, hi):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
        raise _bad(where, key, v, f"a number in [{lo:g}, {hi:g}]")
    return v


def _numbers(where, key, v, lo, hi, empty_ok=True):
    if not isinstance(v, list) or (not v and not empty_ok) or any(
            isinstance(x, bool) or not isinstance(x, (int, float)) or not lo <= x <= hi for x in v) \
            or len(set(v)) != len(v):
        raise _bad(where, key, v, f"a list of distinct numbers in [{lo:g}, {hi:g}]"
                   + ("" if empty_ok else ", not empty"))
    return tuple(v)


def _int(where, key, v, allowed=None, lo=None):
    if isinstance(v, bool) or not isinstance(v, int) or (allowed and v not in allowed) or (lo is not None and v < lo):
        raise _bad(where, key, v, f"one of {', '.join(map(str, allowed))}" if allowed else f"an integer >= {lo}")
    return v


def _sets(where, key, v):
    if not isinstance(v, list) or any(not isinstance(x, str) or not _SET_RE.match(x) for x in v):
        raise _bad(where, key, v, "a list of 'KEY=VALUE' strings, as biaxial.py --set takes them")
    return tuple(v)


def _strings(where, key, v):
    if not isinstance(v, list) or any(not isinstance(x, str) for x in v):
        raise _bad(where, key, v, "a list of strings")
    return tuple(v)


def _parse_seeds_per_preset(where, v):
    if v is None:
        return None
    if not isinstance(v, dict) or "default" not in v:
        raise _bad(where, "seeds_per_preset", v, "a table {default = N, <preset> = N, ...}")
    return {str(k): _int(where, f"seeds_per_preset.{k}", n, lo=1) for k, n in v.items()}


def _parse_grid(where, t, base):
    per_preset = _parse_seeds_per_preset(where, t.get("seeds_per_preset"))
    if per_preset is not None and ("seeds" in t or "case_folder" in t):
        raise _bad(where, "seeds_per_preset", per_preset, "either seeds_per_preset (folders named by "
                   "bagmodel.cases.case_name with the seed) or seeds/case_folder, not both")
    seeds = tuple(_int(where, "seeds", s, lo=0) for s in t.get("seeds", [1])) \
        if isinstance(t.get("seeds", [1]), list) and t.get("seeds", [1]) else None
    if seeds is None or len(set(seeds)) != len(seeds):
        raise _bad(where, "seeds", t.get("seeds"), "a non-empty list of distinct integers >= 0")
    case_folder = _str(where, "case_folder", t.get("case_folder", "{case}"))
    if "{case}" not in case_folder or (len(seeds) > 1 and "{seed}" not in case_folder):
        raise _bad(where, "case_folder", case_folder,
                   "a template holding {case}, and {seed} when there is more than one seed")
    try:
        case_folder.format(case="x", seed=1)
    except (KeyError, IndexError, ValueError):
        raise _bad(where, "case_folder", case_folder, "only {case} and {seed} may be replaced") from None
    calibration = _bool(where, "calibration", t.get("calibration", False))
    sigma3s = _numbers(where, "sigma3s", t.get("sigma3s"), 0, 10000, empty_ok=False)
    if calibration and 0 in sigma3s:
        raise _bad(where, "sigma3s", list(sigma3s), "σ3 > 0 with calibration = true: loose fill has no strength")
    bags = _int(where, "bags", t.get("bags", 3), allowed=(1, 3))
    deltas = _numbers(where, "deltas", t.get("deltas", []), 0, 90)
    if not deltas and not calibration:
        raise _bad(where, "deltas", [], "at least one δ, or calibration = true")
    at_most = t.get("seeds_at_most")
    if at_most is not None:
        if per_preset is None or not isinstance(at_most, dict):
            raise _bad(where, "seeds_at_most", at_most, "a table {\"<δ>\" = N, ...} beside seeds_per_preset")
        parsed = {}
        for k, n in at_most.items():
            try:
                d = float(k)
            except ValueError:
                raise _bad(where, "seeds_at_most", k, "keys that are δ of the study's deltas") from None
            if d not in deltas:
                raise _bad(where, "seeds_at_most", k, f"keys that are δ of the study's deltas {list(deltas)}")
            parsed[d] = _int(where, f"seeds_at_most.{k}", n, lo=1)
        at_most = parsed
    return Study(deltas=deltas, sigma3s=sigma3s, calibration=calibration, bags=bags, seeds=seeds,
                 case_folder=case_folder, seeds_per_preset=per_preset, seeds_at_most=at_most, **base)


def _parse_case_key(where, c):
    if c == "calib":
        return c
    m = _CASE_RE.match(c) if isinstance(c, str) else None
    if not m or float(m.group(1)) > 90:
        raise _bad(where, "cases", c, "'calib' or 'd<δ>' with δ in [0, 90]")
    return c


def _tables(where, group, raw, keys):
    """(name, where, table) of each sub-table [<where>.<group>.<name>], its keys checked."""
    for name, c in raw.items():
        if not isinstance(c, dict):
            raise _bad(where, f"{group}.{name}", c, "a table")
        w = f"{where}.{group}.{name}"
        _check_keys(w, c, keys)
        yield name, w, c


def _parse_settings(where, t, base):
    sigma3 = _number(where, "sigma3", t.get("sigma3"), 0, 10000)
    if not sigma3 > 0:
        raise _bad(where, "sigma3", sigma3, "σ3 > 0: every setting has a calibration")
    raw = t.get("settings")
    if not isinstance(raw, dict) or not raw:
        raise _bad(where, "settings", raw, "a table of settings, [<study>.settings.<name>]")
    settings = {}
    for name, w, s in _tables(where, "settings", raw, _SETTING_KEYS):
        cases = s.get("cases")
        if not isinstance(cases, list) or not cases or len(set(map(str, cases))) != len(cases):
            raise _bad(w, "cases", cases, "a non-empty list of distinct 'calib' or 'd<δ>'")
        cases = tuple(_parse_case_key(w, c) for c in cases)
        borrow = _bool(w, "borrow_calibration", s.get("borrow_calibration", False))
        if borrow and "calib" in cases:
            raise _bad(w, "cases", list(cases), "no 'calib' when borrow_calibration = true")
        settings[name] = Setting(name=name, knob=_str(w, "knob", s.get("knob", name)),
                                 seed=_int(w, "seed", s.get("seed", 1), lo=0),
                                 set=_sets(w, "set", s.get("set", [])), cases=cases, borrow_calibration=borrow)
    reference = _str(where, "reference", t.get("reference"))
    if reference not in settings or settings[reference].knob != reference or settings[reference].seed != 1:
        raise _bad(where, "reference", reference, f"a setting at seed 1 of its own knob: {', '.join(settings)}")
    rate_half = t.get("rate_half")
    if rate_half is not None and rate_half not in settings:
        raise _bad(where, "rate_half", rate_half, f"one of the settings: {', '.join(settings)}")
    pairs = {}
    for s in settings.values():
        w = f"{where}.settings.{s.name}"
        if s.knob not in settings or settings[s.knob].knob != s.knob:
            raise _bad(w, "knob", s.knob, "the name of a setting that is its own knob (the seed-1 setting of that knob)")
        if (s.knob, s.seed) in pairs:
            raise _bad(w, "seed", s.seed, f"a seed not already run for knob {s.knob!r} (by {pairs[(s.knob, s.seed)]})")
        pairs[(s.knob, s.seed)] = s.name
    for s in settings.values():
        if s.borrow_calibration and (reference, s.seed) not in pairs:
            raise _bad(f"{where}.settings.{s.name}", "borrow_calibration", True,
                       f"only when the reference is run at seed {s.seed} too")
    comps = {}
    for name, w, c in _tables(where, "comparisons", t.get("comparisons") or {}, _COMPARISON_KEYS):
        if name in settings:
            raise _bad(w, "name", name, "a name that is not also a setting")
        comps[name] = dict(script=_str(w, "script", c.get("script")), args=_strings(w, "args", c.get("args", [])),
                           done=_str(w, "done", c.get("done")))
    order = t.get("order", list(settings) + list(comps))
    everything = list(settings) + list(comps)
    if not isinstance(order, list) or sorted(map(str, order)) != sorted(everything):
        missing = sorted(set(everything) - set(order)) if isinstance(order, list) else everything
        extra = sorted(set(map(str, order)) - set(everything)) if isinstance(order, list) else []
        raise _bad(where, "order", order, "every setting and comparison exactly once"
                   + (f"; missing {', '.join(missing)}" if missing else "")
                   + (f"; not declared {', '.join(extra)}" if extra else ""))
    return Study(sigma3=sigma3, reference=reference, rate_half=rate_half, order=tuple(order),
                 settings=settings, comparisons=comps, **base)


def _parse_named(where, t, base):
    raw = t.get("cases")
    if not isinstance(raw, dict) or not raw:
        raise _bad(where, "cases", raw, "a table of cases, [<study>.cases.<name>]")
    cases = {}
    for name, w, c in _tables(where, "cases", raw, _NAMED_KEYS):
        cases[name] = dict(delta=_number(w, "delta", c.get("delta"), 0, 90),
                           sigma3=_number(w, "sigma3", c.get("sigma3"), 0, 10000),
                           bags=_int(w, "bags", c.get("bags", 3), allowed=BAG_COUNTS),
                           seed=_int(w, "seed", c.get("seed", 1), lo=0),
                           set=_sets(w, "set", c.get("set", [])),
                           must_complete=_bool(w, "must_complete", c.get("must_complete", False)),
                           in_suite=_bool(w, "in_suite", c.get("in_suite", True)))
    return Study(cases=cases, **base)


def parse(data, source="studies.toml"):
    """dict study name -> :class:`Study` from the parsed TOML ``data``; ValueError on bad input."""
    if not isinstance(data, dict) or not data:
        raise ValueError(f"{source}: no study declared")
    out = {}
    for name, t in data.items():
        where = f"{source}: [{name}]"
        if not isinstance(t, dict):
            raise _bad(f"{source}", name, t, "a table [<study>]")
        kind = t.get("kind")
        if kind not in KINDS:
            raise _bad(where, "kind", kind, f"one of {', '.join(KINDS)}")
        _check_keys(where, t, _KEYS[kind])
        folder = _str(where, "folder", t.get("folder"))
        try:
            folder.format(preset="p")
        except (KeyError, IndexError, ValueError):
            raise _bad(where, "folder", folder, "a path; only {preset} may be replaced") from None
        if os.path.isabs(folder) or ".." in folder.split("/"):
            raise _bad(where, "folder", folder, "a relative path inside the results folder")
        base = dict(name=name, kind=kind, folder=folder,
                    description=_str(where, "description", t.get("description")),
                    preset=_str(where, "preset", t.get("preset")),
                    set=_sets(where, "set", t.get("set", [])))
        out[name] = {"grid": _parse_grid, "settings": _parse_settings, "named": _parse_named}[kind](where, t, base)
    return out


_cache = {}


def load(path=STUDIES_FILE):
    """Every study of ``path`` (default bagmodel/studies.toml), validated; cached per path."""
    key = os.path.abspath(path)
    mtime = os.path.getmtime(path)
    if key not in _cache or _cache[key][0] != mtime:
        with open(path, "rb") as fh:
            try:
                data = tomllib.load(fh)
            except tomllib.TOMLDecodeError as exc:
                raise ValueError(f"{path}: not valid TOML ({exc})") from None
        _cache[key] = (mtime, parse(data, source=os.path.relpath(path)))
    return _cache[key][1]


def get(name, studies=None):
    """The study ``name``; ValueError naming it and the studies declared when there is none."""
    studies = load() if studies is None else studies
    if name not in studies:
        raise ValueError(f"study {name!r} is not defined (accepted: {', '.join(studies)})")
    return studies[name]


# ------------------------------------------------------------------ expansion

def _sets_args(sets):
    out = []
    for s in sets:
        out += ["--set", s]
    return out


def case_args(delta, sigma3, preset, bags=3, seed=1, sets=(), out=None):
    """biaxial.py's arguments for one case (--out last)."""
    args = ["--delta", _num(delta if bags else 0), "--sigma3", _num(sigma3), "--preset", preset,
            "--bags", str(int(bags)), "--seed", str(int(seed))] + _sets_args(sets)
    return tuple(args + (["--out", out] if out is not None else []))


def study_seeds(study, preset=None, n_seeds=None):
    """The packing seeds a grid study runs at ``preset``: 1..N for a study with
    seeds_per_preset (N = n_seeds, else the study's number for that preset, else its
    default), its fixed ``seeds`` otherwise (n_seeds must then be None)."""
    preset = preset or study.preset
    if study.seeds_per_preset is None:
        if n_seeds is not None:
            raise ValueError(f"study {study.name!r} runs the fixed seeds {list(study.seeds)}: "
                             f"SEEDS/--seeds={n_seeds} is not accepted for it")
        return tuple(study.seeds)
    n = study.seeds_per_preset.get(preset, study.seeds_per_preset["default"]) if n_seeds is None else n_seeds
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ValueError(f"SEEDS/--seeds={n!r} is not accepted (accepted: an integer >= 1)")
    return tuple(range(1, n + 1))


def _grid_runs(study, preset, root, deltas, sigma3s, n_seeds=None):
    runs = []
    for seed in study_seeds(study, preset, n_seeds):
        cases = [(d, s, study.bags) for d in deltas for s in sigma3s
                 if seed <= (study.seeds_at_most or {}).get(float(d), seed)]
        if study.calibration:
            # no calibration of loose fill without confinement (σ3 = 0: an unconfined bag)
            cases += [(0, s, 0) for s in sigma3s if s > 0]
        for d, s, bags in cases:
            if study.seeds_per_preset is not None:
                name = case_name(d, s, bags, seed)
            else:
                name = study.case_folder.format(case=case_name(d, s, bags), seed=seed)
            folder = os.path.join(root, name)
            runs.append(Run(name=name, folder=folder, seed=seed,
                            args=case_args(d, s, preset, bags, seed,
                                           study.set + (study.calibration_set if not bags else ()), folder)))
    return runs


def _settings_runs(study, preset, root):
    runs = []
    for item in study.order:
        if item in study.comparisons:
            c = study.comparisons[item]
            folder = os.path.join(root, item)
            fmt = dict(preset=preset, sigma3=_num(study.sigma3))
            args = ["--preset", preset] + _sets_args(study.set) + [a.format(**fmt) for a in c["args"]]
            runs.append(Run(name=item, folder=folder, script=c["script"], done=c["done"].format(**fmt),
                            args=tuple(args + ["--out", folder])))
            continue
        s = study.settings[item]
        for c in s.cases:
            delta, bags = (0, 0) if c == "calib" else (float(c[1:]), 3)
            name = f"{s.name}/{case_name(delta, study.sigma3, bags)}"
            folder = os.path.join(root, name)
            runs.append(Run(name=name, folder=folder, setting=s.name, seed=s.seed,
                            args=case_args(delta, study.sigma3, preset, bags, s.seed, study.set + s.set, folder)))
    return runs


def _named_runs(study, preset, root):
    runs = []
    for name, c in study.cases.items():
        folder = os.path.join(root, name)
        runs.append(Run(name=name, folder=folder, seed=c["seed"],
                        args=case_args(c["delta"], c["sigma3"], preset, c["bags"], c["seed"],
                                       study.set + c["set"], folder)))
    return runs


def expand(study, preset=None, results="results", deltas=None, sigma3s=None, n_seeds=None):
    """The runs of ``study`` (a Study or its name) in run order, with folders under ``results``.

    preset: default the study's; deltas, sigma3s: replace a grid study's (ValueError for
    another kind of study).  They are checked only for being distinct numbers >= 0: the
    range of a case is biaxial.py's to judge, so that a case it rejects fails alone."""
    if isinstance(study, str):
        study = get(study)
    preset = preset or study.preset
    root = study.root(preset, results)
    if study.kind != "grid" and n_seeds is not None:
        raise ValueError(f"study {study.name!r} is a {study.kind} study: SEEDS/--seeds={n_seeds} is "
                         "accepted only for a grid study (its settings name their seeds)")
    if study.kind != "grid" and (deltas is not None or sigma3s is not None):
        raise ValueError(f"study {study.name!r} is a {study.kind} study: deltas and sigma3s can be "
                         "chosen only for a grid study")
    if study.kind == "grid":
        w = f"study {study.name!r}"
        d = study.deltas if deltas is None else _numbers(w, "deltas", list(deltas), 0, math.inf)
        s = study.sigma3s if sigma3s is None else _numbers(w, "sigma3s", list(sigma3s), 0, math.inf, empty_ok=False)
        return _grid_runs(study, preset, root, d, s, n_seeds)
    if study.kind == "settings":
        return _settings_runs(study, preset, root)
    return _named_runs(study, preset, root)


# ------------------------------------------------------------------ yade-batch table

TABLE_HEADER = """\
# yade-batch table: yade-batch yade_scripts/matrix.table yade_scripts/biaxial.py
# Each line is one case and packing seed of the paper's matrix (plus the unbagged
# calibration), seeds 1..N as `make matrix SEEDS=N` runs them (--seeds N below);
# biaxial.py reads its line with readParamsFromTable and writes
# results/<preset>/<case>/ exactly as `make case` does.  Generated from
# bagmodel/studies.toml, do not edit:
#     /usr/bin/python3 -m yade_scripts.study table matrix --preset fast [--seeds N] > yade_scripts/matrix.table
# (--preset for another preset; yade_scripts/slurm_matrix.sh also takes SOILBAG_PRESET).
# yade-batch evaluates each value as Python, so the preset name is quoted.
"""


def table(study, preset=None, n_seeds=None):
    """The yade-batch table of a grid study whose cases land in results/<preset>/<case>/ with
    no overrides (what biaxial.py can read from a table line): one line per case and seed."""
    if isinstance(study, str):
        study = get(study)
    if study.kind != "grid" or study.folder != "{preset}" or study.set or study.seeds_per_preset is None:
        raise ValueError(f"study {study.name!r} is not accepted for a yade-batch table (accepted: a grid "
                         "study into results/<preset>/<case>/ with seeds_per_preset and no --set overrides)")
    preset = preset or study.preset
    lines = [TABLE_HEADER + f"{'description':<20}{'delta':<7}{'sigma3':<8}{'preset':<8}{'bags':<6}seed"]
    for r in expand(study, preset, results="", n_seeds=n_seeds):
        a = dict(zip(r.args[::2], r.args[1::2]))
        lines.append(f"{r.name:<20}{a['--delta']:<7}{a['--sigma3']:<8}{repr(preset):<8}{a['--bags']:<6}{a['--seed']}")
    return "\n".join(lines) + "\n"
