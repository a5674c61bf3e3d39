# Two commands do everything on a fresh machine: `make train` and `make test`.
# `make test-fast`: the suite without the tests marked slow (training, subprocesses, the
# reference solver, sweeps), for an edit-test loop.  `make check-wheel`: the wheel, installed
# without extras in a fresh virtual environment, runs the environment and FixedGamma (no torch).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip
	# CPU build of PyTorch first: a plain `torch` requirement would pull a multi-GB CUDA build.
	$(BIN)/pip install "torch==2.13.0"
	$(BIN)/pip install -e ".[agents,dev,stats,ray,tune]"
	touch $(STAMP)

.PHONY: setup train test test-fast check-wheel bench figures
setup: $(STAMP)

train: $(STAMP)
	$(BIN)/python train.py

test: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check . && $(BIN)/python -m pytest -q -n 2

test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 -m "not slow"

check-wheel: $(STAMP)
	.ci/check_wheel $(BIN)/python

bench: $(STAMP)
	$(BIN)/python scripts/bench_physics.py && $(BIN)/python scripts/bench_env.py

figures: $(STAMP)
	$(BIN)/python -m deploy_env.figures
