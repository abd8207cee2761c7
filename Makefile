# Both targets bootstrap .venv from pyproject.toml; the stamp makes re-runs quick.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
export MPLBACKEND := Agg
export MAVLINK20 := 1

.PHONY: demo test test-all bench clean venv mavproxy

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

# Optional: MAVProxy without the GUI packages its full install pulls (about 1 GB); it runs headless
# (--daemon --non-interactive) on pymavlink, pyserial and numpy, which the venv has. Our dialect
# goes into pymavlink's dialects, where mavproxy.py --dialect=uav_replan looks (docs/dialect.md).
mavproxy: $(STAMP)
	$(VENV)/bin/python -m pip install --quiet --no-deps MAVProxy
	$(VENV)/bin/python -m missions.mavlink.regenerate "$$($(VENV)/bin/python -c 'import pathlib, pymavlink; print(pathlib.Path(pymavlink.__file__).parent / "dialects" / "v20" / "uav_replan.py")')"

clean:
	rm -rf $(VENV) out .pytest_cache
