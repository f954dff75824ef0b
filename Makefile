# Two entry points: `make repro` (set-up + dvc repro) and `make test` (set-up + test suite).
PYTHON ?= python3
VENV ?= .venv
# CPU build by default; a CUDA user sets e.g. TORCH_SPEC="torch==2.13.0 --index-url https://download.pytorch.org/whl/cu128"
TORCH_SPEC ?= torch==2.13.0
BIN := $(VENV)/bin
STAMP := $(VENV)/.nerfpipe-installed

export DVC_NO_ANALYTICS := 1
export PYTHONUNBUFFERED := 1

.PHONY: setup repro repro-lego test check verify bench sweep report-scale clean-venv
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

# the same pipeline on the report's data (profiles/lego: lego and D-NeRF lego at 400 px, read from ../shared/datasets);
# about 1 hour on 2 cores with native bf16, 2 without; stopped at any point, it continues where it stopped
LEGO := profiles/lego
repro-lego: setup
	cd $(LEGO) && PATH="$(CURDIR)/$(BIN):$$PATH" PYTHONPATH=$(CURDIR) $(CURDIR)/$(BIN)/python -m stages.check_params
	cd $(LEGO) && PATH="$(CURDIR)/$(BIN):$$PATH" $(CURDIR)/$(BIN)/dvc repro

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

# The report's architecture and schedule as one DVC experiment of the lego profile (README "The report's scale"; a
# GPU job): its 8x256 NeRF (skip at layer 5, relu density) with 64 coarse + 128 fine samples through a separate fine
# network, T-NeRF and D-NeRF at the same width, D-NeRF's 8x256 deformation network with 10 time frequencies and
# torch's random head, the static variants trained 140k steps on lego, pretraining to 50k, fine-tuning evaluated
# at 100k / 140k / 190k and the delta run to 200k, its last 150k guided (finetune.eval_at: multiples of the
# pretraining steps). The capacity candidates shallower than the skip drop it. `-S` names the profile's file: DVC
# resolves a bare key against the root's params.yaml even from the profile's folder.
REPORT_SCALE := \
	-S 'profiles/lego/params.yaml:nerf.field.depth=8' \
	-S 'profiles/lego/params.yaml:nerf.field.width=256' \
	-S 'profiles/lego/params.yaml:nerf.field.skips=[4]' \
	-S 'profiles/lego/params.yaml:nerf.field.sigma_activation=relu' \
	-S 'profiles/lego/params.yaml:nerf.field.point_sampler=hierarchical' \
	-S 'profiles/lego/params.yaml:nerf.field.n_coarse=64' \
	-S 'profiles/lego/params.yaml:nerf.field.n_fine=128' \
	-S 'profiles/lego/params.yaml:nerf.field.fine_network=true' \
	-S 'profiles/lego/params.yaml:pretrain.models.tnerf.width=256' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.width=256' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.n_coarse=64' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.lr_scale=1.0' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.time_freqs=10' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.deform_head_init=uniform' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.deform_depth=8' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.deform_width=256' \
	-S 'profiles/lego/params.yaml:pretrain.models.dnerf.deform_skips=[4]' \
	-S 'profiles/lego/params.yaml:capacity.static.candidates.tiny.skips=[]' \
	-S 'profiles/lego/params.yaml:capacity.dynamic.candidates.tiny.skips=[]' \
	-S 'profiles/lego/params.yaml:train_static.train.steps=140000' \
	-S 'profiles/lego/params.yaml:pretrain.train.steps=50000' \
	-S 'profiles/lego/params.yaml:finetune.eval_at=[2.0,2.8,3.8,4.0]'

report-scale: setup
	cd $(LEGO) && PATH="$(CURDIR)/$(BIN):$$PATH" $(CURDIR)/$(BIN)/dvc exp run -n report-scale $(REPORT_SCALE)

clean-venv:
	rm -rf $(VENV)
