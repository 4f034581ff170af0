"""Plots of a run's per-realization results: curves, scalars per seed, stretches.

The figures :func:`lmpnet.run.draw_figures` draws for the modulus (:func:`per_seed`), the
stress-strain curve (:func:`stress_strain`), the loading to failure (:func:`failure`) and the
stretches (:func:`stretch_distribution`); as every plot here, each draws on ``ax`` (None: a new
figure) and returns it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.ticker import MaxNLocator

from lmpnet.errors import ParameterError
from lmpnet.plot.drawing import _axes, _legend, histogram

__all__ = ["failure", "per_seed", "stress_strain", "stretch_distribution"]


def failure(ax, runs, labels: Sequence[str] | None = None, *, mode: str = "shear"):
    """Stress-strain curves of loadings to failure, with the springs broken on a twin axis.

    Args:
        ax: the axes, or None for a new figure.
        runs: :class:`~lmpnet.failure.Failure` results, or mappings with their ``strains``,
            ``curve``, ``broken_strain`` and ``rigidity_lost_at`` (NaN or None: not lost), as
            a results store keeps them.
        labels: one legend label per run.
        mode: ``"shear"`` or ``"stretch"`` (axis labels only).

    Returns:
        The stress axes (the broken-spring count is on ``ax.twin``, dashed lines): a solid
        line per run, a dotted vertical line where it lost rigidity.
    """
    ax = _axes(ax)
    runs = [r if isinstance(r, Mapping) else r.record() for r in runs]
    if not runs:
        raise ParameterError("runs is empty: nothing to plot")
    labels = [None] * len(runs) if labels is None else list(labels)
    if len(labels) != len(runs):
        raise ParameterError(f"{len(labels)} label(s) for {len(runs)} run(s)")
    twin = ax.twinx()
    for i, (run, label) in enumerate(zip(runs, labels, strict=True)):
        color = f"C{i % 10}"
        strains = np.asarray(run["strains"])
        ax.plot(strains, run["curve"], "-", color=color, lw=1.2, label=label)
        broken = np.searchsorted(np.sort(run["broken_strain"]), strains, side="right")
        twin.plot(strains, broken, "--", color=color, lw=0.8)
        lost = run["rigidity_lost_at"]
        if lost is not None and np.isfinite(lost):
            ax.axvline(lost, color=color, ls=":", lw=0.8)
    strain, sigma = ("shear strain gamma", "sigma_xy") if mode == "shear" else (
        "stretch strain eps", "sigma_yy")  # fmt: skip
    ax.set_xlabel(strain)
    ax.set_ylabel(f"stress {sigma} (solid)")
    twin.set_ylabel("springs broken (dashed)")
    ax.twin = twin
    if any(labels):
        _legend(ax)
    return ax


def per_seed(ax, seeds: Sequence[int], values: Sequence[float], ylabel: str):
    """One scalar per realization against its seed, and their mean (dashed).

    Args:
        ax: the axes, or None for a new figure.
        seeds: ``(R,)`` the realizations' seeds; values: ``(R,)`` their values.
        ylabel: what the values are (``"shear modulus mu / mu0"``).
    """
    ax = _axes(ax)
    values = np.asarray(values, dtype=float)
    if values.shape != (len(seeds),) or not len(seeds):
        raise ParameterError(f"{values.shape[0] if values.ndim else 0} value(s) for "
                             f"{len(seeds)} seed(s); expected one per seed, at least one")
    ax.plot(seeds, values, "o", label="realization")
    ax.axhline(values.mean(), color="k", lw=0.8, ls="--", label=f"mean {values.mean():.4g}")
    ax.set_xlabel("seed")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # seeds are integers
    ax.set_ylabel(ylabel)
    ax.legend(frameon=False)
    return ax


def stress_strain(ax, gammas, stresses, labels: Sequence[str] | None = None):
    """Shear stress-strain curves, one per realization.

    Args:
        ax: the axes, or None for a new figure.
        gammas, stresses: one ``(n,)`` array of strains and of ``sigma_xy`` per curve.
        labels: one legend label per curve.
    """
    ax = _axes(ax)
    labels = [None] * len(gammas) if labels is None else list(labels)
    if not (len(gammas) == len(stresses) == len(labels)) or not len(gammas):
        raise ParameterError(f"{len(gammas)} strain list(s), {len(stresses)} stress list(s) and "
                             f"{len(labels)} label(s); expected as many of each, at least one")
    for g, s, label in zip(gammas, stresses, labels, strict=True):
        ax.plot(g, s, "o-", ms=3, label=label)
    ax.set_xlabel("shear strain gamma")
    ax.set_ylabel("shear stress sigma_xy")
    if any(labels):
        ax.legend(frameon=False, fontsize="small")
    return ax


def stretch_distribution(ax, stretches: np.ndarray, held: np.ndarray):
    """Counts of the stretches ``l1 / l0``, the bonds between two held nodes drawn apart.

    A bond between two held nodes does not relax: held where it was built (class IV, or
    ``boundary_at = "perturbed"``) its stretch is exactly 1, a spike at 1.

    Args:
        ax: the axes, or None for a new figure.
        stretches: ``(E,)`` the stretches; held: ``(E,)`` bool, both ends held.
    """
    ax = _axes(ax)
    held = np.asarray(held, dtype=bool)
    series = {f"interior bonds ({int((~held).sum())})": stretches[~held]}
    if held.any():
        series[f"held ring: both ends held, not relaxed ({int(held.sum())})"] = stretches[held]
    histogram(ax, series, density=False, xlabel="stretch l1 / l0")
    ax.set_ylabel("bonds")
    ax.figure.text(0.01, -0.02, "A bond between two held nodes keeps the length the boundary "
                   "gives it; held where it was built, its stretch is exactly 1.",
                   fontsize="small")  # fmt: skip
    return ax
