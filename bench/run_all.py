"""Run every benchmark once and print its numbers (`make bench`). Benchmarks time; they assert nothing."""
from __future__ import annotations

import subprocess
import sys

BENCHES = [["bench.bench_fit2d", "--steps", "10"], ["bench.bench_render_step", "--steps", "5"]]

if __name__ == "__main__":
    for module, *args in BENCHES:
        print(f"== {module}", flush=True)
        subprocess.run([sys.executable, "-m", module, *args], check=True)
