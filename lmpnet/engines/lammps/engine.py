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
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

import lmpnet
from lmpnet.engines.lammps.datafile import bond_types, write_data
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
from lmpnet.springs import LAMMPS_STYLES, Springs

__all__ = ["MIN_STYLES", "LammpsOptions", "evaluate", "relax", "run_deck", "write_relax_deck"]

MIN_STYLES = ("cg", "hftn", "sd", "fire", "quickmin")
LINE_SEARCHES = ("quadratic", "backtrack", "forcezero")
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
        etol: ``minimize`` energy tolerance (0: off; a poor criterion, LAMMPS-NOTES.md).
        maxiter: ``minimize`` iteration limit.
        maxeval: ``minimize`` force-evaluation limit.
        line: line search of cg/sd (``min_modify line``).
        dmax: largest move of any atom in one line-search step (``min_modify dmax``).
        timestep: time step of the damped-dynamics styles fire and quickmin.
        bond_style: harmonic law: ``harmonic`` (default) or ``table``; quartic law: ``class2``
            (default) or ``table``.
        table_points: rows per table section (``bond_style table spline N``).
        table_max: table end ``r_max``; default :func:`~lmpnet.engines.lammps.tables.table_range`.
        stiffness_bins: bin the per-bond stiffness into at most this many types per coefficient.
        workdir: folder for the files and the log; default a temporary folder, removed after a
            successful run and kept (its path in the error) after a failed one.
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

    def __post_init__(self) -> None:
        _choice("min_style", self.min_style, MIN_STYLES)
        _choice("line", self.line, LINE_SEARCHES)
        _number("etol", self.etol, lo=0.0)
        _number("dmax", self.dmax, lo=0.0, lo_open=True)
        _number("timestep", self.timestep, lo=0.0, lo_open=True)
        _integer("maxiter", self.maxiter, lo=1)
        _integer("maxeval", self.maxeval, lo=1)
        _integer("table_points", self.table_points, lo=2)
        if self.table_max is not None:
            _number("table_max", self.table_max, lo=0.0, lo_open=True)
        if self.stiffness_bins is not None:
            _integer("stiffness_bins", self.stiffness_bins, lo=1)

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


def write_relax_deck(
    folder: str | Path,
    network: Network,
    springs: Springs,
    start: np.ndarray,
    ftol: float,
    options: LammpsOptions,
    minimize: bool = True,
) -> dict:
    """Write data file, tables and ``relax.lmp`` into ``folder``; return what was written.

    With ``minimize=False`` the deck only evaluates energy and forces at ``start`` (``run 0``).

    The returned dict has ``deck`` (path), ``types`` (the :class:`BondTypes`), ``style``,
    ``table_max`` and ``table_error`` (per-bond energy error bound, tables only).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    style = options.style_for(springs.law)
    lengths = np.linalg.norm(springs.bond_vectors(start), axis=1)
    types = bond_types(springs, style, options.stiffness_bins)
    write_data(folder / DATA_FILE, network, start, types, title=f"lmpnet {springs.law} network")
    reach = table_range(lengths)
    written = {"types": types, "style": style, "table_max": None, "table_error": None}
    deck = Deck().add(
        "setup", version=lmpnet.__version__, kind=network.kind, seed=str(network.seed),
        n_nodes=network.n_nodes, n_edges=network.n_edges, n_types=types.n_types,
        law=springs.law, deck=DECK_FILE, data_file=DATA_FILE,
        bond_style=("table", "spline", options.table_points) if style == "table" else style,
    )  # fmt: skip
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
    deck.add("hold", skin=0.3, comm_cutoff=reach, thermo=0)
    if minimize and options.min_style in ("fire", "quickmin"):
        deck.add("timestep", timestep=options.timestep)
    if minimize:
        deck.add(
            "minimize", label="relax", min_style=options.min_style, dmax=options.dmax,
            line=options.line, etol=float(options.etol), ftol=float(ftol),
            maxiter=options.maxiter, maxeval=options.maxeval,
        )  # fmt: skip
    deck.add("output", label="relax")
    (folder / DECK_FILE).write_text(deck.text)
    written["deck"] = folder / DECK_FILE
    return written


def run_deck(folder: str | Path, deck: str | Path) -> tuple[dict, str]:
    """Run ``deck`` through the Python module with ``dir`` set to ``folder``.

    Returns the last thermo output (``PotEng`` not normalized, the virial pressure components
    ``c_virial[1]``, ``c_virial[2]``, ``c_virial[4]`` (xx, yy, xy), ``Lx``, ``Ly``) and the log
    text. A LAMMPS error becomes a :class:`~lmpnet.errors.LammpsError` with LAMMPS's message and
    the log path.
    """
    folder = Path(folder)
    log = folder / LOG_FILE
    lmp = lammps_class()(
        cmdargs=["-screen", "none", "-log", str(log), "-nocite", "-var", "dir", str(folder)]
    )
    try:
        lmp.file(str(deck))
        thermo = {name: float(value) for name, value in lmp.last_thermo().items()}
    except Exception as error:
        raise LammpsError(f"LAMMPS failed: {error}", log=str(log)) from error
    finally:
        lmp.close()
    return thermo, log.read_text()


def _read_outputs(folder: Path, network: Network, written: dict, log: Path) -> tuple[dict, dict]:
    atoms = read_atoms(folder / "relax.atoms", network.n_nodes)
    bonds = read_bonds(folder / "relax.bonds", network.edges)
    for name, value in (("positions", atoms["positions"]), ("bond forces", bonds["tensions"])):
        if not np.isfinite(value).all():
            raise LammpsError(f"LAMMPS returned non-finite {name}", log=str(log))
    if written["table_max"] is not None and bonds["lengths"].max() >= written["table_max"]:
        raise LammpsError(
            f"a bond reached {bonds['lengths'].max():.6g} >= table_max {written['table_max']:.6g}"
            ": LAMMPS read past its table; raise table_max",
            log=str(log),
        )
    return atoms, bonds


def evaluate(network: Network, springs: Springs, positions: np.ndarray, **options) -> dict:
    """LAMMPS's energy, node forces and per-bond data at ``positions``, without minimizing.

    Returns ``energy``, ``forces (N, 2)`` (held nodes read 0: ``fix setforce``), and the per-bond
    ``lengths``, ``vectors``, ``tensions``, ``energies`` of :func:`output.read_bonds`.
    """
    opts = LammpsOptions.from_kwargs(options)
    with tempfile.TemporaryDirectory(prefix="lmpnet-") as tmp:
        folder = Path(opts.workdir) if opts.workdir is not None else Path(tmp)
        written = write_relax_deck(folder, network, springs, positions, 1.0, opts, minimize=False)
        thermo, _ = run_deck(folder, written["deck"])
        atoms, bonds = _read_outputs(folder, network, written, folder / LOG_FILE)
    return {
        "energy": thermo["PotEng"],
        "forces": atoms["forces"],
        **bonds,
        "lammps": _lammps_extras(thermo),
        "options": written,
    }


def _lammps_extras(thermo: dict) -> dict:
    """LAMMPS's own virial pressure tensor and box, for the stress cross-check."""
    pxx, pyy, pxy = (thermo[f"c_virial[{i}]"] for i in (1, 2, 4))
    return {"pressure": np.array([[pxx, pxy], [pxy, pyy]]), "box": (thermo["Lx"], thermo["Ly"])}


