# ruff: noqa: E402  (imports follow the one-thread environment set-up)
"""lmpnet's LAMMPS path against peer solvers, at equal accuracy.

Install the peers first (the benchmark runs without them and says so in its tables). jax-md
runs in the benchmark's own process, so it goes into the environment that has lmpnet (and
LAMMPS's Python module)::

    .venv/bin/pip install jax-md==0.2.29 jax==0.10.2 jaxlib==0.10.2   # CPU wheels
    apt-get install -y python3-petsc4py python3-numpy python3-scipy   # Debian 12: PETSc 3.18.5

Debian's petsc4py runs under the system ``/usr/bin/python3`` (not the venv) once ``PETSC_DIR``
names its PETSc build; the benchmark takes ``$PETSC_DIR``, else ``--petsc-dir``, else the first
``/usr/lib/petscdir/*/*-real`` that holds petsc4py.

Networks: class II (seed 1) at the paper's size (50 x 58 = 2900 nodes) and at 316 x 316 =
99856 nodes, both spring laws. Solvers, every one starting from the network's
``start_positions`` (its positions with the held nodes at their ``held_positions``, the lattice
sites) with the held nodes held there (except the second LAMMPS row):

- **LAMMPS (cg)**: ``lmpnet.relax(net, law, "lammps", ftol=tol)``, lmpnet's defaults (cg, exact
  bond styles, per-bond output, recovery); the whole call is timed (data file, LAMMPS, parsing
  and lmpnet's residual check).
- **LAMMPS (start=harmonic)**: the same with ``start="harmonic"``: LAMMPS starts from the exact
  minimum of the harmonic (``c2``, zero rest length) springs, one sparse LU (scipy) inside the
  relax call, so counted in its time (``timings["start"]``, reported). Every lmpnet run is
  cold: the reference engine's cache of LU factors (``lmpnet.engines.reference._LU``, which
  would hand the yardstick's factorization to this start and to the exact solve) is emptied
  before it, as the peers factorize in every run. For the harmonic law
  that start is the answer (the yardstick is the same LU) and LAMMPS only confirms it.
- **exact sparse solve** (harmonic): ``lmpnet.relax(net, "harmonic", "reference")``, one sparse
  LU of the interior Laplacian (scipy); the whole call. For the quartic law the same engine's
  Newton method (``ftol=tol``) is shown for comparison.
- **PETSc SNES**: ``-snes_type newtonls -snes_linesearch_type bt -ksp_type preonly -pc_type lu``
  with ``-snes_atol tol -snes_rtol 0 -snes_stol 0``, under the system Python in a subprocess
  (``_petsc_peer.py``, its docstring has the details): the residual is the gradient of the
  energy over the interior coordinates, the Jacobian the sparse Hessian, both assembled in numpy
  by the peer itself. Two LU factorizations: PETSc's own (``-pc_factor_mat_solver_type petsc``,
  what ``-pc_type lu`` gives) and MUMPS, the fastest of the build's direct solvers (measured
  once at 1e5 nodes: petsc 9.9 s, umfpack 5.6, superlu 14.9, MUMPS 3.6 s per factorization).
  Timed inside the subprocess: the peer's set-up (sparsity pattern, matrix, SNES) plus
  ``snes.solve``; the interpreter start, ``import petsc4py`` and reading/writing the ``.npz``
  are reported separately and not counted.
- **jax-md FIRE**: ``jax_md.minimize.fire_descent`` on the CPU in float64, with a force function
  that is minus the gradient of the energy (``lmpnet.springs.spring_energy`` on jax arrays)
  *masked to zero on the held nodes* (with zero initial momenta the held nodes then never move);
  masking only their positions is run once for the record (harmonic, smallest network, 20000
  steps). The steps run in a jitted ``lax.while_loop`` until ``|F|_2 <= tol`` (chunks of 1000
  steps, so that a wall-time cap can stop it); the JIT compile is timed separately and not
  counted. Time step: ``dt_max`` is a fraction (0.5, 0.7, 0.9) of the stability limit
  ``2/sqrt(lambda)`` of velocity Verlet (``lambda``: a Gershgorin bound on the Hessian at the start,
  unit masses), ``dt_start = dt_max / 4`` (jax-md's own ratio), or jax-md's defaults (0.1, 0.4);
  the candidate with the fewest steps to ``|F|_2 <= 1e-10`` (the convergence rate) on the
  smallest network is used for every size of that law.

**Equal accuracy.** The error of a run is the largest node distance ``max_i |x_i - x_i^ref|``
(units of l_tri) from the yardstick, the reference engine (harmonic: the exact solve; quartic:
Newton at ftol 1e-11). Each solver's tolerance (``ftol`` / ``-snes_atol`` / FIRE's
``|F|_2``, the same 2-norm of the interior force vector for all) is scanned over 1e-3, 1e-4,
..., 1e-10 from loose to tight, and the loosest one whose error is <= the target (1e-6 l_tri)
is the setting timed. LAMMPS and reference runs are separate runs per tolerance; FIRE and SNES
are scanned along one run each, read off at the first step where ``|F|_2`` falls below each
tolerance (their iterates do not depend on the tolerance, which only decides where a run stops,
so the time to that step is the time of a run with that tolerance). The chosen settings are
then timed ``--repeats`` times (default 3 at 2900 nodes, 1 at 1e5, where the scan's own run is
reported), interleaved (every solver once, then every solver again), median. Wall and CPU
time (``time.process_time``; PETSc's inside its process) are both reported; the ratios are
peer / LAMMPS (> 1: LAMMPS is faster) and LAMMPS / exact solve, for each of the two LAMMPS
rows. The process (and with it the
PETSc subprocess and XLA's threads) is bound to one CPU (``--no-pin`` to not), so that no peer
runs on two cores at once: without it, jax-md's FIRE once took 37 s wall for 49 s of CPU time
at 1e5 nodes. Each run is capped at
``--cap`` seconds of wall time (FIRE, PETSc; LAMMPS through lmpnet's ``timeout``), and solvers
are skipped once the whole benchmark has used ``--budget`` seconds; both are reported.

Writes ``results/peers.md``, ``.json`` and ``.png`` (error against CPU time of every scanned
setting, the chosen ones starred); ``--quick`` (two small networks, ~1 minute) writes into
``results/quick/``.

    python benchmarks/peers.py            # 10 min on a quiet core, 20 min under load here
    python benchmarks/peers.py --quick
    python benchmarks/peers.py --from-json benchmarks/results/peers.json   # rewrite md/png
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

# One process on one core: BLAS, LAMMPS's OpenMP and XLA's thread pool on one thread (set
# before numpy and jax are imported); the PETSc subprocess inherits the same environment.
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
os.environ.setdefault(
    "XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
)
os.environ.setdefault("JAX_PLATFORMS", "cpu")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import argparse
import glob
import json
import math
import subprocess
import tempfile
import time
from importlib import metadata
from types import SimpleNamespace

import _common
import numpy as np
from _common import fmt, markdown_table, median, save_json, timed

import lmpnet
from lmpnet.engines import reference
from lmpnet.relaxation import force_floor, interior_force
from lmpnet.springs import Springs, spring_energy

KIND = "II"
SEED = 1
LAWS = ("harmonic", "quartic")
TARGET = 1e-6
"""The accuracy asked of every solver: largest node distance from the yardstick, in l_tri."""
GRID = tuple(10.0**-k for k in range(3, 11))
"""Tolerances scanned, loose to tight."""
YARDSTICK_FTOL = 1e-11
SIZES = {"full": ((50, 58), (316, 316)), "quick": ((20, 22), (30, 34))}
DEFAULT_REPEATS = {"full": (3, 1), "quick": (1, 1)}
FIRE_CHUNK = 1000
FIRE_MAX_STEPS = 10**7
FIRE_CANDIDATES = (("jax-md default", None), ("0.5 x limit", 0.5), ("0.7 x limit", 0.7),
                   ("0.9 x limit", 0.9))  # fmt: skip
PETSC_FACTORS = ("petsc", "mumps")
PETSC_MAX_IT = 20
PEER = Path(__file__).resolve().parent / "_petsc_peer.py"
SOLVERS = {
    "lammps": "lmpnet LAMMPS (cg)",
    "lammps-harmonic": "lmpnet LAMMPS (start=harmonic)",
    "exact": "exact sparse solve (lmpnet reference, one LU)",
    "newton": "lmpnet reference Newton (scipy LU)",
    "petsc-petsc": "PETSc SNES newtonls + LU (petsc)",
    "petsc-mumps": "PETSc SNES newtonls + LU (MUMPS)",
    "fire": "jax-md FIRE (CPU, float64)",
}
LAMMPS_ROWS = ("lammps", "lammps-harmonic")
"""lmpnet's LAMMPS path, from the network's positions and from the harmonic start."""
COLORS = {"lammps": "#1f77b4", "lammps-harmonic": "#17becf", "exact": "#2ca02c",
          "newton": "#2ca02c", "petsc-petsc": "#d62728", "petsc-mumps": "#ff7f0e",
          "fire": "#9467bd"}  # fmt: skip


# -- the problem and its yardstick ------------------------------------------------------------


def node_error(x: np.ndarray, ref: np.ndarray) -> float:
    """Largest node distance ``max_i |x_i - ref_i|``."""
    return float(np.linalg.norm(np.asarray(x) - ref, axis=1).max())


def stability_limit(springs: Springs, net) -> float:
    """``2 / sqrt(lambda)``: velocity Verlet's stable step for unit masses at the start, with
    ``lambda`` the Gershgorin bound of :meth:`lmpnet.springs.Springs.hessian_bound`."""
    return float(2.0 / np.sqrt(springs.hessian_bound(net.start_positions)))


class Case:
    """One network and law: the springs, the yardstick positions, a judge for any positions."""

    def __init__(self, nx: int, ny: int, law: str):
        self.nx, self.ny, self.law = nx, ny, law
        self.net = lmpnet.make_network(KIND, SEED, nx=nx, ny=ny)
        self.springs = Springs.of(self.net, law)
        ref, wall, cpu = timed(lmpnet.relax, self.net, law, "reference", ftol=YARDSTICK_FTOL,
                               strict=False)  # fmt: skip
        self.ref = np.array(ref.positions)
        self.yardstick = {
            "method": ref.options.get("method"),
            "ftol": YARDSTICK_FTOL,
            "force_norm": ref.force_norm,
            "force_floor": ref.force_floor,
            "iterations": ref.iterations,
            "stop_reason": ref.stop_reason,
            "wall": wall,
            "cpu": cpu,
        }

    @property
    def label(self) -> str:
        return f"{self.net.n_nodes} nodes, {self.law}"

    def point(self, tol, wall, cpu, iterations, x, status="ok", **extra) -> dict:
        """A measured run: its clocks and what springs.py says about its positions."""
        _, _, norm = interior_force(self.springs, self.net, np.asarray(x))
        return {
            "tol": tol,
            "wall": wall,
            "cpu": cpu,
            "iterations": int(iterations),
            "error": node_error(x, self.ref),
            "force_norm": norm,
            "status": status,
            **extra,
        }


# -- lmpnet's engines -------------------------------------------------------------------------


def lmpnet_run(case: Case, engine: str, tol: float, cap: float, start="positions") -> dict:
    """One timed ``lmpnet.relax``, cold: the reference engine's cache of ``L_II`` factors is
    emptied first, else the yardstick's factorization would be reused by the harmonic start and
    the exact solve (and only their solves timed), while the peers factorize every run."""
    reference._LU.clear()
    options = {"timeout": cap} if engine == "lammps" else {}
    r, wall, cpu = timed(lmpnet.relax, case.net, case.law, engine, ftol=tol, strict=False,
                         start=start, **options)  # fmt: skip
    status = "ok"
    if "walltime" in r.stop_reason or "timeout" in r.stop_reason:
        status = "wall cap"
    return case.point(tol, wall, cpu, r.iterations, r.positions, status,
                      converged=r.converged, engine_seconds=r.timings.get("total"),
                      start_seconds=r.timings.get("start"),
                      attempts=len(r.options.get("attempts", ())) or None)  # fmt: skip


# -- jax-md FIRE ------------------------------------------------------------------------------


def load_jax():
    """The jax modules, or None and why not."""
    try:
        import jax

        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp
        from jax_md import minimize, space
    except Exception as error:  # ImportError, or an install that fails on import
        return None, f"{type(error).__name__}: {error}"
    versions = {name: _version(name) for name in ("jax", "jaxlib", "jax-md")}
    versions["devices"] = str(jax.devices())
    return SimpleNamespace(jax=jax, jnp=jnp, minimize=minimize, space=space), versions


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "?"


class Fire:
    """jax-md's FIRE on one case, compiled once (compile timed, not counted in the runs)."""

    def __init__(self, jx, case: Case, dt_start: float, dt_max: float, mask_forces=True):
        jax, jnp = jx.jax, jx.jnp
        net, s = case.net, case.springs
        i, j = jnp.asarray(net.edges[:, 0]), jnp.asarray(net.edges[:, 1])
        c2, c4, lt = (jnp.asarray(a) for a in (s.c2, s.c4, s.lt))
        held = jnp.asarray(net.boundary)[:, None]

        def energy(r):
            d = r[j] - r[i]
            return jnp.sum(spring_energy(jnp.sqrt(jnp.sum(d * d, axis=1)), c2, c4, lt))

        gradient = jax.grad(energy)

        def force(r):  # masked: held nodes feel no force (and so keep zero momentum)
            return jnp.where(held, 0.0, -gradient(r))

        _, shift = jx.space.free()
        if not mask_forces:  # the wrong way, for the record: only the positions are masked

            def force(r):
                return -gradient(r)

            def shift(r, dr, **kwargs):
                return r + jnp.where(held, 0.0, dr)

        init, apply = jx.minimize.fire_descent(force, shift, dt_start=dt_start, dt_max=dt_max)

        def run(state, tol, limit):
            def going(carry):
                return (carry[1] < limit) & (carry[2] > tol * tol)

            def step(carry):
                state = apply(carry[0])
                return state, carry[1] + 1, jnp.sum(state.force**2)

            return jax.lax.while_loop(going, step, (state, 0, jnp.sum(state.force**2)))

        self.jnp = jnp
        self.case = case
        self.dt_start, self.dt_max = dt_start, dt_max
        self.start = jnp.asarray(net.start_positions)

        def compile_all():
            init_c = jax.jit(init).lower(self.start).compile()
            state = init_c(self.start)
            run_c = jax.jit(run).lower(state, 1e-6, 10).compile()
            return init_c, run_c, state

        (self._init, self._run, state), self.compile_wall, self.compile_cpu = timed(compile_all)
        inner = net.interior
        reference = s.forces(net.start_positions)[inner]
        self.port_error = float(
            np.abs(np.asarray(state.force)[inner] - reference).max() / np.abs(reference).max()
        )

    def checkpoints(self, tols, cap: float):
        """Run once from the start; yield ``(point, positions)`` at each tolerance in turn.

        The clocks stop while the caller looks at a checkpoint. The run ends at the first
        tolerance not reached (wall cap or divergence; its point says which).
        """
        paused_wall = paused_cpu = 0.0
        t0, c0 = time.perf_counter(), time.process_time()
        state = self._init(self.start)
        steps = 0
        for tol in tols:
            status = "ok"
            while True:
                limit = min(FIRE_CHUNK, FIRE_MAX_STEPS - steps)
                state, k, fsq = self._run(state, tol, limit)
                steps += int(k)
                fsq = float(fsq)
                if not math.isfinite(fsq):
                    status = "diverged"
                    break
                if fsq <= tol * tol:
                    break
                if steps >= FIRE_MAX_STEPS:
                    status = "step cap"
                    break
                if time.perf_counter() - t0 - paused_wall > cap:
                    status = "wall cap"
                    break
            x = np.asarray(state.position)
            wall = time.perf_counter() - t0 - paused_wall
            cpu = time.process_time() - c0 - paused_cpu
            p0, q0 = time.perf_counter(), time.process_time()
            if status == "diverged":
                point = {
                    "tol": tol,
                    "wall": wall,
                    "cpu": cpu,
                    "iterations": steps,
                    "error": float("nan"),
                    "force_norm": float("nan"),
                    "status": status,
                }
            else:
                point = self.case.point(tol, wall, cpu, steps, x, status)  # fmt: skip
            yield point
            paused_wall += time.perf_counter() - p0
            paused_cpu += time.process_time() - q0
            if status != "ok":
                return

    def run(self, tol: float, cap: float) -> dict:
        return next(iter(self.checkpoints((tol,), cap)))


