"""Run the whole analysis of one preset: figures, report.md, envelopes.json.

    /usr/bin/python3 -m analysis.run results/fast
    /usr/bin/python3 -m analysis.run --results results --preset fast [--out DIR] [--deltas 0,30,45]

Writes into ``results/<preset>/analysis/`` (or ``--out``) and prints where the
report is.  Exit status 0 even if cases are missing or failed (the report lists
them); 2 on bad usage (no such folder, bad option).
"""

from __future__ import annotations

import argparse
import os
import sys

from .figures import write_figures
from .load import load_results
from .report import write_report
from .study import study_from_results


def _floats(text):
    try:
        return tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None


def _parser():
    ap = argparse.ArgumentParser(prog="python3 -m analysis.run", description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", nargs="?", help="a preset's results folder, e.g. results/fast")
    ap.add_argument("--results", help="results root (with --preset)")
    ap.add_argument("--preset", help="preset name (with --results, default 'results')")
    ap.add_argument("--out", help="output folder (default <folder>/analysis)")
    ap.add_argument("--deltas", help="expected inclinations, deg, comma-separated, or 'present' "
                                     "(default 0,5,15,30,45 plus any found)")
    ap.add_argument("--sigma3s", type=_floats, help="expected confining stresses, kPa (default 100,200,300)")
    ap.add_argument("--no-figures", action="store_true", help="skip the figures")
    return ap


def main(argv=None):
    ap = _parser()
    args = ap.parse_args(argv)
    if args.folder and (args.results or args.preset):
        ap.error("give either a folder or --results/--preset, not both")
    if args.folder:
        root = args.folder
    elif args.preset:
        root = os.path.join(args.results or "results", args.preset)
    else:
        ap.error("give a preset's results folder (results/<preset>) or --preset")
    if not os.path.isdir(root):
        ap.error(f"{root!r} is not a folder")
    deltas = None
    if args.deltas:
        deltas = "present" if args.deltas.strip() == "present" else _floats(args.deltas)
    out = args.out or os.path.join(root, "analysis")
    results = load_results(root, deltas=deltas, sigma3s=args.sigma3s)
    study = study_from_results(results)
    figs, errs = ({}, {}) if args.no_figures else write_figures(study, out)
    rp, jp = write_report(study, out, figs, errs)
    probs = results.problems()
    print(f"analysis of {root} (preset {results.preset}): {len(results.complete())} of "
          f"{len(results.cases)} expected cases complete")
    for name, status, msg, log in probs:
        print(f"  {name:<12} {status:<10} {msg}" + (f"  log: {log}" if log else ""))
    for name, e in errs.items():
        print(f"  figure {name} not drawn: {e}", file=sys.stderr)
    print(f"report: {rp}")
    print(f"envelopes: {jp}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
