# Quick start: `make repro` and `make test`. Both create .venv from nothing when it is missing.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# The profile `make repro` runs; `make repro PROFILE=smoke` runs the whole DAG on the smoke profile.
PROFILE ?= default

.PHONY: venv repro test bench clean-venv

venv: $(STAMP)

# requirements.lock pins every package (torch==2.13.0 is the CPU build pip finds on this disk).
$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip==25.3
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

repro: $(STAMP)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/python -m stages.repro --profile $(PROFILE)

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadfile --no-loadscope-reorder -q

bench: $(STAMP)
	$(BIN)/python -m bench

clean-venv:
	rm -rf $(VENV)
