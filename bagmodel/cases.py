"""Case naming: one folder per run, named by its parameters.

``case_name`` is the one place a case folder's name is made, and ``parse_case_name``
the one place it is read back (the Makefile, the study runner, the SLURM script and
the analysis all go through these two).
"""
from __future__ import annotations

import os
import re

from .records import REPO

DELTAS = (0, 5, 15, 30, 45)
SIGMA3S = (100, 200, 300)

BAGGED_RE = re.compile(r"^d(\d+(?:\.\d+)?)_s(\d+(?:\.\d+)?)$")
CALIB_RE = re.compile(r"^calib_s(\d+(?:\.\d+)?)$")


def _num(x):
    x = float(x)
    return str(int(x)) if x == int(x) else repr(x)


def case_name(delta, sigma3, bags=3):
    """d<delta>_s<sigma3> for three bags; _bags1 for one; calib_s<sigma3> for none."""
    if int(bags) == 0:
        return f"calib_s{_num(sigma3)}"
    tail = "" if int(bags) == 3 else f"_bags{int(bags)}"
    return f"d{_num(delta)}_s{_num(sigma3)}{tail}"


def parse_case_name(name):
    """('bagged', delta_deg, sigma3_kPa) for d<δ>_s<σ3> (three bags), ('calib', None, sigma3_kPa)
    for calib_s<σ3>, None for any other name (``d30_s100_bags1``, ``analysis``, ...)."""
    m = BAGGED_RE.match(name)
    if m:
        return "bagged", float(m.group(1)), float(m.group(2))
    m = CALIB_RE.match(name)
    if m:
        return "calib", None, float(m.group(1))
    return None


def case_dir(preset, delta, sigma3, bags=3, results=None):
    return os.path.join(results or os.path.join(REPO, "results"), preset, case_name(delta, sigma3, bags))
