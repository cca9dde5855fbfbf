"""What a one-folder YADE run does before and after its scene: exit, identity, the folder.

Shared by the calibration scenes that are not biaxial cases (yade_scripts/periodic.py, the
periodic cell; yade_scripts/interface_shear.py, the interface shear test); a biaxial case
has its own flow with checkpoints (yade_scripts/run_case.py).  Their exit status: 0 complete
(or the folder already holds this run), 1 unexpected error, 2 bad input (one line) or an
``--out`` holding another finished run, 3 blow-up (partial outputs kept), 4 ``--out`` locked.

Index: EXIT_*, finish, identity_differs, claim_folder.
"""
import os
import sys

from bagmodel import case_identity as ci

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_BLOWUP, EXIT_LOCKED = 0, 1, 2, 3, 4


def finish(code):
    """Leave the process now with ``code`` (YADE's own exit would run its shell's teardown)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def identity_differs(summary, ident):
    """None when ``summary`` records ``ident``, else the first key that differs.  The parameters
    compare as bagmodel.case_identity compares a biaxial run's: canonical, the preset's
    description aside, an older run's parameters read as what its code did."""
    for k, v in ident.items():
        got = summary.get(k)
        if k == "parameters":
            try:
                same = ci.canonical_parameters(ci.recorded_parameters(summary)) == ci.canonical_parameters(v)
            except (KeyError, TypeError, ValueError):
                same = False
            if not same:
                return k
            continue
        if isinstance(v, float):
            if not isinstance(got, (int, float)) or float(got) != v:
                return k
        elif got != v:
            return k
    return None


def claim_folder(prog, out, ident, rerun, done_text, outputs):
    """Before a run into ``out``: (exit code, None) when there is nothing to run (the folder
    holds this run, complete: exit 0 with one line; another finished run: exit 2; another
    process holds it: exit 4), else (None, lock) with the folder's lock held for the life of
    the process and the old ``outputs`` (file names) removed.  ``done_text(summary)``: what
    the line says of the finished run; ``prog``: the error lines' prefix."""
    from yade_scripts.run_case import finished_summary, lock_case
    done = finished_summary(out)
    if done is not None and not rerun:
        why = identity_differs(done, ident)
        if why is None:
            print(f"{prog}: --out={out!r} already holds this run, complete ({done_text(done)}); nothing to do "
                  f"(--rerun runs it again)", flush=True)
            return EXIT_OK, None
        print(f"{prog}: error: --out={out!r} holds a finished run with another {why}; choose another "
              f"--out, or pass --rerun to replace it", file=sys.stderr)
        return EXIT_BAD_INPUT, None
    lock = lock_case(out)
    if lock is None:
        print(f"{prog}: error: --out={out!r} is in use by another run", file=sys.stderr)
        return EXIT_LOCKED, None
    for name in outputs:
        if os.path.exists(os.path.join(out, name)):
            os.unlink(os.path.join(out, name))
    return None, lock
