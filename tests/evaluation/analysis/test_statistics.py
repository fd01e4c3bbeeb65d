"""The ratings statistics (evaluation.analysis.ratings, conditions, pairs, condition_model,
clustered, summary) on simulated ratings (SIMULATED DATA, never human ratings), no database.

Every figure is recomputed here straight from SciPy / statsmodels on the raw arrays and compared
to 1e-9, except where a figure comes out of an optimiser (the mixed model's variances).
"""

import math
import subprocess
import sys
from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize, stats
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.power import TTestPower

from evaluation.analysis.condition_model import (
    condition_model,
    design_gaps,
    mixed_model,
    repeated_measures_anova,
)
from evaluation.analysis.conditions import describe_conditions
from evaluation.analysis.pairs import (
    FOLLOW_UP_LIMIT,
    cohens_dz_ci,
    compare_pairs,
    follow_up_sample_size,
    paired_power,
)
from evaluation.analysis.ratings import Ratings, participant_means, sample_caption
from evaluation.analysis.summary import report
from tests.evaluation.simulated_ratings import STUDY_EFFECTS, simulate

ROOT = Path(__file__).parents[3]


def close(value, expected, tol=1e-9):
    return value == pytest.approx(expected, rel=tol, abs=tol)


def integer_differences(ratings: Ratings, a, b, both) -> np.ndarray:
    """Each participant's (mean a - mean b) times one common denominator, in integers: the
    scores are whole points, so this is the difference exactly, scaled (independent of the
    module's Fractions)."""
    sums, counts = {}, {}
    for participant, condition, score in zip(
        ratings.participant, ratings.condition, ratings.score, strict=True
    ):
        key = (participant, condition)
        sums[key] = sums.get(key, 0) + int(score)
        counts[key] = counts.get(key, 0) + 1
    common = math.lcm(*counts.values())
    return np.array(
        [
            sums[p, a] * (common // counts[p, a]) - sums[p, b] * (common // counts[p, b])
            for p in both
        ],
        dtype=np.int64,
    )


def means_by_mask(ratings: Ratings, condition) -> dict:
    """Each participant's mean for ``condition``, by boolean masks (not the module's code path)."""
    result = {}
    for participant in np.unique(ratings.participant.astype(str)):
        mask = (ratings.participant == participant) & (ratings.condition == condition)
        if mask.any():
            result[participant] = float(np.mean(ratings.score[mask]))
    return result


@pytest.fixture(scope="module")
def complete():
    return simulate(seed=7, participants=12, phrases=6)


@pytest.fixture(scope="module")
def incomplete():
    return simulate(seed=8, participants=14, phrases=6, phrases_per_participant=4)


# --- the table ----------------------------------------------------------------------------------


def test_it_rejects_columns_of_different_lengths():
    with pytest.raises(ValueError, match="differ in length"):
        Ratings(["a", "b"], ["q", "q"], ["x", "x"], [1.0])


def test_it_rejects_a_score_that_is_not_finite():
    with pytest.raises(ValueError, match="finite"):
        Ratings(["a"], ["q"], ["x"], [math.nan])


def test_it_rejects_a_repeated_rating():
    with pytest.raises(ValueError, match="more than once"):
        Ratings(["a", "a"], ["q", "q"], ["x", "x"], [1.0, 2.0])


def test_conditions_follow_the_roles_then_first_appearance():
    ratings = Ratings(
        ["a"] * 3, ["q"] * 3, ["z", "y", "x"], [1.0, 2.0, 3.0], roles={"x": "reference"}
    )
    assert ratings.conditions == ["x", "z", "y"]
    assert ratings.role("x") == "reference" and ratings.role("y") == ""


def test_a_role_must_name_exactly_one_condition(complete):
    assert complete.condition_with_role("reference") == "ground_truth"
    with pytest.raises(ValueError, match="0 conditions have the role 'anchor'"):
        complete.condition_with_role("anchor")
    with pytest.raises(ValueError, match="3 conditions have the role 'system'"):
        complete.condition_with_role("system")
    with pytest.raises(ValueError, match="not one of the conditions"):
        complete.condition_with_role("anchor", "nope")


def test_without_drops_every_row_of_the_participants(complete):
    fewer = complete.without(["P00", "P03"])
    assert set(fewer.participants) == set(complete.participants) - {"P00", "P03"}
    assert len(fewer) == len(complete) - 2 * 6 * 4


def test_participant_means_match_masks(incomplete):
    means = participant_means(incomplete)
    for condition in incomplete.conditions:
        expected = means_by_mask(incomplete, condition)
        assert means[condition].keys() == expected.keys()
        for participant, value in expected.items():
            assert close(means[condition][participant], value)


# --- per condition ------------------------------------------------------------------------------


@pytest.mark.parametrize("design", ["complete", "incomplete"])
def test_condition_figures_match_numpy_and_scipy(design, request):
    ratings = request.getfixturevalue(design)
    for summary in describe_conditions(ratings):
        scores = ratings.score[ratings.condition == summary.condition]
        per_participant = np.array(list(means_by_mask(ratings, summary.condition).values()))
        ci = stats.t.interval(
            0.95,
            len(per_participant) - 1,
            loc=per_participant.mean(),
            scale=stats.sem(per_participant),
        )
        q1, q3 = np.quantile(scores, [0.25, 0.75])
        assert summary.n_ratings == len(scores)
        assert summary.n_participants == len(per_participant)
        assert close(summary.mean, np.mean(scores))
        assert close(summary.sd, stats.tstd(scores))
        assert close(summary.variance, stats.tvar(scores))
        assert close(summary.median, np.median(scores))
        assert close(summary.q1, q1) and close(summary.q3, q3)
        assert close(summary.iqr, stats.iqr(scores))
        assert close(summary.participant_mean, per_participant.mean())
        assert close(summary.participant_sd, stats.tstd(per_participant))
        assert close(summary.ci_low, ci[0]) and close(summary.ci_high, ci[1])


def test_when_participants_rate_different_numbers_of_phrases_the_two_means_differ(complete):
    # P00 rated only the first phrase: the rating mean weighs them less than the participant mean.
    keep = (complete.participant != "P00") | (complete.phrase == complete.phrases[0])
    partial = Ratings(
        complete.participant[keep],
        complete.phrase[keep],
        complete.condition[keep],
        complete.score[keep],
        roles=complete.roles,
    )
    for summary in describe_conditions(partial):
        assert summary.n_ratings == 11 * 6 + 1 and summary.n_participants == 12
        assert not close(summary.mean, summary.participant_mean)


def test_the_known_condition_effects_are_recovered():
    ratings = simulate(seed=3, participants=40, phrases=9, noise_sd=8.0)
    summaries = {s.condition: s for s in describe_conditions(ratings)}
    offsets = [summaries[c].participant_mean - effect for c, effect in STUDY_EFFECTS.items()]
    # Every condition is off by the same participant and phrase offsets, plus noise.
    assert np.ptp(offsets) < 3.0
    assert [s.condition for s in sorted(summaries.values(), key=lambda s: -s.mean)] == list(
        STUDY_EFFECTS
    )


# --- pairs --------------------------------------------------------------------------------------


@pytest.mark.parametrize("design", ["complete", "incomplete"])
@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_pairwise_tests_match_scipy_and_statsmodels(design, request):
    ratings = request.getfixturevalue(design)
    pairs = compare_pairs(ratings)
    assert [(p.a, p.b) for p in pairs] == list(combinations(ratings.conditions, 2))
    expected = {"paired": [], "wilcoxon": [], "welch": []}
    for pair in pairs:
        means_a, means_b = means_by_mask(ratings, pair.a), means_by_mask(ratings, pair.b)
        both = sorted(set(means_a) & set(means_b))
        x, y = np.array([means_a[p] for p in both]), np.array([means_b[p] for p in both])
        paired = stats.ttest_rel(x, y)
        wilcoxon = stats.wilcoxon(integer_differences(ratings, pair.a, pair.b, both))
        welch = stats.ttest_ind(list(means_a.values()), list(means_b.values()), equal_var=False)
        d = x - y
        ci = stats.t.interval(0.95, len(d) - 1, loc=d.mean(), scale=stats.sem(d))

        assert pair.n_paired == len(both)
        assert (pair.n_a, pair.n_b) == (len(means_a), len(means_b))
        assert close(pair.mean_difference, d.mean())
        assert close(pair.difference_ci_low, ci[0]) and close(pair.difference_ci_high, ci[1])
        assert close(pair.paired_t, paired.statistic) and close(pair.paired_df, len(d) - 1)
        assert close(pair.paired_p, paired.pvalue)
        assert close(pair.wilcoxon_statistic, wilcoxon.statistic)
        assert close(pair.wilcoxon_p, wilcoxon.pvalue)
        assert close(pair.welch_t, welch.statistic) and close(pair.welch_df, welch.df)
        assert close(pair.welch_p, welch.pvalue)
        assert close(pair.d_z, d.mean() / d.std(ddof=1))
        expected["paired"].append(paired.pvalue)
        expected["wilcoxon"].append(wilcoxon.pvalue)
        expected["welch"].append(welch.pvalue)
    for test, pvalues in expected.items():
        holm = multipletests(pvalues, method="holm")[1]
        assert all(close(getattr(p, f"{test}_p_holm"), h) for p, h in zip(pairs, holm, strict=True))


def test_welch_counts_everyone_and_the_paired_tests_only_those_with_both():
    ratings = simulate(seed=11, participants=10, phrases=3)
    # P00 never rated the RNN: they count for Welch on ground truth but not for the paired test.
    keep = ~((ratings.participant == "P00") & (ratings.condition == "rnn"))
    partial = Ratings(
        ratings.participant[keep],
        ratings.phrase[keep],
        ratings.condition[keep],
        ratings.score[keep],
        roles=ratings.roles,
    )
    pair = next(p for p in compare_pairs(partial) if (p.a, p.b) == ("ground_truth", "rnn"))
    assert (pair.n_paired, pair.n_a, pair.n_b) == (9, 10, 9)


def test_a_pair_without_spread_gives_nan_not_an_error():
    ratings = Ratings(["a", "a", "b", "b"], ["q"] * 4, ["x", "y"] * 2, [50.0, 50.0, 60.0, 60.0])
    (pair,) = compare_pairs(ratings)
    assert pair.mean_difference == 0
    assert math.isnan(pair.paired_p) and math.isnan(pair.wilcoxon_p) and math.isnan(pair.d_z)
    assert math.isnan(pair.paired_p_holm) and pair.follow_up_n is None
    assert close(pair.welch_p, 1.0)


def test_holm_skips_undefined_pvalues():
    # Pair (x, y) has no spread; Holm runs over the two defined pairs only.
    participants = ["a", "a", "a", "b", "b", "b", "c", "c", "c"]
    ratings = Ratings(
        participants,
        ["q"] * 9,
        ["x", "y", "z"] * 3,
        [50.0, 50.0, 10.0, 60.0, 60.0, 30.0, 55.0, 55.0, 12.0],
    )
    pairs = compare_pairs(ratings)
    assert math.isnan(pairs[0].paired_p_holm)
    holm = multipletests([pairs[1].paired_p, pairs[2].paired_p], method="holm")[1]
    assert close(pairs[1].paired_p_holm, holm[0]) and close(pairs[2].paired_p_holm, holm[1])


@pytest.mark.parametrize(("d_z", "n"), [(0.2, 12), (1.0, 18), (-0.7, 30), (4.0, 10), (0.0, 5)])
def test_the_dz_interval_inverts_the_noncentral_t(d_z, n):
    low, high = cohens_dz_ci(d_z, n)
    t, df = d_z * math.sqrt(n), n - 1
    assert close(stats.nct.cdf(t, df, low * math.sqrt(n)), 0.975)
    assert close(stats.nct.cdf(t, df, high * math.sqrt(n)), 0.025)
    # The same limits found independently, by a different root finder on the survival function.
    low_check = optimize.root_scalar(
        lambda c: stats.nct.sf(t, df, c) - 0.025, x0=t - 1, x1=t - 2, method="secant", xtol=1e-13
    ).root
    assert close(low, low_check / math.sqrt(n))
    assert low < d_z < high


def test_the_pairs_report_the_dz_interval(complete):
    for pair in compare_pairs(complete):
        low, high = cohens_dz_ci(pair.d_z, pair.n_paired)
        assert (pair.d_z_ci_low, pair.d_z_ci_high) == (low, high)


def test_the_dz_interval_needs_two_differences():
    with pytest.raises(ValueError, match="at least 2"):
        cohens_dz_ci(1.0, 1)


# --- power --------------------------------------------------------------------------------------


@pytest.mark.parametrize("d_z", [0.1, 0.3, 0.5, 0.8, 1.2, 2.0, -0.5])
@pytest.mark.parametrize("pairs", [1, 6])
def test_follow_up_n_is_statsmodels_solve_power_rounded_up(d_z, pairs):
    n = TTestPower().solve_power(effect_size=abs(d_z), alpha=0.05 / pairs, power=0.8)
    assert follow_up_sample_size(d_z, pairs) == math.ceil(n)


@pytest.mark.parametrize("d_z", [0.4, 1.0, 3.0, 6.0, 8.0, 12.0])
def test_follow_up_n_is_the_smallest_n_with_enough_power(d_z):
    n = follow_up_sample_size(d_z, 6)
    assert paired_power(d_z, n, 0.05 / 6) >= 0.8
    assert n == 2 or paired_power(d_z, n - 1, 0.05 / 6) < 0.8


def test_paired_power_is_statsmodels_power_where_that_is_defined():
    for d_z in (0.2, 0.5, 1.0, 2.0):
        for n in (3, 10, 40):
            expected = TTestPower().power(effect_size=d_z, nobs=n, alpha=0.01)
            if math.isfinite(expected):
                assert close(paired_power(d_z, n, 0.01), expected)


def test_no_study_detects_a_zero_effect():
    assert follow_up_sample_size(0.0, 6) is None
    assert follow_up_sample_size(math.nan, 6) is None
    with pytest.raises(ValueError, match="at least 1"):
        follow_up_sample_size(0.5, 0)


@pytest.mark.parametrize("d_z", [1e-17, -1e-9, 0.001])
def test_an_effect_too_small_to_follow_up_gets_no_size(d_z):
    """A d_z near 0 once sent the search to n of 10^35, where SciPy's t quantile raised."""
    assert follow_up_sample_size(d_z, 6) is None


def test_the_largest_follow_up_is_the_limit():
    n = TTestPower().solve_power(effect_size=0.0125, alpha=0.05, power=0.8)
    assert n < FOLLOW_UP_LIMIT  # about 50,000
    assert follow_up_sample_size(0.0125, 1) == math.ceil(n)
    assert follow_up_sample_size(0.008, 1) is None  # about 123,000


@pytest.mark.filterwarnings("ignore:Precision loss occurred:RuntimeWarning")
def test_two_conditions_rated_alike_give_a_report_pair_without_a_follow_up():
    """Differences whose mean is rounding noise: d_z is about 1e-14, the follow-up n is None."""
    differences = [0.1, -0.3, 0.2]  # sums to 0 in decimal, not quite in binary
    ratings = Ratings.from_records(
        [
            {"participant": p, "phrase": "p1", "condition": c, "score": score}
            for p, d in enumerate(differences)
            for c, score in (("A", 50 + d), ("B", 50))
        ]
    )
    (pair,) = compare_pairs(ratings)
    assert 0 < abs(pair.d_z) < 1e-12 and pair.follow_up_n is None


def test_the_pairs_use_alpha_over_the_number_of_pairs(complete):
    pairs = compare_pairs(complete)
    alpha = 0.05 / len(pairs)
    for pair in pairs:
        if abs(pair.d_z) < 4:  # beyond, solve_power fails (see the next test)
            n = TTestPower().solve_power(effect_size=abs(pair.d_z), alpha=alpha, power=0.8)
            assert pair.follow_up_n == max(2, math.ceil(n))
        assert paired_power(pair.d_z, pair.follow_up_n, alpha) >= 0.8
        assert paired_power(pair.d_z, pair.follow_up_n - 1, alpha) < 0.8


def test_solve_power_alone_fails_for_a_very_large_effect():
    """Why follow_up_sample_size checks solve_power's answer at whole n."""
    with pytest.warns(Warning, match="Failed to converge"):
        n = TTestPower().solve_power(effect_size=6.0, alpha=0.05 / 6, power=0.8)
    assert paired_power(6.0, 3, 0.05 / 6) < 0.8 <= paired_power(6.0, 4, 0.05 / 6)
    assert math.ceil(float(np.squeeze(n))) != 4 and follow_up_sample_size(6.0, 6) == 4


def test_the_follow_up_n_has_its_power_in_a_simulation():
    """Monte Carlo, seeded: 2000 paired studies of the computed size at Holm's strictest step."""
    d_z, pairs = 0.6, 6
    n, alpha = follow_up_sample_size(d_z, pairs), 0.05 / pairs
    differences = np.random.default_rng(2017).normal(d_z, 1.0, size=(2000, n))
    rejected = stats.ttest_1samp(differences, 0.0, axis=1).pvalue < alpha
    exact = TTestPower().power(effect_size=d_z, nobs=n, alpha=alpha)
    standard_error = math.sqrt(exact * (1 - exact) / 2000)
    assert exact >= 0.8
    assert abs(rejected.mean() - exact) < 4 * standard_error
    assert rejected.mean() > 0.8 - 4 * standard_error


# --- the condition model ------------------------------------------------------------------------


def test_a_complete_design_has_no_gaps(complete):
    assert design_gaps(complete) == []


def test_an_incomplete_design_says_what_is_missing(incomplete):
    (gap,) = design_gaps(incomplete)
    assert "112 of 336" in gap and "14 of 14 participants did not see every phrase" in gap


def test_the_anova_is_anovarm_and_its_condition_f_the_textbook_one(complete):
    import pandas as pd
    from statsmodels.stats.anova import AnovaRM

    rows = repeated_measures_anova(complete)
    frame = pd.DataFrame(
        {
            "participant": complete.participant.astype(str),
            "condition": complete.condition.astype(str),
            "phrase": complete.phrase.astype(str),
            "score": complete.score,
        }
    )
    table = AnovaRM(frame, "score", "participant", within=["condition", "phrase"]).fit().anova_table
    for row in rows:
        assert close(row.f_value, table.loc[row.effect, "F Value"])
        assert close(row.p, table.loc[row.effect, "Pr > F"])
        assert (row.num_df, row.den_df) == tuple(table.loc[row.effect, ["Num DF", "Den DF"]])

    # Condition's F by hand: SS_condition / SS_(condition x participant), over cell means.
    cube = frame.pivot_table("score", "participant", ["condition", "phrase"]).to_numpy()
    cube = cube.reshape(12, 4, 6)  # participant, condition, phrase
    by_pc = cube.mean(axis=2)
    grand = cube.mean()
    ss_c = 12 * 6 * ((by_pc.mean(axis=0) - grand) ** 2).sum()
    residual = by_pc - by_pc.mean(axis=0) - by_pc.mean(axis=1, keepdims=True) + grand
    ss_cs = 6 * (residual**2).sum()
    f_condition = (ss_c / 3) / (ss_cs / (3 * 11))
    assert close(rows[0].f_value, f_condition)
    assert close(rows[0].p, stats.f.sf(f_condition, 3, 33))


def test_the_anova_refuses_an_incomplete_design(incomplete):
    with pytest.raises(ValueError, match="complete design"):
        repeated_measures_anova(incomplete)


def test_the_model_is_the_anova_when_the_design_is_complete(complete):
    result = condition_model(complete)
    assert result.method == "anova_rm" and result.mixed is None
    assert "all 12 participants rated all 4 conditions of all 6 phrases" in result.reason
    assert [row.effect for row in result.anova] == ["condition", "phrase", "condition:phrase"]


def test_the_model_is_the_mixed_model_when_it_is_not(incomplete):
    result = condition_model(incomplete)
    assert result.method == "mixed_lm" and result.anova is None
    assert result.reason.startswith("incomplete design, so a mixed model instead of AnovaRM")
    assert result.mixed.n_ratings == len(incomplete) and result.mixed.baseline == "ground_truth"


def test_the_mixed_model_gives_the_closed_forms_of_a_balanced_design(complete):
    result = mixed_model(complete)
    # Balanced: the GLS estimates are the raw mean differences, whatever the variances.
    means = {c: complete.scores_of(c).mean() for c in complete.conditions}
    intercept, *differences = result.fixed_effects
    assert close(intercept.estimate, means["ground_truth"], 1e-8)
    for effect, condition in zip(differences, complete.conditions[1:], strict=True):
        assert effect.term == f"{condition} - ground_truth"
        assert close(effect.estimate, means[condition] - means["ground_truth"], 1e-8)
        assert close(effect.p, 2 * stats.norm.sf(abs(effect.estimate / effect.se)))

    # Balanced: REML's variances are the ANOVA (expected mean squares) estimates when positive.
    y = np.stack([complete.score[complete.participant == p] for p in complete.participants])
    P, Q, C = 12, 6, 4
    cube = np.empty((P, Q, C))
    for i, p in enumerate(complete.participants):
        for j, q in enumerate(complete.phrases):
            for k, c in enumerate(complete.conditions):
                mask = (
                    (complete.participant == p) & (complete.phrase == q) & (complete.condition == c)
                )
                cube[i, j, k] = complete.score[mask][0]
    grand = cube.mean()
    fitted = (
        cube.mean(axis=(1, 2))[:, None, None]
        + cube.mean(axis=(0, 2))[None, :, None]
        + cube.mean(axis=(0, 1))[None, None, :]
        - 2 * grand
    )
    ms_error = ((cube - fitted) ** 2).sum() / (P * Q * C - P - Q - C + 2)
    ms_participant = Q * C * ((cube.mean(axis=(1, 2)) - grand) ** 2).sum() / (P - 1)
    ms_phrase = P * C * ((cube.mean(axis=(0, 2)) - grand) ** 2).sum() / (Q - 1)
    assert y.size == P * Q * C
    assert close(result.residual_variance, ms_error, 1e-4)
    assert close(result.participant_variance, (ms_participant - ms_error) / (Q * C), 1e-3)
    assert close(result.phrase_variance, (ms_phrase - ms_error) / (P * C), 1e-3)
    assert result.converged


def test_the_mixed_model_is_statsmodels_mixedlm_with_crossed_components(incomplete):
    import warnings

    from statsmodels.regression.mixed_linear_model import MixedLM

    result = mixed_model(incomplete)
    c = incomplete.condition
    exog = np.column_stack(
        [np.ones(len(c))] + [(c == k).astype(float) for k in incomplete.conditions[1:]]
    )
    components = {
        "participant": {
            0: (incomplete.participant[:, None] == np.array(incomplete.participants)).astype(float)
        },
        "phrase": {0: (incomplete.phrase[:, None] == np.array(incomplete.phrases)).astype(float)},
    }
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore"
        )  # the dict form of exog_vc is deprecated, and converges the same
        fit = MixedLM(incomplete.score, exog, np.zeros(len(c)), exog_vc=components).fit(
            reml=True, method=["powell", "lbfgs"]
        )
    assert all(
        close(e.estimate, b) for e, b in zip(result.fixed_effects, fit.fe_params, strict=True)
    )
    assert close(result.participant_variance, fit.vcomp[0])
    assert close(result.residual_variance, fit.scale)
    k = exog.shape[1]
    b, v = fit.fe_params[1:], fit.cov_params()[1:k, 1:k]
    assert close(result.condition_chi2, b @ np.linalg.inv(v) @ b, 1e-7)
    assert close(result.condition_p, stats.chi2.sf(result.condition_chi2, k - 1))


