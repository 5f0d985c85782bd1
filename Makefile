# robodolphin — every target bootstraps .venv on a fresh machine first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
# MAVProxy for the stock-GCS test, outside .venv's site-packages (see $(TEST_STAMP))
TOOLS  := $(VENV)/tools

.PHONY: venv plant test lint typecheck unit run bench soak clean

# `make venv`: everything a developer uses (the project, its test extras, the GCS tools).
venv: $(TEST_STAMP)

# The project alone: what `make run` and `make bench` need, and all they install, so the
# main job's install is consistent (pip prints no resolver ERROR). Re-installed whenever
# the project's dependencies change.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	touch $(STAMP)

# The test extras, and the stock ground station that tests/integration/test_stock_gcs.py
# runs: MAVProxy goes into its own directory (TOOLS, on the test's PYTHONPATH only), not
# into .venv, because it is installed without its declared dependencies — opencv-python
# and vtk (~850 MB) serve only its map and camera modules, which the test loads neither
# of — and a package with missing dependencies inside .venv makes every later pip command
# there print a resolver ERROR. --no-deps on one command also spares that check here.
$(TEST_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[test]'
	rm -rf $(TOOLS)
	$(PY) -m pip install --quiet --no-deps --target $(TOOLS) \
	    'mavproxy>=1.8.75,<1.9' pynmeagps defusedxml pyserial
	touch $(TEST_STAMP)

# Compile the plant into numba's cache (sitl_plant/compile.py) before anything runs it, so
# no test, run or benchmark pays the compilation (≈ 30 s once; ≈ 1 s when it is cached).
plant: $(STAMP)
	$(PY) -m sitl_plant.compile

lint: $(TEST_STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

typecheck: $(TEST_STAMP)
	$(VENV)/bin/mypy vehicles firmware_py sitl_plant groundstation sitl_runner mavzenoh robodolphin_gym bench

unit: plant $(TEST_STAMP)
	$(VENV)/bin/pytest

# The test command of the README and of .ci/run.
test: lint typecheck unit

# The main job: see README "Quick start". Both verdict sets: the tuned defaults on the full
# plant (results/) and the paper's controller on the paper's plant (results/paper/).
run: plant
	$(VENV)/bin/dolphin-sitl experiment --out results --paper-set

bench: plant
	$(PY) -m bench.run --out bench/results.json

# Three simulated hours of missions in lockstep with a ground station (docs/reliability.md);
# about 25 minutes here. Figures → bench/soak.json.
soak: $(TEST_STAMP)
	$(VENV)/bin/pytest -m soak -s tests/soak

clean:
	rm -rf $(VENV) results .pytest_cache .mypy_cache .ruff_cache .hypothesis
	rm -rf sitl_plant/__pycache__/numba-*  # the compiled plant (sitl_plant/compiled.py)
