# Quick start: `make repro` and `make test`. Both create .venv from nothing when it is missing.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# Empty: `make repro` runs the profile params.yaml names, and writes no tracked file.
# `make repro PROFILE=smoke` runs the whole DAG on the smoke profile (it rewrites params.yaml's line).
PROFILE ?=
# Worker processes per stage (empty: conf/workers/, the cores available); never part of an artifact.
WORKERS ?=
# `make verify VERIFY_VENV=.venv` reuses this venv in the clone instead of installing one.
VERIFY_VENV ?=

.PHONY: venv repro ablations verify test bench clean-venv

venv: $(STAMP)

# requirements.lock pins every package (torch==2.13.0 is the CPU build pip finds on this disk).
$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip==25.3
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

repro: $(STAMP)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/python -m stages.repro $(if $(PROFILE),--profile $(PROFILE)) $(if $(WORKERS),--workers $(WORKERS))

# The beyond pipeline (beyond/dvc.yaml: the ablations and multi-source transfer; docs/ablations.md)
# on the main DAG's outputs: run `make repro` first, or WITH_MAIN=1 lets dvc run the main stages too.
WITH_MAIN ?=
ablations: $(STAMP)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/python -m stages.ablations $(if $(PROFILE),--profile $(PROFILE)) $(if $(WORKERS),--workers $(WORKERS)) $(if $(WITH_MAIN),--with-main)

# Clone HEAD into a temporary folder, `make repro` there, and check that the regenerated reports/
# and dvc.lock are the committed ones, byte for byte (stages/verify.py).
verify: $(STAMP)
	$(BIN)/python -m stages.verify $(if $(VERIFY_VENV),--venv $(VERIFY_VENV))

# --durations: the slowest tests, so that a run shows where the suite's time goes.
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadfile --no-loadscope-reorder -q --durations=12

# The kernels, then the grid slice: S1 and S5 at the paper profile, projected to the whole grid.
bench: $(STAMP)
	$(BIN)/python -m bench
	$(BIN)/python -m bench.grid --slice S1,S5 --profile paper

clean-venv:
	rm -rf $(VENV)
