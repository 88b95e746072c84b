# The two commands a newcomer needs: `make demo` and `make test`. Each runs scripts/setup first
# (idempotent: seconds when everything is in place).
#   make demo [DEM=path/to/tile.hgt ...] [QUICK=1]
#   make test
SHELL := /bin/bash
.DEFAULT_GOAL := help

.PHONY: help setup build demo test clean

help:
	@echo "make demo [DEM=FILE] [QUICK=1]  run the main job (set-up, build, DEM pipeline, global path)"
	@echo "make test                       run every test (gtest, pytest, rostest)"
	@echo "make setup                      install packages, the venv, and build the workspace"

setup:
	@scripts/setup

build: setup

demo: setup
	@scripts/demo $(if $(DEM),--dem $(DEM)) $(if $(filter-out 0,$(QUICK)),--quick)

test: setup
	@scripts/run_tests

clean:
	rm -rf build devel logs out build.log
