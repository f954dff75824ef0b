# The lego profile: the root pipeline's stages (profiles/lego/dvc.yaml is generated from ../../dvc.yaml) on the
# report's own data, the NeRF synthetic lego and D-NeRF lego at 400 x 400, read in place from ../shared/datasets.
# Only values differ from ../../params.yaml; every key is the same (check_params names a missing or extra one).
# Sized to run in one sitting: `make repro-lego` (docs/results/lego-profile.md has the stage times and the sizing).

data:
  image: astronaut          # a skimage.data name (astronaut, camera, coffee, ...) or an image path
  image_size: 40            # the 2D fit's image is resized to image_size x image_size
  static:
    source: ../../../shared/datasets/nerf_synthetic/lego   # relative to this folder; read in place
    resolution: 400         # the datasets' half resolution (the seed's lego is 800 px)
    n_train: 100            # n_* / seed / supersample: procedural rendering only
    n_val: 8
    n_test: 8
    seed: 0
    supersample: 2
    test_split: test        # read by the evaluation only
    white_background: true
    camera_radius: 4.0      # procedural: cameras on a sphere of this radius around the scene (Blender's 4.03)
    arm: thin               # procedural: thin (a 9 cm boom, a small shovel) or bucket (lego-sized)
  dynamic:
    source: ../../../shared/datasets/dnerf/lego
    resolution: 400
    n_train: 100
    n_val: 8
    n_test: 10
    seed: 1
    supersample: 2
    test_split: val         # D-NeRF lego's test split is misaligned with its training sequence: its 11 val frames
    white_background: true
    camera_radius: 4.0      # 3.2 (closer, bigger in the frame): tnerf -1.9 dB whole frame, -0.2 moving
    arm: bucket             # thin: the moving part is 2-4 px wide and no model reconstructs it (7 dB moving pixels)
    motion: ramp            # sine: the arm swings up and back `cycles` times; ramp: raised steadily over the frames
    amplitude_deg: 40.0     # dnerf seed 1, 4000 steps: 40 deg 17.8 dB moving pixels, 30 deg 17.4
    cycles: 1.0

ablate2d:
  seeds: [0]                # the 2D fit is not on lego: the default profile fits it twice; once here
  train:                    # shared by every config: editing these reruns all of them
    epochs: 40              # the report's 40 epochs over the image's pixels
    batch_size: 256
    lr: 1.0e-3
    lr_final: 1.0e-4
    precision: auto         # auto: bf16 where matmuls run natively in it (AMX, avx512_bf16, CUDA), else fp32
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

nerf:                       # shared by both NeRF training groups (train_static, pretrain, and the stages that train
                            # their members: capacity, stability); a group's own `train` / `defaults` keys win
  train:
    batch_rays: 512
    lr: 4.0e-3              # with occupancy sampling on lego (100 px, 600 steps): 1e-3 19.35, 2e-3 20.45, 4e-3 21.10 dB test
    lr_final: 4.0e-4
    precision: auto         # auto | fp32 | bf16 (autocast for the field MLPs; encodings and compositing stay fp32)
    log_every: 25
    eval_views: 2
    chunk: 8192
    background: scene       # scene | random: each training ray on a random colour (its target recomposited from the
                            # alpha), so a mostly-white scene cannot settle into white fog (dnerf/jumpingjacks)
    one_time_per_batch: false   # true: every batch from one frame, as the official D-NeRF code does (dynamic only)
    time_curriculum: 0      # dynamic only: for this many steps draw from the first step/time_curriculum of the frames
    grid_update_every: 32   # occupancy: re-estimate the grid every 32 steps (16k rays between updates)
    collapse_opacity: 0.01  # mean held-out opacity below this: collapsed (renders the background only)
    stop_collapsed_after: 2 # stop after 2 collapsed evaluations in a row: a collapsed field fills the occupancy grid
                            # and costs 5x a step (static nerf5d_nope seed 1: 96 samples per ray, 292 s for 2500 steps)
  field:                    # every member starts from these. The report's exact 5D NeRF: depth 8, width 256, skips [4],
                            # point_sampler hierarchical, n_coarse 64, n_fine 128, fine_network true (README)
    depth: 4
    width: 96               # 128 (relu): the same PSNR within a seed's spread at 2x the fp32 step (AVX2 kernels)
    skips: []               # the input joins the output of these layers (NeRF: [4] in its 8-layer trunk)
    xyz_freqs: 10           # PE(x) frequencies (nerf5d_nope ignores them)
    dir_freqs: 4            # PE(d) frequencies (nerf3d and nerf5d_nope ignore them)
    sigma_activation: softplus  # NeRF's relu let 4 of 9 width-96 runs (and nerf5d_nope seed 1 at 128) die to an empty
                            # scene by step 500: relu(sigma) < 0 everywhere has no gradient (docs/results/budget.md)
    point_sampler: occupancy
    n_coarse: 96            # occupancy: stratified samples over the ray's chord through the scene box
    n_fine: 0
    fine_network: false
    stratified: linspace    # hierarchical: nerf-pytorch's bins (linspace, half-width ends) or equal bins
    scene_bound: 1.5        # occupancy: the box [-1.5, 1.5]^3 holds the Blender, D-NeRF and procedural scenes
    grid_resolution: 64
    grid_threshold: 0.01
    grid_decay: 0.8
    grid_update_fraction: 1.0   # share of cells re-estimated per update (the static group: 1/4)
    lr_scale: 1.0           # this member's learning rate: train.lr (and lr_final) times this

