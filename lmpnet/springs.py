r"""The spring laws: the one definition of every spring's energy.

For a spring of current length ``l`` (``l1`` in the paper), rest length ``lt`` and
``r = l - lt``:

.. math::

    \text{harmonic:}\quad e(l) = \tfrac12 c_2 r^2 \qquad
    \text{quartic:}\quad e(l) = \tfrac12 c_2 r^2 + \tfrac14 c_4 r^4

with the stiffness switch ``D`` (``Network.stiffness_disorder``)::

    D = l0 (stiffness_disorder False):  c2 = k,       c4 = k
    D = 1  (stiffness_disorder True):   c2 = k / l0,  c4 = k / l0**3

Everything else is derived here from :meth:`Springs.bond_energy` and its two derivatives: the
node forces ``f = -dE/dx`` and the sparse Hessian used by the reference engine, and the LAMMPS
coefficients and tables (:meth:`Springs.lammps_coefficients`, :meth:`Springs.tabulate`). This is
the single place where LAMMPS's conventions are converted:

    bond_style harmonic:  E = K (r - r0)^2                        K = c2/2, r0 = lt
                          (and back, reading a file: c2 = 2K, Springs.from_lammps_harmonic)
    bond_style class2:    E = K2 dr^2 + K3 dr^3 + K4 dr^4          K2 = c2/2, K3 = 0, K4 = c4/4
    bond_style table:     rows (r, E(r), F(r) = -dE/dr)

A network with angles (bending rigidity, :mod:`lmpnet.bending`) adds their energy: ``Springs``
carries them as ``bending`` and :meth:`Springs.energy`, :meth:`Springs.forces`,
:meth:`Springs.hessian` and :meth:`Springs.hessian_bound` include it. Without angles
``bending`` is None and nothing is computed for it.

Springs at positions: :func:`interior_force` (the residual every relaxation is judged by) and
:func:`force_floor` (its round-off floor), used by both engines and by :func:`lmpnet.relax`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from lmpnet.bending import Bending
from lmpnet.errors import ParameterError
from lmpnet.network import Network

__all__ = [
    "LAMMPS_STYLES",
    "LAWS",
    "Springs",
    "check_law",
    "force_floor",
    "interior_force",
    "over_length",
    "spring_curvature",
    "spring_energy",
    "spring_tension",
]

_CONVEXITY: dict[bytes, float] = {}
"""Springs.convexity's eigenvalues by the content they depend on (edges, c2, interior)."""
_CONVEXITY_SIZE = 32

LAWS = ("harmonic", "quartic")
"""The spring laws: ``"harmonic"`` (the paper's "linear") and ``"quartic"`` ("nonlinear")."""

LAMMPS_STYLES = {"harmonic": ("harmonic", "table"), "quartic": ("class2", "table")}
"""LAMMPS bond styles that represent each law; the first is exact and is the default."""


def check_law(law: str) -> str:
    """Return ``law`` if it is one of :data:`LAWS`, else raise naming the allowed values."""
    if law not in LAWS:
        raise ParameterError(f"law = {law!r}; expected one of {', '.join(map(repr, LAWS))}")
    return law


def spring_energy(l, c2, c4, lt):
    """Energy of a spring of length ``l``: ``e = c2 r^2 / 2 + c4 r^4 / 4`` with ``r = l - lt``."""
    r = l - lt
    r2 = r * r
    return 0.5 * c2 * r2 + 0.25 * c4 * r2 * r2


def spring_tension(l, c2, c4, lt):
    """Tension ``t = de/dl = c2 r + c4 r^3``: positive when stretched (LAMMPS's F is ``-t``)."""
    r = l - lt
    return c2 * r + c4 * r * r * r


def spring_curvature(l, c2, c4, lt):
    """Curvature ``d2e/dl2 = c2 + 3 c4 r^2``."""
    r = l - lt
    return c2 + 3.0 * c4 * r * r


def over_length(values: np.ndarray, l: np.ndarray, at_zero=0.0) -> np.ndarray:
    """``values / l`` where ``l > 0``, else ``at_zero`` (broadcast): how lmpnet divides a
    spring's tension by its length (a spring of length 0 has no direction; ``at_zero`` is the
    finite stand-in: ``c2`` in :meth:`Springs.tension_over_length`, 0 in a stress sum, whose
    term ``r r^T`` is 0 there anyway)."""
    out = np.array(np.broadcast_to(at_zero, np.shape(l)), dtype=float)
    np.divide(values, l, out=out, where=l > 0)
    return out


