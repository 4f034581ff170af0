"""The LAMMPS engine: data file, tables and deck written to a folder, run through ``lammps``.

:func:`relax` writes ``network.data`` (the start positions), ``springs.table`` (table styles
only) and ``relax.lmp`` into a working folder and runs the deck through the Python module with
``lmp.file``: exactly the deck that ``lmp -in relax.lmp`` runs in that folder. The results are
read back from the dumps the deck writes (``relax.atoms``, ``relax.bonds``) and from the log.

Per-bond stiffness becomes bond types. With ``harmonic`` and ``class2`` the coefficients live in
the data file and 8485 distinct types cost 0.025 s to read and nothing per iteration; with
``table`` each type is a table section (reading T sections costs O(T^2): 223 took 8.7 s), so
more than :data:`~lmpnet.engines.lammps.tables.MAX_TABLE_TYPES` need ``stiffness_bins`` (M
log-spaced bins: relative coefficient error ``(c_max/c_min)^(1/M) - 1``, displacement error
about ``1/M`` l_tri). The quartic law's default is ``class2``, which is exact (relative error
3e-16) and fastest; ``table`` is there for the tabulated form and any law springs.py defines.

**Recovery** (``recover=True``, the default). LAMMPS's stop reason is not proof of convergence:
with half the bonds 1e6 times stiffer, cg stops with "linesearch alpha is zero" at a force norm
of 3 (the energy, 1e9, is too large for its line search to rank steps of that size); with stiff
quartic bonds (``D = 1``, ``l0 = 1e-8``: ``c4 = 1e24``) it spends its whole evaluation budget
and gets nowhere. So after every attempt lmpnet computes the residual itself (springs.py) and,
if it is above ``ftol``, runs LAMMPS again from the best positions reached, with the same deck
machinery (a data file of those positions; the boundary exactly where it was; the same tables):

1. the same ``min_style`` again while an attempt lowers the force norm tenfold, and once after a
   line-search failure (a restart resets cg's conjugacy), then with ``line forcezero``: the
   energy-based line searches fail once the energy changes of a step fall below the round-off
   of the total energy (measured: "linesearch alpha is zero" at |F| ~ 1e-4 for a 1e5-node
   quartic and ~1e-3 for a 1e6-node harmonic network), forcezero needs forces only;
2. then ``hftn``;
3. then ``fire`` with the time step of :func:`stable_timestep`, ``0.1 / sqrt(lambda)`` with
   ``lambda`` a Gershgorin bound of the Hessian's largest eigenvalue (measured at contrast 1e6:
   0.2 / sqrt(lambda) diverges, 0.05 / sqrt(lambda) is twice as slow, and
   ``0.1 / sqrt(max c2)`` is 7 times too large). Fire uses forces only, so it also finishes
   where splined energies (tables with very stiff bonds) derail the line searches.

Measured on the 2900-node lattice at contrast 1e6 with ``ftol = 1e-5``: harmonic, cg 3 -> cg
1.0 -> hftn 4e-3 -> hftn -> fire 1e-5 (6051 iterations in all, 3 s); quartic, cg 8.8 -> cg ->
hftn 0.12 -> hftn 0.10 -> fire 1e-5 (18338 iterations, 11 s).

Each attempt is capped at ``attempt_maxeval`` force evaluations (the paper's networks need fewer
than 2000); ``maxiter``, ``maxeval`` and ``timeout`` are budgets for all attempts together, and
nothing is retried once the budget is spent, the residual is at the round-off floor
(:func:`lmpnet.springs.force_floor`), or 8 attempts were made. Attempts after the first run
with ``etol = 0`` (they aim at ``ftol``). A LAMMPS error in the first attempt is raised; in a
later one it is recorded and ends the recovery. Every attempt is recorded
(``options["attempts"]``: min_style, why, iterations, evaluations, force_norm, stop_reason,
timestep for fire), ``stop_reason`` lists them, iterations and evaluations add up, and the
result is the attempt with the smallest residual. With a ``workdir``, attempt ``n >= 2`` runs
in the subfolder ``attempt-n``; each folder runs unchanged with ``lmp -in relax.lmp``.
"""

from __future__ import annotations

