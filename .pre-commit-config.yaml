# pre-commit install: the same checks as `make lint`, with the venv's pinned ruff, mypy and import-linter
# (language: system, so nothing is downloaded and the versions are those of requirements.lock).
# Run `make install` first; the hooks call .venv/bin/* directly.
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
        name: mypy
        # the whole package (files = src/ablate_rl in pyproject.toml), not just the staged files:
        # a change in one module can break the types of another
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^(src/|pyproject\.toml$)
      - id: import-linter
        name: import contracts (lint-imports)
        # the whole package's import graph ([tool.importlinter] in pyproject.toml)
        entry: .venv/bin/lint-imports
        language: system
        pass_filenames: false
        files: ^(src/|pyproject\.toml$)
