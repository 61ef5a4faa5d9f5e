# `pre-commit install` once: each commit then runs what `make lint` runs, from .venv (local
# hooks: nothing is fetched; `make venv` first)
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy (wbc, sim)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        types: [python]
