"""List the cases of a preset's results folder and what became of each.

    /usr/bin/python3 -m analysis.batch_status results/fast

Prints one line per case folder (status, strength, wall time) and, for cases
that failed or never finished, where their log is.  Exit status 1 if any case
is not complete.
"""
import json
import os
import sys


def case_status(folder):
    """(status, summary or None): complete | blowup | failed | incomplete."""
    path = os.path.join(folder, "summary.json")
    if not os.path.exists(path):
        return "incomplete", None
    try:
        with open(path) as fh:
            s = json.load(fh)
    except (OSError, ValueError):
        return "incomplete", None
    return s.get("status", "failed"), s


def main(argv):
    if len(argv) != 1 or not os.path.isdir(argv[0]):
        print("usage: python3 -m analysis.batch_status results/<preset>", file=sys.stderr)
        return 2
    root = argv[0]
    bad = []
    for name in sorted(os.listdir(root)):
        folder = os.path.join(root, name)
        if not os.path.isdir(folder) or name == "analysis" or name.startswith("."):
            continue
        status, s = case_status(folder)
        if status == "complete":
            print(f"  {name:<16} complete  strength {s.get('strength_kPa', float('nan')):8.1f} kPa "
                  f"({s.get('failure')}), wall {s.get('wall_s', 0):6.0f} s")
        else:
            bad.append((name, status, folder))
    for name, status, folder in bad:
        # a case rejected as bad input (exit 2) never opens run.log: its error is in stdout.log
        log = os.path.join(folder, "run.log")
        if not os.path.exists(log) and os.path.exists(os.path.join(folder, "stdout.log")):
            log = os.path.join(folder, "stdout.log")
        print(f"  {name:<16} {status.upper():<9} log: {log}")
    if bad:
        print(f"{len(bad)} case(s) not complete", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
