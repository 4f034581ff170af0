r"""Maxwell counting and the rigidity matrix of a held network: constraints against dofs.

The rigidity (compatibility) matrix ``R`` ``(E, 2N)``: row ``b`` of edge ``(i, j)`` holds the unit
vector ``n_b = (x_j - x_i) / l_b`` at node ``j``'s dofs and ``-n_b`` at node ``i``'s, so that
``(R u)_b`` is the first-order stretch of edge ``b`` under displacements ``u``. The held boundary
removes its nodes' dofs: the interior block ``R_I`` (columns of the ``M`` interior nodes, rows of
the edges with a free node) decides everything. A floppy mode is ``u_I != 0`` with
``R_I u_I = 0``; a state of self-stress is ``s != 0`` with ``R_I^T s = 0``.

- :func:`maxwell_count`: dofs ``2 M`` against constraints; ``max(0, dofs - constraints)`` is a
  lower bound on the floppy modes.
- :func:`floppy_modes`: ``dim null(R_I)`` from a dense SVD (exact up to a stated rank
  tolerance; up to :data:`DENSE_MAX_DOFS` dofs). Beyond, :func:`lmpnet.pebble.pebble_game`
  counts them exactly for generic positions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.pebble import check_countable

__all__ = [
    "DENSE_MAX_DOFS",
    "MaxwellCount",
    "NullSpace",
    "active_edges",
    "at_positions",
    "floppy_modes",
    "free_dofs",
    "maxwell_count",
    "rigidity_matrix",
]

DENSE_MAX_DOFS = 6000
"""Largest ``2 M`` for which :func:`floppy_modes` runs a dense SVD (its measured cost:
docs/api/analysis.md)."""


def at_positions(network: Network, positions) -> np.ndarray:
    """``positions`` checked against ``network``, or its initial positions if None."""
    return network.positions if positions is None else network.check_positions(positions)


def rigidity_matrix(network: Network, positions: np.ndarray | None = None) -> sp.csr_matrix:
    r"""``(E, 2N)`` rigidity (compatibility) matrix ``R`` at ``positions`` (initial by default).

    Row ``b`` of edge ``(i, j)``: ``n_b`` at columns ``2j, 2j+1`` and ``-n_b`` at ``2i, 2i+1``,
    ``n_b = (x_j - x_i) / |x_j - x_i|``; dofs ordered ``x0, y0, x1, ...`` as in
    :meth:`~lmpnet.springs.Springs.hessian`. ``(R u)_b = n_b . (u_j - u_i)`` is the stretch of
    edge ``b`` to first order in the displacements ``u``.

    Raises:
        ParameterError: an edge of zero length (its direction is undefined).
    """
    check_countable(network, "rigidity_matrix")
    x = at_positions(network, positions)
    d = network.bond_vectors(x)
    l = np.linalg.norm(d, axis=1)
    if np.any(l == 0):
        b = int(np.flatnonzero(l == 0)[0])
        raise ParameterError(f"edge {b} {network.edges[b].tolist()} has length 0 at positions")
    n = d / l[:, None]
    i, j = network.edges[:, 0], network.edges[:, 1]
    rows = np.repeat(np.arange(network.n_edges), 4)
    cols = np.column_stack([2 * j, 2 * j + 1, 2 * i, 2 * i + 1]).ravel()
    vals = np.column_stack([n, -n]).ravel()
    return sp.csr_matrix((vals, (rows, cols)), shape=(network.n_edges, 2 * network.n_nodes))


def free_dofs(network: Network) -> np.ndarray:
    return np.repeat(network.interior, 2)


def active_edges(network: Network) -> np.ndarray:
    """``(E,)`` bool, the edges with at least one free node (the others join two held nodes)."""
    return network.interior[network.edges].any(axis=1)


# -- Maxwell ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MaxwellCount:
    """Maxwell's count for the held network.

    Attributes:
        n_nodes: ``N``.
        n_free: ``M``, the interior (free) nodes.
        dofs: ``2 M``.
        constraints: edges with at least one free node (edges joining two held nodes constrain
            nothing).
        floppy_bound: ``max(0, dofs - constraints)``, a lower bound on the floppy modes
            (``dim null(R_I) = dofs - rank(R_I) >= dofs - constraints``).
        self_stress_bound: ``max(0, constraints - dofs)``, a lower bound on the states of
            self-stress.
        mean_degree: ``z = 2 E / N`` over all nodes and edges (the paper's mean degree).
        interior_mean_degree: mean degree of the interior nodes.
    """

    n_nodes: int
    n_free: int
    dofs: int
    constraints: int
    floppy_bound: int
    self_stress_bound: int
    mean_degree: float
    interior_mean_degree: float


def maxwell_count(network: Network) -> MaxwellCount:
    """Maxwell's count of ``network`` with its boundary held (see :class:`MaxwellCount`)."""
    check_countable(network, "maxwell_count")
    n_free = int(network.interior.sum())
    dofs = 2 * n_free
    constraints = int(active_edges(network).sum())
    degree = network.degree
    return MaxwellCount(
        n_nodes=network.n_nodes,
        n_free=n_free,
        dofs=dofs,
        constraints=constraints,
        floppy_bound=max(0, dofs - constraints),
        self_stress_bound=max(0, constraints - dofs),
        mean_degree=2.0 * network.n_edges / network.n_nodes,
        interior_mean_degree=float(degree[network.interior].mean()) if n_free else float("nan"),
    )


# -- numerical null space -----------------------------------------------------------------------


@dataclass(frozen=True)
class NullSpace:
    """Floppy modes and self-stresses from the singular values of ``R_I``.

    Attributes:
        floppy: ``dim null(R_I) = dofs - rank``, the floppy modes of the held network.
        self_stress: ``rows - rank``, the states of self-stress (``R_I^T s = 0``).
        rank: number of singular values above ``tolerance``.
        dofs, rows: ``2 M`` and the number of edges with a free node.
        tolerance: ``sigma_max * max(rows, dofs) * eps`` (numpy's ``matrix_rank`` default).
        sigma_max: the largest singular value.
        sigma_above: the smallest singular value above ``tolerance`` (inf if none).
        sigma_below: the largest singular value at or below it (0 if none; a zero mode whose
            dofs exceed the rows has no singular value at all).
        seconds: time of the SVD.
    """

    floppy: int
    self_stress: int
    rank: int
    dofs: int
    rows: int
    tolerance: float
    sigma_max: float
    sigma_above: float
    sigma_below: float
    seconds: float

    @property
    def gap(self) -> float:
        """``sigma_above / max(sigma_below, tolerance)``: how clearly the rank is decided."""
        return self.sigma_above / max(self.sigma_below, self.tolerance)


def floppy_modes(
    network: Network, positions: np.ndarray | None = None, *, max_dofs: int = DENSE_MAX_DOFS
) -> NullSpace:
    r"""Floppy-mode count ``dim null(R_I)`` from the singular values of the interior block.

    ``R_I`` is :func:`rigidity_matrix` at ``positions`` restricted to the rows of edges with a
    free node and the columns of the free dofs; its null space is that of the unstressed
    Hessian ``R_I^T C R_I`` (``C > 0`` does not change it). The rank counts the singular
    values above ``tol = sigma_max max(rows, dofs) eps``, the usual bound on the round-off of a
    backward-stable SVD (numpy ``matrix_rank``); :attr:`NullSpace.gap` says how far the
    nearest singular values sit from it. At random (generic) positions the gap is wide and
    the count equals the pebble game's (tested); at special positions (a regular lattice)
    geometric degeneracies make it larger than the generic count.

    Dense SVD (LAPACK gesdd), ``O(rows dofs^2)``: refused above ``max_dofs`` dofs. Beyond,
    use :func:`pebble_game` (exact for generic positions): scipy has no sparse rank-revealing
    QR, and ``eigsh`` near zero of the Hessian counts a null space of thousands of modes
    poorly.
    """
    check_countable(network, "floppy_modes")
    free = free_dofs(network)
    dofs = int(free.sum())
    if dofs > max_dofs:
        raise ParameterError(
            f"{dofs} free dofs > max_dofs = {max_dofs}: a dense SVD is too large; use "
            "pebble_game (exact for generic positions) or raise max_dofs"
        )
    from scipy.linalg import svdvals

    active = active_edges(network)
    block = rigidity_matrix(network, positions)[active][:, free].toarray()
    t0 = time.perf_counter()
    sigma = svdvals(block) if block.size else np.zeros(0)
    seconds = time.perf_counter() - t0
    rows = block.shape[0]
    sigma_max = float(sigma.max(initial=0.0))
    tolerance = sigma_max * max(rows, dofs) * np.finfo(float).eps
    above = sigma > tolerance
    rank = int(above.sum())
    return NullSpace(
        floppy=dofs - rank,
        self_stress=rows - rank,
        rank=rank,
        dofs=dofs,
        rows=rows,
        tolerance=float(tolerance),
        sigma_max=sigma_max,
        sigma_above=float(sigma[above].min(initial=np.inf)),
        sigma_below=float(sigma[~above].max(initial=0.0)),
        seconds=seconds,
    )
