"""What a one-folder YADE run does before and after its scene: exit, identity, the folder.

Shared by the calibration scenes that are not biaxial cases (yade_scripts/periodic.py, the
periodic cell; yade_scripts/interface_shear.py, the interface shear test); a biaxial case
has its own flow with checkpoints (yade_scripts/run_case.py).  Their exit status: 0 complete
(or the folder already holds this run), 1 unexpected error, 2 bad input (one line) or an
``--out`` holding another finished run, 3 blow-up (partial outputs kept), 4 ``--out`` locked.

Index: EXIT_*, finish, run_main, unsafe_dt_refused, add_warnings, add_run_options, parse_run, make_out, identity_differs, claim_folder.
"""
import os
import sys
import traceback

from bagmodel import case_identity as ci

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_BLOWUP, EXIT_LOCKED = 0, 1, 2, 3, 4


def finish(code):
    """Leave the process now with ``code`` (YADE's own exit would run its shell's teardown)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def run_main(parse, run, argv):
    """The script's entry: ``run(*parse(argv))``'s exit code, a usage error's 2, a traceback
    and 1 on anything unexpected; always through :func:`finish`."""
    try:
        finish(run(*parse(argv)))
    except SystemExit as exc:
        finish(exc.code if isinstance(exc.code, int) else 1)
    except BaseException:
        traceback.print_exc()
        finish(1)


def unsafe_dt_refused(prog, preset, allowed):
    """EXIT_BAD_INPUT with one line when ``preset``'s time step is above the safe fraction of
    the critical one and the run did not pass --allow-unsafe-dt (``allowed``), else None."""
    from yade_scripts.run_case import unsafe_dt_message
    msg = unsafe_dt_message(preset)
    if msg and not allowed:
        print(f"{prog}: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return None


def add_warnings(summary, inertial_number, more=()):
    """Put a run's warnings into its summary (``warnings`` list and ``warning`` line): the
    inertial number above 1e-3 (not quasi-static), and the texts in ``more``."""
    warnings = []
    if inertial_number > 1e-3:
        warnings.append(f"inertial number {inertial_number:.2g} > 1e-3: not quasi-static")
    warnings += [w for w in more if w]
    if warnings:
        summary["warnings"] = warnings
        summary["warning"] = "; ".join(warnings)


def add_run_options(ap, out_help, set_help):
    """The options every one-folder run takes: --preset, --seed, --out, --set, --rerun and
    --allow-unsafe-dt (``ap``: a bagmodel.cli.OneLineParser)."""
    from bagmodel.cli import argument_type
    ap.add_argument("--preset", default=ci.DEFAULT_PRESET,
                    help=f"numerical preset in bagmodel/presets.toml (default {ci.DEFAULT_PRESET})")
    ap.add_argument("--seed", type=argument_type(ci.integer, "--seed", lo=ci.MIN_SEED), default=ci.DEFAULT_SEED,
                    help=f"packing seed (default {ci.DEFAULT_SEED})")
    ap.add_argument("--out", default=None, help=out_help)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    ap.add_argument("--rerun", action="store_true",
                    help="run again when --out already holds a finished run (replaces it)")
    ap.add_argument("--allow-unsafe-dt", dest="allow_unsafe_dt", action="store_true",
                    help="run a fast or paper preset above 0.5 x the critical time step")


def parse_run(ap, argv):
    """(args, preset) of a one-folder run's command line: --help prints and exits 0; a bad
    option, preset or override exits 2 with one line (``args.overrides``: the parsed --set)."""
    from bagmodel.parameters import ParameterError, load_preset
    if any(a in ("-h", "--help") for a in argv):
        ap.print_help()
        finish(0)
    args = ap.parse_args(argv)
    try:
        ci.preset_name("--preset", args.preset)
        args.overrides = ci.parse_overrides(args.set)
        preset = load_preset(args.preset, overrides=args.overrides)
    except (ci.CaseInputError, ParameterError) as exc:
        ap.error(str(exc))
    return args, preset


def make_out(ap, args, folder):
    """Make ``args.out`` (default results/<preset>/<folder>); exits 2 with one line when it
    cannot be written."""
    if args.out is None:
        args.out = os.path.join("results", args.preset, folder)
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as exc:
        ap.error(f"--out={args.out!r} cannot be written ({exc.strerror})")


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
