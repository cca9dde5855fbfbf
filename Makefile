# Soilbag DEM study: set-up, tests, runs.  Every target uses Debian's Python
# (/usr/bin/python3) or yade; the pyenv python3 on PATH cannot see YADE.
PY      := /usr/bin/python3
YADE    ?= yade
PRESET  ?= fast
DELTA   ?= 0
SIGMA3  ?= 100
SEED    ?= 1
# packings per case of the grid studies, seeds 1..SEEDS (empty: the study's number for
# the preset, bagmodel/studies.toml: 1 for smoke, 3 for fast); folders name the seed
SEEDS   ?=
BAGS    ?= 3
RESULTS ?= results
JOBS    ?= 2
# empty: the study's own lists (bagmodel/studies.toml); e.g. DELTAS="0 45" to run part of one
DELTAS  ?=
SIGMA3S ?=
# extra flags for the study runner: RUNFLAGS=--no-reuse (run a case even if an identical
# run is finished elsewhere), RUNFLAGS=--rerun-stale (a folder whose summary.json records
# another case or other parameters, e.g. of a preset edited since, is moved to stale/ and
# its case run; without it such a run is listed, kept and run nothing), or, with make
# matrix or calibration only (the targets that do not analyse afterwards),
# RUNFLAGS=--dry-run (what would run, be copied, be skipped, is stale)
RUNFLAGS ?=
DEB_PKGS := yade python3-numpy python3-scipy python3-matplotlib python3-pytest \
            python3-nbclient python3-ipykernel python3-nbformat python3-pytest-xdist

RUN := OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/biaxial.py
# The studies are declared in bagmodel/studies.toml; the runner skips finished cases
# (summary.json recording the case asked for: bagmodel/case_identity.py), lists stale ones,
# runs the others JOBS at a time, each into its folder's
# stdout.log and run.log, prints one line per case, and exits non-zero if one failed.
STUDY := $(PY) -m yade_scripts.study
GRID   = $(if $(strip $(DELTAS)),--deltas "$(DELTAS)") $(if $(strip $(SIGMA3S)),--sigma3s "$(SIGMA3S)")
SEEDING = $(if $(strip $(SEEDS)),--seeds $(SEEDS))
# make matrix/paper PRECISION=25% (or 20kPa) [BUDGET=<core-hours>]: seeds in rounds until
# every delta's c interval meets it (yade_scripts/seeding.py, analysis/precision.py)
PRECISE = $(if $(strip $(PRECISION)),--precision "$(PRECISION)")$(if $(strip $(BUDGET)), --budget-core-h "$(BUDGET)")
# make matrix/paper/calibration STOP_RULE=0.25,0.03,0.08: every biaxial run ends its shear by that
# stop rule (bagmodel/stop_rule.py, docs/stop-rule.md); a finished run without a rule still answers
STOP_RULE ?=
STOPPING = $(if $(strip $(STOP_RULE)),--stop-rule "$(STOP_RULE)")
study  = YADE=$(YADE) $(STUDY) run $(1) --preset $(2) --jobs $(JOBS) --results $(RESULTS) $(RUNFLAGS)

.PHONY: help setup test stability demo theory-figures case matrix calibration matrix-status analysis paper cost study interfaces

