# One-command set-up: `make run` (the main job) and `make test` (the suite) create .venv when it is missing.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test plan clean-venv

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "LeaPER needs Python >= 3.11"'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e ".[dev]"
	touch $(STAMP)

run: $(STAMP)          ## the main job: LeaPER (alpha 0.5) on Env 1 with the default budget
	$(BIN)/leaper train

# The suite on every core (pytest-xdist): most tests wait on `leaper` subprocesses that start torch and MuJoCo, so two
# workers on two cores nearly halve the wall time (at most 4: each worker holds ~1.3 GB). worksteal rebalances, so one
# long file (test_sweeps) does not hold a worker.
test: $(STAMP)         ## the test suite (what .ci/run calls)
	$(BIN)/python -m pytest -q -n auto --maxprocesses 4 --dist worksteal

plan: $(STAMP)         ## a PC-RRT plan for Env 1
	$(BIN)/leaper plan

clean-venv:
	rm -rf $(VENV)
