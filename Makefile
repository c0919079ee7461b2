# The two commands of the README. Both set everything up first (idempotently).
VENV := .venv
PY := $(VENV)/bin/python

.PHONY: setup demo test lint lock clean

setup:
	@bash scripts/setup.sh

demo: setup
	$(VENV)/bin/workbench doctor
	$(VENV)/bin/workbench run --out results/demo

# Two pytest-xdist workers (TEST_WORKERS=0: one process, no workers). --dist loadscope keeps
# a module's tests, and so its module-scoped engine runs, on one worker: no run is repeated.
TEST_WORKERS ?= 2

test: setup
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadscope

lint: setup
	$(VENV)/bin/ruff check .

# Re-resolve every dependency from pyproject.toml's ranges into requirements.lock.
lock:
	@bash scripts/lock.sh

clean:
	rm -rf $(VENV) results build *.egg-info
