"""evaluation.analysis.appropriateness: matched against mismatched, each figure recomputed with
SciPy and the formulas, and the draw of mismatches; no database."""

import math

import numpy as np
import pytest
from scipy import stats

from evaluation.analysis import appropriateness as ap
from tests.evaluation.analysis.formulas import clustered_share, holm, sign_test_p

CONDITIONS = ["truth", "rnn", "random"]


def simulated(seed: int, n_participants: int = 12, per_condition: int = 6):
    """Answers whose true appropriateness falls from truth to random (SIMULATED, not people)."""
    rng = np.random.default_rng(seed)
    leaning = {"truth": 0.8, "rnn": 0.4, "random": 0.0}
    rows = []
    for p in range(n_participants):
        for condition in CONDITIONS:
            for _ in range(per_condition):
                score = int(np.clip(round(rng.normal(leaning[condition], 1.2)), -2, 2))
                rows.append({"participant": p, "condition": condition, "score": score})
    return rows


def test_an_answer_is_scored_from_the_matched_side():
    assert ap.score_for("left", 2) == 2 and ap.score_for("right", 2) == -2
    assert ap.score_for("right", -1) == 1
    with pytest.raises(ValueError, match="one of"):
        ap.score_for("left", 5)
    with pytest.raises(ValueError, match="'left' or 'right'"):
        ap.score_for("middle", 1)


def test_each_conditions_figures_are_over_participants_and_match_scipy_and_statsmodels():
    answers = simulated(seed=2, per_condition=3)
    answers = answers[: len(answers) - 2]  # the last participant answers less: unequal counts
    rows = ap.by_condition(answers, CONDITIONS)
    for row in rows:
        mine = [a for a in answers if a["condition"] == row.condition]
        scores = np.array([a["score"] for a in mine])
        people = sorted({a["participant"] for a in mine})
        own = np.array(
            [np.mean([a["score"] for a in mine if a["participant"] == p]) for p in people]
        )
        assert row.n == len(scores) and row.n_participants == len(people)
        assert row.mas == pytest.approx(own.mean(), abs=1e-12)
        low, high = stats.t.interval(0.95, len(own) - 1, own.mean(), stats.sem(own))
        assert (row.mas_low, row.mas_high) == pytest.approx((low, high), abs=1e-9)
        matched, mismatched = int((scores > 0).sum()), int((scores < 0).sum())
        assert (row.prefer_matched, row.prefer_mismatched) == (matched, mismatched)
        assert row.ties == int((scores == 0).sum())
        share, share_low, share_high = clustered_share(
            [(a["participant"], a["score"] > 0) for a in mine if a["score"]]
        )
        assert row.share_matched == pytest.approx(share, abs=1e-12)
        assert (row.share_low, row.share_high) == pytest.approx((share_low, share_high), abs=1e-9)
        nets = [sum(np.sign(a["score"]) for a in mine if a["participant"] == p) for p in people]
        up, down = sum(n > 0 for n in nets), sum(n < 0 for n in nets)
        assert (row.participants_matched, row.participants_mismatched) == (up, down)
        assert row.participants_even == len(people) - up - down
        assert row.binomial_p == pytest.approx(sign_test_p(up, up + down), abs=1e-12)
    assert [r.binomial_p_holm for r in rows] == pytest.approx(
        holm([r.binomial_p for r in rows]), abs=1e-12
    )


def test_conditions_are_compared_on_each_participants_own_score():
    answers = simulated(seed=4)
    pairs = ap.compare_conditions(answers, CONDITIONS)
    assert [(p.a, p.b) for p in pairs] == [("truth", "rnn"), ("truth", "random"), ("rnn", "random")]
    for pair in pairs:
        people = sorted({a["participant"] for a in answers})

        def mean_of(condition, person):
            return np.mean(
                [
                    a["score"]
                    for a in answers
                    if a["condition"] == condition and a["participant"] == person
                ]
            )

        x = [mean_of(pair.a, p) for p in people]
        y = [mean_of(pair.b, p) for p in people]
        expected = stats.ttest_rel(x, y)
        assert pair.n_paired == len(people)
        assert pair.paired_t == pytest.approx(expected.statistic, abs=1e-9)
        assert pair.paired_p == pytest.approx(expected.pvalue, abs=1e-9)
        assert pair.mean_difference == pytest.approx(np.mean(x) - np.mean(y), abs=1e-12)
    assert [p.paired_p_holm for p in pairs] == pytest.approx(
        holm([p.paired_p for p in pairs]), abs=1e-12
    )


