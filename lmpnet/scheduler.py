"""The one scheduler: tasks in ``spawn`` worker processes, in this process, or on Dask.

Everything that runs work in parallel goes through here: :func:`lmpnet.ensemble.map_tasks`
(results in memory, in task order; :func:`lmpnet.sweep.modulus_sweep` uses it) and
:func:`lmpnet.run.run_scene` (outcomes as they finish, into a store).

- :func:`pool` gives a :class:`~concurrent.futures.ProcessPoolExecutor` of workers, started
  once per size and kept for the next calls. A worker is forked from multiprocessing's *fork
  server*, a fresh interpreter that has imported :data:`PRELOAD` (lmpnet, its scenes and runs)
  once: a worker starts in milliseconds, not the seconds a fresh interpreter takes to import
  lmpnet, and the parent is never forked (a LAMMPS/MPI library initialized in the parent, or its
  threads, never reach a worker). :func:`start_server` starts the server ahead of the first
  pool, so that its imports overlap the caller's. Where there is no fork server (Windows) the
  workers are ``spawn`` ones. The workers do not import the calling script (a plain script
  needs no ``__main__`` guard) and start with SIGINT blocked (:class:`WorkerProcess`): Ctrl-C
  reaches the parent only, which stops them (:func:`stop`).
- :func:`outcomes` runs ``task(*args)`` for keyed tasks ``(key, *args)`` and yields
  ``(key, outcome)`` as they finish: in this process (``processes=1``), in a pool (a worker
  that dies is retried alone, so only the task that kills its worker fails), or on a Dask
  cluster (``scheduler``). A task returns an outcome ``(status, value, seconds)``; a task that
  cannot return one (its worker died, the cluster gave up) comes back as
  ``("failed", failure_info(error), nan)``.
- :data:`CTRL_C` is the run's Ctrl-C, raised as ``KeyboardInterrupt`` and remembered
  (:class:`CtrlC`).
"""

from __future__ import annotations

import atexit
import contextlib
import math
import multiprocessing
import multiprocessing.context as _context
import os
import signal
import sys
import threading
import time
import traceback
import types
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from lmpnet.checks import check_integer

__all__ = [
    "CTRL_C", "PRELOAD", "CtrlC", "WorkerProcess", "check_processes", "failure_info", "outcomes",
    "pool", "runner", "start_server", "stop",
]  # fmt: skip

_POOLS: dict[int | tuple[int, str], ProcessPoolExecutor] = {}
"""The pools kept, by size (and ``(size, "main")`` for workers that import the script)."""

Task = tuple
"""``(key, *args)``: one call of the task function; its outcome comes back by key."""


def check_processes(processes) -> int:
    """``processes`` as an ``int >= 1``; None is every core (``os.cpu_count()``)."""
    if processes is None:
        return os.cpu_count() or 1
    return check_integer("processes", processes, lo=1)


def failure_info(error: BaseException, prefix: str = "") -> dict[str, str]:
    """An error as plain text, which always pickles: ``error``, ``error_type``, ``traceback``."""
    return {
        "error": f"{prefix}{error}",
        "error_type": type(error).__qualname__,
        "traceback": "".join(traceback.format_exception(error)),
    }


PRELOAD = ("lmpnet.run",)
"""The modules the fork server imports once, before it forks any worker: everything a scene's
realization needs (:mod:`lmpnet.run` imports :mod:`lmpnet.scene`, the engines, the analysis)."""

FORKSERVER = "forkserver" in multiprocessing.get_all_start_methods()
"""Whether this platform has a fork server (POSIX); else the workers are ``spawn`` ones."""

if FORKSERVER:
    _Base, _BaseContext = _context.ForkServerProcess, _context.ForkServerContext
else:
    _Base, _BaseContext = _context.SpawnProcess, _context.SpawnContext


@contextlib.contextmanager
def _sigint_blocked():
    """SIGINT blocked (not ignored) in this thread: a process started meanwhile inherits the
    blocked mask through ``fork`` and ``exec``, and a Ctrl-C that arrives stays pending for
    this process, delivered once the mask is restored."""
    previous = None
    if hasattr(signal, "pthread_sigmask"):
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if previous is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def start_server() -> None:
    """Start the fork server now, if not running, and return at once: it imports
    :data:`PRELOAD` in its own process while the caller goes on (a script calls this before its
    own imports, so that both overlap). The server is started with SIGINT blocked, which every
    worker forked from it inherits. Idempotent; nothing on a platform without a fork server."""
    if not FORKSERVER:
        return
    from multiprocessing import forkserver

    forkserver.set_forkserver_preload(list(PRELOAD))
    with _no_script(), _sigint_blocked():  # the server imports no script
        forkserver.ensure_running()


