r"""The numpy/scipy reference engine: one exact sparse solve, or Newton's method.

Boundary nodes are held exactly at the starting positions; the unknowns are the coordinates of
the ``M`` interior nodes. Two methods, chosen from the springs:

**Exact sparse solve** (harmonic law, every rest length ``lt = 0``). The energy is quadratic,

.. math::

    E = \tfrac12 \sum_b c_{2,b} |x_j - x_i|^2 = \tfrac12 (X^T L X + Y^T L Y),

with ``L`` the ``(N, N)`` graph Laplacian weighted by ``c2``. Splitting the nodes into interior
``I`` and boundary ``B``, ``dE/dX_I = 0`` reads :math:`L_{II} X_I = -L_{IB} X_B` (and the same
for ``Y``): every interior node sits at the ``c2``-weighted mean of its neighbours. ``L_II`` is
symmetric positive definite (``c2 > 0`` and every interior node is connected to the boundary,
which :class:`~lmpnet.network.Network` guarantees), so one sparse LU factorization and two
solves give the minimum to round-off. This ``(M, M)`` solve is half the size of the equivalent
``(2M, 2M)`` Hessian solve (for this case ``springs.hessian`` is ``kron(L, I_2)``).

**Newton's method** (quartic law, any ``lt != 0``, or bending: angles make the energy
non-quadratic, and their Hessian, :meth:`lmpnet.bending.Bending.hessian`, is part of ``H``).
With ``f`` the interior force vector (``-dE/dx``, dofs ``x0, y0, x1, ...``) and ``H`` the
interior block of ``springs.hessian``, each step solves :math:`H p = f` and backtracks
``x <- x + a p`` (``a = 1, 1/2, ...``) until the Armijo condition
:math:`E(x + a p) \le E(x) - c_1 a\, f \cdot p` holds. Near the minimum the energy decrease
(``~ |f|^2 / H``) falls below the round-off of ``E`` itself, so a step whose energy change is
within round-off is accepted if it lowers ``|f|`` instead. When all ``lt = 0`` and there are
no angles the start is the harmonic exact solution (within a few Newton steps of the quartic
minimum); otherwise it is ``start``. For ``lt != 0`` the Hessian can be indefinite
(compressed springs have negative ``e'/l``; angles add indefinite blocks), and an indefinite
Newton step, even a descent one, can head for a saddle (measured on class II, ``lt = 0.5``: a
descent-only test took 53 steps to a stationary point of higher energy than the 6 steps
below). So whenever ``H`` is not positive definite (read off its LU factor, see
:func:`_direction`) the step is recomputed with :math:`H + \tau I`, ``tau`` growing tenfold
from ``1e-3 max|diag H|`` (Nocedal & Wright, Alg. 3.3). NOTE: every step goes downhill, but
the end point is only certified stationary (force norm), not a minimum. Strongly non-convex
cases (class IV, ``lt = 0.5``) take ~100 steps, most of them shifted.

Newton stops when ``|f|_2 <= ftol``, when no step size lowers the energy or the force any more
(the round-off floor), or after ``max_iterations`` steps; ``stop_reason`` says which.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from lmpnet.checks import check_number
from lmpnet.engines.result import EngineResult
from lmpnet.errors import ParameterError
from lmpnet.network import Network
from lmpnet.springs import Springs

__all__ = ["OPTIONS", "harmonic_solution", "relax"]

OPTIONS = ("max_iterations",)
"""Engine options accepted by :func:`relax` (besides ``ftol``)."""

ARMIJO = 1e-4  # c1 of the Armijo condition (the usual choice, Nocedal & Wright 3.1)
MAX_BACKTRACKS = 30  # step sizes 1, 1/2, ..., 2^-30 before declaring the round-off floor
MAX_SHIFTS = 12  # tau = 1e-3 ... 1e8 times max|diag H|; then steepest descent
ROUNDOFF = 64 * np.finfo(float).eps  # relative round-off of a sum of positive bond energies


_LU: dict[bytes, object] = {}
"""LU factors of ``L_II`` by :meth:`~lmpnet.springs.Springs.interior_block_key`: the sheared
solves of a network reuse the relaxation's (two kept: they can be large at 1e6 nodes)."""
_LU_SIZE = 2


def _factor(a: sp.spmatrix):
    """Sparse LU of a symmetric matrix (symmetric ordering, diagonal pivots preferred)."""
    return splu(
        sp.csc_matrix(a),
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )


@contextmanager
def _timed(seconds: dict[str, float], stage: str):
    """Add the seconds spent in the ``with`` block to ``seconds[stage]``."""
    t0 = time.perf_counter()
    try:
        yield
    finally:
        seconds[stage] = seconds.get(stage, 0.0) + time.perf_counter() - t0


def harmonic_solution(springs, interior, start, seconds=None) -> np.ndarray:
    """``(N, 2)`` positions solving ``L_II X_I = -L_IB X_B - G_I`` (boundary rows copied from
    start; ``G`` the periodic shifts' load, :meth:`~lmpnet.springs.Springs.shift_load`).

    The exact minimum of the ``c2`` harmonic springs with zero rest length (whatever
    ``springs.c4`` and ``springs.lt`` say); ``seconds`` collects the time per stage.
    """
    seconds = {} if seconds is None else seconds
    with _timed(seconds, "assemble"):
        lap = springs.laplacian()[interior]
        l_ii, l_ib = lap[:, interior], lap[:, ~interior]
        rhs = -(l_ib @ start[~interior])  # (M, 2): x and y solved together
        if springs.shift is not None:  # periodic: the shifts load the nodes too
            rhs -= springs.shift_load()[interior]
    key = springs.interior_block_key(interior)
    with _timed(seconds, "factor"):
        if key not in _LU:
            while _LU and len(_LU) >= _LU_SIZE:
                _LU.pop(next(iter(_LU)))  # the oldest
            _LU[key] = _factor(l_ii)
        lu = _LU[key]
    x = start.copy()
    with _timed(seconds, "solve"):
        x[interior] = lu.solve(rhs)
    return x


def _direction(h, f, seconds) -> tuple[np.ndarray, float]:
    """Newton direction ``p`` solving ``(H + tau I) p = f`` for the smallest tried ``tau`` (0
    first) at which ``H + tau I`` is positive definite; steepest descent ``f`` if none is.

    The LU factor is the test: with symmetric pivoting (``perm_r == perm_c``) it is ``L D L^T``
    with ``D = diag(U)``, and ``H + tau I`` is positive definite iff ``D > 0`` (Sylvester).
    """
    eye = sp.identity(h.shape[0], format="csc")
    scale = float(np.abs(h.diagonal()).max()) or 1.0  # guard: tau must grow from 0
    tau = 0.0
    for _ in range(MAX_SHIFTS):
        try:
            with _timed(seconds, "factor"):
                lu = _factor(h + tau * eye if tau else h)
            definite = np.array_equal(lu.perm_r, lu.perm_c) and bool(np.all(lu.U.diagonal() > 0))
            if definite:
                with _timed(seconds, "solve"):
                    p = lu.solve(f)
                if np.isfinite(p).all() and f @ p > 0:
                    return p, tau
        except RuntimeError:  # exactly singular factor
            pass
        tau = 1e-3 * scale if tau == 0 else 10 * tau
    return f.copy(), np.inf


def _newton(springs, interior, x, ftol, max_iterations, seconds):
    """Damped Newton iterations from ``x``; returns (x, energy, iterations, evals, stop)."""
    dim = x.shape[1]
    dof = np.flatnonzero(np.repeat(interior, dim))  # interior dofs, order x0, y0, x1, ...
    evals = 2  # one energy and one force evaluation below
    e = springs.energy(x)
    f = springs.forces(x)[interior].ravel()
    f_norm = float(np.linalg.norm(f))
    iterations = shifted = steepest = 0
    while True:
        if f_norm <= ftol:
            stop = f"force norm {f_norm:.3g} <= ftol {ftol:.3g}"
            break
        if iterations >= max_iterations:
            stop = f"max_iterations = {max_iterations} reached with force norm {f_norm:.3g}"
            break
        with _timed(seconds, "assemble"):
            h = springs.hessian(x)[dof][:, dof]
        evals += 1
        p, tau = _direction(h, f, seconds)
        shifted += 0 < tau < np.inf
        steepest += tau == np.inf
        slope = -float(f @ p)  # dE/da at a = 0, < 0
        noise = ROUNDOFF * abs(e)  # all bond energies are >= 0, so this bounds E's round-off
        step = p.reshape(-1, dim)
        accepted = False
        with _timed(seconds, "line_search"):
            a = 1.0
            for _ in range(MAX_BACKTRACKS + 1):
                trial = x.copy()
                trial[interior] += a * step
                e_trial = springs.energy(trial)
                evals += 1
                if e_trial <= e + ARMIJO * a * slope or e_trial <= e + noise:
                    f_trial = springs.forces(trial)[interior].ravel()
                    evals += 1
                    f_trial_norm = float(np.linalg.norm(f_trial))
                    # Within round-off the energy cannot rank the points: the force must.
                    if e_trial <= e + ARMIJO * a * slope - noise or f_trial_norm < f_norm:
                        accepted = True
                        break
                a *= 0.5
        if not accepted:
            stop = (
                f"round-off floor: no step lowers the energy or the force norm "
                f"(force norm {f_norm:.3g}, ftol {ftol:.3g})"
            )
            break
        x, e, f, f_norm = trial, e_trial, f_trial, f_trial_norm
        iterations += 1
    if shifted:
        stop += f"; {shifted} step(s) used a shifted Hessian"
    if steepest:
        stop += f"; {steepest} steepest-descent step(s) (no shift made H definite)"
    return x, e, iterations, evals, stop