# --- the report ---------------------------------------------------------------------------------


def test_the_report_holds_every_part(incomplete):
    result = report(incomplete, model=False)
    assert (result.n_participants, result.n_phrases, result.n_ratings) == (14, 6, len(incomplete))
    assert len(result.conditions) == 4 and len(result.pairs) == 6 and result.model is None


def test_the_caption_says_what_a_figure_is_computed_over(complete):
    assert (
        sample_caption(complete)
        == "12 participants, 288 ratings (6 phrases, 4 conditions), no exclusions"
    )
    fewer = complete.without(["P01", "P02"])
    caption = sample_caption(
        fewer,
        {"P01": ("study rule",), "P02": ("study rule", "BS.1534-3 reference rule")},
        note="SIMULATED ratings",
    )
    assert caption == (
        "10 participants, 240 ratings (6 phrases, 4 conditions), after excluding 2 participants "
        "(study rule: 2, BS.1534-3 reference rule: 1); SIMULATED ratings"
    )


def test_statistics_screening_and_plots_never_import_django():
    code = (
        "import sys; import evaluation.analysis.ratings, evaluation.analysis.conditions, "
        "evaluation.analysis.pairs, evaluation.analysis.condition_model, evaluation.analysis.clustered, "
        "evaluation.analysis.summary, evaluation.analysis.screening, evaluation.analysis.plots, "
        "evaluation.analysis.mushra_report, evaluation.analysis.exports, evaluation.analysis.simulation; "
        "sys.exit('django' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0


def test_welch_with_one_group_all_alike_is_exact_and_silent():
    import warnings

    from scipy import stats as scipy_stats

    from evaluation.analysis.pairs import compare_pairs
    from evaluation.analysis.ratings import Ratings

    records = [
        {"participant": p, "phrase": "x", "condition": c, "score": score}
        for p, (a, b) in {"p1": (60, 40), "p2": (60, 55), "p3": (60, 47)}.items()
        for c, score in (("a", a), ("b", b))
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (pair,) = compare_pairs(Ratings.from_records(records))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # SciPy's own, on the constant group
        expected = scipy_stats.ttest_ind([60, 60, 60], [40, 55, 47], equal_var=False)
    assert pair.welch_t == pytest.approx(expected.statistic, abs=1e-9)
    assert pair.welch_p == pytest.approx(expected.pvalue, abs=1e-9)


@pytest.fixture(scope="module")
def no_gc_collect():
    """multipletests runs gc.collect() on every call: over a test process's objects that is
    half a second a call, so the comparison below would take minutes. It changes no value."""
    import gc

    collect, gc.collect = gc.collect, lambda *args: 0
    yield
    gc.collect = collect


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 1.0, 0.05, math.nan])),
        min_size=0,
        max_size=12,
    )
)
def test_holm_is_statsmodels_holm_over_the_finite_pvalues(no_gc_collect, pvalues):
    from evaluation.analysis.pairs import holm

    adjusted = holm(pvalues)
    finite = [p for p in pvalues if not math.isnan(p)]
    expected = iter(multipletests(finite, method="holm")[1] if finite else [])
    for p, a in zip(pvalues, adjusted, strict=True):
        assert math.isnan(a) if math.isnan(p) else a == pytest.approx(next(expected), abs=1e-15)


