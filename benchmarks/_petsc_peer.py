"""The PETSc peer of ``peers.py``: SNES Newton with a direct solver, in its own process.

Run by ``peers.py`` under the *system* Python (Debian's ``python3-petsc4py``, which is not in
lmpnet's venv and needs ``PETSC_DIR`` pointing at the PETSc build it was made for)::

    PETSC_DIR=/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real \
        python3 _petsc_peer.py in.npz out.npz

``in.npz`` holds the problem, written by ``peers.py``: ``start`` (N, 2) starting positions
(the held nodes stay there), ``held`` (N,) bool, ``edges`` (E, 2), the per-spring coefficients
``c2``, ``c4``, ``lt`` of ``lmpnet.springs.Springs`` and the solver settings ``atol`` (SNES
absolute tolerance on the 2-norm of the residual), ``max_it``, ``factor`` (PETSc's
``-pc_factor_mat_solver_type``) and ``record`` (keep every Newton iterate, for the tolerance
scan). Nothing from lmpnet is imported: the energy is ported from ``lmpnet.springs``,

    e(l) = c2 r^2 / 2 + c4 r^4 / 4,  r = l - lt      (spring_energy)
    t(l) = de/dl = c2 r + c4 r^3,  e''(l) = c2 + 3 c4 r^2,

and the unknowns are the interior coordinates ``u`` (x0, y0, x1, ... of the non-held nodes).
The residual is the gradient ``dE/du`` (minus lmpnet's interior forces), the Jacobian the
interior block of the Hessian, each spring adding ``K = g I + h d d^T`` (``g = t / l``,
``h = (e'' - g) / l^2``; for ``lt = 0``, ``g = c2 + c4 l^2`` and ``h = 2 c4`` exactly), as in
``Springs.hessian``. The Jacobian's sparsity pattern is built once (the peer's set-up); each
Newton step fills its values with one ``bincount``. The solver is
``-snes_type newtonls -snes_linesearch_type bt -ksp_type preonly -pc_type lu`` with
``-snes_atol atol -snes_rtol 0 -snes_stol 0``: SNES stops when ``|F|_2 < atol``.

``out.npz`` gets ``positions`` (N, 2), ``iterations``, ``reason`` (SNES converged reason),
``fnorms`` (|F|_2 after each iteration, the start first), ``times`` and ``cpu_times`` (wall and
CPU seconds into the solve at each of those, taken by the SNES monitor, i.e. next to the
convergence test that would stop a run with ``atol`` there), optionally ``iterates`` (the
positions at each of those), and the clocks, wall
and CPU: ``import`` (numpy and petsc4py, with ``PETSc`` initialized), ``setup`` (pattern,
matrix, vectors, SNES, options), ``solve`` (``snes.solve``: every residual and Jacobian
assembly, the LU factorizations and solves), ``assemble`` (residual and Jacobian callbacks
only, wall), and the versions.
"""

from __future__ import annotations

import time

_T0, _C0 = time.perf_counter(), time.process_time()

import sys  # noqa: E402

import numpy as np  # noqa: E402
import petsc4py  # noqa: E402

petsc4py.init([sys.argv[0]])
from petsc4py import PETSc  # noqa: E402

IMPORT_WALL, IMPORT_CPU = time.perf_counter() - _T0, time.process_time() - _C0


class Problem:
    """Residual and Jacobian of the spring energy over the interior coordinates."""

    def __init__(self, start, held, edges, c2, c4, lt):
        self.start = np.array(start, dtype=float)
        self.interior = ~np.asarray(held, dtype=bool)
        self.i, self.j = edges[:, 0].astype(np.int64), edges[:, 1].astype(np.int64)
        self.c2, self.c4, self.lt = (np.asarray(a, dtype=float) for a in (c2, c4, lt))
        self.zero_rest = self.lt == 0
        n = len(self.start)
        number = np.full(n, -1, dtype=np.int64)
        number[self.interior] = np.arange(int(self.interior.sum()))
        self.n_dof = 2 * int(self.interior.sum())
        # dofs of each spring's 4 coordinates (xi, yi, xj, yj), -1 where the node is held
        dof = np.stack([2 * number[self.i], 2 * number[self.i] + 1,
                        2 * number[self.j], 2 * number[self.j] + 1], axis=1)  # fmt: skip
        dof[number[self.j] < 0, 2:] = -1
        dof[number[self.i] < 0, :2] = -1
        rows = np.repeat(dof, 4, axis=1)  # (E, 16): row of entry (a, b) is dof[a]
        cols = np.tile(dof, (1, 4))  # col of entry (a, b) is dof[b]
        self.keep = ((rows >= 0) & (cols >= 0)).ravel()
        key = rows.ravel()[self.keep] * self.n_dof + cols.ravel()[self.keep]
        unique, self.slot = np.unique(key, return_inverse=True)  # sorted: CSR order
        self.nnz = len(unique)
        r = unique // self.n_dof
        self.indices = (unique % self.n_dof).astype(PETSc.IntType)
        self.indptr = np.zeros(self.n_dof + 1, dtype=PETSc.IntType)
        np.cumsum(np.bincount(r, minlength=self.n_dof), out=self.indptr[1:])
        self.assemble_seconds = 0.0

    def positions(self, u) -> np.ndarray:
        x = self.start.copy()
        x[self.interior] = np.asarray(u).reshape(-1, 2)
        return x

    def _bonds(self, u):
        x = self.positions(u)
        d = x[self.j] - x[self.i]
        l = np.sqrt(np.einsum("ij,ij->i", d, d))
        # g = t / l, exact and finite at l = 0 for lt = 0: c2 + c4 l^2 (as Springs does)
        g = self.c2 + self.c4 * l * l
        if not self.zero_rest.all():
            r = l - self.lt
            t = self.c2 * r + self.c4 * r**3
            np.divide(t, l, out=g, where=~self.zero_rest)
        return d, l, g

    def residual(self, u) -> np.ndarray:
        """``dE/du``: spring (i, j) contributes ``-g d`` to node i and ``+g d`` to node j."""
        d, _, g = self._bonds(u)
        pull = g[:, None] * d
        n = len(self.start)
        grad = np.empty((n, 2))
        for k in (0, 1):
            grad[:, k] = np.bincount(self.j, pull[:, k], n) - np.bincount(self.i, pull[:, k], n)
        return grad[self.interior].ravel()

    def jacobian_values(self, u) -> np.ndarray:
        d, l, g = self._bonds(u)
        h = 2.0 * self.c4
        if not self.zero_rest.all():
            r = l - self.lt
            curvature = self.c2 + 3.0 * self.c4 * r * r
            with np.errstate(divide="ignore", invalid="ignore"):
                h = np.where(self.zero_rest, h, (curvature - g) / (l * l))
        block = h[:, None, None] * d[:, :, None] * d[:, None, :]
        block[:, 0, 0] += g
        block[:, 1, 1] += g
        full = np.concatenate(
            [np.concatenate([block, -block], axis=2), np.concatenate([-block, block], axis=2)],
            axis=1,
        )  # (E, 4, 4)
        return np.bincount(self.slot, full.ravel()[self.keep], self.nnz)


