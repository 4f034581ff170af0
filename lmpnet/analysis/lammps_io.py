"""Configurations read from a plain LAMMPS run (data file, dump) for the analysis measures.

A user who ran a deck with ``lmp`` (lmpnet's own ``relax.lmp``, or a deck of their own with
``atom_style bond``) can analyse the result with the same measures as a
:class:`~lmpnet.relaxation.Relaxed`::

    network, x = read_lammps("network.data", "relax.atoms")
    bond_lengths(network, x), pore_areas(network, x)

The files are read through MDAnalysis, but not its coordinate arrays, for three reasons
measured on MDAnalysis 2.11:

- MDAnalysis stores positions as float32 (rounding error up to ``2**-24`` = 6e-8 relative,
  2e-6 l_tri on a 50 l_tri network), and its LAMMPSDUMP reader moves the box origin
  ``(xlo, ylo, zlo)`` to 0, so dump positions are shifted with respect to the data file's.
  Both matter when comparing with a float64 relaxation. Here the data file's ``Atoms`` lines
  (split into sections by MDAnalysis's ``DATAParser.grab_datafile``) and the dump's ``x``,
  ``y`` columns (MDAnalysis's ``additional_columns``, kept as float64 and not shifted) are
  read as float64 text instead: positions are bit-exact for files written with 17
  significant digits (lmpnet's files, LAMMPS's own ``write_data``, dumps with
  ``dump_modify format float %.17g``).
- ``Universe.bonds`` comes sorted by atom index with each pair ordered: the bond IDs, their
  order and the atom order within each bond are lost. The edges are therefore read from the
  ``Bonds`` section's integer columns, in bond-ID order (edge ``b`` is bond ID rank ``b``).
- The LAMMPSDUMP reader refuses a dump without a ``z`` column ("No coordinate information
  detected"). lmpnet's dumps have one also in 2D (``id type x y z fx fy``, ``z = 0``), so
  ``MDAnalysis.Universe("network.data", "relax.atoms", format="LAMMPSDUMP")`` loads the
  bonds and the trajectory (float32, shifted by the box origin; tested); dumps of earlier
  lmpnet versions (``id type x y fx fy``) are read with
  :func:`lmpnet.engines.lammps.output.read_atoms` (exact); another dump without ``z`` is
  refused with a message saying to add ``z`` to its columns.

OVITO reads the same pair (its LAMMPS data and dump importers) but takes the data file's box
as periodic in every direction: a data file cannot record LAMMPS's shrink-wrapped ``s s p``
boundary, so turn periodicity off in OVITO's simulation-cell panel for a network held at its
boundary (bonds that seem to cross the box are drawn across it otherwise).

What a data file cannot tell: the spring law and its constants, and the initial lengths. The
returned network has ``k = 1``, ``D = l0`` and ``l0`` from the data file's positions; measures
of geometry (:func:`~lmpnet.analysis.measures.bond_lengths`,
:func:`~lmpnet.analysis.measures.pore_areas`, :func:`~lmpnet.analysis.measures.degrees`) need
nothing more. Stretches ``l1 / l0`` do: lmpnet's ``network.data`` holds the start of the
relaxation (the held nodes at their held positions, the lattice sites of classes I-III), so its
lengths are not the initial network's ``l0`` at the held ring; pass them
(``stretches(network.replace(l0=initial.l0), x)``). Its ``cell`` is the bounding box of the data
file's positions.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from lmpnet.errors import ParameterError
from lmpnet.network import Network

__all__ = ["ATOM_STYLE", "read_lammps"]

ATOM_STYLE = "id resid type x y z"
"""MDAnalysis's name for the ``Atoms`` columns of LAMMPS ``atom_style bond``:
``atom-ID molecule-ID atom-type x y z`` (``full`` would be ``"id resid type charge x y z"``)."""

_LMPNET_DUMP = ["id", "type", "x", "y", "fx", "fy"]


def _section(sections: dict[str, list[str]], name: str, path: Path) -> list[str]:
    if name not in sections or not sections[name]:
        raise ParameterError(f"data file {path} has no {name} section")
    return sections[name]


def _dump_columns(path: Path) -> list[str]:
    """The column names of the first frame of a dump (``ITEM: ATOMS id type x y ...``)."""
    with open(path) as f:
        for line in f:
            if line.startswith("ITEM: ATOMS"):
                return line.split()[2:]
    raise ParameterError(f"dump {path} has no 'ITEM: ATOMS' line: not a LAMMPS atom dump")


def _count_frames(path: Path) -> int:
    with open(path) as f:
        return sum(line.startswith("ITEM: TIMESTEP") for line in f)


def _dump_positions(data_file: Path, dump: Path, ids: np.ndarray, atom_style: str) -> np.ndarray:
    """``(N, 2)`` x, y of the last frame of ``dump``, rows in the data file's atom order."""
    from lmpnet.engines.lammps.output import read_atoms

    columns = _dump_columns(dump)
    if not {"x", "y"} <= set(columns):
        raise ParameterError(
            f"dump {dump} has columns {' '.join(columns)}; expected unscaled x and y "
            "(dump ... custom ... id type x y z)"
        )
    if "z" not in columns:
        # MDAnalysis cannot read a dump without z; lmpnet's own 2D dumps are read exactly.
        if columns != _LMPNET_DUMP:
            raise ParameterError(
                f"dump {dump} has columns {' '.join(columns)}: MDAnalysis's LAMMPSDUMP reader "
                "needs x y z; add z to the dump's columns (as lmpnet's 'id type x y z fx fy')"
            )
        if not np.array_equal(ids, np.arange(1, len(ids) + 1)):
            raise ParameterError(f"data file {data_file}: atom IDs are not 1..{len(ids)}")
        frames = _count_frames(dump)
        if frames != 1:
            raise ParameterError(
                f"dump {dump} has {frames} frames of 2D columns: MDAnalysis's "
                "LAMMPSDUMP reader needs x y z, and lmpnet's own reader takes one frame; add z "
                "to the dump's columns"
            )
        return read_atoms(dump, len(ids))["positions"]
    import MDAnalysis

    with warnings.catch_warnings():
        # Dumps carry no time step: MDAnalysis warns and assumes 1 ps, which nothing here uses.
        warnings.filterwarnings("ignore", message="Reader has no dt information")
        universe = MDAnalysis.Universe(
            str(data_file), str(dump), format="LAMMPSDUMP", atom_style=atom_style,
            additional_columns=["id", "x", "y"],
        )  # fmt: skip
        frame = universe.trajectory[-1]
        dump_ids = frame.data["id"].astype(np.int64)
        x = np.column_stack([frame.data["x"], frame.data["y"]])
        universe.trajectory.close()
    if not np.array_equal(dump_ids, ids):
        raise ParameterError(f"dump {dump}: its atom IDs are not those of {data_file}")
    return x


