# Two commands matter: `make demo` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= results/demo
# pytest workers: one per core, at most 4 (each holds a scene and its module fixtures).
TEST_JOBS ?= $(shell $(PYTHON) -c 'import os; print(min(4, os.cpu_count() or 1))')

.PHONY: setup demo test test-slow regress regress-update lint format bench render-deps snapshot clean

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else "dressing_sim needs Python >= 3.10; found " + sys.version.split()[0])'
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

setup: $(STAMP)

# user4: the built-in user whose arm meets resistance from vision's W0, so the recording shows a
# detection and the path moving away from it.
demo: setup
	$(VENV)/bin/dressing-sim dress --user user4 --out $(OUT) --rerun save $(OUT)/dressing.rrd
	@echo "open the recording with: $(VENV)/bin/rerun $(OUT)/dressing.rrd"

lint: setup
	$(VENV)/bin/ruff check dressing_sim tests experiments
	$(VENV)/bin/ruff format --check dressing_sim tests experiments
	$(VENV)/bin/mypy

# --dist loadfile keeps a test file on one worker, so its module fixtures are built once.
test: lint
	$(PY) -m pytest -m "not slow" -n $(TEST_JOBS) --dist loadfile

# Longer physics checks, outside the default suite.
test-slow: setup
	$(PY) -m pytest -m slow

# Regression on the golden energy curves in experiments/baselines/ (CI runs it after the tests).
regress: setup
	$(VENV)/bin/dressing-sim regress check --out results/regress

regress-update: setup
	$(VENV)/bin/dressing-sim regress update

format: setup
	$(VENV)/bin/ruff format dressing_sim tests experiments
	$(VENV)/bin/ruff check --fix dressing_sim tests experiments

bench: setup
	$(VENV)/bin/dressing-sim bench synthetic
	$(VENV)/bin/dressing-sim bench scene
	$(PY) -m dressing_sim.vision.bench

# Headless rendering (snapshot, later the vision pipeline's renderer) needs EGL + Mesa.
render-deps:
	@if ldconfig -p | grep -q 'libEGL.so.1'; then echo "EGL found: headless rendering available"; \
	elif command -v apt-get >/dev/null && [ "$$(id -u)" = 0 ]; then \
	  apt-get update -qq && apt-get install -y -qq libegl1 libgl1-mesa-dri; \
	else echo "headless rendering needs EGL + Mesa: sudo apt-get install libegl1 libgl1-mesa-dri"; fi

snapshot: setup render-deps
	$(VENV)/bin/dressing-sim snapshot --out docs/scene.png

clean:
	rm -rf $(VENV) results .pytest_cache .mypy_cache .ruff_cache
