"""Time-to-PSNR on the real data at full size (400x400): train one model for a wall-clock budget and score it on
a fixed subset of the test views at regular steps, then on every test view at the end.

    python -m bench.time_to_psnr lego                 # nerf_synthetic/lego, nerf5d, scored on its 200 test views
    python -m bench.time_to_psnr dnerf_lego tnerf     # dnerf/lego (val frames as test), T-NeRF
    python -m bench.time_to_psnr dnerf_lego dnerf     # ... D-NeRF (also dnerf_mutant, dnerf_jumpingjacks,
                                                      # dnerf_bouncingballs, on their test frames)
    python -m bench.time_to_psnr lego planes --set 'train_static.variants.planes.plane_resolutions=[64,128,256]'
                                                      # the feature-plane field, planes sized for 400 px
    [--minutes 20 | --steps N] [--probe-views 8] [--evals 20] [--resolution 400]
    [--set pretrain.models.dnerf.time_freqs=4 ...] [--out bench/results/time_to_psnr.json]
    python -m bench.time_to_psnr --table              # the results so far as a markdown table (README)

The field and training knobs are the default params.yaml's (train_static / pretrain sections), or that with the
``--set KEY=VALUE`` edits (a dotted key that params.yaml has, a YAML value; recorded in the result); the number of steps
is set so that training takes about --minutes, so the learning rate decays over the whole budget: from a probe run's
step time between steps 200 and 600 (once the occupancy grid has pruned empty space the step is 2-3x faster than at
the start), or exactly --steps where the step time keeps falling later (D-NeRF: 64 ms there, 33 ms over a whole
run). Prints minutes to 20 / 25 / 28 / 30 dB on the probe views, PSNR / SSIM on all test views at the end and seconds to
render one view, and PSNR on as many training views as probe views (fit against generalisation). Asserts nothing.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from bench.pipeline_time import machine_record
from nerfpipe.config.nerf import NeRFTrainConfig, member_run
from nerfpipe.core.params import load_params
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.loader import load_scene
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.image import metrics
from nerfpipe.nerf.model import render_views
from nerfpipe.training.trainer import StepContext, train_nerf

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("NERFPIPE_SHARED", REPO.parent / "shared")) / "datasets"
SCENES = {"lego": ("nerf_synthetic/lego", "static", "test", ("nerf5d", "planes")),
          # dnerf/lego on its val frames, like every dnerf/lego result in the README; the others on their test frames
          "dnerf_lego": ("dnerf/lego", "dynamic", "val", ("tnerf", "dnerf")),
          **{f"dnerf_{name}": (f"dnerf/{name}", "dynamic", "test", ("tnerf", "dnerf"))
             for name in ("mutant", "jumpingjacks", "bouncingballs")}}
LEVELS = (20.0, 25.0, 28.0, 30.0)


class ProbeEval:
    """Scores the model on a few test views every ``every`` steps (not training time)."""
    counts_as_training = False

    def __init__(self, test, every: int, device, precision: str, chunk: int):
        self.test, self.every, self.device, self.precision, self.chunk = test, every, device, precision, chunk
        self.curve: list[dict] = []

    def due(self, step: int) -> bool:
        return step % self.every == 0

    def __call__(self, ctx: StepContext) -> None:
        views = render_views(ctx.model, self.test, self.device, precision=self.precision, chunk=self.chunk)
        psnr = float(np.mean([metrics.psnr(p, g) for p, g in zip(views["rgb"], self.test.images)]))
        self.curve.append({"step": ctx.step, "train_seconds": ctx.train_seconds, "psnr": psnr})
        print(f"  step {ctx.step}: {ctx.train_seconds / 60:.1f} min, {psnr:.2f} dB on {len(self.test)} test views",
              flush=True)

    def state(self) -> dict:
        return {}

    def restore(self, state: dict) -> None:
        pass


class StepClock:
    """Training seconds at chosen steps of the probe run."""
    counts_as_training = False

    def __init__(self, steps: tuple[int, ...]):
        self.steps, self.seconds = set(steps), {}

    def due(self, step: int) -> bool:
        return step in self.steps

    def __call__(self, ctx: StepContext) -> None:
        self.seconds[ctx.step] = ctx.train_seconds

    def state(self) -> dict:
        return {}

    def restore(self, state: dict) -> None:
        pass


PROBE_STEPS = (200, 600)


def yaml_value(raw: str):
    """A YAML value, with 1e-3 read as the number it means (YAML 1.1 wants 1.0e-3 for a float)."""
    value = yaml.safe_load(raw)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return value


MEMBER_SECTIONS = ("train_static.variants", "pretrain.models")   # --set may add a member here (a YAML mapping)
# a group's overlay holds only the keys it changes; --set may add any key of the section it overlays
OVERLAY_BASES = {"train": "nerf.train", "defaults": "nerf.field"}


def _overlay_base(params: dict, parts: list[str]) -> dict:
    """The section that ``parts`` (a group's ``train`` / ``defaults``) overlays, or {} where it overlays none."""
    if len(parts) != 2 or parts[0] == "nerf" or parts[1] not in OVERLAY_BASES:
        return {}
    node = params
    for part in OVERLAY_BASES[parts[1]].split("."):
        node = node.get(part, {}) if isinstance(node, dict) else {}
    return node if isinstance(node, dict) else {}


def apply_overrides(params: dict, assignments: list[str]) -> dict[str, object]:
    """Edit ``params`` in place with ``KEY=VALUE`` strings (dotted keys that exist, YAML values; or a new member of a
    :data:`MEMBER_SECTIONS` section, e.g. ``pretrain.models.kplanes={field: kplanes, ...}``); returns the edits."""
    edits: dict[str, object] = {}
    for text in assignments:
        key, sep, raw = text.partition("=")
        if not sep or not key:
            raise SystemExit(f"--set {text!r}: expected KEY=VALUE, e.g. pretrain.train.lr=1e-3")
        node, parts = params, key.split(".")
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            new_member = last and ".".join(parts[:-1]) in MEMBER_SECTIONS
            base = _overlay_base(params, parts[:-1]) if last else {}
            if not isinstance(node, dict) or (part not in node and not new_member and part not in base):
                where = ".".join(parts[:depth]) or "params.yaml"
                known = ", ".join(sorted(set(node) | set(base))) if isinstance(node, dict) else \
                    "no keys (not a mapping)"
                raise SystemExit(f"--set {key}: {where} has no key {part!r}; it has {known}")
            if depth < len(parts) - 1:
                node = node[part]
        node[parts[-1]] = edits[key] = yaml_value(raw)
    return edits


def spread(count: int, n: int) -> list[int]:
    """``n`` indices spread evenly over ``range(count)`` (all of them where ``count <= n``)."""
    return list(range(0, count, max(count // n, 1)))[:n]


def minutes_to(curve: list[dict], level: float) -> float:
    for point in curve:
        if point["psnr"] >= level:
            return point["train_seconds"] / 60
    return math.nan


def merge_result(rows: list[dict], result: dict) -> list[dict]:
    """``rows`` with ``result`` appended, replacing an earlier run of the same scene, model, edits and seed."""
    def key(r: dict) -> tuple:
        return r["scene"], r["model"], r.get("overrides", {}), r.get("seed", 0)
    return [r for r in rows if key(r) != key(result)] + [result]


def machine_label(r: dict) -> str:
    """'AMX, bf16' / 'AVX2, fp32' from a result's machine record; results from before the record say so."""
    if "cpu_flags" not in r:
        return "not recorded"
    flags = set(r["cpu_flags"])
    kind = next((name for name, has in (("AMX", any(f.startswith("amx") for f in flags)),
                                        ("AVX-512", "avx512f" in flags), ("AVX2", "avx2" in flags)) if has), "CPU")
    return f"{kind}, {r['precision_auto']}"


def markdown_table(rows: list[dict]) -> str:
    def minutes(v: float) -> str:
        return "not reached" if math.isnan(v) else f"{v:.1f}"
    lines = ["| scene, model | steps (ms/step) | min to " + " / ".join(f"{v:g}" for v in LEVELS) + " dB | PSNR / SSIM at the end (minutes) "
             "| test views | s per view | peak RSS | CPU, precision |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        reach = " / ".join(minutes(r.get(f"minutes_to_{int(level)}db", math.nan)) for level in LEVELS)
        edits = ", ".join(f"{k.rsplit('.', 1)[-1]} {format(v, 'g') if isinstance(v, float) else v}"
                          for k, v in r.get("overrides", {}).items())
        edits = ", ".join(filter(None, [edits, f"seed {r['seed']}" if r.get("seed", 0) else ""]))
        name = f"{r['scene']} {r['model']}" + (f" ({edits})" if edits else "")
        lines.append(f"| {name} | {r['steps']} ({r['ms_per_step']:.1f}) | {reach} | "
                     f"{r['psnr']:.2f} / {r['ssim']:.3f} ({r['train_minutes']:.1f}) | {r['test_views']} | "
                     f"{r['render_seconds_per_view']:.2f} | {r['peak_rss_mb'] / 1024:.1f} GB | {machine_label(r)} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", nargs="?", choices=list(SCENES))
    ap.add_argument("model", nargs="?", help="a member of the scene's training stage (default: its first)")
    ap.add_argument("--minutes", type=float, default=20.0)
    ap.add_argument("--steps", type=int, default=None,
                    help="train this many steps instead of the probe's estimate for --minutes (no probe run)")
    ap.add_argument("--resolution", type=int, default=400)
    ap.add_argument("--probe-views", type=int, default=8)
    ap.add_argument("--evals", type=int, default=20, help="probe evaluations over the budget")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="edit a params.yaml key for this run only (repeatable), e.g. pretrain.train.lr=1e-3")
    ap.add_argument("--out", default=str(REPO / "bench/results/time_to_psnr.json"))
    ap.add_argument("--table", action="store_true", help="print the results in --out as a markdown table and stop")
    args = ap.parse_args()
    if args.table:
        print(markdown_table(json.loads(Path(args.out).read_text())))
        return
    if args.scene is None:
        ap.error("a scene is required (or --table)")
    folder, group, test_split, models = SCENES[args.scene]
    model_name = args.model or models[0]
    params = load_params(REPO / "params.yaml")
    overrides = apply_overrides(params, args.set)
    member = member_run(params, group, model_name)
    root = SHARED / folder
    dynamic = member.field.dynamic
    load = dict(resolution=args.resolution, white_background=True, require_time=dynamic, load_masks=False)
    train = load_scene(root, "train", **load)
    val = load_scene(root, "val", max_frames=member.train.eval_views, **load)
    test = load_scene(root, "test", test_split=test_split, **load)
    probe = load_scene(root, "test", test_split=test_split, indices=spread(len(test), args.probe_views), **load)
    # as many training frames: their score against the test views' separates fitting the training images from
    # generalising to new views (and, for the dynamic scene, to new times)
    train_probe = load_scene(root, "train", indices=spread(len(train), args.probe_views), **load)
    device = pick_device()

    with tempfile.TemporaryDirectory() as work:
        if args.steps is None:
            short = dataclasses.replace(member.train, steps=PROBE_STEPS[1], eval_every=10 ** 9,
                                        checkpoint_every=10 ** 9)
            clock = StepClock(PROBE_STEPS)
            train_nerf(member.field, short, train, val, Path(work) / "probe", seed=args.seed, device=device,
                       hooks=(clock,), progress=False)
            ms = 1e3 * (clock.seconds[PROBE_STEPS[1]] - clock.seconds[PROBE_STEPS[0]]) / (PROBE_STEPS[1] -
                                                                                          PROBE_STEPS[0])
            steps = int(args.minutes * 60e3 / ms)
            print(f"{args.scene} {model_name}: {ms:.1f} ms/step in the probe (steps {PROBE_STEPS[0]}-"
                  f"{PROBE_STEPS[1]}) -> {steps} steps for {args.minutes:g} min", flush=True)
        else:
            steps = args.steps
            print(f"{args.scene} {model_name}: {steps} steps (--steps)", flush=True)
        every = max(steps // args.evals, 1)
        cfg: NeRFTrainConfig = dataclasses.replace(member.train, steps=steps, eval_every=steps,
                                                   checkpoint_every=steps)
        hook = ProbeEval(probe, every, device, cfg.precision, cfg.chunk)
        summary = train_nerf(member.field, cfg, train, val, Path(work) / "run", seed=args.seed, device=device,
                             hooks=(hook,), progress=False)
        t0 = time.perf_counter()
        scores, _ = evaluate_run(Path(work) / "run", test, device, precision=cfg.precision, chunk=cfg.chunk)
        eval_seconds = time.perf_counter() - t0
        train_scores, _ = evaluate_run(Path(work) / "run", train_probe, device, precision=cfg.precision,
                                       chunk=cfg.chunk)
    result = {"scene": args.scene, "model": model_name, "overrides": overrides, "seed": args.seed,
              "mkl_cbwr": os.environ.get("MKL_CBWR"), "resolution": args.resolution, "steps": steps,
              "ms_per_step": summary.ms_per_step, "train_minutes": summary.train_seconds / 60,
              "test_views": len(test), "psnr": scores["psnr"], "ssim": scores["ssim"],
              "render_seconds_per_view": scores["render_seconds_per_view"], "eval_seconds": eval_seconds,
              "train_views_psnr": train_scores["psnr"], "train_views": len(train_probe),
              "samples_per_ray": summary.samples_per_ray, "params": scores["params"],
              "peak_rss_mb": summary.peak_rss_mb, "probe_views": len(probe), "curve": hook.curve,
              **{f"minutes_to_{int(level)}db": minutes_to(hook.curve, level) for level in LEVELS},
              **machine_record()}
    print(json.dumps({k: v for k, v in result.items() if k != "curve"}, indent=1))
    out = Path(args.out)
    rows = json.loads(out.read_text()) if out.is_file() else []
    rows = merge_result(rows, result)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
