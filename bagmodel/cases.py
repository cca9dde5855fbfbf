"""Case naming: one folder per run, named by its parameters (DESIGN §3)."""
from __future__ import annotations

import os

from .records import REPO

DELTAS = (0, 5, 15, 30, 45)
SIGMA3S = (100, 200, 300)


def _num(x):
    x = float(x)
    return str(int(x)) if x == int(x) else repr(x)


def case_name(delta, sigma3, bags=3):
    """d<delta>_s<sigma3> for three bags; _bags1 for one; calib_s<sigma3> for none."""
    if int(bags) == 0:
        return f"calib_s{_num(sigma3)}"
    tail = "" if int(bags) == 3 else f"_bags{int(bags)}"
    return f"d{_num(delta)}_s{_num(sigma3)}{tail}"


def case_dir(preset, delta, sigma3, bags=3, results=None):
    return os.path.join(results or os.path.join(REPO, "results"), preset, case_name(delta, sigma3, bags))
