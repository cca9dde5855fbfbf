"""What a case is, how a finished run's identity is read, and what a study does with a folder.

**A case** is asked for as (δ, σ3, bags, seed, preset, ``--set`` overrides): a
:class:`CaseRequest`.  The accepted ranges and the defaults below are the command line's
(``yade_scripts/biaxial.py`` builds its options from them) and every other reader's.

**Its identity** is what decides a run's outputs besides the code: (δ, σ3, bags, seed, the
full parameter set the preset and its overrides give), :func:`case_key`.  A preset's
description does not count (NOT_PHYSICS).  A finished run records its identity in its
``summary.json``; :func:`recorded_parameters` reads an older run's parameters as what its
code did, so a preset as written still matches the runs it made.

**A folder of a study** is, for the run asked of it (:func:`classify`):

``finished``  its summary.json records this run's identity (whatever its status);
``stale``     its summary.json records another identity: a preset edited since, other
              overrides, another case.  It is kept and counted nowhere; the study runner's
              ``--rerun-stale`` moves it aside (:func:`stale_destination`) and runs the case;
``copy``      empty, and a complete run of the same identity and mechanics is finished
              elsewhere under the results folder (a donor, :func:`donors`);
``run``       anything else.

The mechanics a run was made by (its ``code_sha256``) decide whether it may be *copied*
into another folder; they do not make a finished run in place stale (``biaxial.py``
accepts the same folder on the same grounds).

Plain Python and numpy-free: no YADE, no argument parser.  Bad input raises
:class:`CaseInputError` (a ValueError) whose one-line message names the parameter, the value
and the accepted range.
"""
from __future__ import annotations

import fcntl
import json
import math
import os
from dataclasses import dataclass

from .parameters import INTERFACE_INTRODUCED, ParameterError, load_preset, preset_names
from .records import code_hash

# ------------------------------------------------------------------ what a case is

DELTA_RANGE_DEG = (0.0, 90.0)          # bag inclination δ to σ1
SIGMA3_RANGE_KPA = (0.0, 10000.0)      # confining stress; 0 = unconfined (no side walls, no fill)
BAG_COUNTS = (0, 1, 2, 3, 4, 5, 6)     # 0 = the unbagged calibration of the fill; 3 the paper's stack
DEFAULT_PRESET = "fast"
DEFAULT_BAGS = 3
DEFAULT_SEED = 1
MIN_SEED = 0

# the command-line flags that make up a case (each takes a value); a run asked for with any
# other flag (--vtk, --checkpoint-records, --allow-unsafe-dt, ...) is never a copy of another
IDENTITY_FLAGS = ("--delta", "--sigma3", "--preset", "--bags", "--seed", "--set", "--out")
NOT_PHYSICS = (("numerics", "description"),)     # keys of `parameters` that do not change a run

# keys added to the parameters after runs were recorded, with the value that does what the
# code before them did: no soft preparation (prep_stiffness_scale 0, no prep_contacts)
ADDED_KEYS = ((("numerics", "prep_stiffness_scale"), 0.0), (("prep_contacts",), None),
              (("geometry", "bag_particle_spacing"), "paper"),
              (("numerics", "stop_drop_fraction"), 0.0), (("numerics", "stop_strain_margin"), 0.03),
              (("numerics", "stop_eps1_floor"), 0.08), (("geometry", "stack_columns"), 1))


class CaseInputError(ValueError):
    """A case asked for with bad input; the message is one line naming the parameter."""


def number(name, text, lo, hi, lo_open=False):
    """``text`` as a float in [lo, hi] ((lo, hi] with ``lo_open``), else CaseInputError."""
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise CaseInputError(f"{name}={text!r} is not a number") from None
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo):
        raise CaseInputError(
            f"{name}={text} is outside the accepted range {'(' if lo_open else '['}{lo:g}, {hi:g}]")
    return v


def integer(name, text, allowed=None, lo=None):
    """``text`` as an int, one of ``allowed`` and >= ``lo`` where given, else CaseInputError."""
    try:
        v = int(text)
    except (TypeError, ValueError):
        raise CaseInputError(f"{name}={text!r} is not an integer") from None
    if allowed is not None and v not in allowed:
        raise CaseInputError(f"{name}={v} is not accepted (accepted: {', '.join(map(str, allowed))})")
    if lo is not None and v < lo:
        raise CaseInputError(f"{name}={v} must be >= {lo}")
    return v


def preset_name(name, text):
    """``text`` if it names a preset of bagmodel/presets.toml, else CaseInputError."""
    names = preset_names()
    if text not in names:
        raise CaseInputError(f"{name}={text!r} is not defined (accepted: {', '.join(names)})")
    return text


