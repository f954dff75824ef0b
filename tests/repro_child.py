"""Child process of tests/test_reproducibility.py: trains a small field on a scene with NERFPIPE_THREADS threads
and prints the thread count and a digest of the trained weights (raw bytes)."""
import hashlib
import sys

import torch

import nerfpipe  # noqa: F401  (pins MKL's code path before torch loads)
from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig
from nerfpipe.core.runtime import configure_runtime
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model
from nerfpipe.training.trainer import train_nerf

if __name__ == "__main__":
    scene, out, field, precision = sys.argv[1:5]
    threads = configure_runtime()["threads"]
    train, val = load_scene(scene, "train"), load_scene(scene, "val")
    knobs = dict(depth=2, width=64, skips=(), n_coarse=24, n_fine=0)
    if field == "dnerf":
        knobs.update(deform_depth=2, deform_width=32, deform_skips=(), time_freqs=4, deform_xyz_freqs=6)
    cfg = NeRFTrainConfig(steps=30, batch_rays=256, precision=precision, eval_every=1000, checkpoint_every=1000,
                          log_every=10)
    train_nerf(FieldConfig(field=field, **knobs), cfg, train, val, out, seed=0, device=torch.device("cpu"),
               progress=False)
    model, _ = load_model(out, torch.device("cpu"))
    weights = torch.cat([p.detach().flatten() for p in model.parameters()])
    torch.save(weights, f"{out}/weights.pt")
    print(threads, hashlib.sha256(weights.numpy().tobytes()).hexdigest())