# -- PETSc ------------------------------------------------------------------------------------


def find_petsc(python: str, petsc_dir: str | None):
    """``(environment, versions)`` for running ``_petsc_peer.py``, or ``(None, reason)``."""
    if not Path(python).exists():
        return None, f"no system Python at {python}"
    candidates = [petsc_dir] if petsc_dir else []
    candidates += sorted(glob.glob("/usr/lib/petscdir/*/*-real"), reverse=True)
    candidates += ["/usr/lib/petsc"]
    candidates = [c for c in candidates if c and glob.glob(f"{c}/lib/python3*/**/petsc4py",
                                                           recursive=True)]  # fmt: skip
    if not candidates:
        return None, "no PETSc build with petsc4py under /usr/lib/petscdir (python3-petsc4py)"
    env = dict(os.environ, PETSC_DIR=candidates[0])
    probe = ("import sys, petsc4py, numpy; petsc4py.init([]); from petsc4py import PETSc; "
             "print('.'.join(map(str, PETSc.Sys.getVersion())), petsc4py.__version__, "
             "numpy.__version__, sys.version.split()[0])")  # fmt: skip
    try:
        out = subprocess.run([python, "-c", probe], env=env, capture_output=True, text=True,
                             timeout=120)  # fmt: skip
    except (OSError, subprocess.TimeoutExpired) as error:
        return None, f"{python} failed: {error}"
    if out.returncode:
        last = (out.stderr.strip().splitlines() or ["?"])[-1]
        return None, f"petsc4py does not import under {python}: {last}"
    petsc, petsc4py, numpy, version = out.stdout.split()
    versions = {"python": f"{python} {version}", "PETSC_DIR": candidates[0], "petsc": petsc,
                "petsc4py": petsc4py, "numpy": numpy}  # fmt: skip
    return env, versions