train_static:
  seeds: [0, 1]             # the issue's minimum: 2 training seeds (the seed report trained one)
  train:                    # over nerf.train
    steps: 1000             # the seed: 140k; here sized to the profile's budget
    eval_every: 250         # and a collapsed run stops at step 500 (nerf.train.stop_collapsed_after)
    checkpoint_every: 500
  defaults:                 # over nerf.field; a variant's own keys win
    field: nerf5d
    grid_update_fraction: 0.25  # re-estimate 1/4 of the cells + the occupied ones per update (static: 16 % faster, -0.06 dB)
  variants:
    nerf5d:      {field: nerf5d}
    nerf3d:      {field: nerf3d}
    nerf5d_nope: {field: nerf5d_nope}
    # beyond the report: K-Planes-style feature planes (xy, xz, yz at 3 scales) and small MLPs instead of PE + trunk.
    # 100 px, seed 0, val PSNR: planes 8/16/32 18.08 dB (76k params), 16/32/64 19.18 (269k), 32/64/128 19.16 (1.04M);
    # lr_scale 1 (lr 4e-3) 16.80 dB; nerf5d 17.50 dB. lego at 400 px wants 64/128/256 (README, Speed)
    planes: {field: planes, plane_resolutions: [64, 128, 256], plane_channels: 16, depth: 2, width: 64, skips: [],
             lr_scale: 2.5}
    # the report's point sampling on the same field: stratified 32 + hierarchical 32 through one network
    # the report's hierarchical sampling (64 + 128 samples there): one line away; here it costs 3x a default member
    # nerf5d_hier: {field: nerf5d, point_sampler: hierarchical, n_coarse: 16, n_fine: 16}

eval_static:
  precision: auto
  chunk: 8192
  max_views: 50             # 50 of the 200 test views, spread over the circle (all 200: bench.time_to_psnr)
  gif_frames: 12
  gif_resolution: 100
  perceptual: [detail]      # MS-SSIM 2.9 s and VIF 4.4 s per 400 px view (bench/results/metric_speed.json)
  crop: 48                  # *_moving metrics: a 48 px square around the moving pixels (dynamic scenes)

