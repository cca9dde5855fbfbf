# Soilbag DEM study: set-up, tests, runs.  Every target uses Debian's Python
# (/usr/bin/python3) or yade; the pyenv python3 on PATH cannot see YADE.
PY      := /usr/bin/python3
YADE    := yade
PRESET  ?= fast
DELTA   ?= 0
SIGMA3  ?= 100
SEED    ?= 1
BAGS    ?= 3
RESULTS ?= results
DELTAS  ?= 0 5 15 30 45
SIGMA3S ?= 100 200 300
DEB_PKGS := yade python3-numpy python3-scipy python3-matplotlib python3-pytest \
            python3-nbclient python3-ipykernel python3-nbformat python3-pytest-xdist

RUN := OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/biaxial.py

.PHONY: help setup test demo theory-figures case matrix matrix-cases calibration matrix-status analysis paper

help:
	@echo "make demo                         closed-form demo and figures (the main job, for now)"
	@echo "make test                         install what is missing, run the test suite"
	@echo "make case DELTA=0 SIGMA3=100 PRESET=fast [BAGS=3] [SEED=1]"
	@echo "make matrix PRESET=fast           delta 0,5,15,30,45 x sigma3 100,200,300 + calibration (make -j2 safe)"
	@echo "make calibration PRESET=fast      unbagged fill at sigma3 100,200,300"
	@echo "make theory-figures               closed-form figures in results/theory/"
	@echo "make analysis PRESET=fast         envelopes, lambda, theory comparison, figures -> results/<preset>/analysis/"
	@echo "make paper PRESET=fast            matrix + calibration + analysis (make -j2 safe)"
	@echo "make bench                        link cost per step, Python vs native vs none -> docs/benchmarks.md"
	@echo "make accuracy                     one knob at a time around fast -> docs/accuracy-speed.md"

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

theory-figures: setup
	$(PY) -m analysis.theory_figures --out $(RESULTS)/theory

# The main job, small but complete: δ = 0° and 45° at σ3 = 100, 200, 300 kPa with
# the smoke preset, the unbagged calibration, the analysis and the report
# (about 5 minutes on 2 cores), plus the closed-form figures.
DEMO_PRESET ?= smoke
demo: setup theory-figures
	@$(MAKE) --no-print-directory -j2 -k matrix-cases PRESET=$(DEMO_PRESET) DELTAS="0 45"; status=$$?; \
	$(PY) -m analysis.batch_status $(RESULTS)/$(DEMO_PRESET); \
	$(PY) -m analysis.run $(RESULTS)/$(DEMO_PRESET) --deltas 0,45 || status=$$?; \
	echo "report: $(RESULTS)/$(DEMO_PRESET)/analysis/report.md"; exit $$status

# ---------------------------------------------------------------- DEM runs
case_dir = $(RESULTS)/$(PRESET)/$(if $(filter 0,$(BAGS)),calib_s$(SIGMA3),d$(DELTA)_s$(SIGMA3)$(if $(filter 3,$(BAGS)),,_bags$(BAGS)))

case: setup
	$(RUN) --delta $(DELTA) --sigma3 $(SIGMA3) --preset $(PRESET) --bags $(BAGS) --seed $(SEED) --out $(case_dir)

MATRIX_CASES := $(foreach d,$(DELTAS),$(foreach s,$(SIGMA3S),$(RESULTS)/$(PRESET)/d$(d)_s$(s)/summary.json))
CALIB_CASES  := $(foreach s,$(SIGMA3S),$(RESULTS)/$(PRESET)/calib_s$(s)/summary.json)

# A finished case (summary.json present) is not rerun; a case killed before its
# summary was written is run again.  Each case logs to its folder's run.log.
$(RESULTS)/$(PRESET)/d%/summary.json:
	@mkdir -p $(@D)
	$(RUN) --delta $(word 1,$(subst _s, ,$*)) --sigma3 $(word 2,$(subst _s, ,$*)) --preset $(PRESET) \
	  --seed $(SEED) --out $(@D) > $(@D)/stdout.log 2>&1 || { echo "case $(@D) failed: see $(@D)/run.log and $(@D)/stdout.log"; exit 1; }

