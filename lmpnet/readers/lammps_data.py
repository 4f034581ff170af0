"""LAMMPS data files of any atom style with bonds, read into a network (:func:`lmpnet.read`).

The file is split into its header and sections by MDAnalysis (``DATAParser.grab_datafile``);
the columns are then read here as float64 text (MDAnalysis keeps float32 coordinates and sorts
the bonds, losing their IDs, types and order: docs/own-network.md). :func:`parse_data_file` is
the one reader of the format (:func:`lmpnet.analysis.read_lammps` reads its data file with it
too). Node ``i`` is the atom of the ``i``-th row of the
``Atoms`` section sorted by atom ID, edge ``b`` the ``b``-th bond by bond ID (lmpnet's own
files: atom ``i + 1``, bond ``b + 1``).

The ``Atoms`` columns come from ``atom_style`` (MDAnalysis's words: ``id``, ``resid``
(molecule), ``type``, ``x``, ``y``, ``z``, other names for columns not read), else from the
section's ``# style`` comment (:data:`ATOM_STYLES`, as ``write_data`` writes it), else from the
number of columns as MDAnalysis guesses (6: ``bond``/``molecular``, 7: ``full``). Three more
integer columns are the image flags.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lmpnet.assembly import minimum_images, warn_at_caller
from lmpnet.errors import NetworkError
from lmpnet.readers.reading import assemble
from lmpnet.springs import Springs

__all__ = ["ATOM_STYLES", "DataFile", "parse_data_file", "read_data_file", "read_index_group"]

_MOLECULAR = "id resid type x y z"
ATOM_STYLES = {
    "atomic": "id type x y z",
    "bond": _MOLECULAR,
    "angle": _MOLECULAR,
    "molecular": _MOLECULAR,
    "full": "id resid type q x y z",
    "charge": "id type q x y z",
    "sphere": "id type diameter density x y z",
    "bpm/sphere": "id resid type diameter density x y z",
    "peri": "id type volume density x y z",
    "dipole": "id type q x y z mux muy muz",
}
"""The ``Atoms`` columns of LAMMPS atom styles, in MDAnalysis's words."""

_GUESS = {6: _MOLECULAR, 9: _MOLECULAR, 7: ATOM_STYLES["full"], 10: ATOM_STYLES["full"]}


def _comments(path: Path) -> dict[str, str]:
    """The ``# comment`` after the ``Atoms`` and ``Bond Coeffs`` headers (up to ``Atoms``)."""
    found = {}
    with open(path) as f:
        for line in f:
            head, _, comment = line.partition("#")
            head = head.strip()
            if head in ("Atoms", "Bond Coeffs"):
                found[head] = comment.strip()
            if head == "Atoms":
                break
    return found


def _line(path: Path, section: str, row: int) -> int:
    """The 1-based line number of row ``row`` (0-based, blank and comment lines skipped) of
    ``section`` (only computed for an error message)."""
    with open(path) as f:
        inside, count = False, -1
        for number, line in enumerate(f, start=1):
            text = line.partition("#")[0].strip()
            if not text:
                continue
            if not inside:
                inside = text == section
                continue
            count += 1
            if count == row:
                return number
    return -1


def _table(path: Path, section: str, rows: list[str], columns: list[int], dtype, names):
    """``(R, C)`` columns of a section's rows; a bad row is an error naming its line."""
    try:
        return np.loadtxt(rows, usecols=columns, dtype=dtype, ndmin=2)
    except (ValueError, IndexError):
        pass
    width = max(columns) + 1
    for r, row in enumerate(rows):
        fields = row.split()
        if len(fields) < width:
            raise NetworkError(f"{path}, line {_line(path, section, r)} ({section}): {row!r} has "
                               f"{len(fields)} column(s); expected at least {width}")  # fmt: skip
        for c, name in zip(columns, names, strict=True):
            try:
                dtype(fields[c])
            except ValueError:
                raise NetworkError(
                    f"{path}, line {_line(path, section, r)} ({section}), field {name}: "
                    f"{fields[c]!r} is not {'an integer' if dtype is np.int64 else 'a number'}"
                ) from None
    raise NetworkError(f"{path}: section {section} cannot be read")  # pragma: no cover


