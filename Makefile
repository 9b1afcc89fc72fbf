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

test: $(STAMP)         ## the test suite (what .ci/run calls)
	$(BIN)/python -m pytest -q

plan: $(STAMP)         ## a PC-RRT plan for Env 1
	$(BIN)/leaper plan

clean-venv:
	rm -rf $(VENV)
