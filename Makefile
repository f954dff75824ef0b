# Two entry points: `make repro` (set-up + dvc repro) and `make test` (set-up + test suite).
PYTHON ?= python3
VENV ?= .venv
# CPU build by default; a CUDA user sets e.g. TORCH_SPEC="torch==2.13.0 --index-url https://download.pytorch.org/whl/cu128"
TORCH_SPEC ?= torch==2.13.0
BIN := $(VENV)/bin
STAMP := $(VENV)/.nerfpipe-installed

export DVC_NO_ANALYTICS := 1
export PYTHONUNBUFFERED := 1

.PHONY: setup repro test check verify bench sweep report-scale clean-venv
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

# check_params first: a bad value of a key that dvc.yaml expands (a `seeds` list, a member set) would fail inside
# DVC's own parsing, before its check_params stage could name the key
repro: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m stages.check_params
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/dvc repro

test: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m pytest -q

# the committed results (metrics, tables, figures, report) and deps (code, params) match dvc.lock
check: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m tests.dvc_checks --lock

# rerun a cheap subset (STAGES, default: nerfpipe.pipeline.verify.DEFAULT_STAGES) in a throw-away copy and say
# whether its metrics equal the committed ones or fall within the committed seeds' spread
STAGES ?=
verify: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m nerfpipe.pipeline.verify $(STAGES)

bench: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m bench.run_all

# a named sweep of sweeps.yaml as queued DVC experiments; its table lands in reports/tables/sweep_$(NAME).csv
sweep: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m nerfpipe.pipeline.sweeps $(NAME) --jobs $(JOBS)

# The report's architecture and schedule as one DVC experiment (README "The report's scale"; a GPU job): its 8x256
# NeRF (skip at layer 5) with 64 coarse + 128 fine samples through a separate fine network, D-NeRF's 8x256
# deformation network, the static variants trained 10k steps, pretraining to 50k and fine-tuning evaluated at
# 100k / 140k / 190k (finetune.eval_at: multiples of the pretraining steps). The capacity candidates shallower than
# the skip drop it.
REPORT_SCALE := \
	-S 'nerf.field.depth=8' -S 'nerf.field.width=256' -S 'nerf.field.skips=[4]' \
	-S 'nerf.field.point_sampler=hierarchical' -S 'nerf.field.n_coarse=64' \
	-S 'nerf.field.n_fine=128' -S 'nerf.field.fine_network=true' \
	-S 'pretrain.models.dnerf.deform_depth=8' -S 'pretrain.models.dnerf.deform_width=256' \
	-S 'pretrain.models.dnerf.deform_skips=[4]' \
	-S 'capacity.static.candidates.tiny.skips=[]' -S 'capacity.static.candidates.small.skips=[]' \
	-S 'capacity.dynamic.candidates.tiny.skips=[]' \
	-S 'train_static.train.steps=10000' -S 'pretrain.train.steps=50000' -S 'finetune.eval_at=[2.0,2.8,3.8]'

report-scale: setup
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/dvc exp run -n report-scale $(REPORT_SCALE)

clean-venv:
	rm -rf $(VENV)