@dataclass(frozen=True, eq=False)
class Springs:
    """Per-edge coefficients of one law on one network, with energy, forces and Hessian.

    Attributes:
        law: ``"harmonic"`` or ``"quartic"``.
        edges: ``(E, 2)`` node indices, as in the network.
        n_nodes: number of nodes ``N``.
        c2, c4: ``(E,)`` coefficients of ``r^2 / 2`` and ``r^4 / 4`` (``c4 = 0`` for harmonic).
        lt: ``(E,)`` rest lengths.
        bending: the network's angles (:class:`lmpnet.bending.Bending`), or None (no angles).
        shift: ``(E, 2)`` the periodic image shift added to each bond vector
            (:attr:`lmpnet.network.Network.shifts`), or None (not periodic).
    """

    law: str
    edges: np.ndarray
    n_nodes: int
    c2: np.ndarray
    c4: np.ndarray
    lt: np.ndarray
    bending: Bending | None = None
    shift: np.ndarray | None = None

    @classmethod
    def of(cls, network: Network, law: str) -> Springs:
        """The springs of ``network`` under ``law`` (c2, c4 from k, l0 and the D switch), with
        the network's angles, if any."""
        check_law(law)
        sd = network.stiffness_disorder
        # D = 1 divides by l0; Network guarantees l0 > 0 wherever stiffness_disorder is set.
        l0 = np.where(sd, network.l0, 1.0)
        c2 = np.where(sd, network.k / l0, network.k)
        if law == "quartic":
            c4 = np.where(sd, network.k / l0**3, network.k)
        else:
            c4 = np.zeros_like(c2)
        for name, c in (("c2", c2), ("c4", c4)):
            bad = ~np.isfinite(c)
            if bad.any():
                b = int(np.flatnonzero(bad)[0])
                raise ParameterError(
                    f"{name}[{b}] = {c[b]!r} (k = {network.k[b]!r}, l0 = {network.l0[b]!r}): "
                    "the stiffness overflows"
                )
        return cls(
            law, network.edges, network.n_nodes, c2, c4, network.rest_length.copy(),
            Bending.of(network), network.shifts,
        )  # fmt: skip

    # -- one spring, as a function of its length l ------------------------------------------

    def bond_energy(self, l: np.ndarray) -> np.ndarray:
        """``(E,)`` energies ``e(l)`` (see :func:`spring_energy`)."""
        return spring_energy(l, self.c2, self.c4, self.lt)

    def bond_tension(self, l: np.ndarray) -> np.ndarray:
        """``(E,)`` tensions ``de/dl`` (see :func:`spring_tension`)."""
        return spring_tension(l, self.c2, self.c4, self.lt)

    def bond_curvature(self, l: np.ndarray) -> np.ndarray:
        """``(E,)`` curvatures ``d2e/dl2`` (see :func:`spring_curvature`)."""
        return spring_curvature(l, self.c2, self.c4, self.lt)

    def tension_over_length(self, l: np.ndarray) -> np.ndarray:
        """``(E,)`` ``t(l) / l``, lmpnet's one definition: ``c2 + c4 l^2`` where ``lt = 0``
        (exact, and finite at ``l = 0``); elsewhere ``t / l`` (:func:`over_length`), with ``c2``
        standing in at ``l = 0``, where a spring has no direction."""
        out = self.c2 + self.c4 * l * l
        rest = self.lt != 0
        if rest.any():
            out[rest] = over_length(self.bond_tension(l)[rest], l[rest], self.c2[rest])
        return out

    def largest_curvature(self, l: np.ndarray) -> np.ndarray:
        """``(E,)`` ``kappa_b = max(|e''(l)|, |t / l|)``: the largest eigenvalue of a spring's
        Hessian block (along the spring ``e''``, across it ``t / l``)."""
        return np.maximum(np.abs(self.bond_curvature(l)), np.abs(self.tension_over_length(l)))

    # -- the whole network, as a function of node positions x (N, 2) ------------------------

    def bond_vectors(self, x: np.ndarray) -> np.ndarray:
        """``(E, 2)`` vectors ``d = x[j] - x[i]`` (plus ``shift``, periodic)."""
        d = x[self.edges[:, 1]] - x[self.edges[:, 0]]
        return d if self.shift is None else d + self.shift

    def energy(self, x: np.ndarray) -> float:
        """Total energy ``E = sum_b e(|d_b|)`` (+ the bending energy, if any)."""
        e = float(self.bond_energy(np.linalg.norm(self.bond_vectors(x), axis=1)).sum())
        if self.bending is not None:
            e += self.bending.energy(x)
        return e

    def forces(self, x: np.ndarray) -> np.ndarray:
        """``(N, 2)`` node forces ``f = -dE/dx``; spring ``(i, j)`` pulls ``i`` by ``+t d / l``."""
        d = self.bond_vectors(x)
        l = np.linalg.norm(d, axis=1)
        pull = self.tension_over_length(l)[:, None] * d
        f = np.zeros((self.n_nodes, d.shape[1]))
        np.add.at(f, self.edges[:, 0], pull)
        np.add.at(f, self.edges[:, 1], -pull)
        if self.bending is not None:
            f += self.bending.forces(x)
        return f

    def hessian(self, x: np.ndarray) -> sp.csr_matrix:
        r"""``(dN, dN)`` sparse Hessian ``d2E/dx2``, degrees of freedom ordered ``x0, y0, x1, ...``
        (``x0, y0, z0, x1, ...`` in 3D).

        Each spring adds the block :math:`K = g I + h\, d d^T` with :math:`g = e'/l` and
        :math:`h = (e'' - g)/l^2` at ``+`` on the ``(i,i)``, ``(j,j)`` and ``-`` on the
        ``(i,j)``, ``(j,i)`` positions. For ``lt = 0``, ``h = 2 c4`` exactly (no division).
        Angles add :meth:`lmpnet.bending.Bending.hessian`.
        """
        d = self.bond_vectors(x)
        l = np.linalg.norm(d, axis=1)
        g = self.tension_over_length(l)
        h = 2.0 * self.c4.copy()
        nonzero_rest = self.lt != 0
        if nonzero_rest.any():
            with np.errstate(divide="ignore", invalid="ignore"):
                h_rest = (self.bond_curvature(l) - g) / (l * l)
            h[nonzero_rest] = h_rest[nonzero_rest]
        dim = d.shape[1]
        block = g[:, None, None] * np.eye(dim) + h[:, None, None] * d[:, :, None] * d[:, None, :]
        i, j = self.edges[:, 0], self.edges[:, 1]
        axes = np.arange(dim)
        dof = np.concatenate([dim * i[:, None] + axes, dim * j[:, None] + axes], axis=1)
        full = np.block([[block, -block], [-block, block]])  # (E, 2d, 2d)
        rows = np.repeat(dof, 2 * dim, axis=1).ravel()
        cols = np.tile(dof, (1, 2 * dim)).ravel()
        n = dim * self.n_nodes
        h = sp.csr_matrix((full.ravel(), (rows, cols)), shape=(n, n))
        if self.bending is not None:
            h = h + self.bending.hessian(x)
        return h

    def laplacian(self, weights: np.ndarray | None = None) -> sp.csr_matrix:
        """``(N, N)`` graph Laplacian with edge weights (``c2`` by default).

        ``(L x)_i = sum_j w_ij (x_i - x_j)``.
        """
        w = self.c2 if weights is None else weights
        i, j = self.edges[:, 0], self.edges[:, 1]
        n = self.n_nodes
        off = sp.coo_matrix((-w, (i, j)), shape=(n, n))
        off = off + off.T
        return (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()

    def shift_load(self) -> np.ndarray:
        r"""``(N, 2)`` the part of the ``c2`` energy's gradient that the periodic shifts make.

        With ``d_b = x_j - x_i + s_b`` the gradient of ``sum_b c2_b |d_b|^2 / 2`` is
        ``L x + G`` with ``G_i = -sum_{b = (i, .)} c2_b s_b + sum_{b = (., i)} c2_b s_b``
        (``L`` the :meth:`laplacian`); zero when not periodic.
        """
        g = np.zeros((self.n_nodes, 2))
        if self.shift is not None:
            load = self.c2[:, None] * self.shift
            np.add.at(g, self.edges[:, 0], -load)
            np.add.at(g, self.edges[:, 1], load)
        return g

    def hessian_bound(self, x: np.ndarray) -> float:
        r"""Gershgorin bound ``lambda = 2 max_i sum_{b at i} kappa_b`` on the Hessian's largest
        eigenvalue at ``x``, with ``kappa_b = max(|e''|, |t / l|)`` (``t / l -> c2`` at
        ``l = 0``): each spring puts a block of norm ``<= kappa_b`` on the diagonal and one off
        it in the rows of both its nodes. Angles add their absolute row sums
        (:meth:`lmpnet.bending.Bending.row_bound`), dof by dof.
        """
        kappa = self.largest_curvature(np.linalg.norm(self.bond_vectors(x), axis=1))
        row = np.zeros(self.n_nodes)
        np.add.at(row, self.edges[:, 0], kappa)
        np.add.at(row, self.edges[:, 1], kappa)
        if self.bending is None:
            return float(2.0 * row.max())
        dof = np.repeat(2.0 * row, 2) + self.bending.row_bound(x)
        return float(dof.max())

    def convexity(self, interior: np.ndarray) -> float:
        r"""Strong-convexity modulus ``mu`` of the energy in the ``interior`` coordinates, or NaN.

        With zero rest lengths both laws are strongly convex with ``mu = lambda_min(L_II)``, the
        smallest eigenvalue of the interior block of the ``c2`` Laplacian: the harmonic Hessian
        is ``L (x) I_2`` and the quartic term only adds positive semi-definite blocks
        ``c4 (l^2 I + 2 d d^T)``. Hence, at any positions with interior force vector ``F``,

        .. math:: \|x - x^*\|_2 \le \|F\|_2 / \mu

        a rigorous bound on the distance to the exact minimum. NaN when some ``lt != 0`` or
        with bending (the angle energy is not convex: no such bound is derived here).
        """
        if np.any(self.lt != 0) or self.bending is not None:
            return float("nan")
        # A network's sheared states have the same c2, edges and interior: one eigenvalue
        # serves all (38 ms at 2900 nodes, 4.6 s at 1e5; the key hashes in ~5 ms at 1e5).
        digest = self.interior_block_key(interior)
        if digest not in _CONVEXITY:
            while _CONVEXITY and len(_CONVEXITY) >= _CONVEXITY_SIZE:
                _CONVEXITY.pop(next(iter(_CONVEXITY)))  # the oldest
            _CONVEXITY[digest] = self._smallest_interior_eigenvalue(interior)
        return _CONVEXITY[digest]

    def interior_block_key(self, interior: np.ndarray) -> bytes:
        """A digest of what the interior block ``L_II`` of the ``c2`` Laplacian depends on
        (edges, ``c2``, the interior mask): equal keys, equal blocks. Caches of quantities of
        ``L_II`` (its smallest eigenvalue here, its LU factor in the reference engine) use it."""
        key = hashlib.blake2b(digest_size=16)
        for array in (self.edges, self.c2, np.asarray(interior, dtype=bool)):
            key.update(np.ascontiguousarray(array).tobytes())
        return key.digest()

    def _smallest_interior_eigenvalue(self, interior: np.ndarray) -> float:
        from scipy.sparse.linalg import eigsh

        block = self.laplacian()[interior][:, interior].tocsc()
        if block.shape[0] == 0:
            return float("inf")
        if block.shape[0] < 3:
            return float(np.linalg.eigvalsh(block.toarray()).min())
        # ARPACK starts from a random vector of its own unless given one, and its answer moves
        # by a few ULPs with it: a fixed positive start (never orthogonal to the smallest
        # eigenvector of this M-matrix block, which is non-negative) gives the same bits always.
        v0 = np.random.default_rng(0).uniform(1.0, 2.0, block.shape[0])
        return float(
            eigsh(block, k=1, sigma=0.0, which="LM", v0=v0, return_eigenvectors=False)[0]
        )

    # -- LAMMPS conventions: converted here and nowhere else ---------------------------------

    def lammps_coefficients(self, style: str) -> np.ndarray:
        """``(E, n)`` LAMMPS ``bond_coeff`` values per edge, exact for ``style``.

        ``harmonic``: ``(K, r0) = (c2/2, lt)`` (harmonic law only);
        ``class2``: ``(r0, K2, K3, K4) = (lt, c2/2, 0, c4/4)``.
        """
        if style == "harmonic":
            if np.any(self.c4 != 0):
                raise ParameterError("bond_style harmonic cannot represent the quartic law")
            return np.column_stack([0.5 * self.c2, self.lt])
        if style == "class2":
            return np.column_stack([self.lt, 0.5 * self.c2, np.zeros_like(self.c2), 0.25 * self.c4])
        raise ParameterError(f"style = {style!r}; expected 'harmonic' or 'class2'")

    @staticmethod
    def from_lammps_harmonic(coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(c2, lt)`` of ``bond_style harmonic`` coefficient rows ``(K, r0)``: the inverse of
        :meth:`lammps_coefficients` (``E = K (r - r0)^2``, so ``c2 = 2 K``, ``lt = r0``).

        A network read this way has ``k = c2`` at ``D = l0`` (``stiffness_disorder`` False), so
        its harmonic law is LAMMPS's energy exactly.
        """
        coefficients = np.asarray(coefficients, dtype=float)
        if coefficients.ndim != 2 or coefficients.shape[1] != 2:
            raise ParameterError(f"harmonic coefficients: shape {coefficients.shape}; expected "
                                 "(T, 2) rows (K, r0)")  # fmt: skip
        return 2.0 * coefficients[:, 0], coefficients[:, 1].copy()

    @staticmethod
    def tabulate(r: np.ndarray, c2: float, c4: float, lt: float) -> tuple[np.ndarray, np.ndarray]:
        """Energy ``E(r)`` and LAMMPS table force ``F(r) = -dE/dr`` of one spring at ``r``."""
        return spring_energy(r, c2, c4, lt), -spring_tension(r, c2, c4, lt)


def interior_force(springs: Springs, network: Network, positions: np.ndarray):
    """The interior node forces ``(M, 2)``, their largest norm and their 2-norm."""
    f = springs.forces(positions)[network.interior]
    norms = np.linalg.norm(f, axis=1)
    return f, float(norms.max(initial=0.0)), float(np.linalg.norm(f))


def force_floor(springs: Springs, network: Network, positions: np.ndarray) -> float:
    r"""Estimated round-off floor of the interior force 2-norm near ``positions``.

    Rounding a coordinate ``x`` to a double moves it by up to ``eps |x|``, which changes the
    force of a spring by its stiffness times that; the force sum itself errs by ``eps |t|``.
    With :math:`\kappa_b = \max(|e''(l_b)|, |t_b / l_b|)` (the spring's largest Hessian
    eigenvalue) and :math:`|x|_b` the largest coordinate of its two nodes,

    .. math::

        F_\text{floor} = \epsilon \Big(\sum_{i\ \text{interior}} \sum_{b \ni i}
            (|t_b| + \kappa_b |x|_b)^2\Big)^{1/2}.

    An estimate, not a bound. Measured on classes I-IV (both laws), stiffness contrast 1e6,
    and a network shifted 1000 l_tri from the origin: LAMMPS cg/hftn stalled at 0.4-0.6 of it,
    the exact sparse solve (harmonic) lands at 1.2-3 times it, Newton at 0.4-0.65 times it. A
    ``ftol`` below it may not be reachable by any engine; well below it, it is not.

    Angles (bending) add the same kind of term per angle and node
    (:meth:`lmpnet.bending.Bending.force_floor_terms`: force magnitude plus a bound on the norm
    of the angle's Hessian block times the coordinates' magnitude).
    """
    x = np.asarray(positions, dtype=float)
    d = springs.bond_vectors(x)
    l = np.linalg.norm(d, axis=1)
    with np.errstate(over="ignore"):
        t = springs.bond_tension(l)
        kappa = springs.largest_curvature(l)
        reach = np.abs(x).max(axis=1)
        i, j = network.edges[:, 0], network.edges[:, 1]
        term = (np.abs(t) + kappa * np.maximum(reach[i], reach[j])) ** 2
    total = np.zeros(network.n_nodes)
    np.add.at(total, i, term)
    np.add.at(total, j, term)
    if springs.bending is not None:
        total += springs.bending.force_floor_terms(x)
    return float(np.finfo(float).eps * np.sqrt(total[network.interior].sum()))
