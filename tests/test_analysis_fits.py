"""Fits (lmpnet.analysis.fits): QQ data, goodness of fit, ranking of four laws, bad samples."""

from __future__ import annotations

import doctest
import warnings

import numpy as np
import pytest
from scipy import stats

import lmpnet.analysis.fits
from lmpnet.analysis.fits import (
    LAWS,
    MIN_SAMPLE,
    fitted_params,
    goodness_of_fit,
    qq,
    rank,
    spread_problem,
)
from lmpnet.errors import ParameterError

# Realistic shapes: bond lengths / stretches near 1 with 20-30 % spread, pore areas skewed.
DRAWS = {
    "normal": [lambda g, n: g.normal(1.0, 0.2, n), lambda g, n: g.normal(-3.0, 5.0, n)],
    "lognormal": [
        lambda g, n: g.lognormal(0.0, 0.3, n),
        lambda g, n: g.lognormal(0.0, 1.0, n),
        lambda g, n: g.lognormal(2.0, 0.15, n),
    ],
    "exponential": [lambda g, n: g.exponential(1.0, n), lambda g, n: 0.5 + g.exponential(0.3, n)],
    "uniform": [lambda g, n: g.uniform(0.5, 1.5, n), lambda g, n: g.uniform(-2.0, 1.0, n)],
}
CASES = [(law, k) for law, draws in DRAWS.items() for k in range(len(draws))]


def sample(law: str, case: int, seed: int, n: int = 3000) -> np.ndarray:
    return DRAWS[law][case](np.random.default_rng(seed), n)


@pytest.mark.parametrize(("law", "case"), CASES)
def test_each_law_is_ranked_first_for_its_own_samples(law, case):
    for seed in range(5):
        ranking = rank(sample(law, case, seed))
        assert ranking.best == law, ranking.table()


@pytest.mark.parametrize("law", LAWS)
def test_ranking_at_the_size_of_one_realization(law):
    ranking = rank(sample(law, 0, seed=11, n=8485))
    assert ranking.best == law
    assert set(ranking.best_by.values()) == {law}  # every figure agrees at this size


def test_fitted_params_are_scipy_maximum_likelihood():
    x = sample("lognormal", 0, seed=1)
    expected = {
        "normal": dict(zip(("loc", "scale"), stats.norm.fit(x), strict=True)),
        "lognormal": dict(zip(("s", "loc", "scale"), stats.lognorm.fit(x, floc=0), strict=True)),
        "exponential": dict(zip(("loc", "scale"), stats.expon.fit(x), strict=True)),
        "uniform": dict(zip(("loc", "scale"), stats.uniform.fit(x), strict=True)),
    }
    for law in LAWS:
        got = fitted_params(x, law)
        assert got.keys() == expected[law].keys()
        np.testing.assert_allclose(list(got.values()), list(expected[law].values()), rtol=1e-5)


def test_qq_data():
    x = sample("normal", 0, seed=2, n=500)
    q = qq(x, "normal")
    n = len(x)
    np.testing.assert_allclose(q.probabilities, (np.arange(1, n + 1) - 0.5) / n)
    np.testing.assert_array_equal(q.sample, np.sort(x))
    # scipy's normal quantiles at the Hazen positions, with the ML parameters (std ddof = 0).
    hazen = (np.arange(1, n + 1) - 0.5) / n
    np.testing.assert_allclose(q.theoretical, stats.norm(x.mean(), x.std()).ppf(hazen))
    assert q.correlation == pytest.approx(np.corrcoef(q.theoretical, q.sample)[0, 1])
    assert q.slope == pytest.approx(1.0, abs=0.05) and q.intercept == pytest.approx(0, abs=0.05)
    assert q.plotting_positions == "(i - 0.5) / n" and q.n == n
    assert q.label.startswith("normal (loc=")
    # A sample that is exactly the quantiles of a law lies on a straight line.
    p = (np.arange(1, 201) - 0.5) / 200
    assert qq(stats.expon.ppf(p), "exponential").correlation == pytest.approx(1.0, abs=1e-12)
    assert qq(stats.uniform.ppf(p, 3, 2), "uniform").correlation == pytest.approx(1.0, abs=1e-12)


def test_anderson_darling_matches_scipy():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # scipy >= 1.17 asks for a p-value method
        x = sample("lognormal", 0, seed=3)
        assert goodness_of_fit(x, "normal").ad_statistic == pytest.approx(
            stats.anderson(x, "norm").statistic, rel=1e-10
        )
        assert goodness_of_fit(x, "lognormal").ad_statistic == pytest.approx(
            stats.anderson(np.log(x), "norm").statistic, rel=1e-10
        )
        xs = np.sort(x)
        assert goodness_of_fit(x, "exponential").ad_statistic == pytest.approx(
            stats.anderson(xs[1:] - xs[0], "expon").statistic, rel=1e-10
        )


