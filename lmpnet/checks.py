"""The one parameter vocabulary: what a parameter accepts, and the error that says so.

Every check returns the value it accepts (a scene's number as a float, a seed as an ``int``)
or raises :class:`~lmpnet.errors.ParameterError` naming the field, the value (its ``repr``) and
what is allowed. Two spellings of one message, by where the value came from:

- a Python argument: ``name = value; expected ...`` (:func:`check_number`, :func:`check_integer`,
  :func:`check_choice`, :func:`check_flag`, :func:`check_seed`, :func:`check_seeds`);
- a key of a scene file: ``section.key = value: expected ...`` (:class:`Check`, declared once
  per field of the scene schema, with its choices or bounds; its :meth:`Check.allowed` is the
  schema's documentation).

Numbers are Python or numpy ints and floats, never booleans; "finite" excludes nan and inf.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from lmpnet.errors import ParameterError

__all__ = [
    "Check", "check_choice", "check_flag", "check_integer", "check_number", "check_seed",
    "check_seeds", "is_number", "quoted", "toml_value",
]  # fmt: skip

_NUMBER = (int, float, np.integer, np.floating)


def is_number(value) -> bool:
    """Whether ``value`` is an int or float (Python or numpy), not a boolean."""
    return isinstance(value, _NUMBER) and not isinstance(value, (bool, np.bool_))


def _is_integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _low(value, lo, lo_open: bool) -> bool:
    return lo is not None and (value <= lo if lo_open else value < lo)


def _bound(lo, lo_open: bool) -> str:
    return f"{'>' if lo_open else '>='} {lo}"


# -- Python arguments ----------------------------------------------------------------------------


def check_number(name: str, value, lo=None, hi=None, integer: bool = False, lo_open: bool = False):
    """``value`` if it is a finite number (an integer with ``integer``) in ``[lo, hi]``
    (``(lo, hi]`` with ``lo_open``; a bound of None is no bound); else ParameterError.

    Messages: ``"nx = 1.5; expected an integer"``, ``"dl = nan; expected a finite number"``,
    ``"nx = 1; expected >= 2"``, ``"stiffness_fraction = 1.5; expected <= 1.0"``.
    """
    if integer:
        if not _is_integer(value):
            raise ParameterError(f"{name} = {value!r}; expected an integer")
    elif not is_number(value):
        raise ParameterError(f"{name} = {value!r}; expected a number")
    if not np.isfinite(value):
        raise ParameterError(f"{name} = {value!r}; expected a finite number")
    if _low(value, lo, lo_open):
        raise ParameterError(f"{name} = {value!r}; expected {_bound(lo, lo_open)}")
    if hi is not None and value > hi:
        raise ParameterError(f"{name} = {value!r}; expected <= {hi}")
    return value


def check_integer(name: str, value, lo: int) -> int:
    """``value`` as an ``int`` if it is an integer ``>= lo``; else
    ``"name = value; expected an integer >= lo"``."""
    if not _is_integer(value) or value < lo:
        raise ParameterError(f"{name} = {value!r}; expected an integer >= {lo}")
    return int(value)


def check_choice(name: str, value, allowed: Sequence[str], quote: bool = False):
    """``value`` if it is one of ``allowed``; else ``"name = value; expected one of a, b"``
    (``quote``: ``'a', 'b'``, as for an engine option a scene's ``[engine]`` also takes)."""
    if not isinstance(value, str) or value not in allowed:
        names = quoted(allowed) if quote else ", ".join(allowed)
        raise ParameterError(f"{name} = {value!r}; expected one of {names}")
    return value


def check_flag(name: str, value) -> bool:
    """``value`` as a ``bool`` if it is one (Python or numpy); else ParameterError."""
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} = {value!r}; expected true or false")
    return bool(value)


def check_seed(seed) -> int:
    """``seed`` as an ``int`` if it is an integer ``>= 0`` (every network needs one)."""
    if not _is_integer(seed):
        raise ParameterError(f"seed = {seed!r}; expected an integer (every network needs one)")
    if seed < 0:
        raise ParameterError(f"seed = {seed!r}; expected >= 0")
    return int(seed)