def parse_overrides(items):
    """{key: value} of ``--set KEY=VALUE`` items, in their order; a value that reads as an
    integer is an int, as a number a float, else the text."""
    out = {}
    for item in items:
        if "=" not in item:
            raise CaseInputError(f"--set {item!r} must have the form KEY=VALUE")
        k, v = item.split("=", 1)
        try:
            out[k] = int(v) if v.strip().lstrip("-").isdigit() else float(v)
        except ValueError:
            out[k] = v
    return out


@dataclass(frozen=True)
class CaseRequest:
    """One case as asked for: δ (deg), σ3 (kPa), bags, packing seed, preset and its overrides
    (``--set`` pairs, in order).  :meth:`check` judges it; :meth:`key` is its identity."""

    delta_deg: float
    sigma3_kPa: float
    n_bags: int = DEFAULT_BAGS
    seed: int = DEFAULT_SEED
    preset: str = DEFAULT_PRESET
    overrides: tuple = ()

    @property
    def override_dict(self):
        return dict(self.overrides)

    def check(self):
        """CaseInputError for a case no run can stand for; returns self."""
        number("--delta", self.delta_deg, *DELTA_RANGE_DEG)
        number("--sigma3", self.sigma3_kPa, *SIGMA3_RANGE_KPA)
        integer("--bags", self.n_bags, allowed=BAG_COUNTS)
        integer("--seed", self.seed, lo=MIN_SEED)
        preset_name("--preset", self.preset)
        if self.sigma3_kPa == 0 and self.n_bags == 0:
            raise CaseInputError("--sigma3=0 with --bags=0 is an unconfined test of loose fill, which has no "
                                 "strength; use --bags 1 to 6, or sigma3 > 0")
        return self

    def load_preset(self):
        """The preset with the overrides applied (bagmodel.parameters.Preset; ParameterError
        on a bad override, or on a bag count its stack cannot lay out: running bond needs whole
        courses, bagmodel.geometry.check_stack).  Without bags the stack's arrangement is
        dropped (geometry.stack_columns = 1): the calibration of a running-bond study lays its
        fill as any calibration does."""
        p = load_preset(self.preset, overrides=self.override_dict)
        from .geometry import check_stack
        if self.n_bags == 0 and p.geometry.stack_columns != 1:
            # no bags, no arrangement (BAGS_ONLY): the fill is laid in the column's box, as
            # bagmodel.geometry.stack_columns_of and fitted_box take it for no bags
            import dataclasses
            return dataclasses.replace(p, geometry=dataclasses.replace(p.geometry, stack_columns=1))
        try:
            check_stack(self.n_bags, p.geometry.stack_columns, name="--bags")
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        return p

    def key(self, preset=None):
        """:func:`case_key` of this case; ``preset``: its loaded Preset, if at hand."""
        p = preset if preset is not None else self.load_preset()
        return case_key(self.delta_deg, self.sigma3_kPa, self.n_bags, self.seed, p.as_dict())

    @classmethod
    def from_args(cls, args):
        """(request, out, other) of a biaxial.py command line: the case its identity flags ask
        for (defaults where absent), its ``--out`` (None if absent), and the tokens that are not
        identity flags or their values.  CaseInputError on a missing δ or σ3 or a bad value."""
        values, sets, other = {}, [], []
        it = iter(args)
        for tok in it:
            if tok not in IDENTITY_FLAGS:
                other.append(tok)
                continue
            val = next(it, None)
            if val is None:
                raise CaseInputError(f"{tok} needs a value")
            if tok == "--set":
                sets.append(val)
            else:
                values[tok] = val
        for flag in ("--delta", "--sigma3"):
            if flag not in values:
                raise CaseInputError(f"{flag} is required")
        req = cls(delta_deg=number("--delta", values["--delta"], *DELTA_RANGE_DEG),
                  sigma3_kPa=number("--sigma3", values["--sigma3"], *SIGMA3_RANGE_KPA),
                  n_bags=integer("--bags", values.get("--bags", DEFAULT_BAGS), allowed=BAG_COUNTS),
                  seed=integer("--seed", values.get("--seed", DEFAULT_SEED), lo=MIN_SEED),
                  preset=values.get("--preset", DEFAULT_PRESET),
                  overrides=tuple(parse_overrides(sets).items()))
        return req.check(), values.get("--out"), tuple(other)

    @classmethod
    def recorded(cls, summary):
        """The request a finished run's summary.json records (its ``overrides`` included);
        KeyError/TypeError/ValueError when it does not record one."""
        ov = summary.get("overrides") or {}
        if not isinstance(ov, dict):
            raise TypeError(f"overrides={ov!r} is not a table")
        return cls(delta_deg=float(summary["delta_deg"]), sigma3_kPa=float(summary["sigma3_kPa"]),
                   n_bags=int(summary["n_bags"]), seed=int(summary["seed"]), preset=str(summary["preset"]),
                   overrides=tuple(ov.items()))


