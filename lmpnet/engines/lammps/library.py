"""Loading the LAMMPS Python module of the PyPI wheel, and what it can do.

The wheel links ``libmpi.so.12``, which ``lammps[mpi]`` installs (mpich) into the environment's
``lib/``, off the loader path. :func:`load` preloads it with ``RTLD_GLOBAL`` before importing
``lammps``, so users never need ``LD_LIBRARY_PATH``. The wheel's ``lmp`` entry point sets the
loader path itself; :func:`lmp_command` and :func:`mpiexec_command` give the commands to run it.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import shutil
import sys
from pathlib import Path

from lmpnet.errors import LammpsNotAvailable

__all__ = [
    "info",
    "lammps_class",
    "lmp_command",
    "mpi_environment",
    "mpi_library",
    "mpiexec_command",
    "preload_mpi",
]


@functools.cache
def mpi_library() -> Path | None:
    """Path of the wheel's ``libmpi.so.12`` (from the ``mpich`` distribution), or None."""
    from importlib import metadata

    candidates = []
    with contextlib.suppress(metadata.PackageNotFoundError):
        files = metadata.files("mpich") or []
        candidates += [p.locate() for p in files if p.name.startswith("libmpi.so")]
    candidates.append(Path(sys.prefix) / "lib" / "libmpi.so.12")
    for path in candidates:
        path = Path(path)
        if path.name == "libmpi.so.12" and path.exists():
            return path.resolve()
    return None


@functools.cache
def preload_mpi() -> Path | None:
    """Load the wheel's MPI library into the process (``RTLD_GLOBAL``); return its path.

    Called when :mod:`lmpnet` is imported, so that ``from lammps import lammps`` works after
    ``import lmpnet`` without ``LD_LIBRARY_PATH``. Cheap (a few milliseconds) and idempotent.
    """
    library = mpi_library()
    if library is not None:
        ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL)
    return library


@functools.cache
def lammps_class():
    """The ``lammps.lammps`` class, with the MPI runtime preloaded. Raises LammpsNotAvailable."""
    library = preload_mpi()
    try:
        from lammps import lammps
    except ImportError as error:  # pragma: no cover - depends on the installation
        raise LammpsNotAvailable(
            f"the LAMMPS Python module cannot be imported ({error}); install lmpnet's "
            "dependencies: pip install 'lammps[mpi]'"
        ) from error
    try:
        probe = lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
        probe.close()
    except OSError as error:
        raise LammpsNotAvailable(
            f"liblammps could not be loaded ({error}); MPI library found at {library}"
        ) from error
    return lammps


def _bin(name: str) -> str | None:
    here = Path(sys.executable).parent / name
    return str(here) if here.exists() else shutil.which(name)


def lmp_command() -> list[str]:
    """The command that runs the wheel's standalone ``lmp`` (it finds its MPI library itself)."""
    path = _bin("lmp")
    if path is None:
        raise LammpsNotAvailable("the wheel's 'lmp' executable was not found beside Python")
    return [path]


def mpiexec_command(ranks: int) -> list[str]:
    """``mpiexec -n ranks`` of the wheel's mpich (same MPI as the LAMMPS library)."""
    path = _bin("mpiexec")
    if path is None:
        raise LammpsNotAvailable("the wheel's 'mpiexec' (mpich) was not found beside Python")
    return [path, "-n", str(int(ranks))]


def mpi_environment() -> dict[str, str]:
    """``os.environ`` with the wheel's MPI library directory on ``LD_LIBRARY_PATH``.

    Only for child processes lmpnet starts itself (e.g. ``mpiexec ... python``); never needed
    by users.
    """
    env = dict(os.environ)
    library = mpi_library()
    if library is not None:
        env["LD_LIBRARY_PATH"] = os.pathsep.join(
            p for p in (str(library.parent), env.get("LD_LIBRARY_PATH", "")) if p
        )
    return env


def info() -> dict:
    """What the loaded LAMMPS is: version, packages, MPI/OpenMP support, where it came from."""
    lammps = lammps_class()
    lmp = lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        packages = list(lmp.installed_packages)
        return {
            "version": lmp.version(),
            "library": str(Path(lmp.lib._name).resolve()),
            "python_module": str(Path(sys.modules["lammps"].__file__).parent),
            "mpi_library": str(mpi_library()),
            "mpi_support": bool(lmp.has_mpi_support),
            "openmp_support": bool(lmp.lib.lammps_config_has_omp_support()),
            "exceptions": bool(lmp.has_exceptions),
            "packages": packages,
            "required_packages": {p: p in packages for p in ("MOLECULE", "CLASS2")},
            "bond_styles": {
                s: bool(lmp.has_style("bond", s)) for s in ("harmonic", "class2", "table")
            },
            "lmp": _bin("lmp"),
            "mpiexec": _bin("mpiexec"),
        }
    finally:
        lmp.close()
