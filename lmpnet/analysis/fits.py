"""Which law does a sample follow? QQ data, goodness of fit and a ranking of four laws.

The laws, their maximum-likelihood fits and their Anderson-Darling cases:
:mod:`lmpnet.analysis.laws`.

- **QQ data** (:func:`qq`): the sorted sample ``x_(i)`` against the fitted law's quantiles
  ``F^-1(p_i)`` at the plotting positions ``p_i = (i - 0.5) / n`` (Hazen), ``i = 1..n``. A good
  fit lies on ``y = x``. The QQ correlation ``r`` is Pearson's r of these ``n`` points (the
  probability-plot correlation coefficient, Filliben 1975); for the location-scale laws
  (normal, exponential, uniform) it does not depend on the fitted parameters at all.
- **Kolmogorov-Smirnov**: ``D = sup |F_n - F|`` and its p-value from ``scipy.stats.kstest``
  against the fitted law. The p-value is **optimistic** (too large): the parameters were fitted
  to the very sample being tested (Lilliefors), so a small p still rejects, a large one proves
  little (how little, measured: docs/api/analysis.md).
- **Anderson-Darling**: ``A^2`` with its 5 % critical value, the case of each law
  (:func:`lmpnet.analysis.laws.anderson_darling`). ``A^2 > critical`` rejects the law at the
  5 % level. No AD p-value is reported.

:func:`rank` orders the laws best first; see its docstring for the criterion and why.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy import stats

from lmpnet.analysis.laws import (
    CONSTANT_RTOL,
    LAWS,
    MIN_SAMPLE,
    anderson_darling,
    check_law,
    check_sample,
    describe,
    distribution,
    domain_problem,
    fit,
    fitted_params,
    sample_for,
    spread_problem,
)
from lmpnet.errors import ParameterError

__all__ = [
    "CONSTANT_RTOL",
    "CRITERION",
    "LAWS",
    "MIN_SAMPLE",
    "PLOTTING_POSITIONS",
    "QQ",
    "Fit",
    "Ranking",
    "check_sample",
    "fitted_params",
    "goodness_of_fit",
    "qq",
    "rank",
    "spread_problem",
]

PLOTTING_POSITIONS = "(i - 0.5) / n"
"""The plotting positions ``p_i`` of the QQ data (Hazen), ``i = 1..n``."""

FIT_METHOD = "maximum likelihood (closed form)"

CRITERION = (
    "smallest Anderson-Darling excess A² - A²(5 %) over the law's own 5 % critical value; "
    "ties broken by the larger QQ correlation r"
)
"""How :func:`rank` orders the laws."""

SIGNIFICANCE = 0.05
"""Level of the ``*_rejected`` flags of a :class:`Fit`."""

@dataclass(frozen=True, eq=False)
class QQ:
    """QQ data of a sample against a fitted law: everything a QQ plot needs.

    Attributes:
        law: the law (one of :data:`LAWS`).
        params: its fitted parameters (scipy.stats names, see :func:`fitted_params`).
        probabilities: ``(n,)`` plotting positions ``p_i = (i - 0.5) / n``.
        theoretical: ``(n,)`` the fitted law's quantiles ``F^-1(p_i)`` (x axis of the plot).
        sample: ``(n,)`` the sorted sample ``x_(i)`` (y axis); a perfect fit has
            ``sample == theoretical``, the line ``y = x``.
        correlation: Pearson's r of ``(theoretical, sample)``.
        slope, intercept: least-squares line ``sample ~ intercept + slope * theoretical``
            (slope 1 and intercept 0 for a perfect fit).
        plotting_positions: the formula of ``probabilities``.
        fit_method: how ``params`` were estimated.
    """

    law: str
    params: Mapping[str, float]
    probabilities: np.ndarray
    theoretical: np.ndarray
    sample: np.ndarray
    correlation: float
    slope: float
    intercept: float
    plotting_positions: str = PLOTTING_POSITIONS
    fit_method: str = FIT_METHOD

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))
        for name in ("probabilities", "theoretical", "sample"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def n(self) -> int:
        return int(self.sample.shape[0])

    @property
    def distribution(self):
        """The fitted law as a frozen ``scipy.stats`` distribution."""
        return distribution(self.law, self.params)

    @property
    def label(self) -> str:
        """E.g. ``"normal (loc=1, scale=0.2)"``, for a legend."""
        return f"{self.law} ({describe(self.params)})"

    def __repr__(self) -> str:
        return f"QQ({self.label}, n={self.n}, r={self.correlation:.6f})"


def qq(sample, law: str) -> QQ:
    """QQ data of ``sample`` against ``law`` fitted by maximum likelihood.

    Args:
        sample: 1D sample of at least :data:`MIN_SAMPLE` finite, not all equal values.
        law: one of :data:`LAWS`.

    Returns:
        A :class:`QQ`: ``theoretical[i] = F^-1((i + 0.5) / n)`` (0-based ``i``) of the fitted
        law against ``sample`` sorted ascending.

    Raises:
        ParameterError: unknown law, bad sample, or a sample outside the law's domain.
    """
    x = sample_for(sample, law)
    return _qq(np.sort(x), law, fit(x, law))


def _qq(xs: np.ndarray, law: str, params: dict[str, float]) -> QQ:
    n = xs.shape[0]
    p = (np.arange(1, n + 1) - 0.5) / n
    theoretical = distribution(law, params).ppf(p)
    r = float(np.corrcoef(theoretical, xs)[0, 1])
    slope, intercept = np.polyfit(theoretical, xs, 1)
    return QQ(law, params, p, theoretical, xs, r, float(slope), float(intercept))


@dataclass(frozen=True, eq=False)
class Fit:
    """Goodness of fit of one law to one sample.

    Attributes:
        law: the law (one of :data:`LAWS`).
        params: maximum-likelihood parameters (scipy.stats names).
        n: sample size.
        qq_correlation: Pearson's r of the QQ points (1 is a perfect straight line).
        ks_statistic: Kolmogorov-Smirnov ``D = sup |F_n - F|`` against the fitted law.
        ks_pvalue: its p-value (``scipy.stats.kstest``), optimistic since the parameters were
            fitted to the same sample.
        ad_statistic: Anderson-Darling ``A^2`` (the case of each law: module docstring).
        ad_critical: the 5 % critical value of ``ad_statistic``.
        ad_case: what ``ad_statistic`` was computed on.
        qq: the :class:`QQ` data.
        fit_method: how ``params`` were estimated.
    """

    law: str
    params: Mapping[str, float]
    n: int
    qq_correlation: float
    ks_statistic: float
    ks_pvalue: float
    ad_statistic: float
    ad_critical: float
    ad_case: str
    qq: QQ = field(repr=False)
    fit_method: str = FIT_METHOD

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    @property
    def distribution(self):
        """The fitted law as a frozen ``scipy.stats`` distribution."""
        return distribution(self.law, self.params)

    @property
    def ks_rejected(self) -> bool:
        """KS p-value below 5 % (rejection is trustworthy; acceptance is optimistic)."""
        return bool(self.ks_pvalue < SIGNIFICANCE)

    @property
    def ad_rejected(self) -> bool:
        """``A^2`` above its 5 % critical value."""
        return bool(self.ad_statistic > self.ad_critical)

    @property
    def ad_excess(self) -> float:
        """``A^2 - A^2(5 %)``: negative inside the 5 % acceptance region; the ranking key."""
        return self.ad_statistic - self.ad_critical

    @property
    def rejected(self) -> bool:
        """Rejected at 5 % by KS or by AD."""
        return self.ks_rejected or self.ad_rejected

    @property
    def verdict(self) -> str:
        """``"rejected by KS, AD"``, ``"rejected by AD"``, ... or ``"not rejected"`` (at 5 %)."""
        by = [name for name, r in (("KS", self.ks_rejected), ("AD", self.ad_rejected)) if r]
        return f"rejected by {', '.join(by)}" if by else "not rejected"

    def summary(self) -> str:
        return (
            f"{self.law} ({describe(self.params)}): QQ r = {self.qq_correlation:.5f}, "
            f"KS D = {self.ks_statistic:.4g} (p = {self.ks_pvalue:.3g}), "
            f"AD A^2 = {self.ad_statistic:.4g} (5% critical {self.ad_critical:.4g}), n = {self.n}"
        )


def goodness_of_fit(sample, law: str) -> Fit:
    """Fit ``law`` to ``sample`` by maximum likelihood and measure how well it fits.

    Args:
        sample: 1D sample of at least :data:`MIN_SAMPLE` finite, not all equal values.
        law: one of :data:`LAWS`.

    Returns:
        A :class:`Fit` with the QQ correlation, the Kolmogorov-Smirnov statistic and p-value
        (``scipy.stats.kstest`` against the fitted law: **optimistic**, because the parameters
        were fitted to the same sample), and the Anderson-Darling statistic with its 5 %
        critical value (the case of each law is in the module docstring).

    Raises:
        ParameterError: unknown law, bad sample, or a sample outside the law's domain
            (lognormal needs positive values).
    """
    x = sample_for(sample, law)
    xs = np.sort(x)
    params = fit(x, law)
    q = _qq(xs, law, params)
    ks = stats.kstest(xs, distribution(law, params).cdf)
    a2, critical, case = anderson_darling(xs, law)
    return Fit(
        law=law,
        params=params,
        n=int(xs.shape[0]),
        qq_correlation=q.correlation,
        ks_statistic=float(ks.statistic),
        ks_pvalue=float(ks.pvalue),
        ad_statistic=a2,
        ad_critical=float(critical),
        ad_case=case,
        qq=q,
    )


@dataclass(frozen=True, eq=False)
class Ranking:
    """The candidate laws ranked for one sample, best first.

    Attributes:
        fits: one :class:`Fit` per law that applies, best first (see :data:`CRITERION`).
        skipped: law -> why it was not fitted (e.g. lognormal on data with values <= 0).
        n: sample size.
        criterion: how ``fits`` is ordered.
    """

    fits: tuple[Fit, ...]
    skipped: Mapping[str, str]
    n: int
    criterion: str = CRITERION

    def __post_init__(self) -> None:
        object.__setattr__(self, "fits", tuple(self.fits))
        object.__setattr__(self, "skipped", MappingProxyType(dict(self.skipped)))

    @property
    def best(self) -> str:
        """The name of the best-fitting law."""
        return self.fits[0].law

    @property
    def best_fit(self) -> Fit:
        return self.fits[0]

    @property
    def laws(self) -> tuple[str, ...]:
        """The ranked laws, best first."""
        return tuple(f.law for f in self.fits)

    @property
    def best_by(self) -> dict[str, str]:
        """The best law by each figure alone: ``{"ad": ..., "qq": ..., "ks": ...}``.

        ``"ad"`` is the ranking's own criterion (smallest ``A^2 - A^2(5 %)``), ``"qq"`` the
        largest QQ correlation, ``"ks"`` the smallest KS statistic. When they disagree, no law
        is clearly best: read the table.
        """
        return {
            "ad": min(self.fits, key=lambda f: f.ad_excess).law,
            "qq": max(self.fits, key=lambda f: f.qq_correlation).law,
            "ks": min(self.fits, key=lambda f: f.ks_statistic).law,
        }

    def __getitem__(self, law: str) -> Fit:
        for f in self.fits:
            if f.law == law:
                return f
        why = f": {self.skipped[law]}" if law in self.skipped else ""
        raise KeyError(f"{law!r} is not in this ranking{why}")

    def table(self) -> str:
        """The ranking as a markdown table, with the criterion and the skipped laws below."""
        rows = [
            "| rank | law | parameters (ML) | QQ r | KS D | KS p | AD A² | AD 5% crit. | at 5 % |",
            "|---:|---|---|---:|---:|---:|---:|---:|---|",
        ]
        for place, f in enumerate(self.fits, start=1):
            rows.append(
                f"| {place} | {f.law} | {describe(f.params)} | {f.qq_correlation:.5f} | "
                f"{f.ks_statistic:.4g} | {f.ks_pvalue:.3g} | {f.ad_statistic:.4g} | "
                f"{f.ad_critical:.4g} | {f.verdict} |"
            )
        notes = [
            "",
            f"n = {self.n}. Ranked by {self.criterion}. KS p-values are optimistic (parameters "
            "fitted to the same sample); AD above its critical value rejects at 5 %.",
        ]
        by = self.best_by
        notes.append(f"Best by AD excess: {by['ad']}; by QQ r: {by['qq']}; by KS D: {by['ks']}.")
        if self.all_rejected:
            notes.append(f"Every law is rejected at 5 %: {self.best} is only the least bad.")
        notes += [f"Skipped {law}: {why}." for law, why in self.skipped.items()]
        return "\n".join(rows + notes)

    @property
    def all_rejected(self) -> bool:
        """Every ranked law is rejected at 5 % (by KS or AD): the best is only the least bad."""
        return all(f.rejected for f in self.fits)

    def summary(self) -> str:
        note = " (every law rejected at 5 %)" if self.all_rejected else ""
        return f"best: {self.best_fit.summary()}{note}"

    def __repr__(self) -> str:
        skipped = f", skipped={list(self.skipped)}" if self.skipped else ""
        return f"Ranking(n={self.n}, best={self.best!r}, order={list(self.laws)}{skipped})"


def rank(sample, laws: Sequence[str] = LAWS) -> Ranking:
    """Rank ``laws`` by how well each, fitted by maximum likelihood, describes ``sample``.

    Criterion (:data:`CRITERION`): the smallest Anderson-Darling excess ``A^2 - A^2(5 %)``,
    i.e. each law's ``A^2`` measured from its own 5 % critical value; exact ties broken by the
    larger QQ correlation. Why:

    - ``A^2`` weighs the whole CDF, tails included, where these four laws differ most; the KS
      ``D`` is one largest gap, usually mid-distribution, and the QQ correlation is dominated
      by the few most extreme values of heavy-tailed samples.
    - The laws' ``A^2`` have different null distributions (the cases of the module docstring),
      so each is taken relative to its own 5 % point: under every law's null hypothesis the
      excess is > 0 with probability 5 % (measured, as is how often this criterion finds the
      true law against the QQ correlation and KS: docs/api/analysis.md). Far from every law
      (all rejected), ``A^2 ~ n`` dominates the shift, and the excess ranks by the distance
      ``A^2`` itself.

    Laws that cannot apply to the sample (lognormal with values <= 0) are skipped and listed in
    ``Ranking.skipped`` with the reason, rather than failing the ranking.

    Args:
        sample: 1D sample of at least :data:`MIN_SAMPLE` finite, not all equal values.
        laws: the candidate laws, a subset of :data:`LAWS`.

    Returns:
        A :class:`Ranking`; ``.best`` names the best-fitting law, ``.table()`` shows the
        evidence.

    Raises:
        ParameterError: bad sample (any law), unknown or repeated laws, or no law applies.

    Example:
        >>> import numpy as np
        >>> x = np.random.default_rng(0).lognormal(0.0, 0.3, size=3000)
        >>> rank(x).best
        'lognormal'
    """
    laws = tuple(laws)
    for law in laws:
        check_law(law)
    if not laws:
        raise ParameterError("laws is empty; expected a subset of " + ", ".join(LAWS))
    if len(set(laws)) != len(laws):
        raise ParameterError(f"laws = {laws} repeats a law")
    x = check_sample(sample)
    skipped = {law: why for law in laws if (why := domain_problem(law, x))}
    fits = [goodness_of_fit(x, law) for law in laws if law not in skipped]
    if not fits:
        raise ParameterError(
            "no law applies to this sample: " + "; ".join(f"{k}: {v}" for k, v in skipped.items())
        )
    fits.sort(key=lambda f: (f.ad_excess, -f.qq_correlation))
    return Ranking(tuple(fits), skipped, int(x.shape[0]))
