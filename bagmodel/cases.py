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

BAGGED_RE = re.compile(r"^d(\d+(?:\.\d+)?)_s(\d+(?:\.\d+)?)(?:_bags(\d+))?(?:_seed(\d+))?$")
CALIB_RE = re.compile(r"^calib_s(\d+(?:\.\d+)?)(?:_seed(\d+))?$")


def _num(x):
    x = float(x)
    return str(int(x)) if x == int(x) else repr(x)


def case_name(delta, sigma3, bags=3, seed=None):
    """d<delta>_s<sigma3> for three bags; _bags1 for one; calib_s<sigma3> for none; with a
    packing seed, _seed<N> at the end (d30_s100_seed2, calib_s200_seed1).  δ in degrees,
    σ3 in kPa.  Names without a seed are the single-packing folders of earlier runs."""
    tail = "" if seed is None else f"_seed{int(seed)}"
    if int(bags) == 0:
        return f"calib_s{_num(sigma3)}{tail}"
    bags_tail = "" if int(bags) == 3 else f"_bags{int(bags)}"
    return f"d{_num(delta)}_s{_num(sigma3)}{bags_tail}{tail}"


def seed_sort_key(seed):
    """Sort key of packing seeds: None (a folder without a seed) first, then numbers ascending,
    then any other label by its text."""
    if seed is None:
        return (0, 0.0, "")
    if isinstance(seed, (int, float)) and not isinstance(seed, bool):
        return (1, float(seed), "")
    return (2, 0.0, str(seed))


def parse_case(name, bags=3):
    """(kind, delta_deg, sigma3_kPa, seed) of a case folder name made by :func:`case_name`:
    kind 'bagged' for d<δ>_s<σ3>[_bags<n>][_seed<N>] of ``bags`` bags (3, the paper's stack,
    has no _bags part), 'calib' for calib_s<σ3>[_seed<N>] (delta None); seed None when the
    name has none.  None for any other name, a stack of another bag count included
    (``d30_s100_bags1`` with bags=3, ``analysis``, ...)."""
    m = BAGGED_RE.match(name)
    if m:
        if (int(m.group(3)) if m.group(3) else 3) != int(bags):
            return None
        return "bagged", float(m.group(1)), float(m.group(2)), (int(m.group(4)) if m.group(4) else None)
    m = CALIB_RE.match(name)
    if m:
        return "calib", None, float(m.group(1)), (int(m.group(2)) if m.group(2) else None)
    return None


def bag_count_of(name):
    """The bag count a case folder name stands for: 0 for calib_s<σ3>, n for _bags<n>, 3
    without; None for a name that is not a case's."""
    m = BAGGED_RE.match(name)
    if m:
        return int(m.group(3)) if m.group(3) else 3
    return 0 if CALIB_RE.match(name) else None


def parse_case_name(name):
    """(kind, delta_deg, sigma3_kPa) of a case folder name (:func:`parse_case` without the seed)."""
    p = parse_case(name)
    return None if p is None else p[:3]


def case_dir(preset, delta, sigma3, bags=3, results=None, seed=None):
    """results/<preset>/<case_name(...)>: where a case of a preset's study is written."""
    return os.path.join(results or os.path.join(REPO, "results"), preset, case_name(delta, sigma3, bags, seed))