def main(path_in: str, path_out: str) -> None:
    data = np.load(path_in)
    atol, max_it = float(data["atol"]), int(data["max_it"])
    factor, record = str(data["factor"]), bool(data["record"])

    t0, c0 = time.perf_counter(), time.process_time()
    problem = Problem(data["start"], data["held"], data["edges"], data["c2"], data["c4"],
                      data["lt"])  # fmt: skip
    n = problem.n_dof
    jac = PETSc.Mat().createAIJ(
        (n, n),
        csr=(problem.indptr, problem.indices, np.zeros(problem.nnz)),
        comm=PETSc.COMM_SELF,
    )
    x = PETSc.Vec().createSeq(n, comm=PETSc.COMM_SELF)
    x.setArray(problem.start[problem.interior].ravel())
    f = x.duplicate()

    def residual(snes, xv, fv):
        t = time.perf_counter()
        fv.setArray(problem.residual(xv.getArray(readonly=True)))
        problem.assemble_seconds += time.perf_counter() - t

    def jacobian(snes, xv, mat, pmat):
        t = time.perf_counter()
        pmat.setValuesCSR(problem.indptr, problem.indices,
                          problem.jacobian_values(xv.getArray(readonly=True)))  # fmt: skip
        pmat.assemble()
        problem.assemble_seconds += time.perf_counter() - t

    fnorms, times, cpu_times, iterates = [], [], [], []

    def monitor(snes, its, fnorm):
        times.append(time.perf_counter() - t_solve)
        cpu_times.append(time.process_time() - c_solve)
        fnorms.append(float(fnorm))
        if record:
            iterates.append(problem.positions(snes.getSolution().getArray(readonly=True)))

    opts = PETSc.Options()
    for key, value in {
        "snes_type": "newtonls",
        "snes_linesearch_type": "bt",
        "ksp_type": "preonly",
        "pc_type": "lu",
        "pc_factor_mat_solver_type": factor,
        "snes_atol": atol,
        "snes_rtol": 0.0,
        "snes_stol": 0.0,
        "snes_max_it": max_it,
        "snes_max_funcs": 100 * max_it,
    }.items():
        opts[key] = value
    snes = PETSc.SNES().create(comm=PETSc.COMM_SELF)
    snes.setFunction(residual, f)
    snes.setJacobian(jacobian, jac)
    snes.setMonitor(monitor)
    snes.setFromOptions()
    setup_wall, setup_cpu = time.perf_counter() - t0, time.process_time() - c0

    t_solve, c_solve = time.perf_counter(), time.process_time()
    snes.solve(None, x)
    solve_wall, solve_cpu = time.perf_counter() - t_solve, time.process_time() - c_solve

    pc = snes.getKSP().getPC()
    out = {
        "positions": problem.positions(x.getArray(readonly=True)),
        "iterations": snes.getIterationNumber(),
        "reason": snes.getConvergedReason(),
        "function_evaluations": snes.getFunctionEvaluations(),
        "fnorms": np.array(fnorms),
        "times": np.array(times),
        "cpu_times": np.array(cpu_times),
        "import_wall": IMPORT_WALL,
        "import_cpu": IMPORT_CPU,
        "setup_wall": setup_wall,
        "setup_cpu": setup_cpu,
        "solve_wall": solve_wall,
        "solve_cpu": solve_cpu,
        "assemble_wall": problem.assemble_seconds,
        "n_dof": n,
        "nnz": problem.nnz,
        "factor": pc.getFactorSolverType(),
        "ordering": opts.getString("pc_factor_mat_ordering_type", "nd (PETSc's LU default)"),
        "petsc": ".".join(map(str, PETSc.Sys.getVersion())),
        "petsc4py": petsc4py.__version__,
        "numpy": np.__version__,
        "python": sys.version.split()[0],
    }
    if record:
        out["iterates"] = np.array(iterates)
    np.savez(path_out, **out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
