"""The ``lammps`` instances of the sessions: one cleared instance kept for the next (one rank).

A session (:mod:`lmpnet.engines.lammps.session`) gets its instance from :func:`instance` and
gives it back with :func:`release`: on one rank a healthy instance is cleared (``clear``) and
kept, not closed, for the next session (``clear`` and two commands cost 0.6 ms, a new instance
and its ``close`` 2.4 ms, measured); an instance that raised a LAMMPS error is closed. A forked
child never touches its parent's kept instance.
"""

from __future__ import annotations

import atexit
import contextlib
import os
from pathlib import Path

from lmpnet.engines.lammps import library, parallel
from lmpnet.engines.lammps.relax_deck import LOG_FILE

__all__ = ["IDLE", "close_idle", "instance", "release", "word"]

IDLE: list[tuple[int, object]] = []
"""At most one ``(process id, cleared lammps instance)``, kept by :func:`release` for the next
session (one rank only): ``clear`` and two commands cost 0.6 ms, a new instance and its
``close`` 2.4 ms (measured). ``clear`` resets everything a deck sets; the variables ``dir`` and
``quote`` and the log file, which outlive it, are set again by :func:`instance`."""

FORKED: list[tuple[int, object]] = []
"""A forked process's copy of its parent's kept instance: never used, never closed."""


def instance(folder: Path):
    """A ``lammps`` instance logging to ``folder``'s log, with ``dir`` = ``folder``: the idle
    one when there is one, else a new one (``-var dir``, as ``lmp -var dir`` runs the deck)."""
    log = folder / LOG_FILE
    if IDLE and IDLE[0][0] != os.getpid():  # a forked child: the parent's copy, kept
        FORKED.append(IDLE.pop())  # alive and untouched (deleting it would close it)
    if IDLE:
        lmp = IDLE.pop()[1]
        try:
            lmp.commands_string(f"log {word(log)}\nvariable dir delete\n"
                                f"variable dir index {word(folder)}\n")  # fmt: skip
            return lmp
        except Exception:
            with contextlib.suppress(Exception):
                lmp.close()
    return library.lammps_class()(
        comm=parallel.world(),
        cmdargs=["-screen", "none", "-log", str(log), "-nocite", "-var", "dir", str(folder)],
    )


def release(lmp, healthy: bool) -> None:
    """Keep ``lmp`` cleared for the next session (healthy, one rank, none kept yet), else
    close it."""
    if healthy and parallel.world() is None and not IDLE:
        try:
            lmp.commands_string("clear\nlog none\n")
            IDLE.append((os.getpid(), lmp))
            return
        except Exception:
            pass
    with contextlib.suppress(Exception):
        lmp.close()


@atexit.register
def close_idle() -> None:
    while IDLE:
        kept = IDLE.pop()
        if kept[0] != os.getpid():
            FORKED.append(kept)
            continue
        with contextlib.suppress(Exception):
            kept[1].close()


def word(path: Path) -> str:
    """``path`` as one word of a LAMMPS command (double-quoted;
    :func:`~lmpnet.engines.lammps.relax_deck.setup_deck` refuses
    folders with a double quote or a line break)."""
    return f'"{path}"'