$(RESULTS)/$(PRESET)/calib_s%/summary.json:
	@mkdir -p $(@D)
	$(RUN) --delta 0 --sigma3 $* --bags 0 --preset $(PRESET) --seed $(SEED) --out $(@D) \
	  > $(@D)/stdout.log 2>&1 || { echo "case $(@D) failed: see $(@D)/run.log and $(@D)/stdout.log"; exit 1; }

matrix: setup
	@$(MAKE) --no-print-directory -k matrix-cases PRESET=$(PRESET); status=$$?; \
	$(PY) -m analysis.batch_status $(RESULTS)/$(PRESET); exit $$status

matrix-cases: $(MATRIX_CASES) $(CALIB_CASES)

calibration: setup $(CALIB_CASES)
	@$(PY) -m analysis.batch_status $(RESULTS)/$(PRESET)

matrix-status:
	@$(PY) -m analysis.batch_status $(RESULTS)/$(PRESET)

analysis: setup
	$(PY) -m analysis.run $(RESULTS)/$(PRESET)

# matrix + calibration, then the analysis even if some cases failed (the report
# lists them); the exit status says whether every case completed.
paper: setup
	@$(MAKE) --no-print-directory -k matrix-cases PRESET=$(PRESET); status=$$?; \
	$(PY) -m analysis.batch_status $(RESULTS)/$(PRESET); \
	$(PY) -m analysis.run $(RESULTS)/$(PRESET) || status=$$?; exit $$status

# ---------------------------------------------------------------- the square specimen
# δ = 0° in the fixed 0.57 m square of the earlier design, with its own calibration:
# measures how much the fill around the bags dilutes c (docs/model.md).
SQUARE := $(RESULTS)/$(PRESET)-square
SQUARE_CASES := $(foreach s,$(SIGMA3S),$(SQUARE)/d0_s$(s)/summary.json $(SQUARE)/calib_s$(s)/summary.json)
$(SQUARE)/d0_s%/summary.json:
	@mkdir -p $(@D)
	$(RUN) --delta 0 --sigma3 $* --preset $(PRESET) --seed $(SEED) --set geometry.specimen=square --out $(@D) 	  > $(@D)/stdout.log 2>&1 || { echo "case $(@D) failed: see $(@D)/run.log and $(@D)/stdout.log"; exit 1; }
$(SQUARE)/calib_s%/summary.json:
	@mkdir -p $(@D)
	$(RUN) --delta 0 --sigma3 $* --bags 0 --preset $(PRESET) --seed $(SEED) --set geometry.specimen=square 	  --out $(@D) > $(@D)/stdout.log 2>&1 || { echo "case $(@D) failed: see $(@D)/run.log and $(@D)/stdout.log"; exit 1; }
.PHONY: square square-cases
square-cases: $(SQUARE_CASES)
square: setup
	@$(MAKE) --no-print-directory -k square-cases PRESET=$(PRESET); status=$$?; \
	$(PY) -m analysis.run $(SQUARE) --deltas 0 || status=$$?; exit $$status

# ---------------------------------------------------------------- bag strength
# The bag strength from the paper's breakage pattern (bags break at σ3 = 200 and
# 300 kPa, not at 100 kPa, at δ = 0°): each run is unbreakable and records the
# largest link tension it ever reaches; a bag of strength S breaks in a run iff
# that maximum exceeds S (the run is identical until the first break), so the
# admissible range follows from these runs without bisection (analysis/strength_sweep.py).
SWEEP := $(RESULTS)/strength-sweep/$(PRESET)
SWEEP_SEEDS ?= 1 2
SWEEP_CASES := $(foreach n,$(SWEEP_SEEDS),$(foreach s,$(SIGMA3S),$(SWEEP)/seed$(n)/d0_s$(s)/summary.json))
$(SWEEP)/seed%/summary.json:
	@mkdir -p $(@D)
	$(RUN) --delta 0 --sigma3 $(patsubst d0_s%,%,$(notdir $*)) --preset $(PRESET) --seed $(patsubst %/,%,$(dir $*)) \
	  --set bag.tensile_strength_N_per_m=1e12 --out $(@D) \
	  > $(@D)/stdout.log 2>&1 || { echo "case $(@D) failed: see $(@D)/run.log and $(@D)/stdout.log"; exit 1; }
