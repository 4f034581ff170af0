"""LAMMPS data files of any atom style with bonds, read into a network (:func:`lmpnet.read`).

The file is split into its header and sections by MDAnalysis (``DATAParser.grab_datafile``);
the columns are then read here as float64 text, for the reasons
:mod:`lmpnet.analysis.lammps_io` measured (MDAnalysis keeps float32 coordinates and sorts the
bonds, losing their IDs, types and order). Node ``i`` is the atom of the ``i``-th row of the
``Atoms`` section sorted by atom ID, edge ``b`` the ``b``-th bond by bond ID (lmpnet's own
files: atom ``i + 1``, bond ``b + 1``).

The ``Atoms`` columns come from ``atom_style`` (MDAnalysis's words: ``id``, ``resid``
(molecule), ``type``, ``x``, ``y``, ``z``, other names for columns not read), else from the
section's ``# style`` comment (:data:`ATOM_STYLES`, as ``write_data`` writes it), else from the
number of columns as MDAnalysis guesses (6: ``bond``/``molecular``, 7: ``full``). Three more
integer columns are the image flags.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from lmpnet.assembly import minimum_images
from lmpnet.errors import NetworkError
from lmpnet.readers.reading import assemble
from lmpnet.springs import Springs

__all__ = ["ATOM_STYLES", "read_data_file", "read_index_group"]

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


def read_data_file(path: Path, rule, options: dict, *, cell, k, bond_coeffs, atom_style, dim):
    """:func:`lmpnet.readers.read` of a LAMMPS data file (module docstring)."""
    from MDAnalysis.topology.LAMMPSParser import DATAParser

    try:
        header, sections = DATAParser(str(path)).grab_datafile()
    except (IndexError, ValueError, UnicodeDecodeError) as error:
        raise NetworkError(f"{path}: not a LAMMPS data file ({error!r})") from error
    for name in ("Atoms", "Bonds"):
        if not sections.get(name):
            raise NetworkError(f"{path}: no {name} section (a network needs atoms and bonds)")
    comments = _comments(path)
    atom_rows = sections["Atoms"]
    words, flagged = _style(path, atom_style, comments.get("Atoms"), len(atom_rows[0].split()))
    columns = [words.index(w) for w in ("id", "x", "y", "z")]
    atoms = _table(path, "Atoms", atom_rows, columns, float, ["id", "x", "y", "z"])
    ids = atoms[:, 0].astype(np.int64)
    order = np.argsort(ids, kind="stable")
    ids, atoms = ids[order], atoms[order]
    repeated = np.flatnonzero(ids[1:] == ids[:-1])
    if len(repeated):
        rows = np.flatnonzero(atoms[:, 0].astype(np.int64) == ids[repeated[0]])
        raise NetworkError(f"{path}, line {_line(path, 'Atoms', int(order[rows[1]]))} (Atoms): "
                           f"atom ID {ids[repeated[0]]} repeats")  # fmt: skip
    types = np.loadtxt(atom_rows, usecols=[words.index("type")], dtype=str, ndmin=1)[order]
    flags = None
    if flagged:
        n = len(words)
        flags = _table(path, "Atoms", atom_rows, [n, n + 1, n + 2], np.int64, ["ix", "iy", "iz"])
        flags = flags[order]

    box = {}
    for key, names in (("xlo xhi", "x"), ("ylo yhi", "y"), ("zlo zhi", "z")):
        if key in header:
            box[names] = [float(v) for v in header[key].split()]
    tilt = [float(v) for v in header["xy xz yz"].split()] if "xy xz yz" in header else [0, 0, 0]
    z = atoms[:, 3]
    if dim is None:
        dim = 2 if np.all(z == z[0]) else 3
    if dim not in (2, 3):
        raise NetworkError(f"dim = {dim!r}; expected 2 or 3")
    if dim == 2 and not np.all(z == z[0]):
        i = int(np.flatnonzero(z != z[0])[0])
        raise NetworkError(f"{path}, line {_line(path, 'Atoms', int(order[i]))} (Atoms), field "
                           f"z: {float(z[i])!r} differs from the first atom's {float(z[0])!r}; "
                           "a 2D network has one z (read it with dim=3)")  # fmt: skip
    positions = atoms[:, 1 : 1 + dim]

    bond_rows = sections["Bonds"]
    bonds = _table(path, "Bonds", bond_rows, [0, 2, 3], np.int64, ["bond-ID", "atom1", "atom2"])
    bond_order = np.argsort(bonds[:, 0], kind="stable")
    bonds = bonds[bond_order]
    bond_types = np.loadtxt(bond_rows, usecols=[1], dtype=str, ndmin=1)[bond_order]
    pairs = bonds[:, 1:]
    where = np.searchsorted(ids, pairs)
    known = (where < len(ids)) & (ids[np.minimum(where, len(ids) - 1)] == pairs)
    if not known.all():
        b = int(np.flatnonzero(~known.all(axis=1))[0])
        raise NetworkError(f"{path}, line {_line(path, 'Bonds', int(bond_order[b]))} (Bonds): "
                           f"bond {bonds[b, 0]} joins atom(s) {pairs[b].tolist()}, not all in the "
                           "Atoms section")  # fmt: skip
    loops = pairs[:, 0] == pairs[:, 1]
    if loops.any():
        b = int(np.flatnonzero(loops)[0])
        raise NetworkError(f"{path}, line {_line(path, 'Bonds', int(bond_order[b]))} (Bonds): "
                           f"bond {bonds[b, 0]} joins atom {pairs[b, 0]} to itself")  # fmt: skip
    key = np.sort(where, axis=1)
    key = key[:, 0] * len(ids) + key[:, 1]
    _, first, counts = np.unique(key, return_index=True, return_counts=True)
    if (counts > 1).any():
        twice = np.flatnonzero(key == key[first[counts > 1][0]])[:2]
        lines = [_line(path, "Bonds", int(bond_order[b])) for b in twice]
        raise NetworkError(f"{path}, lines {lines[0]} and {lines[1]} (Bonds): bonds "
                           f"{bonds[twice[0], 0]} and {bonds[twice[1], 0]} both join atoms "
                           f"{sorted(pairs[twice[0]].tolist())} ({int((counts > 1).sum())} "
                           "repeated pair(s)); two springs in parallel are one: merge them")

    stiffness, rest = _coefficients(path, sections, comments, bond_coeffs, bond_types, k)
    axes = "xyz"[:dim]
    missing = [a for a in axes if a not in box]
    if missing:
        raise NetworkError(f"{path}: the header lacks '{missing[0]}lo {missing[0]}hi'")
    box_cell = tuple(box[a][0] for a in axes) + tuple(box[a][1] for a in axes)
    if cell is None:
        cell = box_cell
    elif isinstance(cell, str) and cell == "bounds":
        cell = None
    attributes = {"types": types}
    if rule.rule == "group":
        group = read_index_group(rule.index_file, rule.values[0])
        stray = np.setdiff1d(group, ids)
        if len(stray):
            raise NetworkError(f"{rule.index_file}: group {rule.values[0]!r} has atom ID "
                               f"{stray[0]}, which {path} does not")  # fmt: skip
        attributes["group"] = np.isin(ids, group)
        if not attributes["group"].any():
            raise NetworkError(f"{rule.index_file}: group {rule.values[0]!r} is empty")
    if rule.rule != "periodic" and dim == 2 and len(box) >= 2:
        _warn_if_periodic(path, positions, where, box_cell, tilt[0])
    return assemble(
        positions, where, cell=cell, tilt=tilt[0], k=stiffness, rest_length=rest,
        node_ids=ids, edge_ids=bonds[:, 0], attributes=attributes, image_flags=flags,
        where=str(path), **options,
    )  # fmt: skip


def _warn_if_periodic(path, positions, edges, cell, tilt) -> None:
    """Warn when bonds look like they cross a periodic box (they would be long when held)."""
    images = minimum_images(positions, edges, cell, tilt)
    crossing = int(np.any(images != 0, axis=1).sum())
    if crossing:
        warnings.warn(f"{path}: {crossing} bond(s) are shorter across the box's sides than "
                      "inside it: was this a periodic box? Read it with "
                      "boundary=Boundary.periodic() to join them across", stacklevel=4)  # fmt: skip

