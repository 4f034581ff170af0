r"""Bending rigidity: the one definition of the angle (bending) energy between two springs.

An angle is a triplet ``(i, c, j)`` of nodes: the centre ``c`` and two arms ``a = x_i - x_c``,
``b = x_j - x_c`` that are both edges of the network. Its energy is harmonic in the unsigned
angle ``theta`` in ``[0, pi]`` between the arms, as LAMMPS's ``angle_style harmonic``:

.. math:: e = \tfrac12 k_b (\theta - \theta_0)^2, \qquad
          \theta = |s|, \quad s = \operatorname{atan2}(a \times b,\ a \cdot b) \in (-\pi, \pi]

``theta0`` is by default the initial angle (the network is bending-stress-free as built).
``atan2`` of the cross and dot products is accurate to round-off at every angle, also near 0
and pi, where ``arccos`` of the cosine loses half the digits.

**Derivatives (2D closed forms).** The polar angle ``phi(a)`` of a vector has

.. math::

    g(a) = \nabla_a \phi = \frac{(-a_y,\ a_x)}{|a|^2}, \qquad
    H(a) = \nabla_a^2 \phi = \frac{1}{|a|^4}
        \begin{pmatrix} 2 a_x a_y & a_y^2 - a_x^2 \\ a_y^2 - a_x^2 & -2 a_x a_y \end{pmatrix},

and ``s = phi(b) - phi(a)`` (mod 2 pi), so with ``sigma = sign(s)`` and ``theta = sigma s``:

.. math::

    \nabla_{x_i} \theta = -\sigma g(a), \quad \nabla_{x_j} \theta = \sigma g(b), \quad
    \nabla_{x_c} \theta = \sigma (g(a) - g(b)),

    \nabla^2 \theta = \sigma \begin{pmatrix} -H(a) & H(a) & 0 \\ H(a) & H(b) - H(a) & -H(b)
        \\ 0 & -H(b) & H(b) \end{pmatrix} \quad \text{(blocks in the order } i, c, j),

forces ``f = -k_b (theta - theta0) grad theta`` and Hessian
``k_b (grad theta)(grad theta)^T + k_b (theta - theta0) grad^2 theta``.

NOTE: the unsigned angle has a kink where the arms are straight (``s = +-pi``) or coincide
(``s = 0``): there, unless ``theta0`` is that angle, the energy is not differentiable (a cusp,
a local maximum along the signed angle) and ``sigma`` is taken as +1. So a fibre with a rest
bend ``d0 = pi - theta0 > 0`` has two minima, bent either way:
``e = kb/2 (|psi| - d0)^2`` in its signed deviation ``psi`` from straight (LAMMPS's energy too;
LAMMPS and Newton may converge to different ones: docs/lammps-notes.md). For
``theta0 = pi`` (straight fibres) the energy is smooth at ``theta = pi``.

**LAMMPS** (converted here and nowhere else): ``angle_style harmonic`` is
``E = K (theta - theta0)^2`` with ``theta0`` in degrees, so ``K = kb / 2`` and
``theta0_deg = 180 theta0 / pi`` (:meth:`Bending.lammps_coefficients`). LAMMPS computes
``theta = acos(c)`` and divides by ``sin(theta)`` clamped below at 0.001: within ~1e-3 rad of
straight its forces are too small by the factor ``sin(theta) / 0.001`` (docs/lammps-notes.md).

The angles are chosen by :func:`lmpnet.angles.choose_angles` (the geometry of angles,
which the network needs as well, lives in :mod:`lmpnet.angles`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from lmpnet.angles import (
    DEFAULT_MAX_DEVIATION,
    PAIRS,
    angles_at,
    arms,
    choose_angles,
    signed_angles,
)

if TYPE_CHECKING:
    from lmpnet.network import Network

__all__ = [
    "DEFAULT_MAX_DEVIATION",
    "PAIRS",
    "Bending",
    "angle_energy",
    "angles_at",
    "choose_angles",
]

LAMMPS_SIN_CLAMP = 0.001
"""``SMALL`` of LAMMPS's angle_harmonic.cpp: it divides by ``max(sin(theta), 0.001)``."""


def angle_energy(theta, kb, theta0):
    """Energy of one angle: ``e = kb (theta - theta0)^2 / 2``."""
    d = theta - theta0
    return 0.5 * kb * d * d


