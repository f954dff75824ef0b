"""The default pipeline's wall time, stage by stage: runs ``dvc repro`` (by default ``--force``, so every stage runs)
and times each stage from the moment DVC starts it to the moment it starts the next one (or finishes).

    python -m bench.pipeline_time [--no-force] [--profile profiles/lego] [--out bench/results/pipeline_time.json]

Prints a table by stage family (``train_static@nerf5d-0`` counts under ``train_static``) and writes every stage's
seconds to --out, with the date, the git revision it ran (``-dirty`` where the tree had edits) and the machine
they come from (CPU model, its matmul flags, what ``precision: auto`` picks there). Stages DVC skipped or
restored from the run-cache are listed as such with their seconds; ``<out>.partial.json`` holds the finished
stages while it runs (kept if it stops). It runs in this checkout and updates its
outputs and dvc.lock like any ``dvc repro``. Asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RUNNING = re.compile(r"^Running stage '([^']+)'")
SKIPPED = re.compile(r"^Stage '([^']+)' didn't change, skipping")
RESTORED = re.compile(r"^Stage '([^']+)' is cached - skipping run, checking out outputs")


def family(stage: str) -> str:
    return stage.split("@", 1)[0]


def machine_record(cpuinfo: str | Path = "/proc/cpuinfo") -> dict:
    """What a stage's time depends on: the CPU model, its matmul-relevant flags and what ``precision: auto`` picks."""
    from nerfpipe.core.runtime import FAST_BF16_CPU_FLAGS, cpu_flags, pick_device, resolve_precision
    model = ""
    try:
        model = next((line.split(":", 1)[1].strip() for line in Path(cpuinfo).read_text().splitlines()
                      if line.startswith("model name")), "")
    except OSError:
        pass
    flags = cpu_flags(cpuinfo)
    return {"cpu_model": model or platform.processor() or platform.machine(),
            "cpu_flags": sorted(flags & {*FAST_BF16_CPU_FLAGS, "avx512f", "avx2"}),
            "precision_auto": resolve_precision("auto", pick_device(), flags),
            "aten_cpu_capability": os.environ.get("ATEN_CPU_CAPABILITY", "")}


def precision_record(params_file: Path, auto: str) -> str:
    """The precision the run's stages train and score in: what ``auto`` picks where every ``precision`` key of
    ``params_file`` is ``auto``, the one value they all set otherwise (``mixed: ...`` where they differ)."""
    import yaml
    values: set[str] = set()

    def walk(node) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                if key == "precision" and isinstance(value, str):
                    values.add(value)
                else:
                    walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)
    walk(yaml.safe_load(params_file.read_text()))
    picked = {auto if v == "auto" else v for v in values}
    return picked.pop() if len(picked) == 1 else "mixed: " + ", ".join(sorted(picked))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-force", action="store_true", help="only the stages that are stale (plain `dvc repro`)")
    ap.add_argument("--out", default=str(REPO / "bench/results/pipeline_time.json"))
    ap.add_argument("--profile", default="", help="a profile's folder (e.g. profiles/lego): run its pipeline there")
    args = ap.parse_args()
    where = REPO / args.profile
    path = str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", "")   # the stages' `python` too
    dvc = shutil.which("dvc", path=path)
    if dvc is None:
        sys.exit("bench.pipeline_time: no `dvc` next to this Python or on PATH (run `make setup` first)")
    cmd = [dvc, "repro"] + ([] if args.no_force else ["--force"])
    revision = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=REPO, capture_output=True,
                              text=True).stdout.strip() or None              # before the run dirties dvc.lock
    env = dict(os.environ, PATH=path, DVC_NO_ANALYTICS="1", PYTHONUNBUFFERED="1")
    stages: list[dict] = []
    current: dict | None = None
    machine = machine_record()
    machine["precision"] = precision_record(where / "params.yaml", machine["precision_auto"])
    partial = Path(args.out).with_suffix(".partial.json")    # the stages finished so far, should the run stop
    partial.parent.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=where, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            bufsize=1)
    assert proc.stdout is not None
    for line in proc.stdout:
        sys.stdout.write(line)
        now = time.perf_counter() - t_start
        for pattern, how in ((RUNNING, "ran"), (SKIPPED, "unchanged"), (RESTORED, "run-cache")):
            m = pattern.match(line.strip())
            if m:
                if current is not None:
                    current["seconds"] = now - current["start"]
                    partial.write_text(json.dumps({"command": " ".join(cmd[1:]), "revision": revision,
                                                   **machine, "stages": stages[:-1] + [current]}, indent=1))
                current = {"stage": m.group(1), "how": how, "start": now}
                stages.append(current)
    rc = proc.wait()
    total = time.perf_counter() - t_start
    if current is not None:
        current["seconds"] = total - current["start"]
    by_family: dict[str, dict] = defaultdict(lambda: {"stages": 0, "ran": 0, "seconds": 0.0})
    for s in stages:
        f = by_family[family(s["stage"])]
        f["stages"] += 1
        f["ran"] += s["how"] == "ran"
        f["seconds"] += s["seconds"]
    print(f"\n`{' '.join(cmd[1:])}`: {total:.0f} s ({total / 60:.1f} min), exit code {rc}")
    print("| stage | stages (ran) | seconds | share |\n|---|---|---|---|")
    for name, f in by_family.items():
        print(f"| {name} | {f['stages']} ({f['ran']}) | {f['seconds']:.0f} | {100 * f['seconds'] / total:.0f} % |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"command": " ".join(cmd[1:]), "profile": args.profile or None, "exit_code": rc, "total_seconds": total,
                               "date": time.strftime("%Y-%m-%d", time.gmtime()), "revision": revision,
                               "cpu_count": os.cpu_count(), "machine": platform.processor() or platform.machine(),
                               **machine, "families": by_family, "stages": stages}, indent=1))
    partial.unlink(missing_ok=True)
    sys.exit(rc)


if __name__ == "__main__":
    main()
