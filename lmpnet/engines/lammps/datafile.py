"""LAMMPS data files of spring networks, and the bond types they use.

Layout (``atom_style bond``, 2D, full ``%.17g`` precision)::

    Atoms # bond        atom-ID molecule-ID atom-type x y z     (node i -> atom i+1)
    Bonds               bond-ID bond-type atom1 atom2           (edge b -> bond b+1)
    Bond Coeffs # STYLE type coefficients...                    (harmonic and class2 only)

With angles (bending, :mod:`lmpnet.bending`), and only then, the file is ``atom_style angle``
(same Atoms columns) and adds::

    Angle Coeffs # harmonic   type K theta0_degrees                  (K = kb/2)
    Angles                    angle-ID angle-type atom1 atom2 atom3  (angle a -> a+1; atom2 = c)

with one angle type per distinct ``(K, theta0)`` (:func:`angle_types`), numbered by first use.

Atom type 1 is an interior node, type 2 a held (boundary) node. Bond types are the distinct
coefficient rows of :meth:`lmpnet.springs.Springs.lammps_coefficients`, or, with
``stiffness_bins``, log-spaced bins of the stiffness (see :func:`bond_types`). Types are numbered
in the order the edges first use them (deterministic): with one type per bond, bond ``b`` then
reads the coefficients of type ``b + 1``, and the force loop walks the coefficient arrays in
order instead of at random (measured: 3x faster bond forces at 3e5 bonds).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lmpnet.bending import Bending
from lmpnet.errors import NetworkError, ParameterError
from lmpnet.network import Network
from lmpnet.springs import Springs

__all__ = [
    "BondTypes", "angle_types", "bond_types", "check_closest_images", "periodic_box", "read_data",
    "write_data",
]  # fmt: skip

INTERIOR_TYPE, HELD_TYPE = 1, 2

ROWS_PER_CHUNK = 2048
"""Rows formatted by one ``%`` in :func:`_rows`: the format string and its arguments stay small
(at 3e5 bonds, one ``%`` over the whole section is 1.25x slower, measured)."""


@dataclass(frozen=True, eq=False)
class BondTypes:
    """Bond types of a network under one LAMMPS bond style.

    Attributes:
        style: ``"harmonic"``, ``"class2"`` or ``"table"``.
        of_edge: ``(E,)`` int, the 1-based bond type of each edge.
        c2, c4, lt: ``(T,)`` the spring coefficients of each type (springs.py convention).
        max_relative_error: largest relative change of ``c2`` or ``c4`` that binning made (0 when
            every edge has its exact coefficients).
    """

    style: str
    of_edge: np.ndarray
    c2: np.ndarray
    c4: np.ndarray
    lt: np.ndarray
    max_relative_error: float = 0.0

    @property
    def n_types(self) -> int:
        return len(self.c2)

    def springs(self, network: Network) -> Springs:
        """The springs LAMMPS actually simulates: each edge with its type's coefficients."""
        t = self.of_edge - 1
        law = "quartic" if np.any(self.c4) else "harmonic"
        return Springs(
            law, network.edges, network.n_nodes, self.c2[t], self.c4[t], self.lt[t],
            Bending.of(network), network.shifts,
        )  # fmt: skip

    def coefficients(self) -> np.ndarray:
        """``(T, n)`` the ``bond_coeff`` values of each type (harmonic and class2)."""
        typed = Springs(
            law="quartic" if np.any(self.c4) else "harmonic",
            edges=np.zeros((self.n_types, 2), dtype=int),
            n_nodes=0,
            c2=self.c2,
            c4=self.c4,
            lt=self.lt,
        )
        return typed.lammps_coefficients(self.style)


