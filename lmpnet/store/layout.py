"""Where things are in a store: keys, the parts folder, and the attributes the store reserves.

A store is its run file ``run.h5`` and the parts folder ``run.h5.d`` beside it: ``meta.h5``
(scene and provenance), ``ok/<key>.h5`` and ``failed/<key>.h5`` (one part per realization),
``summary.h5``, ``tmp/`` (temporaries being written) and ``corrupt/`` (what
:meth:`~lmpnet.store.Store.repair` moved aside). The full layout: ``docs/store.md``.
"""

from __future__ import annotations

import os
import re
import secrets
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from lmpnet.checks import check_seed
from lmpnet.store.hdf5 import check_path
from lmpnet.store.provenance import host

__all__ = [
    "AGAIN",
    "ASIDE",
    "GROUPS",
    "INFO",
    "KEY",
    "META",
    "SUMMARY",
    "WRITER",
    "check_key",
    "merge",
    "realization_key",
    "temporary",
    "temporary_writer",
]

KEY = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+-]{0,199}")
"""A key: 1 to 200 letters, digits, ``_``, ``+`` or ``-``, starting with a letter or digit."""
GROUPS = {"ok": "realizations", "failed": "failures"}
"""A part's status -> the run file's group that holds it."""
WRITER = ("key", "status", "written_at", "written_by", "lmpnet_version", "lammps_version")
"""The attributes the store sets on a record's group; a run's own attributes may not use them."""
INFO = (*WRITER, "error", "error_type", "traceback")
"""What :attr:`~lmpnet.store.Realization.info` holds: the store's attributes and a failure's."""
META, SUMMARY, ASIDE = "meta.h5", "summary.h5", "corrupt"
AGAIN = "its realization is read from the run file if it holds it, else computed again"


def realization_key(seed: int) -> str:
    """The key of the realization of ``seed``: ``"seed_00003"`` (sorts by seed below 10^5).

    Raises:
        ParameterError (a ValueError): ``seed`` is not an integer >= 0.
    """
    return f"seed_{check_seed(seed):05d}"


def check_key(key: str) -> str:
    """``key`` if it is a valid key (:data:`KEY`), else ValueError."""
    if not isinstance(key, str) or not KEY.fullmatch(key):
        raise ValueError(
            f"key = {key!r}; expected 1 to 200 letters, digits, '_', '+' or '-', starting with a "
            "letter or digit (e.g. 'seed_00003')"
        )
    return key


def merge(arrays, attrs, groups) -> tuple[dict[str, Any], dict[str, Any]]:
    """One flat ``(arrays, attrs)`` record from a record and its stage groups
    ``{stage: (arrays, attrs)}`` (or ``{stage: {"arrays": ..., "attrs": ...}}``).

    Raises:
        ValueError: a bad stage name, a bad group, or a path given twice.
    """
    arrays, attrs = dict(arrays), dict(attrs)
    for stage, record in groups.items():
        check_path(stage, "group")
        if isinstance(record, Mapping):
            unknown = set(record) - {"arrays", "attrs"}
            if unknown:
                raise ValueError(
                    f"groups[{stage!r}] has keys {sorted(unknown)}; "
                    "expected (arrays, attrs) or {'arrays': ..., 'attrs': ...}"
                )
            record = (record.get("arrays", {}), record.get("attrs", {}))
        for target, values in zip((arrays, attrs), record, strict=True):
            for name, value in values.items():
                path = f"{stage}/{name}"
                if path in target:
                    raise ValueError(f"{path!r} is given twice (in the record and in groups)")
                target[path] = value
    return arrays, attrs


def temporary(folder: Path, name: str) -> Path:
    """A new temporary's path in ``folder`` (made if missing): ``<name>~<pid>~<host>~<hex>.tmp``,
    so that :func:`temporary_writer` knows whose it is."""
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"{name}~{os.getpid()}~{host()}~{secrets.token_hex(4)}.tmp"


def temporary_writer(file: Path) -> tuple[int, str] | None:
    """``(pid, host)`` of the process that made the temporary ``file``, or None if the name is
    not :func:`temporary`'s."""
    fields = file.name.removesuffix(".tmp").split("~")
    if not file.name.endswith(".tmp") or len(fields) != 4 or not fields[1].isdigit():
        return None
    return int(fields[1]), fields[2]