def relax(
    network: Network,
    springs: Springs,
    start: np.ndarray,
    *,
    ftol: float,
    max_iterations: int = 100,
    **unknown,
) -> EngineResult:
    """Relax the interior nodes to the energy minimum, the boundary held at ``start``.

    Args:
        network: the network (its ``boundary`` mask says which nodes are held).
        springs: the spring law on ``network`` (:meth:`Springs.of`).
        start: ``(N, 2)`` starting positions; boundary rows are kept exactly.
        ftol: tolerance on the 2-norm of the interior force vector (Newton's stopping test;
            the exact solve ignores it).
        max_iterations: most Newton steps (>= 0); not used by the exact solve.
        **unknown: any other option is an error.

    Returns:
        An :class:`~lmpnet.engines.EngineResult`: ``positions`` ``(N, 2)``, ``energy``
        (``springs.energy`` there), ``iterations`` (Newton steps; 1 for the exact solve),
        ``evaluations`` (every energy, force or Hessian evaluation, or the Laplacian assembly,
        counts one), ``stop_reason``, ``timings`` (seconds per stage: ``assemble``, ``factor``,
        ``solve``, ``line_search``) and ``options`` (``method``, ``start``, ``ftol``,
        ``max_iterations``).

    Raises:
        ParameterError: for an unknown option or a bad ``max_iterations``.
    """
    if unknown:
        raise ParameterError(
            f"unknown option(s) {', '.join(sorted(unknown))} for the reference engine; "
            f"allowed: ftol, {', '.join(OPTIONS)}"
        )
    check_number("max_iterations", max_iterations, lo=0, integer=True)
    interior = np.asarray(network.interior)
    x = np.array(start, dtype=float)
    seconds: dict[str, float] = {}
    zero_rest = bool(np.all(springs.lt == 0))
    options = {"ftol": float(ftol), "max_iterations": int(max_iterations)}
    if not interior.any():
        options.update(method="none", start="given positions")
        stop = "no interior node: nothing to relax"
        return _out(springs, x, 0, 0, stop, seconds, options)
    if zero_rest and springs.law == "harmonic" and springs.bending is None:
        options.update(method="exact sparse solve", start="given positions")
        x = harmonic_solution(springs, interior, x, seconds)
        return _out(springs, x, 1, 1, "exact sparse solve", seconds, options)
    evals = 0
    # With bending the springs' harmonic solution is no start: it ignores the angles (measured:
    # from it, a sheared class I network at kb = 1 took 100 shifted steps and did not converge).
    harmonic_start = zero_rest and springs.bending is None
    if harmonic_start:
        x = harmonic_solution(springs, interior, x, seconds)
        evals = 1
    options.update(
        method="newton", start="harmonic solution" if harmonic_start else "given positions"
    )
    x, _, iterations, n, stop = _newton(springs, interior, x, ftol, max_iterations, seconds)
    return _out(springs, x, iterations, evals + n, stop, seconds, options)


def _out(springs, x, iterations, evaluations, stop, seconds, options) -> EngineResult:
    return EngineResult(
        positions=x, energy=springs.energy(x), iterations=int(iterations),
        evaluations=int(evaluations), stop_reason=stop, timings=dict(seconds), options=options,
    )  # fmt: skip
