stages:
  # ------------------------------------------------------------------ report Sec. 2: 2D PE ablation (Table 1)
  prepare_image:
    cmd: python stages/prepare_image.py
    params:
      - data.image
      - data.image_size
    deps:
      - stages/prepare_image.py
      - nerfpipe/image2d.py
    outs:
      - data/image.png

  ablate2d:
    foreach: ${ablate2d.configs}
    do:
      cmd: python stages/ablate2d.py --config ${key}
      params:
        - ablate2d.train
        - ablate2d.configs.${key}
      deps:
        - stages/ablate2d.py
        - nerfpipe/image2d.py
        - nerfpipe/encoding.py
        - nerfpipe/mlp.py
        - nerfpipe/metrics.py
        - data/image.png
      outs:
        - runs/ablate2d/${key}
      plots:
        - logs/ablate2d/${key}.tsv:
            cache: false
            x: step
            y: psnr

  table2d:
    cmd: python stages/table2d.py
    params:
      - ablate2d.configs
    deps:
      - stages/table2d.py
      - nerfpipe/ablation.py
      - data/image.png
      - runs/ablate2d
    outs:
      - reports/tables/ablation2d.csv:
          cache: false
      - reports/figures/ablation2d_recon.png:
          cache: false
      - reports/figures/ablation2d_speed_accuracy.png:
          cache: false
    metrics:
      - metrics/ablate2d.json:
          cache: false

  # ------------------------------------------------------------------ embedded scenes (procedural or real data)
  make_static_scene:
    cmd: python stages/make_static_scene.py
    params:
      - data.static
    deps:
      - stages/make_static_scene.py
      - nerfpipe/scenes
      - nerfpipe/rays.py
      - nerfpipe/data
    outs:
      - data/scenes/static

  make_dynamic_scene:
    cmd: python stages/make_dynamic_scene.py
    params:
      - data.dynamic
    deps:
      - stages/make_dynamic_scene.py
      - nerfpipe/scenes
      - nerfpipe/rays.py
      - nerfpipe/data
    outs:
      - data/scenes/dynamic

  scenes_figure:
    cmd: python stages/scenes_figure.py
    params:
      - data.static.resolution
      - data.dynamic.resolution
    deps:
      - stages/scenes_figure.py
      - nerfpipe/scenes/figure.py
      - nerfpipe/data
      - data/scenes/static
      - data/scenes/dynamic
    outs:
      - reports/figures/scenes.png:
          cache: false

  # ------------------------------------------------------------------ report Sec. 3: static NeRF
  train_static:
    foreach: ${train_static.variants}
    do:
      cmd: python stages/train_static.py --variant ${key}
      params:
        - train_static.train
        - train_static.variants.${key}
        - data.static.resolution
        - data.static.white_background
        - data.static.test_split
      deps:
        - stages/train_static.py
        - nerfpipe/pipeline.py
        - nerfpipe/train.py
        - nerfpipe/render
        - nerfpipe/fields
        - nerfpipe/encoding.py
        - nerfpipe/mlp.py
        - nerfpipe/rays.py
        - data/scenes/static
      outs:
        - runs/static/${key}:
            persist: true     # holds the checkpoint: a killed run resumes from it
      plots:
        - logs/train_static/${key}/train.tsv:
            cache: false
            persist: true
            x: step
            y: psnr
        - logs/train_static/${key}/val.tsv:
            cache: false
            persist: true
            x: step
            y: psnr

  eval_static:
    cmd: python stages/eval_static.py
    params:
      - eval_static
      - train_static.variants
      - train_static.train.precision
      - data.static.resolution
      - data.static.white_background
      - data.static.test_split
    deps:
      - stages/eval_static.py
      - nerfpipe/pipeline.py
      - nerfpipe/evaluate.py
      - nerfpipe/render
      - data/scenes/static
      - runs/static
      - logs/train_static
    outs:
      - reports/figures/static_curves.png:
          cache: false
      - reports/figures/static_views.png:
          cache: false
      - reports/figures/static_speed_accuracy.png:
          cache: false
      - reports/figures/static_turntable.gif:
          cache: false
      - reports/tables/static.csv:
          cache: false
    metrics:
      - metrics/static:
          cache: false

  # ------------------------------------------------------------------ report Sec. 4: dynamic NeRF
  pretrain:
    foreach: ${pretrain.models}
    do:
      cmd: python stages/pretrain.py --model ${key}
      params:
        - pretrain.train
        - pretrain.models.${key}
        - data.dynamic.resolution
        - data.dynamic.white_background
        - data.dynamic.test_split
      deps:
        - stages/pretrain.py
        - nerfpipe/pipeline.py
        - nerfpipe/train.py
        - nerfpipe/render
        - nerfpipe/fields
        - nerfpipe/encoding.py
        - nerfpipe/mlp.py
        - nerfpipe/rays.py
        - data/scenes/dynamic
      outs:
        - runs/pretrain/${key}:
            persist: true     # holds the checkpoint: a killed run resumes from it
      plots:
        - logs/pretrain/${key}/train.tsv:
            cache: false
            persist: true
            x: step
            y: psnr
        - logs/pretrain/${key}/val.tsv:
            cache: false
            persist: true
            x: step
            y: psnr

  eval_pretrain:
    cmd: python stages/eval_pretrain.py
    params:
      - eval_pretrain
      - pretrain.models
      - pretrain.train.precision
      - data.dynamic.resolution
      - data.dynamic.white_background
      - data.dynamic.test_split
    deps:
      - stages/eval_pretrain.py
      - nerfpipe/pipeline.py
      - nerfpipe/evaluate.py
      - nerfpipe/render
      - data/scenes/dynamic
      - runs/pretrain
      - logs/pretrain
    outs:
      - reports/figures/pretrain_curves.png:
          cache: false
      - reports/figures/pretrain_views.png:
          cache: false
      - reports/figures/pretrain_speed_accuracy.png:
          cache: false
      - reports/figures/pretrain_tnerf_time.gif:
          cache: false
      - reports/figures/pretrain_dnerf_time.gif:
          cache: false
      - reports/tables/pretrain.csv:
          cache: false
    metrics:
      - metrics/pretrain:
          cache: false

  # ------------------------------------------------------------------ the write-up
  report:
    cmd: python stages/report.py
    params:
      - data.image
      - data.image_size
      - data.static.source
      - data.static.resolution
      - data.dynamic.source
      - data.dynamic.resolution
      - data.dynamic.test_split
    deps:
      - stages/report.py
      - nerfpipe/report.py
      - reports/tables/ablation2d.csv
      - reports/tables/static.csv
      - reports/tables/pretrain.csv
    outs:
      - reports/report.md:
          cache: false
