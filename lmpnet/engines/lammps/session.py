"""One live LAMMPS instance per network: ``read_data`` once, every minimization in memory.

A :class:`Session` writes the network's data file (and tables) once, runs the set-up deck of
:func:`~lmpnet.engines.lammps.relax_deck.setup_deck` once, and then, for every minimization of
that network (a relaxation, its recovery attempts, each shear, each stress-strain step, each
loading increment), moves the atoms to the start in memory (``scatter_atoms``), runs the
``minimize`` blocks of the deck (:func:`~lmpnet.engines.lammps.relax_deck.minimize_blocks`) and
reads the result back without files: positions by ``gather_atoms`` (by atom ID, every rank),
per-bond rows by ``extract_compute(..., LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)`` of the deck's own
``compute bond/local`` (gathered across ranks under MPI; the row-to-edge permutation computed
once and checked at every call), statistics from the log's new text and ``last_thermo()``.

The results are the bits of a fresh data file per minimization: LAMMPS reads a data file's
``%.17g`` coordinates to the same doubles that ``scatter_atoms`` sets, the bond list is built in
the same order, and no pair style means the box (shrink-wrapped) changes no force.

**A periodic cell** (2D, no bending) is sheared by tilting it: one session serves the network
in every tilt (:meth:`Session.fits`). Before a start in another tilt the session runs
``change_box all xy final TILT units box``, sets every atom to its unwrapped start with image
flags 0 and remaps them once (``displace_atoms all move 0 0 0``); positions come back unwrapped
(:func:`~lmpnet.engines.lammps.placement.unwrapped`) and ``run 0`` follows every minimization,
as in the deck. The first relaxation is the files path's bit for bit, later ones to round-off
(every in-memory move passes the atoms through the cell's fractional coordinates once more
than ``read_data`` does; measured in docs/lammps-notes.md, far below the solvers' bounds).

**The deck stays the truth.** :meth:`Session.write_deck` writes the whole sequence the session
ran as one deck: the set-up, then per step the move of the atoms (nothing when they are where
the last minimization left them; ``set`` from a ``fix store/state`` of an earlier state, or the
shear ``x += gamma (y - y_c)`` of one, as an atom-style formula with the numbers inline; else a
``read_dump`` of the exact start), the ``minimize`` and the dumps. ``lmp -in`` of it reproduces
the session's positions and per-bond rows bit for bit on one rank (tests/test_lmp_binary.py).
A periodic cell's deck keeps its states unwrapped (``fix store/state 0 xu yu``), tilts the cell
with the same ``change_box`` and remaps the atoms with the same ``set image`` and
``displace_atoms`` (a ``read_dump`` of ``xu yu`` does both itself).

Sessions are used through :func:`scope` (``with scope(): ...``): inside it, the engine's
:func:`~lmpnet.engines.lammps.engine.relax` reuses the session of a network it relaxed before
(same network object or periodic cell, springs and set-up options); outside, each relaxation
has a session of its own (its recovery attempts share it). Runs with a ``workdir`` (whose every
step keeps its own folder of files) use the files path of the engine instead.

A part of the network (``Network.keep_nodes``, as a loading to failure leaves it after every
break: :func:`lmpnet.network.derivation` says of what) continues the session of the whole
(:meth:`Session.narrow`): the springs it lost are turned off in memory with ``delete_bonds``
(each bond list keeps its order, so the forces sum as from a data file of the part: the same
bits, tested), the nodes it lost stay as atoms without springs. Not for tables, angles or
periodic cells (a new session then).

A closed session's instance goes back to :mod:`~lmpnet.engines.lammps.instances` (cleared and
kept for the next session on one rank; closed after a LAMMPS error).
"""

from __future__ import annotations