pretrain:
  seeds: [0, 1]             # the T-NeRF / D-NeRF comparison; fine-tuning continues finetune.start_seeds
  train:                    # over nerf.train (the report pretrained both "to 50k" steps)
    steps: 1000             # P: the seed's 50k; the fine-tuning runs to 4.0 P dominate the profile's cost
    background: random      # the README's dynamic recipes on real scenes (white fog otherwise)
    eval_every: 500
    checkpoint_every: 500
  defaults: {}              # over nerf.field. The grid is estimated at random times, so it covers the whole motion, and
                            # every cell every update (1/4 cost 0.3-0.4 dB on the moving scene, bench/levers.py)
  models:
    # the README's recipes on the 400 px D-NeRF scenes (docs/results/spacetime-fields.md)
    tnerf: {field: tnerf, time_freqs: 6, width: 128, sigma_activation: relu}
    dnerf: {field: dnerf, time_freqs: 4, deform_depth: 4, deform_width: 64, deform_skips: [], deform_xyz_freqs: 10,
            deform_l1: 0.0, deform_head_init: zero, width: 128, lr_scale: 0.25}
    # (lr_scale 1.0: 19.38 / 19.08 dB against 18.66 / 18.26, but its delta mask leaves the shovel for the tracks and
    # the base plate; docs/results/lego-profile.md)
    # (n_coarse 192, the README's recipe: 20.5-20.8 dB at 1900 steps against 20.4 at 96, for 1.2x the step and 1.8x
    # the render; docs/PERFORMANCE.md)
    kplanes: {field: kplanes, plane_resolutions: [64, 128, 256], plane_channels: 16, time_resolution: 13, depth: 2,
              width: 64, skips: [], tv_weight: 1.0e-4, time_smooth_weight: 0.1, time_l1_weight: 1.0e-4,
              lr_scale: 2.5}
    # beyond the report: the deformation head starts at dx = 0 (a static NeRF) instead of torch's random init, and
    # PE(t) has 4 frequencies (10 can change faster than the frames are spaced); bench/dnerf_sweep.py, README Results
    # (not in the default budget: on the bucket scene, 3000 steps, seed 0, 17.1 dB moving pixels against dnerf's 17.5)
    # dnerf_zero_t4: {field: dnerf, time_freqs: 4, deform_depth: 4, deform_width: 64, deform_skips: [],
    #                 deform_xyz_freqs: 10, deform_l1: 0.0, deform_head_init: zero}
    # beyond the report: space-time feature planes (docs/results/spacetime-fields.md). On this scene both reconstruct
    # the moving part ~2 dB better than tnerf / dnerf (20.1-20.7 dB, seeds 0 / 1) in 1.2-1.4x their time; neither
    # sampler helps them (bench/fast_samplers.py). Right-sized here: kplanes plane_resolutions [8, 16, 32]
    # kplanes: {field: kplanes, plane_resolutions: [16, 32, 64], plane_channels: 16, time_resolution: 25, depth: 2,
    #           width: 64, skips: [], tv_weight: 1.0e-4, time_smooth_weight: 1.0e-3, time_l1_weight: 1.0e-4,
    #           lr_scale: 2.5}
    # On the 400 px D-NeRF scenes: plane_resolutions [64, 128, 256], time_resolution 13, time_smooth_weight 0.1, with
    # pretrain.train.background: random (on scene, jumpingjacks' white fog never clears; spacetime-fields.md)
    # planes_deform: {field: planes_deform, plane_resolutions: [16, 32, 64], plane_channels: 16, time_resolution: 25,
    #                 deform_plane_resolutions: [16, 32], deform_depth: 1, deform_width: 64, depth: 2, width: 64,
    #                 skips: [], tv_weight: 1.0e-4, time_smooth_weight: 1.0e-3, time_l1_weight: 1.0e-4, lr_scale: 2.5}

eval_pretrain:
  precision: auto
  chunk: 8192
  max_views: 0              # all 11 val frames
  gif_frames: 12
  gif_resolution: 100
  perceptual: [detail]
  crop: 128

weightmaps:                 # report Secs. 5-6: what guides the fine-tuning samplers (one map per pretrained seed)
  mse:
    model: dnerf            # the pretrained model whose errors on the training frames give the map
    patch: 10               # MSE per 10 x 10 block (edge blocks kept)
    exponent: 0.4           # a block N times worse is drawn N^0.4 times as often
    precision: auto
    chunk: 8192
  delta:
    model: dnerf            # a pretrained D-NeRF: its deformation dx marks the moving region
    mask: occupancy_above_floor   # the best of `variants` by IoU over both pretrained seeds' models: 0.680 / 0.624
                            # (occupancy 0.681 / 0.592, colour 0.257 / 0.250, report 0.077 / 0.029; bench/mask_seeds.py)
    variants: [report, render, occupancy_above_floor]   # 50 frames of 400 x 400 rays: the occupancy family costs
                            # ~80 us a ray at 16 x 6 points; real data have no true motion to score them against
    n_samples: 8            # equally spaced points per ray (over the scene box); 64 costs 8x the time
    occupancy_times: 4      # the occupancy change compares each point with itself at 4 times evenly spaced over [0, 1]
    colour_model: tnerf     # the colour-variance mask's model (any pretrained model)
    colour_times: 6         # times evenly spaced over [0, 1] at which it renders every training ray (8: 1.3x the time)
    threshold: {method: otsu, value: 0.0}   # otsu | quantile (value in (0, 1)) | absolute (value >= 0)
    precision: auto         # bf16 only where native: emulated bf16 took 83 s a map on 2 AVX2 cores, fp32 13-18 s
    chunk: 4096
    resolution: 200         # the maps at 200 px, each value standing for a 2 x 2 block (occupancy map 350 s at 400)

