# Soilbag DEM study: set-up, tests, runs.  Every target uses Debian's Python
# (/usr/bin/python3) or yade; the pyenv python3 on PATH cannot see YADE.
PY      := /usr/bin/python3
YADE    := yade
PRESET  ?= fast
DELTA   ?= 0
SIGMA3  ?= 100
SEED    ?= 1
RESULTS := results
DEB_PKGS := yade python3-numpy python3-scipy python3-matplotlib python3-pytest \
            python3-nbclient python3-ipykernel python3-nbformat

.PHONY: setup test demo theory-figures case matrix calibration help

help:
	@echo "make demo | test | theory-figures | case DELTA= SIGMA3= PRESET= | matrix PRESET= | calibration PRESET="

# Installs only what is missing; silent no-op when everything is present.
setup:
	@missing=$$(for p in $(DEB_PKGS); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages: $$missing"; \
	  SUDO=$$( [ $$(id -u) -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

test: setup
	$(PY) -m pytest -q tests

theory-figures: setup
	$(PY) -m analysis.theory_figures --out $(RESULTS)/theory

demo: setup theory-figures
	$(PY) -m bagmodel.theory --delta 30 --Tv 6400 --B 0.4 --H 0.1 --phi 24
