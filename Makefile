# Two commands: `make demo` and `make test`. Both create or refresh .venv from pyproject.toml.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test venv lint clean

$(STAMP): pyproject.toml setup.py wbc/_core.cpp
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/jumper compare --out results/
	@echo "results written to $(CURDIR)/results/ (comparison.md, figures, one folder per case with animation.html)"

# the suite twice: on the compiled backend where it is built, then on the pure-Python one
test: $(STAMP)
	$(BIN)/python -m pytest -q
	JUMPER_BACKEND=python $(BIN)/python -m pytest -q
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) results