.PHONY: strength-sweep strength-sweep-cases
strength-sweep-cases: $(SWEEP_CASES)
strength-sweep: setup
	@$(MAKE) --no-print-directory -k strength-sweep-cases PRESET=$(PRESET); status=$$?; \
	$(PY) -m analysis.strength_sweep $(SWEEP) || status=$$?; exit $$status

# ---------------------------------------------------------------- accuracy map
# One knob at a time around the reference (docs/accuracy-speed.md): ACC_PRESET with
# ACC_REF_SET, i.e. `fast`.  (The map in docs/accuracy-speed.md was measured on the
# earlier square specimen with rates in m/s; it is to be redone on the fitted one.)  Each setting is a folder
# $(ACC_DIR)/<setting>/ holding the cases it needs at σ3 = ACC_SIGMA3: calib_s<σ3>
# (the fill alone, which gives φ of that setting), d<δ>_s<σ3> (bagged).  c(δ) follows
# from the bagged and the fill strengths (analysis/accuracy.py).  Settings that
# do not change the fill (bag particles, bag density) borrow the reference's
# calibration.  Runs are listed by priority; finished ones are skipped.
ACC_PRESET ?= fast
ACC_SIGMA3 ?= 100
ACC_DIR    := $(RESULTS)/accuracy
ACC_REF_SET :=
ACC_SETTINGS := ref rate_half rate_x2 seed_2 seed_3 dt_0.25 damping_0.10 bag_particles_x1.5 bag_density_1 \
                rate_x2_seed_2 rate_x2_seed_3 rate_half_seed_2 rate_half_seed_3 \
                bag_density_1_seed_2 bag_density_1_seed_3 size_2
# run after the link-backend comparison
ACC_LAST := dt_0.7
ACC_SET_ref :=
ACC_SET_rate_half := --set axial_strain_rate_per_s=0.2
ACC_SET_rate_x2 := --set axial_strain_rate_per_s=0.8
ACC_SET_seed_2 := --seed 2
ACC_SET_seed_3 := --seed 3
ACC_SET_dt_0.25 := --set dt_safety=0.25
ACC_SET_damping_0.10 := --set damping_scale=0.10
ACC_SET_bag_particles_x1.5 := --set geometry.bag_particles=480
ACC_SET_bag_density_1 := --set bag_density_scale=1.0
ACC_SET_rate_x2_seed_2 := --set axial_strain_rate_per_s=0.8 --seed 2
ACC_SET_rate_x2_seed_3 := --set axial_strain_rate_per_s=0.8 --seed 3
ACC_SET_rate_half_seed_2 := --set axial_strain_rate_per_s=0.2 --seed 2
ACC_SET_rate_half_seed_3 := --set axial_strain_rate_per_s=0.2 --seed 3
ACC_SET_bag_density_1_seed_2 := --set bag_density_scale=1.0 --seed 2
ACC_SET_bag_density_1_seed_3 := --set bag_density_scale=1.0 --seed 3
ACC_SET_size_2 := --set size_scale=2.0
ACC_SET_dt_0.7 := --set dt_safety=0.7
C := calib_s$(ACC_SIGMA3)
D = d$(1)_s$(ACC_SIGMA3)
ACC_CASES_ref := $(C) $(call D,0) $(call D,30) $(call D,45)
ACC_CASES_rate_x2 := $(C) $(call D,0) $(call D,30) $(call D,45)
ACC_CASES_rate_half := $(call D,0) $(C) $(call D,45)
ACC_CASES_seed_2 := $(call D,0) $(C) $(call D,30) $(call D,45)
ACC_CASES_seed_3 := $(call D,0) $(C) $(call D,30) $(call D,45)
ACC_CASES_dt_0.25 := $(call D,0) $(C)
ACC_CASES_damping_0.10 := $(call D,0) $(C)
ACC_CASES_bag_particles_x1.5 := $(call D,0)
ACC_CASES_bag_density_1 := $(call D,0) $(call D,30) $(call D,45)
ACC_CASES_bag_density_1_seed_2 := $(call D,0)
ACC_CASES_bag_density_1_seed_3 := $(call D,0)
ACC_CASES_rate_x2_seed_2 := $(ACC_CASES_rate_x2)
ACC_CASES_rate_x2_seed_3 := $(ACC_CASES_rate_x2)
ACC_CASES_rate_half_seed_2 := $(call D,0) $(C)
ACC_CASES_rate_half_seed_3 := $(call D,0) $(C)
ACC_CASES_size_2 := $(C) $(call D,0) $(call D,30) $(call D,45)
ACC_CASES_dt_0.7 := $(C) $(call D,0) $(call D,30) $(call D,45)
acc_targets = $(foreach s,$(1),$(foreach c,$(ACC_CASES_$(s)),$(ACC_DIR)/$(s)/$(c)/summary.json))
ACC_TARGETS := $(call acc_targets,$(ACC_SETTINGS))
ACC_LAST_TARGETS := $(call acc_targets,$(ACC_LAST))