class Petsc:
    """SNES Newton + LU through ``_petsc_peer.py`` in a subprocess."""

    def __init__(self, env: dict, python: str, factor: str, case: Case, folder: Path):
        self.env, self.python, self.factor, self.case = env, python, factor, case
        self.folder = folder

    def solve(self, atol: float, record: bool, cap: float) -> dict:
        s, net = self.case.springs, self.case.net
        path_in, path_out = self.folder / "in.npz", self.folder / "out.npz"
        path_out.unlink(missing_ok=True)
        np.savez(path_in, start=net.start_positions, held=net.boundary, edges=net.edges, c2=s.c2,
                 c4=s.c4, lt=s.lt, atol=atol, max_it=PETSC_MAX_IT, factor=self.factor,
                 record=record)  # fmt: skip
        t0 = time.perf_counter()
        try:
            done = subprocess.run([self.python, str(PEER), str(path_in), str(path_out)],
                                  env=self.env, capture_output=True, text=True,
                                  timeout=cap)  # fmt: skip
        except subprocess.TimeoutExpired:
            return {"status": "wall cap", "process": time.perf_counter() - t0}
        process = time.perf_counter() - t0
        if done.returncode or not path_out.exists():
            last = (done.stderr.strip().splitlines() or ["?"])[-1]
            return {"status": f"failed: {last}", "process": process}
        with np.load(path_out) as data:
            out = {key: data[key] for key in data.files}
        out["status"] = "ok"
        out["process"] = process
        inside = float(out["import_wall"] + out["setup_wall"] + out["solve_wall"])
        out["overhead"] = process - inside  # interpreter start, npz read and write
        return out

    def _extra(self, out) -> dict:
        return {"not_counted": float(out["import_wall"] + out["overhead"]),
                "import": float(out["import_wall"]), "reason": int(out["reason"]),
                "assemble": float(out["assemble_wall"]),
                "function_evaluations": int(out["function_evaluations"])}  # fmt: skip

    def checkpoints(self, tols, cap: float):
        """One run to the tightest tolerance, read off at the first iterate below each."""
        out = self.solve(min(tols), record=True, cap=cap)
        if out["status"] != "ok":
            yield {"tol": max(tols), "wall": float("nan"), "cpu": float("nan"), "iterations": 0,
                   "error": float("nan"), "force_norm": float("nan"),
                   "status": out["status"]}  # fmt: skip
            return
        versions = {k: str(out[k]) for k in ("factor", "ordering", "petsc")}
        self.port = {"fnorm_start": float(out["fnorms"][0]), "versions": versions}
        fnorms = out["fnorms"]
        for tol in tols:
            below = np.flatnonzero(fnorms < tol)
            if not len(below):
                yield {"tol": tol, "wall": float("nan"), "cpu": float("nan"),
                       "iterations": len(fnorms) - 1, "error": float("nan"),
                       "force_norm": float(fnorms[-1]),
                       "status": f"not reached (SNES reason {int(out['reason'])})"}  # fmt: skip
                return
            k = int(below[0])
            wall = float(out["setup_wall"] + out["times"][k])
            cpu = float(out["setup_cpu"] + out["cpu_times"][k])
            yield self.case.point(tol, wall, cpu, k, out["iterates"][k], "ok",
                                  **self._extra(out))  # fmt: skip

    def run(self, tol: float, cap: float) -> dict:
        out = self.solve(tol, record=False, cap=cap)
        if out["status"] != "ok":
            return {"tol": tol, "wall": float("nan"), "cpu": float("nan"), "iterations": 0,
                    "error": float("nan"), "force_norm": float("nan"),
                    "status": out["status"]}  # fmt: skip
        wall = float(out["setup_wall"] + out["solve_wall"])
        cpu = float(out["setup_cpu"] + out["solve_cpu"])
        return self.case.point(tol, wall, cpu, int(out["iterations"]), out["positions"], "ok",
                               **self._extra(out))  # fmt: skip


