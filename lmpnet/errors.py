"""Exceptions raised by lmpnet.

Each subclasses the built-in exception a caller would catch anyway (as HOOMD's ``error.py``
does), so ``except ValueError`` keeps working for bad input.
"""

from __future__ import annotations


class NetworkError(ValueError):
    """A network is invalid: bad shapes, NaN positions, repeated edges, floppy pieces..."""


class DroppedWarning(UserWarning):
    """A reader dropped nodes or edges that touch no held node (:mod:`lmpnet.readers`)."""


class ParameterError(ValueError):
    """A parameter (of a generator, a spring law or an engine) is out of its allowed range."""


class LammpsNotAvailable(ImportError):
    """The LAMMPS Python module or its MPI runtime could not be loaded."""


class LammpsError(RuntimeError):
    """LAMMPS stopped with an error. ``log`` is the path of the kept LAMMPS log, if any."""

    def __init__(self, message: str, log: str | None = None):
        super().__init__(message if log is None else f"{message}\n(LAMMPS log kept at {log})")
        self.log = log


class ConvergenceError(RuntimeError):
    """A minimization did not reach its tolerance. ``result`` holds what was reached."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result
