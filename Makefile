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
demo: setup ## Run the main job headless (until push-wall lands: stand), writing runs/
	$(BIN)/balance-sim stand --out runs/stand

.PHONY: test
test: setup ## Run the test suite
	$(BIN)/pytest -q

.PHONY: lint
lint: setup ## ruff check, ruff format --check, mypy
	$(BIN)/ruff check balance_sim tests examples
	$(BIN)/ruff format --check balance_sim tests examples
	$(BIN)/mypy

.PHONY: format
format: setup ## Apply ruff's formatter and autofixes
	$(BIN)/ruff check --fix balance_sim tests examples
	$(BIN)/ruff format balance_sim tests examples

.PHONY: bench
bench: setup ## Benchmarks: figures and ratios against alternatives measured in the same run
	$(BIN)/balance-sim bench

.PHONY: soak
soak: setup ## Push-wall cycles for 10 simulated minutes: memory growth (< 5 %) and tick-time drift
	$(BIN)/balance-sim soak --minutes 10 --json runs/soak.json

.PHONY: clean
clean: ## Remove run outputs and caches (keeps .venv)
	rm -rf runs .pytest_cache .mypy_cache .ruff_cache
