"""Ensembles of realizations, in parallel over local cores.

:func:`relax_ensemble` builds ``make_network(kind, seed=s, **params)`` for every seed ``s`` and
relaxes it with :func:`lmpnet.relax`; :func:`map_tasks` is the general form (one call per
argument tuple), used also by :mod:`lmpnet.sweep`. Calls run in the pool of
:func:`lmpnet.scheduler.pool` (workers forked from a fork server that has imported lmpnet once:
a LAMMPS/MPI library already loaded in the parent is never forked; kept for the next ensemble
of the same size; they do not import the calling script, so no ``__main__`` guard is needed,
and ignore Ctrl-C, which stops them from the parent) and come back in the order of the tasks,
whatever order they finish in.
Each realization depends on its seed only, so the same seeds give the same results bit for
bit, in one process or many.

:func:`relax_ensemble` relaxes through the opt-in :mod:`lmpnet.cache` (off unless
``LMPNET_RELAX_CACHE`` is set). Results are returned in memory; for a results store, resume and
Dask clusters see :mod:`lmpnet.run`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from tqdm.auto import tqdm

from lmpnet import cache, scheduler
from lmpnet.checks import check_seeds
from lmpnet.errors import ConvergenceError
from lmpnet.generate import make_network
from lmpnet.relaxation import Relaxed

__all__ = ["map_tasks", "relax_ensemble"]


def map_tasks(
    function: Callable[..., Any],
    tasks: Iterable[Sequence[Any]],
    processes: int | None = None,
    progress: bool = True,
    desc: str | None = None,
) -> list[Any]:
    """``[function(*task) for task in tasks]``, in worker processes, in the order of ``tasks``.

    Args:
        function: a module-level function (workers import it by name); its arguments and
            result must pickle. The workers do not import the calling script, so a plain
            script needs no ``if __name__ == "__main__":`` guard; a function defined in the
            script itself (``__main__``) is the exception: its workers must import the script,
            which then needs the guard.
        tasks: the argument tuples, one per call.
        processes: worker processes; default ``os.cpu_count()`` (never more than there are
            tasks). ``1`` runs every task in this process, without a pool.
        progress: show a tqdm progress bar (on stderr).
        desc: the bar's label.

    Returns:
        The results, in the order of ``tasks`` whatever order they finish in.

    Raises:
        ParameterError: ``processes`` is not an integer >= 1 (or None).
        Exception: the first exception a task raised (pending tasks are cancelled).
    """
    tasks = [tuple(task) for task in tasks]
    processes = max(1, min(scheduler.check_processes(processes), len(tasks)))
    results: list[Any] = [None] * len(tasks)
    with tqdm(total=len(tasks), desc=desc, unit="task", disable=not progress) as bar:
        if processes == 1:
            for index, task in enumerate(tasks):
                results[index] = function(*task)
                bar.update()
            return results
        pool = scheduler.pool(processes, main=getattr(function, "__module__", None) == "__main__")
        futures = {pool.submit(function, *task): index for index, task in enumerate(tasks)}
        try:
            for future in as_completed(futures):
                results[futures[future]] = future.result()
                bar.update()
        except BaseException as error:
            for future in futures:
                future.cancel()
            if isinstance(error, (BrokenProcessPool, KeyboardInterrupt)):
                scheduler.stop(pool)  # a dead worker or Ctrl-C: stop the others, afresh next time
            raise
    return results


def _relax_one(
    kind: str, seed: int, params: Mapping[str, Any], law: str, engine: str, options: Mapping
) -> Relaxed:
    """Build and relax one realization (through the opt-in :mod:`lmpnet.cache`); a
    :class:`ConvergenceError` names its seed."""
    network = make_network(kind, seed=seed, **params)
    try:
        return cache.relaxed(network, law, engine, **options)
    except ConvergenceError as error:
        raise ConvergenceError(f"seed {seed}: {error}", error.result) from None


def relax_ensemble(
    kind: str,
    seeds: Iterable[int],
    law: str = "harmonic",
    engine: str = "lammps",
    processes: int | None = None,
    progress: bool = True,
    relax_options: Mapping[str, Any] | None = None,
    **params,
) -> list[Relaxed]:
    """Build and relax one network of class ``kind`` per seed.

    Args:
        kind: the network class, ``"I"``, ``"II"``, ``"III"`` or ``"IV"``.
        seeds: the seeds of the realizations (distinct integers >= 0).
        law: the spring law, ``"harmonic"`` or ``"quartic"``.
        engine: ``"lammps"`` or ``"reference"``.
        processes: worker processes; default ``os.cpu_count()`` (never more than there are
            seeds). ``1`` runs every realization in this process, without a pool.
        progress: show a tqdm progress bar (on stderr).
        relax_options: keyword arguments of :func:`lmpnet.relax` (``ftol``, ``strict``, engine
            options such as ``min_style``).
        **params: the class's generator parameters (see :func:`lmpnet.make_network`).

    Returns:
        One :class:`~lmpnet.relaxation.Relaxed` per seed, in the order of ``seeds``.

    Raises:
        ParameterError: no seeds, a repeated seed, ``processes < 1``, or a bad class parameter
            (checked on the first seed before any worker starts).
        ConvergenceError: a realization did not converge (with ``strict=True``, the default);
            the message names the seed and ``result`` holds the state reached.

    Example:
        >>> runs = relax_ensemble("I", seeds=[0, 1], nx=6, ny=6, processes=1, progress=False)
        >>> [r.network.seed for r in runs], all(r.converged for r in runs)
        ([0, 1], True)
    """
    seeds = check_seeds(seeds)
    make_network(kind, seed=seeds[0], **params)  # bad parameters fail here, not in a worker
    options = dict(relax_options or {})
    tasks = [(kind, seed, params, law, engine, options) for seed in seeds]
    return map_tasks(_relax_one, tasks, processes, progress, desc=f"class {kind} {law}")
