"""The Python driver under ``mpiexec``: every rank runs the script, rank 0 owns the files.

``mpiexec -n P python script.py`` starts ``P`` copies of the script. LAMMPS then runs as one
distributed job: every rank creates the instance and issues every command, and LAMMPS itself
reads the deck, the data file and the tables on rank 0 and broadcasts them (``lmp.file``,
``read_data``, ``bond_style table``); ``write_dump`` gathers atoms and per-bond rows from every
rank into one file on rank 0. lmpnet follows the same rule for its own files: rank 0 makes the
working folder, writes the inputs, reads the outputs back and removes the folder, and the results
are broadcast to every rank, so each rank's script goes on with the same numbers. No rank but 0
touches the file system, so a rank-local ``/tmp`` on a cluster node is fine; an explicit
``workdir`` needs to be visible to rank 0 only.

The communicator comes from ``mpi4py`` (one of lmpnet's dependencies), imported only when a
launcher started the process (:func:`launched`): a serial run never initializes MPI through it.
"""

from __future__ import annotations

import functools
import os
import pickle
import time
from collections.abc import Callable

__all__ = ["broadcast", "launched", "on_root", "rank", "size", "world"]

LAUNCHER_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS")
"""Set by MPI launchers (mpich's hydra and PMI/PMI2 under Slurm, Open MPI, PMIx) in each rank."""


def launched() -> bool:
    """True if an MPI launcher started this process (one of :data:`LAUNCHER_VARIABLES` is set)."""
    return any(name in os.environ for name in LAUNCHER_VARIABLES)


@functools.cache
def world():
    """``mpi4py``'s ``COMM_WORLD`` when running on more than one rank, else None."""
    if not launched():
        return None
    from lmpnet.engines.lammps.library import preload_mpi

    preload_mpi()  # mpi4py binds to the MPI library already in the process: the wheel's mpich
    from mpi4py import MPI

    return MPI.COMM_WORLD if MPI.COMM_WORLD.Get_size() > 1 else None


def rank() -> int:
    """This process's rank (0 when serial)."""
    comm = world()
    return 0 if comm is None else comm.Get_rank()


def size() -> int:
    """The number of ranks (1 when serial)."""
    comm = world()
    return 1 if comm is None else comm.Get_size()


def broadcast(value):
    """Rank 0's ``value`` on every rank (any picklable object); ``value`` itself when serial."""
    comm = world()
    return value if comm is None else comm.bcast(value, root=0)


def on_root(function: Callable, *args, **kwargs):
    """``function(*args, **kwargs)`` run on rank 0 only, its result broadcast to every rank.

    An exception raised on rank 0 is broadcast too and raised on every rank, so no rank waits
    forever for a result that never comes.
    """
    comm = world()
    if comm is None:
        return function(*args, **kwargs)
    outcome = None
    if comm.Get_rank() == 0:
        try:
            outcome = (True, function(*args, **kwargs))
        except Exception as error:  # re-raised below, on every rank
            outcome = (False, error if _picklable(error) else RuntimeError(repr(error)))
    _idle_until_all_arrive(comm)
    ok, value = comm.bcast(outcome, root=0)
    if not ok:
        raise value
    return value


def _idle_until_all_arrive(comm, interval: float = 0.002) -> None:
    """A barrier that sleeps while it waits.

    The other ranks wait here while rank 0 writes or reads files. A blocking MPI call would
    spin: mpich polls at 100 % CPU, which on a machine with as many cores as ranks (or with
    hyperthreads) takes the core that rank 0 works on (measured: rank 0's Python stages ran
    2x slower beside a spinning rank 1 at 1e6 nodes).
    """
    request = comm.Ibarrier()
    while not request.Test():
        time.sleep(interval)


def _picklable(value) -> bool:
    try:
        pickle.dumps(value)
    except Exception:
        return False
    return True