def _style(path: Path, atom_style: str | None, comment: str | None, n_columns: int):
    """The Atoms columns (MDAnalysis words) and whether three image-flag columns follow."""
    if atom_style is not None:
        words = atom_style.split()
    elif comment:
        name = comment.split()[0]
        if name not in ATOM_STYLES:
            raise NetworkError(f"{path}: 'Atoms # {comment}': atom style {name!r} is not one "
                               f"lmpnet knows ({', '.join(ATOM_STYLES)}); pass atom_style, e.g. "
                               f"{_MOLECULAR!r}")  # fmt: skip
        words = ATOM_STYLES[name].split()
    elif n_columns in _GUESS:
        words = _GUESS[n_columns].split()
    else:
        raise NetworkError(f"{path}: the Atoms section has {n_columns} columns and no '# style' "
                           "comment; pass atom_style (MDAnalysis's words, e.g. "
                           f"{_MOLECULAR!r})")  # fmt: skip
    missing = [w for w in ("id", "type", "x", "y", "z") if w not in words]
    if missing:
        raise NetworkError(f"atom_style = {' '.join(words)!r} lacks {', '.join(missing)}")
    if n_columns not in (len(words), len(words) + 3):
        raise NetworkError(f"{path}: the Atoms section has {n_columns} columns; atom style "
                           f"{' '.join(words)!r} has {len(words)} (+3 image flags)")  # fmt: skip
    return words, n_columns == len(words) + 3


def read_index_group(path: str | Path, name: str) -> np.ndarray:
    """The atom IDs of group ``name`` in an index file LAMMPS wrote with ``group2ndx``
    (Gromacs ``.ndx``: ``[ name ]`` lines, then the IDs)."""
    path = Path(path)
    if not path.is_file():
        raise NetworkError(f"{path}: no such index file (LAMMPS writes it: group2ndx FILE GROUP)")
    groups: dict[str, list[int]] = {}
    current = None
    with open(path) as f:
        for number, line in enumerate(f, start=1):
            text = line.strip()
            if text.startswith("[") and text.endswith("]"):
                current = groups.setdefault(text[1:-1].strip(), [])
            elif text:
                if current is None:
                    raise NetworkError(f"{path}, line {number}: IDs before any '[ group ]' line")
                try:
                    current.extend(int(t) for t in text.split())
                except ValueError:
                    raise NetworkError(f"{path}, line {number}: {text!r} is not atom IDs") from None
    if name not in groups:
        raise NetworkError(f"{path}: no group {name!r} (groups: {', '.join(groups) or 'none'})")
    return np.array(groups[name], dtype=np.int64)