def bond_types(springs: Springs, style: str, stiffness_bins: int | None = None) -> BondTypes:
    """Group the edges into LAMMPS bond types.

    Without binning every distinct ``(c2, c4, lt)`` is a type: exact. With ``stiffness_bins=M``,
    ``log c2`` and ``log c4`` are each cut into ``M`` equal bins over their range (edges with
    different rest lengths never share a type) and every occupied bin becomes one type with the
    geometric-mean coefficients of its members. The relative coefficient error is then at most
    ``(c_max / c_min)**(1/M) - 1`` (reported as ``max_relative_error``, measured).
    """
    if style not in ("harmonic", "class2", "table"):
        raise ParameterError(f"bond_style = {style!r}; expected 'harmonic', 'class2' or 'table'")
    values = np.column_stack([springs.c2, springs.c4, springs.lt])
    if stiffness_bins is None:
        if _one_per_edge(values):  # first use is edge order: type b + 1 is edge b's row
            return BondTypes(style, np.arange(1, len(values) + 1), *values.T.copy())
        rows, of_edge = _unique_rows(values)
        of_edge, order = _first_use(of_edge.ravel(), len(rows))
        rows = rows[order]
        return BondTypes(style, of_edge + 1, rows[:, 0], rows[:, 1], rows[:, 2])
    if isinstance(stiffness_bins, bool) or not isinstance(stiffness_bins, (int, np.integer)):
        raise ParameterError(f"stiffness_bins = {stiffness_bins!r}; expected an integer >= 1")
    if stiffness_bins < 1:
        raise ParameterError(f"stiffness_bins = {stiffness_bins!r}; expected an integer >= 1")
    keys = [np.unique(springs.lt, return_inverse=True)[1].ravel()]
    for c in (springs.c2, springs.c4):
        if np.any(c > 0):
            logc = np.log(c)
            lo, hi = logc.min(), logc.max()
            width = (hi - lo) / stiffness_bins if hi > lo else 1.0
            keys.append(np.minimum(((logc - lo) / width).astype(np.int64), stiffness_bins - 1))
    _, of_edge = np.unique(np.column_stack(keys), axis=0, return_inverse=True)
    of_edge, _ = _first_use(of_edge.ravel(), of_edge.max() + 1)
    n_types = of_edge.max() + 1
    count = np.bincount(of_edge, minlength=n_types)

    def geometric_mean(c):
        if not np.any(c > 0):
            return np.zeros(n_types)
        return np.exp(np.bincount(of_edge, weights=np.log(c), minlength=n_types) / count)

    c2, c4 = geometric_mean(springs.c2), geometric_mean(springs.c4)
    lt = np.zeros(n_types)
    lt[of_edge] = springs.lt
    errors = [np.abs(c[of_edge] / orig - 1) for c, orig in ((c2, springs.c2), (c4, springs.c4))
              if np.any(orig > 0)]  # fmt: skip
    return BondTypes(
        style, of_edge + 1, c2, c4, lt, max_relative_error=float(max(e.max() for e in errors))
    )


def _one_per_edge(values: np.ndarray) -> bool:
    """Whether every row of ``values (E, 3)`` is distinct, decided by one column that varies
    while the others are constant (the usual case: every spring its own ``c2``); False when
    that shortcut does not apply (then :func:`_unique_rows` decides)."""
    if len(values) < 2:
        return False
    constant = np.all(values == values[:1], axis=0)
    if constant.sum() != values.shape[1] - 1:
        return False
    return len(np.unique(values[:, int(np.argmin(constant))])) == len(values)


