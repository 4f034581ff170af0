r"""The results store: one HDF5 file per run, one group per realization, with provenance.

A run keeps its results in ``run.h5``, built from one small part per realization kept in the
folder ``run.h5.d`` next to it::

    from lmpnet.records import relaxed_to_record

    store = Store.create("run.h5", scene_text, {"seeds": seeds}, exist_ok=True)
    for seed in seeds:
        key = realization_key(seed)                     # "seed_00003"
        if key in store:                                # resume: skip what is committed
            continue
        try:
            arrays, attrs = relaxed_to_record(lmpnet.relax(lmpnet.make_network("I", seed=seed)))
        except Exception as error:                      # recorded; the others go on
            store.write_failure(key, error, {"seed": seed})
        else:
            store.write_realization(key, arrays, {**attrs, "seed": seed})
    store.consolidate()                                 # run.h5, readable with h5py alone

A realization with several stages (relaxed, sheared, measured) is one key whose stages are
sub-groups (``groups=`` of :meth:`Store.write_realization`;
:func:`lmpnet.records.modulus_to_record` writes a shear-modulus measurement that way,
:func:`lmpnet.records.mapping_to_record` any nested dict of arrays and scalars) and whose scalar
measurements are attributes. It is committed all at once, when it finishes. What is derived
from all realizations (the ensemble stages) is one more record, :meth:`Store.write_summary`.

Design: parts, atomic renames, a derived run file
--------------------------------------------------
HDF5 is not journaled: a process killed while it writes into an HDF5 file can leave the whole file
unreadable (superblock, B-trees and free-space records are updated in place), and several
processes cannot write one file (SWMR allows a single writer, and a killed SWMR writer leaves a
file that needs ``h5clear``). So no HDF5 file of the store is ever modified in place:

- A realization is written to a private temporary file in ``run.h5.d/tmp/``, closed, fsync'ed and
  moved to ``run.h5.d/ok/<key>.h5`` (a failure to ``failed/<key>.h5``) with :func:`os.replace`,
  an atomic rename on POSIX; the folder is fsync'ed after it. A file in ``ok/`` or ``failed/`` is
  therefore complete, and a SIGKILL at any moment leaves at most an orphaned temporary, which is
  never read (the next :meth:`Store.consolidate` deletes it once its writer's pid is gone).
- :meth:`Store.done` is a directory listing: resuming recomputes exactly the keys with no
  committed part. A success replaces a failure of the same key (the success is renamed in first,
  then the failure removed; if a kill falls between, the success wins).
- Writers of different realizations write different files and need no lock; two writers of the
  same key each rename a complete file, and the last one wins. The store is created once:
  :meth:`Store.create` links its ``meta.h5`` in with :func:`os.link`, which fails if another
  process got there first (that one's scene must then be the same).
- ``run.h5`` is derived. :meth:`Store.consolidate` copies every part (with ``h5py``'s
  ``H5Ocopy``) into a temporary file and renames it over ``run.h5``; an ``fcntl`` lock on
  ``run.h5.d/.lock`` makes concurrent consolidations take turns, so an older snapshot never
  replaces a newer one. A kill during consolidation leaves the previous ``run.h5`` (or none).
  Parts are copied rather than external-linked so that ``run.h5`` is one self-contained file that
  can be moved or sent alone. A store whose ``run.h5.d`` is gone is read, and resumed, from
  ``run.h5``: a key is committed if ``run.h5`` or a part holds it (a part beats ``run.h5``, a
  success beats a failure).

Costs and limits: consolidation rewrites the whole file (300 MB of parts in 0.5 s here, 1.3 s on
a loaded machine) and the parts double the disk use until they are deleted. Atomic rename and
fsync are only as good as the filesystem (right on local ext4/xfs; on network filesystems check
``rename`` and ``flock``). Orphaned temporaries are recognised by pid on the same host only;
``os.link`` needs a filesystem with hard links.

File layout
-----------
``run.h5`` is plain HDF5 (written by h5py with ``libver=("v108", "v110")``: any HDF5 >= 1.10
reads it)::

    /                          attrs: format = "lmpnet-store", format_version = 1, created_at,
                               consolidated_at, n_realizations, n_failures
    /scene                     string dataset: the scene text, verbatim
    /provenance                attrs: lmpnet_version, lammps_version, python_version,
                               numpy_version, scipy_version, h5py_version, hdf5_version, host,
                               platform, command, created_at, and what the run passed
                               (seeds, engine settings, ...)
    /realizations/<key>        one group per committed realization, e.g. "seed_00003".
                               attrs: key, status = "ok", written_at, written_by ("host:pid"),
                               lmpnet_version, lammps_version (of the process that wrote it;
                               "not loaded" if it never loaded LAMMPS), and the run's own
                               attributes (seed, measurements such as mu)
    /realizations/<key>/...    its datasets, and one sub-group per stage if it has stages
    /failures/<key>            one group per realization that failed and has no success.
                               attrs: key, status = "failed", error (the message), error_type,
                               traceback, written_at, ..., and the run's own attributes
    /summary                   the ensemble stages, if the run wrote them (Store.write_summary,
                               part run.h5.d/summary.h5): attrs written_at, written_by, ...,
                               and the run's own (e.g. the keys it summarizes)

What a realization's arrays and attributes are (a relaxed state, a shear modulus, a scene's
realization, an ensemble summary) is :mod:`lmpnet.records`'s business; the store keeps any
``(arrays, attrs)`` record. Lengths are in units of ``l_tri``; node ``i`` is row ``i``.

Attributes: strings, booleans, integers, floats and numeric arrays are native HDF5 attributes
(booleans as h5py writes them, an enum FALSE = 0, TRUE = 1). Anything else (None, mappings, lists,
tuples) is JSON text, and the group's attribute ``json_attributes`` names those attributes: decode
them with ``json.loads`` (tuples come back as lists; non-finite floats inside JSON are ``NaN`` and
``Infinity``, which Python's json reads). Reading with h5py alone::

    import json, h5py
    with h5py.File("run.h5", "r") as f:
        scene = f["scene"].asstr()[()]
        for key, g in f["realizations"].items():
            x = g["positions"][()]                     # (N, 2) relaxed positions
            options = json.loads(g.attrs["options"])
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import json
import logging
import os
import platform
import re
import secrets
import socket
import sys
import traceback
from collections.abc import Iterator, Mapping
from datetime import datetime, timezone
from pathlib import Path
from types import MappingProxyType
from typing import Any

import h5py
import numpy as np

from lmpnet.records import Realization
from lmpnet.units import describe

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "Realization",
    "Store",
    "environment",
    "lammps_version",
    "realization_key",
]

FORMAT = "lmpnet-store"
FORMAT_VERSION = 1

_LIBVER = ("v108", "v110")  # v108: dense attribute storage, so attributes may exceed 64 kB
_KEY = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+-]{0,199}")
_GROUPS = {"ok": "realizations", "failed": "failures"}
_JSON = "json_attributes"
# The attributes the store sets on a realization's group; a run's own attributes may not use them.
_WRITER = ("key", "status", "written_at", "written_by", "lmpnet_version", "lammps_version")
_INFO = (*_WRITER, "error", "error_type", "traceback")
# A group's description of its scalar attributes (lmpnet.units): not part of the record read back.
_DESCRIBED = ("units_of", "description_of")
_ASIDE = "corrupt"  # where Store.repair moves the files it cannot read: run.h5.d/corrupt/
# What h5py raises on a file that is not (or no longer) HDF5: truncated, zero-length, random.
_UNREADABLE = (OSError, KeyError, RuntimeError, ValueError)

_AGAIN = "its realization is read from the run file if it holds it, else computed again"

logger = logging.getLogger(__name__)


# -- provenance ------------------------------------------------------------------------------


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _host() -> str:
    return socket.gethostname().replace("~", "-").replace("/", "-")


def _lmpnet_version() -> str:
    import lmpnet  # at call time: lmpnet/__init__.py may import this module

    return lmpnet.__version__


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


def environment() -> dict[str, Any]:
    """What produced a run: package versions, host, platform, command line and date (UTC)."""
    import scipy

    return {
        "lmpnet_version": _lmpnet_version(),
        "lammps_version": lammps_version(),
        "python_version": platform.python_version(),
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "h5py_version": h5py.__version__,
        "hdf5_version": h5py.version.hdf5_version,
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "command": list(sys.argv),
        "created_at": _now(),
    }


def realization_key(seed: int) -> str:
    """The key of the realization of ``seed``: ``"seed_00003"`` (sorts by seed below 10^5)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r}; expected an integer >= 0")
    return f"seed_{int(seed):05d}"


