"""The table of docs/stability.md, from the outcomes the stability tests log.

    /usr/bin/python3 -m analysis.stability_table [results/stability/outcomes.jsonl] [--doc docs/stability.md]

tests/test_stability.py appends one JSON line per extreme it runs to
``results/stability/outcomes.jsonl`` (`make stability` runs every case).  This module
takes the last line of each case, in the order of the `stability` study of
bagmodel/studies.toml, and writes one markdown row per case between the
``<!-- stability-table -->`` markers of the page, with the git revision the runs were made
at.  Without ``--doc`` it prints the table.

Index: last_outcomes, table_lines, replace_between_markers.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

START, END = "<!-- stability-table -->", "<!-- /stability-table -->"
HEADER = ("| extreme | δ (°) | σ3 (kPa) | bags | overrides | exit | status | failure | strength (kPa) "
          "| T_mid at failure (N/m) | broken links | σ3 error p95 (%) | NaN in outputs |")


def last_outcomes(path):
    """dict case name -> its last logged outcome (a dict), in the order the lines were written."""
    out = {}
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if line:
                row = json.loads(line)
                out[row["case"]] = row
    return out


def _num(v, fmt):
    return "–" if v is None else format(v, fmt)


def table_lines(outcomes, order):
    """Markdown lines: the header and one row per case of ``order`` that has an outcome."""
    L = [HEADER, "|---" * 13 + "|"]
    for name in order:
        r = outcomes.get(name)
        if r is None:
            continue
        delta, s3, bags, sets = r["args"]
        nan = r.get("any_nan")
        L.append(f"| {name} | {delta:g} | {s3:g} | {bags} | {', '.join(sets) or '–'} | {r['exit']} | "
                 f"{r.get('status', '–')} | {r.get('failure') or '–'} | {_num(r.get('strength_kPa'), '.1f')} | "
                 f"{_num(r.get('T_mid_at_failure_N_per_m'), '.0f')} | {_num(r.get('broken_links_final'), 'd')} | "
                 f"{_num(r.get('sigma3_error_p95_pct'), '.1f')} | {'–' if nan is None else ('yes' if nan else 'no')} |")
    return L


def replace_between_markers(text, lines):
    """``text`` with everything between the table markers replaced by ``lines``; ValueError
    when the markers are missing."""
    a, b = text.find(START), text.find(END)
    if a < 0 or b < a:
        raise ValueError(f"the page has no {START} ... {END} markers")
    return text[:a + len(START)] + "\n" + "\n".join(lines) + "\n" + text[b:]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.stability_table", description=__doc__.split("\n\n")[0])
    ap.add_argument("outcomes", nargs="?", default=os.path.join("results", "stability", "outcomes.jsonl"))
    ap.add_argument("--doc", default=None, help="write the table into this page (docs/stability.md)")
    args = ap.parse_args(argv)
    from bagmodel import studies
    try:
        rows = last_outcomes(args.outcomes)
    except OSError as exc:
        print(f"stability_table.py: error: {args.outcomes!r} cannot be read ({exc.strerror}); run `make stability`",
              file=sys.stderr)
        return 2
    order = list(studies.get("stability").cases)
    lines = table_lines(rows, order)
    revs = sorted({str(r.get("git_rev") or "?")[:10] for n, r in rows.items() if n in order})
    missing = [n for n in order if n not in rows]
    lines += ["", f"From `make stability` at git {', '.join(revs)} (`python3 -m analysis.stability_table "
              "--doc docs/stability.md`)"
              + (f"; not yet run: {', '.join(missing)}" if missing else "")
              + ". Every run at the `tiny` preset warns that its inertial number is above 1e-3: `tiny` tests "
              "robustness, not physics."]
    if not args.doc:
        print("\n".join(lines))
        return 0
    with open(args.doc) as fh:
        text = fh.read()
    try:
        new = replace_between_markers(text, lines)
    except ValueError as exc:
        print(f"stability_table.py: error: {args.doc}: {exc}", file=sys.stderr)
        return 2
    from bagmodel.records import atomic_write_text
    atomic_write_text(args.doc, new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