def relax(network: Network, springs: Springs, start: np.ndarray, *, ftol: float, **options) -> dict:
    """Relax with LAMMPS ``minimize``; the engine half of :func:`lmpnet.relax`.

    Options are the fields of :class:`LammpsOptions`. Returns the engine dict of
    :func:`lmpnet.relaxation.relax` (positions, energy, bond_forces, iterations, ...).
    """
    opts = LammpsOptions.from_kwargs(options)
    timings = {}
    t = time.perf_counter()
    own_folder = opts.workdir is None
    folder = Path(tempfile.mkdtemp(prefix="lmpnet-")) if own_folder else Path(opts.workdir)
    written = write_relax_deck(folder, network, springs, start, ftol, opts)
    timings["write"] = time.perf_counter() - t

    t = time.perf_counter()
    thermo, log_text = run_deck(folder, written["deck"])
    timings["lammps"] = time.perf_counter() - t

    t = time.perf_counter()
    log = folder / LOG_FILE
    stats = read_minimize_stats(log_text)
    if not stats:
        raise LammpsError("the LAMMPS log has no minimization statistics", log=str(log))
    atoms, bonds = _read_outputs(folder, network, written, log)
    timings["parse"] = time.perf_counter() - t
    if own_folder:
        shutil.rmtree(folder, ignore_errors=True)
    used = asdict(opts) | {"bond_style": written["style"], "n_bond_types": written["types"].n_types}
    used["stiffness_binning_error"] = written["types"].max_relative_error
    used["workdir"] = None if own_folder else str(folder)
    if written["table_max"] is not None:
        used["table_max"] = written["table_max"]
        used["table_energy_error_bound"] = float(written["table_error"].sum())
    last = stats[-1]
    types = written["types"]
    return {
        "simulated": types.springs(network) if types.max_relative_error > 0 else None,
        "positions": atoms["positions"],
        "energy": thermo["PotEng"],
        "bond_forces": bonds["tensions"],
        "extras": {"lammps": _lammps_extras(thermo), "force_vectors": bonds["force_vectors"]},
        "iterations": last.iterations,
        "evaluations": last.evaluations,
        "stop_reason": last.stop_reason,
        "timings": timings,
        "options": used,
        "log": log_text,
    }
