# Two entry points: `make repro` (set-up + dvc repro) and `make test` (set-up + test suite).
PYTHON ?= python3
VENV ?= .venv
# CPU build by default; a CUDA user sets e.g. TORCH_SPEC="torch==2.13.0 --index-url https://download.pytorch.org/whl/cu128"
TORCH_SPEC ?= torch==2.13.0
BIN := $(VENV)/bin
STAMP := $(VENV)/.nerfpipe-installed

export DVC_NO_ANALYTICS := 1
export PYTHONUNBUFFERED := 1

.PHONY: setup repro test bench sweep clean-venv
NAME ?= delta_mix
JOBS ?= 1

setup: $(STAMP)

$(STAMP): pyproject.toml Makefile
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# torch first, so that resolving the project does not pull a multi-GB CUDA build
	$(BIN)/python -m pip install --quiet $(TORCH_SPEC)
	$(BIN)/python -m pip install --quiet -e ".[test]"
	$(BIN)/python -c "import torch, nerfpipe; print('torch', torch.__version__, '| cuda:', torch.cuda.is_available())"
	touch $(STAMP)

repro: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/dvc repro

test: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m pytest -q

bench: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m bench.run_all

# a named sweep of sweeps.yaml as queued DVC experiments; its table lands in reports/tables/sweep_$(NAME).csv
sweep: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m nerfpipe.sweeps $(NAME) --jobs $(JOBS)

clean-venv:
	rm -rf $(VENV)
