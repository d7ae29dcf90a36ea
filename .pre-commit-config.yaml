# pre-commit hooks: `pip install pre-commit && pre-commit install` once per clone.
#   ruff                          runs on every commit (the rules are in pyproject.toml)
#   pre-commit run --hook-stage manual pytest-fast --all-files
#                                 the fast test tier, on demand (it needs the project installed
#                                 in .venv, as the README's quickstart does). --all-files keeps
#                                 pre-commit from stashing unstaged changes while the tests run;
#                                 the tests see the working tree as it is.
# The hooks are local: pre-commit installs ruff from the package index and clones nothing.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        entry: ruff check --force-exclude
        types_or: [python, pyi]
        require_serial: true
      - id: pytest-fast
        name: pytest (fast tier)
        language: system
        entry: .venv/bin/python -m pytest -q -m "not slow"
        pass_filenames: false
        always_run: true
        stages: [manual]