def _unique_rows(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(values, axis=0, return_inverse=True)``, by a 1D ``unique`` of the one column
    that varies when the others are constant (the usual case: only ``c2``; 1.7x faster)."""
    constant = np.all(values == values[:1], axis=0)
    if len(values) and constant.sum() >= values.shape[1] - 1:
        column = int(np.argmin(constant)) if not constant.all() else 0
        keys, of_edge = np.unique(values[:, column], return_inverse=True)
        rows = np.repeat(values[:1], len(keys), axis=0)
        rows[:, column] = keys
        return rows, of_edge
    return np.unique(values, axis=0, return_inverse=True)


def angle_types(bending: Bending) -> tuple[np.ndarray, np.ndarray]:
    """``of_angle (A,)`` 1-based angle types and ``coeffs (T, 2)`` (``angle_coeff`` values of
    :meth:`lmpnet.bending.Bending.lammps_coefficients`): one type per distinct row, exact,
    numbered in the order the angles first use them."""
    values = bending.lammps_coefficients()
    rows, of_angle = np.unique(values, axis=0, return_inverse=True)
    of_angle, order = _first_use(of_angle.ravel(), len(rows))
    return of_angle + 1, rows[order]


def _first_use(of_edge: np.ndarray, n_types: int) -> tuple[np.ndarray, np.ndarray]:
    """Renumber types ``(E,)`` by the first edge that uses each; return it and ``order``.

    ``order[new] = old``: the coefficient rows of the old numbering, reordered, are the new ones.
    """
    first = np.full(n_types, len(of_edge), dtype=np.int64)
    np.minimum.at(first, of_edge, np.arange(len(of_edge)))
    order = np.argsort(first, kind="stable")
    new = np.empty(n_types, dtype=np.int64)
    new[order] = np.arange(n_types)
    return new[of_edge], order


def _rows(array: np.ndarray, specs: list[str]) -> Iterator[str]:
    """The text of the rows of a 2D array, column ``j`` with the ``%`` format ``specs[j]``, as
    chunks of :data:`ROWS_PER_CHUNK` rows, one ``%`` per chunk (no loop per row), for
    ``writelines``: a section is never held whole as text (at 1e6 nodes the Bonds section is
    ~90 MB of text). A column of exact zeros is written as the literal ``0`` (the same number,
    parsed the same way, without a float conversion per row: e.g. zero rest lengths and ``z``).
    """
    zero = ~np.any(array != 0, axis=0)
    line = " ".join("0" if z else spec for spec, z in zip(specs, zero, strict=True)) + "\n"
    kept = ~zero
    for s in range(0, len(array), ROWS_PER_CHUNK):
        part = array[s : s + ROWS_PER_CHUNK][:, kept]
        yield (line * len(part)) % tuple(part.ravel().tolist())


def periodic_box(network: Network) -> np.ndarray:
    """``(2, 2)`` the cell vectors of a periodic network as LAMMPS gets them: the tilt reduced
    into ``[-Lx/2, Lx/2]`` by whole cells, rows ``a = (Lx, 0)`` and ``b' = (tilt', Ly)``.

    The same lattice of images, in the box shape LAMMPS documents (its neighbour bins grow with
    the skew; the 2025 wheel also ran 1.5 Lx unreduced, measured)."""
    box = network.box.copy()
    box[1, 0] -= np.rint(box[1, 0] / box[0, 0]) * box[0, 0]
    return box


def check_closest_images(network: Network, positions: np.ndarray) -> None:
    """Refuse a periodic state with a spring as long as half the cell's shortest lattice vector.

    LAMMPS computes each bond between the closest images of its atoms; that is the spring's own
    image (``images``) only while ``|d| < lambda_1 / 2``, with ``lambda_1`` the shortest
    non-zero cell vector ``i a + j b'`` (searched over ``|i|, |j| <= 2`` of the reduced box).
    """
    box = periodic_box(network)
    steps = [(i, j) for i in range(-2, 3) for j in range(-2, 3) if (i, j) != (0, 0)]
    shortest = min(float(np.linalg.norm(i * box[0] + j * box[1])) for i, j in steps)
    lengths = network.lengths(positions)
    b = int(np.argmax(lengths))
    if lengths[b] >= 0.5 * shortest:
        raise NetworkError(
            f"edge {b} {network.edges[b].tolist()} is {lengths[b]:.6g} long, at least half the "
            f"periodic cell's shortest vector ({shortest:.6g}): LAMMPS would join the nearer "
            "image of its nodes instead; use a larger cell"
        )


def _box_lines(network: Network, x: np.ndarray) -> list[str]:
    """The data file's box: the periodic cell with its tilt, or the bounding box of ``x``
    padded by one length unit (shrink-wrapped in the deck)."""
    if network.periodic:
        lo, hi = np.array(network.cell[:2]), np.array(network.cell[2:])
        return [f"{lo[0]:.17g} {hi[0]:.17g} xlo xhi", f"{lo[1]:.17g} {hi[1]:.17g} ylo yhi",
                "-0.5 0.5 zlo zhi", f"{periodic_box(network)[1, 0]:.17g} 0 0 xy xz yz"]  # fmt: skip
    lo, hi = x.min(axis=0) - 1.0, x.max(axis=0) + 1.0
    return [f"{lo[0]:.17g} {hi[0]:.17g} xlo xhi", f"{lo[1]:.17g} {hi[1]:.17g} ylo yhi",
            f"{lo[2]:.17g} {hi[2]:.17g} zlo zhi" if network.dim == 3
            else "-0.5 0.5 zlo zhi"]  # fmt: skip


def _header(network: Network, types, title: str, box, bending, n_angle_types: int) -> list[str]:
    """The data file's header: counts, types, box and masses."""
    return [
        f"# {title} (lmpnet: kind {network.kind}, seed {network.seed})",
        "",
        f"{network.n_nodes} atoms",
        f"{network.n_edges} bonds",
        *([] if bending is None else [f"{bending.n_angles} angles"]),
        "2 atom types",
        f"{types.n_types} bond types",
        *([] if bending is None else [f"{n_angle_types} angle types"]),
        "",
        *box,
        "",
        "Masses",
        "",
        f"{INTERIOR_TYPE} 1",
        f"{HELD_TYPE} 1",
        "",
    ]


