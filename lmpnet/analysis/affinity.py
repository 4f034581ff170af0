"""Non-affinity of a network's shear response.

Under a small simple shear ``gamma`` of the held boundary, a network whose every node followed
the affine map ``x -> x + gamma (y - y_c) e_x`` would deform affinely; a disordered one does not.
With ``u`` the displacement of the sheared relaxed state from the relaxed state and ``u_affine``
the affine displacement of the relaxed state under the same shear
(:func:`lmpnet.relaxation.sheared_positions`), the non-affinity parameter (DiDonna & Lubensky,
Phys. Rev. E 72, 066619, 2005; Head, Levine & MacKintosh, Phys. Rev. E 68, 061907, 2003) is

    Gamma = < |u - u_affine|^2 > / (gamma^2 l_tri^2),

the mean over the interior nodes (the held ones move affinely by construction). It is
dimensionless, 0 for an affine response (the regular lattice, every bond equivalent) and
independent of ``gamma`` in the linear regime.
"""

from __future__ import annotations

import numpy as np

from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed, sheared_positions

__all__ = ["nonaffinity", "nonaffinity_bound", "nonaffinity_of"]


def nonaffinity_of(
    network: Network, relaxed: np.ndarray, sheared: np.ndarray, gamma: float
) -> float:
    """``Gamma`` of the positions ``relaxed`` ``(N, d)`` and ``sheared`` ``(N, d)`` (the same
    nodes after a simple shear ``gamma`` of the boundary), over ``network``'s interior nodes.

    Raises:
        ParameterError: ``gamma`` is not a finite nonzero strain, the shapes differ from the
            network's ``(N, d)``, or the network has no interior node.
    """
    if not (np.isfinite(gamma) and gamma != 0):
        raise ParameterError(f"gamma = {gamma!r}; expected a finite nonzero strain")
    x0, x1 = np.asarray(relaxed, dtype=float), np.asarray(sheared, dtype=float)
    shape = (network.n_nodes, network.dim)
    for name, x in (("relaxed", x0), ("sheared", x1)):
        if x.shape != shape:
            raise ParameterError(f"{name}.shape = {x.shape}; expected {shape}")
    interior = network.interior
    if not interior.any():
        raise ParameterError("the network has no interior node: non-affinity is undefined")
    d = x1[interior] - sheared_positions(network, x0, gamma)[interior]
    return float(np.mean(np.sum(d * d, axis=1)) / (gamma**2 * network.l_tri**2))


def nonaffinity(relaxed: Relaxed, sheared: Relaxed) -> float:
    """``Gamma`` of a relaxed state and the same network sheared from it (its ``gamma`` is
    ``sheared.gamma - relaxed.gamma``), over the relaxed network's interior nodes."""
    return nonaffinity_of(relaxed.network, relaxed.positions, sheared.positions,
                          sheared.gamma - relaxed.gamma)  # fmt: skip


def nonaffinity_bound(relaxed: Relaxed, sheared: Relaxed) -> float:
    """Bound on ``|Gamma - Gamma*|``, ``Gamma*`` that of the exact minima, from the two states'
    :attr:`~lmpnet.relaxation.Relaxed.error_bound` ``e0``, ``e1`` (bounds on ``||x - x*||_2``).

    With ``d = x1 - A x0`` over the ``n`` interior nodes (``A`` the shear, ``||A|| <= 1 + |g|``)
    the error of ``d`` is at most ``E = e1 + (1 + |g|) e0`` in the 2-norm, so
    ``|Gamma - Gamma*| <= (2 (||d|| + E) E + E^2) / (n g^2 l_tri^2)``. NaN when a state's bound
    is (non-zero rest lengths, bending: :attr:`~lmpnet.relaxation.Relaxed.error_bound`).
    """
    gamma = sheared.gamma - relaxed.gamma
    network = relaxed.network
    interior = network.interior
    d = sheared.positions[interior] - sheared_positions(network, relaxed.positions, gamma)[interior]
    e = sheared.error_bound + (1 + abs(gamma)) * relaxed.error_bound
    norm = float(np.linalg.norm(d))
    return float((2 * (norm + e) * e + e**2) / (interior.sum() * gamma**2 * network.l_tri**2))
