"""What the pairwise report's participant bootstrap costs: the batched fit of
``pairwise.bootstrap_strengths`` against a loop of choix fits of the same resamples.

    python -m bench.bench_pairwise [--participants 20] [--pages 12] [--resamples 1000] [--repeats 3]

SIMULATED answers (``simulation.simulate_pair_answers``, the study's four conditions). The
baseline fits each resample with ``choix.ilsr_pairwise`` in turn, as the bootstrap did before it
fitted every resample at once on win counts; both draw the same resamples from the same seed,
and the benchmark checks that their intervals agree to 1e-6 before timing. Prints each way's
median over ``--repeats`` runs, its time for 10,000 resamples (the report's number), and the
ratio to the baseline measured in the same run.
"""

import argparse
import statistics
import time

import numpy as np

CONDITIONS = {"ground_truth": 1.0, "rnn": 0.4, "random_rnn": 0.0, "encoder_decoder": -1.0}


def choix_loop(answers, conditions, n_resamples, seed):
    """The baseline: one choix fit per resample, the same resamples as bootstrap_strengths."""
    import choix

    from evaluation.analysis import pairwise

    index = {c: i for i, c in enumerate(conditions)}
    wins_of = {}
    for answer in answers:
        wins_of.setdefault(answer["participant"], []).extend(pairwise._wins([answer], index))
    people, rng, fits = list(wins_of), np.random.default_rng(seed), []
    for _ in range(n_resamples):
        chosen = rng.integers(0, len(people), len(people))
        wins = [w for i in chosen for w in wins_of[people[i]]]
        fit = choix.ilsr_pairwise(len(conditions), wins, alpha=0.0, tol=1e-10, max_iter=10_000)
        fits.append(fit - fit.mean())
    return np.percentile(np.array(fits), [2.5, 97.5], axis=0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--participants", type=int, default=20, help="simulated participants")
    parser.add_argument("--pages", type=int, default=12, help="pages (answers) per participant")
    parser.add_argument("--resamples", type=int, default=1000, help="resamples per run")
    parser.add_argument("--repeats", type=int, default=3, help="runs per way (median)")
    args = parser.parse_args(argv)

    from evaluation.analysis import pairwise
    from evaluation.analysis.simulation import simulate_pair_answers

    answers = simulate_pair_answers(CONDITIONS, args.participants, args.pages, seed=1)
    names = list(CONDITIONS)
    batched, _ = pairwise.bootstrap_strengths(answers, names, args.resamples, seed=0)
    low, high = choix_loop(answers, names, args.resamples, seed=0)
    assert np.allclose([batched[c].low for c in names], low, atol=1e-6)
    assert np.allclose([batched[c].high for c in names], high, atol=1e-6)
    ways = {
        "loop of choix fits (baseline)": lambda: choix_loop(answers, names, args.resamples, 0),
        "bootstrap_strengths (batched)": lambda: pairwise.bootstrap_strengths(
            answers, names, args.resamples, seed=0
        ),
    }
    medians = {}
    for name, call in ways.items():
        runs = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            call()
            runs.append(time.perf_counter() - start)
        medians[name] = statistics.median(runs)
    baseline = next(iter(medians.values()))
    print(
        f"{args.participants} SIMULATED participants x {args.pages} answers, "
        f"{args.resamples} resamples a run, median of {args.repeats} runs:"
    )
    for name, seconds in medians.items():
        per_10k = seconds * 10_000 / args.resamples
        print(f"  {name:32s} {seconds:8.3f} s  ({per_10k:6.2f} s per 10,000)  "
              f"ratio {seconds / baseline:.3f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
