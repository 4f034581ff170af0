"""Read a network from a file: a LAMMPS data file, an ``.npz`` or an edges CSV with its nodes CSV.

Every reader returns a validated :class:`~lmpnet.network.Network` (:func:`read_network`) or a
:class:`~lmpnet.readers.reading.Reading` with it and what was read (:func:`read`). Bad input
raises :class:`~lmpnet.errors.NetworkError` naming the file, the line (or field) and the value.
The boundary rule and what is dropped: :mod:`lmpnet.assembly`.

**Stiffness** (LAMMPS files): ``bond_style harmonic`` is ``E = K (r - r0)^2``, so a bond type's
coefficients give ``k = 2 K`` and ``rest_length = r0`` (at ``D = l0``; converted in
:meth:`lmpnet.springs.Springs.from_lammps_harmonic`, the inverse of lmpnet's own
``K = k / 2``). The coefficients come from the data file's ``Bond Coeffs`` section (which
LAMMPS's ``write_data`` writes as ``Bond Coeffs # harmonic``) or from ``bond_coeffs``; without
either every spring has ``k`` (default 1) and rest length 0.

Provenance: ``network.params`` holds the ``file``, its ``sha256``, the ``format`` and the
``boundary`` rule, so a stored network says where it came from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from lmpnet.assembly import Boundary, as_boundary
from lmpnet.errors import NetworkError
from lmpnet.network import Network
from lmpnet.readers.edge_list import read_csv, read_npz
from lmpnet.readers.lammps_data import read_data_file
from lmpnet.readers.reading import Reading, sha256

__all__ = ["FORMATS", "read", "read_network"]

FORMATS = ("lammps", "npz", "csv")
"""The file formats :func:`read` knows; by suffix ``.npz``, ``.csv``, anything else LAMMPS."""


def read(
    path: str | Path,
    *,
    boundary: Boundary | str | np.ndarray | None = None,
    strict: bool = False,
    format: str | None = None,
    nodes: str | Path | None = None,
    cell: Sequence[float] | str | None = None,
    k: float = 1.0,
    bond_coeffs: Mapping[int | str, Sequence[float]] | None = None,
    atom_style: str | None = None,
    dim: int | None = None,
    l_tri: float = 1.0,
) -> Reading:
    """Read a network from a file (module docstring): LAMMPS data file, ``.npz`` or CSV.

    Args:
        path: the file: a LAMMPS data file (any atom style with bonds), an ``.npz`` with
            ``positions (N, d)`` and ``edges (E, 2)`` (optional ``k``, ``rest_length``,
            ``boundary``, ``cell``), or an edges CSV (header ``i,j[,k][,rest_length]``; ``i``,
            ``j`` are the nodes CSV's ``id`` column, or its rows from 0 without one).
        boundary: the :class:`Boundary` rule (default a layer of width 1 at the cell's sides;
            an edge list with a ``boundary`` column or array: that column).
        strict: refuse a file with nodes that touch no held node instead of dropping them.
        format: ``"lammps"``, ``"npz"`` or ``"csv"`` (default: from the suffix).
        nodes: the nodes CSV of an edges CSV (header ``[id,]x,y[,z][,boundary]``).
        cell: ``(lo..., hi...)``; LAMMPS files default to their box (``"bounds"``: the bounding
            box of the nodes, the default of the other formats).
        k: the stiffness of every spring without coefficients (a LAMMPS file without harmonic
            coefficients, an edge list without a ``k`` column).
        bond_coeffs: LAMMPS only, ``{bond type: (K, r0)}`` harmonic coefficients that the
            input deck set (they override the data file's).
        atom_style: LAMMPS only, the ``Atoms`` columns in MDAnalysis's words (``"id resid type
            x y z"``), when the section's ``# style`` comment does not say.
        dim: 2 or 3; default 2 when every node has the same z (LAMMPS) or ``positions`` has 2
            columns.
        l_tri: the length unit the measures use.
    """
    path = Path(path)
    if not path.is_file():
        raise NetworkError(f"{path}: no such file")
    format = format or {".npz": "npz", ".csv": "csv"}.get(path.suffix.lower(), "lammps")
    if format not in FORMATS:
        raise NetworkError(f"format = {format!r}; expected one of {', '.join(FORMATS)}")
    # An edge list without a rule is read with its own boundary column where it has one.
    rule = as_boundary(boundary) if boundary is not None or format == "lammps" else None
    source = {"file": str(path.resolve()), "sha256": sha256(path), "format": format}
    options = {"boundary": rule, "strict": strict, "source": source, "l_tri": l_tri}
    if format == "lammps":
        return read_data_file(path, rule, options, cell=cell, k=k, bond_coeffs=bond_coeffs,
                              atom_style=atom_style, dim=dim)  # fmt: skip
    for name, value in (("bond_coeffs", bond_coeffs), ("atom_style", atom_style)):
        if value is not None:
            raise NetworkError(f"{name} is for LAMMPS data files, not {format}")
    if format == "npz":
        return read_npz(path, options, cell, k)
    if nodes is None:
        raise NetworkError(f"{path}: an edges CSV needs its nodes CSV: read(edges, nodes=...)")
    return read_csv(path, Path(nodes), options, cell, k)


def read_network(path: str | Path, **options) -> Network:
    """The network of :func:`read` (same arguments); its ``params`` say where it came from."""
    return read(path, **options).network
