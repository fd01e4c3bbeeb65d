"""evaluation.analysis.ranking: mean ranks, the Friedman test and Kendall's W, Plackett-Luce
strengths and the pairwise sign tests, each figure recomputed independently (SciPy's
friedmanchisquare, a textbook formula, a Plackett-Luce fit by scipy.optimize, binomtest,
statsmodels' Holm); no database. The rankings are SIMULATED (a Plackett-Luce model)."""

import math
from collections import Counter
from itertools import combinations

import numpy as np
import pytest
from scipy import optimize, stats

from evaluation.analysis import ranking, simulation
from evaluation.analysis.pairwise import NoFit

STRENGTHS = {"truth": 1.0, "rnn": 0.35, "random": -0.1, "encdec": -1.25}
CONDITIONS = list(STRENGTHS)


def rows_of(n_participants=12, n_phrases=6, seed=0, strengths=STRENGTHS, participant_sd=0.2):
    return simulation.simulate_rankings(
        strengths, n_participants, n_phrases, seed=seed, participant_sd=participant_sd
    )


def mean_rank_matrix(rows, conditions=CONDITIONS):
    """(participants, conditions) of each participant's mean rank over their pages, in floats."""
    people = list(dict.fromkeys(row["participant"] for row in rows))
    sums = np.zeros((len(people), len(conditions)))
    pages = np.zeros(len(people))
    for row in rows:
        p = people.index(row["participant"])
        sums[p, conditions.index(row["condition"])] += row["rank"]
        pages[p] += row["rank"] == 1
    return sums / pages[:, None]


def test_the_friedman_test_is_scipys_on_participants_mean_ranks_with_ties():
    # Two pages a participant: mean ranks in halves, so many blocks have tied mean ranks.
    rows = rows_of(15, 2, seed=3)
    pages = ranking.pages_from_rows(rows, CONDITIONS)
    result = ranking.friedman(pages, CONDITIONS)
    matrix = mean_rank_matrix(rows)
    expected = stats.friedmanchisquare(*matrix.T)
    assert result.tied_blocks > 0 and result.tie_correction < 1  # the data do have ties
    assert result.statistic == pytest.approx(expected.statistic, rel=1e-9, abs=1e-9)
    assert result.p == pytest.approx(expected.pvalue, rel=1e-9, abs=1e-12)
    assert (result.n_participants, result.df) == (15, 3)


def test_the_friedman_test_is_scipys_without_ties():
    rows = rows_of(10, 1, seed=5)  # one page each: the ranks themselves, no ties
    result = ranking.friedman(ranking.pages_from_rows(rows, CONDITIONS), CONDITIONS)
    expected = stats.friedmanchisquare(*mean_rank_matrix(rows).T)
    assert result.tie_correction == 1 and result.tied_blocks == 0
    assert result.statistic == pytest.approx(expected.statistic, rel=1e-9)
    assert result.p == pytest.approx(expected.pvalue, rel=1e-9)


def test_kendalls_w_is_the_textbook_formula_with_the_tie_correction():
    rows = rows_of(9, 2, seed=11)
    result = ranking.friedman(ranking.pages_from_rows(rows, CONDITIONS), CONDITIONS)
    matrix = mean_rank_matrix(rows)
    n, k = matrix.shape
    # Kendall and Babington Smith's W with ties (Siegel and Castellan 1988, 10.7):
    # W = 12 S / (n^2 (k^3 - k) - n sum T), T = sum over a block's tie groups of t^3 - t.
    ranked = np.array([stats.rankdata(block) for block in matrix])
    sums = ranked.sum(axis=0)
    s = ((sums - n * (k + 1) / 2) ** 2).sum()
    ties = sum(t**3 - t for block in ranked for t in Counter(block.tolist()).values())
    w = 12 * s / (n**2 * (k**3 - k) - n * ties)
    assert ties > 0
    assert result.kendall_w == pytest.approx(w, rel=1e-12)
    assert result.kendall_w == pytest.approx(result.statistic / (n * (k - 1)), rel=1e-12)
    assert list(result.rank_sums.values()) == pytest.approx(list(sums), abs=1e-12)


