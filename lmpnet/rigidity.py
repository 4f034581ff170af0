r"""Rigidity of a held network: Maxwell count, floppy modes, rigid clusters, the linear modulus.

**Which networks can be floppy.** With zero rest length (lmpnet's default) every spring is under
tension and the Hessian of the held network is the ``c2`` graph Laplacian ``L (x) I_2`` plus
positive semi-definite terms (:meth:`lmpnet.springs.Springs.convexity`): positive definite
whenever every piece touches the boundary, which :class:`~lmpnet.network.Network` guarantees.
Such networks are never floppy: no zero modes, and their shear modulus is always positive
(the tension alone gives ``mu = (1/A) sum_b c2 r_{y,b}^2`` for the harmonic law).

Floppy modes and the central-force rigidity transition at mean degree ``z = 2d = 4``
(Maxwell) concern networks whose springs are at rest in the initial state, ``rest_length = l0``
(``network.replace(rest_length=network.l0)``, the *unstressed* networks; a lattice class is at
rest only where it is held at its initial positions too: build it with
``boundary_at="perturbed"``, since the default holds its ring at the lattice sites and so
stresses it). At that state the
Hessian of either law is

.. math:: H = R^T C R, \qquad C = \mathrm{diag}(c_2)

(the quartic term and the tension term vanish at ``r = 0``), with ``R`` the ``(E, 2N)``
rigidity (compatibility) matrix: row ``b`` of edge ``(i, j)`` holds the unit vector
``n_b = (x_j - x_i) / l_b`` at node ``j``'s dofs and ``-n_b`` at node ``i``'s, so that
``(R u)_b`` is the first-order stretch of edge ``b`` under displacements ``u``. The held
boundary removes its nodes' dofs: the interior block ``R_I`` (columns of the ``M`` interior
nodes) decides everything. A floppy mode is ``u_I != 0`` with ``R_I u_I = 0``; a state of
self-stress is ``s != 0`` with ``R_I^T s = 0``.

What this module offers:

- :func:`maxwell_count`: dofs ``2 M`` against constraints (edges with at least one free node);
  ``max(0, dofs - constraints)`` is a lower bound on the floppy modes.
- :func:`floppy_modes`: ``dim null(R_I)`` from a dense SVD (exact up to a stated rank tolerance;
  up to a few thousand dofs).
- :func:`lmpnet.pebble.pebble_game` (its own module): the 2D pebble game (Jacobs & Thorpe
  1995, Jacobs & Hendrickson 1997), combinatorial, exact for generic positions, any size: floppy
  modes, states of self-stress and the rigid-cluster decomposition (a label per edge), with the
  held boundary as one rigid ground.
- :func:`linear_modulus`: the linear shear modulus of the unstressed network, a sparse least
  squares problem, with its floppy / rigid verdict (:func:`classify_modulus`).
- :func:`rigidity`: all of the above as one :class:`Rigidity` report.

Timings on the paper's networks (2900 nodes, 4600-6500 edges): each pebble game with its rigid
clusters 0.1-0.7 s, :func:`linear_modulus` 0.2-15 s (LSMR needs most iterations at z ~ 4),
:func:`rigidity` 1-20 s in all.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from lmpnet.errors import ConvergenceError, ParameterError
from lmpnet.generate import reference_modulus
from lmpnet.network import Network
from lmpnet.pebble import PebbleGame, beyond_the_count, check_countable, pebble_game
from lmpnet.relaxation import sheared_positions
from lmpnet.springs import Springs

__all__ = [
    "DENSE_MAX_DOFS",
    "LinearModulus",
    "MaxwellCount",
    "ModulusVerdict",
    "NullSpace",
    "Rigidity",
    "classify_modulus",
    "floppy_modes",
    "linear_modulus",
    "maxwell_count",
    "rigidity",
    "rigidity_matrix",
    "strain_limit",
]

DENSE_MAX_DOFS = 6000
"""Largest ``2 M`` for which :func:`floppy_modes` runs a dense SVD. Measured: 5376 dofs x 5604
rows (the paper's lattice at z = 3.98) took 182 s on one busy core, 0.25 GB."""

UNSTRESSED_RTOL = 1e-8
"""A state is unstressed when every ``|l - lt| <= UNSTRESSED_RTOL * max(l, lt)``."""


def _positions(network: Network, positions) -> np.ndarray:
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
    x = _positions(network, positions)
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


def _free_dofs(network: Network) -> np.ndarray:
    return np.repeat(network.interior, 2)


def _active(network: Network) -> np.ndarray:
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
    constraints = int(_active(network).sum())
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
    free = _free_dofs(network)
    dofs = int(free.sum())
    if dofs > max_dofs:
        raise ParameterError(
            f"{dofs} free dofs > max_dofs = {max_dofs}: a dense SVD is too large; use "
            "pebble_game (exact for generic positions) or raise max_dofs"
        )
    from scipy.linalg import svdvals

    active = _active(network)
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


# -- the linear shear modulus of the unstressed network -------------------------------------------


@dataclass(frozen=True, eq=False)
class LinearModulus:
    r"""The linear shear modulus of the unstressed network, from :func:`linear_modulus`.

    Attributes:
        mu: ``mu_network + mu_held`` (force per length, 2D), the ``gamma -> 0`` limit of
            :func:`lmpnet.shear.shear_modulus` for ``rest_length = l0``.
        mu_network: the part of the edges with a free node, after the interior relaxed:
            ``|r|^2 / A`` with ``r`` the least-squares residual. Zero iff floppy.
        mu_held: the part of the edges joining two held nodes, which no interior motion can
            relax: ``(1/A) sum_{b held} c2 (n_b . du_b)^2`` (``du_b`` their affine shear).
        mu_affine: ``(1/A) sum_b c2 (n_{x,b} r_{y,b})^2``, the modulus of the affine
            displacement (an upper bound on ``mu``).
        mu0: ``sqrt(3) k / 4`` (mean ``k``), as :class:`lmpnet.shear.ShearModulus`.
        resolution: the solver's resolution on ``mu_network``, ``rho^2 / A`` with
            ``rho = btol |b| + atol |A| |u|`` (LSMR's stopping test for a compatible system):
            a floppy network's computed ``mu_network`` is below it.
        floppy: ``mu_network <= resolution``: the affine shear of the boundary extends to a
            zero-energy motion of everything but the held-held edges.
        displacement: ``(N, 2)`` displacement per unit strain (boundary: affine; interior: the
            least-squares solution, floppy components of minimal norm).
        stretch: ``(E,)`` first-order stretch per unit strain ``R u`` of each edge.
        istop, iterations: LSMR's stop code and iterations.
        seconds: run time.
    """

    mu: float
    mu_network: float
    mu_held: float
    mu_affine: float
    mu0: float
    resolution: float
    floppy: bool
    displacement: np.ndarray
    stretch: np.ndarray
    istop: int
    iterations: int
    seconds: float

    @property
    def ratio(self) -> float:
        """``mu / mu_affine``."""
        return self.mu / self.mu_affine

    def __repr__(self) -> str:
        state = "FLOPPY" if self.floppy else "rigid"
        return (
            f"LinearModulus({state}, mu={self.mu:.6g} (network {self.mu_network:.3g}, held "
            f"{self.mu_held:.3g}), mu/mu_affine={self.ratio:.4g}, resolution "
            f"{self.resolution:.2g}, {self.iterations} LSMR iterations)"
        )


def _shear_field(network: Network, x: np.ndarray) -> np.ndarray:
    """``(N, 2)`` affine simple shear per unit strain ``(y - y_c, 0)`` (lmpnet.relaxation)."""
    return sheared_positions(network, x, 1.0) - x


def linear_modulus(
    network: Network,
    positions: np.ndarray | None = None,
    *,
    atol: float = 1e-12,
    btol: float = 1e-12,
    maxiter: int | None = None,
) -> LinearModulus:
    r"""Linear shear modulus of the unstressed network at ``positions`` (initial by default).

    The springs are taken at rest at ``positions`` (rest lengths equal to the lengths there);
    ``c2`` comes from the network (``k`` and the ``D`` switch; the quartic law has the same
    curvature ``c2`` at rest). With the boundary held at its affine shear ``u_B = gamma
    (y - y_c, 0)``, to second order in ``gamma``

    .. math::

        E(\gamma) = \tfrac12 \min_{u_I} \| C^{1/2} (R_I u_I + R_B u_B) \|^2, \qquad
        \mu = 2 E / (A \gamma^2),

    a sparse linear least-squares problem, solved by LSMR (Fong & Saunders 2011) on
    ``A = C^{1/2} R_I`` and ``b = C^{1/2} R_B u_B`` over the edges with a free node; the edges
    joining two held nodes give ``mu_held`` directly. LSMR needs no factorization and copes
    with the floppy null space: from ``u = 0`` its iterates stay in ``range(A^T)``, so they
    converge to the minimal-norm solution.

    Floppy or rigid: ``mu_network = 0`` exactly iff ``b`` is in ``range(A)`` (the affine shear
    of the boundary extends to a zero-energy motion of the interior). LSMR stops on a
    compatible system when ``|r| <= rho = btol |b| + atol |A| |u|``, so the verdict is
    ``floppy = mu_network <= rho^2 / A`` (:attr:`LinearModulus.resolution`).

    Args:
        network: the network (its ``rest_length`` is not used: see above).
        positions: ``(N, 2)`` where the springs are at rest.
        atol, btol: LSMR's tolerances (default 1e-12).
        maxiter: LSMR iterations (default ``20 x`` the free dofs).

    Raises:
        ConvergenceError: LSMR stopped on its iteration limit.
    """
    check_countable(network, "linear_modulus")
    t0 = time.perf_counter()
    x = _positions(network, positions)
    springs = Springs.of(network, "harmonic")
    root_c = np.sqrt(springs.c2)
    rmat = rigidity_matrix(network, x)
    free = _free_dofs(network)
    u_aff = _shear_field(network, x)
    stretch_aff = rmat @ u_aff.ravel()
    area = network.area
    mu_affine = float((springs.c2 * stretch_aff**2).sum() / area)
    active = _active(network)
    held_edges = ~active
    mu_held = float((springs.c2[held_edges] * stretch_aff[held_edges] ** 2).sum() / area)
    u = u_aff.ravel().copy()
    u[free] = 0.0
    a = sp.diags(root_c[active]) @ rmat[active][:, free]
    b = root_c[active] * (rmat[active][:, ~free] @ u[~free])
    from scipy.sparse.linalg import lsmr

    n_free = int(free.sum())
    maxiter = 20 * max(n_free, 1) if maxiter is None else int(maxiter)
    if n_free:
        sol, istop, itn, norm_r, _, norm_a, _, norm_x = lsmr(
            a, -b, atol=atol, btol=btol, maxiter=maxiter, conlim=1e30
        )
    else:
        sol, istop, itn = np.zeros(0), 0, 0
        norm_r, norm_a, norm_x = float(np.linalg.norm(b)), 0.0, 0.0
    if istop == 7:
        raise ConvergenceError(
            f"linear_modulus: LSMR reached maxiter = {maxiter} (residual {norm_r:.3g}, "
            f"|A^T r| not below atol = {atol:g}); raise maxiter"
        )
    u[free] = sol
    stretch = rmat @ u
    r = root_c[active] * stretch[active]  # the residual A u + b, recomputed
    mu_network = float(r @ r / area)
    rho = btol * float(np.linalg.norm(b)) + atol * float(norm_a) * float(norm_x)
    resolution = rho * rho / area
    return LinearModulus(
        mu=mu_network + mu_held,
        mu_network=mu_network,
        mu_held=mu_held,
        mu_affine=mu_affine,
        mu0=reference_modulus(network),
        resolution=float(resolution),
        floppy=bool(mu_network <= resolution),
        displacement=u.reshape(-1, 2),
        stretch=stretch,
        istop=int(istop),
        iterations=int(itn),
        seconds=time.perf_counter() - t0,
    )


def strain_limit(network: Network, linear: LinearModulus | None = None) -> float:
    r"""The strain ``gamma*`` beyond which the unstressed network's response is not linear.

    Shearing by ``gamma`` stretches the springs by ``gamma s_b`` (``s = R u``, the linear
    response) and rotates them by ``gamma w_b`` (``w_b`` the transverse part of ``du_b / l_b``),
    which changes the Hessian by ``gamma G``: each spring's block ``c (n n^T)`` becomes
    ``c (n n^T + gamma (w n^T + n w^T)) + gamma (c s / l) (I - n n^T)``. The softest interior
    mode ``phi`` (eigenvalue ``lambda_min`` of ``R_I^T C R_I``) then shifts at the rate

    .. math::

        rac{d\lambda}{d\gamma} = \sum_b c_b \Big[rac{s_b}{l_b} |\Delta\phi_{\perp,b}|^2
            + 2 (w_b \cdot \Delta\phi_b)(n_b \cdot \Delta\phi_b)\Big]

    and ``gamma* = lambda_min / |d lambda / d gamma|``. The central-difference modulus
    approaches the linear one only for ``gamma << gamma*`` (relative error ~ ``(gamma /
    gamma*)^2``, measured, not a bound). Near the threshold ``lambda_min`` is tiny: 8e-6 and
    ``gamma* = 2.7e-4`` for the paper's class III at z = 4.33 (seed 0), where LAMMPS at
    ``gamma = 1e-3`` is 0.7 % above the linear modulus and at ``1e-4`` within 0.06 %. Zero with a
    floppy mode (no linear regime at all).

    Args:
        network: the network, springs at rest at its initial positions.
        linear: its :func:`linear_modulus`, to reuse.
    """
    check_countable(network, "strain_limit")
    from scipy.sparse.linalg import eigsh

    lin = linear_modulus(network) if linear is None else linear
    springs = Springs.of(network, "harmonic")
    free = _free_dofs(network)
    if not free.any():
        return float("inf")
    h = springs.hessian(network.positions)[free][:, free].tocsc()
    scale = float(np.abs(h.diagonal()).max())
    if h.shape[0] < 3:
        values, vectors = np.linalg.eigh(h.toarray())
        lam, vec = values[0], vectors[:, 0]
    else:
        values, vectors = eigsh(h, k=1, sigma=-1e-9 * scale, which="LM")
        lam, vec = values[0], vectors[:, 0]
    if lam <= 1e-12 * scale:
        return 0.0
    phi = np.zeros(2 * network.n_nodes)
    phi[free] = vec
    phi = phi.reshape(-1, 2)
    d = network.bond_vectors()
    l = np.linalg.norm(d, axis=1)
    n = d / l[:, None]
    i, j = network.edges[:, 0], network.edges[:, 1]
    du = lin.displacement[j] - lin.displacement[i]
    stretch = np.einsum("bk,bk->b", du, n)
    w = (du - stretch[:, None] * n) / l[:, None]
    dp = phi[j] - phi[i]
    along = np.einsum("bk,bk->b", dp, n)
    across2 = np.einsum("bk,bk->b", dp, dp) - along**2
    rate = np.sum(springs.c2 * (stretch / l * across2 + 2 * np.einsum("bk,bk->b", w, dp) * along))
    return float(lam / abs(rate)) if rate else float("inf")


# -- the report -----------------------------------------------------------------------------------


def _spanning_cluster(network: Network, game: PebbleGame) -> int:
    """Label of the largest rigid cluster with a node in both held rows, else -1."""
    bottom, top = network.held_faces()
    ends = network.edges
    best, best_size = -1, 0
    sizes = game.cluster_sizes()
    touches_bottom = np.zeros(game.n_clusters, dtype=bool)
    touches_top = np.zeros(game.n_clusters, dtype=bool)
    for side, mask in ((touches_bottom, bottom), (touches_top, top)):
        side[game.cluster[mask[ends].any(axis=1)]] = True
    for c in np.flatnonzero(touches_bottom & touches_top):
        if sizes[c] > best_size:
            best, best_size = int(c), int(sizes[c])
    return best


@dataclass(frozen=True, eq=False)
class Rigidity:
    """Rigidity report of a network (see :func:`rigidity`).

    Attributes:
        maxwell: Maxwell's count.
        held: the pebble game with the boundary held (floppy modes, self-stresses, the ground's
            cluster).
        free: the pebble game on the free network (rigid clusters for percolation).
        spanning: label (in ``free.cluster``) of the largest rigid cluster holding a node of the
            bottom and of the top held row, or -1.
        tensed: every spring longer than its rest length at the positions (zero rest length:
            always): the Hessian is then positive definite, nothing is floppy.
        unstressed: every spring at its rest length at the positions.
        linear: the linear modulus of the unstressed network, if asked for.
    """

    maxwell: MaxwellCount
    held: PebbleGame
    free: PebbleGame
    spanning: int
    tensed: bool
    unstressed: bool
    linear: LinearModulus | None = None

    @property
    def floppy_modes(self) -> int:
        """Floppy modes of the unstressed held network (pebble game, generic positions)."""
        return self.held.floppy

    @property
    def self_stresses(self) -> int:
        return self.held.self_stress

    @property
    def spans(self) -> bool:
        """A rigid cluster connects the bottom and the top held rows."""
        return self.spanning >= 0

    @property
    def spanning_fraction(self) -> float:
        """Fraction of the edges in the spanning rigid cluster (0 without one)."""
        if self.spanning < 0:
            return 0.0
        return float(self.free.cluster_sizes()[self.spanning]) / len(self.free.cluster)

    @property
    def ground_fraction(self) -> float:
        """Fraction of the edges rigidly connected to the held boundary (held game)."""
        return float(np.mean(self.held.cluster == self.held.ground))

    @property
    def rigid(self) -> bool:
        """Rigid against shear: tensed (prestress) or, unstressed, a spanning rigid cluster."""
        return self.tensed or self.spans

    def record(self) -> dict:
        """The report's numbers as plain values (as a results store keeps them); the linear
        modulus's (``mu``, ``mu_network``, ``mu_held``, ``mu_affine``, ``ratio``) are NaN when it
        was not computed."""
        m, lin = self.maxwell, self.linear
        out = {"mean_degree": m.mean_degree, "maxwell_floppy": m.floppy_bound,
               "floppy_modes": self.floppy_modes, "self_stresses": self.self_stresses,
               "largest_cluster": self.free.largest_cluster_fraction(), "spans": self.spans,
               "spanning_fraction": self.spanning_fraction,
               "ground_fraction": self.ground_fraction, "tensed": self.tensed,
               "unstressed": self.unstressed, "rigid": self.rigid,
               "summary": self.summary()}  # fmt: skip
        for name in ("mu", "mu_network", "mu_held", "mu_affine", "ratio"):
            out[f"linear_{name}"] = float("nan") if lin is None else float(getattr(lin, name))
        return out

    def summary(self) -> str:
        m = self.maxwell
        text = (
            f"z = {m.mean_degree:.4f}, Maxwell floppy >= {m.floppy_bound}, pebble game: "
            f"{self.floppy_modes} floppy mode(s), {self.self_stresses} self-stress(es), "
            f"largest rigid cluster {self.free.largest_cluster_fraction():.3f} of the edges, "
            f"{'spanning' if self.spans else 'no spanning'} rigid cluster, ground cluster "
            f"{self.ground_fraction:.3f}"
        )
        if self.tensed:
            text += "; every spring is in tension: rigid whatever the count"
        if self.linear is not None:
            text += f"; {self.linear!r}"
        return text


def _rest_state(network: Network, x: np.ndarray) -> tuple[bool, bool]:
    """(tensed, unstressed) at positions ``x``."""
    l = network.lengths(x)
    lt = network.rest_length
    tensed = bool(np.all((lt == 0) | (l > lt)))
    unstressed = bool(np.all(np.abs(l - lt) <= UNSTRESSED_RTOL * np.maximum(l, lt)))
    return tensed, unstressed


def rigidity(
    network: Network, positions: np.ndarray | None = None, *, modulus: bool = True
) -> Rigidity:
    """Maxwell count, pebble games (held and free) and, optionally, the linear modulus.

    The combinatorial parts hold for the unstressed version of the network (springs at rest
    at ``positions``) at generic positions; ``tensed`` says whether the network's own rest
    lengths make it rigid regardless (zero rest length: always).

    Args:
        network: the network.
        positions: ``(N, 2)`` (default: the initial positions).
        modulus: also compute :func:`linear_modulus` (1-15 s at the paper's size near z = 4).

    Example:
        >>> from lmpnet.generate import topological_disorder
        >>> net = topological_disorder(0, nx=12, ny=12, delete_fraction=0.45, min_degree=2)
        >>> rigidity(net, modulus=False).rigid  # zero rest length: tension holds it
        True
        >>> report = rigidity(net.replace(rest_length=net.l0))  # springs at rest
        >>> report.floppy_modes, report.spans, report.rigid
        (25, False, False)
    """
    check_countable(network, "rigidity")
    x = _positions(network, positions)
    tensed, unstressed = _rest_state(network, x)
    free = pebble_game(network, held=False)
    return Rigidity(
        maxwell=maxwell_count(network),
        held=pebble_game(network, held=True),
        free=free,
        spanning=_spanning_cluster(network, free),
        tensed=tensed,
        unstressed=unstressed,
        linear=linear_modulus(network, x) if modulus else None,
    )


# -- floppy or rigid: the verdict on a measured modulus -------------------------------------------


@dataclass(frozen=True, eq=False)
class ModulusVerdict:
    """Whether a shear modulus is that of a rigid network, from :func:`classify_modulus`.

    Attributes:
        verdict: ``"rigid"``, ``"floppy"`` or ``"undetermined"``.
        reason: one sentence saying why, with the numbers.
        mu: the measured modulus that was classified (NaN if none was given).
        report: the :class:`Rigidity` report it rests on (None when tension decided).
    """

    verdict: str
    reason: str
    mu: float
    report: Rigidity | None = None

    @property
    def floppy(self) -> bool:
        return self.verdict == "floppy"

    def __repr__(self) -> str:
        return f"ModulusVerdict({self.verdict}: {self.reason})"


def classify_modulus(state, mu: float | None = None, *, report: Rigidity | None = None):
    r"""Classify the shear modulus of ``state`` (a Network or a relaxed state) as rigid or floppy.

    - **Tensed** (every spring longer than its rest length at the state's positions; zero rest
      length always): ``"rigid"``. Each spring's Hessian block is ``g I + h n n^T`` with
      ``g = t / l > 0`` and ``g + h l^2 = e'' >= g``, so the Hessian is at least the
      ``g``-weighted Laplacian ``(x) I_2``: positive definite with every piece held, no zero
      mode, ``mu > 0``.
    - **Unstressed** (every spring at rest): ``"floppy"`` when the linear modulus of the
      network's free part vanishes (:attr:`LinearModulus.floppy`: the boundary's affine shear
      extends to a zero-energy motion) or when no rigid cluster connects the bottom and top
      held rows (the bulk is floppy; what modulus is left is the held-held springs' own
      ``mu_held`` and the boundary layer that holding the boundary rigidifies, a surface term
      that falls as ``1 / L``), else ``"rigid"``.
    - Otherwise (some springs compressed or at rest, others stretched), or at rest with
      bending angles (which the count leaves out): ``"undetermined"``.

    Args:
        state: a :class:`~lmpnet.network.Network` (its initial positions) or a
            :class:`~lmpnet.relaxation.Relaxed` (its network at its positions).
        mu: the measured modulus, quoted in ``reason``.
        report: a :func:`rigidity` report of the same network and positions, to reuse.
    """
    network = state if isinstance(state, Network) else state.network
    x = network.positions if isinstance(state, Network) else np.asarray(state.positions)
    measured = float("nan") if mu is None else float(mu)
    quoted = "" if mu is None else f"measured mu = {measured:.6g}; "
    tensed, unstressed = _rest_state(network, x)
    if tensed:
        return ModulusVerdict(
            "rigid",
            quoted + "every spring is in tension: the Hessian is positive definite (>= the "
            "tension-weighted Laplacian (x) I_2), no floppy mode",
            measured,
        )
    if not unstressed:
        return ModulusVerdict(
            "undetermined",
            quoted + "springs neither all in tension nor all at rest: the count does not apply",
            measured,
        )
    why = beyond_the_count(network)
    if why is not None:
        return ModulusVerdict(
            "undetermined", quoted + f"springs not all in tension, and {why}", measured
        )
    if report is None or report.linear is None:
        report = rigidity(network, x, modulus=True)
    lin = report.linear
    numbers = (
        f"linear mu = {lin.mu:.6g} = {lin.ratio:.4g} mu_affine (held-held springs "
        f"{lin.mu_held:.3g}, network {lin.mu_network:.3g}), {report.floppy_modes} floppy "
        f"mode(s), z = {report.maxwell.mean_degree:.4f}"
    )
    if lin.floppy:
        why = "the boundary's shear extends to a zero-energy motion (network part 0)"
        return ModulusVerdict("floppy", f"{quoted}{why}; {numbers}", measured, report)
    if not report.spans:
        why = (
            "no rigid cluster connects the bottom and top held rows: the bulk is floppy and the "
            "modulus is the held boundary's and its boundary layer's (a surface term)"
        )
        return ModulusVerdict("floppy", f"{quoted}{why}; {numbers}", measured, report)
    why = (
        f"a rigid cluster of {report.spanning_fraction:.3f} of the edges connects the bottom "
        "and top held rows"
    )
    return ModulusVerdict("rigid", f"{quoted}{why}; {numbers}", measured, report)