# -- the scan and the timing ------------------------------------------------------------------


def scan(points) -> tuple[list[dict], int | None, str]:
    """Consume ``points`` (loose to tight) until one meets the target: (points, chosen, status)."""
    seen = []
    for p in points:
        seen.append(p)
        if p["status"] == "ok" and p["error"] <= TARGET:
            return seen, len(seen) - 1, "ok"
        if p["status"] != "ok":
            return seen, None, f"did not reach the target: {p['status']} at tol {p['tol']:g}"
    return seen, None, f"did not reach the target at any tol down to {GRID[-1]:g}"


def run_case(case: Case, tools: dict, args, clock) -> dict:
    """Scan every solver on one case, then time the chosen settings (interleaved repeats)."""
    law, cap = case.law, args.cap
    runners = {"lammps": (lambda tol: lmpnet_run(case, "lammps", tol, cap)),
               "lammps-harmonic": (lambda tol: lmpnet_run(case, "lammps", tol, cap,
                                                          start="harmonic"))}  # fmt: skip
    scans = {}
    if law == "harmonic":
        runners["exact"] = lambda tol: lmpnet_run(case, "reference", 1e-10, cap)  # ftol unused
    else:
        runners["newton"] = lambda tol: lmpnet_run(case, "reference", tol, cap)
    rows: dict[str, dict] = {}

    def skipped(key) -> bool:
        if clock() > args.budget:
            rows[key] = {"status": f"skipped: the benchmark's budget ({args.budget:.0f} s) "
                                   "was used up"}  # fmt: skip
            return True
        return False

    order = [k for k in ("lammps", "lammps-harmonic", "exact", "newton") if k in runners]
    for key in order:
        if skipped(key):
            continue
        if key == "exact":
            p = runners[key](None)
            p["tol"] = None
            p["error"] = 0.0  # the yardstick itself
            scans[key] = ([p], 0, "ok")
        else:
            scans[key] = scan(runners[key](tol) for tol in GRID)
        print(f"  {case.label}: {key} scanned ({_scan_note(scans[key])})", flush=True)

    for factor in PETSC_FACTORS:
        key = f"petsc-{factor}"
        if tools["petsc"] is None:
            rows[key] = {"status": f"not installed: {tools['petsc_reason']}"}
            continue
        if skipped(key):
            continue
        peer = Petsc(tools["petsc"], args.system_python, factor, case, tools["tmp"])
        scans[key] = scan(peer.checkpoints(GRID, cap))
        runners[key] = lambda tol, peer=peer: peer.run(tol, cap)
        rows[key] = {"port": getattr(peer, "port", None)}
        print(f"  {case.label}: {key} scanned ({_scan_note(scans[key])})", flush=True)

    if tools["jax"] is None:
        rows["fire"] = {"status": f"not installed: {tools['jax_reason']}"}
    elif not skipped("fire"):
        fire = make_fire(tools, case, cap)
        scans["fire"] = scan(fire.checkpoints(GRID, cap))
        runners["fire"] = lambda tol: fire.run(tol, cap)
        rows["fire"] = {"compile_wall": fire.compile_wall, "compile_cpu": fire.compile_cpu,
                        "dt_start": fire.dt_start, "dt_max": fire.dt_max,
                        "port_error": fire.port_error,
                        "dt_choice": tools["fire_choice"][law]["name"]}  # fmt: skip
        print(f"  {case.label}: fire scanned ({_scan_note(scans['fire'])})", flush=True)

    # timing: the chosen settings, every solver once per round
    chosen = {k: v[0][v[1]] for k, v in scans.items() if v[1] is not None}
    repeats = args.repeats_for(case)
    runs: dict[str, list[dict]] = {k: [] for k in chosen}
    if repeats == 1:
        runs = {k: [p] for k, p in chosen.items()}
    else:
        for r in range(repeats):
            for key, p in chosen.items():
                runs[key].append(runners[key](p["tol"]))
            print(f"  {case.label}: timing round {r + 1}/{repeats}", flush=True)

    for key, (points, index, status) in scans.items():
        row = rows.setdefault(key, {})
        row.update(status=status, scan=points, chosen=index)
        if index is not None:
            got = runs[key]
            row["runs"] = got
            first = got[0]
            row["result"] = {
                "tol": points[index]["tol"],
                "wall": median(p["wall"] for p in got),
                "cpu": median(p["cpu"] for p in got),
                "wall_runs": [p["wall"] for p in got],
                "iterations": first["iterations"],
                "error": max(p["error"] for p in got),
                "force_norm": first["force_norm"],
                "attempts": first.get("attempts"),
                "start_seconds": median(p.get("start_seconds") or float("nan") for p in got),
                "not_counted": median(p.get("not_counted", float("nan")) for p in got),
                "statuses": sorted({p["status"] for p in got}),
            }
    return {
        "nx": case.nx,
        "ny": case.ny,
        "n_nodes": case.net.n_nodes,
        "n_edges": case.net.n_edges,
        "law": law,
        "repeats": repeats,
        "yardstick": case.yardstick,
        "start_force_norm": interior_force(case.springs, case.net, case.net.start_positions)[2],
        "floor": force_floor(case.springs, case.net, case.ref),
        "rows": {k: rows[k] for k in SOLVERS if k in rows},
    }


