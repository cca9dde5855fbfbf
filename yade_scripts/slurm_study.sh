#!/bin/bash
# One run of any study per SLURM array task: a study of bagmodel/studies.toml (with its
# --preset/--seeds/--deltas/--sigma3s/--results) or a user's study file (--file), seeds included
# (docs/cluster.md).
#
#   mkdir -p results        # SLURM opens the --output file below before this script runs
#   N=$(bash yade_scripts/slurm_study.sh --count matrix --preset fast --seeds 3)
#   sbatch --array=1-$N yade_scripts/slurm_study.sh matrix --preset fast --seeds 3
#   N=$(bash yade_scripts/slurm_study.sh --count --file my-study.toml)
#   sbatch --array=1-$N yade_scripts/slurm_study.sh --file my-study.toml
#
# Task i runs the i-th run of `python3 -m yade_scripts.study list` (1-based) exactly as
# `make matrix` would: a finished run is skipped, a stale one kept (exit 1), an unfinished one
# resumed from its checkpoint, so a requeued or resubmitted task loses nothing finished.  A
# requeued task is sent SIGTERM first: the runner stops its case, which keeps its last
# checkpoint.  The final analysis is one more job after the array:
#   sbatch --dependency=afterany:<array job id> --wrap "make analysis PRESET=fast"
#
# Environment: SOILBAG_ROOT the repository (default: the submit directory if it holds the
# repository, else the folder above this script); YADE the yade executable (default yade).
#
#SBATCH --job-name=soilbag
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append     # a requeued task adds to its log: both attempts stay readable
#SBATCH --output=results/slurm-%A_%a.log

set -u
PY=/usr/bin/python3          # Debian's python: the pyenv python3 on PATH cannot see bagmodel's deps

if [ -n "${SOILBAG_ROOT:-}" ]; then
  ROOT=$SOILBAG_ROOT
elif [ -f "${SLURM_SUBMIT_DIR:-/nonexistent}/yade_scripts/biaxial.py" ]; then
  ROOT=$SLURM_SUBMIT_DIR      # under sbatch, $0 is a copy in SLURM's spool folder
else
  ROOT=$(cd "$(dirname "$0")/.." && pwd)
fi
if [ ! -f "$ROOT/yade_scripts/biaxial.py" ]; then
  echo "slurm_study.sh: error: no yade_scripts/biaxial.py under $ROOT; set SOILBAG_ROOT" >&2
  exit 2
fi
cd "$ROOT" || exit 1

if [ "${1:-}" = "--count" ]; then
  shift
  exec "$PY" -m yade_scripts.study task "$@" --count
fi
TASK=${SLURM_ARRAY_TASK_ID:-}
if ! [[ "$TASK" =~ ^[0-9]+$ ]]; then
  echo "slurm_study.sh: error: SLURM_ARRAY_TASK_ID='$TASK' is not a task number; submit with sbatch --array=1-N" >&2
  exit 2
fi
exec "$PY" -m yade_scripts.study task "$@" --index "$TASK"
