r"""The linear shear response of the unstressed network: its modulus and where it stays linear.

At rest (``rest_length = l0``, every spring at its rest length) the Hessian of either law is

.. math:: H = R^T C R, \qquad C = \mathrm{diag}(c_2)

(the quartic term and the tension term vanish at ``r = 0``), with ``R`` the rigidity matrix
(:func:`lmpnet.maxwell.rigidity_matrix`). :func:`linear_modulus` solves the shear of the held
boundary as a sparse least-squares problem; :func:`strain_limit` says how far the response
stays linear.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from lmpnet.errors import ConvergenceError
from lmpnet.generate import reference_modulus
from lmpnet.maxwell import active_edges, at_positions, free_dofs, rigidity_matrix
from lmpnet.network import Network
from lmpnet.pebble import check_countable
from lmpnet.relaxation import sheared_positions
from lmpnet.springs import Springs

__all__ = ["LinearModulus", "linear_modulus", "strain_limit"]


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


def _least_squares(a, b: np.ndarray, atol: float, btol: float, maxiter: int | None):
    """LSMR's ``(u, istop, iterations, |A|, |u|)`` of ``min |A u + b|`` from ``u = 0``.

    Raises:
        ConvergenceError: LSMR stopped on its iteration limit.
    """
    from scipy.sparse.linalg import lsmr

    n_free = a.shape[1]
    maxiter = 20 * max(n_free, 1) if maxiter is None else int(maxiter)
    if not n_free:
        return np.zeros(0), 0, 0, 0.0, 0.0
    sol, istop, itn, norm_r, _, norm_a, _, norm_x = lsmr(
        a, -b, atol=atol, btol=btol, maxiter=maxiter, conlim=1e30
    )
    if istop == 7:
        raise ConvergenceError(
            f"linear_modulus: LSMR reached maxiter = {maxiter} (residual {norm_r:.3g}, "
            f"|A^T r| not below atol = {atol:g}); raise maxiter"
        )
    return sol, istop, itn, norm_a, norm_x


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
    x = at_positions(network, positions)
    springs = Springs.of(network, "harmonic")
    root_c = np.sqrt(springs.c2)
    rmat = rigidity_matrix(network, x)
    free = free_dofs(network)
    u_aff = _shear_field(network, x)
    stretch_aff = rmat @ u_aff.ravel()
    area = network.area
    mu_affine = float((springs.c2 * stretch_aff**2).sum() / area)
    active = active_edges(network)
    held_edges = ~active
    mu_held = float((springs.c2[held_edges] * stretch_aff[held_edges] ** 2).sum() / area)
    u = u_aff.ravel().copy()
    u[free] = 0.0
    a = sp.diags(root_c[active]) @ rmat[active][:, free]
    b = root_c[active] * (rmat[active][:, ~free] @ u[~free])
    sol, istop, itn, norm_a, norm_x = _least_squares(a, b, atol, btol, maxiter)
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

        \frac{d\lambda}{d\gamma} = \sum_b c_b \Big[\frac{s_b}{l_b} |\Delta\phi_{\perp,b}|^2
            + 2 (w_b \cdot \Delta\phi_b)(n_b \cdot \Delta\phi_b)\Big]

    and ``gamma* = lambda_min / |d lambda / d gamma|``. The central-difference modulus
    approaches the linear one only for ``gamma << gamma*`` (relative error ~ ``(gamma /
    gamma*)^2``, not a bound; measured near the threshold: docs/api/analysis.md). Zero with a
    floppy mode (no linear regime at all).

    Args:
        network: the network, springs at rest at its initial positions.
        linear: its :func:`linear_modulus`, to reuse.
    """
    check_countable(network, "strain_limit")
    from scipy.sparse.linalg import eigsh

    lin = linear_modulus(network) if linear is None else linear
    springs = Springs.of(network, "harmonic")
    free = free_dofs(network)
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
