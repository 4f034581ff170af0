r"""The 2D pebble game: generic rigidity of a network by counting (Jacobs & Thorpe 1995).

Jacobs & Thorpe, PRL 75, 4051 (1995); Jacobs & Hendrickson, J. Comput. Phys. 137, 346 (1997).
For a bar-joint framework in the plane at generic positions, rigidity depends on the graph
only (Laman 1970): an edge set is independent iff no subgraph of ``n >= 2`` nodes has more than
``2n - 3`` of its edges. The pebble game tests this edge by edge in ``O(N E)`` worst case
(close to linear in practice) and yields the floppy modes, the states of self-stress and the
rigid-cluster decomposition. :mod:`lmpnet.rigidity` compares it with the numerical null space
of the rigidity matrix (they agree exactly at generic positions) and uses its clusters.

Written here in pure Python (no maintained package implements it; its run time on the paper's
networks: docs/api/analysis.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from lmpnet.errors import ParameterError
from lmpnet.network import Network

__all__ = ["PebbleGame", "pebble_game"]


class _Pebbles:
    """The (2, 3) pebble game on ``n`` nodes: two pebbles each, independent edges directed.

    An independent edge is covered by one pebble of its tail; ``out[v]`` lists the heads of
    the edges ``v`` covers. A free pebble is fetched for ``v`` by a depth-first search along
    the directed edges to a node with a free pebble and reversing the path (the pebble moves
    to ``v``, each edge on the path is covered by the pebble of its former head).
    """

    def __init__(self, n: int):
        self.free = [2] * n
        self.out: list[list[int]] = [[] for _ in range(n)]

    def fetch(self, v: int, keep: dict[int, int], dead=None) -> tuple[bool, set]:
        """Bring one free pebble to ``v``, leaving at least ``keep[x]`` free pebbles on each
        ``x`` in ``keep`` (these may be passed through: that leaves their free pebbles where
        they are) and not entering ``dead`` (known to reach none). Returns (found, the visited
        nodes with those of ``keep`` if not found)."""
        parent = {v: -1}
        stack = [v]
        out, free = self.out, self.free
        while stack:
            w = stack.pop()
            for x in out[w]:
                if x in parent or (dead is not None and x in dead):
                    continue
                parent[x] = w
                if free[x] > keep.get(x, 0):
                    free[x] -= 1
                    while x != v:  # reverse the path v -> ... -> x
                        p = parent[x]
                        out[p].remove(x)
                        out[x].append(p)
                        x = p
                    free[v] += 1
                    return True, set()
                stack.append(x)
        return False, set(parent) | set(keep)

    def gather(self, u: int, v: int, on_u: int, on_v: int) -> tuple[bool, set]:
        """Gather ``on_u`` free pebbles on ``u`` and ``on_v`` on ``v``; on failure, the visited
        set of the failed search (with ``u``, ``v``)."""
        while self.free[u] < on_u:
            found, visited = self.fetch(u, {v: on_v})
            if not found:
                return False, visited
        while self.free[v] < on_v:
            found, visited = self.fetch(v, {u: on_u})
            if not found:
                return False, visited
        return True, set()


@dataclass(frozen=True, eq=False)
class PebbleGame:
    """The result of :func:`pebble_game`.

    Attributes:
        held: True if the boundary was held (one rigid ground), False for the free network.
        free_pebbles: pebbles left at the end: the dimension of the space of infinitesimal
            motions (trivial ones included) for generic positions.
        trivial: the rigid-body motions among them: 3 for the held network (the ground's; every
            piece touches it), 3 per connected piece of >= 2 nodes and 2 per isolated node for
            the free network.
        independent: ``(E,)`` bool, edges found independent (the others are redundant: each
            closes a state of self-stress). Which edges are redundant depends on the order; how
            many does not.
        cluster: ``(E,)`` int, rigid-cluster label of each edge, ``0..n_clusters-1``, labels in
            order of first appearance; every edge is in exactly one cluster.
        ground: label of the cluster of the held boundary (``held``), else -1.
        seconds: ``{"game": ..., "clusters": ...}`` run times.
    """

    held: bool
    free_pebbles: int
    trivial: int
    independent: np.ndarray
    cluster: np.ndarray
    ground: int
    n_held_edges: int = 0
    seconds: dict = field(default_factory=dict)

    @property
    def floppy(self) -> int:
        """Floppy modes, ``free_pebbles - trivial`` (held: ``dim null(R_I)`` generically)."""
        return self.free_pebbles - self.trivial

    @property
    def redundant(self) -> int:
        """Redundant edges (for the held game, with the held-held edges: the frame implies
        them)."""
        return int((~self.independent).sum())

    @property
    def self_stress(self) -> int:
        """Independent states of self-stress: ``redundant`` less, for the held game, the edges
        joining two held nodes (= ``rows - rank R_I``, generically)."""
        return self.redundant - self.n_held_edges

    @property
    def n_clusters(self) -> int:
        return int(self.cluster.max(initial=-1)) + 1

    def cluster_sizes(self) -> np.ndarray:
        """``(n_clusters,)`` number of edges in each rigid cluster."""
        return np.bincount(self.cluster, minlength=self.n_clusters)

    def largest_cluster_fraction(self) -> float:
        """Fraction of the edges in the largest rigid cluster."""
        return float(self.cluster_sizes().max(initial=0)) / max(1, len(self.cluster))


def _ground_frame(boundary_nodes: np.ndarray) -> list[tuple[int, int]]:
    """A minimally rigid (Laman) frame on the held nodes: ``b0-b1`` and every other to both."""
    b = boundary_nodes.tolist()
    if len(b) < 2:
        return []
    frame = [(b[0], b[1])]
    for c in b[2:]:
        frame += [(b[0], c), (b[1], c)]
    return frame


def beyond_the_count(network: Network) -> str | None:
    """Why the 2D central-force count (pebble game, Maxwell, rigidity matrix) does not apply to
    ``network``, or None: it must be 2D, held at its boundary (not periodic) and unbent."""
    if network.dim != 2:
        return f"the network is {network.dim}D (the count here is 2D)"
    if network.periodic:
        return "the network is periodic (the count here needs a held boundary)"
    if network.n_angles:
        return f"the network has {network.n_angles} bending angle(s) (central forces only)"
    return None


def check_countable(network: Network, what: str) -> None:
    """Raise :class:`ParameterError` naming ``what`` if :func:`beyond_the_count` objects."""
    why = beyond_the_count(network)
    if why is not None:
        raise ParameterError(f"{what}: {why}")


def pebble_game(
    network: Network, *, held: bool = True, edges: np.ndarray | None = None
) -> PebbleGame:
    r"""The 2D pebble game: generic floppy modes, self-stresses and rigid clusters.

    Jacobs & Thorpe, PRL 75, 4051 (1995); Jacobs & Hendrickson, J. Comput. Phys. 137, 346
    (1997). Every node has two pebbles (its dofs). An edge ``(u, v)`` is independent iff four
    free pebbles can be gathered on ``u`` and ``v`` (Laman's count: no subgraph of ``n`` nodes
    has more than ``2n - 3`` independent edges); one of them then covers it, else it is
    redundant. For generic positions the free pebbles left are ``2N - rank R``, exactly.

    **Held boundary.** The held nodes act together as one rigid body (the ground): they are
    joined first by a minimally rigid frame of ``2|B| - 3`` extra edges (``b0 b1`` and each
    other held node to both), after which the game runs on the network's edges. Motions of the
    framed network are the held network's floppy modes plus the ground's 3 rigid-body
    motions, so ``floppy = free pebbles - 3 = dim null(R_I)`` for generic positions. Edges
    joining two held nodes come out redundant (they are implied by the frame) and belong to
    the ground's cluster.

    **Rigid clusters** (Jacobs & Hendrickson's decomposition): for an edge not yet labelled,
    three pebbles are pinned on its nodes (its rigid-body motions); every node reachable from
    the growing cluster that cannot get a free pebble is rigid with it (with all the nodes its
    failed search visited); the edges with both nodes in the set form the cluster.

    Args:
        network: the network; only its topology (and ``boundary``) is used: the result holds
            for generic positions.
        held: hold the boundary (default) or play on the free network.
        edges: ``(E', 2)`` edges to play instead of ``network.edges`` (e.g. a subset).

    Returns:
        A :class:`PebbleGame` (edge arrays follow ``edges``).

    Example:
        >>> import lmpnet
        >>> square = lmpnet.Network([[0, 0], [1, 0], [1, 1], [0, 1]],
        ...                         [[0, 1], [1, 2], [2, 3], [3, 0]], [True, False, False, False])
        >>> game = pebble_game(square, held=False)
        >>> game.floppy, game.n_clusters  # a free square shears: one mode, four bars
        (1, 4)
        >>> pebble_game(square).floppy  # one corner held: it turns about it as well
        2
    """
    check_countable(network, "pebble_game")
    t0 = time.perf_counter()
    n = network.n_nodes
    edges = network.edges if edges is None else np.asarray(edges, dtype=np.int64)
    pairs = [tuple(e) for e in edges.tolist()]
    frame = _ground_frame(np.flatnonzero(network.boundary)) if held else []
    game = _Pebbles(n)
    independent = _play(game, frame, pairs)
    free_pebbles = sum(game.free)
    t1 = time.perf_counter()
    label = _rigid_clusters(game, frame + pairs)
    # Relabel the network's edges 0.. in order of appearance; the frame's label is the ground.
    network_labels = label[len(frame) :]
    _, first, inverse = np.unique(network_labels, return_index=True, return_inverse=True)
    cluster = np.argsort(np.argsort(first))[inverse]
    ground = -1
    if frame:
        hits = np.flatnonzero(network_labels == label[0])
        ground = int(cluster[hits[0]]) if hits.size else -1
    return PebbleGame(
        held=held,
        free_pebbles=int(free_pebbles),
        trivial=_trivial_motions(n, edges, held, bool(frame)),
        independent=independent,
        cluster=cluster.astype(np.int64),
        ground=ground,
        n_held_edges=int(network.boundary[edges].all(axis=1).sum()) if held else 0,
        seconds={"game": t1 - t0, "clusters": time.perf_counter() - t1},
    )


def _play(game: _Pebbles, frame: list, pairs: list) -> np.ndarray:
    """Play the frame, then ``pairs``: ``(E,)`` bool, which of ``pairs`` are independent."""
    independent = np.zeros(len(pairs), dtype=bool)
    # region[v]: id of the latest rigid region (a failed search) that v was found in. Regions
    # stay rigid as edges are added, so an edge inside one is redundant with no search.
    region = [-1] * len(game.free)
    n_regions = 0
    for k, (u, v) in enumerate(frame + pairs):
        if region[u] >= 0 and region[u] == region[v]:
            continue
        ok, visited = game.gather(u, v, 2, 2)
        if ok:
            game.free[u] -= 1
            game.out[u].append(v)
            if k >= len(frame):
                independent[k - len(frame)] = True
        else:
            if k < len(frame):  # a Laman frame is independent; this cannot happen
                raise RuntimeError("pebble game: the ground frame came out redundant")
            for w in visited:
                region[w] = n_regions
            n_regions += 1
    return independent


def _rigid_clusters(game: _Pebbles, all_pairs: list) -> np.ndarray:
    """``(E,)`` int: the rigid-cluster label of each edge of ``all_pairs`` (the played game's
    edges), labels in the order clusters are found (Jacobs & Hendrickson's decomposition)."""
    neighbours: list[list[tuple[int, int]]] = [[] for _ in range(len(game.free))]
    for k, (u, v) in enumerate(all_pairs):
        neighbours[u].append((v, k))
        neighbours[v].append((u, k))
    label = np.full(len(all_pairs), -1, dtype=np.int64)
    n_clusters = 0
    for k, (u, v) in enumerate(all_pairs):
        if label[k] >= 0:
            continue
        rigid = _rigid_with(game, k, u, v, neighbours)
        for x in rigid:
            for y, e in neighbours[x]:
                if label[e] < 0 and y in rigid:
                    label[e] = n_clusters
        n_clusters += 1
    return label


def _rigid_with(game: _Pebbles, k: int, u: int, v: int, neighbours) -> set[int]:
    """The nodes rigid with edge ``k = (u, v)``: three pebbles pinned on it (its rigid-body
    motions), every node reachable from the growing set that cannot get a free pebble is rigid
    with it, with all the nodes its failed search visited."""
    ok, _ = game.gather(u, v, 2, 1)
    if not ok:  # two nodes joined by an edge always give three pebbles
        raise RuntimeError(f"pebble game: cannot pin edge {k} ({u}, {v})")
    pinned = {u: 2, v: game.free[v]}  # the pair's 3 rigid-body motions
    rigid = {u, v}
    floppy_here: set[int] = set()
    queue = [w for w, _ in neighbours[u]] + [w for w, _ in neighbours[v]]
    dead: set[int] = set()  # rigid nodes but u, v: closed, no pebble to take
    while queue:
        w = queue.pop()
        if w in rigid or w in floppy_here:
            continue
        if game.free[w]:
            floppy_here.add(w)
            continue
        found, visited = game.fetch(w, pinned, dead=dead)
        if found:
            floppy_here.add(w)
            continue
        for x in visited - rigid:
            rigid.add(x)
            dead.add(x)
            queue.extend(y for y, _ in neighbours[x])
    return rigid


def _trivial_motions(n: int, edges: np.ndarray, held: bool, framed: bool) -> int:
    """The rigid-body motions among the free pebbles (:attr:`PebbleGame.trivial`)."""
    if held:
        # The framed network is one piece (every piece touches the boundary): 3 rigid motions;
        # a single held node has no frame, and holding it removes only its 2 translations.
        return 3 if framed else 2
    adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, labels = connected_components(adjacency, directed=False)
    sizes = np.bincount(labels)
    return int(3 * (sizes >= 2).sum() + 2 * (sizes == 1).sum())