import contextlib
import contextvars
import ctypes
import dataclasses
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from lmpnet.engines.lammps import instances, parallel, parts, replay
from lmpnet.engines.lammps.datafile import check_closest_images
from lmpnet.engines.lammps.deck import Deck
from lmpnet.engines.lammps.options import LammpsOptions
from lmpnet.engines.lammps.output import align_bonds, read_minimize_stats
from lmpnet.engines.lammps.placement import (
    lammps_tilt,
    same_but_tilt,
    shear_strain,
    unwrapped,
)
from lmpnet.engines.lammps.relax_deck import (
    DATA_FILE,
    DECK_FILE,
    LOG_FILE,
    TABLE_FILE,
    axes,
    check_table_start,
    minimize_blocks,
    rewrap_blocks,
    setup_deck,
    tilt_blocks,
)
from lmpnet.engines.lammps.tables import table_range
from lmpnet.errors import LammpsError
from lmpnet.geometry import centre_y
from lmpnet.network import Network
from lmpnet.network_checks import edge_keys, has_edges
from lmpnet.springs import Springs

__all__ = ["Session", "scope", "session_for", "usable"]

SCOPE_SIZE = 1
"""Sessions kept open in one :func:`scope`: the oldest is closed when another opens (one
instance's memory at a time; a loading to failure narrows one session, :meth:`Session.narrow`)."""

_SCOPE: contextvars.ContextVar[list | None] = contextvars.ContextVar("sessions", default=None)


@contextlib.contextmanager
def scope() -> Iterator[list]:
    """Keep the LAMMPS sessions opened inside this block for reuse; close them all at its end.

    Inside another scope this is that scope (its sessions stay open until it ends)."""
    outer = _SCOPE.get()
    if outer is not None:
        yield outer
        return
    sessions: list[Session] = []
    token = _SCOPE.set(sessions)
    try:
        yield sessions
    finally:
        _SCOPE.reset(token)
        for session in sessions:
            session.close()


def usable(network: Network, opts: LammpsOptions) -> bool:
    """Whether a relaxation runs in a session: without a ``workdir`` (every step keeps its own
    files there). ``network`` is kept for the callers: every network runs in one."""
    return opts.workdir is None


def session_for(network, springs, start, opts) -> tuple[Session, bool]:
    """The open session of this network in the current :func:`scope` that fits, or a new one;
    and whether the caller owns (must close) it: True outside any scope."""
    sessions = _SCOPE.get()
    for session in sessions or ():
        if session.fits(network, springs, start, opts):
            session.use(network, springs)
            return session, False
    for session in sessions or ():
        part = session.part(network, springs, opts)
        if part is not None:
            return session.narrow(network, springs, *part), False
    session = Session(network, springs, start, opts)
    if sessions is None:
        return session, True
    sessions.append(session)
    if len(sessions) > SCOPE_SIZE:
        sessions.pop(0).close()
    return session, False


def _setup_key(opts: LammpsOptions) -> tuple:
    return (opts.bond_style, opts.table_points, opts.stiffness_bins)