def check_seeds(seeds: Iterable[int]) -> list[int]:
    """``seeds`` as a list of distinct integers >= 0, or raise saying what is wrong.

    Raises:
        ParameterError: no seed, a seed that is not an integer >= 0, or a repeated seed.
    """
    seeds = list(seeds)
    if not seeds:
        raise ParameterError("seeds is empty: an ensemble needs at least one realization")
    for seed in seeds:
        if not _is_integer(seed) or seed < 0:
            raise ParameterError(f"seed = {seed!r} in seeds; expected integers >= 0")
    if len(set(seeds)) != len(seeds):
        raise ParameterError(f"seeds = {seeds} repeat a seed: realizations would be identical")
    return [int(seed) for seed in seeds]


# -- keys of a scene file ------------------------------------------------------------------------


def quoted(values: Sequence[str]) -> str:
    """``values`` as ``'a', 'b'`` (the names a scene key accepts)."""
    return ", ".join(repr(v) for v in values)


def toml_value(value) -> str:
    """``value`` (a name, boolean, finite number or a list of them) written as TOML."""
    # JSON's scalars are TOML's for what a scene holds: names, booleans, and finite numbers
    # written as repr (which reads back to the same double).
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(map(toml_value, value)) + "]"
    return json.dumps(value)


@dataclass(frozen=True)
class Check:
    """What a declared field of a scene accepts (``kind``), with its choices or lower bound.

    Kinds: ``choice`` (a name of ``values``), ``names`` (a non-empty list of distinct names of
    ``values``), ``number`` (finite, read as a float), ``number_or`` (a number, or a name of
    ``values``), ``integer`` (a TOML integer), ``bool``, ``numbers`` (a list of finite
    numbers), ``text`` (a non-empty string: a file path or a group name, never written into a
    deck), ``labels`` (a non-empty list of integers or strings: LAMMPS atom types, read as
    text). Bounds: ``>= lo``, or ``> lo`` with ``lo_open``.
    """

    kind: str
    values: tuple[str, ...] = ()
    lo: float | None = None
    lo_open: bool = False

    def allowed(self) -> str:
        """What the field accepts, in words (the error messages' and the schema's)."""
        bound = "" if self.lo is None else f" {_bound(f'{self.lo:g}', self.lo_open)}"
        return {
            "choice": f"one of {quoted(self.values)}",
            "names": f"a non-empty list of distinct names from {quoted(self.values)}",
            "number": f"a finite number{bound}",
            "number_or": f"a finite number{bound} or one of {quoted(self.values)}",
            "integer": f"an integer{bound}",
            "bool": "true or false",
            "numbers": "a list of finite numbers",
            "text": "a non-empty string",
            "labels": "a non-empty list of integers or strings",
        }[self.kind]

    def __call__(self, key: str, value):
        """``value`` checked (and a number made a float); else ParameterError naming ``key``."""
        if self.kind in ("names", "numbers"):
            item = Check("choice", self.values) if self.kind == "names" else Check("number")
            if isinstance(value, list) and (value or self.kind == "numbers"):
                out = tuple(item(f"{key}[{i}]", v) for i, v in enumerate(value))
                if self.kind == "numbers" or len(set(out)) == len(out):
                    return out
        elif self.kind == "number_or" and isinstance(value, str):
            if value in self.values:
                return value
        elif self.kind == "text":
            if isinstance(value, str) and value.strip():
                return value
        elif self.kind == "labels":
            items = isinstance(value, list) and value
            if items and all(isinstance(v, (int, str)) and not isinstance(v, bool) for v in value):
                return tuple(str(v) for v in value)
        elif self._accepts(value):
            return float(value) if self.kind in ("number", "number_or") else value
        hint = ""
        if isinstance(value, list) and self.kind in SCALAR_KINDS and not key.endswith("]"):
            hint = (f" (one value; to run several, list them in [sweep]: \"{key}\" = "
                    f"{toml_value(value)})")  # fmt: skip
        raise ParameterError(f"{key} = {value!r}: expected {self.allowed()}{hint}")

    def _accepts(self, value) -> bool:
        if self.kind == "choice":
            return isinstance(value, str) and value in self.values
        if self.kind == "bool":
            return isinstance(value, bool)
        if not _is_toml_number(value) or (self.kind == "integer" and not isinstance(value, int)):
            return False
        return math.isfinite(value) and not _low(value, self.lo, self.lo_open)


def _is_toml_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


SCALAR_KINDS = ("choice", "number", "number_or", "integer", "bool", "text")
"""The kinds of :class:`Check` that take one value (a list given to one is a sweep's)."""