def test_perfect_agreement_gives_w_of_one_and_none_zero():
    same = [
        {"participant": p, "phrase": 1, "condition": c, "rank": r}
        for p in range(5)
        for r, c in enumerate(CONDITIONS, start=1)
    ]
    pages = ranking.pages_from_rows(same, CONDITIONS)
    assert ranking.friedman(pages, CONDITIONS).kendall_w == pytest.approx(1.0, abs=1e-15)
    # Four participants whose orders are the four rotations: every rank sum is 10.
    rotations = [
        {"participant": p, "phrase": 1, "condition": c, "rank": (r + p) % 4 + 1}
        for p in range(4)
        for r, c in enumerate(CONDITIONS)
    ]
    result = ranking.friedman(ranking.pages_from_rows(rotations, CONDITIONS), CONDITIONS)
    assert result.statistic == 0 and result.kendall_w == 0 and result.p == 1.0


def negative_log_likelihood(x, orders):
    """The Plackett-Luce negative log-likelihood of ``orders`` (index lists, best first) at
    strengths ``(0, *x)``, and its gradient in ``x``."""
    s = np.concatenate([[0.0], x])
    value, gradient = 0.0, np.zeros_like(s)
    for order in orders:
        for j in range(len(order) - 1):
            rest = np.array(order[j:])
            weights = np.exp(s[rest] - s[rest].max())
            share = weights / weights.sum()
            value -= s[order[j]] - (s[rest].max() + math.log(weights.sum()))
            gradient[order[j]] -= 1
            gradient[rest] += share
    return value, gradient[1:]


def test_plackett_luce_strengths_equal_a_direct_maximum_likelihood_fit():
    rows = rows_of(14, 5, seed=8)
    pages = ranking.pages_from_rows(rows, CONDITIONS)
    strengths = ranking.plackett_luce(pages, CONDITIONS)
    orders = [[CONDITIONS.index(c) for c in page.order] for page in pages]
    fit = optimize.minimize(
        negative_log_likelihood, np.zeros(3), args=(orders,), jac=True, method="BFGS",
        options={"gtol": 1e-11, "maxiter": 1000},
    )  # fmt: skip
    direct = np.concatenate([[0.0], fit.x])
    direct -= direct.mean()
    assert np.abs(fit.jac).max() < 1e-8  # at the maximum (BFGS stops on precision loss there)
    assert [strengths[c] for c in CONDITIONS] == pytest.approx(list(direct), abs=1e-7)
    assert sum(strengths.values()) == pytest.approx(0.0, abs=1e-12)


def test_the_batched_fit_finds_choix_maximum():
    pages = ranking.pages_from_rows(rows_of(10, 4, seed=2), CONDITIONS)
    _, membership, counts = ranking.choice_counts(pages, CONDITIONS)
    batched = ranking.fit_choices(counts.sum(axis=0)[None], membership)[0]
    strengths = ranking.plackett_luce(pages, CONDITIONS)
    assert list(batched) == pytest.approx([strengths[c] for c in CONDITIONS], abs=1e-9)


def test_the_bootstrap_fits_each_resample_as_a_loop_of_choix_fits_does():
    import choix

    pages = ranking.pages_from_rows(rows_of(12, 5, seed=4), CONDITIONS)
    intervals, failed = ranking.bootstrap_strengths(pages, CONDITIONS, n_resamples=200, seed=7)
    by_person = {}
    for page in pages:
        by_person.setdefault(page.participant, []).append([CONDITIONS.index(c) for c in page.order])
    people, rng, fits = list(by_person), np.random.default_rng(7), []
    for _ in range(200):  # the same draws of the same generator
        chosen = rng.integers(0, len(people), len(people))
        data = [order for i in chosen for order in by_person[people[i]]]
        fit = choix.ilsr_rankings(len(CONDITIONS), data, alpha=0.0, tol=1e-12, max_iter=10_000)
        fits.append(fit - fit.mean())
    low, high = np.percentile(np.array(fits), [2.5, 97.5], axis=0)
    assert failed == 0
    assert [intervals[c].low for c in CONDITIONS] == pytest.approx(list(low), abs=1e-8)
    assert [intervals[c].high for c in CONDITIONS] == pytest.approx(list(high), abs=1e-8)
    again, _ = ranking.bootstrap_strengths(pages, CONDITIONS, n_resamples=200, seed=7)
    assert again == intervals  # seeded


