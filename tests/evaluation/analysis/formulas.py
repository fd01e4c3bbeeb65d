"""Textbook formulas the statistics tests recompute figures with, independently of the code
under test (which calls statsmodels for them)."""


def holm(pvalues: list[float]) -> list[float]:
    order = sorted(range(len(pvalues)), key=lambda i: pvalues[i])
    adjusted, running = [0.0] * len(pvalues), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(pvalues) - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted


def sign_test_p(k: int, n: int) -> float:
    """Two-sided exact binomial p of k out of n against 1/2: the probability of the outcomes no
    likelier than k."""
    from scipy import stats

    pmf = [stats.binom.pmf(i, n, 0.5) for i in range(n + 1)]
    return min(1.0, float(sum(p for p in pmf if p <= pmf[k] * (1 + 1e-7))))


def clustered_share(outcomes: list[tuple[object, bool]], confidence: float = 0.95):
    """``(share, low, high)`` of ``(participant, success)`` outcomes: the intercept of an OLS
    of the success indicator with statsmodels' cluster-robust covariance (participants the
    clusters, t on G - 1 df), the interval clipped to [0, 1]."""
    import numpy as np
    from statsmodels.regression.linear_model import OLS

    groups = np.unique([str(p) for p, _ in outcomes], return_inverse=True)[1]
    y = np.array([float(s) for _, s in outcomes])
    fit = OLS(y, np.ones((len(y), 1))).fit(
        cov_type="cluster", cov_kwds={"groups": groups}, use_t=True
    )
    low, high = fit.conf_int(alpha=1 - confidence)[0]
    return float(fit.params[0]), max(0.0, float(low)), min(1.0, float(high))
