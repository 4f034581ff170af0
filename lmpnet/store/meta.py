"""A store's ``meta.h5``: its scene text (verbatim) and its provenance, written once.

:func:`create_meta` links a complete ``meta.h5`` in with :func:`os.link`, which fails if another
process got there first: a store is created exactly once. :func:`read_meta` reads the scene and
provenance back from ``meta.h5``, or from the run file (which holds them too) when ``meta.h5``
is gone or unreadable.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import h5py

from lmpnet.store.hdf5 import (
    FORMAT,
    FORMAT_VERSION,
    LIBVER,
    UNREADABLE,
    fsync,
    read_tree,
    reason,
    set_attrs,
    write_tree,
)
from lmpnet.store.layout import META, temporary
from lmpnet.store.provenance import now

__all__ = ["create_meta", "read_meta"]


def _write_meta(file: h5py.File, scene_text: str, provenance: Mapping[str, Any]) -> None:
    set_attrs(file, {"format": FORMAT, "format_version": FORMAT_VERSION, "created_at": now()})
    file.create_dataset("scene", data=scene_text, dtype=h5py.string_dtype())
    write_tree(file.create_group("provenance"), {}, provenance)


def create_meta(parts: Path, scene_text: str, provenance: Mapping[str, Any]) -> bool:
    """Write ``parts/meta.h5`` (format attributes, ``/scene``, ``/provenance``) if no process
    has yet; True if this call created it."""
    tmp = temporary(parts / "tmp", "meta")
    try:
        with h5py.File(tmp, "w", libver=LIBVER) as f:
            _write_meta(f, scene_text, provenance)
        fsync(tmp)
        os.link(tmp, parts / META)  # fails if another process created the store meanwhile
        fsync(parts)
        return True
    except FileExistsError:
        return False
    finally:
        tmp.unlink(missing_ok=True)


def read_meta(sources: tuple[Path, ...]) -> tuple[str, Mapping[str, Any]]:
    """``(scene text, provenance)`` from the first readable of ``sources`` (``meta.h5``, then the
    run file).

    Raises:
        ValueError: a source is a folder, or not an lmpnet store.
        OSError: no source is readable (naming each one's problem).
    """
    problems = []
    for source in sources:
        if not source.exists():
            continue
        if source.is_dir():
            raise ValueError(
                f"{source} is a directory: a store is a file (e.g. {source / 'run.h5'})"
            )
        try:
            with h5py.File(source, "r") as f:
                if f.attrs.get("format") != FORMAT:
                    raise ValueError(
                        f"{f.filename} is not an lmpnet store (no format = {FORMAT!r})"
                    )
                return f["scene"].asstr()[()], MappingProxyType(read_tree(f["provenance"])[1])
        except ValueError as error:
            if "not an lmpnet store" in str(error):
                raise
            problems.append(f"{source}: {reason(error)}")
        except UNREADABLE as error:
            problems.append(f"{source}: {reason(error)}")
    raise OSError(
        f"the store at {sources[-1]} cannot be read: {'; '.join(problems)} (nothing to "
        "rebuild its scene from; Store.create with the scene text rebuilds it)"
    )