def test_no_fit_when_a_condition_is_always_ranked_first():
    rng, rows = np.random.default_rng(0), []
    for p in range(3):
        for q in range(2):
            order = ["truth", *rng.permutation(CONDITIONS[1:]).tolist()]
            rows += [
                {"participant": p, "phrase": q, "condition": c, "rank": r}
                for r, c in enumerate(order, start=1)
            ]
    with pytest.raises(NoFit, match="no finite estimate"):
        ranking.plackett_luce(ranking.pages_from_rows(rows, CONDITIONS), CONDITIONS)


def test_the_sign_tests_count_participants_and_holm_is_statsmodels():
    from statsmodels.stats.multitest import multipletests

    rows = rows_of(11, 4, seed=6, participant_sd=1.0)
    pairs = ranking.pair_tests(ranking.pages_from_rows(rows, CONDITIONS), CONDITIONS)
    assert [(p.a, p.b) for p in pairs] == list(combinations(CONDITIONS, 2))
    rank = {(r["participant"], r["phrase"], r["condition"]): r["rank"] for r in rows}
    evens = 0
    for pair in pairs:
        nets = Counter()
        above = Counter()
        for (person, phrase, condition), r in rank.items():
            if condition == pair.a:
                a_above = r < rank[person, phrase, pair.b]
                nets[person] += 1 if a_above else -1
                above[a_above] += 1
        for_a = sum(n > 0 for n in nets.values())
        for_b = sum(n < 0 for n in nets.values())
        assert (pair.pages_a_above, pair.pages_b_above) == (above[True], above[False])
        assert (pair.participants_a, pair.participants_b) == (for_a, for_b)
        assert pair.participants_even == len(nets) - for_a - for_b
        evens += pair.participants_even
        assert pair.sign_p == pytest.approx(stats.binomtest(for_a, for_a + for_b).pvalue, rel=1e-12)
    assert evens > 0  # some participants came out even and were dropped
    holm = multipletests([p.sign_p for p in pairs], method="holm")[1]
    assert [p.sign_p_holm for p in pairs] == pytest.approx(list(holm), rel=1e-12)


def test_the_mean_rank_and_its_interval_are_over_participants():
    rows = rows_of(8, 3, seed=9)
    per_condition = ranking.mean_ranks(ranking.pages_from_rows(rows, CONDITIONS), CONDITIONS)
    matrix = mean_rank_matrix(rows)
    for j, row in enumerate(per_condition):
        values = matrix[:, j]
        half = stats.t.ppf(0.975, len(values) - 1) * values.std(ddof=1) / math.sqrt(len(values))
        assert row.mean_rank == pytest.approx(values.mean(), abs=1e-12)
        assert (row.low, row.high) == pytest.approx((values.mean() - half, values.mean() + half))
        assert row.first == sum(r["rank"] == 1 and r["condition"] == row.condition for r in rows)
    assert sum(r.mean_rank for r in per_condition) == pytest.approx(10.0)  # 1 + 2 + 3 + 4


def test_a_participant_who_left_a_phrase_unranked_counts_over_their_own_pages():
    rows = [
        r
        for r in rows_of(6, 3, seed=1)
        if not (r["participant"] == "simulated-000" and r["phrase"] == "phrase-02")
    ]
    pages = ranking.pages_from_rows(rows, CONDITIONS)
    assert len(pages) == 17
    own = ranking.participant_mean_ranks(pages, CONDITIONS)["simulated-000"]
    expected = {}
    for c in CONDITIONS:
        ranks = [
            r["rank"] for r in rows if r["participant"] == "simulated-000" and r["condition"] == c
        ]
        expected[c] = sum(ranks) / 2
    assert {c: float(v) for c, v in own.items()} == expected
    result = ranking.friedman(pages, CONDITIONS)
    expected_chi2 = stats.friedmanchisquare(*mean_rank_matrix(rows).T).statistic
    assert result.statistic == pytest.approx(expected_chi2, rel=1e-9)


