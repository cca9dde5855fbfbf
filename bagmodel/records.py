"""Run outputs: atomic files, CSV and JSON, provenance (no YADE)."""
from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import tempfile

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def atomic_write_text(path, text):
    """Write text to path via a temporary file in the same folder and a rename."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _clean(obj):
    """JSON-safe copy: numpy scalars to Python, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def write_json(path, data):
    atomic_write_text(path, json.dumps(_clean(data), indent=2, sort_keys=True) + "\n")


def write_csv(path, columns):
    """Write dict name -> sequence as CSV (atomic): the header row first, then one row per
    index, floats as repr (round-trip exact).  Provenance belongs in summary.json."""
    names = list(columns)
    n = len(columns[names[0]]) if names else 0
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for i in range(n):
        w.writerow([_fmt(columns[c][i]) for c in names])
    atomic_write_text(path, buf.getvalue())


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return v


def read_csv(path):
    """Read a CSV written by :func:`write_csv` into dict name -> numpy array (lines starting
    with '#', as older runs wrote, are skipped)."""
    with open(path) as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    rows = list(csv.reader(lines))
    if not rows:
        return {}
    names, data = rows[0], rows[1:]
    out = {}
    for j, n in enumerate(names):
        col = [r[j] for r in data]
        try:
            out[n] = np.array([float(x) for x in col])
        except ValueError:
            out[n] = np.array(col)
    return out


# The files that decide a run's mechanics and its failure point: change any of them and
# a finished run no longer stands for a new one (yade_scripts/reuse.py).  The driver
# (run_case.py, biaxial.py: arguments, checkpoints, output files) and the studies are not
# among them.
MECHANICS_SOURCES = (
    "bagmodel/bag_stress.py", "bagmodel/contacts.py", "bagmodel/control.py", "bagmodel/geometry.py",
    "bagmodel/links.py", "bagmodel/parameters.py", "bagmodel/presets.toml", "bagmodel/series.py",
    "bagmodel/strength.py", "bagmodel/yade_adapter.py",
    "yade_scripts/build.py", "yade_scripts/checks.py", "yade_scripts/prepare.py", "yade_scripts/scene.py",
    "yade_scripts/shear.py")


def code_hash(rev=None, sources=MECHANICS_SOURCES):
    """sha256 (hex) of ``sources`` (default MECHANICS_SOURCES): their contents in the working
    tree, or at git revision ``rev``; None when a file cannot be read (outside git, unknown
    revision)."""
    import hashlib
    h = hashlib.sha256()
    for path in sources:
        try:
            if rev is None:
                with open(os.path.join(REPO, path), "rb") as fh:
                    data = fh.read()
            else:
                p = subprocess.run(["git", "-C", REPO, "show", f"{rev}:{path}"], capture_output=True, timeout=10)
                if p.returncode != 0:
                    return None
                data = p.stdout
        except (OSError, subprocess.SubprocessError):
            return None
        if path.endswith(".toml"):
            data = canonical_toml(data)
        h.update(path.encode() + b"\0" + str(len(data)).encode() + b"\0" + data)
    return h.hexdigest()


def canonical_toml(data):
    """The values of a TOML file (bytes) as sorted JSON (bytes), without comments, layout
    or the presets' ``description`` (presets.<name>.description): rewording one or a comment
    leaves the mechanics hash alone; changing a value does not.  Unparsable TOML is hashed
    as is."""
    import json
    import tomllib
    try:
        table = tomllib.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError):
        return data
    for preset in (table.get("presets") or {}).values():
        if isinstance(preset, dict):
            preset.pop("description", None)
    return json.dumps(table, sort_keys=True, default=str).encode()


def git_revision():
    """(revision, dirty) of the project checkout; ('unknown', None) outside git."""
    try:
        rev = subprocess.run(["git", "-C", REPO, "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10).stdout.strip()
        st = subprocess.run(["git", "-C", REPO, "status", "--porcelain", "--untracked-files=no"],
                            capture_output=True, text=True, timeout=10).stdout.strip()
        return (rev or "unknown"), (bool(st) if rev else None)
    except (OSError, subprocess.SubprocessError):
        return "unknown", None
