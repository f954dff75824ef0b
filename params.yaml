# nerfpipe parameters: one section per stage (example-get-started style).
# Each stage in dvc.yaml depends only on the keys it reads, so editing a knob reruns just its dependents.

data:
  image: astronaut          # a skimage.data name (astronaut, camera, coffee, ...) or an image path
  image_size: 128           # the 2D fit's image is resized to image_size x image_size
  static:
    source: procedural      # or ../shared/datasets/nerf_synthetic/lego (read in place, loaded at `resolution`)
    resolution: 100
    n_train: 100
    n_val: 8
    n_test: 8
    seed: 0
    supersample: 2
    test_split: test
    white_background: true
  dynamic:
    source: procedural      # or ../shared/datasets/dnerf/lego with test_split: val
    resolution: 100
    n_train: 100
    n_val: 8
    n_test: 10
    seed: 1
    supersample: 2
    test_split: test
    white_background: true

ablate2d:
  train:                    # shared by every config: editing these reruns all of them
    epochs: 40              # the report's 40 epochs over the image's pixels
    batch_size: 1024
    lr: 1.0e-3
    lr_final: 1.0e-4
    precision: bf16         # bf16 autocast for the matmuls (about 3x faster on AMX CPUs); fp32 for exact math
    seed: 0
    log_every: 16
  configs:                  # the report's Table 1 rows: hidden layers x width, PE frequencies, PE on/off
    l3:   {layers: 3, width: 1024, freqs: 10, pe: true}
    l4:   {layers: 4, width: 1024, freqs: 10, pe: true}
    l5:   {layers: 5, width: 1024, freqs: 10, pe: true}
    w64:  {layers: 4, width: 64, freqs: 10, pe: true}
    w256: {layers: 4, width: 256, freqs: 10, pe: true}
    f2:   {layers: 4, width: 1024, freqs: 2, pe: true}
    f5:   {layers: 4, width: 1024, freqs: 5, pe: true}
    nope: {layers: 4, width: 1024, freqs: 10, pe: false}

train_static:
  train:                    # shared by the variants
    steps: 1000
    batch_rays: 1024
    lr: 4.0e-3              # with occupancy sampling on lego (100 px, 600 steps): 1e-3 19.35, 2e-3 20.45, 4e-3 21.10 dB test
    lr_final: 4.0e-4
    precision: bf16         # bf16 autocast for the field MLPs; encodings and compositing stay fp32
    seed: 0
    log_every: 25
    eval_every: 250
    eval_views: 2
    checkpoint_every: 250
    chunk: 8192
    grid_update_every: 16   # sampler occupancy: re-estimate the occupancy grid every 16 steps
  variants:                 # CPU defaults; the report's exact 5D NeRF: depth 8, width 256, skips [4], sampler
                            # hierarchical, n_coarse 64, n_fine 128, fine_network true (see README)
    nerf5d:      {field: nerf5d,      depth: 4, width: 128, skips: [], xyz_freqs: 10, dir_freqs: 4, sampler: occupancy, n_coarse: 96, n_fine: 0}
    nerf3d:      {field: nerf3d,      depth: 4, width: 128, skips: [], xyz_freqs: 10, sampler: occupancy, n_coarse: 96, n_fine: 0}
    nerf5d_nope: {field: nerf5d_nope, depth: 4, width: 128, skips: [], sampler: occupancy, n_coarse: 96, n_fine: 0}
    # the report's sampler on the same field: stratified 32 + hierarchical 32 through one network
    nerf5d_hier: {field: nerf5d,      depth: 4, width: 128, skips: [], xyz_freqs: 10, dir_freqs: 4, sampler: hierarchical, n_coarse: 32, n_fine: 32}

eval_static:
  chunk: 8192
  max_views: 0              # 0 = every test view
  gif_frames: 24
  gif_resolution: 100

pretrain:
  train:                    # shared by T-NeRF and D-NeRF (the report pretrained both "to 50k" steps)
    steps: 1500
    batch_rays: 1024
    lr: 4.0e-3
    lr_final: 4.0e-4
    precision: bf16
    seed: 0
    log_every: 25
    eval_every: 300
    eval_views: 2
    checkpoint_every: 300
    chunk: 8192
    grid_update_every: 16
    one_time_per_batch: false   # true: every batch from one frame, as the official D-NeRF code does
  models:                   # the occupancy grid is estimated at random times, so it covers the whole motion
    tnerf: {field: tnerf, depth: 4, width: 128, skips: [], xyz_freqs: 10, dir_freqs: 4, time_freqs: 6,
            sampler: occupancy, n_coarse: 96, n_fine: 0}
    dnerf: {field: dnerf, depth: 4, width: 128, skips: [], xyz_freqs: 10, dir_freqs: 4, time_freqs: 10,
            deform_depth: 4, deform_width: 64, sampler: occupancy, n_coarse: 96, n_fine: 0}

eval_pretrain:
  chunk: 8192
  max_views: 0
  gif_frames: 24
  gif_resolution: 100
