"""Named experiment sweeps (``sweeps.yaml``) as DVC experiments: every combination of a sweep's ``-S`` overrides
is checked against params.yaml's rules, queued with ``dvc exp run --queue``, run with ``dvc exp run --run-all -j N``,
and its metrics tabulated from ``dvc exp show --json`` into ``reports/tables/sweep_<name>.csv``.

    python -m nerfpipe.pipeline.sweeps <name> [--jobs N]      # or: make sweep NAME=<name> JOBS=N
    python -m nerfpipe.pipeline.sweeps <name> --collect-only  # tabulate experiments already run
"""
from __future__ import annotations

import argparse
import copy
import itertools
import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import pandas as pd
import yaml

from nerfpipe.config.pipeline import check_all
from nerfpipe.core.errors import UserError
from nerfpipe.core.params import ConfigError, load_params
from nerfpipe.pipeline import paths

SWEEPS_FILE = Path("sweeps.yaml")


@dataclass(frozen=True)
class Sweep:
    name: str
    target: str
    overrides: tuple[tuple[str, tuple[str, ...]], ...]     # (dotted key, its values)

    def combinations(self) -> list[dict[str, str]]:
        keys = [k for k, _ in self.overrides]
        return [dict(zip(keys, values)) for values in itertools.product(*(v for _, v in self.overrides))]


def load_sweep(name: str, path: Path = SWEEPS_FILE) -> Sweep:
    sweeps = yaml.safe_load(path.read_text()) or {}
    if name not in sweeps:
        raise UserError(f"{path}: no sweep named {name!r}; defined: {', '.join(sweeps)}")
    node = sweeps[name]
    if not isinstance(node, Mapping) or set(node) - {"target", "set"} or not node.get("set"):
        raise UserError(f"{path}: {name}: expected keys `target` (a dvc.yaml stage) and `set` (a list of "
                        f"'key=value1,value2' overrides)")
    overrides = []
    for item in node["set"]:
        key, sep, values = str(item).partition("=")
        if not sep or not values:
            raise UserError(f"{path}: {name}.set: {item!r} is not 'key=value1,value2,...'")
        overrides.append((key.strip(), tuple(v.strip() for v in values.split(","))))
    return Sweep(name, str(node.get("target", "")), tuple(overrides))


def _assign(params: dict, key: str, raw: str) -> None:
    node = params
    *parents, leaf = key.split(".")
    for part in parents:
        if not isinstance(node, dict) or part not in node:
            raise ConfigError(f"{key}: no such key in params.yaml (at {part!r})")
        node = node[part]
    if leaf not in node:
        raise ConfigError(f"{key}: no such key in params.yaml")
    node[leaf] = yaml.safe_load(raw)


def check_sweep(sweep: Sweep, params: Mapping) -> None:
    """Every combination passes params.yaml's whole check: a bad value stops the sweep before anything is queued."""
    for combo in sweep.combinations():
        trial = copy.deepcopy(dict(params))
        for key, raw in combo.items():
            _assign(trial, key, raw)
        try:
            check_all(trial)
        except ConfigError as exc:
            raise ConfigError(f"sweep {sweep.name} ({', '.join(f'{k}={v}' for k, v in combo.items())}): {exc}") from None


def _dvc(*args: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "dvc", *args], capture_output=True, text=True)
    if proc.returncode != 0:
        raise UserError(f"dvc {' '.join(args)} failed:\n{proc.stdout}{proc.stderr}")
    return proc.stdout


def queue_and_run(sweep: Sweep, jobs: int) -> tuple[list[str], float]:
    """Queue one experiment per combination, run the queue; the experiment names and the wall seconds."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    names = []
    for i, combo in enumerate(sweep.combinations()):
        name = f"{sweep.name}-{i}-{stamp}"
        args = ["exp", "run", "--queue", "-n", name]
        for key, value in combo.items():
            args += ["-S", f"{key}={value}"]
        _dvc(*args, *([sweep.target] if sweep.target else []))
        names.append(name)
    t0 = time.perf_counter()
    _dvc("exp", "run", "--run-all", "-j", str(jobs))
    return names, time.perf_counter() - t0


def _flatten(prefix: str, node, out: dict) -> None:
    if isinstance(node, Mapping):
        for k, v in node.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    else:
        out[prefix] = node


def experiment_rows(shown: list, sweep: Sweep) -> pd.DataFrame:
    """From ``dvc exp show --json``: one row per experiment of ``sweep`` (named ``<sweep>-<i>-<stamp>``) with the
    swept params and, per metrics file of a fine-tuning run, PSNR / SSIM (and moving-pixel PSNR) at its last step,
    averaged over the seeds as ``<model>-<sampler>.<metric>``."""
    rows = []
    for baseline in shown:
        for exp in baseline.get("experiments") or []:
            for rev in exp.get("revs", []):
                name = rev.get("name") or ""
                if not name.startswith(f"{sweep.name}-"):
                    continue
                params: dict = {}
                _flatten("", rev.get("data", {}).get("params", {}).get("params.yaml", {}).get("data", {}), params)
                row = {"experiment": name, **{k: params.get(k) for k, _ in sweep.overrides}}
                scores: dict[str, list[float]] = {}
                for path, metric in (rev.get("data", {}).get("metrics") or {}).items():
                    data = metric.get("data") or {}
                    if "/finetune/" in f"/{path}" and "sampler" in data:
                        run = f"{data['model']}-{data['sampler']}"
                        for key in ("psnr", "ssim", "psnr_moving"):
                            if key in data:
                                scores.setdefault(f"{run}.{key}", []).append(float(data[key]))
                row.update({k: sum(v) / len(v) for k, v in sorted(scores.items())})
                rows.append(row)
    return pd.DataFrame(rows)


def collect(sweep: Sweep) -> Path:
    shown = json.loads(_dvc("exp", "show", "--json", "-A"))
    table = experiment_rows(shown, sweep)
    if table.empty:
        raise UserError(f"no experiments of sweep {sweep.name!r} in `dvc exp show`; run it first")
    out = paths.table_file(f"sweep_{sweep.name}")
    out.parent.mkdir(parents=True, exist_ok=True)
    table.sort_values(list(table.columns[1:1 + len(sweep.overrides)])).to_csv(out, index=False, float_format="%.4f")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nerfpipe.pipeline.sweeps", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("name", help="a sweep of sweeps.yaml")
    ap.add_argument("--jobs", "-j", type=int, default=1, help="queue workers (each trains with its own threads)")
    ap.add_argument("--collect-only", action="store_true")
    args = ap.parse_args(argv)
    try:
        sweep = load_sweep(args.name)
        if not args.collect_only:
            check_sweep(sweep, load_params())
            names, seconds = queue_and_run(sweep, args.jobs)
            print(f"sweep {sweep.name}: {len(names)} experiments with -j {args.jobs} in {seconds:.0f} s")
        out = collect(sweep)
    except (UserError, ConfigError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(pd.read_csv(out).to_string(index=False))
    print(f"wrote {out}; compare with `dvc exp show --only-changed` or `dvc exp diff <a> <b>`")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