finetune:                   # continue each pretrained model with a pixel sampler (same start, rays, steps, frames)
  start_seeds: [0]          # the pretrained runs (pretrain.seeds) the runs continue, each guided by its own weight
                            # maps: the comparisons sample the pretraining too (from one start, 5 seeds, a verdict
                            # held in bf16 and not in fp32: docs/results/cross-cpu.md)
  seeds: [0, 1, 2]          # each start's runs' own seeds (pixel draws, point jitter); a comparison pairs by start
                            # and seed: 2 x 3 = 6 pairs
  eval_at: [2.0, 2.8, 3.8, 4.0]   # the report's: 100k / 140k / 190k of a 50k pretraining, and the delta run's 200k
  train:
    batch_rays: 512
    lr: 4.0e-4              # where pretraining ended, decaying to lr_final at the last evaluation
    lr_final: 1.0e-4
    precision: auto
    log_every: 25
    checkpoint_every: 500
    chunk: 8192
    grid_update_every: 32
  uniform: {models: [dnerf, tnerf]}    # the baseline of both comparisons
  mse: {models: [dnerf], uniform_fraction: 0.0, refresh_every: 0}   # Sec. 5 on D-NeRF
  delta: {models: [tnerf], mix: 0.5, uniform_fraction: 0.0}         # Sec. 6 on T-NeRF

eval_finetune:              # scores the model each fine-tuning run kept at every step of finetune.eval_at
  precision: auto
  chunk: 8192
  max_views: 4              # 4 of the 11 val frames, spread (t = 0, 0.3, 0.7, 1): 12 runs x 4 steps x 4 frames
  frame: 0                  # the test frame of the figures
  crop: 160                 # side of the crop (px) and of the square that stands in for the moving part
  perceptual: [detail]
  region: [0.38, 0.30]      # the shovel: a 160 px square at (152, 120) holds it on all four frames

stability:                  # where methods fail: short runs with the learning rate (and its final value) scaled
  steps: 100
  seed: 0
  lr_scales: [1, 32]
  static: [nerf5d_nope]   # members of train_static.variants
  dynamic: [dnerf]                # members of pretrain.models
  stall_db: 1.0             # less than this above the background's PSNR: stalled
  eval_resolution: 100      # a probe's field is still dense: 2 views at 400 px cost 67 s, at 100 px 16x less

capacity:                   # right-sizing: every candidate trains `steps` steps on its scene and is scored on the
                            # validation views (never the test views); the choice is the one with the fewest
                            # parameters within tolerance_db of the best.
                            # A training member `{model: auto}` trains that choice (runs/capacity/members/).
  steps: 200
  seed: 0
  tolerance_db: 0.5
  val_views: 10             # of the 100 val views (lego) and 11 val frames (dnerf/lego), spread over the split
  static:
    member: nerf5d          # the member of train_static.variants whose keys the candidates override
    candidates:             # each scored on capacity.val_views views at 400 px (2.6 s a view after 200 steps)
      tiny:     {depth: 2, width: 64, xyz_freqs: 6}
      default:  {}
  dynamic:
    member: tnerf           # a member of pretrain.models
    candidates:
      tiny:     {depth: 2, width: 64, xyz_freqs: 6}
      default:  {}

report:                     # presentation only: editing these reruns only the report stage
  dpi: 110
  figure_width: 9.0
  psnr_levels: [15, 18, 20, 22]   # time-to-PSNR table (dB)
  moving_floor_db: 15.0     # a moving-part claim is judged only where the uniform baseline's moving PSNR reaches this
