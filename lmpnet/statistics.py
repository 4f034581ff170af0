"""Network statistics: the numbers of the paper's appendix table.

For one network (and optionally its relaxed state) :func:`network_statistics` gives, with
``l0`` the initial edge lengths, ``l1`` the relaxed ones, ``E`` the edge count and ``N`` the
node count:

- ``n_nodes = N``, ``n_edges = E``;
- ``mean_initial_length = mean(l0) / l_tri`` (dimensionless);
- ``mean_relaxed_over_initial = mean(l1) / mean(l0)``: a ratio of means, not a mean of the
  stretches ``l1 / l0`` (those are :attr:`lmpnet.relaxation.Relaxed.stretches`);
- ``mean_degree = 2 E / N``, over all nodes, boundary included;
- ``degree_histogram``: ``{degree: number of nodes}``, nonzero counts only, by increasing degree.

:func:`ensemble_statistics` averages the scalars over realizations and pools the histograms, and
:func:`statistics_table` renders rows of either kind as a markdown table.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from lmpnet.checks import check_integer
from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed

__all__ = [
    "SCALARS",
    "TABLE_COLUMNS",
    "aggregate",
    "ensemble_statistics",
    "network_statistics",
    "statistics_table",
]

SCALARS = (
    "n_nodes",
    "n_edges",
    "mean_initial_length",
    "mean_relaxed_over_initial",
    "mean_degree",
)
"""The scalar entries of :func:`network_statistics`, averaged by :func:`ensemble_statistics`."""

TABLE_COLUMNS = (
    ("n_edges", "edges", "{:.0f}"),
    ("mean_initial_length", "initial mean length / l_tri", "{:.4f}"),
    ("mean_relaxed_over_initial", "relaxed / initial mean length", "{:.4f}"),
    ("mean_degree", "mean degree", "{:.2f}"),
)
"""``(key, header, format)`` of each column of :func:`statistics_table` after the label."""


def network_statistics(network: Network, relaxed: Relaxed | None = None) -> dict[str, Any]:
    """The appendix statistics of one network.

    Args:
        network: the network, in its initial configuration.
        relaxed: its relaxed state (normally a plain relaxation, ``gamma = 0``; a sheared state
            is used as given). Without it ``mean_relaxed_over_initial`` is NaN: the key is always
            present so that every row of a table, and every realization of an ensemble, has the
            same entries.

    Returns:
        A dict with ``n_nodes`` (int), ``n_edges`` (int), ``mean_initial_length`` (float,
        ``mean(l0) / l_tri``), ``mean_relaxed_over_initial`` (float, ``mean(l1) / mean(l0)``, or
        NaN), ``mean_degree`` (float, ``2 E / N``) and ``degree_histogram`` (``dict[int, int]``,
        degree -> number of nodes, nonzero counts only, ascending degree).

    Raises:
        ParameterError: if ``relaxed`` is not a state of ``network`` (different edges or
            initial lengths).

    Example:
        >>> import numpy as np
        >>> from lmpnet import Network
        >>> net = Network(
        ...     positions=[[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]],
        ...     edges=[[0, 2], [2, 1]],
        ...     boundary=np.array([True, True, False]),
        ... )
        >>> stats = network_statistics(net)
        >>> stats["n_edges"], round(stats["mean_initial_length"], 6), stats["degree_histogram"]
        (2, 1.414214, {1: 2, 2: 1})
        >>> round(stats["mean_degree"], 4), stats["mean_relaxed_over_initial"]
        (1.3333, nan)
    """
    if not isinstance(network, Network):
        raise ParameterError(f"network = {network!r}; expected an lmpnet.Network")
    mean_l0 = float(np.mean(network.l0))
    ratio = math.nan
    if relaxed is not None:
        _check_state(network, relaxed)
        # A network whose l0 are all 0 (possible only with an explicit l0) has no ratio.
        ratio = float(np.mean(relaxed.bond_lengths)) / mean_l0 if mean_l0 > 0 else math.nan
    degrees, counts = np.unique(network.degree, return_counts=True)
    return {
        "n_nodes": network.n_nodes,
        "n_edges": network.n_edges,
        "mean_initial_length": mean_l0 / network.l_tri,
        "mean_relaxed_over_initial": ratio,
        "mean_degree": 2.0 * network.n_edges / network.n_nodes,
        "degree_histogram": dict(zip(degrees.tolist(), counts.tolist(), strict=True)),
    }


def _check_state(network: Network, relaxed: Relaxed) -> None:
    if not isinstance(relaxed, Relaxed):
        raise ParameterError(f"relaxed = {relaxed!r}; expected an lmpnet.Relaxed or None")
    if relaxed.network is network:
        return
    same = (
        relaxed.network.edges.shape == network.edges.shape
        and np.array_equal(relaxed.network.edges, network.edges)
        and np.array_equal(relaxed.network.l0, network.l0)
    )
    if not same:
        raise ParameterError(
            f"relaxed is a state of {relaxed.network!r}, not of {network!r} "
            "(edges or initial lengths differ)"
        )


def _split(item, index: int) -> tuple[Network, Relaxed | None]:
    if isinstance(item, Relaxed):
        return item.network, item
    if isinstance(item, Network):
        return item, None
    if isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], Network):
        return item[0], item[1]
    raise ParameterError(
        f"items[{index}] = {item!r}; expected a Network, a Relaxed or a (Network, Relaxed) pair"
    )


def ensemble_statistics(items: Iterable, ddof: int = 1) -> dict[str, Any]:
    """Statistics of an ensemble of realizations: mean and standard deviation of each scalar.

    Args:
        items: the realizations, each one of

            - a :class:`~lmpnet.network.Network` (no relaxed state),
            - a :class:`~lmpnet.relaxation.Relaxed` (its ``network`` is the realization),
            - a pair ``(network, relaxed)`` (``relaxed`` may be None).

            Either every item or none has a relaxed state.
        ddof: delta degrees of freedom of the standard deviation,
            ``std = sqrt(sum (v - mean)^2 / (n - ddof))``; the default 1 is the sample standard
            deviation. With ``n <= ddof`` realizations the standard deviations are NaN.

    Returns:
        A dict with, for each key of :data:`SCALARS`, the mean over realizations under the same
        key (so an ensemble row reads like a single network's) and the standard deviation under
        ``key + "_std"``; ``n_realizations``; and ``degree_histogram``, the pooled histogram
        (``dict[int, int]``, degree -> number of nodes summed over all realizations).
        ``mean_relaxed_over_initial`` and its ``_std`` are NaN when no item has a relaxed state.

    Raises:
        ParameterError: for no items, an item of another type, or a mix of items with and
            without a relaxed state.

    Example:
        >>> from lmpnet import make_network
        >>> nets = [make_network("IV", seed=s, n_nodes=400, side=19.0) for s in range(3)]
        >>> stats = ensemble_statistics(nets)
        >>> stats["n_realizations"], stats["n_edges"] > 0, stats["n_edges_std"] > 0
        (3, True, True)
    """
    ddof = check_integer("ddof", ddof, lo=0)
    pairs = [_split(item, b) for b, item in enumerate(items)]
    if not pairs:
        raise ParameterError("items is empty: an ensemble needs at least one realization")
    n_relaxed = sum(relaxed is not None for _, relaxed in pairs)
    if 0 < n_relaxed < len(pairs):
        raise ParameterError(
            f"{n_relaxed} of {len(pairs)} items have a relaxed state; give one for every "
            "realization or for none"
        )
    rows = [network_statistics(network, relaxed) for network, relaxed in pairs]
    out = aggregate(rows, ddof)
    pooled: dict[int, int] = {}
    for row in rows:
        for degree, count in row["degree_histogram"].items():
            pooled[degree] = pooled.get(degree, 0) + count
    out["degree_histogram"] = dict(sorted(pooled.items()))
    return out


def aggregate(rows: Sequence[Mapping[str, Any]], ddof: int = 1) -> dict[str, Any]:
    """The mean of each :data:`SCALARS` entry of ``rows`` (:func:`network_statistics` dicts,
    one per realization, e.g. read back from a store) under its key, its standard deviation
    (``ddof`` as in :func:`ensemble_statistics`; NaN for ``n <= ddof``) under ``key + "_std"``,
    and ``n_realizations``."""
    if not rows:
        raise ParameterError("rows is empty: an ensemble needs at least one realization")
    out: dict[str, Any] = {"n_realizations": len(rows)}
    for key in SCALARS:
        values = np.array([row[key] for row in rows], dtype=float)
        out[key] = float(values.mean())
        out[key + "_std"] = float(values.std(ddof=ddof)) if len(values) > ddof else math.nan
    return out


def _cell(row: Mapping[str, Any], key: str, fmt: str) -> str:
    value = row.get(key, math.nan)
    if value is None or not np.isfinite(value):
        return "n/a"
    text = fmt.format(value)
    std = row.get(key + "_std")
    if std is not None and np.isfinite(std):
        text += " ± " + fmt.format(std)
    return text


def statistics_table(rows: Mapping[str, Mapping[str, Any]], label: str = "class") -> str:
    """The appendix table in markdown, one row per network class.

    Args:
        rows: label (e.g. ``"I"``, ``"III (25 %)"``) -> a dict of :func:`network_statistics`
            (plain values) or of :func:`ensemble_statistics` (``mean ± std``), in table order.
        label: the header of the label column.

    Returns:
        The table, one line per row after the header and the alignment line, ending without a
        newline. The columns are :data:`TABLE_COLUMNS`; a missing or NaN value prints ``n/a``
        and a NaN standard deviation is left out.

    Example:
        >>> rows = {
        ...     "I": {"n_edges": 8485, "mean_initial_length": 1.0412, "mean_degree": 5.8517},
        ...     "IV": {"n_edges": 6536.0, "n_edges_std": 27.0, "mean_initial_length": 1.2,
        ...            "mean_relaxed_over_initial": 0.8, "mean_degree": 4.85,
        ...            "mean_degree_std": 0.02},
        ... }
        >>> print(statistics_table(rows, label="net"))
        | net | edges | initial mean length / l_tri | relaxed / initial mean length | mean degree |
        |---|---:|---:|---:|---:|
        | I | 8485 | 1.0412 | n/a | 5.85 |
        | IV | 6536 ± 27 | 1.2000 | 0.8000 | 4.85 ± 0.02 |
    """
    header = [label] + [title for _, title, _ in TABLE_COLUMNS]
    lines = [
        "| " + " | ".join(header) + " |",
        "|---|" + "---:|" * len(TABLE_COLUMNS),
    ]
    for name, row in rows.items():
        cells = [str(name).replace("|", r"\|")]
        cells += [_cell(row, key, fmt) for key, _, fmt in TABLE_COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
