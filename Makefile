# robodolphin — every target bootstraps .venv on a fresh machine first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv plant test lint typecheck unit run bench soak clean

venv: $(STAMP)

# Re-install whenever the project's dependencies change.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	# MAVProxy for the stock-ground-station tests, without opencv-python and vtk (~850 MB
	# that only its map and camera modules use; the tests load neither).
	$(PY) -m pip install --quiet --no-deps 'mavproxy>=1.8.75,<1.9'
	$(PY) -m pip install --quiet pynmeagps defusedxml pyserial
	touch $(STAMP)

# Compile the plant into numba's cache (sitl_plant/compile.py) before anything runs it, so
# no test, run or benchmark pays the compilation (≈ 30 s once; ≈ 1 s when it is cached).
plant: $(STAMP)
	$(PY) -m sitl_plant.compile

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

typecheck: $(STAMP)
	$(VENV)/bin/mypy firmware_py sitl_plant groundstation sitl_runner mavzenoh robodolphin_gym bench

unit: plant
	$(VENV)/bin/pytest

# The test command of the README and of .ci/run.
test: lint typecheck unit

# The main job: see README "Quick start".
run: plant
	$(VENV)/bin/dolphin-sitl experiment --out results

bench: plant
	$(PY) -m bench.run --out bench/results.json

# Three simulated hours of missions in lockstep with a ground station (README,
# "Reliability"); about 25 minutes here. Figures → bench/soak.json.
soak: $(STAMP)
	$(VENV)/bin/pytest -m soak -s tests/soak

clean:
	rm -rf $(VENV) results .pytest_cache .mypy_cache .ruff_cache .hypothesis
	rm -rf sitl_plant/__pycache__/numba-*  # the compiled plant (sitl_plant/compiled.py)
