"""A :class:`Reading`: a network read from elsewhere, and what the reader did.

:func:`assemble` is where every file reader ends: the nodes and edges it read go through
:func:`lmpnet.assembly.assemble_fields` (the boundary rule, what is dropped) and are validated
as a :class:`~lmpnet.network.Network`. :func:`from_networkx` is
:meth:`Network.from_networkx <lmpnet.network.Network.from_networkx>`.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lmpnet.assembly import Boundary, assemble_fields
from lmpnet.network import Network

__all__ = ["Reading", "assemble", "from_networkx", "sha256"]


def sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (hex), its identity in the provenance."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass(frozen=True, eq=False)
class Reading:
    """A network read from elsewhere, and what the reader did.

    Attributes:
        network: the validated network (only what is joined to a held node).
        node_ids: ``(N,)`` the file's identifier of each node kept (LAMMPS atom IDs, CSV ``id``
            or row, networkx node labels).
        edge_ids: ``(E,)`` the file's identifier of each edge kept (LAMMPS bond IDs, rows).
        dropped_nodes, dropped_edges, dropped_pieces: what was not joined to a held node
            (isolated nodes count as pieces).
        image_flags: ``(N, d)`` the LAMMPS image flags of the kept atoms, if the file has them.
        source: ``{"file", "sha256", "format", "boundary"}``.
    """

    network: Network
    node_ids: np.ndarray
    edge_ids: np.ndarray
    dropped_nodes: int = 0
    dropped_edges: int = 0
    dropped_pieces: int = 0
    image_flags: np.ndarray | None = None
    source: Mapping[str, Any] = field(default_factory=dict)

    def summary(self) -> str:
        n = self.network
        return (f"{n.n_nodes} nodes, {n.n_edges} edges, {int(n.boundary.sum())} held; dropped "
                f"{self.dropped_nodes} node(s), {self.dropped_edges} edge(s) in "
                f"{self.dropped_pieces} piece(s)")  # fmt: skip


def assemble(
    positions: np.ndarray,
    edges: np.ndarray,
    *,
    boundary: Boundary,
    where: str,
    source: Mapping[str, Any] | None = None,
    **options,
) -> Reading:
    """The :class:`Reading` of nodes and edges read from ``where``: the boundary chosen by
    ``boundary``, what touches no held node dropped (or refused with ``strict``), validated.

    Args:
        positions: ``(N, d)`` node coordinates; edges ``(E, 2)`` 0-based node rows.
        boundary: the rule (:class:`~lmpnet.assembly.Boundary`).
        where: the file, as error messages name it.
        source: the provenance (``file``, ``sha256``, ``format``), kept in ``network.params``.
        options: the other arguments of :func:`lmpnet.assembly.assemble_fields` (``cell``,
            ``tilt``, ``k``, ``rest_length``, ``node_ids``, ``edge_ids``, ``attributes``,
            ``strict``, ``l_tri``, ``image_flags``, ``per_edge``, ``fields``, ``held_at``).
    """
    assembled = assemble_fields(
        positions, edges, boundary=boundary, where=where, source=source, **options
    )
    return Reading(
        assembled.build(Network), assembled.node_ids, assembled.edge_ids,
        image_flags=assembled.image_flags, source=dict(source or {}), **assembled.dropped,
    )  # fmt: skip


def from_networkx(graph, pos: str | Mapping | None = "pos", **options) -> Network:
    """A network from a ``networkx`` graph: :meth:`lmpnet.network.Network.from_networkx`
    (which documents ``pos`` and the ``options``: ``boundary``, ``strict``, ``cell``, ``k``,
    ``rest_length``, ``l_tri``), the inverse of :meth:`~lmpnet.network.Network.to_networkx`.
    """
    return Network.from_networkx(graph, pos, **options)
