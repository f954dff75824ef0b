"""Same params and seed give the same weights across processes and thread counts (measured here, and what the README
states): in fp32 to the bit, with 1 thread or 2, in fresh processes; in bf16 (oneDNN's native kernels) to the bit
for the same thread count, while another thread count may split oneDNN's bf16 reductions differently (shape
dependent): weights then differ in rare last bits, within a measured tolerance. Each case runs tests/repro_child.py in fresh interpreters."""
import os
import subprocess
import sys

import pytest
import torch

from nerfpipe.core.runtime import resolve_precision
from tests.conftest import REPO

CPU = torch.device("cpu")


def _train(scene, out, field: str, precision: str, threads: int) -> tuple[int, str]:
    env = {**os.environ, "NERFPIPE_THREADS": str(threads), "PYTHONPATH": str(REPO)}
    res = subprocess.run([sys.executable, "-m", "tests.repro_child", str(scene), str(out), field, precision],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    used, digest = res.stdout.split()[-2:]
    return int(used), digest


@pytest.mark.parametrize("field, scene", [("nerf5d", "tiny_static_scene"), ("dnerf", "tiny_dynamic_scene")])
def test_fp32_weights_are_the_same_to_the_bit_across_processes_and_thread_counts(field, scene, request, tmp_path):
    scene = request.getfixturevalue(scene)
    runs = [_train(scene, tmp_path / f"t{t}", field, "fp32", t) for t in (1, 2)]
    assert [used for used, _ in runs] == [1, 2]
    assert len({digest for _, digest in runs}) == 1, runs


@pytest.mark.skipif(resolve_precision("auto", CPU) != "bf16", reason="this CPU has no native bf16 matmuls")
def test_bf16_weights_repeat_for_a_thread_count_and_stay_within_tolerance_across_them(tiny_static_scene, tmp_path):
    (t2a, a), (t2b, b), (t1, c) = (_train(tiny_static_scene, tmp_path / name, "nerf5d", "bf16", t)
                                   for name, t in (("a", 2), ("b", 2), ("c", 1)))
    assert (t2a, t2b, t1) == (2, 2, 1)
    assert a == b                                      # the same thread count: the same kernels, the same bits
    wa, wc = (torch.load(tmp_path / name / "weights.pt") for name in ("a", "c"))
    change = float((wa - wc).norm() / wc.norm())
    print(f"bf16, 1 vs 2 threads: relative weight difference {change:.2e}")
    # measured on a 2-core AMX Xeon after these 30 steps: identical on the 16 px tiny scene; on the 64 px default
    # scene 1 of 15524 weights differed, by 1e-10 relative. Longer runs can amplify such a bit (README, Reproducibility)
    assert change < 1e-6, change
