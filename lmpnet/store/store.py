"""The results store: one HDF5 file per run, one group per realization, with provenance.

A run keeps its results in ``run.h5``, built from one small part per realization kept in the
folder ``run.h5.d`` next to it (committed by write, fsync and atomic rename, so a kill loses
nothing that had finished); :meth:`Store.consolidate` rebuilds ``run.h5``, readable with h5py
alone. The design, the file layout and how to read it without lmpnet: ``docs/store.md``.
What a record's arrays and attributes are is :mod:`lmpnet.store.records`'s business; the
store keeps any ``(arrays, attrs)`` record (:mod:`lmpnet.store.hdf5`).
"""

from __future__ import annotations

import contextlib
import os
import traceback
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py

from lmpnet.store.hdf5 import (
    DESCRIBED,
    FORMAT,
    FORMAT_VERSION,
    JSON_ATTRIBUTES,
    UNREADABLE,
    alive,
    locked,
    read_tree,
    reason,
    set_attrs,
    write_file,
    write_tree,
)
from lmpnet.store.layout import (
    AGAIN,
    GROUPS,
    INFO,
    KEY,
    META,
    SUMMARY,
    check_key,
    merge,
    temporary,
    temporary_writer,
)
from lmpnet.store.meta import create_meta, read_meta
from lmpnet.store.provenance import environment, host, now, writer
from lmpnet.store.realization import Realization
from lmpnet.store.repair import repair, set_aside, set_aside_unreadable_meta

__all__ = ["Store"]


def _error_info(error: BaseException | str | Mapping[str, str]) -> dict[str, str]:
    """``{"error", "error_type", "traceback"}`` of an exception, a message, or such a mapping."""
    if isinstance(error, BaseException):
        return {
            "error": str(error),
            "error_type": type(error).__qualname__,
            "traceback": "".join(traceback.format_exception(error)),
        }
    if isinstance(error, Mapping):
        return {name: str(error.get(name, "")) for name in ("error", "error_type", "traceback")}
    return {"error": str(error), "error_type": "", "traceback": ""}


# -- the store --------------------------------------------------------------------------------


