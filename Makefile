# Both targets bootstrap .venv from pyproject.toml; the stamp makes re-runs quick.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
export MPLBACKEND := Agg
export MAVLINK20 := 1

.PHONY: demo test test-all bench clean venv

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e '.[test,bench]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/gcs demo --out out/demo

# Two workers: most of the suite's time is flights waiting on their simulated clocks.
test: $(STAMP)
	$(VENV)/bin/python -m pytest -m "not slow" -n 2

test-all: $(STAMP)
	$(VENV)/bin/python -m pytest

clean:
	rm -rf $(VENV) out .pytest_cache
