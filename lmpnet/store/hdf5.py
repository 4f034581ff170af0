"""The store's HDF5 files: values as attributes, ``(arrays, attrs)`` trees, atomic writes.

A record is two flat mappings, ``arrays`` ``{"a/b/name": array or str}`` (datasets; ``a/b`` the
groups that hold them) and ``attrs`` ``{"a/b/name": value}`` (attributes of those groups).
:func:`write_tree` writes one under an HDF5 group, :func:`read_tree` reads it back.

Attributes: strings, booleans, integers, floats and numeric arrays are native HDF5 attributes
(booleans an enum FALSE = 0, TRUE = 1, as h5py writes them); anything else (None, mappings,
lists, tuples) is JSON text, and the group's attribute :data:`JSON_ATTRIBUTES` names those
(tuples come back as lists; non-finite floats inside JSON are ``NaN`` and ``Infinity``). Every
dataset gets ``units`` and ``description`` attributes, and a group's scalar attributes are
described by its JSON attributes ``units_of`` and ``description_of`` (:mod:`lmpnet.units`);
they are not part of the record read back.

Files are never modified in place (HDF5 is not journaled): :func:`write_file` writes a
temporary, fsyncs it and renames it over its target (the design: ``docs/store.md``).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from lmpnet.units import describe

__all__ = [
    "DESCRIBED",
    "FORMAT",
    "FORMAT_VERSION",
    "JSON_ATTRIBUTES",
    "LIBVER",
    "UNREADABLE",
    "alive",
    "check_path",
    "fsync",
    "get_attrs",
    "locked",
    "read_tree",
    "reason",
    "set_attrs",
    "write_file",
    "write_tree",
]

FORMAT = "lmpnet-store"
FORMAT_VERSION = 1

LIBVER = ("v108", "v110")
"""h5py's ``libver`` (v108: dense attribute storage, so attributes may exceed 64 kB; any
HDF5 >= 1.10 reads the files)."""
JSON_ATTRIBUTES = "json_attributes"
"""The attribute naming a group's JSON-encoded attributes."""
DESCRIBED = ("units_of", "description_of")
"""A group's description of its scalar attributes: not part of the record read back."""
UNREADABLE = (OSError, KeyError, RuntimeError, ValueError)
"""What h5py raises on a file that is not (or no longer) HDF5: truncated, zero-length, random."""


def reason(error: BaseException) -> str:
    """The first line of ``error``'s message (at most 300 characters), or its type's name."""
    text = str(error).strip() or type(error).__name__
    return text.splitlines()[0][:300]


# -- values <-> HDF5 ---------------------------------------------------------------------------


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return dict(value)
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def _native(value: Any) -> Any:
    """``value`` as a native HDF5 attribute, or None when it has to be JSON."""
    if isinstance(value, str):
        return value if "\x00" not in value else None  # HDF5 strings end at a NUL; JSON escapes it
    if isinstance(value, (bool, np.bool_)):
        return np.bool_(value)
    if isinstance(value, (int, np.integer)):
        return np.int64(value) if -(2**63) <= value < 2**63 else None
    if isinstance(value, (float, np.floating)):
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf" and value.ndim >= 1:
        return value
    return None


def set_attrs(obj: h5py.HLObject, values: Mapping[str, Any]) -> None:
    """Set ``values`` as attributes of ``obj`` (native, or JSON listed in :data:`JSON_ATTRIBUTES`).

    Raises:
        TypeError: a value that neither HDF5 nor JSON can hold.
        ValueError: the reserved name :data:`JSON_ATTRIBUTES`.
    """
    encoded = []
    for name, value in values.items():
        if name == JSON_ATTRIBUTES:
            raise ValueError(
                f"attribute name {JSON_ATTRIBUTES!r} is reserved (it lists the JSON attributes)"
            )
        native = _native(value)
        if native is None:
            try:
                native = json.dumps(value, default=_json_default)
            except (TypeError, ValueError) as error:
                raise TypeError(
                    f"attribute {name!r} = {value!r} cannot be stored: {error}"
                ) from None
            encoded.append(name)
        obj.attrs[name] = native
    if encoded:
        obj.attrs[JSON_ATTRIBUTES] = np.array(sorted(encoded), dtype=h5py.string_dtype())


