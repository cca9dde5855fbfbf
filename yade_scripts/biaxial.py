"""Biaxial compression of stacked soilbags at inclination delta (one case).

    yade -n yade_scripts/biaxial.py --delta 30 --sigma3 100 --preset fast --out results/fast/d30_s100
    yade -n yade_scripts/biaxial.py --delta 0 --sigma3 100 --bags 0      # unbagged calibration

Writes series.csv, summary.json, profiles.csv and contacts_final.npz into --out
(the output contract, README "One case").  Exit status: 0 on success (or nothing to do),
1 on an unexpected error (traceback), 2 on bad input (including a refused unsafe time
step, or --out holding another finished case), 3 when the run blew up (the message
says how; partial outputs are kept, status "blowup"), 4 when another run holds --out.
"""
import dataclasses
import os
import sys
import traceback

# `yade -n -x <this file>` puts /usr/bin, not this folder, first on sys.path (and sets
# __file__ to /usr/bin/yade): put the repository root there, so bagmodel and yade_scripts import
_here = __file__ if __file__.endswith(".py") else sys.argv[0]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(_here)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from bagmodel import case_identity as ci  # noqa: E402
from bagmodel.cli import OneLineParser, argument_type  # noqa: E402
from bagmodel.parameters import ParameterError  # noqa: E402


def finish(code):
    """Exit with ``code`` whether run as `yade -n script.py` or `yade -n -x script.py`."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def make_parser():
    ap = OneLineParser(prog="yade -n yade_scripts/biaxial.py", error_prefix="biaxial.py: error: ",
                       description="DEM biaxial test on stacked soilbags inclined at delta (paper §4.3).",
                       epilog="exit status: 0 success or nothing to do; 1 unexpected error (traceback); "
                              "2 bad input (one line naming the parameter), a refused unsafe time step, or --out "
                              "holding another finished case; 3 blow-up (partial outputs kept); 4 another run "
                              "holds --out")
    (d_lo, d_hi), (s_lo, s_hi) = ci.DELTA_RANGE_DEG, ci.SIGMA3_RANGE_KPA
    ap.add_argument("--delta", type=argument_type(ci.number, "--delta", lo=d_lo, hi=d_hi), required=True,
                    help=f"bag inclination δ to σ1, degrees in [{d_lo:g}, {d_hi:g}]")
    ap.add_argument("--sigma3", type=argument_type(ci.number, "--sigma3", lo=s_lo, hi=s_hi), required=True,
                    help=f"confining stress σ3, kPa in [{s_lo:g}, {s_hi:g}]; 0 = unconfined (no side walls, no fill)")
    ap.add_argument("--preset", default=ci.DEFAULT_PRESET,
                    help=f"numerical preset in bagmodel/presets.toml (default {ci.DEFAULT_PRESET}; smoke, fast, paper)")
    ap.add_argument("--out", default=None,
                    help="output folder (default results/<preset>/d<delta>_s<sigma3>[_bagsN])")
    ap.add_argument("--bags", type=argument_type(ci.integer, "--bags", allowed=ci.BAG_COUNTS),
                    default=ci.DEFAULT_BAGS,
                    help=f"number of bags: 3 (default {ci.DEFAULT_BAGS}), 1, or 0 (unbagged calibration of the fill)")
    ap.add_argument("--seed", type=argument_type(ci.integer, "--seed", lo=ci.MIN_SEED), default=ci.DEFAULT_SEED,
                    help=f"packing seed (default {ci.DEFAULT_SEED})")
    ap.add_argument("--checkpoint-records", dest="checkpoint_records",
                    type=argument_type(ci.integer, "--checkpoint-records", lo=0), default=None,
                    help="records between checkpoints during shear (default: the preset's "
                         "checkpoint_every_records; 0 = none); rerunning the same command resumes "
                         "from the last checkpoint")
    ap.add_argument("--estimate", action="store_true",
                    help="build the scene, print the time step and the estimated steps and wall time, and exit")
    ap.add_argument("--rerun", action="store_true",
                    help="run again a case whose --out already holds a finished run (replaces it); "
                         "without it the same command on a finished case does nothing, and another "
                         "case or other settings into that folder are refused")
    ap.add_argument("--vtk", action="store_true",
                    help="also write VTK files (spheres, contacts, walls) to <out>/vtk/ every 5 records, "
                         "for ParaView")
    ap.add_argument("--allow-unsafe-dt", dest="allow_unsafe_dt", action="store_true",
                    help="run a fast or paper case above 0.5 x the critical time step (refused "
                         "otherwise: docs/stability.md); recorded in summary.json")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override one numerical key of the preset (e.g. axial_strain_rate_per_s=0.2, bag.tensile_strength_N_per_m=9000, geometry.specimen=square); "
                         "repeatable; recorded in summary.json")
    return ap


def default_out(preset, delta, sigma3, bags, seed):
    """results/<preset>/<case name with its seed> (bagmodel.cases.case_name)."""
    from bagmodel.cases import case_dir
    return case_dir(preset, delta, sigma3, bags, seed=seed)


def parse(argv):
    """(args, preset) of a command line; bad input exits 2 with one line (bagmodel.cli)."""
    ap = make_parser()
    if any(a in ("-h", "--help") for a in argv):
        ap.print_help()
        finish(0)
    args = ap.parse_args(argv)
    try:
        request = ci.CaseRequest(args.delta, args.sigma3, args.bags, args.seed, args.preset).check()
        args.overrides = ci.parse_overrides(args.set)
        args.request = dataclasses.replace(request, overrides=tuple(args.overrides.items()))
        preset = args.request.load_preset()
    except (ci.CaseInputError, ParameterError) as exc:
        ap.error(str(exc))
    if args.out is None:
        args.out = default_out(args.preset, args.delta, args.sigma3, args.bags, args.seed)
    if args.estimate:
        return args, preset          # --estimate reads and writes nothing in --out
    try:
        os.makedirs(args.out, exist_ok=True)
        probe = os.path.join(args.out, ".write-test")
        with open(probe, "w") as fh:
            fh.write("ok")
        os.unlink(probe)
    except OSError as exc:
        ap.error(f"--out={args.out!r} cannot be written ({exc.strerror})")
    return args, preset


def argv_from_batch_table():
    """Under yade-batch (YADE_BATCH set, no options given) read this job's table line."""
    from yade import utils
    utils.readParamsFromTable(delta=0.0, sigma3=100.0, preset="fast", bags=3, seed=1, noTableOk=False)
    from yade.params import table
    return ["--delta", str(table.delta), "--sigma3", str(table.sigma3), "--preset", str(table.preset),
            "--bags", str(table.bags), "--seed", str(table.seed)]


def main(argv):
    if not argv and (os.environ.get("YADE_BATCH") or os.environ.get("PARAM_TABLE")):
        argv = argv_from_batch_table()
    args, preset = parse(argv)         # bad input: one line on stderr, SystemExit(2)
    from yade_scripts.run_case import run_case
    code = run_case(args, preset)
    finish(code)


if __name__ == "__main__":
    try:
        main(sys.argv[1:])
    except SystemExit as exc:  # argparse or a library calling sys.exit
        finish(exc.code if isinstance(exc.code, int) else 1)
    except BaseException:
        traceback.print_exc()
        finish(1)
