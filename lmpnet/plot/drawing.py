"""Plots of networks, distributions and fits (re-exported by :mod:`lmpnet.plot`).

Every function draws data that already exists (a network, a relaxed state, samples, a
:class:`~lmpnet.analysis.fits.QQ` or :class:`~lmpnet.analysis.fits.Ranking`) on the axes ``ax``
and returns them, as freud's ``plot(ax=None)`` does; ``ax=None`` draws on a new figure. Nothing
is computed here that the analysis modules do not already give, except the thinning of QQ points
for display. No backend is chosen: scripts and tests select ``Agg`` themselves.

Units follow the analysis: lengths over ``l_tri``, pore areas over ``A0 = sqrt(3)/4 l_tri^2``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import Colormap, Normalize
from matplotlib.ticker import NullFormatter

from lmpnet.analysis.fits import LAWS, QQ, Fit, Ranking, rank
from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed

__all__ = [
    "CLASS_COLORS",
    "LAW_COLORS",
    "degree_distribution",
    "fit_text",
    "histogram",
    "law_panel",
    "network",
    "pore_distribution",
    "qq",
]

CLASS_COLORS = {"I": "tab:blue", "II": "tab:orange", "III": "tab:green", "IV": "tab:purple"}
"""A colour per network class, shared by every figure."""

LAW_COLORS = dict(zip(LAWS, ("tab:blue", "tab:red", "tab:green", "tab:gray"), strict=True))
"""A colour per candidate law."""


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def _named(samples, labels=None) -> list[tuple[str | None, np.ndarray]]:
    """``samples`` (an array, a sequence of arrays or a label -> array mapping) as pairs."""
    if isinstance(samples, Mapping):
        pairs = [(str(k), np.asarray(v)) for k, v in samples.items()]
    elif isinstance(samples, np.ndarray) and samples.ndim == 1:
        pairs = [(None, samples)]
    elif isinstance(samples, Sequence) and samples and np.ndim(samples[0]) == 1:
        pairs = [(None, np.asarray(v)) for v in samples]
    else:
        pairs = [(None, np.asarray(samples))]
    if labels is not None:
        labels = [labels] if isinstance(labels, str) else list(labels)
        if len(labels) != len(pairs):
            raise ParameterError(f"{len(labels)} label(s) for {len(pairs)} sample(s)")
        pairs = [(label, v) for label, (_, v) in zip(labels, pairs, strict=True)]
    for label, v in pairs:
        if v.ndim != 1 or v.size == 0:
            raise ParameterError(
                f"sample {label!r}: shape {v.shape}; expected a non-empty 1D array"
            )
    return pairs


def _style(i: int, colors=None, linestyles=None) -> dict:
    """The colour and line style of sample ``i``, only those given (None is not a style)."""
    style = {}
    if colors is not None:
        style["color"] = colors[i]
    if linestyles is not None:
        style["linestyle"] = linestyles[i]
    return style


def network(
    ax,
    network: Network | Relaxed,
    positions: np.ndarray | None = None,
    color_by: np.ndarray | None = None,
    *,
    cmap: str | Colormap = "viridis",
    norm: Normalize | None = None,
    colorbar: bool | str = True,
    color: str = "0.15",
    linewidth: float = 0.35,
    boundary: bool = True,
    window: tuple[float, float, float, float] | None = None,
):
    """Draw the edges of a network as straight segments (one ``LineCollection``).

    Args:
        ax: the axes, or None for a new figure.
        network: a :class:`Network` (drawn at its initial positions) or a :class:`Relaxed`
            (drawn at its relaxed positions).
        positions: ``(N, 2)`` positions overriding the default.
        color_by: ``(E,)`` values per edge (e.g. ``Relaxed.stretches``) mapped through ``cmap``;
            None draws every edge in ``color``.
        cmap, norm: colour map and normalization of ``color_by`` (default: its 1-99 % range).
        colorbar: add a colour bar for ``color_by``; a string is its label.
        color: edge colour without ``color_by``.
        linewidth: edge width in points.
        boundary: mark the held (boundary) nodes.
        window: ``(xlo, ylo, xhi, yhi)`` to zoom on, in ``l_tri``; default: the whole network.

    Returns:
        The axes; the edges are ``ax.collections[0]``.
    """
    ax = _axes(ax)
    if isinstance(network, Relaxed):
        default, network = network.positions, network.network
    else:
        default = network.positions
    x = default if positions is None else network.check_positions(positions)
    # Each edge from its first node along its bond vector (periodic: across the cell's sides);
    # a 3D network is drawn projected onto the xy plane.
    start = x[network.edges[:, 0]]
    segments = np.stack([start, start + network.bond_vectors(x)], axis=1)[..., :2]
    lines = LineCollection(segments, linewidths=linewidth, zorder=1)
    if color_by is None:
        lines.set_color(color)
    else:
        values = np.asarray(color_by, dtype=float)
        if values.shape != (network.n_edges,):
            raise ParameterError(
                f"color_by.shape = {values.shape}; expected ({network.n_edges},) (one per edge)"
            )
        if norm is None:
            lo, hi = np.nanpercentile(values, [1, 99])
            norm = Normalize(lo, hi if hi > lo else lo + 1)
        lines.set_array(values)
        lines.set_cmap(cmap)
        lines.set_norm(norm)
    ax.add_collection(lines)
    if color_by is not None and colorbar:
        bar = ax.figure.colorbar(lines, ax=ax, shrink=0.8, extend="both")
        bar.set_label(colorbar if isinstance(colorbar, str) else "")
    if boundary:
        held = x[network.boundary]
        ax.scatter(held[:, 0], held[:, 1], s=1.5, c="black", lw=0, zorder=2, label="held")
    ax.set_aspect("equal")
    if window is None:
        ax.autoscale_view()
    else:
        ax.set_xlim(window[0], window[2])
        ax.set_ylim(window[1], window[3])
    ax.set_xlabel("x / l_tri")
    ax.set_ylabel("y / l_tri")
    return ax


def histogram(
    ax,
    samples,
    labels: Sequence[str] | None = None,
    *,
    bins: int | np.ndarray = 60,
    limits: tuple[float, float] | None = None,
    density: bool = True,
    colors: Sequence[str] | None = None,
    linestyles: Sequence[str] | None = None,
    xlabel: str | None = None,
):
    """Step histograms of one or more samples, on common bins.

    Args:
        ax: the axes, or None for a new figure.
        samples: a 1D array, a sequence of them, or a mapping label -> array.
        labels: legend labels (default: the mapping's keys).
        bins: number of bins over the pooled range, or the bin edges.
        limits: ``(lo, hi)`` of the bins (default: the pooled range).
        density: normalize each histogram to unit area (else counts).
        colors, linestyles: one per sample.
        xlabel: the x label.

    Returns:
        The axes; one step patch per sample.
    """
    ax = _axes(ax)
    pairs = _named(samples, labels)
    edges = np.histogram_bin_edges(np.concatenate([v for _, v in pairs]), bins=bins, range=limits)
    for i, (label, v) in enumerate(pairs):
        ax.hist(v, bins=edges, density=density, histtype="step", lw=1.4, label=label,
                **_style(i, colors, linestyles))  # fmt: skip
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.set_ylabel("probability density" if density else "count")
    if any(label for label, _ in pairs):
        _legend(ax)
    return ax


def _qq_data(item) -> QQ:
    if isinstance(item, QQ):
        return item
    if isinstance(item, Fit):
        return item.qq
    raise ParameterError(f"{type(item).__name__} given; expected an lmpnet QQ or Fit")


def _points(ax, q: QQ, max_points: int, **style) -> np.ndarray:
    """Draw at most ``max_points`` QQ points (evenly in rank, ends kept); the sample shown."""
    keep = np.arange(q.n)
    if q.n > max_points:
        keep = np.unique(np.linspace(0, q.n - 1, max_points).round().astype(int))
    t, s = q.theoretical[keep], q.sample[keep]
    finite = np.isfinite(t)
    ax.plot(t[finite], s[finite], ls="none", marker="o", mew=0, **style)
    return s


def _diagonal(ax, sample: np.ndarray, log: bool = False) -> None:
    """The line ``y = x``, and both axes set to the range of ``sample`` (padded).

    Fitted quantiles beyond the data (a light law's far tail against a heavy sample) leave the
    frame instead of squeezing the data into a corner. ``log``: logarithmic axes from the
    smallest positive value (non-positive quantiles are not drawn).
    """
    if log:
        ax.set_xscale("log")
        ax.set_yscale("log")
        lo, hi = sample[sample > 0].min() / 1.5, sample.max() * 1.5
    else:
        pad = 0.04 * (sample.max() - sample.min())
        lo, hi = sample.min() - pad, sample.max() + pad
    ax.plot([lo, hi], [lo, hi], color="k", lw=0.8, ls="--", zorder=0, label="y = x")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)


def _legend(ax, *handles_texts, below: bool = False) -> None:
    """A frameless legend, inside the axes or under them (off the data, for long entries)."""
    if below:
        ax.legend(*handles_texts, fontsize="x-small", frameon=False, markerscale=2,
                  loc="upper left", bbox_to_anchor=(0.0, -0.12))  # fmt: skip
    else:
        ax.legend(*handles_texts, fontsize="small", frameon=False, markerscale=2)


def qq(
    ax,
    data,
    labels: Sequence[str] | None = None,
    *,
    colors: Sequence[str] | None = None,
    max_points: int = 2000,
    log: bool = False,
    legend_below: bool = False,
    xlabel: str = "quantile of the fitted law",
    ylabel: str = "sample quantile",
):
    """QQ plot(s): sorted sample against the fitted law's quantiles, with the line ``y = x``.

    Args:
        ax: the axes, or None for a new figure.
        data: a :class:`~lmpnet.analysis.fits.QQ` (or :class:`~lmpnet.analysis.fits.Fit`), or a
            sequence of them, drawn on the same axes.
        labels: one per QQ; default ``"<law>, r = <QQ correlation>"``.
        colors: one per QQ.
        max_points: show at most this many points per QQ, evenly spaced in rank, both ends kept
            (the figures of merit are computed on the full sample, not on these).
        log: logarithmic axes (for heavy-tailed positive samples such as pore areas).
        legend_below: put the legend under the axes (for long labels) instead of inside.
        xlabel, ylabel: axis labels (append the units of the sample, e.g. ``" / l_tri"``).

    Returns:
        The axes; one line (markers) per QQ, then the diagonal.
    """
    ax = _axes(ax)
    items = [_qq_data(d) for d in (data if isinstance(data, Sequence) else [data])]
    if labels is not None and len(labels) != len(items):
        raise ParameterError(f"{len(labels)} label(s) for {len(items)} QQ data")
    shown = []
    for i, q in enumerate(items):
        label = f"{q.law}, r = {q.correlation:.4f}" if labels is None else labels[i]
        shown.append(_points(ax, q, max_points, ms=2.5, alpha=0.8, label=label,
                             **_style(i, colors)))  # fmt: skip
    _diagonal(ax, np.concatenate(shown), log)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    _legend(ax, below=legend_below)
    return ax


def fit_text(fit: Fit) -> str:
    """The figures of merit of a fit in one line: AD ``A²`` vs its 5 % critical value, KS, QQ r."""
    return (
        f"A² = {fit.ad_statistic:.3g} (5 %: {fit.ad_critical:.3g}), "
        f"KS D = {fit.ks_statistic:.3f}, r = {fit.qq_correlation:.4f}"
    )


def law_panel(
    ax,
    sample,
    *,
    laws: Sequence[str] = LAWS,
    max_points: int = 1500,
    log: bool = False,
    unit: str = "",
    title: str | None = None,
):
    """One sample against every candidate law: a QQ series per law, the best-fitting marked.

    The best law (first of :func:`lmpnet.analysis.fits.rank`) is drawn on top in large markers;
    every legend entry carries its law's figures (:func:`fit_text`), the best is starred, and a
    law that cannot apply (lognormal on data with zeros) is listed with the reason.

    Args:
        ax: the axes, or None for a new figure.
        sample: a 1D sample or its :class:`~lmpnet.analysis.fits.Ranking`.
        laws: the candidate laws (when ``sample`` is a sample).
        max_points: QQ points shown per law (the figures use the full sample).
        log: logarithmic axes (for heavy-tailed positive samples such as pore areas).
        unit: appended to the axis labels, e.g. ``" / l_tri"``.
        title: axes title.

    Returns:
        The axes; one line per ranked law (best first), then the diagonal.
    """
    ax = _axes(ax)
    ranking = sample if isinstance(sample, Ranking) else rank(sample, laws)
    for place, fit in enumerate(ranking.fits):
        best = place == 0
        shown = _points(
            ax, fit.qq, max_points, ms=3.2 if best else 1.8, alpha=0.9 if best else 0.55,
            color=LAW_COLORS[fit.law], zorder=3 if best else 2,
            label=f"{'★ ' if best else ''}{fit.law}: {fit_text(fit)}",
        )  # fmt: skip
    _diagonal(ax, shown, log)  # every law's QQ shows the same sample values
    handles, texts = ax.get_legend_handles_labels()
    for law, why in ranking.skipped.items():
        handles.append(ax.plot([], [], ls="none")[0])
        texts.append(f"{law}: skipped ({why.split(';')[-1].strip()})")
    if ranking.all_rejected:
        handles.append(ax.plot([], [], ls="none")[0])
        texts.append(f"all rejected at 5 %: {ranking.best} is the least bad (n = {ranking.n})")
    _legend(ax, handles, texts, below=True)
    ax.set_xlabel("quantile of the fitted law" + unit)
    ax.set_ylabel("sample quantile" + unit)
    if title:
        ax.set_title(title)
    return ax


def pore_distribution(
    ax,
    areas,
    labels: Sequence[str] | None = None,
    *,
    bins: int = 40,
    lower: float = 1e-3,
    colors: Sequence[str] | None = None,
    linestyles: Sequence[str] | None = None,
):
    """Pore-area distributions on logarithmic bins, log-log.

    Args:
        ax: the axes, or None for a new figure.
        areas: pore areas over ``A0`` (from :func:`lmpnet.analysis.pore_areas`, pooled): an
            array, a sequence of them or a mapping label -> array.
        labels: legend labels (default: the mapping's keys).
        bins: number of logarithmic bins from the smallest area (at least ``lower``) to the
            largest.
        lower: smallest area binned, over ``A0``; smaller pores (slivers of collapsed nodes in
            class IV) are not shown, and their number is given in the legend.
        colors, linestyles: one per sample.

    Returns:
        The axes; one step line per sample.
    """
    ax = _axes(ax)
    pairs = _named(areas, labels)
    top = max(float(v.max()) for _, v in pairs)
    bottom = max(lower, min(float(v[v > 0].min(initial=top)) for _, v in pairs))
    edges = np.geomspace(bottom * 0.9999, max(top, bottom * 10) * 1.0001, bins + 1)
    for i, (label, v) in enumerate(pairs):
        counts, _ = np.histogram(v, bins=edges)
        density = counts / (v.size * np.diff(edges))  # normalized over all pores, hidden ones too
        below = int((v < lower).sum())
        text = label or ""
        if below:
            text += f" ({below} of {v.size} pores < {lower:g} A0 not shown)"
        ax.stairs(np.where(density > 0, density, np.nan), edges, lw=1.4, label=text or None,
                  **_style(i, colors, linestyles))  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())  # a narrow range would label minor ticks
    ax.set_xlabel("pore area / A0")
    ax.set_ylabel("probability density")
    if ax.get_legend_handles_labels()[1]:
        _legend(ax, below=True)  # the tails of these distributions fill any corner
    return ax


def degree_distribution(
    ax,
    degrees,
    labels: Sequence[str] | None = None,
    *,
    colors: Sequence[str] | None = None,
    width: float = 0.8,
):
    """Fraction of nodes of each degree, as grouped bars (one group per degree).

    Args:
        ax: the axes, or None for a new figure.
        degrees: integer node degrees (from :func:`lmpnet.analysis.degrees`, pooled): an array,
            a sequence of them or a mapping label -> array.
        labels: legend labels (default: the mapping's keys).
        colors: one per sample.
        width: total width of one group of bars.

    Returns:
        The axes; one bar container per sample in ``ax.containers``.
    """
    ax = _axes(ax)
    pairs = _named(degrees, labels)
    for label, v in pairs:
        if not np.issubdtype(v.dtype, np.integer) or (v < 0).any():
            raise ParameterError(f"degrees {label!r}: expected non-negative integers")
    k = np.arange(max(int(v.max()) for _, v in pairs) + 1)
    w = width / len(pairs)
    for i, (label, v) in enumerate(pairs):
        fraction = np.bincount(v, minlength=k.size) / v.size
        ax.bar(k - width / 2 + (i + 0.5) * w, fraction, width=w, label=label, **_style(i, colors))
    used = k[np.any([np.bincount(v, minlength=k.size) > 0 for _, v in pairs], axis=0)]
    ax.set_xticks(np.arange(used.min(), used.max() + 1))
    ax.set_xlim(used.min() - 0.6, used.max() + 0.6)
    ax.set_xlabel("degree")
    ax.set_ylabel("fraction of nodes")
    if any(label for label, _ in pairs):
        _legend(ax)
    return ax
