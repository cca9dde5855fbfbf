#!/bin/bash
# One case of the yade-batch table per SLURM array task (docs/cluster.md).
#
#   mkdir -p results        # SLURM opens the --output file below before this script runs
#   sbatch --array=1-$(bash yade_scripts/slurm_matrix.sh --count) yade_scripts/slurm_matrix.sh [table] [results_dir]
#   SOILBAG_PRESET=tiny sbatch --array=1-18 yade_scripts/slurm_matrix.sh     # same table, another preset
#
# Task i runs data line i (1-based; comment lines, blank lines and the header are
# not counted) of the table (default yade_scripts/matrix.table, generated from
# bagmodel/studies.toml by `python3 -m yade_scripts.study table matrix`) with the
# command `make matrix` uses (yade_scripts/study.py), into
# <results_dir>/<preset>/<case_name>/ (default results/; the name from bagmodel.cases),
# with the case's output in stdout.log and its log in run.log.  A case whose
# summary.json records this case is skipped (exit 0); one that records another case or
# other parameters (stale: a preset edited since) is kept and the task exits 2.  So resubmitting the same array after a
# killed or timed-out job reruns only the unfinished cases, which resume from
# their checkpoint/.  The task exits with the case's exit status: 0 ok, 1 other
# error, 2 bad input, 3 blow-up (partial outputs kept), 4 case folder locked by
# another run.
#
# Environment: SOILBAG_PRESET overrides the table's preset column; SOILBAG_ROOT the
# repository (default: the submit directory if it holds the repository, else the
# folder above this script); YADE the yade executable (default yade).
#
#SBATCH --job-name=soilbag
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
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
  echo "slurm_matrix.sh: error: no yade_scripts/biaxial.py under $ROOT; set SOILBAG_ROOT" >&2
  exit 2
fi

COUNT=0
if [ "${1:-}" = "--count" ]; then COUNT=1; shift; fi
TABLE=${1:-$ROOT/yade_scripts/matrix.table}
RESULTS=${2:-$ROOT/results}
if [ ! -r "$TABLE" ]; then
  echo "slurm_matrix.sh: error: table $TABLE cannot be read" >&2
  exit 2
fi

# The table read as yade's TableParamReader reads it: '#' starts a comment, blank
# lines are skipped, the first line left is the header, '=' repeats the value above.
# Prints the number of data lines (--count) or the case of line $2 as
# "delta sigma3 preset bags seed case_name".
read_table() {
  "$PY" - "$@" <<'EOF'
import re, sys
sys.path.insert(0, sys.argv[3])
from bagmodel.cases import case_name
rows = [re.sub(r"\s*#.*", "", l).split() for l in open(sys.argv[1])]
rows = [r for r in rows if r]
head, data = rows[0], rows[1:]
if sys.argv[2] == "count":
    print(len(data)); sys.exit(0)
for i, r in enumerate(data):
    if len(r) != len(head):
        sys.exit(f"slurm_matrix.sh: error: table {sys.argv[1]}: data line {i + 1} has {len(r)} columns, the header {len(head)}")
    data[i] = [data[i - 1][j] if v == "=" and i else v for j, v in enumerate(r)]
n = int(sys.argv[2])
if not 1 <= n <= len(data):
    sys.exit(f"slurm_matrix.sh: error: table {sys.argv[1]} has {len(data)} data lines; task {n} is outside 1-{len(data)}")
# yade-batch evaluates table values as Python, so strings are quoted ('fast'): unquote
row = dict(zip([h.rstrip("!") for h in head], [v.strip("'\"") for v in data[n - 1]]))
missing = [k for k in ("delta", "sigma3") if k not in row]
if missing:
    sys.exit(f"slurm_matrix.sh: error: table {sys.argv[1]}: no column {', '.join(missing)}")
row.setdefault("preset", "fast"); row.setdefault("bags", "3"); row.setdefault("seed", "1")
print(row["delta"], row["sigma3"], row["preset"], row["bags"], row["seed"],
      case_name(row["delta"], row["sigma3"], row["bags"], row["seed"]))
EOF
}

if [ $COUNT = 1 ]; then
  read_table "$TABLE" count "$ROOT"
  exit $?
fi

TASK=${SLURM_ARRAY_TASK_ID:-}
if ! [[ "$TASK" =~ ^[0-9]+$ ]]; then
  echo "slurm_matrix.sh: error: SLURM_ARRAY_TASK_ID='$TASK' is not a task number; submit with sbatch --array=1-N" >&2
  exit 2
fi
line=$(read_table "$TABLE" "$TASK" "$ROOT") || exit 2
read -r DELTA SIGMA3 PRESET BAGS SEED NAME <<<"$line"
PRESET=${SOILBAG_PRESET:-$PRESET}
OUT=$RESULTS/$PRESET/$NAME

echo "task $TASK of ${SLURM_ARRAY_JOB_ID:-?} on $(hostname): $NAME preset=$PRESET delta=$DELTA sigma3=$SIGMA3 bags=$BAGS seed=$SEED -> $OUT"
if [ -f "$OUT/summary.json" ]; then
  # sorted as the study runner sorts it (bagmodel.case_identity.classify): a run of this case
  # is finished; one of another case or other parameters (a preset edited since) is stale
  state=$(cd "$ROOT" && /usr/bin/python3 -m yade_scripts.study state -- --delta "$DELTA" --sigma3 "$SIGMA3" \
    --preset "$PRESET" --bags "$BAGS" --seed "$SEED" --out "$OUT") || exit 1
  case $state in
    finished*) echo "case $OUT finished already ($state): skipped"; exit 0 ;;
    stale*) echo "slurm_matrix.sh: error: $OUT holds a $state run, kept; move it aside (make matrix" \
                 "RUNFLAGS=--rerun-stale does) and resubmit this task" >&2; exit 2 ;;
  esac
fi
mkdir -p "$OUT" || exit 1
OUT=$(cd "$OUT" && pwd)         # absolute: the case runs from the repository root
cd "$ROOT" || exit 1
OMP_NUM_THREADS=1 "${YADE:-yade}" -n -x yade_scripts/biaxial.py --delta "$DELTA" --sigma3 "$SIGMA3" \
  --preset "$PRESET" --bags "$BAGS" --seed "$SEED" --out "$OUT" > "$OUT/stdout.log" 2>&1
status=$?
if [ $status -eq 0 ]; then
  echo "case $OUT complete"
else
  echo "case $OUT failed (exit $status): see $OUT/run.log and $OUT/stdout.log"
  tail -n 5 "$OUT/stdout.log"
fi
exit $status