def _coefficients(path, sections, comments, bond_coeffs, types: np.ndarray, k: float):
    """``(k, rest_length)`` per bond from harmonic coefficients, or ``(k, 0)`` without any."""
    names, values = np.empty(0, dtype=str), np.empty((0, 2))
    style = comments.get("Bond Coeffs", "").split()
    harmonic = style[:1] == ["harmonic"]
    if "Bond Coeffs" in sections and bond_coeffs != "ignore" and not harmonic:
        if not isinstance(bond_coeffs, Mapping):  # given: they replace the other style's
            said = f"'Bond Coeffs # {' '.join(style)}'" if style else "'Bond Coeffs' (no style)"
            raise NetworkError(f"{path}: {said}: lmpnet reads bond_style harmonic coefficients "
                               "(K r0) only; pass bond_coeffs={type: (K, r0)}, or "
                               "bond_coeffs='ignore' for k on every bond")  # fmt: skip
    elif "Bond Coeffs" in sections and bond_coeffs != "ignore":
        rows = sections["Bond Coeffs"]
        names = np.loadtxt(rows, usecols=[0], dtype=str, ndmin=1)
        values = _table(path, "Bond Coeffs", rows, [1, 2], float, ["K", "r0"])
    if isinstance(bond_coeffs, Mapping):  # the deck's coefficients win over the file's
        given = np.array([str(t) for t in bond_coeffs], dtype=str)
        names = np.concatenate([given, names])
        values = np.concatenate([np.array([tuple(map(float, c)) for c in bond_coeffs.values()],
                                          dtype=float).reshape(-1, 2), values])  # fmt: skip
    elif bond_coeffs not in (None, "ignore"):
        raise NetworkError(f"bond_coeffs = {bond_coeffs!r}; expected {{type: (K, r0)}} or 'ignore'")
    if not len(names):
        return k, 0.0
    names, first = np.unique(names, return_index=True)  # the first of a repeated type wins
    c2, lt = Springs.from_lammps_harmonic(values[first])
    where = np.minimum(np.searchsorted(names, types), len(names) - 1)
    missing = names[where] != types
    if missing.any():
        raise NetworkError(f"{path}: bond type(s) {', '.join(sorted(set(types[missing])))} have "
                           "no harmonic coefficients (Bond Coeffs or bond_coeffs)")  # fmt: skip
    bad = ~(np.isfinite(c2) & (c2 > 0)) | ~(np.isfinite(lt) & (lt >= 0))
    if bad.any():
        t = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"{path}: bond type {names[t]}: harmonic coefficients (K, r0) = "
                           f"{tuple(values[first][t].tolist())}; expected K > 0 and r0 >= 0")
    return c2[where], lt[where]


@dataclass(frozen=True, eq=False)
class DataFile:
    """The atoms and bonds of a LAMMPS data file as :func:`parse_data_file` read them.

    Attributes:
        path: the file.
        header: the header's keywords (``"xlo xhi"``, ``"xy xz yz"``...) -> their text.
        sections: section name -> its rows (text), as MDAnalysis splits them.
        comments: the ``# comment`` after the ``Atoms`` and ``Bond Coeffs`` headers.
        ids: ``(N,)`` the atom IDs, ascending (node ``i`` is atom ``ids[i]``).
        positions: ``(N, dim)`` float64, rows in ``ids`` order.
        types: ``(N,)`` the atom types as text.
        image_flags: ``(N, 3)`` int, or None when the ``Atoms`` rows have none.
        bond_ids: ``(E,)`` the bond IDs, ascending (edge ``b`` is bond ``bond_ids[b]``).
        bond_types: ``(E,)`` the bond types as text.
        edges: ``(E, 2)`` node rows of each bond, as the file orients it (``atom1 -> atom2``).
    """

    path: Path
    header: dict
    sections: dict
    comments: dict
    ids: np.ndarray
    positions: np.ndarray
    types: np.ndarray
    image_flags: np.ndarray | None
    bond_ids: np.ndarray
    bond_types: np.ndarray
    edges: np.ndarray

    @property
    def dim(self) -> int:
        return self.positions.shape[1]


def parse_data_file(path: str | Path, *, atom_style: str | None = None, dim: int | None = None):
    """The :class:`DataFile` of a LAMMPS data file with ``Atoms`` and ``Bonds`` sections.

    Args:
        path: the file.
        atom_style: the ``Atoms`` columns in MDAnalysis's words (module docstring), or None.
        dim: 2 or 3; default 2 when every atom has the same z.

    Raises:
        NetworkError: naming the file, the line and the field: not a data file, a missing
            section, a bad value, a repeated atom ID, a bond to an unknown atom, a bond from an
            atom to itself, two bonds joining the same atoms.
    """
    from MDAnalysis.topology.LAMMPSParser import DATAParser

    path = Path(path)
    try:
        header, sections = DATAParser(str(path)).grab_datafile()
    except (IndexError, ValueError, UnicodeDecodeError) as error:
        raise NetworkError(f"{path}: not a LAMMPS data file ({error!r})") from error
    for name in ("Atoms", "Bonds"):
        if not sections.get(name):
            raise NetworkError(f"{path}: no {name} section (a network needs atoms and bonds)")
    comments = _comments(path)
    ids, positions, types, flags, order = _atoms(path, sections["Atoms"], atom_style,
                                                 comments.get("Atoms"))  # fmt: skip
    positions = positions[:, : _dimension(path, positions[:, 2], order, dim)]
    bond_ids, bond_types, edges = _bonds(path, sections["Bonds"], ids)
    return DataFile(path, header, sections, comments, ids, positions, types, flags, bond_ids,
                    bond_types, edges)  # fmt: skip


