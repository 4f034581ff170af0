"""The networkx form of a network, both ways: :func:`to_graph` and :func:`from_graph`.

:meth:`lmpnet.network.Network.to_networkx` and :meth:`~lmpnet.network.Network.from_networkx`
are these two. Nodes carry ``pos`` and ``boundary`` (held nodes also ``held_at``); edges carry
``k``, ``l0``, ``rest_length``, ``stiffness_disorder``, ``index`` (the edge's row) and,
periodic, ``image``; the graph carries ``kind``, ``seed``, ``cell`` and, periodic, ``tilt``.
A graph from elsewhere (no such attributes) is read through :mod:`lmpnet.assembly`: its
boundary chosen by a rule, what nothing holds dropped.

Nothing here imports the network: :func:`from_graph` is given the class to build.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from lmpnet.assembly import Boundary, as_boundary, assemble_fields
from lmpnet.errors import NetworkError

__all__ = ["from_graph", "to_graph"]

_AXES = "xyz"


def to_graph(network, positions: np.ndarray | None = None, plain: bool = False):
    """``network`` (a :class:`~lmpnet.network.Network`) as a ``networkx.Graph``; see
    :meth:`~lmpnet.network.Network.to_networkx` for the attributes, ``positions`` and
    ``plain``."""
    import networkx as nx

    x = network.positions if positions is None else network.check_positions(positions)
    if plain:
        return _plain_graph(to_graph(network, positions))
    tilt = {"tilt": network.tilt} if network.periodic else {}
    graph = nx.Graph(kind=network.kind, seed=network.seed, cell=network.cell, **tilt)
    held_at = {}
    if network.held_positions is not None:  # where held nodes are held, when not where they are
        held_at = dict(zip(np.flatnonzero(network.boundary).tolist(),
                           map(tuple, network.held_positions.tolist()), strict=True))  # fmt: skip
    for i in range(network.n_nodes):
        at = {"held_at": held_at[i]} if i in held_at else {}
        graph.add_node(i, pos=tuple(map(float, x[i])), boundary=bool(network.boundary[i]), **at)
    for b, (i, j) in enumerate(network.edges.tolist()):
        image = {} if network.images is None else {"image": tuple(network.images[b].tolist())}
        graph.add_edge(
            i,
            j,
            index=b,
            k=float(network.k[b]),
            l0=float(network.l0[b]),
            rest_length=float(network.rest_length[b]),
            stiffness_disorder=bool(network.stiffness_disorder[b]),
            **image,
        )
    if positions is not None:  # the lengths at these positions (a relaxed state's)
        lengths = network.lengths(x).tolist()
        for b, (i, j) in enumerate(network.edges.tolist()):
            graph.edges[i, j]["length"] = lengths[b]
    return graph


def _plain_graph(graph):
    """``graph`` with every tuple attribute spread into numbers (``pos`` -> ``x``, ``y``...)."""

    def spread(data: dict, name: str, prefix: str, names=_AXES) -> None:
        value = data.pop(name, None)
        if value is not None:
            data.update({f"{prefix}{names[a]}": v for a, v in enumerate(value)})

    for _, data in graph.nodes(data=True):
        spread(data, "pos", "")
        spread(data, "held_at", "held_")
    for _, _, data in graph.edges(data=True):
        spread(data, "image", "image_")
    spread(graph.graph, "cell", "cell_", names="0123456")
    if graph.graph.get("seed") is None:
        graph.graph.pop("seed", None)
    return graph


def _nodes_and_edges(graph, pos):
    """``(nodes, positions (N, d), edge_list, edges (E, 2))`` of an undirected graph."""
    import networkx as nx

    if graph.is_directed() or graph.is_multigraph():
        raise NetworkError(f"graph: a {type(graph).__name__}; expected an undirected "
                           "networkx.Graph (convert with nx.Graph(graph))")  # fmt: skip
    nodes = list(graph.nodes)
    if not nodes:
        raise NetworkError("graph has no nodes")
    coords = pos if isinstance(pos, Mapping) else nx.get_node_attributes(graph, pos)
    missing = [v for v in nodes if v not in coords]
    if missing:
        raise NetworkError(f"graph: node {missing[0]!r} has no position ({pos!r} attribute; "
                           f"{len(missing)} node(s) without)")  # fmt: skip
    lengths = {len(np.ravel(coords[v])) for v in nodes}
    if len(lengths) != 1:
        raise NetworkError(f"graph: positions of {sorted(lengths)} coordinates; expected all "
                           "2 or all 3")  # fmt: skip
    positions = np.array([np.ravel(coords[v]) for v in nodes], dtype=float)
    index = {v: i for i, v in enumerate(nodes)}
    edge_list = list(graph.edges(data=True))
    if all("index" in data for _, _, data in edge_list):  # lmpnet's own export: its order
        edge_list.sort(key=lambda item: item[2]["index"])
    edges = np.array([(index[u], index[v]) for u, v, _ in edge_list], dtype=np.int64)
    return nodes, positions, edge_list, edges


def _held_at(graph, nodes, held, rule: Boundary, dim: int) -> np.ndarray | None:
    """``(N, d)`` the nodes' ``held_at`` (NaN rows for the others), when every held node has one."""
    at = [graph.nodes[v].get("held_at") for v in nodes]
    if rule.rule in ("attribute", "periodic") and any(a is not None for a in at) and all(
        a is not None for a, h in zip(at, held, strict=True) if h
    ):
        return np.array([a if a is not None else np.full(dim, np.nan) for a in at], dtype=float)
    return None