def get_attrs(obj: h5py.HLObject) -> dict[str, Any]:
    """The attributes of ``obj`` as :func:`set_attrs` was given them (JSON decoded; numpy scalars
    as Python ones; the descriptions :data:`DESCRIBED` left out)."""
    encoded = set(obj.attrs.get(JSON_ATTRIBUTES, ()))
    out = {}
    for name, value in obj.attrs.items():
        if name == JSON_ATTRIBUTES or name in DESCRIBED:
            continue
        if name in encoded:
            value = json.loads(value)
        elif isinstance(value, np.generic):
            value = value.item()
        out[name] = value
    return out


def check_path(path: str, what: str) -> str:
    """``path`` if it is a non-empty name with non-empty parts between ``/``, else ValueError."""
    if not isinstance(path, str) or not path or any(not part for part in path.split("/")):
        raise ValueError(f"{what} name {path!r}: expected a non-empty name, '/' between groups")
    return path


def write_tree(group: h5py.Group, arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> None:
    """Write flat ``{"a/b/name": value}`` mappings: datasets, and attributes of (sub-)groups."""
    for path, value in arrays.items():
        check_path(path, "array")
        if isinstance(value, str):
            if "\x00" in value:
                raise ValueError(f"array {path!r}: a string dataset cannot hold NUL characters")
            dataset = group.create_dataset(path, data=value, dtype=h5py.string_dtype())
            _describe(dataset, path)  # a scalar string (a LAMMPS log) is described too
            continue
        array = np.asarray(value)
        if array.dtype.kind == "U":
            dataset = group.create_dataset(
                path, data=array.astype(object), dtype=h5py.string_dtype()
            )
        elif array.dtype.kind in "biufc":
            dataset = group.create_dataset(path, data=array)
        else:
            raise TypeError(
                f"array {path!r} has dtype {array.dtype}; expected numbers, booleans or strings"
            )
        _describe(dataset, path)
    by_group: dict[str, dict[str, Any]] = {}
    for path, value in attrs.items():
        parent, _, name = check_path(path, "attribute").rpartition("/")
        by_group.setdefault(parent, {})[name] = value
    for parent, values in by_group.items():
        set_attrs(
            group.require_group(parent) if parent else group,
            {**values, **_descriptions(parent, values)},
        )


def _describe(dataset: h5py.Dataset, path: str) -> None:
    """A dataset's ``units`` and ``description`` (:mod:`lmpnet.units`), where it has them."""
    found = describe(path)
    if found is not None:
        dataset.attrs["units"], dataset.attrs["description"] = found
    elif h5py.check_string_dtype(dataset.dtype):
        dataset.attrs["units"], dataset.attrs["description"] = "text", path.rpartition("/")[2]


def _descriptions(parent: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """``units_of`` and ``description_of`` (``{name: ...}``) for a group's scalar attributes."""
    units, descriptions = {}, {}
    for name in values:
        found = describe(f"{parent}/{name}" if parent else name)
        if found is not None:
            units[name], descriptions[name] = found
    return {"units_of": units, "description_of": descriptions} if units else {}


def read_tree(group: h5py.Group) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of everything under ``group``, paths relative to it (what
    :func:`write_tree` wrote; string datasets as ``str`` or arrays of ``str``)."""
    arrays: dict[str, Any] = {}
    attrs = dict(get_attrs(group))

    def visit(name: str, obj: h5py.HLObject) -> None:
        if isinstance(obj, h5py.Dataset):
            if h5py.check_string_dtype(obj.dtype):
                value = obj.asstr()[()]
                arrays[name] = value if obj.ndim == 0 else np.array(value.tolist(), dtype=str)
            else:
                arrays[name] = np.asarray(obj[()])
        else:
            attrs.update({f"{name}/{key}": value for key, value in get_attrs(obj).items()})

    group.visititems(visit)
    return arrays, attrs


# -- atomic files --------------------------------------------------------------------------------


def fsync(path: Path) -> None:
    """Flush ``path`` (a file or a folder) to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def locked(path: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``path`` (created if missing) for the ``with`` block."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # released when the descriptor closes, or the process dies
        yield
    finally:
        os.close(fd)


def alive(pid: int) -> bool:
    """Whether process ``pid`` (on this host) exists."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def write_file(tmp: Path, target: Path, write: Callable[[h5py.File], None]) -> None:
    """Write a new HDF5 file ``tmp`` with ``write(file)``, fsync it and rename it to ``target``.

    All or nothing: ``target`` is then the complete new file, or else what it was before (the
    temporary is removed on any error). The folder is fsync'ed after the rename.
    """
    try:
        with h5py.File(tmp, "w", libver=LIBVER) as f:
            write(f)
        fsync(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync(target.parent)