def read_lammps(
    data_file: str | Path,
    dump: str | Path | None = None,
    boundary_type: int | str = 2,
    *,
    atom_style: str = ATOM_STYLE,
    l_tri: float = 1.0,
) -> tuple[Network, np.ndarray]:
    """A network and a configuration read from a LAMMPS data file and, optionally, a dump.

    Node ``i`` is the atom of the ``i``-th smallest atom ID; edge ``b`` is the bond of the
    ``b``-th smallest bond ID, oriented as the file writes it (``atom1 -> atom2``). For lmpnet's
    own files that is exactly the network's numbering (atom ``i + 1``, bond ``b + 1``).
    Positions are read as float64 from the text, so they are bit-exact for files written with
    17 significant digits (see the module docstring for why MDAnalysis's float32 coordinates
    are not used).

    Args:
        data_file: a LAMMPS data file with ``Atoms`` and ``Bonds`` sections (lmpnet's
            ``network.data``, or one written by LAMMPS's ``write_data``).
        dump: a LAMMPS atom dump with columns ``id`` and unscaled ``x y`` (and ``z``, which
            MDAnalysis requires, unless it is an older lmpnet's ``id type x y fx fy``); its last
            frame is the configuration returned. None: the data file's positions.
        boundary_type: the atom type of the held (boundary) nodes (lmpnet writes 2).
        atom_style: the ``Atoms`` columns in MDAnalysis's words (:data:`ATOM_STYLE`, for LAMMPS
            ``atom_style bond``).
        l_tri: the length unit of the measures (the lattice spacing, 1 for lmpnet's files).

    Returns:
        ``(network, positions)``: the :class:`~lmpnet.network.Network` at the data file's
        positions (``l0`` from them, ``k = 1``), and ``(N, 2)`` positions of the dump's last
        frame (the data file's positions when ``dump`` is None), in the files' length units.

    Raises:
        ParameterError: a file lacks what is needed (sections, columns, the boundary type, the
            same atoms in data file and dump).
        NetworkError: the bonds do not make a valid network (e.g. a piece with no boundary
            atom, a repeated bond).
    """
    import MDAnalysis
    from MDAnalysis.topology.LAMMPSParser import DATAParser

    data_file = Path(data_file)
    universe = MDAnalysis.Universe(str(data_file), atom_style=atom_style)
    ids = universe.atoms.ids.astype(np.int64)  # MDAnalysis orders the atoms by ID
    _, sections = DATAParser(str(data_file)).grab_datafile()

    style = atom_style.split()
    columns = [style.index(name) for name in ("id", "x", "y")]
    atoms = np.loadtxt(_section(sections, "Atoms", data_file), usecols=columns, ndmin=2)
    atoms = atoms[np.argsort(atoms[:, 0], kind="stable")]
    if not np.array_equal(atoms[:, 0].astype(np.int64), ids):
        raise ParameterError(f"data file {data_file}: Atoms rows disagree with MDAnalysis's atoms")
    positions = atoms[:, 1:3]

    # Columns bond-ID bond-type atom1 atom2; the type may be a label, and is not needed.
    bonds = np.loadtxt(
        _section(sections, "Bonds", data_file), dtype=np.int64, usecols=(0, 2, 3), ndmin=2
    )
    bonds = bonds[np.argsort(bonds[:, 0], kind="stable")]
    pairs = bonds[:, 1:3]
    index = np.searchsorted(ids, pairs)
    unknown = (index >= len(ids)) | (ids[np.minimum(index, len(ids) - 1)] != pairs)
    if unknown.any():
        b = int(np.flatnonzero(unknown.any(axis=1))[0])
        raise ParameterError(
            f"data file {data_file}: bond {bonds[b, 0]} joins atoms {pairs[b].tolist()}, "
            "not all of which are in the Atoms section"
        )
    types = universe.atoms.types
    held = types == str(boundary_type)
    if not held.any():
        raise ParameterError(
            f"boundary_type = {boundary_type!r}: no atom of {data_file} has that type "
            f"(types present: {', '.join(sorted(set(types.tolist())))})"
        )
    network = Network(
        positions, index, held, kind="custom", l_tri=l_tri,
        params={"data_file": str(data_file), "boundary_type": str(boundary_type)},
    )  # fmt: skip
    if dump is None:
        return network, network.positions.copy()
    x = _dump_positions(data_file, Path(dump), ids, atom_style)
    return network, network.check_positions(x, name=f"positions of {dump}")
