"""The four candidate laws: their maximum-likelihood fits and their Anderson-Darling cases.

The laws (:data:`LAWS`), their parameters in scipy.stats' names, and the maximum-likelihood
fits (closed forms, ``n`` values ``x_i``, ``std`` with ``ddof = 0``):

==============  ==========================  ===================================================
law             scipy.stats                 maximum-likelihood parameters
==============  ==========================  ===================================================
normal          ``norm(loc, scale)``        ``loc = mean(x)``, ``scale = std(x)``
lognormal       ``lognorm(s, 0, scale)``    ``s = std(log x)``, ``scale = exp(mean(log x))``;
                                            location fixed at 0 (the three-parameter lognormal
                                            has no well-behaved MLE); needs ``x > 0``
exponential     ``expon(loc, scale)``       ``loc = min(x)``, ``scale = mean(x) - min(x)``
                                            (shifted: a QQ plot cannot see a shift anyway)
uniform         ``uniform(loc, scale)``     ``loc = min(x)``, ``scale = max(x) - min(x)``
==============  ==========================  ===================================================

Every law has two fitted parameters, so the figures of merit compare like with like.

**Anderson-Darling** (:func:`anderson_darling`):
``A^2 = -m - (1/m) sum_i (2i - 1) [ln F(y_(i)) + ln(1 - F(y_(m+1-i)))]`` with its 5 % critical
value from D'Agostino & Stephens (1986), for the case that applies:

* normal: ``y = x`` against ``norm(mean, std(ddof=1))``, critical value
  ``0.752 / (1 + 0.75/n + 2.25/n^2)`` (their table 4.7; what ``scipy.stats.anderson(x,
  'norm')`` computes);
* lognormal: the normal case on ``log x``;
* exponential: the MLE puts ``F(min) = 0``, which makes ``A^2`` infinite. Instead the
  ``m = n - 1`` spacings ``y = x_(i) - x_(1)``, ``i >= 2``, are tested: under a shifted
  exponential they are an exponential sample with origin 0 (memorylessness), the case of
  ``scipy.stats.anderson(y, 'expon')``, critical value ``1.321 / (1 + 0.6/m)`` (table 4.11);
* uniform: likewise the ``m = n - 2`` interior points rescaled to ``[0, 1]`` by the sample's
  extremes are, given those, a uniform sample with known ends: the fully specified case,
  asymptotic critical value ``2.492``.

``A^2 > critical`` rejects the law at the 5 % level. No AD p-value is reported.

Samples are checked once (:func:`check_sample`): 1D, at least :data:`MIN_SAMPLE` finite values,
not constant (:func:`spread_problem`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy import stats

from lmpnet.checks import check_choice
from lmpnet.errors import ParameterError

__all__ = [
    "CONSTANT_RTOL",
    "LAWS",
    "MIN_SAMPLE",
    "anderson_darling",
    "check_law",
    "check_sample",
    "describe",
    "distribution",
    "domain_problem",
    "fit",
    "fitted_params",
    "sample_for",
    "spread_problem",
]

LAWS = ("normal", "lognormal", "exponential", "uniform")
"""The candidate laws, in the order the paper lists them."""

MIN_SAMPLE = 20
"""Fewest values accepted: below this a QQ plot or a goodness-of-fit figure means nothing."""

CONSTANT_RTOL = 1e-8
"""A sample whose spread ``max - min`` is at most this times its largest ``|value|`` is constant:
its spread is the round-off of a relaxation (``ftol = 1e-10`` leaves node errors ~1e-8), not a
distribution. Class I held at its lattice sites relaxes to the regular lattice: every length
1 ``l_tri`` to ~1e-12."""

_SCIPY = {"normal": "norm", "lognormal": "lognorm", "exponential": "expon", "uniform": "uniform"}


def check_law(law: str) -> str:
    """``law`` if it is one of :data:`LAWS`; else ParameterError."""
    return check_choice("law", law, LAWS)


def check_sample(sample, name: str = "sample") -> np.ndarray:
    """The sample as a 1D float array, or raise saying what is wrong with it.

    Raises:
        ParameterError: not 1D, fewer than :data:`MIN_SAMPLE` values, non-finite values, or a
            constant sample (no law with a spread fits it).
    """
    x = np.asarray(sample, dtype=float)
    if x.ndim != 1:
        raise ParameterError(f"{name}.shape = {x.shape}; expected a 1D sample")
    if x.size < MIN_SAMPLE:
        raise ParameterError(
            f"{name} has {x.size} value(s); at least {MIN_SAMPLE} are needed for QQ data or a "
            "goodness-of-fit figure"
        )
    bad = ~np.isfinite(x)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(
            f"{name} has {int(bad.sum())} non-finite value(s) "
            f"(first: {name}[{i}] = {float(x[i])}); expected finite values"
        )
    problem = spread_problem(x, name)
    if problem:
        raise ParameterError(problem)
    return x


def spread_problem(sample, name: str = "sample") -> str | None:
    """Why the finite 1D ``sample`` is constant (to :data:`CONSTANT_RTOL`), or None if it has a
    spread a law can be fitted to."""
    x = np.asarray(sample, dtype=float)
    if x.size == 0:
        return f"{name} is empty: no law can be fitted to it"
    spread, scale = float(np.ptp(x)), float(np.abs(x).max())
    if spread > CONSTANT_RTOL * scale:
        return None
    return (f"{name} is constant (all {x.size} values = {float(x[0])!r} to within "
            f"{spread:.2g}, relative {spread / scale if scale else 0.0:.2g} <= {CONSTANT_RTOL:g}): "
            "no law with a spread can be fitted to it")  # fmt: skip


def domain_problem(law: str, x: np.ndarray) -> str | None:
    """Why ``law`` cannot be fitted to the (checked) sample ``x``, or None."""
    if law == "lognormal" and x.min() <= 0:
        return (
            f"the lognormal law needs positive data; the sample has {int((x <= 0).sum())} "
            f"value(s) <= 0 (min {x.min():.6g})"
        )
    return None


def sample_for(sample, law: str) -> np.ndarray:
    """The checked ``sample`` (:func:`check_sample`), inside the domain of ``law``."""
    check_law(law)
    x = check_sample(sample)
    problem = domain_problem(law, x)
    if problem:
        raise ParameterError(problem)
    return x


def fit(x: np.ndarray, law: str) -> dict[str, float]:
    """The closed-form maximum-likelihood parameters of ``law`` for the checked sample ``x``."""
    if law == "normal":
        return {"loc": float(x.mean()), "scale": float(x.std())}
    if law == "lognormal":
        lx = np.log(x)
        return {"s": float(lx.std()), "loc": 0.0, "scale": float(np.exp(lx.mean()))}
    lo = float(x.min())
    if law == "exponential":
        return {"loc": lo, "scale": float(x.mean()) - lo}
    return {"loc": lo, "scale": float(x.max()) - lo}  # uniform


def fitted_params(sample, law: str) -> dict[str, float]:
    """Maximum-likelihood parameters of ``law`` for ``sample``, in scipy.stats' names.

    See the module docstring for the closed forms.

    Raises:
        ParameterError: unknown law, bad sample (see :func:`check_sample`), or a sample outside
            the law's domain (lognormal: positive values only).
    """
    return fit(sample_for(sample, law), law)


def distribution(law: str, params: Mapping[str, float]):
    """``law`` with ``params`` as a frozen ``scipy.stats`` distribution."""
    return getattr(stats, _SCIPY[law])(**params)


def describe(params: Mapping[str, float]) -> str:
    """The parameters in words, ``"loc=1, scale=0.2"``."""
    return ", ".join(f"{k}={v:.4g}" for k, v in params.items())


def _anderson_darling(logcdf: np.ndarray, logsf: np.ndarray) -> float:
    """``A^2`` from ``ln F`` and ``ln(1 - F)`` at the sorted points (the formula scipy uses)."""
    m = logcdf.shape[0]
    i = np.arange(1, m + 1)
    with np.errstate(divide="ignore"):
        return float(-m - np.sum((2 * i - 1) / m * (logcdf + logsf[::-1])))


def _ad_normal(xs: np.ndarray) -> tuple[float, float]:
    n = xs.shape[0]
    w = (xs - xs.mean()) / xs.std(ddof=1)
    a2 = _anderson_darling(stats.norm.logcdf(w), stats.norm.logsf(w))
    return a2, 0.752 / (1.0 + 0.75 / n + 2.25 / n**2)


def anderson_darling(xs: np.ndarray, law: str) -> tuple[float, float, str]:
    """``(A^2, 5 % critical value, case)`` for the sorted sample ``xs``."""
    if law == "normal":
        return (*_ad_normal(xs), "x against norm(mean, std ddof=1)")
    if law == "lognormal":
        return (*_ad_normal(np.log(xs)), "log x against norm(mean, std ddof=1)")
    if law == "exponential":
        y = xs[1:] - xs[0]
        m = y.shape[0]
        w = y / y.mean()
        with np.errstate(divide="ignore"):
            a2 = _anderson_darling(stats.expon.logcdf(w), stats.expon.logsf(w))
        return a2, 1.321 / (1.0 + 0.6 / m), "spacings x_(i) - x_(1) against expon(0, mean)"
    u = (xs[1:-1] - xs[0]) / (xs[-1] - xs[0])  # uniform
    with np.errstate(divide="ignore"):
        a2 = _anderson_darling(np.log(u), np.log1p(-u))
    return a2, 2.492, "interior points rescaled by the extremes against uniform(0, 1)"
