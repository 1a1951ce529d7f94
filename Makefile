# TetherSim: one-command targets. Every target first runs scripts/setup.sh,
# which is idempotent and fast when nothing changed.
SHELL := /bin/bash
.DEFAULT_GOAL := test

VENV := .venv
PY   := $(VENV)/bin/python

# DDS stays on loopback, always. `make demo` leaves the domain id to the runner, which
# claims one no other run on this machine holds (tether_sim/domains.py); the tests and the
# benchmarks get one private to this make run (from the process id, 100-199) unless the
# caller sets ROS_DOMAIN_ID (tests that start nodes pick their own, tests/ros_helpers.py).
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
PRIVATE_DOMAIN := $(if $(strip $(ROS_DOMAIN_ID)),$(ROS_DOMAIN_ID),$(shell echo $$(( 100 + $$$$ % 100 ))))

.PHONY: setup demo test bench

setup:
	bash scripts/setup.sh

demo: setup
	$(VENV)/bin/tethersim run config/scenarios/retrieval.yaml

# Bytecode is written for the test run even where PYTHONDONTWRITEBYTECODE is set: without it
# every run compiles each test module again with pytest's assertion rewriting, and every node
# process the tests start compiles the sources it imports (measured: collection 34 s -> 17 s on
# the loaded 2-core machine, about 0.3 s of each node start; the files go to __pycache__/,
# which git ignores).
# Two workers (pytest-xdist), each test file on one of them: most ROS tests wait on their
# nodes rather than compute, so the other worker's tests fill the cores (measured: 7.1 min
# against 13-14 min for the same suite in one process). TEST_WORKERS=0 runs it in one process.
TEST_WORKERS ?= 2
test: setup
	env -u PYTHONDONTWRITEBYTECODE ROS_DOMAIN_ID=$(PRIVATE_DOMAIN) $(PY) -m pytest -q \
	    $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadfile)

# make bench BASELINE=../before also compares the ROS lock-step loop with that checkout's, in
# the same run (bench/lockstep_baseline.py; git worktree add ../before <commit>)
bench: setup
	ROS_DOMAIN_ID=$(PRIVATE_DOMAIN) $(PY) -m bench.run_all
	$(if $(BASELINE),ROS_DOMAIN_ID=$(PRIVATE_DOMAIN) $(PY) -m bench.lockstep_baseline --baseline $(BASELINE) --duration-s 10000 --rounds 6)
