# Set-up, demo, tests and benchmarks. Every target installs what it is missing and is idempotent.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
DEMO_DIR ?= demo
# The demo: a tiny-mesh LDOEM case on 2 ranks, averaged over T = 4..6 (about 5 min here).
DEMO_ARGS ?= --opening 1.0 --model LDOEM --mesh tiny --np 2 --t1 4 --t2 6 --write-interval 0.5
export WM_PROJECT_DIR ?= /usr/share/openfoam
# Open MPI refuses root without these (CI runs as root).
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export MPLBACKEND := Agg

.PHONY: all setup openfoam slurm venv models demo test lint bench clean-demo study study-resume study-report

all: setup

setup: openfoam venv models

# Debian's OpenFOAM v1912 (binaries in /usr/bin, etc files in /usr/share/openfoam).
openfoam: /usr/bin/pisoFoam
/usr/bin/pisoFoam:
	$(SUDO) apt-get update
	DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y --no-install-recommends openfoam openmpi-bin g++ make dpkg-dev

# A private single-node Slurm for the job-script tests (tests/jobs: started and stopped by the
# tests themselves, in a temporary directory).
slurm: /usr/sbin/slurmctld
/usr/sbin/slurmctld:
	$(SUDO) apt-get update
	DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y --no-install-recommends slurm-wlm munge

venv: $(VENV)/.installed
$(VENV)/.installed: pyproject.toml /usr/include/fftw3.h
	[ -x $(VPY) ] || $(PY) -m venv $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip
	$(VPY) -m pip install --quiet -e '.[test,mpi]'
	touch $@

# mpi4py and mpi4py-fft (the extra mpi: the spectral reference on MPI ranks) build from source
# against Debian's Open MPI and FFTW.
/usr/include/fftw3.h:
	$(SUDO) apt-get update
	DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y --no-install-recommends libopenmpi-dev openmpi-bin libfftw3-dev pkg-config gcc

# The project's own LES models (DOEM, MSM); cached, so a second call does nothing.
models: openfoam venv
	$(VPY) -m foamcases build-models

demo: setup
	@[ -f $(DEMO_DIR)/case/case.json ] || $(VPY) -m foamcases new $(DEMO_DIR)/case $(DEMO_ARGS)
	$(VPY) -m foamcases run $(DEMO_DIR)/case --resume
	$(VPY) -m foamcases info $(DEMO_DIR)/case
	$(VPY) -m analysis report $(DEMO_DIR)/case --out $(DEMO_DIR)/report --force
	@echo
	@echo "Demo done. Case: $(DEMO_DIR)/case   Report: $(DEMO_DIR)/report/report.md"

lint: venv
	$(VPY) -m ruff check foamcases analysis hrsph_ref outdirs study tests benchmarks experiments docs

test: setup slurm lint
	$(VPY) -m pytest -q -ra

# Benchmarks: each writes its tables and figures into benchmarks/results/ (see README).
bench: setup
	$(VPY) benchmarks/foamcases_cost.py
	$(VPY) benchmarks/analysis_report_speed.py
	$(VPY) benchmarks/lesmodels_bench.py
	$(VPY) benchmarks/hrsph_speed_error.py
	$(VPY) benchmarks/hrsph_memory.py

# The LES study (study/README.md). From scratch it takes hours on 2 cores (about 6 h for the
# coarse study, 1.5 h for STUDY_MESH=tiny): every run shows its progress and is kept in
# study/runs/<mesh>/ as soon as it ends.
STUDY_MESH ?= coarse
STUDY_CASES ?= study/cases
study: setup
	@echo "make study: re-runs every $(STUDY_MESH) study run from scratch (hours); make study-resume continues"
	$(VPY) -m study.run_study --mesh $(STUDY_MESH) --cases $(STUDY_CASES) --force
	$(MAKE) study-report

study-resume: setup
	$(VPY) -m study.run_study --mesh $(STUDY_MESH) --cases $(STUDY_CASES)
	$(MAKE) study-report

# Rebuilds study/README.md and its figures from study/runs/ alone (no case needed).
study-report: venv
	$(VPY) -m study.make_report

clean-demo:
	rm -rf $(DEMO_DIR)