class Store:
    """A results store: ``path`` (the consolidated run file) and its parts folder ``path.d``.

    Open an existing store with ``Store(path)``; make one with :meth:`Store.create`. See
    ``docs/store.md`` for the design and the file layout.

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
        """What :meth:`repair` (and :meth:`create`) moved aside, one line each."""
        self._scene_text, self._provenance = read_meta((self._meta_file, self.path))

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
        moved = set_aside_unreadable_meta(path, parts)
        created = not ((parts / META).exists() or path.exists()) and create_meta(
            parts, scene_text, {**environment(), **(provenance or {})}
        )
        if not (created or exist_ok):
            raise FileExistsError(f"a store exists at {path} (pass exist_ok=True to resume it)")
        store = cls(path)
        store.repaired += moved
        same = (
            created
            or store.scene_text == scene_text
            or (same_scene and same_scene(store.scene_text))
        )
        if not same:
            raise ValueError(
                f"the store at {path} holds another scene; resuming would mix runs "
                "(use another path)"
            )
        return store

    # -- what is in it -------------------------------------------------------------------------

    @property
    def _meta_file(self) -> Path:
        return self.parts / META

    @property
    def _tmp(self) -> Path:
        return self.parts / "tmp"

    def _meta_source(self) -> Path:
        return self._meta_file if self._meta_file.exists() else self.path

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
                for status, group in GROUPS.items():
                    consolidated[status] = list(f.get(group, ()))
        index = {}
        for status in ("failed", "ok"):
            index.update({key: (status, self.path) for key in consolidated[status]})
            folder = self.parts / status
            if folder.is_dir():
                for entry in os.scandir(folder):
                    key, suffix = os.path.splitext(entry.name)
                    if suffix == ".h5" and KEY.fullmatch(key):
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
        except UNREADABLE as error:
            raise OSError(
                f"{file} cannot be read ({reason(error)}): Store.repair() (run by `lmpnet run` "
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
                if consolidated is not None and f"{GROUPS[status]}/{key}" in consolidated:
                    return status, self.path
        return None

    def __contains__(self, key: str) -> bool:
        entry = self._locate(check_key(key))
        return entry is not None and entry[0] == "ok"

    def read_realization(self, key: str) -> Realization:
        """Read one realization (or failure) back. Raises KeyError if it is not in the store."""
        check_key(key)
        for _ in range(2):  # a failure part can vanish when a success replaces it: look again
            entry = self._locate(key)
            if entry is None:
                raise KeyError(f"{key!r} is not in the store at {self.path}")
            status, file = entry
            try:
                with self._open(file) as f:
                    group = f.get(f"{GROUPS[status]}/{key}")
                    if group is None:
                        raise OSError(
                            f"{file} does not hold {key!r} (Store.repair() moves it aside)"
                        )
                    arrays, attrs = read_tree(group)
            except FileNotFoundError:
                continue
            info = {name: attrs.pop(name) for name in INFO if name in attrs}
            del info["key"], info["status"]
            return Realization(key, status, arrays, attrs, info)
        raise KeyError(f"{key!r} vanished from the store at {self.path} while being read")

    @property
    def _summary_file(self) -> Path:
        return self.parts / SUMMARY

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
            arrays, attrs = read_tree(f["summary"])
        info = {name: attrs.pop(name) for name in INFO if name in attrs}
        return Realization("summary", "summary", arrays, attrs, info)

    # -- writing ------------------------------------------------------------------------------

    def write_summary(self, arrays: Mapping[str, Any], attrs: Mapping[str, Any] | None = None):
        """Commit the ensemble summary atomically, replacing the previous one.

        Args:
            arrays, attrs: the record (as for :meth:`write_realization`), e.g.
                :func:`lmpnet.store.records.mapping_to_record` of the summarized ensemble.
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
        arrays, attrs = merge(arrays, attrs or {}, groups or {})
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
        info = _error_info(error)
        arrays, attrs = merge(arrays or {}, attrs or {}, {})
        self._commit_key(key, "failed", arrays, attrs, info)

    def _temporary(self, name: str) -> Path:
        return temporary(self._tmp, name)

    def _commit_key(self, key, status, arrays, attrs, info) -> None:
        target = self.parts / status / f"{check_key(key)}.h5"
        self._commit(
            target, f"{GROUPS[status]}/{key}", arrays, attrs, {"key": key, "status": status, **info}
        )

    def _commit(self, target: Path, group: str, arrays, attrs, info) -> None:
        """Write ``group`` of a new file, then rename it to ``target``: all or nothing."""
        reserved = sorted(
            set(attrs) & {*INFO, JSON_ATTRIBUTES}
            | {a for a in attrs if a.rpartition("/")[2] in DESCRIBED}
        )
        if reserved:
            raise ValueError(
                f"attrs {reserved} are reserved for the store (see lmpnet.store.layout.INFO)"
            )
        info = {**writer(), **info}
        target.parent.mkdir(parents=True, exist_ok=True)
        write_file(
            self._temporary(target.stem),
            target,
            lambda f: write_tree(f.create_group(group), arrays, {**info, **attrs}),
        )

    def _sweep(self) -> None:
        """Delete temporaries whose writer (on this host) is gone: a killed writer's leftovers."""
        if not self._tmp.is_dir():
            return
        here = host()
        for file in self._tmp.glob("*.tmp"):
            writer_ = temporary_writer(file)
            if writer_ is not None and writer_[1] == here and not alive(writer_[0]):
                file.unlink(missing_ok=True)

    def repair(self) -> list[str]:
        """Move every file of the store that cannot be read aside, so that it blocks nothing.

        A part that does not open or does not hold its own key is moved to
        ``run.h5.d/corrupt/`` (its realization is computed again), an unreadable
        ``summary.h5`` too (written again), and an unreadable run file when the parts are
        there (rebuilt from them); a good file is never moved, nothing is deleted
        (:mod:`lmpnet.store.repair`).

        Returns:
            One line per file moved: the file, why, and where it went (also in
            :attr:`repaired`, and logged as a warning on the ``lmpnet.store`` logger).
        """
        notes = repair(self.path, self.parts)
        self.repaired += notes
        return notes

    def _set_aside(self, file: Path, why: str, then: str) -> None:
        note = set_aside(self.parts, file, why, then)
        if note is not None:
            self.repaired.append(note)

    def consolidate(self) -> Path:
        """(Re)build the run file from the parts (and the previous run file), atomically.

        Unreadable files are moved aside first (:meth:`repair`).

        Returns:
            The run file's path.
        """
        self.parts.mkdir(parents=True, exist_ok=True)
        self.repair()
        with locked(self.parts / ".lock"), contextlib.ExitStack() as stack:
            self._sweep()
            index = self._index()
            opened: dict[Path, h5py.File] = {}

            def source(file: Path) -> h5py.File:
                if file not in opened:
                    opened[file] = stack.enter_context(h5py.File(file, "r"))
                return opened[file]

            write_file(
                self._temporary("run"), self.path, lambda out: self._copy_all(out, index, source)
            )
        return self.path

    def _copy_all(self, out: h5py.File, index, source) -> None:
        """Copy scene, provenance, summary and every indexed part into the new run file."""
        meta = source(self._meta_source())
        for name in ("scene", "provenance"):
            meta.copy(meta[name], out, name=name)
        summary = self._summary_source()
        if summary is not None:
            source(summary).copy(source(summary)["summary"], out, name="summary")
        groups = {status: out.create_group(group) for status, group in GROUPS.items()}
        for key, (status, file) in sorted(index.items()):
            self._copy_part(source, file, key, status, groups[status])
        set_attrs(
            out,
            {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "created_at": meta.attrs["created_at"],
                "consolidated_at": now(),
                "n_realizations": len(groups["ok"]),
                "n_failures": len(groups["failed"]),
            },
        )

    def _copy_part(self, source, file: Path, key: str, status: str, into: h5py.Group) -> None:
        """Copy ``key``'s group of ``file`` into ``into``; a part that vanished (a failure replaced
        by a success since the listing) is left out, one broken inside is moved aside."""
        try:
            src = source(file)
            src.copy(src[f"{GROUPS[status]}/{key}"], into, name=key)
        except FileNotFoundError:
            if status == "failed":
                return
            raise
        except UNREADABLE as error:  # opened, but broken inside
            if file == self.path:
                raise
            self._set_aside(file, f"unreadable ({reason(error)})", AGAIN)
            if key in into:
                del into[key]