help:
	@echo "make demo                         the main job, small: smoke-preset DEM cases at delta 0,45 x sigma3 100,200,300"
	@echo "                                  + calibration, the analysis and report, the closed-form figures (a few minutes on 2 cores)"
	@echo "make test                         install what is missing, run the test suite"
	@echo "make stability                    every case of the stability study, inner points included"
	@echo "make case DELTA=0 SIGMA3=100 PRESET=fast [BAGS=3] [SEED=1]"
	@echo "make matrix PRESET=fast [SEEDS=3] delta 0,5,15,30,45 x sigma3 100,200,300 + calibration, each case SEEDS times"
	@echo "                                  (default 3 for fast, 1 for smoke), JOBS=2 at a time; finished runs are skipped"
	@echo "make calibration PRESET=fast      unbagged fill at sigma3 100,200,300"
	@echo "make calibration-periodic PRESET=fast [SEEDS=3]  the fill without walls (periodic cell) at sigma3 100,200,300"
	@echo "make calibration-smooth PRESET=fast  the calibration box with smooth walls -> results/<preset>-smooth/"
	@echo "make theory-figures               closed-form figures in results/theory/"
	@echo "make analysis PRESET=fast         envelopes, lambda, theory comparison, figures -> results/<preset>/analysis/"
	@echo "make paper PRESET=fast [SEEDS=3]  matrix + calibration (box, smooth box, periodic cell) + analysis (intervals over seeds)"
	@echo "     [STOP_RULE=0.25,0.03,0.08]   ... each run's shear ended by that stop rule (docs/stop-rule.md)"
	@echo "make square PRESET=fast           delta 0 in the earlier fixed square, with its own calibration"
	@echo "make strength-sweep PRESET=fast   unbreakable delta 0 runs, seeds 1 2: the bag strengths of the paper's breakage pattern"
	@echo "make bench                        link cost per step, Python vs native vs none -> docs/benchmarks.md"
	@echo "make cost PRESET=fast [SEEDS=3]   where the finished cases' time went; make paper priced from them -> results/cost.md"
	@echo "     [STOP_RULE=0.25,0.03,0.08]   ... and priced again with that stop rule replayed on each case's series"
	@echo "make interfaces PRESET=fast       friction on the bag interfaces: the interfaces-* studies, each setting's phi_i,"
	@echo "                                  the settings side by side -> results/<preset>-mu/interface_study.md"
	@echo "make accuracy                     one knob at a time around fast -> docs/accuracy-speed.md"
	@echo "Studies are declared in bagmodel/studies.toml; JOBS=N cases run at a time (default 2)."
	@echo "A case another study finished with the same parameters is copied; RUNFLAGS=--no-reuse runs it,"
	@echo "RUNFLAGS=--dry-run with make matrix or calibration lists what would run, copy, skip."
	@echo "A run whose recorded parameters differ from the request (e.g. a preset edited since) is stale:"
	@echo "listed and kept; RUNFLAGS=--rerun-stale moves it to stale/ and runs the case."