acc_setting = $(word 1,$(subst /, ,$(1)))
acc_case    = $(word 2,$(subst /, ,$(1)))
acc_args    = $(if $(filter calib_%,$(2)),--delta 0 --bags 0 --sigma3 $(patsubst calib_s%,%,$(2)),\
  --delta $(patsubst d%,%,$(word 1,$(subst _s, ,$(2)))) --sigma3 $(word 2,$(subst _s, ,$(2))))
$(ACC_DIR)/%/summary.json:
	@mkdir -p $(@D)
	$(RUN) $(call acc_args,$(call acc_setting,$*),$(call acc_case,$*)) --preset $(ACC_PRESET) $(ACC_REF_SET) \
	  $(ACC_SET_$(call acc_setting,$*)) --out $(@D) \
	  > $(@D)/stdout.log 2>&1 || { echo "run $(@D) failed: see $(@D)/stdout.log and $(@D)/run.log"; exit 1; }

# The link backend: the Python engine, the same with a 1e-9 m perturbation (the
# chaotic spread of one packing) and native WirePM links, each sheared from the
# reference's consolidated state at δ = 0 in one process (native_compare.py).
ACC_LINKS := $(ACC_DIR)/link_backend/native_vs_python_$(ACC_PRESET)_d0_s$(ACC_SIGMA3).json
$(ACC_LINKS):
	@mkdir -p $(@D)
	OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/native_compare.py --preset $(ACC_PRESET) $(ACC_REF_SET) \
	  --delta 0 --sigma3 $(ACC_SIGMA3) --variants python_perturbed,native --no-docs --out $(@D) \
	  > $(@D)/stdout.log 2>&1 || { echo "link-backend comparison failed: see $(@D)/stdout.log"; exit 1; }

.PHONY: accuracy accuracy-runs
accuracy-runs: $(ACC_TARGETS) $(ACC_LINKS) $(ACC_LAST_TARGETS)
accuracy: setup
	@$(MAKE) --no-print-directory -k accuracy-runs; status=$$?; \
	$(PY) -m analysis.accuracy $(ACC_DIR) --doc docs/accuracy-speed.md || status=$$?; exit $$status

# ---------------------------------------------------------------- benchmarks
# Link-engine cost per step, side by side in one process (docs/benchmarks.md).
.PHONY: bench bench-paper bench-native
NATIVE_PRESET ?= tiny
bench: setup
	OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/bench.py --preset fast --out $(RESULTS)/bench
bench-paper: setup
	OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/bench.py --preset paper-counts --out $(RESULTS)/bench
bench-native: setup
	OMP_NUM_THREADS=1 $(YADE) -n -x yade_scripts/native_compare.py --preset $(NATIVE_PRESET) \
	  --delta $(DELTA) --sigma3 $(SIGMA3) --out $(RESULTS)/bench
