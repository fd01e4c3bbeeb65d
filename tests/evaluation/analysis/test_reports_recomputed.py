"""Every figure of every design's report, recomputed from the long rows alone and compared at 1e-9.

SIMULATED participants (30 a design, evaluation.analysis.simulation), never people. Each report
is built as the report page builds it and read back as its JSON-ready dict (``to_dict``); every
number in it is then recomputed here with SciPy, statsmodels and NumPy, written out separately:
nothing here calls the ratings statistics (evaluation.analysis.pairs and its siblings) or the
design modules' statistics. The Wilcoxon test runs on integer differences (score sums times a
common denominator), so its ties are the real ones; the simulated scores have many.
"""

import functools
import math
from itertools import combinations

import numpy as np
import pytest
from scipy import integrate, optimize, special, stats
from scipy.sparse.csgraph import connected_components
from statsmodels.discrete.discrete_model import Logit

from evaluation.analysis import (
    acr_report,
    appropriateness_report,
    mushra_report,
    pairwise_report,
    simulation,
)
from tests.evaluation.analysis.formulas import clustered_share, holm, sign_test_p

pytestmark = pytest.mark.slow  # about 30 s on a loaded machine: integrations, 200 bootstrap fits
N_PARTICIPANTS = 30
TOL = 1e-9
CONDITIONS = ["ground_truth", "rnn", "random_rnn", "encoder_decoder"]
ROLES = {"ground_truth": "reference", "rnn": "system", "random_rnn": "system",
         "encoder_decoder": "system"}  # fmt: skip


def same(value, expected):
    """Equal at 1e-9, NaN (None in the dict) matching NaN."""
    if expected is None or (isinstance(expected, float) and math.isnan(expected)):
        return value is None or (isinstance(value, float) and math.isnan(value))
    return value == pytest.approx(expected, rel=TOL, abs=TOL)


def check(checked: list, name: str, value, expected) -> None:
    assert same(value, expected), f"{name}: report {value!r}, recomputed {expected!r}"
    checked.append(name)


# --- the rows ---------------------------------------------------------------------------------


def rating_rows(category: bool, seed: int) -> list[dict]:
    """30 SIMULATED participants x 9 phrases x 4 conditions, as Experiment.rating_rows reads
    them: 0-100 scores, or (``category``) the five ACR categories."""
    rng = np.random.default_rng(seed)
    means = simulation.condition_means([(c, ROLES[c]) for c in CONDITIONS])
    rows = []
    for person in range(N_PARTICIPANTS):
        pages = simulation.simulate_pages(rng, means, "ground_truth", 9)
        for position, page in enumerate(pages, start=1):
            for condition, score in page.scores.items():
                rows.append({
                    "participant": f"simulated-{person:03d}", "phrase": f"phrase-{position:02d}",
                    "condition": condition, "role": ROLES[condition], "position": position,
                    "score": simulation.category_for(score) if category else score,
                    "time_on_page_s": page.extra_s, "simulated": True,
                })  # fmt: skip
    return rows


# --- MUSHRA and ACR: the rating statistics ------------------------------------------------------


def rating_tables(rows):
    """{(participant, condition): [scores]}, participants and phrases in order."""
    own = {}
    for row in rows:
        own.setdefault((row["participant"], row["condition"]), []).append(row["score"])
    people = list(dict.fromkeys(row["participant"] for row in rows))
    return own, people


def chi2_density(v: float, df: int) -> float:
    """The chi-squared density, written out (``stats.chi2.pdf`` is the same function, but its
    per-call overhead made the integrations below most of this module's time)."""
    if v <= 0:
        return 0.0
    k = df / 2
    return math.exp((k - 1) * math.log(v) - v / 2 - k * math.log(2) - math.lgamma(k))


def nct_cdf_by_integration(t: float, df: int, ncp: float) -> float:
    """P(T <= t) for T = (Z + ncp) / sqrt(V / df), V chi-squared with df: the normal cdf
    integrated over V's density (SciPy's nct answers NaN far in its tails)."""
    return integrate.quad(
        lambda v: special.ndtr(t * math.sqrt(v / df) - ncp) * chi2_density(v, df),
        0, np.inf, limit=200, epsabs=1e-14, epsrel=1e-12,
    )[0]  # fmt: skip


