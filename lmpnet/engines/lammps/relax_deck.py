"""The relaxation deck: data file, tables and ``relax.lmp``, built block by block.

A deck is the set-up (:func:`setup_deck`: units, boundary, styles, ``read_data``, tables,
the held group, the thermo columns), then one or more steps, each a :func:`minimize_blocks`
(time step, wall-time limit, ``minimize``) and an :func:`output_blocks` (dumps of the atoms and,
with ``per_bond``, of the bonds). :func:`write_relax_deck` writes the deck of one relaxation
(and the shears of a scene's deck); :class:`lmpnet.engines.lammps.session.Session` runs the same
blocks on a live instance and writes the deck of everything it ran.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lmpnet.engines.lammps.datafile import (
    bond_types,
    check_closest_images,
    periodic_box,
    write_data,
)
from lmpnet.engines.lammps.deck import Deck
from lmpnet.engines.lammps.options import DAMPED, LammpsOptions
from lmpnet.engines.lammps.tables import (
    collapsing_edges,
    energy_error_bound,
    table_range,
    write_tables,
)
from lmpnet.errors import NetworkError, ParameterError
from lmpnet.geometry import centre_y, sheared_tilt
from lmpnet.network import Network
from lmpnet.springs import Springs
from lmpnet.version import __version__

__all__ = [
    "DATA_FILE", "DECK_FILE", "LOG_FILE", "TABLE_FILE", "check_table_start", "minimize_blocks",
    "output_blocks", "restore_blocks", "rewrap_blocks", "setup_deck", "shear_blocks",
    "state_coordinates", "tilt_blocks", "write_relax_deck",
]  # fmt: skip

DATA_FILE, TABLE_FILE, DECK_FILE, LOG_FILE = (
    "network.data",
    "springs.table",
    "relax.lmp",
    "log.lammps",
)

THERMO = {
    2: ("c_virial[1]", "c_virial[2]", "c_virial[4]", "lx", "ly"),
    3: (*(f"c_virial[{i}]" for i in range(1, 7)), "lx", "ly", "lz"),
}
"""The thermo columns after ``step pe fnorm fmax``: the virial pressure tensor's components
(2D: xx, yy, xy; 3D: xx, yy, zz, xy, xz, yz) and the box lengths."""


def axes(prefix: str, dim: int) -> tuple[str, ...]:
    """``prefix`` + each axis name: ``axes("f", 2) == ("fx", "fy")``."""
    return tuple(prefix + a for a in "xyz"[:dim])


def state_coordinates(network: Network) -> tuple[str, ...]:
    """The coordinates a deck keeps of a state (``fix store/state``): ``x y [z]``, or for a
    periodic cell the unwrapped ``xu yu`` (the wrapped ``x`` jump by a cell vector where an
    atom crosses the cell's side; lmpnet's positions are the unwrapped ones)."""
    if network.periodic:
        return tuple(a + "u" for a in "xyz"[: network.dim])
    return axes("", network.dim)


def _check_folder_and_angles(folder: Path, network: Network, springs: Springs) -> None:
    if any(c in str(folder) for c in '"\n\r'):  # spaces are fine: the deck quotes its paths
        raise ParameterError(f"workdir = {str(folder)!r}: LAMMPS cannot read a path with a "
                             "double quote or a line break in it; use another folder")  # fmt: skip
    if (springs.bending is None) != (network.n_angles == 0):
        raise ParameterError(
            f"the network has {network.n_angles} angle(s) but the springs carry "
            f"{0 if springs.bending is None else springs.bending.n_angles}: build them with "
            "Springs.of(network, law)"
        )


def check_table_start(network, springs, start, lengths, minimize: bool) -> None:
    """Refuse a table-style start with a bond of length 0, or one relaxing to length 0."""
    short = lengths == 0
    if short.any():
        b = int(np.flatnonzero(short)[0])
        raise NetworkError(
            f"edge {b} {network.edges[b].tolist()} has length 0 at the start: LAMMPS tables "
            "give NaN forces there; move its nodes apart or use an exact bond style"
        )
    collapsing = collapsing_edges(network, springs, start) if minimize else []
    if len(collapsing):
        b = int(collapsing[0])
        raise NetworkError(
            f"{len(collapsing)} edge(s), e.g. edge {b} {network.edges[b].tolist()}, relax to "
            "length 0 (dangling trees or twin nodes pulled onto one point by zero-rest-length "
            "springs), where LAMMPS tables give NaN forces and minimize may hang; use the "
            "exact bond style (class2 for the quartic law, harmonic for the harmonic law)"
        )


def setup_deck(
    folder: Path, network: Network, springs: Springs, start, options: LammpsOptions,
    minimize: bool = True,
) -> tuple[Deck, dict]:  # fmt: skip
    """Write the data file (and tables) of ``start`` into ``folder``; return the set-up deck
    (everything before the first ``minimize``) and what was written: ``types`` (the
    :class:`~lmpnet.engines.lammps.datafile.BondTypes`), ``style``, ``table_max``,
    ``table_error`` (per-bond energy error bound, tables only) and ``comm_cutoff``."""
    _check_folder_and_angles(folder, network, springs)
    folder.mkdir(parents=True, exist_ok=True)
    dim = network.dim
    style = options.style_for(springs.law)
    if network.periodic:
        check_closest_images(network, start)
    lengths = np.linalg.norm(springs.bond_vectors(start), axis=1)
    types = bond_types(springs, style, options.stiffness_bins)
    write_data(folder / DATA_FILE, network, start, types, title=f"lmpnet {springs.law} network")
    reach = table_range(lengths)
    written = {"types": types, "style": style, "table_max": None, "table_error": None,
               "comm_cutoff": reach}  # fmt: skip
    deck = Deck().add(
        "setup", version=__version__, kind=network.kind, seed=str(network.seed),
        dimension=network.dim,
        n_nodes=network.n_nodes, n_edges=network.n_edges, n_types=types.n_types,
        law=springs.law, deck=DECK_FILE,
        atom_style="bond" if springs.bending is None else "angle",
        boundary=("p", "p", "p") if network.periodic else ("s", "s", "p" if dim == 2 else "s"),
        bond_style=("table", "spline", options.table_points) if style == "table" else style,
    )  # fmt: skip
    if springs.bending is not None:  # only then: a network without angles pays nothing
        deck.add("angle_style", angle_style="harmonic")
    deck.add("read_data", data_file=DATA_FILE)
    if style == "table":
        check_table_start(network, springs, start, lengths, minimize)
        r_max = options.table_max if options.table_max is not None else reach
        if lengths.max() >= r_max:
            raise ParameterError(
                f"table_max = {r_max!r} is below the longest start bond ({lengths.max():.6g})"
            )
        write_tables(folder / TABLE_FILE, types, r_max, options.table_points)
        for t in range(1, types.n_types + 1):
            deck.add("table_coeff", type=t, table_file=TABLE_FILE)
        written["table_max"] = r_max
        written["table_error"] = energy_error_bound(types, r_max, options.table_points)[
            types.of_edge - 1
        ]
    deck.add("hold", skin=0.3, comm_cutoff=reach, thermo=0, thermo_columns=THERMO[dim])
    if dim == 2:
        deck.add("enforce2d")
    return deck, written


def minimize_blocks(deck: Deck, label: str, ftol: float, options: LammpsOptions) -> Deck:
    """Add one ``minimize`` with ``options`` (time step of the damped styles, wall-time limit
    set before it and lifted after it)."""
    if options.min_style in DAMPED:
        deck.add("timestep", timestep=options.timestep)
    timed = options.timeout is not None
    if timed:
        deck.add("timeout", label=label, seconds=float(options.timeout))
    deck.add(
        "minimize", label=label, min_style=options.min_style, dmax=options.dmax,
        line=options.line, etol=float(options.etol), ftol=float(ftol),
        maxiter=options.maxiter, maxeval=options.maxeval,
    )  # fmt: skip
    if timed:
        deck.add("timeout", label="lifted", seconds="off")
    return deck


def output_blocks(deck: Deck, label: str, network: Network, per_bond: bool) -> Deck:
    """Add the dumps ``LABEL.atoms`` and (``per_bond``) ``LABEL.bonds``."""
    # Always x y z (xu yu zu): MDAnalysis's LAMMPSDUMP reader needs z, also in 2D (z = 0).
    coordinates = ("xu", "yu", "zu") if network.periodic else ("x", "y", "z")
    dim = network.dim
    if per_bond:
        deck.add("bond_computes", label=label, vectors=axes("d", dim), forces=axes("f", dim))
    deck.add("output", label=label, coordinates=coordinates, forces=axes("f", dim))
    if per_bond:
        deck.add("bond_dump", label=label)
    return deck


def write_relax_deck(
    folder: str | Path,
    network: Network,
    springs: Springs,
    start: np.ndarray,
    ftol: float,
    options: LammpsOptions,
    minimize: bool = True,
    shears: tuple[tuple[str, float, bool], ...] = (),
) -> dict:
    """Write data file, tables and ``relax.lmp`` into ``folder``; return what was written.

    With ``minimize=False`` the deck only evaluates energy and forces at ``start`` (``run 0``).

    ``shears`` (a scene's deck, :func:`lmpnet.run.write_decks`; the engine never passes any)
    appends, after the relaxation, one sheared relaxation per ``(label, gamma, from_relaxed)``:
    every node moved by ``x += gamma (y - y_c)`` (:func:`lmpnet.geometry.sheared_positions`)
    from the relaxed state (``from_relaxed``) or from the state before it, then minimized with
    the same options, and dumped to ``LABEL.atoms`` and ``LABEL.bonds``: the shears of
    :func:`lmpnet.shear.shear_modulus` and the continuation of
    :func:`lmpnet.shear.stress_strain`, in memory instead of a fresh data file each. A periodic
    cell is tilted first (``tilt += gamma L_y`` of the state it starts from,
    :func:`lmpnet.geometry.sheared_tilt`; :func:`tilt_blocks`), every state is kept unwrapped
    and the atoms are remapped after each move (:func:`shear_blocks`): the session's commands.

    The returned dict has ``deck`` (path), ``types`` (the :class:`BondTypes`), ``style``,
    ``table_max`` and ``table_error`` (per-bond energy error bound, tables only).
    """
    folder = Path(folder)
    deck, written = setup_deck(folder, network, springs, start, options, minimize)
    if minimize:
        minimize_blocks(deck, "relax", ftol, options)
    output_blocks(deck, "relax", network, options.per_bond)
    if shears:
        if not minimize:
            raise ParameterError("shears in a deck: for a relaxed network")
        deck.add("store_relaxed", coordinates=state_coordinates(network))
    periodic, cell, previous = network.periodic, network, None
    for label, gamma, from_relaxed in shears:
        origin = "relaxed" if from_relaxed else previous  # periodic: the kept state before
        if periodic:  # tilted as lmpnet.relax tilts the network of the state sheared
            base = network if from_relaxed else cell
            cell = base.replace(tilt=sheared_tilt(base, gamma))
            tilt_blocks(deck, periodic_box(cell)[1, 0])
        shear_blocks(deck, label, gamma, centre_y(network), network.dim, origin, periodic)
        minimize_blocks(deck, label, ftol, options)
        output_blocks(deck, label, network, options.per_bond)
        if periodic:
            deck.add("store_state", name=label, coordinates=state_coordinates(network))
            previous = label
    (folder / DECK_FILE).write_text(deck.text)
    written["deck"] = folder / DECK_FILE
    return written


def shear_blocks(
    deck: Deck, label: str, gamma: float, y_c: float, dim: int, origin, periodic: bool = False
) -> Deck:
    """Add ``x += gamma (y - y_c)`` of every atom, from the state kept by ``fix ORIGIN
    store/state 0 x y [z]`` (its other coordinates restored too), or from the atoms' current
    positions (``origin=None``). A ``periodic`` cell's states are unwrapped (``xu yu``, so an
    ``origin`` is needed) and the atoms are remapped into the cell after (:func:`rewrap_blocks`)."""
    if periodic and not origin:
        raise ParameterError("a periodic cell's shear starts from a kept (unwrapped) state")
    x, y = (f"f_{origin}[1]", f"f_{origin}[2]") if origin else ("x", "y")
    deck.add("shear", label=label, gamma=float(gamma), y_c=float(y_c), x=x, y=y,
             origin=origin or "previous")  # fmt: skip
    if origin:
        for i, axis in enumerate("yz"[: dim - 1], 2):
            deck.add("restore", label=label, axis=axis, source=f"f_{origin}[{i}]")
    if periodic:
        rewrap_blocks(deck)
    return deck


def restore_blocks(deck: Deck, label: str, origin: str, dim: int, periodic: bool) -> Deck:
    """Add the move of every atom back to the state kept by ``fix ORIGIN store/state``."""
    for i, axis in enumerate("xyz"[:dim], 1):
        deck.add("restore", label=label, axis=axis, source=f"f_{origin}[{i}]")
    if periodic:
        rewrap_blocks(deck)
    return deck


def rewrap_blocks(deck: Deck) -> Deck:
    """Add image flags 0 and one remap of every atom into the periodic cell: what ``read_data``
    does to a data file's positions, after the positions were set to unwrapped values."""
    return deck.add("rewrap")


def tilt_blocks(deck: Deck, tilt: float) -> Deck:
    """Add ``change_box all xy final TILT units box`` (the atoms are placed after it)."""
    return deck.add("tilt", tilt=float(tilt))