import dataclasses
import logging
import shutil
import tempfile
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from lmpnet.budget import table_points_check
from lmpnet.engines.lammps import parallel
from lmpnet.engines.lammps.datafile import bond_types, check_closest_images, write_data
from lmpnet.engines.lammps.deck import Deck
from lmpnet.engines.lammps.library import lammps_class
from lmpnet.engines.lammps.output import read_atoms, read_bonds, read_minimize_stats
from lmpnet.engines.lammps.tables import (
    collapsing_edges,
    energy_error_bound,
    table_range,
    write_tables,
)
from lmpnet.errors import LammpsError, NetworkError, ParameterError
from lmpnet.network import Network
from lmpnet.springs import LAMMPS_STYLES, Springs, force_floor, interior_force
from lmpnet.version import __version__

__all__ = [
    "MIN_STYLES",
    "LammpsOptions",
    "evaluate",
    "first_attempt",
    "relax",
    "run_deck",
    "stable_timestep",
    "write_relax_deck",
]

logger = logging.getLogger(__name__)
"""Recovery attempts are logged as they start (INFO) and every attempt's outcome (DEBUG):
``lmpnet -v`` / ``-vv``, or ``logging.basicConfig(level=logging.INFO)`` in a script."""

MIN_STYLES = ("cg", "hftn", "sd", "fire", "quickmin")
LINE_SEARCHES = ("quadratic", "backtrack", "forcezero")
DAMPED = ("fire", "quickmin")
RECOVERY_STYLES = ("hftn", "fire")
"""What recovery switches to, in order, after the requested min_style (module docstring)."""
LINE_SEARCH_FAILURES = (
    "linesearch alpha is zero",
    "quadratic factors are zero",
    "search direction is not downhill",
)
PROGRESS = 10.0  # an attempt that lowers the force norm this much is repeated
MAX_ATTEMPTS = 8
TIMESTEP_FACTOR = 0.1  # fire: dt = 0.1 / sqrt(lambda); 0.2 diverged (contrast 1e6), 0.05 slower
DATA_FILE, TABLE_FILE, DECK_FILE, LOG_FILE = (
    "network.data",
    "springs.table",
    "relax.lmp",
    "log.lammps",
)