def _atoms(path: Path, rows: list[str], atom_style: str | None, comment: str | None):
    """``(ids, positions (N, 3), types, image flags or None, order)`` of the ``Atoms`` rows,
    sorted by atom ID (``order``: the file's row of each)."""
    words, flagged = _style(path, atom_style, comment, len(rows[0].split()))
    columns = [words.index(w) for w in ("id", "x", "y", "z")]
    atoms = _table(path, "Atoms", rows, columns, float, ["id", "x", "y", "z"])
    ids = atoms[:, 0].astype(np.int64)
    order = np.argsort(ids, kind="stable")
    ids, atoms = ids[order], atoms[order]
    repeated = np.flatnonzero(ids[1:] == ids[:-1])
    if len(repeated):
        twice = np.flatnonzero(atoms[:, 0].astype(np.int64) == ids[repeated[0]])
        raise NetworkError(f"{path}, line {_line(path, 'Atoms', int(order[twice[1]]))} (Atoms): "
                           f"atom ID {ids[repeated[0]]} repeats")  # fmt: skip
    types = np.loadtxt(rows, usecols=[words.index("type")], dtype=str, ndmin=1)[order]
    flags = None
    if flagged:
        n = len(words)
        flags = _table(path, "Atoms", rows, [n, n + 1, n + 2], np.int64, ["ix", "iy", "iz"])
        flags = flags[order]
    return ids, atoms[:, 1:], types, flags, order


def _dimension(path: Path, z: np.ndarray, order: np.ndarray, dim: int | None) -> int:
    """``dim`` (default 2 when every atom has the same ``z``), checked against ``z``."""
    if dim is None:
        dim = 2 if np.all(z == z[0]) else 3
    if dim not in (2, 3):
        raise NetworkError(f"dim = {dim!r}; expected 2 or 3")
    if dim == 2 and not np.all(z == z[0]):
        i = int(np.flatnonzero(z != z[0])[0])
        raise NetworkError(f"{path}, line {_line(path, 'Atoms', int(order[i]))} (Atoms), field "
                           f"z: {float(z[i])!r} differs from the first atom's {float(z[0])!r}; "
                           "a 2D network has one z (read it with dim=3)")  # fmt: skip
    return dim


def _bonds(path: Path, rows: list[str], ids: np.ndarray):
    """``(bond IDs, bond types, edges (E, 2) node rows)`` of the ``Bonds`` rows by bond ID."""
    bonds = _table(path, "Bonds", rows, [0, 2, 3], np.int64, ["bond-ID", "atom1", "atom2"])
    order = np.argsort(bonds[:, 0], kind="stable")
    bonds = bonds[order]
    bond_types = np.loadtxt(rows, usecols=[1], dtype=str, ndmin=1)[order]
    pairs = bonds[:, 1:]
    where = np.searchsorted(ids, pairs)
    known = (where < len(ids)) & (ids[np.minimum(where, len(ids) - 1)] == pairs)
    if not known.all():
        b = int(np.flatnonzero(~known.all(axis=1))[0])
        raise NetworkError(f"{path}, line {_line(path, 'Bonds', int(order[b]))} (Bonds): "
                           f"bond {bonds[b, 0]} joins atom(s) {pairs[b].tolist()}, not all in the "
                           "Atoms section")  # fmt: skip
    loops = pairs[:, 0] == pairs[:, 1]
    if loops.any():
        b = int(np.flatnonzero(loops)[0])
        raise NetworkError(f"{path}, line {_line(path, 'Bonds', int(order[b]))} (Bonds): "
                           f"bond {bonds[b, 0]} joins atom {pairs[b, 0]} to itself")  # fmt: skip
    key = np.sort(where, axis=1)
    key = key[:, 0] * len(ids) + key[:, 1]
    _, first, counts = np.unique(key, return_index=True, return_counts=True)
    if (counts > 1).any():
        twice = np.flatnonzero(key == key[first[counts > 1][0]])[:2]
        lines = [_line(path, "Bonds", int(order[b])) for b in twice]
        raise NetworkError(f"{path}, lines {lines[0]} and {lines[1]} (Bonds): bonds "
                           f"{bonds[twice[0], 0]} and {bonds[twice[1], 0]} both join atoms "
                           f"{sorted(pairs[twice[0]].tolist())} ({int((counts > 1).sum())} "
                           "repeated pair(s)); two springs in parallel are one: merge them")
    return bonds[:, 0], bond_types, where