# --- rank tests on exact values -----------------------------------------------------------------


def two_conditions(scores_a, scores_b, phrases: int) -> Ratings:
    """Ratings of conditions a and b, ``phrases`` per participant, from flat score lists."""
    rows = []
    for i, (score_a, score_b) in enumerate(zip(scores_a, scores_b, strict=True)):
        participant, phrase = f"P{i // phrases:02d}", f"q{i % phrases}"
        rows.append(
            {"participant": participant, "phrase": phrase, "condition": "a", "score": score_a}
        )
        rows.append(
            {"participant": participant, "phrase": phrase, "condition": "b", "score": score_b}
        )
    return Ratings.from_records(rows)


def test_the_signed_rank_test_sees_the_ties_of_means_of_nine_phrases():
    # Nine phrases a participant: every mean is a multiple of 1/9. Each of these participants
    # rates a 3 points over b on 3 phrases and on no other, so every difference is 1/3, but
    # computed in floats (mean a - mean b) they come out a few bits apart.
    rng = np.random.default_rng(3)
    scores_a, scores_b = [], []
    for _ in range(20):
        base = rng.integers(20, 90, 9)
        shift = np.array([3, 3, 3, 0, 0, 0, 0, 0, 0])
        scores_a += (base + rng.permutation(shift)).tolist()
        scores_b += base.tolist()
    ratings = two_conditions(scores_a, scores_b, 9)
    means = {c: means_by_mask(ratings, c) for c in ("a", "b")}
    floats = [means["a"][p] - means["b"][p] for p in sorted(means["a"])]
    assert len(set(floats)) > 1  # the floats break the tie ...
    (pair,) = compare_pairs(ratings)
    tied = stats.wilcoxon(np.full(20, 3))  # ... which the exact values keep: all 20 tied
    assert close(pair.wilcoxon_statistic, tied.statistic) and close(pair.wilcoxon_p, tied.pvalue)
    assert pair.wilcoxon_p != pytest.approx(stats.wilcoxon(floats).pvalue, rel=1e-3)