def _polar_gradient(a: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """``(A, 2)`` gradient ``g(a) = (-a_y, a_x) / |a|^2`` of the polar angle of ``a``."""
    return np.column_stack([-a[:, 1], a[:, 0]]) / r2[:, None]


def _polar_hessian(a: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """``(A, 2, 2)`` Hessian ``H(a)`` of the polar angle of ``a`` (module docstring)."""
    xy = 2.0 * a[:, 0] * a[:, 1]
    yx = a[:, 1] ** 2 - a[:, 0] ** 2
    h = np.empty((len(a), 2, 2))
    h[:, 0, 0], h[:, 0, 1], h[:, 1, 0], h[:, 1, 1] = xy, yx, yx, -xy
    return h / (r2 * r2)[:, None, None]


@dataclass(frozen=True, eq=False)
class Bending:
    """The angles of a network with their stiffness and rest angle; energy, forces, Hessian.

    Attributes:
        angles: ``(A, 3)`` int triplets ``(i, c, j)``, centre ``c``.
        kb: ``(A,)`` float > 0, bending stiffness (energy per radian^2).
        theta0: ``(A,)`` float in ``[0, pi]``, rest angles (radians).
        n_nodes: number of nodes ``N``.
    """

    angles: np.ndarray
    kb: np.ndarray
    theta0: np.ndarray
    n_nodes: int

    @classmethod
    def of(cls, network: Network) -> Bending | None:
        """The bending of ``network`` (its ``angles``, ``bending_k``, ``theta0``), or None when
        it has no angles (then nothing is added anywhere and nothing is paid)."""
        if len(network.angles) == 0:
            return None
        return cls(network.angles, network.bending_k, network.theta0, network.n_nodes)

    @property
    def n_angles(self) -> int:
        return len(self.angles)

    # -- geometry ---------------------------------------------------------------------------

    def theta(self, x: np.ndarray) -> np.ndarray:
        """``(A,)`` unsigned angles at ``x`` (``N, 2``)."""
        return angles_at(x, self.angles)

    def _first_order(self, x: np.ndarray):
        """Arms, squared arm lengths, ``sigma``, ``theta - theta0`` and ``g(a), g(b)``."""
        a, b = arms(x, self.angles)
        s = signed_angles(a, b)
        sigma = np.where(s >= 0, 1.0, -1.0)
        ra2, rb2 = np.einsum("ai,ai->a", a, a), np.einsum("ai,ai->a", b, b)
        return a, b, ra2, rb2, sigma, np.abs(s) - self.theta0

    # -- energy, forces, Hessian ------------------------------------------------------------

    def angle_energies(self, x: np.ndarray) -> np.ndarray:
        """``(A,)`` energies ``kb (theta - theta0)^2 / 2``."""
        return angle_energy(self.theta(x), self.kb, self.theta0)

    def energy(self, x: np.ndarray) -> float:
        """Total bending energy."""
        return float(self.angle_energies(x).sum())

    def arm_forces(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(A, 2)`` forces on the end nodes ``i`` and ``j``; the centre gets minus their sum.

        ``f_i = kb dtheta sigma g(a)``, ``f_j = -kb dtheta sigma g(b)``.
        """
        a, b, ra2, rb2, sigma, dtheta = self._first_order(x)
        w = (self.kb * dtheta * sigma)[:, None]
        return w * _polar_gradient(a, ra2), -w * _polar_gradient(b, rb2)

    def forces(self, x: np.ndarray) -> np.ndarray:
        """``(N, 2)`` node forces ``-dE/dx``; each angle's three forces sum to zero."""
        f_i, f_j = self.arm_forces(x)
        nodes = self.angles.T.ravel()  # i..., c..., j...
        per_node = np.concatenate([f_i, -(f_i + f_j), f_j])
        # bincount, not np.add.at: 4x faster at 6e5 angles.
        return np.column_stack(
            [np.bincount(nodes, weights=per_node[:, k], minlength=self.n_nodes) for k in (0, 1)]
        )

    def virial(self, x: np.ndarray) -> np.ndarray:
        r"""``(2, 2)`` virial ``W = sum_angles a (x) f_i + b (x) f_j`` (``sum_n x_n (x) f_n``
        over each angle's nodes, translation-free since its forces sum to zero). The stress of
        the angles is ``-W / A`` (tension positive, as the springs' in :mod:`lmpnet.shear`)."""
        a, b = arms(x, self.angles)
        f_i, f_j = self.arm_forces(x)
        return np.einsum("ak,al->kl", a, f_i) + np.einsum("ak,al->kl", b, f_j)

    def _blocks(self, x: np.ndarray) -> np.ndarray:
        """``(A, 6, 6)`` Hessian of each angle's energy, dofs ``(x_i, y_i, x_c, y_c, x_j,
        y_j)``: ``kb G G^T + kb dtheta sigma Hs`` (module docstring)."""
        a, b, ra2, rb2, sigma, dtheta = self._first_order(x)
        ga, gb = _polar_gradient(a, ra2), _polar_gradient(b, rb2)
        grad = sigma[:, None] * np.concatenate([-ga, ga - gb, gb], axis=1)  # (A, 6)
        ha, hb = _polar_hessian(a, ra2), _polar_hessian(b, rb2)
        hs = np.zeros((len(a), 6, 6))
        hs[:, 0:2, 0:2] = -ha
        hs[:, 0:2, 2:4] = ha
        hs[:, 2:4, 0:2] = ha
        hs[:, 2:4, 2:4] = hb - ha
        hs[:, 2:4, 4:6] = -hb
        hs[:, 4:6, 2:4] = -hb
        hs[:, 4:6, 4:6] = hb
        kb = self.kb[:, None, None]
        curvature = kb * (dtheta * sigma)[:, None, None]
        return kb * grad[:, :, None] * grad[:, None, :] + curvature * hs

    def _dofs(self) -> np.ndarray:
        """``(A, 6)`` global dofs of each angle's nodes ``i, c, j`` (order ``x0, y0, x1, ...``)."""
        n = self.angles
        return np.stack([2 * n[:, 0], 2 * n[:, 0] + 1, 2 * n[:, 1], 2 * n[:, 1] + 1,
                         2 * n[:, 2], 2 * n[:, 2] + 1], axis=1)  # fmt: skip

    def hessian(self, x: np.ndarray) -> sp.csr_matrix:
        """``(2N, 2N)`` sparse Hessian, the dof order of :meth:`lmpnet.springs.Springs.hessian`.

        Memory: 36 entries per angle (6e5 angles: ~500 MB while assembling).
        """
        block = self._blocks(x)
        dof = self._dofs()
        rows = np.repeat(dof, 6, axis=1).ravel()
        cols = np.tile(dof, (1, 6)).ravel()
        n = 2 * self.n_nodes
        return sp.csr_matrix((block.ravel(), (rows, cols)), shape=(n, n))

    def row_bound(self, x: np.ndarray) -> np.ndarray:
        """``(2N,)`` Gershgorin row sums: ``sum_j |H_ij|`` of the angles' Hessian, per dof."""
        rows = np.abs(self._blocks(x)).sum(axis=2).ravel()
        return np.bincount(self._dofs().ravel(), weights=rows, minlength=2 * self.n_nodes)

    def force_floor_terms(self, x: np.ndarray) -> np.ndarray:
        r"""``(N,)`` squared round-off scale of the angle forces per node, for
        :func:`lmpnet.springs.force_floor`: each angle adds
        ``(|f| + kappa |x|_max)^2`` to its three nodes, with ``|f| = kb |dtheta| (1/|a| + 1/|b|)``
        and ``kappa = kb (1/|a| + 1/|b|)^2 + kb |dtheta| (1/|a|^2 + 1/|b|^2)`` (a bound on the
        norm of its Hessian block) and ``|x|_max`` the largest coordinate of its nodes."""
        _, _, ra2, rb2, _, dtheta = self._first_order(x)
        inv = 1.0 / np.sqrt(ra2) + 1.0 / np.sqrt(rb2)
        force = self.kb * np.abs(dtheta) * inv
        kappa = self.kb * inv * inv + self.kb * np.abs(dtheta) * (1.0 / ra2 + 1.0 / rb2)
        reach = np.abs(x).max(axis=1)[self.angles].max(axis=1)
        term = (force + kappa * reach) ** 2
        return np.bincount(self.angles.ravel(), weights=np.repeat(term, 3), minlength=self.n_nodes)

    # -- LAMMPS conventions: converted here and nowhere else --------------------------------

    def lammps_clamped(self, x: np.ndarray) -> np.ndarray:
        """``(A,)`` bool: angles whose LAMMPS force is too small at ``x``, by the factor
        ``sin(theta) / 0.001`` (``sin(theta) < 0.001`` and ``theta != theta0``; measured,
        docs/lammps-notes.md)."""
        theta = self.theta(x)
        return (np.sin(theta) < LAMMPS_SIN_CLAMP) & (theta != self.theta0)

    def lammps_coefficients(self) -> np.ndarray:
        """``(A, 2)`` ``angle_style harmonic`` coefficients ``(K, theta0_deg) = (kb / 2,
        180 theta0 / pi)`` (LAMMPS's ``E = K (theta - theta0)^2``, theta0 in degrees)."""
        return np.column_stack([0.5 * self.kb, np.degrees(self.theta0)])