def _box(data: DataFile) -> tuple[dict, float]:
    """The header's box ``{axis: [lo, hi]}`` and its ``xy`` tilt (0 without one)."""
    box = {}
    for key, axis in (("xlo xhi", "x"), ("ylo yhi", "y"), ("zlo zhi", "z")):
        if key in data.header:
            box[axis] = [float(v) for v in data.header[key].split()]
    tilt = float(data.header["xy xz yz"].split()[0]) if "xy xz yz" in data.header else 0.0
    return box, tilt


def _group(rule, data: DataFile) -> np.ndarray:
    """``(N,)`` bool: the atoms of the group of a ``group`` boundary rule."""
    group = read_index_group(rule.index_file, rule.values[0])
    stray = np.setdiff1d(group, data.ids)
    if len(stray):
        raise NetworkError(f"{rule.index_file}: group {rule.values[0]!r} has atom ID "
                           f"{stray[0]}, which {data.path} does not")  # fmt: skip
    members = np.isin(data.ids, group)
    if not members.any():
        raise NetworkError(f"{rule.index_file}: group {rule.values[0]!r} is empty")
    return members


def read_data_file(path: Path, rule, options: dict, *, cell, k, bond_coeffs, atom_style, dim):
    """:func:`lmpnet.readers.read` of a LAMMPS data file (module docstring)."""
    data = parse_data_file(path, atom_style=atom_style, dim=dim)
    stiffness, rest = _coefficients(path, data.sections, data.comments, bond_coeffs,
                                    data.bond_types, k)  # fmt: skip
    box, tilt = _box(data)
    axes = "xyz"[: data.dim]
    missing = [a for a in axes if a not in box]
    if missing:
        raise NetworkError(f"{path}: the header lacks '{missing[0]}lo {missing[0]}hi'")
    box_cell = tuple(box[a][0] for a in axes) + tuple(box[a][1] for a in axes)
    if cell is None:
        cell = box_cell
    elif isinstance(cell, str) and cell == "bounds":
        cell = None
    attributes = {"types": data.types}
    if rule.rule == "group":
        attributes["group"] = _group(rule, data)
    if rule.rule != "periodic" and data.dim == 2 and len(box) >= 2:
        _warn_if_periodic(path, data.positions, data.edges, box_cell, tilt)
    return assemble(
        data.positions, data.edges, cell=cell, tilt=tilt, k=stiffness, rest_length=rest,
        node_ids=data.ids, edge_ids=data.bond_ids, attributes=attributes,
        image_flags=data.image_flags, where=str(path), **options,
    )  # fmt: skip


def _warn_if_periodic(path, positions, edges, cell, tilt) -> None:
    """Warn when bonds look like they cross a periodic box (they would be long when held)."""
    images = minimum_images(positions, edges, cell, tilt)
    crossing = int(np.any(images != 0, axis=1).sum())
    if crossing:
        warn_at_caller(f"{path}: {crossing} bond(s) are shorter across the box's sides than "
                       "inside it: was this a periodic box? Read it with "
                       "boundary=Boundary.periodic() to join them across")  # fmt: skip
