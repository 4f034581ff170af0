"""Per-realization measures of a configuration, normalized as DESIGN.md says, and their pooling.

Every measure takes a *configuration*: a :class:`~lmpnet.relaxation.Relaxed` (its network at its
relaxed positions), or a :class:`~lmpnet.network.Network` with optional ``positions`` (default:
the network's initial positions), so that any configuration, also one read from a LAMMPS dump,
can be analysed. The returned arrays are 1D, one value per edge, node or pore:

- :func:`bond_lengths`: ``l1 / l_tri``, ``(E,)``;
- :func:`stretches`: ``l1 / l0``, ``(E,)``;
- :func:`degrees`: number of springs at each node, ``(N,)`` (topology only);
- :func:`pore_areas`: face areas over ``A0 = sqrt(3)/4 l_tri^2`` (one triangle of the regular
  lattice), ``(F,)``, see :mod:`lmpnet.analysis.pores`.

:func:`pooled` concatenates a measure over the realizations of an ensemble.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from lmpnet.analysis.pores import GRID, faces
from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed

__all__ = [
    "MEASURES",
    "bond_lengths",
    "configuration",
    "degree_histogram",
    "degrees",
    "lattice_cell_area",
    "pooled",
    "pore_areas",
    "stretches",
]

State = Relaxed | Network


def lattice_cell_area(l_tri: float = 1.0) -> float:
    """``A0 = sqrt(3)/4 l_tri^2``: one triangle of the regular lattice of spacing ``l_tri``."""
    return float(np.sqrt(3.0) / 4.0 * l_tri**2)


def configuration(state: State, positions: np.ndarray | None = None) -> tuple[Network, np.ndarray]:
    """The ``(network, positions)`` a measure is taken on.

    Args:
        state: a :class:`Relaxed` (default positions: its relaxed positions) or a
            :class:`Network` (default positions: its initial positions).
        positions: ``(N, 2)`` positions overriding the default (e.g. read from a LAMMPS dump).

    Raises:
        ParameterError: when ``state`` is neither a Relaxed nor a Network.
        NetworkError: when ``positions`` has the wrong shape or non-finite entries.
    """
    if isinstance(state, Relaxed):
        network, default = state.network, state.positions
    elif isinstance(state, Network):
        network, default = state, state.positions
    else:
        raise ParameterError(
            f"state is a {type(state).__name__}; expected a Relaxed or a Network "
            "(with optional positions)"
        )
    x = default if positions is None else network.check_positions(positions)
    return network, x


def bond_lengths(state: State, positions: np.ndarray | None = None) -> np.ndarray:
    """``(E,)`` bond lengths over the lattice spacing, ``l1 / l_tri``.

    Args:
        state: a :class:`Relaxed` or a :class:`Network` (see :func:`configuration`).
        positions: optional ``(N, 2)`` positions of the configuration.
    """
    network, x = configuration(state, positions)
    return network.lengths(x) / network.l_tri


def stretches(state: State, positions: np.ndarray | None = None) -> np.ndarray:
    """``(E,)`` stretches ``l1 / l0``: current over initial length of each bond.

    Args:
        state: a :class:`Relaxed` or a :class:`Network` (see :func:`configuration`).
        positions: optional ``(N, 2)`` positions of the configuration.

    Raises:
        ParameterError: when an edge has ``l0 = 0`` (its stretch is undefined).
    """
    network, x = configuration(state, positions)
    zero = network.l0 == 0
    if zero.any():
        b = int(np.flatnonzero(zero)[0])
        raise ParameterError(
            f"l0[{b}] = 0 (edge {network.edges[b].tolist()}; {int(zero.sum())} such edge(s)): "
            "the stretch l1/l0 is undefined"
        )
    return network.lengths(x) / network.l0


def degrees(
    state: State, positions: np.ndarray | None = None, *, interior_only: bool = False
) -> np.ndarray:
    """``(N,)`` int node degrees (number of springs at each node).

    Topology only: ``positions`` is accepted (and ignored) so that every measure has the same
    signature and can be pooled alike.

    Args:
        state: a :class:`Relaxed` or a :class:`Network`.
        positions: ignored.
        interior_only: only the nodes free to move (boundary nodes have fewer neighbours by
            construction); then the shape is ``(n_interior,)``.
    """
    network, _ = configuration(state, positions)
    d = network.degree
    return d[network.interior] if interior_only else d


def degree_histogram(values: np.ndarray) -> np.ndarray:
    """Counts of each degree: ``counts[k]`` nodes have degree ``k``, ``k = 0 .. max``.

    Args:
        values: 1D integer degrees (from :func:`degrees`, or pooled).
    """
    d = np.asarray(values)
    if d.ndim != 1 or not np.issubdtype(d.dtype, np.integer) or (d < 0).any():
        raise ParameterError(
            f"degrees: shape {d.shape}, dtype {d.dtype}; expected 1D non-negative integers"
        )
    return np.bincount(d)


def pore_areas(
    state: State, positions: np.ndarray | None = None, *, grid_size: float | None = GRID
) -> np.ndarray:
    """``(F,)`` pore areas over ``A0 = sqrt(3)/4 l_tri^2``.

    The pores are the bounded faces of the network drawn with straight edges at the
    configuration's positions, crossing edges split at their crossings, the outer face excluded
    (see :func:`lmpnet.analysis.pores.faces`). A regular lattice (``dl = 0``) has every pore 1.

    Args:
        state: a :class:`Relaxed` or a :class:`Network` (see :func:`configuration`).
        positions: optional ``(N, 2)`` positions of the configuration.
        grid_size: snap-rounding grid of the noding in units of ``l_tri`` (None: floating-point
            noding), see :mod:`lmpnet.analysis.pores`.
    """
    network, x = configuration(state, positions)
    if network.dim != 2:
        raise ParameterError("pore_areas: pores are the faces of a planar drawing; a 3D network "
                             "has none here (out of scope)")  # fmt: skip
    if network.periodic:
        raise ParameterError("pore_areas: the pores of a periodic network are not measured "
                             "(faces of a drawing on a torus); use a network held at its "
                             "boundary")  # fmt: skip
    grid = None if grid_size is None else grid_size * network.l_tri
    return faces(x, network.edges, grid_size=grid).areas / lattice_cell_area(network.l_tri)


MEASURES: dict[str, Callable[..., np.ndarray]] = {
    "bond_lengths": bond_lengths,
    "stretches": stretches,
    "degrees": degrees,
    "pore_areas": pore_areas,
}
"""The measures by name (as a scene file names them)."""


def pooled(
    measure: str | Callable[..., np.ndarray],
    items: Iterable[State | tuple[Network, np.ndarray]],
    **kwargs,
) -> np.ndarray:
    """A measure pooled over an ensemble: the concatenation of its values over ``items``.

    Pooling is what the paper's ensemble distributions are: all bonds (nodes, pores) of all
    realizations in one sample. Each realization keeps its own normalization (by its own
    ``l_tri``, ``l0``, ``A0``).

    Args:
        measure: a name in :data:`MEASURES` or a callable ``measure(state, positions=None)``.
        items: realizations: :class:`Relaxed`, :class:`Network`, or ``(network, positions)``.
        **kwargs: passed to the measure (e.g. ``interior_only=True`` for :func:`degrees`).

    Returns:
        1D array, the values of the first item, then of the second, ...

    Raises:
        ParameterError: unknown measure name, or no items.

    Example:
        >>> from lmpnet import make_network
        >>> nets = [make_network("I", seed=s, nx=5, ny=4) for s in (0, 1)]
        >>> pooled("bond_lengths", nets).shape
        (86,)
    """
    if isinstance(measure, str):
        if measure not in MEASURES:
            raise ParameterError(f"measure = {measure!r}; expected one of {', '.join(MEASURES)}")
        measure = MEASURES[measure]
    parts = [measure(*item, **kwargs) if isinstance(item, tuple) else measure(item, **kwargs)
             for item in items]  # fmt: skip
    if not parts:
        raise ParameterError("pooled over no items: an ensemble needs at least one realization")
    return np.concatenate(parts)
