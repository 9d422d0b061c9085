# Two commands matter: `make demo` (the simulated cell, end to end) and `make test`.
# Every target bootstraps `setup` itself; `setup` is idempotent (a second run takes seconds).
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
VENV := .venv
PY := $(VENV)/bin/python
ENV := source tools/env.sh &&
PIP := $(PY) -m pip install --disable-pip-version-check -q
REQ := requirements/ros.txt requirements/science.txt requirements/dev.txt requirements/constraints.txt
# Optional extras that setup installs, each requirements/<name>.txt (ray: the batch runner's Ray backend,
# README "Scaling out"); `make setup EXTRAS=` skips them.
EXTRAS ?= ray
PKGS := ssm_common ssm_supervisor human_tracker panda_sim_bridge fluency_logger ssm_bringup
MSGS := $(wildcard src/ssm_interfaces/msg/*.msg) src/ssm_interfaces/CMakeLists.txt src/ssm_interfaces/package.xml
PYPKG_META := $(foreach p,$(PKGS),src/$(p)/setup.py src/$(p)/setup.cfg)

.PHONY: setup demo test test-load test-cell bench study safety lint params clean help

help:
	@echo "make demo   run one simulated cell (Test A, Approach 1; APPROACH=speed_scaling or pfl_scaling, real time), print metrics, bag and plot"
	@echo "make test   ruff + the pytest suite (unit, ROS over DDS, across processes)"
	@echo "make test-load  make test with two busy loops on the cores (the suite must not depend on the load)"
	@echo "make test-cell  only the whole-cell integration tests of make test (sim time, about 5 minutes)"
	@echo "make bench  benchmarks -> build/bench/*.json"
	@echo "make study  the 27-participant study (Approaches 1-5; camera, true keypoints, the paper's check) -> build/study/"
	@echo "make safety the adversarial safety suite (2000 episodes per approach) -> build/bench/safety.json"
	@echo "make lint   ruff check and format check"
	@echo "make params regenerate the supervisor's complete parameter files config/<approach>.yaml from their layers"
	@echo "make setup  venv, pinned packages, interface build, editable packages (idempotent)"

setup: $(VENV)/.stamp-packages

$(VENV)/.stamp-venv:
	python3 -m venv $(VENV)
	touch $@

$(VENV)/.stamp-pins: $(VENV)/.stamp-venv $(REQ)
	@echo "setup: installing the pinned packages into $(VENV) (cold: about a minute)"
	$(PIP) -r requirements/dev.txt -c requirements/constraints.txt
	$(PIP) -r requirements/ros.txt -r requirements/science.txt -c requirements/constraints.txt
	touch $@

$(VENV)/.stamp-interfaces: $(VENV)/.stamp-pins $(MSGS)
	$(ENV) tools/build_interfaces.sh
	touch $@

$(VENV)/.stamp-extras: $(VENV)/.stamp-pins $(foreach e,$(EXTRAS),requirements/$(e).txt)
	@echo "setup: optional extras: $(or $(EXTRAS),none)"
	$(foreach e,$(EXTRAS),$(PIP) -r requirements/$(e).txt -c requirements/constraints.txt &&) true
	touch $@

$(VENV)/.stamp-packages: $(VENV)/.stamp-interfaces $(VENV)/.stamp-extras $(PYPKG_META)
	for p in $(PKGS); do $(PIP) --no-deps --no-build-isolation -e src/$$p; done
	$(PY) tools/link_packages.py
	touch $@
	@echo "setup: done ($(VENV) ready; source tools/env.sh to use the nodes by hand)"

APPROACH ?= optimal
ROBOT ?= panda
demo: setup
	$(ENV) ssm-cell demo --approach $(APPROACH) --robot $(ROBOT)

test: setup
	$(ENV) ruff check . && ruff format --check .
	$(ENV) python -m pytest

# make test on a loaded machine (issue 16): BUSY busy loops run for the whole suite and are stopped by their
# process ids when it ends, whether it passed or not; the suite's exit status is make's.
BUSY ?= 2
test-load: setup
	@pids=""; for i in $$(seq $(BUSY)); do ( while :; do :; done ) & pids="$$pids $$!"; done; \
	echo "test-load: $(BUSY) busy loops (pids$$pids)"; \
	trap 'kill $$pids 2>/dev/null || true' EXIT INT TERM; \
	$(MAKE) --no-print-directory test

# The supervisor's complete parameter files, generated from supervisor_common.yaml + approaches/<approach>.yaml
# (ssm_bringup.param_layers; a test checks that they are up to date).
params: setup
	$(ENV) ssm-params --all

test-cell: setup
	$(ENV) python -m pytest -m cell tests/test_cell.py

bench: setup
	$(ENV) python bench/run_all.py

study: setup
	$(ENV) ssm-study --participants 27 --out build/study
	$(ENV) ssm-study --participants 27 --no-camera --out build/study_true_keypoints
	$(ENV) ssm-study --participants 27 --no-camera --check paper --approaches 1 2 3 --out build/study_paper_check
	$(ENV) ssm-study-compare camera=build/study true_keypoints=build/study_true_keypoints \
	  paper_check=build/study_paper_check --out build/study/comparison.md

safety: setup
	$(ENV) ssm-safety --episodes 2000 --out build/bench/safety.json

lint: setup
	$(ENV) ruff check . && ruff format --check .

clean:
	rm -rf build ros2_ws/build ros2_ws/install ros2_ws/log