@contextlib.contextmanager
def _no_script():
    """``sys.modules["__main__"]`` an empty module meanwhile: a child started now has no script
    to run again."""
    main = sys.modules["__main__"]
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        yield
    finally:
        sys.modules["__main__"] = main


def _nothing() -> None:
    """The probe's task (:func:`_wait_until_ready`)."""


_READY: set[int] = set()
"""The fork servers (by pid) known to have finished their imports."""


def _wait_until_ready() -> None:
    """Wait, Ctrl-C free, until the fork server has imported :data:`PRELOAD`: it forks a
    probe that does nothing. Until then a worker's start waits for the server, with SIGINT
    blocked; a Ctrl-C delivered as that start returns would leave the new worker unknown to its
    pool, alive. Interrupted here, only the probe is left, which exits by itself."""
    from multiprocessing import forkserver

    pid = forkserver._forkserver._forkserver_pid  # no public way to ask whether it is ready
    if pid is None or pid in _READY:
        return
    probe = _context.ForkServerProcess(target=_nothing, daemon=True)
    with _no_script():
        probe.start()
    probe.join()
    _READY.add(pid)


class WorkerProcess(_Base):
    """A worker that does not import the calling script and ignores Ctrl-C.

    A ``spawn`` or fork-server child normally runs the parent's ``__main__`` file again (as
    ``__mp_main__``); lmpnet's workers run lmpnet's own functions only, so the child is started
    while ``sys.modules["__main__"]`` is an empty module (no file to run). SIGINT is blocked
    while the child (and the fork server, :func:`start_server`) starts: the child never acts on
    Ctrl-C. A fork-server worker starts once the server is ready (:func:`_wait_until_ready`),
    so that the start, SIGINT blocked, lasts milliseconds.
    """

    @staticmethod
    def _Popen(process_obj):
        if FORKSERVER:
            start_server()
            _wait_until_ready()
        with _no_script(), _sigint_blocked():
            return _Base._Popen(process_obj)


class _WorkerContext(_BaseContext):
    Process = WorkerProcess


def pool(processes: int, main: bool = False) -> ProcessPoolExecutor:
    """A pool of ``processes`` workers (:class:`WorkerProcess`), started once and kept.

    ``main=True`` gives plain ``spawn`` workers that import the calling script, for a task
    defined in the script itself (which then needs the ``__main__`` guard of any spawn pool).
    """
    key = (processes, "main") if main else processes
    kept = _POOLS.get(key)
    if kept is None:
        context = multiprocessing.get_context("spawn") if main else _WorkerContext()
        kept = _POOLS[key] = ProcessPoolExecutor(processes, mp_context=context)
    return kept


def _forget(executor: ProcessPoolExecutor) -> None:
    for key, kept in list(_POOLS.items()):
        if kept is executor:
            del _POOLS[key]


def stop(executor: ProcessPoolExecutor) -> None:
    """Stop ``executor`` now: its queued tasks cancelled, its running workers terminated; the
    next :func:`pool` of its size starts afresh."""
    _forget(executor)
    processes = list((getattr(executor, "_processes", None) or {}).values())  # no public way
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(5)


@atexit.register
def _shutdown_pools() -> None:
    for kept in _POOLS.values():
        kept.shutdown(cancel_futures=True)
    _POOLS.clear()
    _stop_server()


def _stop_server(timeout: float = 5.0) -> None:
    """Ask the fork server to exit and wait for it (at most ``timeout`` seconds): its CPU time
    and its workers' (which it has waited for) then count in this process's
    ``RUSAGE_CHILDREN``, as a ``spawn`` worker's did. Left to exit alone if it does not (a
    worker of someone else's pool still holds it)."""
    if not FORKSERVER:
        return
    from multiprocessing import forkserver, util

    server = forkserver._forkserver  # no public way to stop it without blocking
    with server._lock:
        pid, alive = server._forkserver_pid, server._forkserver_alive_fd
        address = server._forkserver_address
        if pid is None or alive is None:
            return
        os.close(alive)  # the server exits once every holder of this pipe's end has closed it
        server._forkserver_alive_fd = server._forkserver_pid = server._forkserver_address = None
        if isinstance(address, str) and not util.is_abstract_socket_namespace(address):
            with contextlib.suppress(OSError):
                os.unlink(address)
        deadline = time.monotonic() + timeout
        while not os.waitpid(pid, os.WNOHANG)[0] and time.monotonic() < deadline:
            time.sleep(0.005)


class CtrlC:
    """Ctrl-C during a run, raised as ``KeyboardInterrupt`` *and* remembered.

    Python delivers SIGINT as an exception at whatever bytecode runs next, which may be a
    finalizer or weakref callback, where exceptions are printed and ignored. The handler also
    sets ``seen``, and the scheduling loop raises again from there (:meth:`check`, at least every
    :data:`POLL` seconds). The handler is installed in the main thread only, while a run lasts.
    """

    POLL = 0.25

    def __init__(self) -> None:
        self.seen = False
        self._previous = None

    def _handler(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if Ctrl-C was pressed since :meth:`install`."""
        if self.seen:
            raise KeyboardInterrupt

    def install(self) -> None:
        self.seen = False
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)

    def restore(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


CTRL_C = CtrlC()
"""The run's Ctrl-C (there is one main thread)."""


def outcomes(
    task: Callable[..., tuple], tasks: Sequence[Task], processes: int = 1, scheduler=None
) -> Iterator[tuple[Any, tuple]]:
    """``(key, task(*args))`` for each ``(key, *args)`` of ``tasks``, as they finish.

    Args:
        task: a module-level function (workers import it by name) returning an outcome
            ``(status, value, seconds)``.
        tasks: the keyed argument tuples.
        processes: local workers (``1``: in this process, one after another).
        scheduler: a Dask scheduler address or ``distributed.Client``: run on that cluster.

    Leaving the generator early (Ctrl-C, an error, ``close()``) stops the workers at once.
    """
    if scheduler is not None:
        return _on_dask(task, tasks, scheduler)
    if processes == 1:
        return ((item[0], task(*item[1:])) for item in tasks)
    return _in_pool(task, tasks, processes)


def _in_pool(task, tasks: Sequence[Task], processes: int) -> Iterator[tuple[Any, tuple]]:
    """In a pool: at most ``processes + 1`` tasks in it at once (one queued per worker keeps
    them busy while the caller writes). A worker that dies breaks the pool and every task in it;
    those are run again alone, one at a time, in a fresh pool, so the one that dies alone is
    the culprit and is reported failed, and the others complete."""
    queue, suspects = deque(tasks), deque()
    running: dict[Future, Task] = {}
    executor, alone, broken, finished_all = None, False, False, False
    try:
        while queue or suspects or running:
            if not running:
                if broken or executor is None:
                    executor, broken = pool(processes), False
                alone = bool(suspects)
                if alone:
                    item = suspects.popleft()
                    running[executor.submit(task, *item[1:])] = item
            while not (alone or broken) and queue and len(running) <= processes:
                item = queue.popleft()
                running[executor.submit(task, *item[1:])] = item
            finished, _ = wait(running, timeout=CtrlC.POLL, return_when=FIRST_COMPLETED)
            CTRL_C.check()  # a Ctrl-C swallowed elsewhere still stops the run
            done = []
            for future in finished:
                item = running.pop(future)
                try:
                    done.append((item[0], future.result()))
                except BrokenProcessPool as error:
                    if alone:
                        info = failure_info(error, "the worker process died running this "
                                                   "realization alone: ")  # fmt: skip
                        done.append((item[0], ("failed", info, math.nan)))
                    else:
                        suspects.append(item)
                    if not broken:
                        broken = True
                        _forget(executor)
                        executor.shutdown(wait=False, cancel_futures=True)
            yield from done
        finished_all = True
    finally:
        for future in running:
            future.cancel()  # on an interrupt or an error here: start no more
        if not finished_all and executor is not None and running:
            stop(executor)  # and stop those running: nothing is left computing for no one


def _on_dask(task, tasks: Sequence[Task], scheduler) -> Iterator[tuple[Any, tuple]]:
    try:
        import distributed
    except ImportError as error:
        raise ImportError(
            f"scheduler = {scheduler!r} needs Dask's distributed ({error}): "
            "pip install 'lmpnet[dask]'"
        ) from error
    own = not isinstance(scheduler, distributed.Client)
    client = distributed.Client(scheduler) if own else scheduler
    try:
        futures = {client.submit(task, *item[1:], pure=False): item[0] for item in tasks}
        try:
            for future in distributed.as_completed(futures):
                try:
                    yield futures[future], future.result()
                except Exception as error:  # e.g. KilledWorker: its workers kept dying
                    info = failure_info(error, "on the Dask cluster: ")
                    yield futures[future], ("failed", info, math.nan)
        finally:
            client.cancel(list(futures))
    finally:
        if own:
            client.close()


def runner(scheduler, processes: int) -> str:
    """Where tasks ran, in words: ``this process``, ``2 processes``, ``dask tcp://...``."""
    if scheduler is not None:
        address = getattr(scheduler, "scheduler", None)
        return f"dask {getattr(address, 'address', None) or scheduler}"
    return "this process" if processes == 1 else f"{processes} processes"