def _check_key(key: str) -> str:
    if not isinstance(key, str) or not _KEY.fullmatch(key):
        raise ValueError(
            f"key = {key!r}; expected 1 to 200 letters, digits, '_', '+' or '-', starting with a "
            "letter or digit (e.g. 'seed_00003')"
        )
    return key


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


def _set_attrs(obj: h5py.HLObject, values: Mapping[str, Any]) -> None:
    encoded = []
    for name, value in values.items():
        if name == _JSON:
            raise ValueError(f"attribute name {_JSON!r} is reserved (it lists the JSON attributes)")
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
        obj.attrs[_JSON] = np.array(sorted(encoded), dtype=h5py.string_dtype())


def _get_attrs(obj: h5py.HLObject) -> dict[str, Any]:
    encoded = set(obj.attrs.get(_JSON, ()))
    out = {}
    for name, value in obj.attrs.items():
        if name == _JSON or name in _DESCRIBED:
            continue
        if name in encoded:
            value = json.loads(value)
        elif isinstance(value, np.generic):
            value = value.item()
        out[name] = value
    return out


def _check_path(path: str, what: str) -> str:
    if not isinstance(path, str) or not path or any(not part for part in path.split("/")):
        raise ValueError(f"{what} name {path!r}: expected a non-empty name, '/' between groups")
    return path


