"""Imported first by every figure script (through ``_common``): starts the worker processes'
fork server at once (:func:`lmpnet.scheduler.start_server`), so that its imports (lmpnet, its
scenes and engines: ~2 s of CPU) run on the second core while the script imports its own
(matplotlib, scipy.stats), instead of after them, when the first pool starts.

Only for a script of this folder run as a program, with workers: not under ``--processes 1``,
not for the scripts of :data:`SERIAL`, not when a script is imported (the tests).
"""

from __future__ import annotations

import sys
from pathlib import Path

from lmpnet import scheduler

SERIAL = ("appendix_degrees", "own_network_lammps", "own_network_networkx")
"""The scripts that run no worker process (their networks are built in this process)."""


def wanted(argv: list[str]) -> bool:
    """Whether the program ``argv`` is a script of this folder that will start workers."""
    script = Path(argv[0]) if argv and argv[0] else None
    if script is None or script.resolve().parent != Path(__file__).resolve().parent:
        return False
    pairs = zip(argv, [*argv[1:], ""], strict=True)
    one = "--processes=1" in argv or ("--processes", "1") in pairs
    return script.stem not in SERIAL and not one


if wanted(sys.argv):
    scheduler.start_server()
