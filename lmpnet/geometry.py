"""The cell's affine maps, in one place: every protocol deforms positions through these.

A network's cell is ``(x_lo, y_lo[, z_lo], x_hi, y_hi[, z_hi])``
(:attr:`lmpnet.network.Network.cell`);
its centre height is ``y_c = (y_lo + y_hi) / 2``. The maps, each about ``y_c``:

- simple shear by ``gamma``: ``x += gamma (y - y_c)`` (:func:`sheared_positions`);
- uniaxial stretch by ``strain`` along y: ``y = y_c + (1 + strain) (y - y_c)``
  (:func:`stretched_positions`);
- a periodic cell is sheared by tilting it: ``tilt += gamma L_y`` (:func:`sheared_tilt`).

The formulas are written in one order of operations each, which LAMMPS's atom-style variables
of a deck (``x+(gamma)*(y-(y_c))``) repeat, so a deck moves the atoms to the same bits.
"""

from __future__ import annotations

import numpy as np

from lmpnet.network import Network

__all__ = [
    "MODES", "affine_positions", "centre_y", "sheared_positions", "sheared_tilt",
    "stretched_positions",
]  # fmt: skip

MODES = ("shear", "stretch")
"""The affine loading modes (:func:`affine_positions`)."""


def centre_y(network: Network) -> float:
    """``y_c``, the centre height of the network's cell."""
    return 0.5 * (network.cell[1] + network.cell[network.dim + 1])


def sheared_positions(network: Network, positions: np.ndarray, gamma: float) -> np.ndarray:
    """``positions`` under the simple shear ``x += gamma (y - y_c)``, ``y_c`` the cell's centre."""
    out = np.array(positions, dtype=float)
    out[:, 0] += gamma * (out[:, 1] - centre_y(network))
    return out


def stretched_positions(network: Network, positions: np.ndarray, strain: float) -> np.ndarray:
    """``positions`` stretched along y: ``y = y_c + (1 + strain) (y - y_c)``."""
    y_c = centre_y(network)
    out = np.array(positions, dtype=float)
    out[:, 1] = y_c + (1.0 + strain) * (out[:, 1] - y_c)
    return out


def affine_positions(network: Network, positions: np.ndarray, mode: str, strain: float):
    """``(N, d)`` ``positions`` deformed by ``strain`` in ``mode`` (``"shear"`` or
    ``"stretch"``) about the cell's centre."""
    if mode == "shear":
        return sheared_positions(network, positions, strain)
    return stretched_positions(network, positions, strain)


def sheared_tilt(network: Network, gamma: float) -> float:
    """The tilt of a periodic cell sheared by ``gamma``: ``tilt + gamma L_y``."""
    return network.tilt + gamma * network.box[1, 1]
