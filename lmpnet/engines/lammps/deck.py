"""LAMMPS input decks rendered from the ``templates/`` beside this module (package data).

A deck is a sequence of blocks, each one template file whose ``@name`` placeholders are filled
with typed values only: numbers (written to round-trip exactly), names from fixed lists, and
tuples of those (a command's arguments). A value that is not a number and not a plain token
(letters, digits, ``_ . -``) is refused, so nothing can inject
a LAMMPS command (``shell``, ``python``, ``include`` ...) into a deck. LAMMPS's own ``${dir}``
variable (the folder of the data file, ``.`` by default) is left for LAMMPS to expand.
"""

from __future__ import annotations

import re
import string
from pathlib import Path

import numpy as np

from lmpnet.errors import ParameterError

__all__ = ["COMMANDS", "Deck", "render", "template_folder"]

_TOKEN = re.compile(r"^[A-Za-z0-9_.\-]+(\[[0-9*]+\])?$")  # a name, or a column c_ID[3]

COMMANDS = frozenset({
    "variable", "units", "dimension", "boundary", "atom_style", "atom_modify", "bond_style",
    "special_bonds",
    "angle_style",
    "read_data", "bond_coeff", "neighbor", "neigh_modify", "comm_modify", "group", "fix",
    "thermo_style", "thermo_modify", "thermo", "timestep", "timer", "min_style", "min_modify",
    "minimize", "compute", "run", "write_dump", "uncompute", "set", "read_dump", "change_box",
    "displace_atoms", "delete_bonds",
})  # fmt: skip
"""Every LAMMPS command a deck of lmpnet may hold: nothing that runs programs (``shell``,
``python``) or reads other input (``include``, ``jump``); ``set`` moves atoms (the shears of a
scene's deck), ``read_dump`` puts them at positions written beside the deck, ``change_box``
tilts a periodic cell, ``displace_atoms`` (by 0) remaps its atoms into it and ``delete_bonds``
turns off the springs a loading to failure broke.
:meth:`Deck.add` enforces it."""


class _Template(string.Template):
    delimiter = "@"


def _format(name: str, value) -> str:
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"deck value {name} = {value!r}; expected a number or a name")
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not np.isfinite(value):
            raise ParameterError(f"deck value {name} = {value!r}; expected a finite number")
        return repr(float(value))  # shortest text that reads back to the same double
    if isinstance(value, str) and _TOKEN.fullmatch(value):
        return value
    if isinstance(value, tuple) and value:
        return " ".join(_format(name, v) for v in value)
    raise ParameterError(
        f"deck value {name} = {value!r}; expected a number or a plain name "
        "(letters, digits, '_', '.', '-')"
    )


def template_folder() -> Path:
    """Where the templates are: ``templates/`` beside this module (shipped in the wheel as
    package data), whichever checkout or installation lmpnet is imported from."""
    return Path(__file__).with_name("templates")


def render(block: str, **values) -> str:
    """One template block with its placeholders filled; every placeholder must be given."""
    source = template_folder().joinpath(f"{block}.lmp").read_text()
    template = _Template(source)
    needed = {m.group("named") or m.group("braced") for m in template.pattern.finditer(source)}
    needed.discard(None)
    missing = needed - set(values)
    if missing:
        raise ParameterError(f"template {block}.lmp needs {', '.join(sorted(missing))}")
    return template.substitute({name: _format(name, values[name]) for name in needed})


class Deck:
    """An input deck built block by block; ``text`` is what LAMMPS reads."""

    def __init__(self) -> None:
        self.blocks: list[str] = []

    def add(self, block: str, **values) -> Deck:
        text = render(block, **values)
        for line in text.splitlines():
            words = line.split("#", 1)[0].split()
            if words and words[0] not in COMMANDS:
                raise ParameterError(f"template {block}.lmp uses {words[0]!r}, not in COMMANDS")
        self.blocks.append(text)
        return self

    @property
    def text(self) -> str:
        return "".join(b if b.endswith("\n") else b + "\n" for b in self.blocks)