# ------------------------------------------------------------------ identity

# the stop rule's margin and floor mean nothing while the rule is off (stop_drop_fraction 0)
STOP_RULE_DETAILS = ("stop_strain_margin", "stop_eps1_floor")


# keys that only the bags read: a run without bags is the same run whatever they say
# (bagmodel.geometry.stack_columns_of gives a column for no bags)
BAGS_ONLY = (("geometry", "stack_columns"),)


def canonical_parameters(parameters, n_bags=None):
    """The parameters as JSON text, without the keys that do not change a run (the
    description; the stop rule's margin and floor while the rule is off; for ``n_bags`` = 0,
    the unbagged calibration, the arrangement of a stack it does not have)."""
    p = json.loads(json.dumps(parameters, sort_keys=True, default=str))
    for section, key in NOT_PHYSICS + (BAGS_ONLY if n_bags == 0 else ()):
        p.get(section, {}).pop(key, None)
    num = p.get("numerics", {})
    if isinstance(num, dict) and not num.get("stop_drop_fraction"):
        for key in STOP_RULE_DETAILS:
            num.pop(key, None)
    return json.dumps(p, sort_keys=True)


def case_key(delta_deg, sigma3_kPa, n_bags, seed, parameters):
    """What decides a run's outputs, besides the code: (δ, σ3, bags, seed, parameters)."""
    return (round(float(delta_deg), 9), round(float(sigma3_kPa), 9), int(n_bags), int(seed),
            canonical_parameters(parameters, int(n_bags)))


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
    the physical time) does not.  A run recorded before the pair ``bag_interface`` existed
    gets it as its code had it (:func:`with_interface_of_older_runs`).  A ``parameters`` that
    is not a dict raises TypeError."""
    params = json.loads(json.dumps(summary["parameters"]))
    if not isinstance(params, dict):
        raise TypeError(f"parameters={params!r} is not a table of parameters")
    for path, value in ADDED_KEYS:
        section = params
        for key in path[:-1]:
            section = section.setdefault(key, {})
        section.setdefault(path[-1], value)
    with_interface_of_older_runs(params)
    if "budget_dt_s" in params or params.get("prep_contacts") is not None:
        return params
    dt = summary.get("dt_s")
    if isinstance(dt, (int, float)) and dt > 0:
        params["budget_dt_s"] = float(dt)
    return params


def with_interface_of_older_runs(params):
    """A run's recorded ``parameters`` (dict, as :meth:`Preset.as_dict` gave them) with the
    ``bag_interface`` pair filled in where the run was recorded before the pair existed:
    Table 1's record gets :data:`INTERFACE_INTRODUCED`, and ``contacts`` (and
    ``prep_contacts``, when recorded) get it scaled as :func:`load_preset` scales it, k_s by
    the run's ``stiffness_scale`` (``prep_stiffness_scale``), η_s by its ``damping_scale``.
    With μ = 0 the pair reaches YADE with the bag material's k_s = 0, as the code before it
    did, so the filled-in run is the run it recorded.  A record that has the pair, or no
    contacts at all, is returned as it is.  Called by :func:`recorded_parameters`."""
    num = params.get("numerics") or {}
    fd = num.get("damping_scale")

    def fill(section, fs):
        c = params.get(section)
        if isinstance(c, dict) and "bag_interface" not in c and isinstance(fs, (int, float)) \
                and isinstance(fd, (int, float)):
            c["bag_interface"] = {"ks": INTERFACE_INTRODUCED["ks"] * fs,
                                  "eta_s": INTERFACE_INTRODUCED["eta_s"] * fd,
                                  "mu": INTERFACE_INTRODUCED["mu"]}
    t1 = params.get("table1")
    if isinstance(t1, dict) and "bag_interface" not in t1:
        t1["bag_interface"] = dict(INTERFACE_INTRODUCED)
    fill("contacts", num.get("stiffness_scale"))
    fill("prep_contacts", num.get("prep_stiffness_scale"))
    return params


def recorded_key(summary):
    """:func:`case_key` of the run a summary.json records (KeyError, TypeError or ValueError
    when it records none)."""
    return case_key(summary["delta_deg"], summary["sigma3_kPa"], summary["n_bags"], summary["seed"],
                    recorded_parameters(summary))


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def identity_difference(recorded, requested):
    """The first difference between two :func:`case_key` s as one phrase, or None when equal:
    ``"numerics.axial_strain_rate_per_s 0.4 on record, 0.2 asked for"``."""
    if recorded == requested:
        return None
    for i, name in enumerate(("delta_deg", "sigma3_kPa", "n_bags", "seed")):
        if recorded[i] != requested[i]:
            return f"{name} {recorded[i]:g} on record, {requested[i]:g} asked for"
    a, b = _flat(json.loads(recorded[4])), _flat(json.loads(requested[4]))
    diff = sorted(k for k in a.keys() | b.keys() if a.get(k, "(absent)") != b.get(k, "(absent)"))
    more = f" (and {len(diff) - 1} more)" if len(diff) > 1 else ""
    k = diff[0]
    return f"{k} {a.get(k, '(absent)')} on record, {b.get(k, '(absent)')} asked for{more}"


STOP_RULE_KEYS = ("stop_drop_fraction",) + STOP_RULE_DETAILS


def _stop_rule_of(key):
    """(the key without the stop rule's keys, whether the rule is on) of a :func:`case_key`."""
    p = json.loads(key[4])
    num = p.get("numerics") if isinstance(p.get("numerics"), dict) else {}
    on = bool(num.get("stop_drop_fraction"))
    for k in STOP_RULE_KEYS:
        num.pop(k, None)
    return key[:4] + (json.dumps(p, sort_keys=True),), on


def uncut_answers(recorded, requested, summary=None, folder=None):
    """True when a run recorded without a stop rule answers a request that differs from it only
    by asking for one.  The stopped run's records would be the first records of the whole run,
    bit for bit, so the whole run answers when the requested rule, replayed on its series
    (``folder``/series.csv, bagmodel.stop_rule.replay), changes none of its results
    (strength, failure kind, ε1 and T at failure) and the run is complete (``summary``).
    Without the folder, or for any other difference, False.  The converse never holds: a
    stopped run lacks the whole run's tail."""
    rec, rec_on = _stop_rule_of(recorded)
    req, req_on = _stop_rule_of(requested)
    if rec_on or not req_on or rec != req or folder is None or (summary or {}).get("status") != "complete":
        return False
    from .records import read_csv
    from .stop_rule import StopRule, replay
    num = json.loads(requested[4]).get("numerics", {})
    try:
        rule = StopRule(num["stop_drop_fraction"], num["stop_strain_margin"], num["stop_eps1_floor"])
        series = read_csv(os.path.join(folder, "series.csv"))
        return all(replay(series, rule)["same"].values())
    except (KeyError, OSError, ValueError, TypeError):
        return False


def stale_reason(summary, requested_key, folder=None):
    """Why the run a summary.json records is not the run ``requested_key`` asks for, or None
    when it is: the same identity, or, with its ``folder``, a complete run without a stop rule
    that the requested rule would not change (:func:`uncut_answers`).  A summary that records
    no identity is stale too."""
    try:
        rec = recorded_key(summary)
    except (KeyError, TypeError, ValueError, AttributeError):
        return "its summary.json records no case identity"
    diff = identity_difference(rec, requested_key)
    if diff is not None and uncut_answers(rec, requested_key, summary, folder):
        return None
    return diff


def stale_against_its_preset(summary):
    """Why a finished run is stale against its own request made today -- its δ, σ3, bags,
    seed, preset as written now and its recorded overrides -- or None when it is current.
    None too where that cannot be judged (a preset of another file, a summary without its
    request): such a run is read as it is."""
    try:
        req = CaseRequest.recorded(summary)
        if req.preset not in preset_names():
            return None
        key = req.key()
    except (KeyError, TypeError, ValueError, AttributeError, ParameterError):
        return None
    return stale_reason(summary, key)


def run_key(args):
    """case_key of a biaxial.py command line, or None when it carries any other flag or is
    bad input (such a run is always run, and reports its own bad input)."""
    try:
        req, _out, other = CaseRequest.from_args(args)
        if other:
            return None
        return req.key()
    except (CaseInputError, ParameterError, ValueError, TypeError):
        return None


def request_key(args):
    """case_key of what a biaxial.py command line asks for, whatever other flags it carries
    (they do not change the case), or None when its identity flags are bad input."""
    try:
        return CaseRequest.from_args(args)[0].key()
    except (CaseInputError, ParameterError, ValueError, TypeError):
        return None


# ------------------------------------------------------------------ donors: copies from elsewhere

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


def donor_key(summary, code=None):
    """case_key of a finished run that can stand for a new one elsewhere, or None: it must be
    complete, with a safe time step, the preset's checkpoint interval, and the mechanics of the
    working tree (``code``: a CodeCheck, default against the working tree)."""
    try:
        if summary.get("status") != "complete" or summary.get("allow_unsafe_dt"):
            return None
        params = recorded_parameters(summary)
        ck = summary.get("checkpoint_records")
        if ck is not None and ck != params["numerics"]["checkpoint_every_records"]:
            return None
        if not (code or CodeCheck()).same(summary):
            return None
        return recorded_key(summary)
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def read_summary(folder):
    """The parsed summary.json of ``folder``, or None when absent or unreadable."""
    try:
        with open(os.path.join(folder, "summary.json")) as fh:
            s = json.load(fh)
    except (OSError, ValueError):
        return None
    return s if isinstance(s, dict) else None


def donors(results, code=None):
    """{case_key: folder} of every finished run under ``results`` that can stand for a new
    one (the first found, in sorted order, when several hold one case)."""
    code = code or CodeCheck()
    found = {}
    for top, dirs, files in os.walk(results):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        if "summary.json" not in files:
            continue
        s = read_summary(top)
        key = donor_key(s, code) if s is not None else None
        if key is not None:
            found.setdefault(key, top)
    return found


def is_empty(folder):
    try:
        return not os.path.exists(folder) or not os.listdir(folder)
    except OSError:
        return False


def is_locked(folder):
    """True while a run holds <folder>/.lock (yade_scripts.run_case.lock_case)."""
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


def find_donor(run, index, emptied=False):
    """The folder of a finished run that can stand for ``run`` (bagmodel.studies.Run), or
    None: not a case, folder not empty (unless ``emptied``: it will be moved aside first),
    another flag, no such run, or its run still holds its lock."""
    if not run.is_case or not (emptied or is_empty(run.folder)):
        return None
    key = run_key(run.args)
    donor = index.get(key) if key is not None else None
    if donor is None or os.path.abspath(donor) == os.path.abspath(run.folder) or is_locked(donor):
        return None
    return donor


# ------------------------------------------------------------------ a study's folders

STALE_FOLDER = "stale"


def stale_destination(folder):
    """Where ``--rerun-stale`` moves a stale run: <parent>/stale/<name>, or <name>.2, .3, ...
    when that is taken."""
    parent, name = os.path.split(os.path.abspath(folder))
    base = os.path.join(parent, STALE_FOLDER, name)
    dest, n = base, 1
    while os.path.exists(dest):
        n += 1
        dest = f"{base}.{n}"
    return dest


@dataclass(frozen=True)
class Planned:
    """What a study does with one run.  ``kind``: "finished" (its done file records this run;
    ``status`` is its summary's status, "complete" for a comparison), "stale" (its summary
    records another identity, ``why``; kept), "copy" (an identical finished run, ``donor``,
    can stand for it) or "run".  ``replaces_stale``: for a copy or run made with
    ``rerun_stale``, why the folder's present run is stale (it is moved aside first)."""
    run: object
    kind: str
    status: str | None = None
    donor: str | None = None
    why: str | None = None
    replaces_stale: str | None = None


def classify(runs, reuse_from=None, rerun_stale=False):
    """[Planned] for ``runs`` (bagmodel.studies.Run), in their order: the one sorting that the
    study runner, its dry run and the cost projection use.  ``reuse_from``: the results folder
    searched for donors, or None (copy nothing).  ``rerun_stale``: plan a stale run to be
    replaced (copied or run) instead of kept."""
    index = donors(reuse_from) if reuse_from is not None else {}
    planned = []
    for r in runs:
        stale = None
        if os.path.exists(r.done_path):
            if not r.is_case:
                planned.append(Planned(r, "finished", status="complete"))
                continue
            s = read_summary(r.folder)
            if s is None:
                planned.append(Planned(r, "finished", status="unreadable"))
                continue
            wanted = request_key(r.args)
            stale = stale_reason(s, wanted, r.folder) if wanted is not None else \
                "its command line is bad input, so nothing on record can be its run"
            if stale is None:
                planned.append(Planned(r, "finished", status=str(s.get("status", "unknown"))))
                continue
            if not rerun_stale:
                planned.append(Planned(r, "stale", status=str(s.get("status", "unknown")), why=stale))
                continue
        donor = find_donor(r, index, emptied=stale is not None) if reuse_from is not None else None
        planned.append(Planned(r, "copy" if donor else "run", donor=donor, replaces_stale=stale))
    return planned