@dataclass(frozen=True)
class LammpsOptions:
    """The declared options of the LAMMPS engine (all validated in ``__post_init__``).

    Attributes:
        min_style: LAMMPS ``min_style``: cg (default, fastest here), hftn, sd, fire, quickmin.
        etol: ``minimize`` energy tolerance (0: off; a poor criterion, docs/lammps-notes.md).
        maxiter: ``minimize`` iteration limit.
        maxeval: ``minimize`` force-evaluation limit (LAMMPS's fire and quickmin ignore it, so
            lmpnet caps their iterations at it: one evaluation per iteration).
        line: line search of cg/sd (``min_modify line``).
        dmax: largest move of any atom in one line-search step (``min_modify dmax``).
        timestep: time step of the damped-dynamics styles fire and quickmin.
        bond_style: harmonic law: ``harmonic`` (default) or ``table``; quartic law: ``class2``
            (default) or ``table``.
        table_points: rows per table section (``bond_style table spline N``), at most
            :data:`lmpnet.budget.MAX_TABLE_POINTS` (100 000: more buys no accuracy).
        table_max: table end ``r_max``; default :func:`~lmpnet.engines.lammps.tables.table_range`.
        stiffness_bins: bin the per-bond stiffness into at most this many types per coefficient.
        workdir: folder for the files and the log; default a temporary folder, removed after a
            successful run and kept (its path in the error) after a failed one.
        per_bond: write and read LAMMPS's per-bond output (``compute bond/local`` and a local
            dump: lengths, forces, force vectors, energies). False leaves those commands out of
            the deck; ``Relaxed.bond_forces`` then come from springs.py at LAMMPS's positions.
        recover: when an attempt stops with the residual (springs.py) above ``ftol``, try again
            from the positions reached (module docstring); False: one LAMMPS run, as asked.
        attempt_maxeval: force evaluations one attempt may use before the next is tried
            (``recover=True`` only; ``maxeval`` stays the budget of all attempts together).
        timeout: wall-time limit in seconds for all minimizations together (LAMMPS
            ``timer timeout``; stop reason "walltime limit reached"); None: no limit. It cannot
            interrupt a line search that loops on NaN (the timer is read between iterations).
    """

    min_style: str = "cg"
    etol: float = 0.0
    maxiter: int = 100_000
    maxeval: int = 1_000_000
    line: str = "quadratic"
    dmax: float = 0.1
    timestep: float = 0.005
    bond_style: str | None = None
    table_points: int = 2000
    table_max: float | None = None
    stiffness_bins: int | None = None
    workdir: str | Path | None = None
    per_bond: bool = True
    recover: bool = True
    attempt_maxeval: int = 20_000
    timeout: float | None = None

    def __post_init__(self) -> None:
        _choice("min_style", self.min_style, MIN_STYLES)
        _choice("line", self.line, LINE_SEARCHES)
        _number("etol", self.etol, lo=0.0)
        _number("dmax", self.dmax, lo=0.0, lo_open=True)
        _number("timestep", self.timestep, lo=0.0, lo_open=True)
        _integer("maxiter", self.maxiter, lo=1)
        _integer("maxeval", self.maxeval, lo=1)
        _integer("table_points", self.table_points, lo=2)
        table_points_check(self.table_points)
        if self.table_max is not None:
            _number("table_max", self.table_max, lo=0.0, lo_open=True)
        if self.stiffness_bins is not None:
            _integer("stiffness_bins", self.stiffness_bins, lo=1)
        for name in ("per_bond", "recover"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParameterError(f"{name} = {getattr(self, name)!r}; expected True or False")
        _integer("attempt_maxeval", self.attempt_maxeval, lo=1)
        if self.timeout is not None:
            _number("timeout", self.timeout, lo=0.0, lo_open=True)

    @classmethod
    def from_kwargs(cls, options: dict) -> LammpsOptions:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ParameterError(
                f"unknown LAMMPS engine option(s) {', '.join(unknown)}; known: "
                f"{', '.join(sorted(known))}"
            )
        return cls(**options)

    def style_for(self, law: str) -> str:
        allowed = LAMMPS_STYLES[law]
        if self.bond_style is None:
            return allowed[0]
        return _choice(f"bond_style (for the {law} law)", self.bond_style, allowed)


def _choice(name, value, allowed):
    if value not in allowed:
        raise ParameterError(f"{name} = {value!r}; expected one of {', '.join(map(repr, allowed))}")
    return value


def _number(name, value, lo=None, lo_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{name} = {value!r}; expected a number")
    if not np.isfinite(value) or (lo is not None and (value <= lo if lo_open else value < lo)):
        raise ParameterError(
            f"{name} = {value!r}; expected a finite number {'>' if lo_open else '>='} {lo}"
        )


def _integer(name, value, lo):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise ParameterError(f"{name} = {value!r}; expected an integer >= {lo}")


_THERMO = {
    2: ("c_virial[1]", "c_virial[2]", "c_virial[4]", "lx", "ly"),
    3: (*(f"c_virial[{i}]" for i in range(1, 7)), "lx", "ly", "lz"),
}
"""The thermo columns after ``step pe fnorm fmax``: the virial pressure tensor's components
(2D: xx, yy, xy; 3D: xx, yy, zz, xy, xz, yz) and the box lengths."""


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
    every node moved by ``x += gamma (y - y_c)`` (:func:`lmpnet.relaxation.sheared_positions`)
    from the relaxed state (``from_relaxed``) or from the state before it, then minimized with
    the same options, and dumped to ``LABEL.atoms`` and ``LABEL.bonds``: the shears of
    :func:`lmpnet.shear.shear_modulus` and the continuation of
    :func:`lmpnet.shear.stress_strain`, in memory instead of a fresh data file each.

    The returned dict has ``deck`` (path), ``types`` (the :class:`BondTypes`), ``style``,
    ``table_max`` and ``table_error`` (per-bond energy error bound, tables only).
    """
    folder = Path(folder)
    if any(c in str(folder) for c in '"\n\r'):  # spaces are fine: the deck quotes its paths
        raise ParameterError(f"workdir = {str(folder)!r}: LAMMPS cannot read a path with a "
                             "double quote or a line break in it; use another folder")  # fmt: skip
    if (springs.bending is None) != (network.n_angles == 0):
        raise ParameterError(
            f"the network has {network.n_angles} angle(s) but the springs carry "
            f"{0 if springs.bending is None else springs.bending.n_angles}: build them with "
            "Springs.of(network, law)"
        )
    folder.mkdir(parents=True, exist_ok=True)
    dim = network.dim

    def axes(prefix: str) -> tuple[str, ...]:
        return tuple(prefix + a for a in "xyz"[:dim])

    style = options.style_for(springs.law)
    if network.periodic:
        check_closest_images(network, start)
    lengths = np.linalg.norm(springs.bond_vectors(start), axis=1)
    types = bond_types(springs, style, options.stiffness_bins)
    write_data(folder / DATA_FILE, network, start, types, title=f"lmpnet {springs.law} network")
    reach = table_range(lengths)
    written = {"types": types, "style": style, "table_max": None, "table_error": None}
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
    deck.add("hold", skin=0.3, comm_cutoff=reach, thermo=0, thermo_columns=_THERMO[dim])
    if dim == 2:
        deck.add("enforce2d")
    if minimize and options.min_style in DAMPED:
        deck.add("timestep", timestep=options.timestep)
    timed = minimize and options.timeout is not None
    if timed:
        deck.add("timeout", label="relax", seconds=float(options.timeout))
    if minimize:
        deck.add(
            "minimize", label="relax", min_style=options.min_style, dmax=options.dmax,
            line=options.line, etol=float(options.etol), ftol=float(ftol),
            maxiter=options.maxiter, maxeval=options.maxeval,
        )  # fmt: skip
    if timed:
        deck.add("timeout", label="lifted", seconds="off")
    # Always x y z (xu yu zu): MDAnalysis's LAMMPSDUMP reader needs z, also in 2D (z = 0).
    coordinates = ("xu", "yu", "zu") if network.periodic else ("x", "y", "z")

    def output(label: str) -> None:
        if options.per_bond:
            deck.add("bond_computes", label=label, vectors=axes("d"), forces=axes("f"))
        deck.add("output", label=label, coordinates=coordinates, forces=axes("f"))
        if options.per_bond:
            deck.add("bond_dump", label=label)

    output("relax")
    if shears:
        if network.periodic or not minimize:
            raise ParameterError("shears in a deck: for a relaxed network held at its boundary")
        y_c = 0.5 * (network.cell[1] + network.cell[dim + 1])
        deck.add("store_relaxed", coordinates=axes(""))
    for label, gamma, from_relaxed in shears:
        x, y = ("f_relaxed[1]", "f_relaxed[2]") if from_relaxed else ("x", "y")
        deck.add("shear", label=label, gamma=float(gamma), y_c=float(y_c), x=x, y=y,
                 origin="relaxed" if from_relaxed else "previous")  # fmt: skip
        if from_relaxed:
            for i, axis in enumerate("yz"[: dim - 1], 2):
                deck.add("restore", label=label, axis=axis, source=f"f_relaxed[{i}]")
        if timed:
            deck.add("timeout", label=label, seconds=float(options.timeout))
        deck.add(
            "minimize", label=label, min_style=options.min_style, dmax=options.dmax,
            line=options.line, etol=float(options.etol), ftol=float(ftol),
            maxiter=options.maxiter, maxeval=options.maxeval,
        )  # fmt: skip
        if timed:
            deck.add("timeout", label="lifted", seconds="off")
        output(label)
    (folder / DECK_FILE).write_text(deck.text)
    written["deck"] = folder / DECK_FILE
    return written


def run_deck(folder: str | Path, deck: str | Path) -> tuple[dict, str]:
    """Run ``deck`` through the Python module with ``dir`` set to ``folder``.

    Returns the last thermo output (``PotEng`` not normalized, the virial pressure components
    ``c_virial[1]``, ``c_virial[2]``, ``c_virial[4]`` (xx, yy, xy), ``Lx``, ``Ly``) and the log
    text. A LAMMPS error becomes a :class:`~lmpnet.errors.LammpsError` with LAMMPS's message and
    the log path. Under ``mpiexec`` every rank calls this with rank 0's folder
    (:mod:`~lmpnet.engines.lammps.parallel`); LAMMPS reads the deck on rank 0 and writes the log
    there, and every rank gets the thermo values and the log text.
    """
    folder = Path(folder)
    log = folder / LOG_FILE
    lmp = lammps_class()(
        comm=parallel.world(),
        cmdargs=["-screen", "none", "-log", str(log), "-nocite", "-var", "dir", str(folder)],
    )
    try:
        lmp.file(str(deck))
        thermo = {name: float(value) for name, value in lmp.last_thermo().items()}
    except Exception as error:
        raise LammpsError(f"LAMMPS failed: {error}", log=str(log)) from error
    finally:
        lmp.close()
    return thermo, parallel.on_root(log.read_text)


def _read_outputs(
    folder: Path, network: Network, written: dict, log: Path, per_bond: bool = True
) -> tuple[dict, dict | None]:
    """The atoms dump and (``per_bond``) the bond dump; non-finite values or a table overrun
    (lengths from the dumped positions) are errors."""
    atoms = read_atoms(folder / "relax.atoms", network.n_nodes, network.dim)
    bonds = read_bonds(folder / "relax.bonds", network.edges, network.dim) if per_bond else None
    checks = [("positions", atoms["positions"])]
    if bonds is not None:
        checks.append(("bond forces", bonds["tensions"]))
    for name, value in checks:
        if not np.isfinite(value).all():
            raise LammpsError(f"LAMMPS returned non-finite {name}", log=str(log))
    longest = network.lengths(atoms["positions"]).max()
    if written["table_max"] is not None and longest >= written["table_max"]:
        raise LammpsError(
            f"a bond reached {longest:.6g} >= table_max {written['table_max']:.6g}"
            ": LAMMPS read past its table; raise table_max",
            log=str(log),
        )
    return atoms, bonds


def evaluate(network: Network, springs: Springs, positions: np.ndarray, **options) -> dict:
    """LAMMPS's energy, node forces and per-bond data at ``positions``, without minimizing.

    Returns ``energy``, ``forces (N, 2)`` (held nodes read 0: ``fix setforce``), and the per-bond
    ``lengths``, ``vectors``, ``tensions``, ``energies`` of :func:`output.read_bonds`.
    """
    opts = LammpsOptions.from_kwargs({**options, "per_bond": True})  # per-bond data is the point
    folder = _working_folder(opts)
    try:
        written = parallel.on_root(
            write_relax_deck, folder, network, springs, positions, 1.0, opts, minimize=False
        )
        thermo, _ = run_deck(folder, written["deck"])
        atoms, bonds = parallel.on_root(_read_outputs, folder, network, written, folder / LOG_FILE)
    finally:
        if opts.workdir is None:
            parallel.on_root(shutil.rmtree, folder, ignore_errors=True)
    return {
        "energy": thermo["PotEng"],
        "forces": atoms["forces"],
        **bonds,
        "lammps": _lammps_extras(thermo),
        "options": written,
    }


def _working_folder(opts: LammpsOptions) -> Path:
    """``opts.workdir``, or a new temporary folder (made on rank 0, its name on every rank)."""
    if opts.workdir is not None:
        return Path(opts.workdir)
    return Path(parallel.on_root(tempfile.mkdtemp, prefix="lmpnet-"))


def _read_if_there(path: Path) -> str:
    return path.read_text() if path.exists() else ""


def _lammps_extras(thermo: dict) -> dict:
    """LAMMPS's own virial pressure tensor and box, for the stress cross-check."""
    p = {i: thermo.get(f"c_virial[{i}]") for i in range(1, 7)}
    if "Lz" not in thermo:  # 2D: xx, yy, xy
        pressure = np.array([[p[1], p[4]], [p[4], p[2]]])
        return {"pressure": pressure, "box": (thermo["Lx"], thermo["Ly"])}
    pressure = np.array([[p[1], p[4], p[5]], [p[4], p[2], p[6]], [p[5], p[6], p[3]]])
    return {"pressure": pressure, "box": (thermo["Lx"], thermo["Ly"], thermo["Lz"])}


def stable_timestep(springs: Springs, network: Network, positions: np.ndarray) -> float:
    r"""A fire/quickmin time step for unit masses: ``0.1 / sqrt(lambda)``.

    ``lambda`` is :meth:`~lmpnet.springs.Springs.hessian_bound` at ``positions`` (Gershgorin).
    Velocity Verlet is stable for ``dt sqrt(lambda_max) < 2``, and LAMMPS's fire grows ``dt`` up
    to ten times (``tmax 10``), hence the factor 0.1 (measured: 0.2 diverges at stiffness
    contrast 1e6). ``network`` is kept for the callers; the springs carry its edges.
    """
    return float(TIMESTEP_FACTOR / np.sqrt(springs.hessian_bound(positions)))


def _attempt(folder: Path, network, springs, start, ftol, opts) -> dict:
    """One LAMMPS minimization from ``start`` in ``folder``: files written, run, read back."""
    timings = {}
    t = time.perf_counter()
    written = parallel.on_root(write_relax_deck, folder, network, springs, start, ftol, opts)
    timings["write"] = time.perf_counter() - t
    t = time.perf_counter()
    thermo, log_text = run_deck(folder, written["deck"])
    timings["lammps"] = time.perf_counter() - t
    t = time.perf_counter()
    log = folder / LOG_FILE
    stats = read_minimize_stats(log_text)
    if not stats:
        raise LammpsError("the LAMMPS log has no minimization statistics", log=str(log))
    atoms, bonds = parallel.on_root(_read_outputs, folder, network, written, log, opts.per_bond)
    bad = sorted(name for name, value in thermo.items() if not np.isfinite(value))
    if bad:
        raise LammpsError(f"LAMMPS returned non-finite {', '.join(bad)}", log=str(log))
    timings["parse"] = time.perf_counter() - t
    return {
        "written": written,
        "thermo": thermo,
        "log": log_text,
        "stats": stats[-1],
        "atoms": atoms,
        "bonds": bonds,
        "timings": timings,
    }


def _damped_hint(error: LammpsError, opts, springs, network, start) -> LammpsError:
    """Add the stable time step to a LAMMPS error of fire/quickmin whose step was too large."""
    if opts.min_style not in DAMPED:
        return error
    stable = stable_timestep(springs, network, start)
    if opts.timestep <= 2 * stable:
        return error
    text = str(error).split("\n(LAMMPS log kept at", 1)[0]
    return LammpsError(
        f"{text}\n{opts.min_style} with timestep {opts.timestep:g} is likely unstable for the "
        f"stiffest springs here: {stable:.3g} (0.1 / sqrt(largest Hessian eigenvalue bound)) "
        "is stable",
        log=error.log,
    )


def first_attempt(opts: LammpsOptions) -> LammpsOptions:
    """The options of :func:`relax`'s first LAMMPS run: with ``recover`` its ``maxeval`` is
    capped at ``attempt_maxeval`` (and fire's and quickmin's ``maxiter`` at that cap), as a
    deck written to reproduce it must be (:func:`lmpnet.run.write_decks`)."""
    cap = min(opts.maxeval, opts.attempt_maxeval) if opts.recover else opts.maxeval
    maxiter = min(opts.maxiter, cap) if opts.min_style in DAMPED else opts.maxiter
    return dataclasses.replace(opts, maxeval=cap, maxiter=maxiter)


def _next_style(attempts: list[dict], style: str, stop: str, progress: float) -> tuple:
    """The min_style of the next attempt and why, or (None, reason) to stop."""
    if progress >= PROGRESS:
        return style, "restart (progress)"
    restarted = any(a["min_style"] == style and a["why"].startswith("restart") for a in attempts)
    if stop in LINE_SEARCH_FAILURES and not restarted:
        return style, "restart (line search)"
    tried = {a["min_style"] for a in attempts}
    for candidate in RECOVERY_STYLES:
        if candidate not in tried:
            return candidate, "switch"
    return None, "every recovery style was tried"


def relax(network: Network, springs: Springs, start: np.ndarray, *, ftol: float, **options) -> dict:
    """Relax with LAMMPS ``minimize``; the engine half of :func:`lmpnet.relax`.

    Options are the fields of :class:`LammpsOptions`. With ``recover=True`` an attempt that
    stops with the residual above ``ftol`` is followed by others (module docstring). Returns
    the engine dict of :func:`lmpnet.relaxation.relax` (positions, energy, bond_forces,
    iterations, ...), from the attempt with the smallest residual; ``options["attempts"]``
    lists every attempt.
    """

    opts = LammpsOptions.from_kwargs(options)
    own_folder = opts.workdir is None
    folder = _working_folder(opts)
    judged = None  # the springs the residual refers to (binned ones if binning)
    attempts: list[dict] = []
    logs: list[str] = []
    timings = {"write": 0.0, "lammps": 0.0, "parse": 0.0}
    best = None
    x, style, line, why, note = start, opts.min_style, opts.line, "requested", ""
    used_iterations = used_evaluations = 0
    lammps_seconds = 0.0
    table_max = None
    while True:
        n = len(attempts) + 1
        sub = folder if n == 1 else folder / f"attempt-{n}"
        remaining_eval = opts.maxeval - used_evaluations
        cap = min(remaining_eval, opts.attempt_maxeval) if opts.recover else remaining_eval
        maxiter = opts.maxiter - used_iterations
        if style in DAMPED:
            maxiter = min(maxiter, cap)  # LAMMPS's fire and quickmin ignore maxeval
        run_opts = dataclasses.replace(
            opts,
            min_style=style,
            line=line,
            maxiter=maxiter,
            maxeval=cap,
            etol=opts.etol if n == 1 else 0.0,  # recovery aims at ftol alone
            table_max=opts.table_max if n == 1 else table_max,  # the same tables throughout
            timeout=None if opts.timeout is None else opts.timeout - lammps_seconds,
        )
        if n > 1 and style in DAMPED:
            run_opts = dataclasses.replace(run_opts, timestep=stable_timestep(judged, network, x))
        if n > 1:
            logger.info("LAMMPS recovery attempt %d (%d nodes): %s, line %s, %s; from |F|_2 = "
                        "%.3g (ftol %.3g), maxeval %d", n, network.n_nodes, style, line, why,
                        best["force_norm"], ftol, cap)  # fmt: skip
        try:
            out = _attempt(sub, network, springs, x, ftol, run_opts)
        except LammpsError as error:
            if n == 1:
                raise _damped_hint(error, opts, springs, network, x) from error
            message = str(error).split("\n(LAMMPS log kept at", 1)[0].splitlines()[0]
            attempts.append(_record(n, run_opts, why, 0, 0, f"LAMMPS error: {message}", None))
            logger.warning("LAMMPS recovery attempt %d failed: %s", n, message)
            logs.append(parallel.on_root(_read_if_there, sub / LOG_FILE))
            note = "a recovery attempt failed"
            break
        for stage, seconds in out["timings"].items():
            timings[stage] += seconds
        lammps_seconds += out["timings"]["lammps"]
        logs.append(out["log"])
        written, stats = out["written"], out["stats"]
        if judged is None:
            types = written["types"]
            judged = types.springs(network) if types.max_relative_error > 0 else springs
            table_max = written["table_max"]
            _, _, start_norm = interior_force(judged, network, start)
            previous = start_norm
        x_reached = out["atoms"]["positions"]
        _, _, force_norm = interior_force(judged, network, x_reached)
        used_iterations += stats.iterations
        used_evaluations += stats.evaluations
        attempts.append(
            _record(n, run_opts, why, stats.iterations, stats.evaluations, stats.stop_reason,
                    force_norm, folder=None if own_folder else str(sub))
        )  # fmt: skip
        out["force_norm"] = force_norm
        logger.debug("LAMMPS attempt %d: %s, %d iterations, %d evaluations, |F|_2 = %.3g "
                     "(ftol %.3g): %s", n, style, stats.iterations, stats.evaluations,
                     force_norm, ftol, stats.stop_reason)  # fmt: skip
        if best is None or force_norm < best["force_norm"]:
            best = out
        if force_norm <= ftol or not opts.recover:
            break
        stop = stats.stop_reason
        if used_iterations >= opts.maxiter or used_evaluations >= opts.maxeval:
            break  # the caller's budget is spent: reported as it is
        if stop == "walltime limit reached" or (
            opts.timeout is not None and lammps_seconds >= opts.timeout
        ):
            break
        floor = force_floor(judged, network, best["atoms"]["positions"])
        if best["force_norm"] <= floor:
            note = f"the residual is at the round-off floor (~{floor:.2g}): no further attempt"
            break
        if n >= MAX_ATTEMPTS:
            note = f"{MAX_ATTEMPTS} attempts made"
            break
        progress = previous / force_norm if force_norm > 0 else np.inf
        style, why = _next_style(attempts, style, stop, progress)
        if style is None:
            note = why
            break
        if (
            line != "forcezero"
            and stop in LINE_SEARCH_FAILURES
            and style == attempts[-1]["min_style"]
        ):
            # The energy-based searches fail once the energy change of a step is below the
            # round-off of the total energy (large networks: 1e5 nodes quartic, 1e6 harmonic,
            # measured); forcezero looks for the zero of the force instead.
            line, why = "forcezero", f"{why}, line search forcezero"
        previous = min(previous, force_norm)
        x = best["atoms"]["positions"]  # never restart from a worse point

    if own_folder:
        parallel.on_root(shutil.rmtree, folder, ignore_errors=True)
    written, thermo, bonds = best["written"], best["thermo"], best["bonds"]
    used = asdict(opts) | {"bond_style": written["style"], "n_bond_types": written["types"].n_types}
    used["stiffness_binning_error"] = written["types"].max_relative_error
    used["workdir"] = None if own_folder else str(folder)
    if written["table_max"] is not None:
        used["table_max"] = written["table_max"]
        used["table_energy_error_bound"] = float(written["table_error"].sum())
    used["attempts"] = attempts
    types = written["types"]
    return {
        "simulated": types.springs(network) if types.max_relative_error > 0 else None,
        "positions": best["atoms"]["positions"],
        "energy": thermo["PotEng"],
        # Without per-bond output, relaxation.relax takes the tensions from springs.py.
        "bond_forces": None if bonds is None else bonds["tensions"],
        "extras": {"lammps": _lammps_extras(thermo)}
        | ({} if bonds is None else {"force_vectors": bonds["force_vectors"]}),
        "iterations": used_iterations,
        "evaluations": used_evaluations,
        "stop_reason": _stop_reason(attempts, note, used, best["force_norm"] <= ftol),
        "timings": timings,
        "options": used,
        "log": logs[0] if len(logs) == 1 else "\n".join(
            f"# ===== lmpnet attempt {a['attempt']}: {a['min_style']} ({a['why']}) =====\n{text}"
            for a, text in zip(attempts, logs, strict=True)
        ),
    }  # fmt: skip


def _record(n, opts, why, iterations, evaluations, stop, force_norm, folder=None) -> dict:
    record = {
        "attempt": n,
        "min_style": opts.min_style,
        "line": opts.line,
        "why": why,
        "iterations": int(iterations),
        "evaluations": int(evaluations),
        "force_norm": None if force_norm is None else float(force_norm),
        "stop_reason": stop,
        "maxeval": opts.maxeval,
        "folder": folder,
    }
    if opts.min_style in DAMPED:
        record["timestep"] = float(opts.timestep)
    return record


def _stop_reason(attempts: list[dict], note: str, used: dict, converged: bool) -> str:
    """LAMMPS's stop reason; with several attempts, each one's, in order; and what may help."""
    if len(attempts) == 1:
        text = attempts[0]["stop_reason"]
    else:
        text = "; ".join(
            f"{a['min_style']} ({a['why']}): {a['stop_reason']}"
            + (f", {a['iterations']} iterations, |F|_2 {a['force_norm']:.3g}"
               if a["force_norm"] is not None else "")
            for a in attempts
        )  # fmt: skip
    if note:
        text += f"; {note}"
    if "table_energy_error_bound" in used and not converged:
        # Splined energies that disagree with the (exact) forces derail line searches.
        text += (
            f"; bond_style table: energy spline error up to {used['table_energy_error_bound']:.3g}"
            " (class2 and harmonic are exact)"
        )
    return text