@pytest.mark.parametrize("law", LAWS)
def test_anderson_darling_rejects_about_5_percent_of_true_samples(law):
    n_samples = 300
    rejected = sum(
        goodness_of_fit(sample(law, 0, seed, n=60), law).ad_rejected for seed in range(n_samples)
    )
    assert 0.01 < rejected / n_samples < 0.10


def test_goodness_of_fit_figures():
    x = sample("exponential", 0, seed=4)
    good, bad = goodness_of_fit(x, "exponential"), goodness_of_fit(x, "uniform")
    assert good.qq_correlation > 0.99 > bad.qq_correlation
    assert good.ks_statistic < bad.ks_statistic and good.ks_pvalue > 0.05 > bad.ks_pvalue
    assert good.ad_statistic < good.ad_critical < bad.ad_statistic
    assert not good.rejected and bad.verdict == "rejected by KS, AD"
    assert good.qq.law == "exponential" and good.n == len(x)
    assert good.distribution.mean() == pytest.approx(x.mean())
    assert "exponential (loc=" in good.summary()


def test_ranking_api():
    x = sample("uniform", 0, seed=5)
    ranking = rank(x)
    assert ranking.laws[0] == "uniform" and set(ranking.laws) == set(LAWS)
    excess = [f.ad_excess for f in ranking.fits]
    assert excess == sorted(excess)
    assert ranking["normal"].law == "normal"
    table = ranking.table()
    assert table.startswith("| rank | law |")
    assert all(f"| {law} |" in table for law in LAWS)
    assert "Anderson-Darling" in table and "optimistic" in table
    assert "best='uniform'" in repr(ranking)
    assert rank(x, laws=("normal", "exponential")).laws == ("normal", "exponential")


def test_ranking_says_when_every_law_is_rejected():
    # A sharp peak with wide tails (like relaxed bond lengths): no law of the four fits.
    g = np.random.default_rng(6)
    x = np.concatenate([g.normal(1.0, 0.01, 2700), g.uniform(0.2, 1.8, 300)])
    ranking = rank(x)
    assert ranking.all_rejected
    assert "only the least bad" in ranking.table()


def test_ranking_skips_lognormal_for_non_positive_data():
    x = sample("normal", 1, seed=7)  # mean -3: mostly negative
    ranking = rank(x)
    assert "lognormal" not in ranking.laws and ranking.best == "normal"
    assert "positive" in ranking.skipped["lognormal"]
    assert "Skipped lognormal" in ranking.table()
    with pytest.raises(KeyError, match="positive"):
        ranking["lognormal"]
    with pytest.raises(ParameterError, match="lognormal law needs positive data"):
        goodness_of_fit(x, "lognormal")
    with pytest.raises(ParameterError, match="no law applies"):
        rank(x, laws=("lognormal",))
    zero = np.abs(sample("normal", 0, seed=8))
    zero[3] = 0.0
    assert "1 value(s) <= 0" in rank(zero).skipped["lognormal"]


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.arange(MIN_SAMPLE - 1.0), "19 value.s.; at least 20"),
        ([], "0 value.s.; at least 20"),
        (np.full(100, 1.0), r"constant \(all 100 values = 1.0 to within 0,"),
        # Round-off around one value (class I relaxed to the lattice) is no spread either.
        (1.0 + 1e-12 * np.random.default_rng(0).standard_normal(100),
         r"constant \(all 100 values = 1.0000000000\d* to within [0-9.e-]+, relative"),
        (np.r_[np.arange(50.0), np.nan], r"1 non-finite value.s. \(first: sample\[50\] = nan\)"),
        (np.r_[np.arange(50.0), np.inf, -np.inf], "2 non-finite"),
        (np.ones((30, 2)), r"sample.shape = \(30, 2\); expected a 1D sample"),
    ],
    ids=["tiny", "empty", "constant", "round-off", "nan", "inf", "2d"],
)
def test_bad_samples_raise_naming_the_problem(bad, message):
    with pytest.raises(ParameterError, match=message):
        rank(bad)
    with pytest.raises(ParameterError, match=message):
        qq(bad, "normal")
    with pytest.raises(ParameterError, match=message):
        goodness_of_fit(bad, "uniform")