def _write_tree(group: h5py.Group, arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> None:
    """Write flat ``{"a/b/name": value}`` mappings: datasets, and attributes of (sub-)groups."""
    for path, value in arrays.items():
        _check_path(path, "array")
        if isinstance(value, str):
            if "\x00" in value:
                raise ValueError(f"array {path!r}: a string dataset cannot hold NUL characters")
            group.create_dataset(path, data=value, dtype=h5py.string_dtype())
            continue
        array = np.asarray(value)
        if array.dtype.kind == "U":
            dataset = group.create_dataset(path, data=array.astype(object),
                                           dtype=h5py.string_dtype())  # fmt: skip
        elif array.dtype.kind in "biufc":
            dataset = group.create_dataset(path, data=array)
        else:
            raise TypeError(
                f"array {path!r} has dtype {array.dtype}; expected numbers, booleans or strings"
            )
        _describe(dataset, path)
    by_group: dict[str, dict[str, Any]] = {}
    for path, value in attrs.items():
        parent, _, name = _check_path(path, "attribute").rpartition("/")
        by_group.setdefault(parent, {})[name] = value
    for parent, values in by_group.items():
        _set_attrs(group.require_group(parent) if parent else group,
                   {**values, **_descriptions(parent, values)})  # fmt: skip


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


def _read_tree(group: h5py.Group) -> tuple[dict[str, Any], dict[str, Any]]:
    arrays: dict[str, Any] = {}
    attrs = dict(_get_attrs(group))

    def visit(name: str, obj: h5py.HLObject) -> None:
        if isinstance(obj, h5py.Dataset):
            if h5py.check_string_dtype(obj.dtype):
                value = obj.asstr()[()]
                arrays[name] = value if obj.ndim == 0 else np.array(value.tolist(), dtype=str)
            else:
                arrays[name] = np.asarray(obj[()])
        else:
            attrs.update({f"{name}/{key}": value for key, value in _get_attrs(obj).items()})

    group.visititems(visit)
    return arrays, attrs


# -- atomic files --------------------------------------------------------------------------------


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # released when the descriptor closes, or the process dies
        yield
    finally:
        os.close(fd)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _write_meta(file: h5py.File, scene_text: str, provenance: Mapping[str, Any]) -> None:
    _set_attrs(file, {"format": FORMAT, "format_version": FORMAT_VERSION, "created_at": _now()})
    file.create_dataset("scene", data=scene_text, dtype=h5py.string_dtype())
    _write_tree(file.create_group("provenance"), {}, provenance)


def _reason(error: BaseException) -> str:
    text = str(error).strip() or type(error).__name__
    return text.splitlines()[0][:300]


def _problem(file: Path, group: str | None) -> str | None:
    """Why ``file`` cannot serve the store (it does not open, or lacks ``group``), or None."""
    try:
        with h5py.File(file, "r") as f:
            if group is not None and f.get(group) is None:
                held = sorted(k for g in _GROUPS.values() if g in f for k in f[g])
                return f"does not hold {group!r}" + (f" (it holds {held[:3]})" if held else "")
            if group is None and f.attrs.get("format") != FORMAT:
                return f"not an lmpnet store (no format = {FORMAT!r})"
    except FileNotFoundError:
        return None  # moved or replaced meanwhile: nothing to repair
    except _UNREADABLE as error:
        return f"unreadable ({_reason(error)})"
    return None


def _set_aside_unreadable_meta(path: Path, parts: Path) -> list[str]:
    """Before :meth:`Store.create` opens a store: move an unreadable ``meta.h5`` (and run file)
    into ``corrupt/``, so that the store is made again from the scene text (the parts kept)."""
    notes = []
    meta = parts / "meta.h5"
    for file, then in ((meta, "made again from the scene text or the run file"),
                       (path, "rebuilt from the parts")):  # fmt: skip
        if not file.exists() or file.is_dir():
            continue
        problem = _problem(file, "scene")
        if problem is None:
            continue
        if file == path and not parts.is_dir():
            continue  # no parts to rebuild it from: Store(path) names it and stops
        aside = parts / _ASIDE
        aside.mkdir(parents=True, exist_ok=True)
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        target = aside / f"{file.name}~{stamp}~{secrets.token_hex(3)}"
        with contextlib.suppress(FileNotFoundError):
            os.replace(file, target)
            note = f"{file}: {problem}; moved aside to {target} ({then})"
            logger.warning("store repair: %s", note)
            notes.append(note)
    return notes


# -- the store --------------------------------------------------------------------------------


class Store:
    """A results store: ``path`` (the consolidated run file) and its parts folder ``path.d``.

    Open an existing store with ``Store(path)``; make one with :meth:`Store.create`. See the
    module docstring for the design and the file layout.

    Example:
        >>> import tempfile, numpy as np
        >>> folder = tempfile.TemporaryDirectory()
        >>> scene = "[network]\\nkind = 'I'\\n"
        >>> store = Store.create(f"{folder.name}/run.h5", scene, {"seeds": [0, 1]})
        >>> store.write_realization("seed_00000", {"x": np.arange(3.0)}, {"mu": 1.5})
        >>> store.write_failure("seed_00001", "did not converge", {"seed": 1})
        >>> sorted(store.done()), store.failures()
        (['seed_00000'], {'seed_00001': 'did not converge'})
        >>> store.read_realization("seed_00000").attrs
        {'mu': 1.5}
        >>> store.consolidate().name
        'run.h5'
        >>> folder.cleanup()
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.parts = Path(f"{self.path}.d")
        if not (self._meta_file.exists() or self.path.exists()):
            raise FileNotFoundError(
                f"no store at {self.path}: neither {self._meta_file} nor {self.path} exists "
                "(make one with Store.create)"
            )
        self.repaired: list[str] = []
        self._scene = None  # the parsed scene, read when first needed (_relax_setting)
        """What :meth:`repair` (and :meth:`create`) moved aside, one line each."""
        problems = []
        for source in (self._meta_file, self.path):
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
                    self._scene_text = f["scene"].asstr()[()]
                    self._provenance = MappingProxyType(_read_tree(f["provenance"])[1])
                break
            except ValueError as error:
                if "not an lmpnet store" in str(error):
                    raise
                problems.append(f"{source}: {_reason(error)}")
            except _UNREADABLE as error:
                problems.append(f"{source}: {_reason(error)}")
        else:
            raise OSError(
                f"the store at {self.path} cannot be read: {'; '.join(problems)} (nothing to "
                "rebuild its scene from; Store.create with the scene text rebuilds it)"
            )

    @classmethod
    def create(
        cls,
        path: str | os.PathLike,
        scene_text: str,
        provenance: Mapping[str, Any] | None = None,
        *,
        exist_ok: bool = False,
        same_scene=None,
    ) -> Store:
        """Make a store for a run of ``scene_text``, or (``exist_ok``) open the existing one.

        Args:
            path: the run file, e.g. ``"run.h5"``; the parts go to ``run.h5.d``.
            scene_text: the scene file's text, stored verbatim.
            provenance: what the run wants recorded (seeds, engine settings...), added to
                :func:`environment` (its keys win).
            exist_ok: open an existing store of the same scene (to resume) instead of raising.
            same_scene: ``f(stored_text) -> bool``: whether the stored scene text is the same
                scene as ``scene_text`` although the texts differ (``lmpnet.run`` compares the
                parsed scenes: a comment or a reordered key is the same scene). Default: the
                texts must be equal.

        Raises:
            FileExistsError: the store exists and ``exist_ok`` is False.
            ValueError: the existing store holds another scene, or the text has a NUL.
        """
        if not isinstance(scene_text, str) or "\x00" in scene_text:
            raise ValueError("scene_text: expected the scene file's text (a str without NUL)")
        path = Path(path)
        if path.is_dir():
            raise ValueError(
                f"{path} is a directory: the store's run file is a file (e.g. {path / 'run.h5'})"
            )
        parts = Path(f"{path}.d")
        meta = parts / "meta.h5"
        moved = _set_aside_unreadable_meta(path, parts)
        if not (meta.exists() or path.exists()):
            (parts / "tmp").mkdir(parents=True, exist_ok=True)
            tmp = parts / "tmp" / f"meta~{os.getpid()}~{_host()}~{secrets.token_hex(4)}.tmp"
            try:
                with h5py.File(tmp, "w", libver=_LIBVER) as f:
                    _write_meta(f, scene_text, {**environment(), **(provenance or {})})
                _fsync(tmp)
                os.link(tmp, meta)  # fails if another process created the store meanwhile
                _fsync(parts)
                store = cls(path)
                store.repaired += moved
                return store
            except FileExistsError:
                pass
            finally:
                tmp.unlink(missing_ok=True)
        if not exist_ok:
            raise FileExistsError(f"a store exists at {path} (pass exist_ok=True to resume it)")
        store = cls(path)
        store.repaired += moved
        if store.scene_text != scene_text and not (same_scene and same_scene(store.scene_text)):
            raise ValueError(
                f"the store at {path} holds another scene; resuming would mix runs "
                "(use another path)"
            )
        return store

    # -- what is in it -------------------------------------------------------------------------

    @property
    def _meta_file(self) -> Path:
        return self.parts / "meta.h5"

    @property
    def _tmp(self) -> Path:
        return self.parts / "tmp"

    def _meta_source(self) -> Path:
        return self._meta_file if self._meta_file.exists() else self.path

    def _relax_setting(self, key: str) -> dict[str, Any] | None:
        """The law, engine and tolerance the store's scene relaxes realization ``key`` with (a
        sweep: its point's), or None when the scene cannot be read."""
        from lmpnet.scene import load_scene

        try:
            if self._scene is None:  # parsed once per store (parsing validates it)
                self._scene = load_scene(self.scene_text)
            scene = self._scene
            if scene.is_sweep:
                scene = scene.points[int(key[1:4])].scene
        except (ValueError, IndexError, OSError):
            return None
        return {"law": scene.law.name, "engine": scene.engine.name, "ftol": scene.engine.ftol}

    @property
    def scene_text(self) -> str:
        """The scene text, verbatim."""
        return self._scene_text

    @property
    def provenance(self) -> Mapping[str, Any]:
        """The run's provenance (read-only): :func:`environment` and what the run passed."""
        return self._provenance

    def _index(self) -> dict[str, tuple[str, Path]]:
        """``{key: (status, file)}``; later sources override earlier ones (see the docstring)."""
        consolidated: dict[str, list[str]] = {"ok": [], "failed": []}
        if self.path.exists():
            with self._open(self.path) as f:
                for status, group in _GROUPS.items():
                    consolidated[status] = list(f.get(group, ()))
        index = {}
        for status in ("failed", "ok"):
            index.update({key: (status, self.path) for key in consolidated[status]})
            folder = self.parts / status
            if folder.is_dir():
                for entry in os.scandir(folder):
                    key, suffix = os.path.splitext(entry.name)
                    if suffix == ".h5" and _KEY.fullmatch(key):
                        index[key] = (status, Path(entry.path))
        return index

    def done(self) -> set[str]:
        """The keys of the committed (successful) realizations. Failures are not done."""
        return {key for key, (status, _) in self._index().items() if status == "ok"}

    def realizations(self) -> list[str]:
        """The committed realizations' keys, sorted."""
        return sorted(self.done())

    def failures(self) -> dict[str, str]:
        """``{key: error message}`` of the realizations that failed and have no success."""
        out = {}
        for key, (status, _) in sorted(self._index().items()):
            if status == "failed":
                with contextlib.suppress(KeyError):  # succeeded since the listing
                    out[key] = self.read_realization(key).error
        return out

    def __repr__(self) -> str:
        index = self._index()
        n_ok = sum(status == "ok" for status, _ in index.values())
        return f"Store({str(self.path)!r}, {n_ok} realizations, {len(index) - n_ok} failures)"

    def _open(self, file: Path) -> h5py.File:
        """``file`` open for reading; an unreadable one is an OSError naming it and the cure."""
        try:
            return h5py.File(file, "r")
        except FileNotFoundError:
            raise
        except _UNREADABLE as error:
            raise OSError(
                f"{file} cannot be read ({_reason(error)}): Store.repair() (run by `lmpnet run` "
                "and Store.consolidate) moves it aside, and the run recomputes or rebuilds it"
            ) from error

    def _locate(self, key: str) -> tuple[str, Path] | None:
        """``(status, file)`` of ``key``, in the order of :meth:`_index`, or None."""
        with contextlib.ExitStack() as stack:
            consolidated = None
            if self.path.exists():
                consolidated = stack.enter_context(self._open(self.path))
            for status in ("ok", "failed"):
                part = self.parts / status / f"{key}.h5"
                if part.exists():
                    return status, part
                if consolidated is not None and f"{_GROUPS[status]}/{key}" in consolidated:
                    return status, self.path
        return None

    def __contains__(self, key: str) -> bool:
        entry = self._locate(_check_key(key))
        return entry is not None and entry[0] == "ok"

    def read_realization(self, key: str) -> Realization:
        """Read one realization (or failure) back. Raises KeyError if it is not in the store."""
        _check_key(key)
        for _ in range(2):  # a failure part can vanish when a success replaces it: look again
            entry = self._locate(key)
            if entry is None:
                raise KeyError(f"{key!r} is not in the store at {self.path}")
            status, file = entry
            try:
                with self._open(file) as f:
                    group = f.get(f"{_GROUPS[status]}/{key}")
                    if group is None:
                        raise OSError(f"{file} does not hold {key!r} (Store.repair() moves it "
                                      "aside)")  # fmt: skip
                    arrays, attrs = _read_tree(group)
            except FileNotFoundError:
                continue
            info = {name: attrs.pop(name) for name in _INFO if name in attrs}
            del info["key"], info["status"]
            return Realization(key, status, arrays, attrs, info, self._relax_setting(key))
        raise KeyError(f"{key!r} vanished from the store at {self.path} while being read")

    @property
    def _summary_file(self) -> Path:
        return self.parts / "summary.h5"

    def _summary_source(self) -> Path | None:
        if self._summary_file.exists():
            return self._summary_file
        if self.path.exists():
            with h5py.File(self.path, "r") as f:
                if "summary" in f:
                    return self.path
        return None

    def read_summary(self) -> Realization | None:
        """The ensemble summary (:meth:`write_summary`), or None if none was written.

        It reads like a realization: ``key = status = "summary"``, its ``arrays``, ``attrs``
        and ``info`` (``written_at``, ``written_by``, ``lmpnet_version``, ``lammps_version``).
        """
        source = self._summary_source()
        if source is None:
            return None
        with h5py.File(source, "r") as f:
            arrays, attrs = _read_tree(f["summary"])
        info = {name: attrs.pop(name) for name in _INFO if name in attrs}
        return Realization("summary", "summary", arrays, attrs, info)

    # -- writing ------------------------------------------------------------------------------

    def write_summary(self, arrays: Mapping[str, Any], attrs: Mapping[str, Any] | None = None):
        """Commit the ensemble summary atomically, replacing the previous one.

        Args:
            arrays, attrs: the record (as for :meth:`write_realization`), e.g.
                :func:`lmpnet.records.mapping_to_record` of the summarized ensemble.
        """
        self._commit(self._summary_file, "summary", dict(arrays), dict(attrs or {}), {})

    def write_realization(
        self,
        key: str,
        arrays: Mapping[str, Any],
        attrs: Mapping[str, Any] | None = None,
        groups: Mapping[str, Any] | None = None,
    ) -> None:
        """Commit one realization atomically (replacing a previous one or a failure of ``key``).

        Args:
            key: e.g. :func:`realization_key` ``(seed)``.
            arrays: ``{name: array or str}``; a name ``"a/b"`` is dataset ``b`` of group ``a``.
            attrs: ``{name: value}``, attributes (of sub-groups for names with ``/``).
            groups: ``{stage: (arrays, attrs)}`` (or ``{stage: {"arrays": ..., "attrs": ...}}``),
                written as sub-groups, e.g. ``{"relaxed": relaxed_to_record(state)}``.
        """
        arrays, attrs = _merge(arrays, attrs or {}, groups or {})
        self._commit_key(key, "ok", arrays, attrs, {})
        (self.parts / "failed" / f"{key}.h5").unlink(missing_ok=True)

    def write_failure(
        self,
        key: str,
        error: BaseException | str | Mapping[str, str],
        attrs: Mapping[str, Any] | None = None,
        arrays: Mapping[str, Any] | None = None,
    ) -> None:
        """Commit the failure of ``key``: its error (message, type, traceback) and ``attrs``.

        Args:
            key: the realization's key.
            error: the exception, its message, or ``{"error", "error_type", "traceback"}``
                (an error a worker process caught and sent back as text).
            attrs: the run's attributes (e.g. the seed).
            arrays: what was reached (e.g. ``relaxed_to_record(error.result)[0]``).
        """
        if isinstance(error, BaseException):
            info = {
                "error": str(error),
                "error_type": type(error).__qualname__,
                "traceback": "".join(traceback.format_exception(error)),
            }
        elif isinstance(error, Mapping):
            info = {name: str(error.get(name, "")) for name in ("error", "error_type", "traceback")}
        else:
            info = {"error": str(error), "error_type": "", "traceback": ""}
        arrays, attrs = _merge(arrays or {}, attrs or {}, {})
        self._commit_key(key, "failed", arrays, attrs, info)

    def _temporary(self, name: str) -> Path:
        self._tmp.mkdir(parents=True, exist_ok=True)
        return self._tmp / f"{name}~{os.getpid()}~{_host()}~{secrets.token_hex(4)}.tmp"

    def _commit_key(self, key, status, arrays, attrs, info) -> None:
        target = self.parts / status / f"{_check_key(key)}.h5"
        self._commit(target, f"{_GROUPS[status]}/{key}", arrays, attrs,
                     {"key": key, "status": status, **info})  # fmt: skip

    def _commit(self, target: Path, group: str, arrays, attrs, info) -> None:
        """Write ``group`` of a new file, then rename it to ``target``: all or nothing."""
        reserved = sorted(set(attrs) & {*_INFO, _JSON}
                          | {a for a in attrs if a.rpartition("/")[2] in _DESCRIBED})  # fmt: skip
        if reserved:
            raise ValueError(f"attrs {reserved} are reserved for the store (see store._INFO)")
        info = {
            "written_at": _now(),
            "written_by": f"{socket.gethostname()}:{os.getpid()}",
            "lmpnet_version": _lmpnet_version(),
            "lammps_version": _loaded_lammps_version(),
            **info,
        }
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = self._temporary(target.stem)
        try:
            with h5py.File(tmp, "w", libver=_LIBVER) as f:
                _write_tree(f.create_group(group), arrays, {**info, **attrs})
            _fsync(tmp)
            os.replace(tmp, target)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        _fsync(target.parent)

    def _sweep(self) -> None:
        """Delete temporaries whose writer (on this host) is gone: a killed writer's leftovers."""
        if not self._tmp.is_dir():
            return
        host = _host()
        for file in self._tmp.glob("*.tmp"):
            fields = file.name[: -len(".tmp")].split("~")
            if len(fields) != 4 or not fields[1].isdigit():
                continue
            if fields[2] == host and not _alive(int(fields[1])):
                file.unlink(missing_ok=True)

    def repair(self) -> list[str]:
        """Move every file of the store that cannot be read aside, so that it blocks nothing.

        A part (``ok/<key>.h5``, ``failed/<key>.h5``) that does not open (truncated,
        zero-length, not HDF5) or does not hold its own key (a part copied over another) is
        moved to ``run.h5.d/corrupt/``: its realization is then missing, and the next run
        computes it again. An unreadable ``summary.h5`` is moved aside (a run writes it again)
        and so is an unreadable run file when the parts are there (:meth:`consolidate`
        rebuilds it from them). A good file is never moved, and nothing is deleted.

        Returns:
            One line per file moved: the file, why, and where it went (also in
            :attr:`repaired`, and logged as a warning on the ``lmpnet.store`` logger).
        """
        notes: list[str] = []
        if not self.parts.is_dir():
            return notes
        with _locked(self.parts / ".lock"):
            meta = _problem(self._meta_file, "scene") if self._meta_file.exists() else None
            if meta:  # this store was opened from the run file, which holds the scene too
                notes += self._set_aside(self._meta_file, meta, "the run file holds the scene")
            elif self.path.exists() and self._meta_file.exists():
                problem = _problem(self.path, None)
                if problem:
                    notes += self._set_aside(self.path, problem, "rebuilt from the parts")
            if self._summary_file.exists():
                problem = _problem(self._summary_file, "summary")
                if problem:
                    notes += self._set_aside(self._summary_file, problem, "written again")
            for status, group in _GROUPS.items():
                folder = self.parts / status
                if not folder.is_dir():
                    continue
                for entry in sorted(os.scandir(folder), key=lambda e: e.name):
                    key, suffix = os.path.splitext(entry.name)
                    if suffix != ".h5" or not _KEY.fullmatch(key):
                        continue
                    problem = _problem(Path(entry.path), f"{group}/{key}")
                    if problem:
                        notes += self._set_aside(Path(entry.path), problem, _AGAIN)
        return notes

    def _set_aside(self, file: Path, why: str, then: str) -> list[str]:
        """Move ``file`` into ``corrupt/`` (unless another process replaced it meanwhile)."""
        aside = self.parts / _ASIDE
        aside.mkdir(parents=True, exist_ok=True)
        prefix = f"{file.parent.name}-" if file.parent.name in _GROUPS else ""
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        target = aside / f"{prefix}{file.name}~{stamp}~{secrets.token_hex(3)}"
        try:
            os.replace(file, target)
        except FileNotFoundError:  # another process moved or replaced it first
            return []
        _fsync(aside)
        _fsync(file.parent)
        note = f"{file}: {why}; moved aside to {target} ({then})"
        logger.warning("store repair: %s", note)
        self.repaired.append(note)
        return [note]

    def consolidate(self) -> Path:
        """(Re)build the run file from the parts (and the previous run file), atomically.

        Unreadable files are moved aside first (:meth:`repair`).

        Returns:
            The run file's path.
        """
        self.parts.mkdir(parents=True, exist_ok=True)
        self.repair()
        with _locked(self.parts / ".lock"), contextlib.ExitStack() as stack:
            self._sweep()
            index = self._index()
            opened: dict[Path, h5py.File] = {}

            def source(file: Path) -> h5py.File:
                if file not in opened:
                    opened[file] = stack.enter_context(h5py.File(file, "r"))
                return opened[file]

            tmp = self._temporary("run")
            try:
                with h5py.File(tmp, "w", libver=_LIBVER) as out:
                    meta = source(self._meta_source())
                    for name in ("scene", "provenance"):
                        meta.copy(meta[name], out, name=name)
                    summary = self._summary_source()
                    if summary is not None:
                        source(summary).copy(source(summary)["summary"], out, name="summary")
                    groups = {status: out.create_group(group) for status, group in _GROUPS.items()}
                    for key, (status, file) in sorted(index.items()):
                        try:
                            src = source(file)
                            src.copy(src[f"{_GROUPS[status]}/{key}"], groups[status], name=key)
                        except FileNotFoundError:
                            if status == "failed":  # replaced by a success since the listing
                                continue
                            raise
                        except _UNREADABLE as error:  # opened, but broken inside
                            if file == self.path:
                                raise
                            self._set_aside(file, f"unreadable ({_reason(error)})", _AGAIN)
                            if key in groups[status]:
                                del groups[status][key]
                    _set_attrs(
                        out,
                        {
                            "format": FORMAT,
                            "format_version": FORMAT_VERSION,
                            "created_at": meta.attrs["created_at"],
                            "consolidated_at": _now(),
                            "n_realizations": len(groups["ok"]),
                            "n_failures": len(groups["failed"]),
                        },
                    )
                _fsync(tmp)
                os.replace(tmp, self.path)
            except BaseException:
                tmp.unlink(missing_ok=True)
                raise
        _fsync(self.path.parent)
        return self.path


def _merge(arrays, attrs, groups) -> tuple[dict[str, Any], dict[str, Any]]:
    """One flat ``(arrays, attrs)`` pair from a record and its stage groups."""
    arrays, attrs = dict(arrays), dict(attrs)
    for stage, record in groups.items():
        _check_path(stage, "group")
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