class Session:
    """A live LAMMPS instance holding one network (see the module docstring).

    Args:
        network, springs: the network and its springs (:meth:`Springs.of`).
        start: ``(N, d)`` positions written to the data file (the boundary held there until a
            later start moves it).
        opts: the engine options; those of the set-up (bond style, table points and range,
            stiffness bins) are fixed for the session, the others are given per minimization.
    """

    def __init__(self, network: Network, springs: Springs, start, opts: LammpsOptions) -> None:
        self.network, self.springs, self.opts = network, springs, opts
        self.root = network  # the network read; self.network is it or a part of it (narrow)
        self.rows = np.arange(network.n_nodes)  # self.network's nodes as the root's (atom ID - 1)
        self.cut = np.zeros(0, dtype=np.int64)  # edge_keys (root IDs) of the springs off
        self.folder = Path(parallel.on_root(tempfile.mkdtemp, prefix="lmpnet-session-"))
        self.lmp = None
        try:
            t = time.perf_counter()
            deck, self.written = parallel.on_root(
                setup_deck, self.folder, network, springs, start, opts
            )
            write = time.perf_counter() - t
            self.setup_text = deck.text
            self.cutoff = self.written["comm_cutoff"]
            self.steps: list[tuple] = []  # what write_deck replays
            self.first = np.array(start, float)  # the data file's start
            self.tilt = lammps_tilt(network)  # the cell's tilt in LAMMPS (periodic), else None
            self.order = None  # bond rows -> edges, found at the first read
            self.log_offset = 0
            self.healthy = True  # no LAMMPS error: the instance may serve the next session
            t = time.perf_counter()
            self.lmp = instances.instance(self.folder)
            self._commands(self.setup_text)
            # the set-up's seconds, counted in the first minimization's timings
            self.pending = {"write": write, "lammps": time.perf_counter() - t}
            # A periodic cell's atoms were remapped into it: its kept start is what LAMMPS
            # holds, unwrapped (the same as the data file's to round-off, not bit for bit).
            kept = self.positions() if network.periodic else self.first
            self.states: list[tuple[str, np.ndarray]] = [("start", kept)]
            self.current = kept
        except BaseException:
            self.close()
            raise

    # -- life cycle ----------------------------------------------------------------------------

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close the instance and remove the session's folder (idempotent)."""
        if self.lmp is not None:
            instances.release(self.lmp, self.healthy)
            self.lmp = None
        if self.folder is not None:
            parallel.on_root(shutil.rmtree, self.folder, ignore_errors=True)
            self.folder = None

    @property
    def closed(self) -> bool:
        return self.lmp is None

    def fits(self, network, springs, start, opts: LammpsOptions) -> bool:
        """Whether a minimization of ``network`` with ``springs`` from ``start`` under ``opts``
        is the one this session's set-up would run (same network object, or for a periodic cell
        the same network in another tilt; the same coefficients, set-up options and, for
        tables, the same table range)."""
        if self.closed or springs.law != self.springs.law:
            return False
        if network is not self.network and not same_but_tilt(network, self.network):
            return False
        if _setup_key(opts) != _setup_key(self.opts):
            return False
        if not all(np.array_equal(getattr(springs, c), getattr(self.springs, c))
                   for c in ("c2", "c4", "lt")):  # fmt: skip
            return False
        if self.written["table_max"] is None:
            return True
        r_max = opts.table_max
        if r_max is None:
            r_max = table_range(np.linalg.norm(springs.bond_vectors(start), axis=1))
        return r_max == self.written["table_max"]

    def use(self, network: Network, springs: Springs) -> None:
        """Minimize ``network`` (one that :meth:`fits`: a periodic cell in another tilt) with
        ``springs`` from now on; the cell is tilted in LAMMPS when the next start is placed."""
        self.network, self.springs = network, springs

    def part(self, network, springs, opts: LammpsOptions) -> tuple[np.ndarray, np.ndarray] | None:
        """``(nodes, edges)``, the indices of ``network``'s nodes and springs in :attr:`network`,
        when ``network`` is a part of it (:func:`lmpnet.network.derivation`, through any number
        of steps) with ``springs`` the same springs and ``opts`` the same set-up, so that
        :meth:`narrow` can continue with it; else None. Only for exact bond styles (no tables),
        held networks and no angles (turning off a spring would turn off its atoms' angles)."""
        if (self.closed or network.n_angles or network.periodic
                or springs.law != self.springs.law or _setup_key(opts) != _setup_key(self.opts)
                or self.written["table_max"] is not None):  # fmt: skip
            return None
        found = parts.within(network, self.network)
        if found is None:
            return None
        nodes, edges = found
        same = all(np.array_equal(getattr(springs, c), getattr(self.springs, c)[edges])
                   for c in ("c2", "c4", "lt"))  # fmt: skip
        return (nodes, edges) if same else None

    def narrow(self, part: Network, springs: Springs, nodes, edges) -> Session:
        """Continue with ``part``, the nodes ``nodes`` and springs ``edges`` of :attr:`network`
        (:meth:`part`), and return the session.

        The springs ``part`` lost are turned off in memory (``delete_bonds``: their type negated,
        every bond list keeping its order, so the forces sum as from a data file of ``part``:
        the same bits, tested); the nodes it lost stay as atoms without springs, where they
        are (no force moves them). A deck step records it (:meth:`write_deck`)."""
        lost = np.ones(self.network.n_edges, dtype=bool)
        lost[edges] = False
        at = self.rows[self.network.edges]  # by atom ID - 1
        if lost.any():
            text = parts.cut_deck(f"cut{len(self.steps)}", at[lost], at[~lost], self.root.n_nodes)
            self._commands(text)
            self.steps.append(("cut", text))
            self.cut = np.union1d(self.cut, edge_keys(at[lost], self.root.n_nodes))
        types = dataclasses.replace(self.written["types"],
                                    of_edge=self.written["types"].of_edge[edges])  # fmt: skip
        self.written = {**self.written, "types": types}
        self.network, self.springs, self.rows = part, springs, self.rows[nodes]
        self.order = None
        return self

    # -- one minimization ----------------------------------------------------------------------

    def minimize(self, start: np.ndarray, ftol: float, opts: LammpsOptions) -> dict:
        """Minimize from ``start`` with ``opts``; return the engine's attempt dict (``written``,
        ``thermo``, ``log``, ``stats``, ``atoms`` with ``positions``, ``bonds``, ``timings``: the
        session's set-up, data file and ``read_data``, counted in its first one's ``write`` and
        ``lammps``)."""
        if self.closed:
            raise LammpsError("the LAMMPS session is closed")
        pending, self.pending = self.pending, {"write": 0.0, "lammps": 0.0}
        t = time.perf_counter()
        self._prepare(np.asarray(start, dtype=float))
        label = f"step{sum(s[0] == 'minimize' for s in self.steps) + 1}"
        text = minimize_blocks(Deck(), label, ftol, opts).text
        self.steps.append(("minimize", label, text, opts.per_bond))
        write = time.perf_counter() - t
        t = time.perf_counter()
        self._commands(text)
        if self.network.periodic:  # as the deck's output block: see _SETTLE
            self._commands(_SETTLE)
        thermo = {name: float(value) for name, value in self.lmp.last_thermo().items()}
        lammps = time.perf_counter() - t
        t = time.perf_counter()
        log_text = self._new_log()
        stats = read_minimize_stats(log_text)
        if not stats:
            raise self._error("the LAMMPS log has no minimization statistics")
        self.current = self._gather()
        self.states.append((label, self.current))
        positions = self.current[self.rows]
        bonds = self.bonds(label) if opts.per_bond else None
        self._check(thermo, positions, bonds)
        return {
            "written": self.written, "thermo": thermo, "log": log_text, "stats": stats[-1],
            "atoms": {"positions": positions}, "bonds": bonds,
            "timings": {"write": write + pending["write"], "lammps": lammps + pending["lammps"],
                        "parse": time.perf_counter() - t},
        }  # fmt: skip

    def positions(self) -> np.ndarray:
        """``(N, d)`` the positions of :attr:`network`'s nodes (every rank gets them all); in a
        periodic cell unwrapped as a dump's ``xu yu``
        (:func:`~lmpnet.engines.lammps.placement.unwrapped`)."""
        return self._gather()[self.rows]

    def _gather(self) -> np.ndarray:
        """``(N_root, d)`` every atom's position, by atom ID (unwrapped in a periodic cell)."""
        n, dim = self.root.n_nodes, self.root.dim
        data = self.lmp.gather_atoms("x", 1, 3)
        x = np.ctypeslib.as_array(data, shape=(n * 3,)).reshape(n, 3)
        if not self.network.periodic:
            return x[:, :dim].copy()
        image = np.ctypeslib.as_array(self.lmp.gather_atoms("image", 0, 1), shape=(n,))
        return unwrapped(self.lmp, x, image)[:, :dim]

    def bonds(self, label: str = "read") -> dict:
        """The per-bond rows of ``compute bond/local`` at the atoms' positions, aligned with the
        network's edges (:func:`~lmpnet.engines.lammps.output.align_bonds`)."""
        from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

        dim = self.network.dim
        computes = Deck().add("bond_computes", label=label, vectors=axes("d", dim),
                              forces=axes("f", dim)).text  # fmt: skip
        self._commands(computes)
        try:
            rows = self.lmp.numpy.extract_compute(f"bond_{label}", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
            pairs = self.lmp.numpy.extract_compute(f"pair_{label}", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
            table = np.column_stack([_local(pairs, 2), _local(rows, 3 + 2 * dim)])
        finally:
            self._commands(f"uncompute       bond_{label}\nuncompute       pair_{label}\n")
        comm = parallel.world()
        if comm is not None:  # rank-local rows: every rank gets every row, rank by rank
            table = np.concatenate(comm.allgather(table))
        if self.cut.size:  # turned-off bonds are still listed, with meaningless values
            ids = table[:, :2].astype(np.int64) - 1
            table = table[~has_edges(self.cut, ids, self.root.n_nodes)]
        edges = self.rows[self.network.edges]  # by atom ID - 1
        if self.order is None:
            self.order = _stored_order(edges)
        if np.array_equal(table[:, :2], self.order[1]):
            aligned = np.empty_like(table)
            aligned[self.order[0]] = table
            return align_bonds(aligned, edges, dim, aligned=True)
        out, index = align_bonds(table, edges, dim, return_index=True)
        self.order = (index, table[:, :2].copy())
        return out

    # -- the deck of everything run ------------------------------------------------------------

    def write_deck(self, folder: str | Path) -> Path:
        """Write the deck of every step this session ran (and its data file, tables and the
        starts no formula expresses) into ``folder``; return the deck's path. Each
        minimization's dumps are ``stepN.atoms`` / ``stepN.bonds``."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        for name in (DATA_FILE, TABLE_FILE):
            if (self.folder / name).exists():
                shutil.copyfile(self.folder / name, folder / name)
        deck = replay.session_deck(self.setup_text, self.steps, self.network, folder)
        (folder / DECK_FILE).write_text(deck.text)
        return folder / DECK_FILE

    # -- internals -----------------------------------------------------------------------------

    def _prepare(self, start: np.ndarray) -> None:
        """Check ``start`` (tables; a periodic cell's closest images in its current tilt), move
        the atoms there and widen the ghost cutoff if its bonds need it; nothing to check for
        the data file's own start (:func:`setup_deck` did, and set the cutoff from it)."""
        untilted = self.tilt == lammps_tilt(self.network)
        if not self.steps and untilted and np.array_equal(start, self.first):
            return
        if self.network.periodic:
            check_closest_images(self.network, start)
        lengths = np.linalg.norm(self.springs.bond_vectors(start), axis=1)
        if self.written["table_max"] is not None:
            check_table_start(self.network, self.springs, start, lengths, True)
        self._place(start)
        reach = table_range(lengths)
        if reach > self.cutoff:  # a strained start: more ghost atoms
            self.cutoff = reach
            self.steps.append(("cutoff", reach))
            self._commands(f"comm_modify     cutoff {float(reach)!r}\n")

    def _place(self, start: np.ndarray) -> None:
        """Move the atoms to ``start`` (every rank, by atom ID) and record how, for the deck.

        A periodic cell is first tilted to its network's (``change_box``; the wrapped atoms'
        unwrapped positions change with it, so they are always placed again then), its atoms
        set to the unwrapped ``start`` with image flags 0 and remapped once
        (:func:`~lmpnet.engines.lammps.relax_deck.rewrap_blocks`): the image flags and the
        unwrapped positions of a data file of ``start``, the wrapped ones to round-off."""
        moved = self.current.copy()
        moved[self.rows] = start  # the atoms of nodes a narrowing left stay where they are
        tilt = lammps_tilt(self.network)
        if tilt != self.tilt:
            self._commands(tilt_blocks(Deck(), tilt).text)
            self.tilt = tilt
            self.steps.append(("tilt", tilt))
        elif np.array_equal(moved, self.current):
            return
        n = len(moved)
        full = np.zeros((n, 3))
        full[:, : moved.shape[1]] = moved
        self.lmp.scatter_atoms("x", 1, 3, (ctypes.c_double * (3 * n)).from_buffer(full))
        if self.network.periodic:  # the deck's own commands: image flags 0, one remap
            self._commands(rewrap_blocks(Deck()).text)
        self.current = moved
        self.steps.append(self._how(moved))

    def _how(self, start: np.ndarray) -> tuple:
        """The deck step that puts every atom at ``start`` exactly (module docstring)."""
        count = len(self.steps)
        for name, state in reversed(self.states):
            if np.array_equal(start, state):
                return ("restore", name, count)
        y_c = centre_y(self.network)
        for name, state in reversed(self.states):
            if not np.array_equal(start[:, 1:], state[:, 1:]):
                continue
            gamma = shear_strain(state, start, y_c)
            if gamma is not None:
                return ("shear", name, gamma, y_c, f"shear{count}")
        return ("read_dump", f"start-{count}.atoms", np.array(start))

    def _commands(self, text: str) -> None:
        try:
            self.lmp.commands_string(text)
        except Exception as error:
            self.healthy = False
            raise self._error(f"LAMMPS failed: {error}") from error

    def _new_log(self) -> str:
        self.lmp.flush_buffers()
        text = parallel.on_root((self.folder / LOG_FILE).read_text)
        new, self.log_offset = text[self.log_offset :], len(text)
        return new

    def _error(self, message: str) -> LammpsError:
        """A LAMMPS error, with the session's log kept beside the folder (which close removes)."""
        kept = None
        if self.folder is not None and (self.folder / LOG_FILE).exists():
            kept = parallel.on_root(_keep_log, self.folder / LOG_FILE)
        return LammpsError(message, log=kept)

    def _check(self, thermo: dict, positions, bonds) -> None:
        bad = sorted(name for name, value in thermo.items() if not np.isfinite(value))
        if bad:
            raise self._error(f"LAMMPS returned non-finite {', '.join(bad)}")
        checks = [("positions", positions)] + ([] if bonds is None else
                                                [("bond forces", bonds["tensions"])])  # fmt: skip
        for name, value in checks:
            if not np.isfinite(value).all():
                raise self._error(f"LAMMPS returned non-finite {name}")
        r_max = self.written["table_max"]
        if r_max is None:
            return
        longest = self.network.lengths(positions).max()
        if longest >= r_max:
            raise self._error(f"a bond reached {longest:.6g} >= table_max {r_max:.6g}: LAMMPS "
                              "read past its table; raise table_max")  # fmt: skip


def _keep_log(log: Path) -> str:
    kept = Path(tempfile.mkdtemp(prefix="lmpnet-failed-")) / LOG_FILE
    shutil.copyfile(log, kept)
    return str(kept)


_SETTLE = "run             0 post no\n"
"""Run after every minimization of a periodic cell, as the deck's output block does before its
dumps: in a tilted cell ``run 0`` moves the atoms (its set-up passes them through the cell's
fractional coordinates and back: round-off, and an atom on the cell's side may be rewrapped),
so the session's state is the deck's and the files path's (measured; an orthogonal box keeps
its atoms' bits, so a network held at its boundary skips it)."""


def _stored_order(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The row order one rank's ``compute bond/local`` gives a network read by ``read_data``
    (``newton_bond on``: each bond kept by its first atom, atoms in ID order, a node's bonds in
    file order): ``(index, ids)``, row ``r`` is edge ``index[r]`` with atom IDs ``ids[r]``.
    A guess, used only when the rows' atom IDs equal ``ids`` (else they are matched by ID)."""
    index = np.argsort(edges[:, 0], kind="stable")
    return index, (edges[index] + 1).astype(float)


def _local(values, columns: int) -> np.ndarray:
    """A rank's local array (None or empty when the rank holds no rows) as ``(rows, columns)``."""
    if values is None:
        return np.zeros((0, columns))
    return np.array(values, dtype=float).reshape(-1, columns)
