# Two commands: `make demo` and `make test`. Both create or refresh .venv from pyproject.toml.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast venv lint clean

$(STAMP): pyproject.toml constraints.txt setup.py $(wildcard wbc/engine/*)
	@echo "jumper: setting up $(VENV) from pyproject.toml (the first time takes 3-5 minutes)"
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@echo "jumper: [1/2] upgrading pip"
	@$(BIN)/python -m pip install --quiet --upgrade pip
	@echo "jumper: [2/2] installing jumper and its dependencies (Pinocchio, ProxSuite, meshcat, ...)"
	@echo "jumper:       and compiling its C++ engine (wbc/engine/): ~5 minutes, quiet"
	@$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	@touch $(STAMP)
	@echo "jumper: $(VENV) is ready"

venv: $(STAMP)

demo: $(STAMP)
	@echo "jumper: the paper's three experiments in both contact modes (about a minute)"
	$(BIN)/jumper compare --out results/
	@echo "results written to $(CURDIR)/results/ (comparison.md, figures, one folder per case with animation.html)"

# two workers (pytest-xdist), each test file on one of them, the heaviest files first
# (tests/conftest.py's HEAVIEST_FIRST): the suite's time is mostly simulations and waits on
# subprocesses, Chromium and Dask, which a second core halves
test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder
	@$(MAKE) --no-print-directory lint

# ruff (lint and format) and mypy on wbc and sim ([tool.mypy] in pyproject.toml)
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# the suite without the slow, browser, Dask and notebook tests (pyproject.toml's markers): for
# the edit-test loop; `make test` (what CI runs) runs them all
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder -m "not slow and not browser and not dask and not notebook"
	@$(MAKE) --no-print-directory lint

clean:
	rm -rf $(VENV) results