def _scan_note(result) -> str:
    points, index, status = result
    if index is None:
        return status
    p = points[index]
    tol = "exact" if p["tol"] is None else f"tol {p['tol']:g}"
    return f"{tol}: error {p['error']:.1e}, {p['wall']:.2f} s"


def fire_candidates(case: Case):
    """``(name, dt_start, dt_max)`` of the FIRE time steps tried on the smallest network."""
    limit = stability_limit(case.springs, case.net)
    out = []
    for name, factor in FIRE_CANDIDATES:
        if factor is None:
            out.append((name, 0.1, 0.4))
        else:
            out.append((name, factor * limit / 4, factor * limit))
    return out, limit


def choose_fire(tools: dict, case: Case, cap: float) -> dict:
    """Try every FIRE time step on ``case``; the fewest steps to ``|F|_2 <= GRID[-1]`` wins.

    The convergence rate, not the steps to the target: which tolerance first meets the target
    is a matter of where the decades of the grid fall (a candidate can be lucky by one decade
    on the small network and need two more at 1e5 nodes), while the rate carries over. Steps,
    not seconds: every candidate costs the same per step, whatever the machine's load.
    """
    candidates, limit = fire_candidates(case)
    tried = []
    for name, dt_start, dt_max in candidates:
        fire = Fire(tools["jax"], case, dt_start, dt_max)
        points = list(fire.checkpoints(GRID, cap))
        met = next((p for p in points if p["status"] == "ok" and p["error"] <= TARGET), None)
        last = points[-1]
        end = last["iterations"] if last["status"] == "ok" and last["tol"] == GRID[-1] else None
        if met is None:
            status = f"did not reach the target ({last['status']} at tol {last['tol']:g})"
        elif end is None:
            status = f"{last['status']} at tol {last['tol']:g}"
        else:
            status = "ok"
        tried.append({"name": name, "dt_start": dt_start, "dt_max": dt_max, "status": status,
                      "tol": met and met["tol"], "wall": met and met["wall"],
                      "steps": met and met["iterations"], "steps_end": end,
                      "compile_wall": fire.compile_wall})  # fmt: skip
        print(f"  FIRE time step {name} ({dt_max:.3f}) on {case.label}: target at tol "
              f"{fmt(met and met['tol'], 'g')} in {fmt(met and met['iterations'], 'd')} steps; "
              f"{fmt(end, 'd')} steps to {GRID[-1]:g}; {status}", flush=True)  # fmt: skip
    ranked = sorted(tried, key=lambda t: (t["steps_end"] is None, t["steps_end"] or 0,
                                          t["steps"] is None, t["steps"] or 0))  # fmt: skip
    winner = ranked[0]
    factor = dict(FIRE_CANDIDATES)[winner["name"]]
    return {"tried": tried, "limit": limit, "name": winner["name"], "factor": factor,
            "network": case.label}  # fmt: skip