# Cached: a report's figures before and after screening are the same pairs when nobody is
# excluded, and the same inputs give the same recomputation.
@functools.cache
def dz_interval(d_z: float, n: int) -> tuple[float, float]:
    """Steiger and Fouladi's interval: the ncp at which P(T <= t) is 0.975 and 0.025, over
    sqrt(n)."""
    t, df = d_z * math.sqrt(n), n - 1
    width = 10 + abs(t)

    def ncp_at(target: float) -> float:
        return optimize.brentq(
            lambda ncp: nct_cdf_by_integration(t, df, ncp) - target,
            t - width, t + width, xtol=1e-13,
        )  # fmt: skip

    return ncp_at(0.975) / math.sqrt(n), ncp_at(0.025) / math.sqrt(n)


def power_by_integration(d_z: float, n: int, alpha: float) -> float:
    """Two-sided power of the one-sample t-test: T = (Z + ncp) / sqrt(V / df), V chi-squared,
    so P(|T| > c) integrates normal tails over V's density (no noncentral t, whose far tail
    SciPy answers with NaN)."""
    df, ncp = n - 1, d_z * math.sqrt(n)
    c = stats.t.ppf(1 - alpha / 2, df)

    def tails(v):
        scale = c * math.sqrt(v / df)
        return (special.ndtr(ncp - scale) + special.ndtr(-scale - ncp)) * chi2_density(v, df)

    return integrate.quad(tails, 0, np.inf, limit=200)[0]


@functools.cache
def follow_up(d_z: float, pairs: int) -> int | None:
    """The smallest n >= 2 with 80 % power at 0.05 / pairs (None for no effect)."""
    if not math.isfinite(d_z) or d_z == 0:
        return None
    n = 2
    while power_by_integration(abs(d_z), n, 0.05 / pairs) < 0.8:
        n += 1
    return n


def textbook_anova(rows, people) -> dict:
    """F, dfs and p of condition, phrase and their interaction, a two-way within-subject ANOVA
    from sums of squares, with AnovaRM's effect names."""
    phrases = sorted({row["phrase"] for row in rows})
    y = np.zeros((len(people), len(CONDITIONS), len(phrases)))
    for row in rows:
        y[people.index(row["participant"]), CONDITIONS.index(row["condition"]),
          phrases.index(row["phrase"])] = row["score"]  # fmt: skip
    s, a, b = y.shape
    grand = y.mean()
    m_s, m_a, m_b = y.mean(axis=(1, 2)), y.mean(axis=(0, 2)), y.mean(axis=(0, 1))
    m_sa, m_sb, m_ab = y.mean(axis=2), y.mean(axis=1), y.mean(axis=0)
    ss_a = s * b * ((m_a - grand) ** 2).sum()
    ss_b = s * a * ((m_b - grand) ** 2).sum()
    ss_sa = b * ((m_sa - m_s[:, None] - m_a[None, :] + grand) ** 2).sum()
    ss_sb = a * ((m_sb - m_s[:, None] - m_b[None, :] + grand) ** 2).sum()
    ss_ab = s * ((m_ab - m_a[:, None] - m_b[None, :] + grand) ** 2).sum()
    residual = (y - m_sa[:, :, None] - m_sb[:, None, :] - m_ab[None] + m_s[:, None, None]
                + m_a[None, :, None] + m_b[None, None, :] - grand)  # fmt: skip
    ss_sab = (residual**2).sum()
    result = {}
    for name, ss, df, error, df_error in (
        ("condition", ss_a, a - 1, ss_sa, (a - 1) * (s - 1)),
        ("phrase", ss_b, b - 1, ss_sb, (b - 1) * (s - 1)),
        ("condition:phrase", ss_ab, (a - 1) * (b - 1), ss_sab, (a - 1) * (b - 1) * (s - 1)),
    ):
        f = (ss / df) / (error / df_error)
        result[name] = (f, df, df_error, stats.f.sf(f, df, df_error))
    return result