def test_two_participants_give_figures_and_one_gives_a_stated_refusal():
    two = rows_of(2, 3, seed=12)
    pages = ranking.pages_from_rows(two, CONDITIONS)
    assert math.isfinite(ranking.friedman(pages, CONDITIONS).p)
    assert all(math.isfinite(r.low) for r in ranking.mean_ranks(pages, CONDITIONS))
    one = ranking.pages_from_rows(rows_of(1, 3, seed=12), CONDITIONS)
    alone = ranking.friedman(one, CONDITIONS)
    assert math.isnan(alone.statistic) and "at least two participants" in alone.reason
    assert all(math.isnan(r.low) for r in ranking.mean_ranks(one, CONDITIONS))
    assert all(p.n_participants == 1 for p in ranking.pair_tests(one, CONDITIONS))
    nobody = ranking.friedman([], CONDITIONS)
    assert math.isnan(nobody.p) and nobody.n_participants == 0


@pytest.mark.parametrize(
    "change, message",
    [
        ({"condition": "nobody"}, "is not one of"),
        ({"rank": 2.5}, "not a whole number"),
        ({"rank": True}, "not a whole number"),
        ({"rank": 7}, "are not 1 .. 4"),
        ({"condition": "rnn"}, "ranked twice"),
    ],
)
def test_rows_that_are_not_a_ranking_are_refused_by_name(change, message):
    rows = [dict(row) for row in rows_of(2, 1, seed=0)]
    first = next(row for row in rows if row["condition"] == "truth")
    first.update(change)
    with pytest.raises(ValueError, match=message):
        ranking.pages_from_rows(rows, CONDITIONS)


def test_a_page_missing_a_clip_is_refused():
    rows = [row for row in rows_of(2, 1, seed=0) if row["rank"] != 4]
    with pytest.raises(ValueError, match=r"the ranks \[1, 2, 3\] are not 1 .. 4"):
        ranking.pages_from_rows(rows, CONDITIONS)


def test_the_draw_gives_every_phrase_once_with_every_condition_in_a_random_order():
    phrases = [f"q{i}" for i in range(8)]
    first_slots = Counter()
    for seed in range(50):
        pages = ranking.page_schedule(CONDITIONS, phrases, seed)
        assert sorted(p for p, _ in pages) == sorted(phrases)
        assert all(sorted(slots) == sorted(CONDITIONS) for _, slots in pages)
        first_slots.update(slots[0] for _, slots in pages)
    assert ranking.page_schedule(CONDITIONS, phrases, 3) == ranking.page_schedule(
        CONDITIONS, phrases, 3
    )
    assert set(first_slots) == set(CONDITIONS) and min(first_slots.values()) > 70  # of 400
    with pytest.raises(ValueError, match="at least two conditions"):
        ranking.page_schedule(["truth"], phrases, 0)


def test_simulated_rankings_are_labelled_seeded_and_valid():
    rows = rows_of(3, 4, seed=21)
    assert rows == rows_of(3, 4, seed=21)
    assert all(row["simulated"] and row["participant"].startswith("simulated-") for row in rows)
    assert len(ranking.pages_from_rows(rows, CONDITIONS)) == 12
    positions = Counter((r["participant"], r["phrase"], r["position"]) for r in rows)
    assert set(positions.values()) == {1}


def test_simulated_orders_follow_the_plackett_luce_chance_of_being_first():
    # Without per-participant noise, the first place goes to c with chance e^s_c / sum e^s.
    rows = simulation.simulate_rankings(STRENGTHS, 400, 10, seed=5, participant_sd=0.0)
    firsts = Counter(r["condition"] for r in rows if r["rank"] == 1)
    weights = np.exp(list(STRENGTHS.values()))
    for c, w in zip(CONDITIONS, weights / weights.sum(), strict=True):
        assert firsts[c] / 4000 == pytest.approx(w, abs=0.025)