def position_mask_check(tools: dict, case: Case, steps: int) -> dict:
    """FIRE with the held nodes' positions masked but not their forces, ``steps`` steps.

    The issue's warning, measured: the held nodes' forces still enter FIRE's power ``F.P`` and
    its velocity mixing, so the interior does not settle.
    """
    choice = tools["fire_choice"][case.law]
    dt_max = 0.4 if choice["factor"] is None else choice["factor"] * stability_limit(
        case.springs, case.net)  # fmt: skip
    fire = Fire(tools["jax"], case, dt_max / 4, dt_max, mask_forces=False)
    norms = []
    state = fire._init(fire.start)
    for _ in range(10):
        state, _, _ = fire._run(state, 0.0, steps // 10)
        x = np.asarray(state.position)
        norms.append(interior_force(case.springs, case.net, x)[2])
    point = case.point(0.0, float("nan"), float("nan"), steps, x)
    held = np.abs(x[case.net.boundary] - case.net.start_positions[case.net.boundary]).max()
    return {"network": case.label, "steps": steps, "dt_max": dt_max, "error": point["error"],
            "force_norm": point["force_norm"], "force_norms": norms,
            "held_moved": float(held)}  # fmt: skip


def make_fire(tools: dict, case: Case, cap: float) -> Fire:
    choice = tools["fire_choice"][case.law]
    if choice["factor"] is None:
        return Fire(tools["jax"], case, 0.1, 0.4)
    dt_max = choice["factor"] * stability_limit(case.springs, case.net)
    return Fire(tools["jax"], case, dt_max / 4, dt_max)


def measure(args, tools: dict, clock) -> list[dict]:
    out = []
    for nx, ny in args.sizes:
        for law in args.laws:
            if clock() > args.budget:
                print(f"  {nx} x {ny} {law}: skipped (budget)", flush=True)
                out.append({"nx": nx, "ny": ny, "law": law, "skipped": True})
                continue
            case = Case(nx, ny, law)
            print(f"  {case.label}: yardstick {case.yardstick['wall']:.2f} s", flush=True)
            if tools["jax"] is not None and law not in tools["fire_choice"]:
                tools["fire_choice"][law] = choose_fire(tools, case, args.cap)
                if law == "harmonic" and "mask_check" not in tools:
                    steps = 2000 if args.quick else 20000
                    tools["mask_check"] = position_mask_check(tools, case, steps)
                    m = tools["mask_check"]
                    print(
                        f"  FIRE with only the positions masked, {steps} steps: |F|_2 "
                        f"{m['force_norm']:.2g}, error {m['error']:.2g}",
                        flush=True,
                    )
            out.append(run_case(case, tools, args, clock))
    return out


# -- output -----------------------------------------------------------------------------------


def _setting(key: str, row: dict) -> str:
    res = row.get("result")
    if res is None:
        return row.get("status", "—")
    if key == "exact":
        return "exact (one LU)"
    name = {"lammps": "ftol", "lammps-harmonic": "ftol", "newton": "ftol", "fire": "\\|F\\|₂ <=",
            "petsc-petsc": "snes_atol", "petsc-mumps": "snes_atol"}[key]  # fmt: skip
    return f"{name} {res['tol']:g}"


def _iterations(key: str, res: dict) -> str:
    unit = {"lammps": "cg iter.", "lammps-harmonic": "cg iter.", "exact": "solve",
            "newton": "Newton", "fire": "steps", "petsc-petsc": "Newton",
            "petsc-mumps": "Newton"}[key]  # fmt: skip
    runs = res.get("attempts") or 1
    return f"{res['iterations']} {unit}" + (f" ({runs} LAMMPS runs)" if runs > 1 else "")


def _notes(key: str, row: dict) -> str:
    """What a row's time leaves out (not counted) or includes that the others do not."""
    if key == "fire" and "compile_wall" in row:
        return f"not counted: JIT compile {row['compile_wall']:.2f}"
    res = row.get("result") or {}
    if key.startswith("petsc") and math.isfinite(res.get("not_counted", float("nan"))):
        return f"not counted: start + import + npz {res['not_counted']:.2f}"
    if key == "lammps-harmonic" and math.isfinite(res.get("start_seconds", float("nan"))):
        return f"counted: the harmonic start (one LU) {res['start_seconds']:.3f}"
    return ""


def ratio(a, b) -> float:
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b <= 0:
        return float("nan")
    return a / b


def _ratio_cell(res: dict | None, base: dict | None) -> str:
    """``wall (CPU)`` of ``res`` over ``base``; "—" when either is missing."""
    if res is None or base is None:
        return "—"
    return (f"{fmt(ratio(res['wall'], base['wall']), '.2f')} "
            f"({fmt(ratio(res['cpu'], base['cpu']), '.2f')})")  # fmt: skip


def case_table(case: dict) -> str:
    rows = case["rows"]
    bases = [k for k in LAMMPS_ROWS if k in rows]
    body = []
    for key, row in rows.items():
        res = row.get("result")
        if res is None:
            body.append([SOLVERS[key], _setting(key, row), *["—"] * (6 + len(bases))])
            continue
        body.append([
            SOLVERS[key],
            _setting(key, row),
            "0 (yardstick)" if key == "exact" else fmt(res["error"], ".1e"),
            fmt(res["force_norm"], ".1e"),
            _iterations(key, res),
            f"{res['wall']:.3f}",
            f"{res['cpu']:.3f}",
            *(_ratio_cell(res, rows[b].get("result")) for b in bases),
            _notes(key, row),
        ])  # fmt: skip
    header = ["solver", f"loosest setting with error <= {TARGET:g}", "error / l_tri",
              "\\|F\\|₂ (springs.py)", "iterations", "wall s", "CPU s",
              *(f"/ {SOLVERS[b].removeprefix('lmpnet ')}, wall (CPU)" for b in bases),
              "notes (s)"]  # fmt: skip
    return markdown_table(header, body, "llrrrrr" + "r" * len(bases) + "l")


def summary_table(cases: list[dict]) -> str:
    """One line per case and LAMMPS row: every peer over that row, that row over the exact solve."""
    body = []
    for case in cases:
        if case.get("skipped"):
            continue
        rows = case["rows"]
        for base in LAMMPS_ROWS:
            if base not in rows:
                continue  # an older JSON, without the harmonic start
            lmp = rows[base].get("result")

            def cell(key, inverse=False, rows=rows, lmp=lmp, base=base):
                row = rows.get(key)
                if row is None:
                    return "n/a"
                res = row.get("result")
                if res is None:
                    return row.get("status", "—")
                if lmp is None:
                    return rows[base].get("status", "—")
                return _ratio_cell(lmp, res) if inverse else _ratio_cell(res, lmp)

            lammps = "—" if lmp is None else (f"{lmp['wall']:.3f} ({lmp['cpu']:.3f}), ftol "
                                              f"{lmp['tol']:g}")  # fmt: skip
            exact = cell("exact", inverse=True) if "exact" in rows else "n/a"
            body.append([f"{case['n_nodes']}", case["law"], SOLVERS[base].removeprefix("lmpnet "),
                         lammps, cell("petsc-petsc"), cell("petsc-mumps"), cell("fire"),
                         exact])  # fmt: skip
    header = ["nodes", "law", "LAMMPS row", "LAMMPS wall (CPU) s", "PETSc LU (petsc) / LAMMPS",
              "PETSc LU (MUMPS) / LAMMPS", "jax-md FIRE / LAMMPS",
              "LAMMPS / exact solve"]  # fmt: skip
    return markdown_table(header, body, "rllrrrrr")


def scan_table(cases: list[dict]) -> str:
    body = []
    for case in cases:
        if case.get("skipped"):
            continue
        for key, row in case["rows"].items():
            for i, p in enumerate(row.get("scan") or ()):
                mark = "**chosen**" if i == row.get("chosen") else (
                    "yes" if p["status"] == "ok" and p["error"] <= TARGET else p["status"]
                    if p["status"] != "ok" else "no")  # fmt: skip
                body.append([
                    f"{case['n_nodes']} {case['law']}",
                    SOLVERS[key],
                    "exact" if p["tol"] is None else f"{p['tol']:g}",
                    fmt(p["wall"], ".3f"),
                    fmt(p["cpu"], ".3f"),
                    str(p["iterations"]) + (f" ({p['attempts']} runs)"
                                            if (p.get("attempts") or 1) > 1 else ""),
                    "0" if key == "exact" else fmt(p["error"], ".1e"),
                    fmt(p["force_norm"], ".1e"),
                    mark,
                ])  # fmt: skip
    header = ["case", "solver", "tol", "wall s", "CPU s", "iterations", "error / l_tri",
              "\\|F\\|₂", f"error <= {TARGET:g}"]  # fmt: skip
    return markdown_table(header, body, "llrrrrrrl")


def fire_table(meta: dict) -> str:
    body = []
    for law, choice in meta.get("fire_choice", {}).items():
        for t in choice["tried"]:
            body.append([
                law,
                t["name"] + (" **(used)**" if t["name"] == choice["name"] else ""),
                f"{t['dt_start']:.4f}",
                f"{t['dt_max']:.4f}",
                fmt(t.get("steps_end"), "d"),
                fmt(t["tol"], "g"),
                fmt(t["steps"], "d"),
                fmt(t["wall"], ".3f"),
                t["status"] if t["status"] != "ok" else "",
            ])  # fmt: skip
    header = ["law", "time step", "dt_start", "dt_max", f"steps to \\|F\\|₂ <= {GRID[-1]:g}",
              "tol meeting the target", "steps to it", "wall s to it", "note"]  # fmt: skip
    return markdown_table(header, body, "llrrrrrrl")


def _mask_text(meta: dict) -> list[str]:
    m = meta.get("fire_mask_check")
    if not m:
        return []
    norms = ", ".join(f"{v:.2g}" for v in m["force_norms"])
    return [
        f"Masking only the positions of the held nodes (their forces left in), {m['network']}, "
        f"dt_max {m['dt_max']:.3f}: after {m['steps']} steps the interior |F|₂ is "
        f"{m['force_norm']:.2g} and the error {m['error']:.2g} l_tri (held nodes moved "
        f"{m['held_moved']:.2g}); |F|₂ every {m['steps'] // 10} steps: {norms}. With the forces "
        "masked (above) the same FIRE converges.",
        "",
    ]


def write_markdown(path: Path, cases: list[dict], meta: dict) -> None:
    tools = meta["tools"]
    jx = tools["jax"]
    jax_line = (f"jax {jx['jax']}, jaxlib {jx['jaxlib']}, jax-md {jx['jax-md']} ({jx['devices']})"
                if isinstance(jx, dict) else f"jax-md not installed: {jx}")  # fmt: skip
    petsc_line = (f"PETSc {tools['petsc']['petsc']}, petsc4py {tools['petsc']['petsc4py']}, "
                  f"numpy {tools['petsc']['numpy']} under {tools['petsc']['python']}, PETSC_DIR="
                  f"{tools['petsc']['PETSC_DIR']}"
                  if isinstance(tools["petsc"], dict) else f"PETSc not available: "
                  f"{tools['petsc']}")  # fmt: skip
    text = [
        "# lmpnet's LAMMPS path against peer solvers, at equal accuracy",
        "",
        f"Written by `benchmarks/peers.py{' --quick' if meta['quick'] else ''}` on {meta['date']} "
        f"({meta['machine']}; load average at the end {meta['load_end']:.2f}). Class {KIND}, "
        f"seed {SEED}. Target: largest node error <= {TARGET:g} l_tri against the reference "
        f"engine (harmonic: exact solve; quartic: Newton at ftol {YARDSTICK_FTOL:g}); every "
        f"solver at the loosest tolerance of {GRID[0]:g} ... {GRID[-1]:g} that meets it. Times: "
        "seconds, median of the repeats (see each case). The whole run took "
        f"{meta['seconds']:.0f} s (cap per run {meta['cap']:.0f} s, budget "
        f"{meta['budget']:.0f} s). "
        + (
            f"The process was bound to CPU {meta['pinned_cpu']}. "
            if meta.get("pinned_cpu") is not None
            else "The process was not bound to one CPU. "
        )
        + _common.calibration_text(meta),
        "",
        f"Peers: {jax_line}; {petsc_line}.",
        "",
        "## Ratios",
        "",
        "Wall (CPU) time of the peer over lmpnet's LAMMPS relax, each at its loosest setting that "
        "meets the target (> 1: LAMMPS is faster); last column: LAMMPS over the exact sparse "
        "solve (<= 2: LAMMPS within 2x of it). Two lines per case, one per LAMMPS row: `LAMMPS "
        "(cg)` starts from the network's positions, `LAMMPS (start=harmonic)` from the exact "
        'minimum of the harmonic springs (`lmpnet.relax(..., start="harmonic")`, one sparse LU, '
        "counted in its time).",
        "",
        summary_table(cases),
        "",
    ]
    for case in cases:
        if case.get("skipped"):
            text += [f"## {case['nx']} x {case['ny']}, {case['law']}: skipped (budget)", ""]
            continue
        y = case["yardstick"]
        notes = []
        fire = case["rows"].get("fire", {})
        if "port_error" in fire:
            notes.append(f"jax force at the start vs springs.py: max relative difference "
                         f"{fire['port_error']:.1e}; FIRE dt_start {fire['dt_start']:.4f}, "
                         f"dt_max {fire['dt_max']:.4f} ({fire['dt_choice']})")  # fmt: skip
        for key in ("petsc-petsc", "petsc-mumps"):
            port = case["rows"].get(key, {}).get("port")
            if port:
                notes.append(f"{key}: SNES |F|₂ at the start {port['fnorm_start']:.12g} "
                             f"(springs.py {case['start_force_norm']:.12g})")  # fmt: skip
        text += [
            f"## {case['n_nodes']} nodes ({case['nx']} x {case['ny']}, {case['n_edges']} "
            f"springs), {case['law']}",
            "",
            f"Yardstick: reference {y['method']}, |F|₂ {y['force_norm']:.1e} (round-off floor "
            f"{y['force_floor']:.1e}), {y['iterations']} iteration(s), {y['wall']:.2f} s. "
            f"Timed runs per setting: {case['repeats']}. " + "; ".join(notes) + ".",
            "",
            case_table(case),
            "",
        ]
    text += [
        "## FIRE time step",
        "",
        "Tried on the smallest network of each law (the limit is velocity Verlet's `2/sqrt("
        "lambda)` with a Gershgorin bound of the start's Hessian, unit masses); the one with the "
        f"fewest steps to |F|₂ <= {GRID[-1]:g} (the convergence rate) is used at every size of "
        "that law.",
        "",
        fire_table(meta),
        "",
        *_mask_text(meta),
        "## Every scanned setting",
        "",
        "LAMMPS and the reference engine: one run per tolerance; FIRE and SNES: one run each, "
        "read off where |F|₂ first falls below each tolerance. The scan stops at the first "
        "tolerance that meets the target.",
        "",
        scan_table(cases),
        "",
    ]
    path.write_text("\n".join(text))


def plot(path: Path, cases: list[dict]) -> None:
    """Error against CPU time of every scanned setting; one panel per case (sizes x laws).

    CPU time, not wall: on the shared machine the wall time of a run also counts the time it
    waited for a core (both are in the tables). Errors of 0 are drawn at 1e-16.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    cases = [c for c in cases if not c.get("skipped")]
    if not cases:
        return
    sizes = sorted({c["n_nodes"] for c in cases})
    laws = [law for law in LAWS if any(c["law"] == law for c in cases)]
    fig, axes = plt.subplots(len(sizes), len(laws), figsize=(5.2 * len(laws),
                             3.4 * len(sizes) + 0.6), squeeze=False)  # fmt: skip
    for ax in axes.ravel():
        ax.set_visible(False)
    for case in cases:
        ax = axes[sizes.index(case["n_nodes"]), laws.index(case["law"])]
        ax.set_visible(True)
        for key, row in case["rows"].items():
            pts = [p for p in row.get("scan") or () if math.isfinite(p["cpu"])]
            if not pts:
                continue
            t = [p["cpu"] for p in pts]
            e = [max(p["error"], 1e-16) if math.isfinite(p["error"]) else np.nan for p in pts]
            ax.plot(t, e, "o-", color=COLORS[key], ms=3, lw=1, label=SOLVERS[key])
            res = row.get("result")
            if res is not None:
                ax.plot(res["cpu"], max(res["error"], 1e-16), "*", color=COLORS[key], ms=12,
                        mec="black", mew=0.5)  # fmt: skip
        ax.axhline(TARGET, color="grey", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("CPU time (s)")
        ax.set_ylabel("max node error / l_tri")
        ax.set_title(f"class {KIND}, {case['n_nodes']} nodes, {case['law']}", fontsize=9)
    handles, labels = [], []
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / (3.4 * len(sizes) + 0.6)))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="small networks, one run (~1 min)")
    p.add_argument(
        "--repeats",
        type=int,
        default=None,
        help="timed runs per chosen setting (default 3 at 2900 nodes, 1 at 1e5)",
    )
    p.add_argument("--laws", nargs="+", default=list(LAWS), choices=LAWS)
    p.add_argument("--sizes", nargs="+", default=None, help="NXxNY, e.g. 50x58 316x316")
    p.add_argument(
        "--cap",
        type=float,
        default=None,
        help="wall seconds per run of a solver (default 300, quick 60)",
    )
    p.add_argument(
        "--budget",
        type=float,
        default=None,
        help="skip solvers after this many seconds (default 2400, quick 300)",
    )
    p.add_argument("--system-python", default="/usr/bin/python3", help="Python with petsc4py")
    p.add_argument("--petsc-dir", default=os.environ.get("PETSC_DIR"))
    _common.add_output_arguments(p)
    p.add_argument(
        "--no-pin", action="store_true", help="do not bind the process (and PETSc's) to one CPU"
    )
    args = p.parse_args(argv)
    out = _common.output_folder(args)
    if args.from_json:
        data = json.loads(args.from_json.read_text())
        cases, meta = data["cases"], data["meta"]
    else:
        mode = "quick" if args.quick else "full"
        if args.sizes:
            args.sizes = [tuple(int(v) for v in s.lower().split("x")) for s in args.sizes]
        else:
            args.sizes = list(SIZES[mode])
        args.cap = args.cap or (60.0 if args.quick else 300.0)
        args.budget = args.budget or (300.0 if args.quick else 2400.0)
        smallest = min(nx * ny for nx, ny in args.sizes)

        def repeats_for(case, args=args, mode=mode):
            if args.repeats:
                return args.repeats
            small, large = DEFAULT_REPEATS[mode]
            return small if case.nx * case.ny == smallest else large

        args.repeats_for = repeats_for
        pinned = None if args.no_pin else _common.pin_to_one_core()  # before jax's threads
        jx, jax_info = load_jax()
        env, petsc_info = find_petsc(args.system_python, args.petsc_dir)
        meta = {
            "quick": args.quick,
            "machine": _common.machine(),
            "date": time.strftime("%Y-%m-%d %H:%M"),
            "target": TARGET,
            "grid": GRID,
            "cap": args.cap,
            "budget": args.budget,
            "tools": {"jax": jax_info, "petsc": petsc_info},
            "pinned_cpu": pinned,
        }
        print(f"jax-md: {jax_info}\nPETSc: {petsc_info}", flush=True)
        meta["calibration_start"] = _common.calibrate()
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="lmpnet-peers-") as tmp:
            tools = {"jax": jx, "jax_reason": jax_info, "petsc": env, "petsc_reason": petsc_info,
                     "tmp": Path(tmp), "fire_choice": {}}  # fmt: skip
            cases = measure(args, tools, lambda: time.perf_counter() - t0)
        meta["fire_choice"] = tools["fire_choice"]
        meta["fire_mask_check"] = tools.get("mask_check")
        meta["seconds"] = time.perf_counter() - t0
        meta["load_end"] = _common.load_average()
        meta["calibration_end"] = _common.calibrate()
        save_json(out / "peers.json", {"meta": meta, "cases": cases})
    write_markdown(out / "peers.md", cases, meta)
    plot(out / "peers.png", cases)
    written = ".png" if args.from_json else ".json and .png"
    print(f"wrote {out / 'peers.md'}, {written} (the run took {meta['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
