# Two commands on a fresh machine: `make demo` and `make test`.
# Each creates .venv and installs the project (editable) when needed.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo test test-fast lint bench experiments clean venv lcmtypes browser mutation docs

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The main job: calibrate, then align a component by hand on the simulated
# station; outputs (replay.html, plots, summary.json) go to $(OUT)/demo.
demo: $(STAMP)
	$(BIN)/spft simulate diagrams/alignment.yaml -o $(OUT)/demo

# The browser tests drive Debian's Chromium and ChromeDriver (tests/test_browser.py): installed
# here when missing, as root through apt-get; otherwise the line below says what to install.
CHROMIUM := /usr/bin/chromium
CHROMEDRIVER := /usr/bin/chromedriver

browser:
	@if [ ! -x $(CHROMIUM) ] || [ ! -x $(CHROMEDRIVER) ]; then \
		if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
			echo "installing Debian's chromium and chromium-driver for the browser tests"; \
			apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null; \
		else \
			echo "the browser tests need Debian's Chromium: sudo apt-get install chromium chromium-driver"; exit 1; \
		fi; \
	fi

PYTEST := PYTHONWARNINGS=error DRAKE_DEPRECATION_RUNTIME_SEVERITY=error MPLBACKEND=Agg $(BIN)/python -m pytest -q
# Everything, spread over the cores with pytest-xdist, one test file per worker at a time (--dist loadfile):
# a module's fixtures are built once, and what cannot share (the Dask clusters, the browser sessions) is
# in one file each.
test: $(STAMP) browser
	$(PYTEST) -n auto --dist loadfile tests

# The unit tier: no simulation studies, no Chromium, no root; about a minute on 2 cores.
test-fast: $(STAMP)
	$(PYTEST) -n auto --dist loadfile -m "not sim and not browser" tests

# Style, and the package's layers (import-linter: [tool.importlinter] in pyproject.toml).
lint: $(STAMP)
	$(BIN)/ruff check spft_drake tests benchmarks .ci
	$(BIN)/ruff format --check spft_drake tests benchmarks .ci
	$(BIN)/lint-imports

# Mutation testing (not part of make test): mutmut changes the safety-critical modules ([tool.mutmut] in
# pyproject.toml) one mutant at a time and runs the tests that reach each; then the score per module
# against the equivalents accepted in tests/mutation_equivalents.yaml, the survivors in mutants/report.md.
# MUTANTS='spft_drake.core.intention.*' runs those alone (mutmut's names, wildcards allowed).
MUTANTS ?=
mutation: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,mutation]'
	rm -rf mutants
	MPLBACKEND=Agg $(BIN)/mutmut run --max-children 2 $(MUTANTS)
	$(BIN)/python .ci/mutation_report.py

# The paper's experiments, the gravity-model comparison and the kinematic
# calibration, then one report page:
# $(OUT)/experiments/report.md.
experiments: $(STAMP)
	$(BIN)/spft experiment known-load -o $(OUT)/experiments/known-load
	$(BIN)/spft experiment pose-count -o $(OUT)/experiments/pose-count
	$(BIN)/spft experiment precision-map -o $(OUT)/experiments/precision-map
	$(BIN)/spft experiment precision-map --fixtures -o $(OUT)/experiments/precision-map-fixtures
	$(BIN)/spft experiment gravity-models -o $(OUT)/experiments/gravity-models
	$(BIN)/spft experiment kinematics -o $(OUT)/experiments/kinematics
	$(BIN)/spft experiment tolerance -o $(OUT)/experiments/tolerance
	$(BIN)/spft experiment bandwidth -o $(OUT)/experiments/bandwidth
	$(BIN)/spft report $(OUT)/experiments

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_offline_chain.py
	$(BIN)/python benchmarks/bench_station.py
	$(BIN)/python benchmarks/bench_closed_loop.py
	$(BIN)/python benchmarks/bench_hot_path.py
	$(BIN)/python benchmarks/bench_offline_io.py

# The documentation site (Sphinx + MyST, docs/), warnings as errors: docs/_build/html/index.html.
docs: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[docs]'
	$(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html

# The wheel, built from a clean checkout of HEAD (git archive) and installed in a fresh environment outside
# the repository, runs spft model, estimate, simulate, platform, scenario and the public API from an
# unrelated folder: each exits 0 with no traceback, and nothing is written into site-packages.
.PHONY: wheel-test
wheel-test:
	PYTHON=$(PYTHON) bash .ci/wheel_test.sh

# Regenerate the Python classes of the machine's LCM messages (committed) from lcmtypes/*.lcm.
lcmtypes: $(STAMP)
	rm -rf spft_drake/hardware/lcmtypes/spft_lcm
	$(BIN)/lcm-gen --python --ppath spft_drake/hardware/lcmtypes lcmtypes/*.lcm

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache mutants