def check_rating_report(data: dict, rows: list) -> list:
    """Recompute every figure of a MUSHRA or ACR report's dict from its rating ``rows`` (every
    participant rated every condition of every phrase they saw); the names checked."""
    checked = []
    own, people = rating_tables(rows)
    check(checked, "n_participants", data["n_participants"], len(people))
    check(checked, "n_ratings", data["n_ratings"], len(rows))
    parts = [data["before"]] + ([data["after"]] if data["after"] else [])
    for part in parts:
        assert [c["condition"] for c in part["conditions"]] == CONDITIONS
        for c in part["conditions"]:
            name = c["condition"]
            scores = np.array([row["score"] for row in rows if row["condition"] == name], float)
            means = np.array([np.mean(own[p, name]) for p in people])
            q1, median, q3 = np.percentile(scores, [25, 50, 75])
            ci = stats.t.interval(0.95, len(means) - 1, means.mean(), stats.sem(means))
            for key, expected in (
                ("n_participants", len(means)), ("n_ratings", len(scores)),
                ("mean", scores.mean()), ("sd", scores.std(ddof=1)),
                ("variance", scores.var(ddof=1)), ("median", median), ("q1", q1), ("q3", q3),
                ("iqr", q3 - q1), ("participant_mean", means.mean()),
                ("participant_sd", means.std(ddof=1)), ("ci_low", ci[0]), ("ci_high", ci[1]),
            ):  # fmt: skip
                check(checked, f"{name}.{key}", c[key], expected)
        expected_p = {"paired": [], "wilcoxon": [], "welch": []}
        for pair in part["pairs"]:
            a, b = pair["a"], pair["b"]
            x = np.array([np.mean(own[p, a]) for p in people])
            y = np.array([np.mean(own[p, b]) for p in people])
            d = x - y
            # Exact: each difference of means times the common denominator of the counts, an
            # integer built from the integer score sums.
            common = math.lcm(*(len(own[p, c]) for p in people for c in (a, b)))
            integer = np.array([
                sum(own[p, a]) * (common // len(own[p, a]))
                - sum(own[p, b]) * (common // len(own[p, b]))
                for p in people
            ])  # fmt: skip
            assert np.allclose(integer / common, d)
            paired, welch = stats.ttest_rel(x, y), stats.ttest_ind(x, y, equal_var=False)
            wilcoxon = stats.wilcoxon(integer)
            ci = stats.t.interval(0.95, len(d) - 1, d.mean(), stats.sem(d))
            d_z = d.mean() / d.std(ddof=1)
            low, high = dz_interval(d_z, len(d))
            for key, expected in (
                ("n_paired", len(d)), ("n_a", len(x)), ("n_b", len(y)),
                ("mean_difference", d.mean()), ("difference_ci_low", ci[0]),
                ("difference_ci_high", ci[1]), ("paired_t", paired.statistic),
                ("paired_df", len(d) - 1), ("paired_p", paired.pvalue),
                ("wilcoxon_statistic", wilcoxon.statistic), ("wilcoxon_p", wilcoxon.pvalue),
                ("welch_t", welch.statistic), ("welch_df", welch.df), ("welch_p", welch.pvalue),
                ("d_z", d_z), ("d_z_ci_low", low), ("d_z_ci_high", high),
                ("follow_up_n", follow_up(d_z, len(part["pairs"]))),
            ):  # fmt: skip
                check(checked, f"{a}-{b}.{key}", pair[key], expected)
            expected_p["paired"].append(paired.pvalue)
            expected_p["wilcoxon"].append(wilcoxon.pvalue)
            expected_p["welch"].append(welch.pvalue)
        for test, pvalues in expected_p.items():
            for pair, adjusted in zip(part["pairs"], holm(pvalues), strict=True):
                check(checked, f"{pair['a']}-{pair['b']}.{test}_p_holm", pair[f"{test}_p_holm"],
                      adjusted)  # fmt: skip
        model = part["model"]
        assert model["method"] == "anova_rm"
        anova = textbook_anova(rows, people)
        for row in model["anova"]:
            f, df, df_error, p = anova[row["effect"]]
            check(checked, f"anova.{row['effect']}.f", row["f_value"], f)
            check(checked, f"anova.{row['effect']}.df", row["num_df"], df)
            check(checked, f"anova.{row['effect']}.den_df", row["den_df"], df_error)
            check(checked, f"anova.{row['effect']}.p", row["p"], p)
    return checked


def test_every_figure_of_the_mushra_report_is_recomputed():
    rows = rating_rows(category=False, seed=11)
    results = mushra_report.build_report(rows, mushra_report.ScreeningSettings(), figures=False,
                                  conditions=CONDITIONS)  # fmt: skip
    data = mushra_report.to_dict(results)
    checked = check_rating_report(data, rows)
    assert len(checked) > 350  # 190 figures before and after screening (no one excluded)
    # The simulated scores tie: the rank test must have met ties and still agreed.
    differences = [
        [sum(r["score"] for r in rows if (r["participant"], r["condition"]) == (p, c))
         for p in {r["participant"] for r in rows}]
        for c in CONDITIONS
    ]  # fmt: skip
    ties = [len(set(np.abs(np.subtract(a, b)))) < N_PARTICIPANTS
            for a, b in combinations(differences, 2)]  # fmt: skip
    assert any(ties)


def test_every_figure_of_the_acr_report_is_recomputed():
    rows = rating_rows(category=True, seed=12)
    results = acr_report.build_acr_report(rows, CONDITIONS, figures=False)
    data = mushra_report.to_dict(results)
    checked = check_rating_report(data, rows)
    assert len(checked) > 250
    assert "attention checks do apply" in data["screening_notes"][0]


# --- pairwise preference ----------------------------------------------------------------------


def logit_strengths(wins: list[tuple[int, int]], n: int) -> np.ndarray:
    """Bradley-Terry strengths as a logistic regression without intercept (the first strength
    fixed at 0), centred: each answer a row with +1 for the winner and -1 for the loser, half the
    rows flipped so that both outcomes occur."""
    design, outcome = [], []
    for k, (winner, loser) in enumerate(wins):
        x = np.zeros(n)
        first, second = (winner, loser) if k % 2 == 0 else (loser, winner)
        x[first], x[second] = 1, -1
        design.append(x[1:])
        outcome.append(1.0 if k % 2 == 0 else 0.0)
    fit = Logit(np.array(outcome), np.array(design)).fit(disp=0, method="newton", tol=1e-13,
                                                         maxiter=200)  # fmt: skip
    strengths = np.concatenate([[0.0], fit.params])
    return strengths - strengths.mean()


def test_every_figure_of_the_pairwise_report_is_recomputed():
    strengths = simulation.strengths_from_means(simulation.DEFAULT_MEANS)
    rows = simulation.simulate_pair_answers(strengths, N_PARTICIPANTS, 12, seed=13)
    n_resamples = 200
    results = pairwise_report.build_pairwise_report(rows, CONDITIONS, figures=False,
                                                    n_resamples=n_resamples, seed=0)  # fmt: skip
    data = pairwise_report.to_dict(results)
    checked = []
    check(checked, "n_participants", data["n_participants"], N_PARTICIPANTS)
    check(checked, "n_answers", data["n_answers"], len(rows))
    expected_p = []
    for pair in data["preferences"]:
        a, b = pair["a"], pair["b"]
        mine = [r for r in rows if {r["left"], r["right"]} == {a, b}]
        values = [r["answer"] if r["left"] == a else -r["answer"] for r in mine]
        people = sorted({r["participant"] for r in mine})
        nets = [sum(np.sign(v) for r, v in zip(mine, values, strict=True) if r["participant"] == p)
                for p in people]  # fmt: skip
        up, down = sum(n > 0 for n in nets), sum(n < 0 for n in nets)
        share, low, high = clustered_share(
            [(r["participant"], v > 0) for r, v in zip(mine, values, strict=True) if v]
        )
        for key, expected in (
            ("n", len(mine)), ("prefer_a", sum(v > 0 for v in values)),
            ("prefer_b", sum(v < 0 for v in values)), ("ties", sum(v == 0 for v in values)),
            ("share_a", share), ("share_low", low), ("share_high", high),
            ("n_participants", len(people)), ("participants_a", up), ("participants_b", down),
            ("participants_even", len(people) - up - down), ("sign_p", sign_test_p(up, up + down)),
        ):  # fmt: skip
            check(checked, f"{a}-{b}.{key}", pair[key], expected)
        expected_p.append(sign_test_p(up, up + down))
        i, j = CONDITIONS.index(a), CONDITIONS.index(b)
        check(checked, f"win_share[{a}][{b}]", data["win_share"][i][j], share)
        check(checked, f"win_share[{b}][{a}]", data["win_share"][j][i], 1 - share)
        decided = sum(v != 0 for v in values)
        check(checked, f"win_counts[{a}][{b}]", data["win_counts"][i][j], decided)
        check(checked, f"win_counts[{b}][{a}]", data["win_counts"][j][i], decided)
    for pair, adjusted in zip(data["preferences"], holm(expected_p), strict=True):
        check(checked, f"{pair['a']}-{pair['b']}.sign_p_holm", pair["sign_p_holm"], adjusted)

    index = {c: k for k, c in enumerate(CONDITIONS)}
    wins_of = {}
    for r in rows:
        if r["answer"]:
            won = (r["left"], r["right"]) if r["answer"] > 0 else (r["right"], r["left"])
            wins_of.setdefault(r["participant"], []).append((index[won[0]], index[won[1]]))
    fitted = logit_strengths([w for p in wins_of for w in wins_of[p]], len(CONDITIONS))
    for c in CONDITIONS:
        check(checked, f"strength[{c}]", data["strengths"][c], fitted[index[c]])
    # The bootstrap: the same participant resamples (NumPy's generator, seed 0, as documented),
    # each fitted here by statsmodels where its win graph is strongly connected.
    people = list(dict.fromkeys(r["participant"] for r in rows))
    rng = np.random.default_rng(0)
    draws, failed = [], 0
    for _ in range(n_resamples):
        chosen = rng.integers(0, len(people), len(people))
        wins = [w for k in chosen for w in wins_of.get(people[k], [])]
        graph = np.zeros((len(CONDITIONS), len(CONDITIONS)))
        for winner, loser in wins:
            graph[winner, loser] = 1
        if connected_components(graph, directed=True, connection="strong")[0] != 1:
            failed += 1
            continue
        draws.append(logit_strengths(wins, len(CONDITIONS)))
    low, high = np.percentile(np.array(draws), [2.5, 97.5], axis=0)
    check(checked, "bootstrap_failed", data["bootstrap_failed"], failed)
    for c in CONDITIONS:
        check(checked, f"interval[{c}].low", data["intervals"][c]["low"], low[index[c]])
        check(checked, f"interval[{c}].high", data["intervals"][c]["high"], high[index[c]])
    assert len(checked) > 100


# --- speech appropriateness -------------------------------------------------------------------


def test_every_figure_of_the_appropriateness_report_is_recomputed():
    preference = {c: simulation.DEFAULT_MATCHED[c] for c in CONDITIONS}
    rows = simulation.simulate_appropriateness_answers(preference, N_PARTICIPANTS, 9, seed=14)
    results = appropriateness_report.build_appropriateness_report(rows, CONDITIONS, figures=False)
    data = appropriateness_report.to_dict(results)
    checked = []
    check(checked, "n_participants", data["n_participants"], N_PARTICIPANTS)
    check(checked, "n_answers", data["n_answers"], len(rows))
    own = {}
    for r in rows:
        own.setdefault((r["participant"], r["condition"]), []).append(r["score"])
    expected_p = []
    for c in data["by_condition"]:
        name = c["condition"]
        mine = [r for r in rows if r["condition"] == name]
        scores = np.array([r["score"] for r in mine])
        people = sorted({r["participant"] for r in mine})
        mas = np.array([np.mean(own[p, name]) for p in people])
        ci = stats.t.interval(0.95, len(mas) - 1, mas.mean(), stats.sem(mas))
        share, low, high = clustered_share([(r["participant"], r["score"] > 0) for r in mine
                                            if r["score"]])  # fmt: skip
        nets = [sum(np.sign(own[p, name])) for p in people]
        up, down = sum(n > 0 for n in nets), sum(n < 0 for n in nets)
        for key, expected in (
            ("n", len(scores)), ("n_participants", len(people)), ("mas", mas.mean()),
            ("mas_low", ci[0]), ("mas_high", ci[1]), ("prefer_matched", (scores > 0).sum()),
            ("prefer_mismatched", (scores < 0).sum()), ("ties", (scores == 0).sum()),
            ("share_matched", share), ("share_low", low), ("share_high", high),
            ("participants_matched", up), ("participants_mismatched", down),
            ("participants_even", len(people) - up - down),
            ("binomial_p", sign_test_p(up, up + down)),
        ):  # fmt: skip
            check(checked, f"{name}.{key}", c[key], expected)
        expected_p.append(sign_test_p(up, up + down))
    for c, adjusted in zip(data["by_condition"], holm(expected_p), strict=True):
        check(checked, f"{c['condition']}.binomial_p_holm", c["binomial_p_holm"], adjusted)
    paired_p = []
    for pair in data["pairs"]:
        a, b = pair["a"], pair["b"]
        both = sorted({p for p, c in own if c == a} & {p for p, c in own if c == b})
        x = np.array([np.mean(own[p, a]) for p in both])
        y = np.array([np.mean(own[p, b]) for p in both])
        test = stats.ttest_rel(x, y)
        for key, expected in (
            ("n_paired", len(both)), ("mean_difference", (x - y).mean()),
            ("paired_t", test.statistic), ("paired_p", test.pvalue),
        ):  # fmt: skip
            check(checked, f"{a}-{b}.{key}", pair[key], expected)
        paired_p.append(test.pvalue)
    for pair, adjusted in zip(data["pairs"], holm(paired_p), strict=True):
        check(checked, f"{pair['a']}-{pair['b']}.paired_p_holm", pair["paired_p_holm"], adjusted)
    assert len(checked) > 80
