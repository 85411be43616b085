# balance-sim: `make help` lists the documented targets.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.DEFAULT_GOAL := help

.PHONY: help
help: ## List the documented targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z_-]+:.*## / {printf "  \033[36m%-8s\033[0m %s\n", $$1, $$2}' $(MAKEFILE_LIST)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

.PHONY: setup
setup: $(STAMP) ## Create .venv and install the package editable with the dev extra (quick when done)

.PHONY: demo
demo: setup ## Run the main job headless: push-wall, writing runs/push_wall-centroidal-qp/
	$(BIN)/balance-sim push-wall --out runs/push_wall-centroidal-qp

.PHONY: test
test: setup ## Run the test suite
	$(BIN)/pytest -q

.PHONY: lint
lint: setup ## ruff check, ruff format --check, mypy, the layers' import contracts
	$(BIN)/ruff check balance_sim tests examples
	$(BIN)/ruff format --check balance_sim tests examples
	$(BIN)/mypy
	$(BIN)/lint-imports

.PHONY: format
format: setup ## Apply ruff's formatter and autofixes
	$(BIN)/ruff check --fix balance_sim tests examples
	$(BIN)/ruff format balance_sim tests examples

.PHONY: wheel-check
wheel-check: setup ## Build the wheel, install it in a fresh venv, run push-wall 2 s from a temp folder
	bash .ci/wheel-check $(abspath $(BIN)/python)

.PHONY: bench
bench: setup ## Benchmarks: closed loop vs physics, tick times, QP and CSA ratios, in one run
	@# pypoman (the CSA's peer, GPL: the `bench` extra) builds pycddlib against
	@# libcdd and GMP; without them the CSA speed-up is reported as not measured.
	@$(BIN)/python -c "import pypoman" 2>/dev/null || { \
	  dpkg -s libcdd-dev libgmp-dev >/dev/null 2>&1 || \
	    { [ "$$(id -u)" = 0 ] && apt-get install -y -q libcdd-dev libgmp-dev; } || \
	    sudo -n apt-get install -y -q libcdd-dev libgmp-dev || \
	    echo "bench: apt-get install libcdd-dev libgmp-dev failed (needs root)"; \
	  $(BIN)/pip install --quiet -e '.[bench]' || \
	    echo "bench: pypoman not installed: csa_speedup_vs_pypoman is not measured"; }
	$(BIN)/balance-sim bench

.PHONY: regress
regress: setup ## Every scenario headless against scenarios/baselines.toml (exit 1 on a regression)
	$(BIN)/balance-sim regress --out runs/regress

.PHONY: soak
soak: setup ## Push-wall cycles for 10 simulated minutes: memory growth (< 5 %) and tick-time drift
	$(BIN)/balance-sim soak --minutes 10 --json runs/soak.json

.PHONY: clean
clean: ## Remove run outputs and caches (keeps .venv)
	rm -rf runs .pytest_cache .mypy_cache .ruff_cache