def from_graph(
    cls,
    graph,
    pos: str | Mapping | None = "pos",
    *,
    boundary: Boundary | str | np.ndarray | None = None,
    strict: bool = False,
    cell: Sequence[float] | None = None,
    k: str | float = "k",
    rest_length: str | float = "rest_length",
    l_tri: float = 1.0,
):
    """A network of class ``cls`` from a ``networkx`` graph: the inverse of :func:`to_graph`.
    The arguments are :meth:`lmpnet.network.Network.from_networkx`'s."""
    nodes, positions, edge_list, edges = _nodes_and_edges(graph, pos)

    def edge_values(value, default):
        if not isinstance(value, str):
            return value
        return np.array([data.get(value, default) for _, _, data in edge_list], dtype=float)

    held = [graph.nodes[v].get("boundary") for v in nodes]
    images = [data.get("image") for _, _, data in edge_list]
    if boundary is None and edge_list and all(i is not None for i in images):
        boundary = Boundary.periodic()  # lmpnet's export of a periodic network
    elif boundary is None and all(h is not None for h in held):
        boundary = Boundary.attribute()
    rule = as_boundary(boundary)
    per_edge = {}
    if all("l0" in data for _, _, data in edge_list):
        per_edge["l0"] = edge_values("l0", 0.0)
    if all("stiffness_disorder" in data for _, _, data in edge_list):
        per_edge["stiffness_disorder"] = edge_values("stiffness_disorder", 0.0).astype(bool)
    assembled = assemble_fields(
        positions, edges, boundary=rule, where="graph",
        cell=graph.graph.get("cell") if cell is None else cell,
        tilt=float(graph.graph.get("tilt", 0.0)), k=edge_values(k, 1.0),
        rest_length=edge_values(rest_length, 0.0), node_ids=np.array(nodes, dtype=object),
        attributes={"boundary": np.array(held, dtype=bool)} if rule.rule == "attribute" else {},
        strict=strict, source={"format": "networkx"}, l_tri=l_tri, per_edge=per_edge,
        fields={name: graph.graph[name] for name in ("kind", "seed") if name in graph.graph},
        held_at=_held_at(graph, nodes, held, rule, positions.shape[1]),
    )  # fmt: skip
    network = assembled.build(cls)
    if rule.rule == "periodic" and all(i is not None for i in images):
        _check_images(network, images, edge_list)
    return network


def _check_images(network, images, edge_list) -> None:
    """Each edge is its nodes' closest image; the graph's images agree up to the edge's
    direction (an undirected graph does not keep it)."""
    if len(images) != len(network.edges):
        return
    given = np.array(images, dtype=np.int64)
    same = (given == network.images).all(axis=1) | (given == -network.images).all(axis=1)
    if not same.all():
        b = int(np.flatnonzero(~same)[0])
        raise NetworkError(f"graph: edge {edge_list[b][:2]} has image {images[b]}, but its "
                           f"closest image is {network.images[b].tolist()} (up to sign): "
                           "is an edge longer than half the cell?")  # fmt: skip
