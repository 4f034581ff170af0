"""Relaxations shared between runs: an opt-in cache on disk, keyed by everything that decides one.

Off unless the environment variable ``LMPNET_RELAX_CACHE`` names a folder (the whole paper's
benchmark sets it to a fresh folder, so that the figure scripts, each in its own process,
relax a network the paper uses several times once: ``benchmarks/whole_paper.py``). Workers
inherit the variable.

:func:`relaxed` is :func:`lmpnet.relax` through the cache. The key (:func:`key`) is the SHA-256
of

- the network: every field of the :class:`~lmpnet.network.Network`, arrays by dtype, shape and
  bytes;
- the law, the engine and every argument of the call, with :func:`lmpnet.relax`'s defaults
  filled in and, for LAMMPS, the engine options resolved by
  :class:`~lmpnet.engines.lammps.LammpsOptions` (an option left out and the same option given
  at its default are one key);
- the code: the bytes of every file of the installed ``lmpnet`` package, and the versions of
  Python, NumPy, SciPy and the LAMMPS module (:func:`code_version`).

So an entry is never stale: a changed network, option, source file or library is another key.
What comes back is the :class:`~lmpnet.relaxation.Relaxed` that the call made the first time
(unpickled, bit for bit: positions, forces, diagnostics; ``timings`` and ``log`` are the first
run's). Only converged relaxations are kept (a non-converged one warns or raises, every time).
Entries are written atomically (a temporary file, then renamed): two processes that compute the
same key write the same bits, the last one wins. A file that cannot be read is recomputed.

A relaxation whose LAMMPS session is used afterwards (a shear of the relaxed state in the same
instance) is not a candidate: a cached state would start a new instance, whose results may
differ from the session's in the last bits. The callers (:mod:`lmpnet.scene.plan`,
:mod:`lmpnet.ensemble`) use the cache only where nothing but the relaxed state is read.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import inspect
import os
import pickle
import platform
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lmpnet.network import Network
from lmpnet.relaxation import Relaxed, relax

__all__ = ["ENVIRONMENT", "code_version", "folder", "key", "relaxed"]

ENVIRONMENT = "LMPNET_RELAX_CACHE"
"""The environment variable that turns the cache on: the folder of its entries."""

_PACKAGE = Path(__file__).resolve().parent
_SIGNATURE = inspect.signature(relax)


def folder() -> Path | None:
    """The cache's folder (``$LMPNET_RELAX_CACHE``), or None when the cache is off."""
    value = os.environ.get(ENVIRONMENT, "")
    return Path(value) if value else None


def _feed(digest, value: Any) -> None:
    """Feed ``value`` to ``digest`` unambiguously (type tags, lengths, sorted mapping keys)."""
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        digest.update(f"array {data.dtype.str} {data.shape} ".encode())
        digest.update(data.tobytes())
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        digest.update(f"dataclass {type(value).__qualname__} ".encode())
        for f in dataclasses.fields(value):
            digest.update(f"{f.name}=".encode())
            _feed(digest, getattr(value, f.name))
    elif isinstance(value, Mapping):
        digest.update(f"mapping {len(value)} ".encode())
        for name in sorted(value, key=repr):
            _feed(digest, name)
            _feed(digest, value[name])
    elif isinstance(value, (list, tuple)):
        digest.update(f"{type(value).__name__} {len(value)} ".encode())
        for item in value:
            _feed(digest, item)
    elif value is None or isinstance(value, (bool, int, float, str, np.generic)):
        digest.update(f"{type(value).__name__} {value!r};".encode())
    else:
        raise TypeError(f"cannot key a {type(value).__qualname__}")


@functools.cache
def code_version() -> str:
    """SHA-256 of every file of the ``lmpnet`` package and of the library versions."""
    from importlib import metadata

    import scipy

    digest = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            digest.update(str(path.relative_to(_PACKAGE)).encode() + b"\0")
            digest.update(path.read_bytes())
    try:
        lammps = metadata.version("lammps")
    except metadata.PackageNotFoundError:
        lammps = None
    versions = (sys.version, platform.machine(), np.__version__, scipy.__version__, lammps)
    digest.update(repr(versions).encode())
    return digest.hexdigest()


def _arguments(law: str, engine: str, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The call's arguments with :func:`lmpnet.relax`'s defaults, LAMMPS options resolved."""
    bound = _SIGNATURE.bind(None, law, engine, **kwargs)
    bound.apply_defaults()
    arguments = dict(bound.arguments)
    del arguments["network"]
    options = arguments.pop("options")
    if engine == "lammps":
        from lmpnet.engines.lammps import LammpsOptions

        options = dataclasses.asdict(LammpsOptions.from_kwargs(dict(options)))
    return {**arguments, "options": options}


def key(network: Network, law: str, engine: str, **kwargs) -> str:
    """The cache key of ``relax(network, law, engine, **kwargs)`` (hex SHA-256)."""
    digest = hashlib.sha256(code_version().encode())
    _feed(digest, network)
    _feed(digest, _arguments(law, engine, kwargs))
    return digest.hexdigest()


def relaxed(network: Network, law: str = "harmonic", engine: str = "lammps", **kwargs) -> Relaxed:
    """``relax(network, law, engine, **kwargs)``, from the cache when it holds the same call.

    With the cache off (:func:`folder` is None) this is :func:`lmpnet.relax` itself.
    """
    where = folder()
    if where is None:
        return relax(network, law, engine, **kwargs)
    try:
        path = where / f"{key(network, law, engine, **kwargs)}.pickle"
    except TypeError:  # a value the key cannot express (an object in the network's params)
        return relax(network, law, engine, **kwargs)
    try:
        with open(path, "rb") as file:
            return pickle.load(file)
    except (OSError, pickle.UnpicklingError, EOFError):
        pass
    result = relax(network, law, engine, **kwargs)
    if result.converged:
        _store(result, where, path)
    return result


def _store(result: Relaxed, where: Path, path: Path) -> None:
    """Write ``result`` to ``path`` atomically (a ``.part`` file renamed); nothing if it does
    not pickle."""
    where.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile(dir=where, suffix=".part", delete=False) as file:
        try:
            pickle.dump(result, file, protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError):
            file.close()
            os.unlink(file.name)
            return
    os.replace(file.name, path)
