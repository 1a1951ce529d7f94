# TetherSim: one-command targets. Every target first runs scripts/setup.sh,
# which is idempotent and fast when nothing changed.
SHELL := /bin/bash
.DEFAULT_GOAL := test

VENV := .venv
PY   := $(VENV)/bin/python

# DDS stays on loopback, always; the domain id is private to this make run
# (derived from the process id, 100-199) unless the caller sets ROS_DOMAIN_ID.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
ifeq ($(strip $(ROS_DOMAIN_ID)),)
ROS_DOMAIN_ID := $(shell echo $$(( 100 + $$$$ % 100 )))
endif
export ROS_DOMAIN_ID

.PHONY: setup demo test bench

setup:
	bash scripts/setup.sh

demo: setup
	$(VENV)/bin/tethersim run config/scenarios/retrieval.yaml

test: setup
	$(PY) -m pytest -q

bench: setup
	$(PY) -m bench.run_all
