"""``python -m bench``: run every benchmark in turn (each prints its own medians and ratios)."""

import runpy
import sys

BENCHMARKS = (
    "bench.bench_features",
    "bench.bench_models",
    "bench.bench_render",
    "bench.bench_contexts",
    "bench.bench_ratelimit",
    "bench.bench_play_timing",
    "bench.bench_align",
    "bench.bench_holm",
    "bench.bench_pairwise",
)

for name in BENCHMARKS:
    print(f"\n=== {name} ===", flush=True)
    sys.argv = [name]
    runpy.run_module(name, run_name="__main__")
