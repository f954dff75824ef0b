# Generated from the repository's dvc.yaml by `python -m tests.dvc_checks --write-deps` (edit that one): the same
# stages, run in this folder with this folder's params.yaml, so every output (data/, runs/, metrics/, reports/, the
# lock) lands here; the code is the repository's, ../.. up (PYTHONPATH), and the code deps point there.

stages:
  # every stage depends on data/params.ok: a mistake anywhere in params.yaml stops `dvc repro` before any training
  check_params:
    cmd: PYTHONPATH=../.. python -m stages.check_params
    params:
      - data
      - ablate2d
      - nerf
      - train_static
      - eval_static
      - pretrain
      - eval_pretrain
      - weightmaps
      - finetune
      - eval_finetune
      - stability
      - capacity
      - report
    deps:
      - ../../stages/check_params.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/profiling.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf/cameras.py
      - ../../nerfpipe/nerf/checks.py
      - ../../nerfpipe/nerf/encoding.py
      - ../../nerfpipe/nerf/fields
      - ../../nerfpipe/nerf/mlp.py
      - ../../nerfpipe/nerf/pixel_samplers.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
    outs:
      - data/params.ok

  # ------------------------------------------------------------------ report Sec. 2: 2D PE ablation (Table 1)
  prepare_image:
    cmd: PYTHONPATH=../.. python -m stages.prepare_image
    params:
      - data.image
      - data.image_size
    deps:
      - ../../stages/prepare_image.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/fit2d.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/image/io.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - data/params.ok
    outs:
      - data/image

  ablate2d:
    matrix:
      config: ${ablate2d.configs}
      seed: ${ablate2d.seeds}
    cmd: PYTHONPATH=../.. python -m stages.ablate2d --config ${item.config} --seed ${item.seed}
    params:
      - ablate2d.train
      - ablate2d.configs.${item.config}
    deps:
      - ../../stages/ablate2d.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/fit2d.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/hashing.py
      - ../../nerfpipe/core/measure.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/fit2d/fit.py
      - ../../nerfpipe/image
      - ../../nerfpipe/nerf/checks.py
      - ../../nerfpipe/nerf/encoding.py
      - ../../nerfpipe/nerf/mlp.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/training/checkpoints.py
      - ../../nerfpipe/training/logs.py
      - ../../nerfpipe/training/state.py
      - data/image
      - data/params.ok
    outs:
      - runs/ablate2d/${item.config}-${item.seed}
      - logs/ablate2d/${item.config}-${item.seed}

  table2d:
    cmd: PYTHONPATH=../.. python -m stages.table2d
    params:
      - ablate2d.configs
      - ablate2d.seeds
    deps:
      - ../../stages/table2d.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/fit2d.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/evaluation/tables.py
      - ../../nerfpipe/fit2d/table.py
      - ../../nerfpipe/image/io.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/figures.py
      - ../../nerfpipe/reporting/fit2d.py
      - ../../nerfpipe/reporting/labels.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training/logs.py
      - data/image
      - runs/ablate2d
      - data/params.ok
    metrics:
      - metrics/ablate2d:
          cache: false
    plots:
      - reports/tables/ablation2d.csv:
          cache: false
          template: bar_horizontal
          x: psnr
          y: name
      - reports/figures/ablate2d:
          cache: false

  # ------------------------------------------------------------------ embedded scenes (procedural or real data)
  make_scene:
    foreach: [static, dynamic]
    do:
      cmd: PYTHONPATH=../.. python -m stages.make_scene --group ${item}
      params:
        - data.${item}
      deps:
        - ../../stages/make_scene.py
        - ../../nerfpipe/__init__.py
        - ../../nerfpipe/config/scenes.py
        - ../../nerfpipe/core/env.py
        - ../../nerfpipe/core/errors.py
        - ../../nerfpipe/core/files.py
        - ../../nerfpipe/core/measure.py
        - ../../nerfpipe/core/params.py
        - ../../nerfpipe/core/runtime.py
        - ../../nerfpipe/data/loader.py
        - ../../nerfpipe/nerf/cameras.py
        - ../../nerfpipe/nerf/checks.py
        - ../../nerfpipe/pipeline/cli.py
        - ../../nerfpipe/pipeline/paths.py
        - ../../nerfpipe/scenes
        - data/params.ok
      outs:
        - data/scenes/${item}

  scenes_figure:
    cmd: PYTHONPATH=../.. python -m stages.scenes_figure
    params:
      - data.static.resolution
      - data.dynamic.resolution
    deps:
      - ../../stages/scenes_figure.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/data/loader.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/scenes.py
      - data/scenes/static
      - data/scenes/dynamic
      - data/params.ok
    plots:
      - reports/figures/scenes.png:
          cache: false

  # ------------------------------------------------------------------ right-sizing: no bigger a model than a scene needs
  capacity_static:
    matrix:
      candidate: ${capacity.static.candidates}
    cmd: PYTHONPATH=../.. python -m stages.capacity --group static --candidate ${item.candidate}
    params:
      - capacity.steps
      - capacity.seed
      - capacity.val_views
      - capacity.static.member
      - capacity.static.candidates.${item.candidate}
      - nerf.train
      - nerf.field
      - train_static.train
      - train_static.defaults
      - train_static.variants.${capacity.static.member}
      - data.static.resolution
      - data.static.white_background
    deps:
      - ../../stages/capacity.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/capacity.py
      - ../../nerfpipe/evaluation/scoring.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/capacity.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/members.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/capacity.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training
      - data/scenes/static
      - data/params.ok
    metrics:
      - metrics/capacity/static-${item.candidate}.json:
          cache: false

  capacity_dynamic:
    matrix:
      candidate: ${capacity.dynamic.candidates}
    cmd: PYTHONPATH=../.. python -m stages.capacity --group dynamic --candidate ${item.candidate}
    params:
      - capacity.steps
      - capacity.seed
      - capacity.val_views
      - capacity.dynamic.member
      - capacity.dynamic.candidates.${item.candidate}
      - nerf.train
      - nerf.field
      - pretrain.train
      - pretrain.defaults
      - pretrain.models.${capacity.dynamic.member}
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/capacity.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/capacity.py
      - ../../nerfpipe/evaluation/scoring.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/capacity.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/members.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/capacity.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training
      - data/scenes/dynamic
      - data/params.ok
    metrics:
      - metrics/capacity/dynamic-${item.candidate}.json:
          cache: false

  # writes runs/capacity/members/<stage>/<member>.json for every training member: the choice for `model: auto`
  # members, a constant marker for the others (so a new choice retrains only the auto members)
  capacity_choice:
    cmd: PYTHONPATH=../.. python -m stages.capacity_choice
    params:
      - capacity.tolerance_db
      - capacity.static.candidates
      - capacity.dynamic.candidates
      - train_static.variants
      - pretrain.models
    deps:
      - ../../stages/capacity_choice.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/capacity.py
      - ../../nerfpipe/evaluation/scoring.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/capacity.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/members.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/capacity.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training
      - metrics/capacity
      - data/params.ok
    outs:
      - runs/capacity
    plots:
      - reports/tables/capacity.csv:
          cache: false
          template: scatter
          x: train_seconds
          y: psnr
      - reports/figures/capacity:
          cache: false

  # ------------------------------------------------------------------ report Sec. 3: static NeRF
  train_static:
    matrix:
      variant: ${train_static.variants}
      seed: ${train_static.seeds}
    cmd: PYTHONPATH=../.. python -m stages.train --group static --member ${item.variant} --seed ${item.seed}
    params:
      - nerf.train
      - nerf.field
      - train_static.train
      - train_static.defaults
      - train_static.variants.${item.variant}
      - data.static.resolution
      - data.static.white_background
    deps:
      - ../../stages/train.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/members.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/training
      - data/scenes/static
      - runs/capacity/members/train_static/${item.variant}.json
      - data/params.ok
    outs:
      - runs/train_static/${item.variant}-${item.seed}
      - logs/train_static/${item.variant}-${item.seed}

  eval_static:
    cmd: PYTHONPATH=../.. python -m stages.evaluate --group static
    params:
      - train_static.variants
      - train_static.seeds
      - eval_static
      - data.static.resolution
      - data.static.white_background
      - data.static.test_split
    deps:
      - ../../stages/evaluate.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/measure.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/profiling.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/scoring.py
      - ../../nerfpipe/evaluation/tables.py
      - ../../nerfpipe/image
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/evaluate.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/figures.py
      - ../../nerfpipe/reporting/finetune.py
      - ../../nerfpipe/reporting/labels.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training/logs.py
      - data/scenes/static
      - runs/train_static
      - logs/train_static
      - data/params.ok
    metrics:
      - metrics/static:
          cache: false
    plots:
      - reports/tables/static.csv:
          cache: false
          template: bar_horizontal
          x: psnr
          y: name
      - reports/figures/static:
          cache: false

  # ------------------------------------------------------------------ report Sec. 4: dynamic NeRF
  pretrain:
    matrix:
      model: ${pretrain.models}
      seed: ${pretrain.seeds}
    cmd: PYTHONPATH=../.. python -m stages.train --group dynamic --member ${item.model} --seed ${item.seed}
    params:
      - nerf.train
      - nerf.field
      - pretrain.train
      - pretrain.defaults
      - pretrain.models.${item.model}
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/train.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/members.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/training
      - data/scenes/dynamic
      - runs/capacity/members/pretrain/${item.model}.json
      - data/params.ok
    outs:
      - runs/pretrain/${item.model}-${item.seed}
      - logs/pretrain/${item.model}-${item.seed}

  eval_pretrain:
    cmd: PYTHONPATH=../.. python -m stages.evaluate --group dynamic
    params:
      - pretrain.models
      - pretrain.seeds
      - eval_pretrain
      - data.dynamic.resolution
      - data.dynamic.white_background
      - data.dynamic.test_split
    deps:
      - ../../stages/evaluate.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/measure.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/profiling.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/scoring.py
      - ../../nerfpipe/evaluation/tables.py
      - ../../nerfpipe/image
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/evaluate.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/figures.py
      - ../../nerfpipe/reporting/finetune.py
      - ../../nerfpipe/reporting/labels.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training/logs.py
      - data/scenes/dynamic
      - runs/pretrain
      - logs/pretrain
      - data/params.ok
    metrics:
      - metrics/pretrain:
          cache: false
    plots:
      - reports/tables/pretrain.csv:
          cache: false
          template: bar_horizontal
          x: psnr
          y: name
      - reports/figures/pretrain:
          cache: false

  # ------------------------------------------------------------------ report Secs. 5-6: guided fine-tuning
  weightmap_mse:                # one map per pretrained start of the fine-tuning runs
    matrix:
      seed: ${finetune.start_seeds}
    cmd: PYTHONPATH=../.. python -m stages.weightmap_mse --seed ${item.seed}
    params:
      - weightmaps.mse
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/weightmap_mse.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/measure.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/profiling.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/data
      - ../../nerfpipe/guided/weightmaps.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/pipeline/weightmaps.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/reporting/weightmaps.py
      - data/scenes/dynamic
      - runs/pretrain/${weightmaps.mse.model}-${item.seed}
      - data/params.ok
    outs:
      - runs/weightmaps/mse-${item.seed}
    plots:
      - reports/figures/weightmaps/mse-${item.seed}.png:
          cache: false

  weightmap_delta:
    matrix:
      seed: ${finetune.start_seeds}
    cmd: PYTHONPATH=../.. python -m stages.weightmap_delta --seed ${item.seed}
    params:
      - weightmaps.delta
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/weightmap_delta.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/measure.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/profiling.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/data
      - ../../nerfpipe/guided/weightmaps.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/pipeline/weightmaps.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/reporting/weightmaps.py
      - data/scenes/dynamic
      - runs/pretrain/${weightmaps.delta.model}-${item.seed}
      - runs/pretrain/${weightmaps.delta.colour_model}-${item.seed}
      - data/params.ok
    outs:
      - runs/weightmaps/delta-${item.seed}
    metrics:
      - metrics/weightmaps/delta-${item.seed}.json:
          cache: false
    plots:
      - reports/figures/weightmaps/delta-${item.seed}.png:
          cache: false

  finetune_uniform:
    matrix:
      model: ${finetune.uniform.models}
      start: ${finetune.start_seeds}
      seed: ${finetune.seeds}
    cmd: PYTHONPATH=../.. python -m stages.finetune --sampler uniform --model ${item.model} --start-seed ${item.start} --seed ${item.seed}
    params:
      - finetune.train
      - finetune.eval_at
      - pretrain.train.steps
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/finetune.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/guided
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/finetune.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/training
      - data/scenes/dynamic
      - runs/pretrain/${item.model}-${item.start}
      - data/params.ok
    outs:
      - runs/finetune/${item.model}-uniform-from${item.start}-${item.seed}
      - logs/finetune/${item.model}-uniform-from${item.start}-${item.seed}

  finetune_mse:
    matrix:
      model: ${finetune.mse.models}
      start: ${finetune.start_seeds}
      seed: ${finetune.seeds}
    cmd: PYTHONPATH=../.. python -m stages.finetune --sampler mse --model ${item.model} --start-seed ${item.start} --seed ${item.seed}
    params:
      - finetune.train
      - finetune.eval_at
      - finetune.mse.uniform_fraction
      - finetune.mse.refresh_every
      - weightmaps.mse.patch
      - weightmaps.mse.exponent
      - weightmaps.mse.precision
      - weightmaps.mse.chunk
      - pretrain.train.steps
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/finetune.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/guided
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/finetune.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/training
      - data/scenes/dynamic
      - runs/pretrain/${item.model}-${item.start}
      - runs/weightmaps/mse-${item.start}/weights.npy
      - data/params.ok
    outs:
      - runs/finetune/${item.model}-mse-from${item.start}-${item.seed}
      - logs/finetune/${item.model}-mse-from${item.start}-${item.seed}

  finetune_delta:
    matrix:
      model: ${finetune.delta.models}
      start: ${finetune.start_seeds}
      seed: ${finetune.seeds}
    cmd: PYTHONPATH=../.. python -m stages.finetune --sampler delta --model ${item.model} --start-seed ${item.start} --seed ${item.seed}
    params:
      - finetune.train
      - finetune.eval_at
      - finetune.delta.mix
      - finetune.delta.uniform_fraction
      - pretrain.train.steps
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/finetune.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/guided
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/finetune.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/training
      - data/scenes/dynamic
      - runs/pretrain/${item.model}-${item.start}
      - runs/weightmaps/delta-${item.start}/mask.npy
      - data/params.ok
    outs:
      - runs/finetune/${item.model}-delta-from${item.start}-${item.seed}
      - logs/finetune/${item.model}-delta-from${item.start}-${item.seed}

  eval_finetune:
    cmd: PYTHONPATH=../.. python -m stages.eval_finetune
    params:
      - finetune.start_seeds
      - finetune.seeds
      - finetune.eval_at
      - finetune.uniform.models
      - finetune.mse.models
      - finetune.delta.models
      - pretrain.train.steps
      - eval_finetune
      - data.dynamic.resolution
      - data.dynamic.white_background
      - data.dynamic.test_split
    deps:
      - ../../stages/eval_finetune.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/measure.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/profiling.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/scoring.py
      - ../../nerfpipe/evaluation/tables.py
      - ../../nerfpipe/image
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/evaluate.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/reporting/figures.py
      - ../../nerfpipe/reporting/finetune.py
      - ../../nerfpipe/reporting/labels.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training/logs.py
      - data/scenes/dynamic
      - runs/finetune
      - runs/weightmaps
      - runs/pretrain
      - data/params.ok
    metrics:
      - metrics/finetune:
          cache: false
    plots:
      - reports/tables/finetune.csv:
          cache: false
          template: scatter
          x: step
          y: psnr
      - reports/figures/finetune:
          cache: false

  # ------------------------------------------------------------------ stability: where methods fail
  stability_static:
    matrix:
      member: ${stability.static}
      lr_scale: ${stability.lr_scales}
    cmd: PYTHONPATH=../.. python -m stages.stability --group static --member ${item.member} --lr-scale ${item.lr_scale}
    params:
      - stability.steps
      - stability.seed
      - stability.stall_db
      - stability.eval_resolution
      - nerf.train
      - nerf.field
      - train_static.train
      - train_static.defaults
      - train_static.variants.${item.member}
      - data.static.resolution
      - data.static.white_background
    deps:
      - ../../stages/stability.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/stability.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/pipeline/stability.py
      - ../../nerfpipe/training
      - data/scenes/static
      - data/params.ok
    metrics:
      - metrics/stability/${item.member}-x${item.lr_scale}.json:
          cache: false

  stability_dynamic:
    matrix:
      member: ${stability.dynamic}
      lr_scale: ${stability.lr_scales}
    cmd: PYTHONPATH=../.. python -m stages.stability --group dynamic --member ${item.member} --lr-scale ${item.lr_scale}
    params:
      - stability.steps
      - stability.seed
      - stability.stall_db
      - stability.eval_resolution
      - nerf.train
      - nerf.field
      - pretrain.train
      - pretrain.defaults
      - pretrain.models.${item.member}
      - data.dynamic.resolution
      - data.dynamic.white_background
    deps:
      - ../../stages/stability.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core
      - ../../nerfpipe/data
      - ../../nerfpipe/evaluation/stability.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/pipeline/stability.py
      - ../../nerfpipe/training
      - data/scenes/dynamic
      - data/params.ok
    metrics:
      - metrics/stability/${item.member}-x${item.lr_scale}.json:
          cache: false

  # ------------------------------------------------------------------ the write-up
  report:
    cmd: PYTHONPATH=../.. python -m stages.report
    params:
      - report
    deps:
      - ../../stages/report.py
      - ../../nerfpipe/__init__.py
      - ../../nerfpipe/config/finetune.py
      - ../../nerfpipe/config/nerf.py
      - ../../nerfpipe/config/report.py
      - ../../nerfpipe/config/scenes.py
      - ../../nerfpipe/core/env.py
      - ../../nerfpipe/core/errors.py
      - ../../nerfpipe/core/files.py
      - ../../nerfpipe/core/params.py
      - ../../nerfpipe/core/profiling.py
      - ../../nerfpipe/core/runtime.py
      - ../../nerfpipe/evaluation/claims.py
      - ../../nerfpipe/evaluation/reference.py
      - ../../nerfpipe/evaluation/verdicts.py
      - ../../nerfpipe/image/metrics.py
      - ../../nerfpipe/nerf/cameras.py
      - ../../nerfpipe/nerf/checks.py
      - ../../nerfpipe/nerf/encoding.py
      - ../../nerfpipe/nerf/fields
      - ../../nerfpipe/nerf/mlp.py
      - ../../nerfpipe/nerf/pixel_samplers.py
      - ../../nerfpipe/pipeline/cli.py
      - ../../nerfpipe/pipeline/paths.py
      - ../../nerfpipe/pipeline/report.py
      - ../../nerfpipe/reporting/claims.py
      - ../../nerfpipe/reporting/front.py
      - ../../nerfpipe/reporting/inputs.py
      - ../../nerfpipe/reporting/labels.py
      - ../../nerfpipe/reporting/markdown.py
      - ../../nerfpipe/reporting/overview.py
      - ../../nerfpipe/reporting/report.py
      - ../../nerfpipe/reporting/sections.py
      - ../../nerfpipe/reporting/style.py
      - ../../nerfpipe/training/logs.py
      - reports/tables
      - metrics/ablate2d
      - metrics/static
      - metrics/pretrain
      - metrics/finetune
      - metrics/weightmaps
      - metrics/stability
      - metrics/capacity
      - runs/capacity
      - logs/ablate2d
      - logs/train_static
      - logs/pretrain
      - data/image
      - data/scenes/static/scene_info.json
      - data/scenes/dynamic/scene_info.json
      - data/params.ok
    outs:
      - reports/report.md:
          cache: false
    plots:
      - reports/figures/overview:
          cache: false

# Training curves: DVCLive logs (logs/<stage>/<run>/plots/metrics/{train,val}/<metric>.tsv), cached outputs of the
# training stages, so the run-cache restores them too. `dvc plots show`, `dvc plots diff`.
plots:
  - logs/ablate2d:
      x: step
  - logs/train_static:
      x: step
  - logs/pretrain:
      x: step
  - logs/finetune:
      x: step
