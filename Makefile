# Two commands do everything on a fresh machine: `make demo` and `make test`.
# Every target first runs the set-up it needs; each set-up step is skipped when its
# inputs are unchanged.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
ROOT := $(CURDIR)
VENV := $(ROOT)/.venv
ENV := source $(ROOT)/scripts/env.sh
STAMP_VENV := $(VENV)/.lock-sha256
STAMP_BUILD := $(ROOT)/ros2_ws/install/.build-stamp
PKG_SOURCES := $(shell find src -type f -not -path '*/__pycache__/*' -not -path '*/test/*' -not -name '*.pyc')
NAME ?= fig3a
OUT ?= results
REPS ?=
SEED ?= 0
PYTEST_ARGS ?=

.PHONY: all setup build demo test lint typecheck unit bench experiment experiments clean

all: test

$(STAMP_VENV): requirements.lock scripts/setup_env.sh scripts/fix_ros_wheels.py
	bash scripts/setup_env.sh

setup: $(STAMP_VENV)

$(STAMP_BUILD): $(STAMP_VENV) $(PKG_SOURCES) ros2_ws/colcon_defaults.yaml
	@echo "build: colcon build of src/ into ros2_ws/install"
	cd ros2_ws && source $(VENV)/bin/activate && \
	  AMENT_PREFIX_PATH=$(VENV) CMAKE_PREFIX_PATH=$(VENV) \
	  COLCON_DEFAULTS_FILE=$(ROOT)/ros2_ws/colcon_defaults.yaml colcon build
	@echo "build: compiling the learner's lambda search into numba's cache of the install"
	$(ENV) && python -c "from transfer_learner.lambda_search import compile_kernels as c; c()"
	touch $@

build: $(STAMP_BUILD)

demo: build
	$(ENV) && demo

lint: setup
	$(ENV) && ruff check src tests experiments bench scripts

typecheck: setup
	$(ENV) && mypy src/tactile_common/tactile_common src/tactile_bags/tactile_bags src/biotac_driver_sim/biotac_driver_sim src/texture_features/texture_features src/transfer_learner/transfer_learner src/tactile_bringup/tactile_bringup experiments bench scripts

unit: build
	$(ENV) && python -m pytest $(PYTEST_ARGS)

test: lint typecheck unit

bench: build
	$(ENV) && python -m bench.run_all

experiment: build
	$(ENV) && python -m experiments.run $(NAME) --out $(OUT) --seed $(SEED) $(if $(REPS),--reps $(REPS),)

experiments: build
	$(ENV) && python -m experiments.run all --out $(OUT) --seed $(SEED)

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log