# Installs only what is missing; silent no-op when everything is present.
setup:
	@missing=$$(for p in $(DEB_PKGS); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages: $$missing"; \
	  SUDO=$$( [ $$(id -u) -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

test: setup
	$(PY) -m pytest -q -n 2 --dist loadfile tests

# Every case of the `stability` study, the inner points (in_suite = false) included, at
# tiny, two at a time (about 2 min; each case runs once: tests/shared_runs.py); `make test`
# runs only the extremes.
stability: setup
	STABILITY_ALL=1 $(PY) -m pytest -q -n 2 --dist load tests/test_stability.py; status=$$?; \
	$(PY) -m analysis.stability_table --doc docs/stability.md || status=$$?; exit $$status

theory-figures: setup
	$(PY) -m analysis.theory_figures --out $(RESULTS)/theory

# The main job, small but complete: the `demo` study (δ = 0° and 45° at σ3 = 100,
# 200, 300 kPa with the smoke preset, plus the unbagged calibration), then the
# analysis and the report even if some cases failed, plus the closed-form figures.
# A few minutes on 2 cores.
DEMO_PRESET ?= smoke
demo: setup theory-figures
	@$(call study,demo,$(DEMO_PRESET)) $(SEEDING); status=$$?; \
	$(call periodic,$(DEMO_PRESET),$(or $(SEEDS),1)) || status=$$?; \
	$(PY) -m analysis.run $$($(STUDY) root demo --preset $(DEMO_PRESET) --results $(RESULTS)) --deltas 0,45 || status=$$?; \
	echo "report: $(RESULTS)/$(DEMO_PRESET)/analysis/report.md"; exit $$status

# ---------------------------------------------------------------- DEM runs
# One case into the folder bagmodel.cases.case_name gives it.
case: setup
	@out=$$($(STUDY) folder --delta $(DELTA) --sigma3 $(SIGMA3) --bags $(BAGS) --seed $(SEED) --preset $(PRESET) \
	  --results $(RESULTS)) || exit 2; \
	echo "$(RUN) --delta $(DELTA) --sigma3 $(SIGMA3) --preset $(PRESET) --bags $(BAGS) --seed $(SEED) --out $$out"; \
	$(RUN) --delta $(DELTA) --sigma3 $(SIGMA3) --preset $(PRESET) --bags $(BAGS) --seed $(SEED) --out $$out

matrix: setup
	@$(call study,matrix,$(PRESET)) $(GRID) $(SEEDING) $(PRECISE) $(STOPPING)

calibration: setup
	@$(call study,calibration,$(PRESET)) $(if $(strip $(SIGMA3S)),--sigma3s "$(SIGMA3S)") $(SEEDING) $(STOPPING)

# The fill's φ without walls: the periodic biaxial test (yade_scripts/periodic.py) at
# σ3 = 100, 200, 300 kPa (or SIGMA3S) and seeds 1..SEEDS (default as the calibration: 3 for
# fast, 1 otherwise), one run at a time, into $(RESULTS)/<preset>/periodic_s<σ3>_seed<N>/
# with its stdout.log.  periodic.py itself skips a folder that holds the same finished run
# (exit 0, its stdout.log kept) and refuses one of another run (exit 2).  A loop, not a
# study: bagmodel/studies.py runs only yade_scripts/biaxial.py.
PERIODIC_COMMA := ,
PERIODIC_SIGMA3S = $(if $(strip $(SIGMA3S)),$(subst $(PERIODIC_COMMA), ,$(SIGMA3S)),100 200 300)
PERIODIC_SEEDS = $(if $(strip $(SEEDS)),$(SEEDS),$(if $(filter fast,$(PRESET)),3,1))
# The same calibration box with smooth walls (particle–wall μ = 0), into $(RESULTS)/<preset>-smooth/:
# the fill's φ without wall friction, which the analysis of $(RESULTS)/<preset> sets beside the others.
.PHONY: calibration-smooth
calibration-smooth: setup
	@$(call study,calibration-smooth,$(PRESET)) $(if $(strip $(SIGMA3S)),--sigma3s "$(SIGMA3S)") $(SEEDING) $(STOPPING)

# $(call periodic,<preset>,<seeds>): the loop as one subshell, so that a recipe can run it beside
# a study without $(MAKE) (which `make -n` would execute)
periodic = (status=0; for seed in $$(seq 1 $(2)); do for s3 in $(PERIODIC_SIGMA3S); do \
  out=$(RESULTS)/$(1)/periodic_s$${s3}_seed$${seed}; mkdir -p $$out; \
  OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/periodic.py --sigma3 $$s3 --preset $(1) --seed $$seed \
    --out $$out > $$out/.stdout.log 2>&1; code=$$?; \
  if grep -q "nothing to do" $$out/.stdout.log; then rm -f $$out/.stdout.log; echo "$$out: finished, skipped"; \
  else mv $$out/.stdout.log $$out/stdout.log; \
    if [ $$code -eq 0 ]; then $(PY) -c "import json,sys; s=json.load(open(sys.argv[1])); \
print(f\"{sys.argv[2]}: complete in {s['wall_s']:.0f} s: phi peak {s['phi_peak_deg']:.2f} deg, critical {s['phi_critical_deg']:.2f} deg\")" \
      $$out/summary.json $$out; \
    else echo "$$out: FAILED (exit $$code), see $$out/stdout.log"; status=1; fi; fi; \
  done; done; exit $$status)

.PHONY: calibration-periodic
calibration-periodic: setup
	@$(call periodic,$(PRESET),$(PERIODIC_SEEDS))

# The interface's own φ_i: the interface shear test (yade_scripts/interface_shear.py) of two
# bags at σn = 100, 200, 300 kPa (or SIGMANS) and seeds 1..SEEDS (default 1), one run at a time,
# into $(RESULTS)/<preset>/interface[-<TAG>]/interface_s<σn>_seed<N>/, with the pair values
# of SETS (e.g. SETS="contacts.bag_interface.mu=0.5 contacts.particle_bag.mu=0.5" TAG=mu0.5-0.5);
# a finished folder is skipped, then analysis.interface_phi fits φ_i over the σn.
SIGMANS ?= 100 200 300
INTERFACE_DIR = $(RESULTS)/$(PRESET)/interface$(if $(strip $(TAG)),-$(TAG))
# $(call interface_shear,<folder>,<--set args>,<seeds>): the runs, then the envelope of the folder
interface_shear = for seed in $$(seq 1 $(3)); do for sn in $(SIGMANS); do \
	  out=$(1)/interface_s$${sn}_seed$${seed}; mkdir -p $$out; \
	  OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/interface_shear.py --sigma-n $$sn --preset $(PRESET) \
	    --seed $$seed --out $$out $(2) > $$out/.stdout.log 2>&1; code=$$?; \
	  if grep -q "nothing to do" $$out/.stdout.log; then rm -f $$out/.stdout.log; echo "$$out: finished, skipped"; \
	  else mv $$out/.stdout.log $$out/stdout.log; \
	    if [ $$code -eq 0 ]; then tail -1 $$out/run.log; else echo "$$out: FAILED (exit $$code), see $$out/stdout.log"; status=1; fi; fi; \
	done; done; $(PY) -m analysis.interface_phi $(1) || status=1
.PHONY: interface-shear
interface-shear: setup
	@status=0; $(call interface_shear,$(INTERFACE_DIR),$(foreach s,$(SETS),--set $(s)),$(or $(SEEDS),1)); exit $$status

# The interface study (docs/model.md, "The bag interfaces as a plane of weakness"): the friction
# settings of bagmodel/studies.toml (interfaces-fabric, -bag, -both: soil on fabric, between bags,
# both at 0.5) beside the matrix's own runs (0, 0); each setting's φ_i from the interface shear
# test with the same values (into interface-<fabric|bag|both>/, σn = SIGMANS); then the settings
# side by side (analysis/interface_study.py) -> $(RESULTS)/<preset>-mu/interface_study.md.
# The interface shear tests run seeds 1..INTERFACE_SEEDS (default 1). Price it first:
# make cost COST_STUDY=interfaces-fabric.
INTERFACE_STUDIES ?= interfaces-fabric interfaces-bag interfaces-both
INTERFACE_SEEDS ?= 1
.PHONY: interfaces
interfaces: setup
	@status=0; $(call interface_shear,$(RESULTS)/$(PRESET)/interface,,$(INTERFACE_SEEDS)); \
	for st in $(INTERFACE_STUDIES); do \
	  sets=$$($(STUDY) sets $$st) || exit 2; \
	  $(call interface_shear,$(RESULTS)/$(PRESET)/interface-$${st#interfaces-},$$(for x in $$sets; do printf -- '--set %s ' $$x; done),$(INTERFACE_SEEDS)); \
	  $(call study,$$st,$(PRESET)) $(SEEDING) || status=1; \
	done; \
	$(PY) -m analysis.interface_study $(RESULTS) --preset $(PRESET) || status=$$?; exit $$status

# A user's study from a file outside the repository (docs/soilbag.md): its soilbag ([soilbag])
# and its delta, sigma3, seeds, preset and results folder ([study]); a bad file exits 2 with
# one line and writes nothing.  Then the analysis of its folder.
study: setup
	@if [ -z "$(FILE)" ]; then echo "make study: FILE=<path to a study file> is required" >&2; exit 2; fi
	@$(STUDY) run-file "$(FILE)" --jobs $(JOBS) $(RUNFLAGS); status=$$?; \
	if [ $$status -eq 2 ]; then exit 2; fi; \
	root=$$($(STUDY) run-file "$(FILE)" --print-root) || exit 2; \
	$(PY) -m analysis.run "$$root" --deltas present --sigma3s "$$($(STUDY) run-file "$(FILE)" --print-sigma3s)" \
	  || status=$$?; exit $$status

matrix-status:
	@$(PY) -m analysis.batch_status $(RESULTS)/$(PRESET)

analysis: setup
	$(PY) -m analysis.run $(RESULTS)/$(PRESET)

# matrix + calibration, then the analysis even if some cases failed (the report
# lists them); the exit status says whether every case completed.
paper: setup
	@$(call study,matrix,$(PRESET)) $(GRID) $(SEEDING) $(PRECISE) $(STOPPING); status=$$?; \
	$(call periodic,$(PRESET),$(if $(strip $(SEEDS)),$(SEEDS),$(if $(filter fast,$(PRESET)),3,1))) || status=$$?; \
	$(call study,calibration-smooth,$(PRESET)) $(SEEDING) $(STOPPING) || status=$$?; \
	$(PY) -m analysis.run $$($(STUDY) root matrix --preset $(PRESET) --results $(RESULTS)) || status=$$?; exit $$status

# ---------------------------------------------------------------- the square specimen
# δ = 0° in the fixed 0.57 m square of the earlier design, with its own calibration:
# measures how much the fill around the bags dilutes c (docs/model.md).
.PHONY: square
square: setup
	@$(call study,square,$(PRESET)) $(SEEDING); status=$$?; \
	$(PY) -m analysis.run $$($(STUDY) root square --preset $(PRESET) --results $(RESULTS)) --deltas 0 || status=$$?; \
	exit $$status

# ---------------------------------------------------------------- bag strength
# The bag strength from the paper's breakage pattern (bags break at σ3 = 200 and
# 300 kPa, not at 100 kPa, at δ = 0°): each run is unbreakable and records the
# largest link tension it ever reaches; a bag of strength S breaks in a run iff
# that maximum exceeds S (the run is identical until the first break), so the
# admissible range follows from these runs without bisection (analysis/strength_sweep.py).
.PHONY: strength-sweep
strength-sweep: setup
	@$(call study,strength-sweep,$(PRESET)); status=$$?; \
	$(PY) -m analysis.strength_sweep $$($(STUDY) root strength-sweep --preset $(PRESET) --results $(RESULTS)) \
	  || status=$$?; exit $$status

# ---------------------------------------------------------------- accuracy map
# One knob at a time around the reference (docs/accuracy-speed.md): the settings,
# their overrides, seeds and cases, the reference, which settings borrow its
# calibration and the run order (the link-backend comparison via native_compare.py
# included) are the `accuracy` study of bagmodel/studies.toml.
ACC_PRESET ?= fast
.PHONY: accuracy
accuracy: setup
	@$(call study,accuracy,$(ACC_PRESET)); status=$$?; \
	$(PY) -m analysis.accuracy_report $$($(STUDY) root accuracy --preset $(ACC_PRESET) --results $(RESULTS)) \
	  --doc docs/accuracy-speed.md || status=$$?; exit $$status

# ---------------------------------------------------------------- benchmarks
# Link-engine cost per step, side by side in one process (docs/benchmarks.md).
.PHONY: bench bench-paper bench-native
NATIVE_PRESET ?= tiny
# Where the cases' time went (every summary under RESULTS) and what `make paper` costs,
# priced from them: docs/cost.md, and the study's hours in docs/benchmarks.md (make bench).
# COST_STUDY=<a study of bagmodel/studies.toml> prices another study than the matrix.
COST_STUDY ?= matrix
# The pricing goes to $(RESULTS)/cost.md and cost.json; COST_DOC=docs/cost.md regenerates the
# document of record (from the study of record's runs) and the projection `make bench` copies into
# docs/benchmarks.md ($(RESULTS)/bench/study_projection.json), which a plain `make cost` on other
# runs never overwrites.
COST_DOC ?= $(RESULTS)/cost.md
COST_JSON = $(if $(filter docs/cost.md,$(COST_DOC)),$(RESULTS)/bench/study_projection.json,$(RESULTS)/cost.json)
# FILE=<a user's study file> prices that study (make study FILE=...) instead: a soilbag no run has
# measured is priced from the nearest measured δ, scaled by its specimen's bodies and time step.
COST_WHAT = $(if $(strip $(FILE)),--file "$(FILE)",--study $(COST_STUDY) --preset $(PRESET) $(SEEDING) $(GRID) --results $(RESULTS))
cost: setup
	$(PY) -m analysis.cost $(RESULTS) $(COST_WHAT) \
	  $(if $(strip $(STOP_RULE)),--stop-rule $(STOP_RULE)) \
	  --doc $(COST_DOC) --json $(COST_JSON)
bench: setup
	OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/bench.py --preset fast --out $(RESULTS)/bench
bench-paper: setup
	OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/bench.py --preset paper-counts --out $(RESULTS)/bench
bench-native: setup
	OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/native_compare.py --preset $(NATIVE_PRESET) \
	  --delta $(DELTA) --sigma3 $(SIGMA3) --out $(RESULTS)/bench
