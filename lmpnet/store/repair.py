"""Repairing a store: every file that cannot be read is moved aside, so that it blocks nothing.

A part (``ok/<key>.h5``, ``failed/<key>.h5``) that does not open (truncated, zero-length, not
HDF5) or does not hold its own key (a part copied over another) goes to ``run.h5.d/corrupt/``:
its realization is then missing, and the next run computes it again. An unreadable
``summary.h5`` is moved aside (a run writes it again), and so is an unreadable run file when the
parts are there (:meth:`~lmpnet.store.Store.consolidate` rebuilds it from them) and an
unreadable ``meta.h5`` (made again from the scene text, or read from the run file). A good file
is never moved, and nothing is deleted. Each move is one note (the file, why, where it went),
logged as a warning on the ``lmpnet.store`` logger.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
from datetime import datetime, timezone
from pathlib import Path

import h5py

from lmpnet.store.hdf5 import FORMAT, UNREADABLE, fsync, locked, reason
from lmpnet.store.layout import AGAIN, ASIDE, GROUPS, KEY, META, SUMMARY

__all__ = ["problem", "repair", "set_aside", "set_aside_unreadable_meta"]

logger = logging.getLogger("lmpnet.store")


def problem(file: Path, group: str | None) -> str | None:
    """Why ``file`` cannot serve the store (it does not open, or lacks ``group``; with ``group``
    None: it is not a store's run file), or None."""
    try:
        with h5py.File(file, "r") as f:
            if group is not None and f.get(group) is None:
                held = sorted(k for g in GROUPS.values() if g in f for k in f[g])
                return f"does not hold {group!r}" + (f" (it holds {held[:3]})" if held else "")
            if group is None and f.attrs.get("format") != FORMAT:
                return f"not an lmpnet store (no format = {FORMAT!r})"
    except FileNotFoundError:
        return None  # moved or replaced meanwhile: nothing to repair
    except UNREADABLE as error:
        return f"unreadable ({reason(error)})"
    return None


def _aside_name(parts: Path, file: Path, part: bool = True) -> Path:
    prefix = f"{file.parent.name}-" if part and file.parent.name in GROUPS else ""
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return parts / ASIDE / f"{prefix}{file.name}~{stamp}~{secrets.token_hex(3)}"


def set_aside(parts: Path, file: Path, why: str, then: str) -> str | None:
    """Move ``file`` into ``parts/corrupt/`` and return the note; None if another process moved
    or replaced it first."""
    target = _aside_name(parts, file)
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.replace(file, target)
    except FileNotFoundError:
        return None
    fsync(target.parent)
    fsync(file.parent)
    note = f"{file}: {why}; moved aside to {target} ({then})"
    logger.warning("store repair: %s", note)
    return note


def set_aside_unreadable_meta(path: Path, parts: Path) -> list[str]:
    """Before :meth:`~lmpnet.store.Store.create` opens a store: move an unreadable ``meta.h5``
    (and run file) aside, so that the store is made again from the scene text (the parts kept)."""
    notes = []
    for file, then in (
        (parts / META, "made again from the scene text or the run file"),
        (path, "rebuilt from the parts"),
    ):
        if not file.exists() or file.is_dir():
            continue
        why = problem(file, "scene")
        if why is None or (file == path and not parts.is_dir()):
            continue  # readable; or no parts to rebuild it from: Store(path) names it and stops
        target = _aside_name(parts, file, part=False)
        target.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(FileNotFoundError):
            os.replace(file, target)
            note = f"{file}: {why}; moved aside to {target} ({then})"
            logger.warning("store repair: %s", note)
            notes.append(note)
    return notes


def _unreadable_parts(parts: Path) -> list[tuple[Path, str]]:
    """``(part, why)`` of every part in ``ok/`` and ``failed/`` that cannot serve its key."""
    found = []
    for status, group in GROUPS.items():
        folder = parts / status
        if not folder.is_dir():
            continue
        for entry in sorted(os.scandir(folder), key=lambda e: e.name):
            key, suffix = os.path.splitext(entry.name)
            if suffix != ".h5" or not KEY.fullmatch(key):
                continue
            why = problem(Path(entry.path), f"{group}/{key}")
            if why:
                found.append((Path(entry.path), why))
    return found


def repair(path: Path, parts: Path) -> list[str]:
    """Move every unreadable file of the store ``path`` (parts folder ``parts``) aside.

    Returns:
        One note per file moved (see the module docstring).
    """
    if not parts.is_dir():
        return []
    meta, summary = parts / META, parts / SUMMARY
    moves: list[tuple[Path, str, str]] = []
    with locked(parts / ".lock"):
        why = problem(meta, "scene") if meta.exists() else None
        if why:  # this store was opened from the run file, which holds the scene too
            moves.append((meta, why, "the run file holds the scene"))
        elif path.exists() and meta.exists():
            why = problem(path, None)
            if why:
                moves.append((path, why, "rebuilt from the parts"))
        if summary.exists():
            why = problem(summary, "summary")
            if why:
                moves.append((summary, why, "written again"))
        notes = [set_aside(parts, file, why, then) for file, why, then in moves]
        notes += [set_aside(parts, file, why, AGAIN) for file, why in _unreadable_parts(parts)]
    return [note for note in notes if note is not None]