def test_a_condition_without_answers_has_no_figures():
    (row,) = ap.by_condition([], ["truth"])
    assert row.n == 0 and math.isnan(row.mas) and math.isnan(row.binomial_p_holm)
    (pair,) = ap.compare_conditions([{"participant": 1, "condition": "a", "score": 1}], ["a", "b"])
    assert pair.n_paired == 0 and math.isnan(pair.paired_p)


@pytest.mark.parametrize("longer", [True, False])
@pytest.mark.parametrize("n", [2, 3, 4, 5, 9, 36])
def test_every_source_is_on_the_right_side_in_length_and_used_once(n, longer):
    rng = np.random.default_rng(n)
    frames = {f"p{i}": int(f) for i, f in enumerate(rng.integers(125, 226, n))}
    for seed in range(30):
        sources = ap.mismatch_sources(frames, seed, longer=longer)
        assert set(sources) == set(frames)
        outside = [p for p, s in sources.items() if s is None]
        end = (max if longer else min)(frames.values())
        assert len(outside) == 1 and frames[outside[0]] == end  # the end of the order only
        inside = [s for s in sources.values() if s is not None]
        assert len(inside) == len(set(inside)) == n - 1  # each source used once
        for phrase, source in sources.items():
            if source is not None:
                assert source != phrase
                if longer:  # cut, never held
                    assert frames[source] >= frames[phrase]
                else:  # the other speech ends within the clip
                    assert frames[source] <= frames[phrase]
                between = [f for f in frames.values() if f > min(frames[source], frames[phrase])
                           and f < max(frames[source], frames[phrase])]  # fmt: skip
                assert between == []  # the nearest in length on its side
    assert ap.mismatch_sources(frames, 1) == ap.mismatch_sources(frames, 1)


def test_one_phrase_cannot_be_mismatched():
    with pytest.raises(ValueError, match="at least two phrases"):
        ap.mismatch_sources({"only": 150}, 0)


def motions_seen(phrases, pages, sources):
    """Every motion one participant sees: ``(condition, the phrase it was made for)``, twice a
    page (matched and mismatched); an outside source is its own."""
    seen = []
    for phrase, (condition, _side) in zip(phrases, pages, strict=True):
        source = sources[phrase]
        seen += [
            (condition, phrase),
            (condition, ("outside", phrase) if source is None else source),
        ]
    return seen


# Realistic phrase sets: the demo's (9 phrases, 4 conditions, everyone sees all), a smaller
# study of 2 conditions, and a large one where each participant sees a random 12 of 30.
STUDIES = [(9, 9, 4), (9, 9, 2), (6, 6, 3), (30, 12, 3), (30, 12, 2)]


@pytest.mark.parametrize(("n_phrases", "per_participant", "n_conditions"), STUDIES)
def test_over_2000_participants_nobody_sees_a_motion_twice(
    n_phrases, per_participant, n_conditions
):
    rng = np.random.default_rng(n_phrases * 10 + n_conditions)
    frames = {100 + i: int(f) for i, f in enumerate(rng.integers(125, 226, n_phrases))}
    conditions = list(range(n_conditions))
    sources = ap.mismatch_sources(frames, 2017)
    repeated = repeated_before = 0
    per_condition = np.zeros(n_conditions)
    for seed in range(2000):
        phrases = [int(p) for p in rng.permutation(list(frames))[:per_participant]]
        conflicts = ap.motion_conflicts(phrases, sources)
        pages = ap.page_schedule(conditions, per_participant, seed, conflicts)
        seen = motions_seen(phrases, pages, sources)
        repeated += len(seen) - len(set(seen))
        before = motions_seen(phrases, ap.page_schedule(conditions, per_participant, seed), sources)
        repeated_before += len(before) - len(set(before))
        counts = np.bincount([c for c, _ in pages], minlength=n_conditions)
        assert counts.max() - counts.min() <= 1
        per_condition += counts
        sides = [side for _, side in pages]
        assert abs(sides.count("left") - sides.count("right")) <= 1
    assert repeated == 0
    assert repeated_before > 0  # the draw that ignores the sources does repeat motions
    assert np.allclose(per_condition / 2000, per_participant / n_conditions, atol=0.05)


def test_one_condition_cannot_keep_a_phrase_and_its_source_apart():
    sources = ap.mismatch_sources({1: 130, 2: 140}, 0)
    with pytest.raises(ValueError, match="without showing a motion twice"):
        ap.page_schedule(["rnn"], 2, 0, ap.motion_conflicts([1, 2], sources))