def write_data(
    path: str | Path,
    network: Network,
    positions: np.ndarray,
    types: BondTypes,
    title: str = "lmpnet network",
) -> Path:
    """Write the LAMMPS data file of ``network`` at ``positions`` with bond ``types``.

    The box is the bounding box of ``positions`` padded by one length unit; the input deck uses
    shrink-wrapped ``s s p`` boundaries (3D: ``s s s``), so LAMMPS resets it and no atom can
    leave it. A periodic network's box is its cell with its tilt (:func:`periodic_box`; LAMMPS
    wraps the atoms into it and computes each bond between the closest images).
    ``Bond Coeffs`` are written for the harmonic and class2 styles (``bond_style`` must then come
    before ``read_data`` in the deck); table coefficients go in the deck. A network with angles
    adds ``Angle Coeffs`` and ``Angles`` (module docstring; ``angle_style harmonic`` before
    ``read_data``); without angles the file is exactly the ``atom_style bond`` one.
    """
    path = Path(path)
    bending = Bending.of(network)
    x = network.check_positions(positions)
    n, e = network.n_nodes, network.n_edges
    box = _box_lines(network, x)
    of_angle, angle_coeffs = angle_types(bending) if bending is not None else (None, ())
    header = _header(network, types, title, box, bending, len(angle_coeffs))
    with open(path, "w") as out:
        out.write("\n".join(header))
        if types.style != "table":
            coeffs = types.coefficients()
            table = np.column_stack([np.arange(1, types.n_types + 1), coeffs])
            out.write(f"\nBond Coeffs # {types.style}\n\n")
            out.writelines(_rows(table, ["%d"] + ["%.17g"] * coeffs.shape[1]))
        if bending is not None:
            table = np.column_stack([np.arange(1, len(angle_coeffs) + 1), angle_coeffs])
            out.write("\nAngle Coeffs # harmonic\n\n")
            out.writelines(_rows(table, ["%d", "%.17g", "%.17g"]))
        out.write(f"\nAtoms # {'bond' if bending is None else 'angle'}\n\n")
        atom_type = np.where(network.boundary, HELD_TYPE, INTERIOR_TYPE)
        atoms = np.column_stack([np.arange(1, n + 1), np.ones(n, dtype=np.int64), atom_type])
        z = () if network.dim == 3 else (np.zeros(n),)  # 2D: z = 0
        atom_rows = np.column_stack([atoms.astype(np.int64).astype(float), x, *z])
        out.writelines(_rows(atom_rows, ["%d", "%d", "%d", "%.17g", "%.17g", "%.17g"]))
        out.write("\nBonds\n\n")
        bonds = np.column_stack([np.arange(1, e + 1), types.of_edge, network.edges + 1])
        out.writelines(_rows(bonds, ["%d"] * 4))
        if bending is not None:
            ids = np.arange(1, bending.n_angles + 1)
            angles = np.column_stack([ids, of_angle, bending.angles + 1])
            out.write("\nAngles\n\n")
            out.writelines(_rows(angles, ["%d"] * 5))
    return path


def read_data(path: str | Path) -> dict:
    """Read a data file written by :func:`write_data` back into arrays.

    Returns a dict with ``positions (N, d)`` (``d = 2`` when every z is 0), ``boundary (N,)``,
    ``edges (E, 2)`` (0-based, in
    bond-ID order), ``bond_type (E,)`` and ``bond_coeffs (T, n)`` (empty for table styles);
    with angles also ``angles (A, 3)`` (0-based ``i, c, j``, in angle-ID order), ``angle_type
    (A,)`` and ``angle_coeffs (T, 2)`` (``K, theta0`` in degrees).
    """
    sections: dict[str, list[str]] = {}
    current = None
    with open(path) as f:
        for raw in f:
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            if line in ("Masses", "Atoms", "Bonds", "Bond Coeffs", "Angles", "Angle Coeffs"):
                current = line
                sections[current] = []
            elif current is not None:
                sections[current].append(line)
    atoms = np.loadtxt(sections["Atoms"], ndmin=2)
    atoms = atoms[np.argsort(atoms[:, 0])]
    bonds = np.loadtxt(sections["Bonds"], dtype=np.int64, ndmin=2)
    bonds = bonds[np.argsort(bonds[:, 0])]
    coeffs = np.empty((0, 0))
    if "Bond Coeffs" in sections:  # table styles keep their coefficients in the deck
        coeffs = np.loadtxt(sections["Bond Coeffs"], ndmin=2)
        coeffs = coeffs[np.argsort(coeffs[:, 0])][:, 1:]
    out = {
        "positions": atoms[:, 3:5] if np.all(atoms[:, 5] == 0) else atoms[:, 3:6],
        "boundary": atoms[:, 2].astype(int) == HELD_TYPE,
        "edges": bonds[:, 2:4] - 1,
        "bond_type": bonds[:, 1],
        "bond_coeffs": coeffs,
    }
    if "Angles" in sections:
        angles = np.loadtxt(sections["Angles"], dtype=np.int64, ndmin=2)
        angles = angles[np.argsort(angles[:, 0])]
        angle_coeffs = np.loadtxt(sections["Angle Coeffs"], ndmin=2)
        angle_coeffs = angle_coeffs[np.argsort(angle_coeffs[:, 0])][:, 1:]
        out.update(angles=angles[:, 2:5] - 1, angle_type=angles[:, 1], angle_coeffs=angle_coeffs)
    return out
