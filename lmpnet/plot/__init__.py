"""Plots of networks, distributions, fits and a run's results.

Every function draws data that already exists (a network, a relaxed state, samples, a
:class:`~lmpnet.analysis.fits.QQ` or :class:`~lmpnet.analysis.fits.Ranking`, a run's results)
on the axes ``ax`` and returns them, as freud's ``plot(ax=None)`` does; ``ax=None`` draws on a
new figure. No backend is chosen: scripts and tests select ``Agg`` themselves.
:mod:`lmpnet.plot.drawing`: networks, histograms, QQ and law panels, pores, degrees;
:mod:`lmpnet.plot.curves`: per-seed scalars, stress-strain curves, failure, stretches.
"""

from lmpnet.plot.curves import failure, per_seed, stress_strain, stretch_distribution
from lmpnet.plot.drawing import (
    CLASS_COLORS,
    LAW_COLORS,
    degree_distribution,
    fit_text,
    histogram,
    law_panel,
    network,
    pore_distribution,
    qq,
)

__all__ = [
    "CLASS_COLORS", "LAW_COLORS", "degree_distribution", "failure", "fit_text", "histogram",
    "law_panel", "network", "per_seed", "pore_distribution", "qq", "stress_strain",
    "stretch_distribution",
]  # fmt: skip