def test_bad_laws():
    x = sample("normal", 0, seed=9)
    with pytest.raises(ParameterError, match="law = 'gamma'; expected one of normal"):
        qq(x, "gamma")
    with pytest.raises(ParameterError, match="repeats"):
        rank(x, laws=("normal", "normal"))
    with pytest.raises(ParameterError, match="empty"):
        rank(x, laws=())
    assert issubclass(ParameterError, ValueError)


def test_docstring_examples():
    result = doctest.testmod(lmpnet.analysis.fits, raise_on_error=False)
    assert result.attempted > 0 and result.failed == 0


def test_a_spread_just_above_round_off_is_ranked():
    """The constant-sample rule is relative (CONSTANT_RTOL = 1e-8 of the largest value): a
    spread 100 times above it is a sample, 100 times below it is not."""
    from lmpnet.analysis.fits import CONSTANT_RTOL

    noise = np.random.default_rng(1).standard_normal(200)
    assert spread_problem(5.0 + 5.0 * 100 * CONSTANT_RTOL * noise) is None
    assert rank(5.0 + 5.0 * 100 * CONSTANT_RTOL * noise).best == "normal"
    assert "is constant" in spread_problem(5.0 + 5.0 * 0.01 * CONSTANT_RTOL * noise)


# -- the 5 % critical values and the ranking rule, against scipy's own routines --------------------


def _scipy_anderson(y, dist):
    """``scipy.stats.anderson``: (A^2, 5 % critical value). scipy rounds its critical values to
    3 decimals (``around(..., 3)``), hence the 5e-4 tolerance below."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # scipy >= 1.17 asks for a p-value method
        result = stats.anderson(y, dist)
    assert result.significance_level[2] == 5.0
    return float(result.statistic), float(result.critical_values[2])


def _scipy_cases(x):
    """Each law's (A^2, 5 % critical value) computed by scipy on the case of the module
    docstring: x and log x against the normal, the n - 1 spacings against the exponential, and
    the n - 2 interior points, rescaled by the extremes, against the fully specified uniform
    (``scipy.stats.goodness_of_fit``'s A^2; asymptotic 5 % point 2.492, D'Agostino & Stephens
    table 4.2)."""
    xs = np.sort(x)
    cases = {"normal": _scipy_anderson(xs, "norm"), "exponential": _scipy_anderson(xs[1:] - xs[0],
             "expon")}  # fmt: skip
    if xs[0] > 0:
        cases["lognormal"] = _scipy_anderson(np.log(xs), "norm")
    u = stats.goodness_of_fit(stats.uniform, xs[1:-1], statistic="ad", n_mc_samples=1, rng=0,
                              known_params={"loc": xs[0], "scale": xs[-1] - xs[0]})  # fmt: skip
    cases["uniform"] = (float(u.statistic), 2.492)
    return cases


@pytest.mark.parametrize("n", [20, 25, 60, 300, 3000])
@pytest.mark.parametrize("law", LAWS)
def test_ad_statistic_and_critical_value_are_scipys(law, n):
    x = sample(law, 0, seed=n, n=n)
    fit = goodness_of_fit(x, law)
    a2, critical = _scipy_cases(x)[law]
    assert fit.ad_statistic == pytest.approx(a2, rel=1e-10)
    assert abs(fit.ad_critical - critical) <= 5e-4 + 1e-12


def test_ranking_follows_the_excess_where_the_statistic_would_not():
    """At n = 60 the laws' critical values differ (0.73 for the normal, 1.31 for the exponential,
    2.49 for the uniform), so ordering by A^2 and by A^2 - A^2(5 %) disagree on some samples.
    The documented rule (CRITERION) is the excess; the expected order is computed from scipy's
    A^2 and critical values. Samples whose excesses lie within scipy's rounding (1e-3) of each
    other are left out: scipy cannot order them."""
    draws = [
        lambda g: g.normal(1.0, 0.2, 60),
        lambda g: np.concatenate([g.normal(1.0, 0.2, 50), g.exponential(0.5, 10) + 1.0]),  # tail
        lambda g: np.concatenate([g.uniform(0.5, 1.5, 40), g.normal(1.0, 0.1, 20)]),  # mixed
    ]
    compared = disagree = 0
    for seed in range(30):
        for draw in draws:
            x = draw(np.random.default_rng(seed))
            cases = _scipy_cases(x)
            excess = {law: a2 - c for law, (a2, c) in cases.items()}
            order = sorted(excess, key=excess.get)
            if min(np.diff([excess[law] for law in order])) < 1e-3:
                continue
            compared += 1
            ranking = rank(x)
            assert ranking.laws == tuple(order), (seed, ranking.table())
            disagree += order != sorted(cases, key=lambda law: cases[law][0])
    assert compared >= 80 and disagree >= 10  # measured 90 and 30: the keys are told apart
