"""The study of record as reference data: c, φ and λ with their intervals (analysis/reference/).

A study's report sets its own numbers beside these, so a first look at a coarse study (the
`smoke` demo) says what the full study gives.  The file's comment lines carry its provenance
(docs/results.md).  Index: STUDY_OF_RECORD, read_reference.
"""
from __future__ import annotations

import csv
import os

STUDY_OF_RECORD = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference", "study_of_record_fast.csv")


def read_reference(path=STUDY_OF_RECORD):
    """(rows, provenance): rows as dicts {quantity, delta_deg (float or None), value, ci95_low,
    ci95_high, seeds (list of float), paper, unit}, the provenance as the comment text.  Raises
    ValueError naming the file and line on a malformed row."""
    rows, notes = [], []
    with open(path, newline="") as fh:
        lines = fh.read().splitlines()
    body = []
    for line in lines:
        (notes if line.startswith("#") else body).append(line.lstrip("# ") if line.startswith("#") else line)
    for n, rec in enumerate(csv.DictReader(body), start=2):
        try:
            rows.append(dict(quantity=rec["quantity"],
                             delta_deg=float(rec["delta_deg"]) if rec["delta_deg"] else None,
                             value=float(rec["value"]), ci95_low=float(rec["ci95_low"]),
                             ci95_high=float(rec["ci95_high"]),
                             seeds=[float(rec[k]) for k in ("seed1", "seed2", "seed3") if rec.get(k)],
                             paper=float(rec["paper"]) if rec["paper"] else None, unit=rec["unit"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: data row {n - 1}: {exc}") from None
    return rows, " ".join(notes)
