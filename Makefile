# The two commands of the README. Both build .venv from nothing when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[train,sim,dev,zoo,ray]"
	touch $(STAMP)

## Set up and run the main job on the embedded default scenario.
demo: $(STAMP)
	$(BIN)/dcm-gym demo

## Set up and run the checks: ruff and the whole pytest suite, slow tests included (CI).
test: $(STAMP)
	$(BIN)/ruff check dcm_gym agents tests benchmarks
	$(BIN)/ruff format --check dcm_gym agents tests benchmarks
	$(BIN)/pytest -n 2 -q -m "slow or not slow"

## The quick loop for development: the suite without the slow tests (plain `pytest` does this).
test-fast: $(STAMP)
	$(BIN)/pytest -n 2 -q

bench: $(STAMP)
	$(BIN)/dcm-gym bench

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache
