"""What produced a store and each of its records: versions, host, process, command, time (UTC).

A store's ``/provenance`` is :func:`environment` (plus what the run passes); every record carries
:func:`writer` (who wrote it, when, with which lmpnet and LAMMPS).
"""

from __future__ import annotations

import functools
import os
import platform
import socket
import sys
from datetime import datetime, timezone
from typing import Any

import h5py
import numpy as np

from lmpnet.version import __version__

__all__ = ["environment", "host", "lammps_version", "now", "writer"]


def now() -> str:
    """The time (UTC) to the second, ISO 8601: ``"2026-01-31T12:00:00+00:00"``."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def host() -> str:
    """This host's name, safe in a file name (no ``~`` or ``/``)."""
    return socket.gethostname().replace("~", "-").replace("/", "-")


@functools.cache
def lammps_version() -> int | str:
    """The loaded LAMMPS's version (e.g. ``20250722``), asked once per process.

    A LAMMPS that cannot be loaded gives ``"unavailable (...)"``: provenance never stops a run.
    """
    try:
        from lmpnet.engines.lammps.library import info

        return info()["version"]
    except Exception as error:
        return f"unavailable ({type(error).__name__}: {error})"


def _loaded_lammps_version() -> int | str:
    # Only a process that has loaded LAMMPS asks it: starting LAMMPS initializes MPI, which a
    # process that forks workers later should not have done for a version string.
    return lammps_version() if "lammps" in sys.modules else "not loaded"


def writer() -> dict[str, Any]:
    """What the store notes on each record: ``written_at``, ``written_by`` (``"host:pid"``),
    ``lmpnet_version`` and ``lammps_version`` (``"not loaded"`` in a process that never loaded
    LAMMPS)."""
    return {
        "written_at": now(),
        "written_by": f"{socket.gethostname()}:{os.getpid()}",
        "lmpnet_version": __version__,
        "lammps_version": _loaded_lammps_version(),
    }


def environment() -> dict[str, Any]:
    """What produced a run: package versions, host, platform, command line and date (UTC)."""
    import scipy

    return {
        "lmpnet_version": __version__,
        "lammps_version": lammps_version(),
        "python_version": platform.python_version(),
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "h5py_version": h5py.__version__,
        "hdf5_version": h5py.version.hdf5_version,
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "command": list(sys.argv),
        "created_at": now(),
    }
