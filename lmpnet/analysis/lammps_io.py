"""Configurations read from a plain LAMMPS run (data file, dump) for the analysis measures.

A user who ran a deck with ``lmp`` (lmpnet's own ``relax.lmp``, or a deck of their own with
``atom_style bond``) can analyse the result with the same measures as a
:class:`~lmpnet.relaxation.Relaxed`::

    network, x = read_lammps("network.data", "relax.atoms")
    bond_lengths(network, x), pore_areas(network, x)

The data file is read by :func:`lmpnet.readers.lammps_data.parse_data_file` (the one reader of
LAMMPS data files: float64 text, bonds in bond-ID order), the dump's ``x``, ``y`` columns by
MDAnalysis's LAMMPSDUMP reader as ``additional_columns`` (float64, not shifted to the box
origin) or, for lmpnet's own dumps without ``z``, by
:func:`lmpnet.engines.lammps.output.read_atoms`. Positions are bit-exact for files written with
17 significant digits. Why MDAnalysis's own coordinate arrays are not used (float32, shifted
dumps, sorted bonds) and how OVITO reads the same files: docs/own-network.md.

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

from lmpnet.engines.lammps.output import read_atoms
from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.readers.lammps_data import parse_data_file

__all__ = ["ATOM_STYLE", "read_lammps"]

ATOM_STYLE = "id resid type x y z"
"""MDAnalysis's name for the ``Atoms`` columns of LAMMPS ``atom_style bond``:
``atom-ID molecule-ID atom-type x y z`` (``full`` would be ``"id resid type charge x y z"``)."""

_LMPNET_DUMP = ["id", "type", "x", "y", "fx", "fy"]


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
        NetworkError: the data file cannot be read (:func:`lmpnet.readers.lammps_data.
            parse_data_file`, the one reader of LAMMPS data files: a missing section, a bad
            value, a bond to an unknown atom or a repeated bond, naming the line) or its bonds
            do not make a valid network (e.g. a piece with no boundary atom).
        ParameterError: the dump lacks what is needed (columns, frames, the same atoms as the
            data file), or no atom has ``boundary_type``.
    """
    data_file = Path(data_file)
    data = parse_data_file(data_file, atom_style=atom_style)
    ids, types = data.ids, data.types
    held = types == str(boundary_type)
    if not held.any():
        raise ParameterError(
            f"boundary_type = {boundary_type!r}: no atom of {data_file} has that type "
            f"(types present: {', '.join(sorted(set(types.tolist())))})"
        )
    network = Network(
        data.positions[:, :2], data.edges, held, kind="custom", l_tri=l_tri,
        params={"data_file": str(data_file), "boundary_type": str(boundary_type)},
    )  # fmt: skip
    if dump is None:
        return network, network.positions.copy()
    x = _dump_positions(data_file, Path(dump), ids, atom_style)
    return network, network.check_positions(x, name=f"positions of {dump}")
