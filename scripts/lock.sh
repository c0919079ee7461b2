#!/usr/bin/env bash
# Refresh requirements.lock: the exact version of every package `make demo` / `make test`
# install (all transitive dependencies, and pip, setuptools and wheel themselves), resolved
# fresh from the ranges in pyproject.toml. Run it with `make lock`, run `make test`, and commit
# both files together.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
"$PYTHON" -m venv "$scratch/venv"
"$scratch/venv/bin/python" -m pip install -q --upgrade pip setuptools wheel
"$scratch/venv/bin/python" -m pip install -q ".[test]"
{
    echo "# Every package make demo / make test install, pinned (scripts/lock.sh wrote this:"
    echo "# resolved from pyproject.toml's ranges with $("$scratch/venv/bin/python" --version) on"
    echo "# $(date -u +%Y-%m-%d)). Refresh with: make lock"
    "$scratch/venv/bin/python" -m pip freeze --all --exclude-editable |
        grep -iv '^dem-workbench' | LC_ALL=C sort -f
} > requirements.lock.new
mv requirements.lock.new requirements.lock
echo "lock: wrote requirements.lock ($(grep -vc '^#' requirements.lock) packages)"
