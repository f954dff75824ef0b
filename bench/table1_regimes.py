"""Which training regime of the 2D fit brings our Table 1 closest to the report's: every regime fits the eight rows
(one seed) and is scored against the report's values in standard PSNR by the mean absolute row difference, the
Spearman rank correlation, and each of the report's ordering claims (more layers, more width, more PE frequencies,
no PE worst: does the chain hold at this seed?). ``--holdout`` fits every regime on a second image too, so a regime
is not chosen for one picture. The report says only "the picture in Fig. 1a for 40 epochs". Asserts nothing.

    python -m bench.table1_regimes [--regimes default 64px ...] [--holdout coffee] [--json bench/results/x.json]
"""
from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from bench.pipeline_time import machine_record
from nerfpipe.config.fit2d import Fit2DModelConfig, Fit2DTrainConfig
from nerfpipe.core.params import load_params, load_section, member_names
from nerfpipe.core.runtime import configure_runtime, pick_device, resolve_precision
from nerfpipe.evaluation.reference import TABLE1
from nerfpipe.fit2d.fit import fit_image
from nerfpipe.image.io import load_source_image

# name: (image, size, batch_size or 0 for the whole image per step, lr, lr_final). "default" is params.yaml's
# (data.image_size 40, ablate2d.train batch 256, lr 1e-3 -> 1e-4, 40 epochs); the others change one or two of those.
REGIMES = {
    "default": ("astronaut", 40, 256, 1e-3, 1e-4),
    "full_batch": ("astronaut", 40, 0, 1e-3, 1e-4),
    "batch64": ("astronaut", 40, 64, 1e-3, 1e-4),
    "lr3e-4": ("astronaut", 40, 256, 3e-4, 3e-5),
    "lr1e-4": ("astronaut", 40, 256, 1e-4, 1e-5),
    "batch64_lr3e-4": ("astronaut", 40, 64, 3e-4, 3e-5),
    "64px": ("astronaut", 64, 256, 1e-3, 1e-4),
    "64px_lr3e-4": ("astronaut", 64, 256, 3e-4, 3e-5),
    "96px": ("astronaut", 96, 256, 1e-3, 1e-4),
    "96px_batch512": ("astronaut", 96, 512, 1e-3, 1e-4),
    "128px_batch1024": ("astronaut", 128, 1024, 1e-3, 1e-4),
}

# the report's Table-1 claims (nerfpipe.evaluation.claims, "2d_capacity") as orderings of rows
ORDERINGS = {"layers": ("l3", "l4", "l5"), "width": ("w64", "w256", "l4"), "freqs": ("f2", "f5", "l4")}


def orderings(psnr: dict[str, float]) -> dict[str, bool]:
    """Per ordering claim, whether every step of its chain rises; ``nope_worst``: no PE is the lowest row."""
    out = {name: all(psnr[b] > psnr[a] for a, b in zip(chain, chain[1:]))
           for name, chain in ORDERINGS.items() if set(chain) <= set(psnr)}
    if "nope" in psnr:
        out["nope_worst"] = psnr["nope"] == min(psnr.values())
    return out


def spearman(a, b) -> float:
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    return float(np.corrcoef(ra, rb)[0, 1])


def run(regime: str, configs: dict, train: Fit2DTrainConfig, image: str | None = None) -> dict:
    default_image, size, batch, lr, lr_final = REGIMES[regime]
    image = image or default_image
    img = load_source_image(image, size)
    cfg = replace(train, batch_size=batch or size * size, lr=lr, lr_final=lr_final)
    rows = {}
    for name, model in configs.items():
        r = fit_image(img, model, cfg, seed=0, device=pick_device(), progress=False)
        rows[name] = {"psnr": r.psnr, "train_seconds": r.train_seconds, "steps": r.steps}
    names = [n for n in configs if n in TABLE1]
    ours = np.array([rows[n]["psnr"] for n in names])
    theirs = np.array([TABLE1[n].psnr for n in names])
    return {"regime": regime, "image": image, "size": size, "batch_size": cfg.batch_size, "lr": lr,
            "epochs": cfg.epochs, "mae_db": float(np.mean(np.abs(ours - theirs))), "spearman": spearman(ours, theirs),
            "no_pe_drop_db": rows["l4"]["psnr"] - rows["nope"]["psnr"] if {"l4", "nope"} <= set(rows) else None,
            "orderings": orderings({n: r["psnr"] for n, r in rows.items()}), "precision": train.precision,
            "seconds": sum(r["train_seconds"] for r in rows.values()), "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--regimes", nargs="+", default=list(REGIMES), choices=list(REGIMES))
    ap.add_argument("--holdout", default=None, help="a second skimage.data image every regime is fitted on")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    configure_runtime()
    params = load_params()
    configs = {n: load_section(Fit2DModelConfig, f"ablate2d.configs.{n}", params)
               for n in member_names("ablate2d.configs", params)}
    train = load_section(Fit2DTrainConfig, "ablate2d.train", params)
    train = replace(train, precision=resolve_precision(train.precision, pick_device()))
    out = []
    print(f"# {machine_record()['cpu_model']}, {train.precision}, one seed; orderings: layers / width / freqs / no PE worst "
          f"(+ holds, - fails)", flush=True)
    print(f"{'regime':<16} {'image':<10} {'px':>4} {'batch':>6} {'lr':>7} {'MAE dB':>7} {'rank r':>7} "
          f"{'orderings':>9} {'no-PE drop':>10} {'seconds':>8}   (the report: no-PE drop 7.35 dB)", flush=True)
    for regime in args.regimes:
        for image in [None] + ([args.holdout] if args.holdout else []):
            r = run(regime, configs, train, image)
            out.append(r)
            marks = "".join("+" if r["orderings"].get(k) else "-" for k in (*ORDERINGS, "nope_worst"))
            print(f"{regime:<16} {r['image']:<10} {r['size']:>4} {r['batch_size']:>6} {r['lr']:>7.0e} "
                  f"{r['mae_db']:>7.2f} {r['spearman']:>7.2f} {marks:>9} {r['no_pe_drop_db']:>10.2f} "
                  f"{r['seconds']:>8.0f}", flush=True)
            if args.json:           # after every fit, so a stopped sweep keeps what it measured
                Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