def test_w_of_a_tiny_tied_example_by_hand():
    # Differences 1, 1, -1, 2, 2, 3 (one phrase each): |d| ranks 1, 1, 1 -> 2 each (average of
    # 1..3), 2, 2 -> 4.5 each, 3 -> 6. W+ = 2 + 2 + 4.5 + 4.5 + 6 = 19, W- = 2; W = min = 2.
    # With ties SciPy (n <= 13) enumerates all 2^6 sign flips: P(W <= 2) two-sided counts the
    # flips whose W+ or W- is at most 2.
    (pair,) = compare_pairs(two_conditions([51, 51, 49, 52, 52, 53], [50] * 6, 1))
    assert pair.wilcoxon_statistic == 2.0
    ranks = [2, 2, 2, 4.5, 4.5, 6]
    extreme = 0
    for flips in range(2**6):
        plus = sum(r for k, r in enumerate(ranks) if flips >> k & 1)
        extreme += min(plus, sum(ranks) - plus) <= 2
    assert close(pair.wilcoxon_p, extreme / 2**6)


score_tables = st.integers(2, 5).flatmap(
    lambda phrases: st.tuples(
        st.just(phrases),
        st.lists(st.integers(0, 100), min_size=6 * phrases, max_size=6 * phrases),
        st.lists(st.integers(0, 100), min_size=6 * phrases, max_size=6 * phrases),
        st.floats(-1e-9, 1e-9, allow_nan=False),
        st.lists(
            st.floats(-1e-9, 1e-9, allow_nan=False), min_size=12 * phrases, max_size=12 * phrases
        ),
    )
)


