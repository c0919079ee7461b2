# The two commands of the README. Both set everything up first (idempotently).
VENV := .venv
PY := $(VENV)/bin/python

.PHONY: setup demo test lint clean

setup:
	@bash scripts/setup.sh

demo: setup
	$(VENV)/bin/workbench doctor
	$(VENV)/bin/workbench run --out results/demo

test: setup
	$(PY) -m pytest

lint: setup
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) results build *.egg-info
