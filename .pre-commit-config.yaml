# pre-commit hooks: the checks of `make lint`, run with the project's own .venv (`make build`
# first). Install once per clone: `.venv/bin/pre-commit install`; run all by hand:
# `.venv/bin/pre-commit run --all-files`. Local hooks only: nothing is downloaded.
default_language_version:
  python: python3
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types: [python]
      - id: lint-imports
        name: import-linter contracts (.importlinter)
        entry: .venv/bin/lint-imports --no-cache
        language: system
        types: [python]
        pass_filenames: false
      - id: mypy
        name: mypy (pyproject.toml [tool.mypy])
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