@given(score_tables)
@settings(max_examples=60, deadline=None)
def test_float_noise_never_changes_a_rank_test(table):
    phrases, scores_a, scores_b, shift, noise = table
    clean = compare_pairs(two_conditions(scores_a, scores_b, phrases))[0]
    n = len(scores_a)
    shifted = two_conditions([s + shift for s in scores_a], [s + shift for s in scores_b], phrases)
    noisy = two_conditions(
        [s + e for s, e in zip(scores_a, noise[:n], strict=True)],
        [s + e for s, e in zip(scores_b, noise[n:], strict=True)],
        phrases,
    )
    for other in (compare_pairs(shifted)[0], compare_pairs(noisy)[0]):
        assert other.wilcoxon_statistic == clean.wilcoxon_statistic or (
            math.isnan(other.wilcoxon_statistic) and math.isnan(clean.wilcoxon_statistic)
        )
        assert other.wilcoxon_p == clean.wilcoxon_p or (
            math.isnan(other.wilcoxon_p) and math.isnan(clean.wilcoxon_p)
        )
    ratings = two_conditions(scores_a, scores_b, phrases)
    exact = integer_differences(ratings, "a", "b", ratings.participants)
    if np.any(exact != 0):
        expected = stats.wilcoxon(exact)
        assert close(clean.wilcoxon_statistic, expected.statistic)
        assert close(clean.wilcoxon_p, expected.pvalue)
