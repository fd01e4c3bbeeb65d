"""What a Holm adjustment costs: statsmodels' ``multipletests`` against ``evaluation.analysis.pairs.holm``.

    python -m bench.bench_holm [--calls 200] [--repeats 5] [--pvalues 6]

``multipletests`` runs ``gc.collect()`` on every call, so its cost grows with the objects the
process holds: the benchmark first builds as many (``--objects``, a report page's process holds
a Django app, SciPy and Matplotlib) and then times ``--calls`` adjustments of ``--pvalues``
p-values each way, printing each one's median time per call over ``--repeats`` runs and the
ratio to statsmodels (the baseline) measured in the same run. Both give the same values.
"""

import argparse
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=200, help="adjustments per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs per way (median)")
    parser.add_argument("--pvalues", type=int, default=6, help="p-values per adjustment")
    parser.add_argument("--objects", type=int, default=2_000_000, help="objects the process holds")
    args = parser.parse_args(argv)

    from statsmodels.stats.multitest import multipletests

    from evaluation.analysis.pairs import holm

    held = [[i] for i in range(args.objects)]  # what gc.collect() walks every call
    pvalues = list(np.random.default_rng(0).uniform(0, 0.2, args.pvalues))
    assert np.allclose(holm(pvalues), multipletests(pvalues, method="holm")[1], rtol=0, atol=1e-15)
    ways = {
        "statsmodels multipletests (baseline)": lambda: multipletests(pvalues, method="holm"),
        "pairs.holm (NumPy)": lambda: holm(pvalues),
    }
    medians = {}
    for name, call in ways.items():
        runs = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            for _ in range(args.calls):
                call()
            runs.append((time.perf_counter() - start) / args.calls)
        medians[name] = statistics.median(runs)
    baseline = next(iter(medians.values()))
    print(f"{args.pvalues} p-values, {len(held):,} objects held, median of {args.repeats} runs:")
    for name, seconds in medians.items():
        ratio = seconds / baseline
        print(
            f"  {name:38s} {seconds * 1000:9.3f} ms a call  ratio {ratio:.2e} ({1 / ratio:,.0f}x)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
