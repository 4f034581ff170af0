"""A scene's ``[sweep]``: the grid of its points, each a scene of its own.

``[sweep]`` maps dotted keys (``"network.delete_fraction" = [0.1, 0.2]``, or TOML's own dotted
keys) to lists of values: their grid is ``itertools.product`` of the lists, the first key
varying slowest; ``[[sweep.extra]]`` tables are points beside the grid, one value per key.
:func:`parse_sweep` checks the table; :class:`SweepPoint` is one point (its index, setting and
scene). The keys of :data:`NOT_SWEPT` cannot be swept.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from lmpnet.errors import ParameterError
from lmpnet.scene.schema import SECTIONS, table_of

__all__ = ["NOT_SWEPT", "SweepPoint", "parse_sweep", "setting_text"]


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep's grid: its place, the swept keys' values, and its own scene.

    Attributes:
        index: its place in the grid (the first key varies slowest, as ``itertools.product``).
        setting: ``{dotted key: value}`` of every swept key at this point, as the scene gives it.
        scene: the scene of this point (no sweep), validated like any scene.
        extra: a point beside the grid (``[[sweep.extra]]``).
    """

    index: int
    setting: Mapping[str, Any]
    scene: Any  # the point's lmpnet.scene.Scene (defined above this module)
    extra: bool = False

    @property
    def label(self) -> str:
        """``network.delete_fraction = 0.1, law.name = 'quartic'``."""
        return setting_text(self.setting)

    @property
    def name(self) -> str:
        """The point's part of its realizations' keys: ``p003``."""
        return f"p{self.index:03d}"


NOT_SWEPT = {
    "network.seed": "every point runs the same seeds (network.seed, network.realizations)",
    "network.realizations": "every point runs the same seeds (network.seed, network.realizations)",
    "network.dim": "the dimension decides which keys a scene has: use one scene per dimension",
    "measure.quantities": "every point measures the same quantities, to compare them",
}  # fmt: skip


def setting_text(setting: Mapping[str, Any]) -> str:
    return ", ".join(f"{key} = {value!r}" for key, value in setting.items())


def parse_sweep(value) -> tuple[tuple[str, tuple], ...]:
    """``[sweep]`` as ``((dotted key, values), ...)``: quoted dotted keys
    (``"network.delete_fraction" = [...]``) and TOML's own dotted keys (``network.x = [...]``,
    read as a nested table) alike."""
    flat: dict[str, Any] = {}

    def walk(prefix: str, table: Mapping) -> None:
        for key, item in table.items():
            path = f"{prefix}.{key}" if prefix else key
            if isinstance(item, dict):
                walk(path, item)
            else:
                flat[path] = item

    table = dict(table_of("sweep", value))
    extra = table.pop("extra", [])
    walk("", table)
    if not flat and not extra:
        raise ParameterError('[sweep] is empty: expected dotted keys and their values, e.g. '
                             '"network.delete_fraction" = [0.1, 0.2]')  # fmt: skip
    axes = []
    for key, values in flat.items():
        section, _, name = key.partition(".")
        if section not in SECTIONS or not name or "." in name:
            raise ParameterError(f"sweep key {key!r}: expected a scene key 'section.name' with "
                                 f"the section one of {', '.join(SECTIONS)} (e.g. "
                                 '"network.delete_fraction")')  # fmt: skip
        if key in NOT_SWEPT:
            raise ParameterError(f"sweep key {key!r} cannot be swept: {NOT_SWEPT[key]}")
        if not isinstance(values, list) or not values:
            raise ParameterError(f'sweep."{key}" = {values!r}: expected a non-empty list of the '
                                 "values to run")  # fmt: skip
        if len({json.dumps(v) for v in values}) != len(values):
            raise ParameterError(f'sweep."{key}" = {values!r} repeats a value')
        axes.append((key, tuple(values)))
    if not isinstance(extra, list) or not all(isinstance(t, dict) and t for t in extra):
        raise ParameterError(f"sweep.extra = {extra!r}: expected [[sweep.extra]] tables, each "
                             'a point beside the grid (e.g. "network.kind" = "IV")')  # fmt: skip
    extras = []
    for i, point in enumerate(extra):
        flat = {}
        walk("", point)
        for key, item in flat.items():
            section, _, name = key.partition(".")
            if section not in SECTIONS or not name or "." in name or key in NOT_SWEPT:
                raise ParameterError(f"sweep.extra[{i}] key {key!r}: expected a scene key "
                                     "'section.name' that can be swept")  # fmt: skip
            if isinstance(item, list) and key != "shear.gammas":
                raise ParameterError(f'sweep.extra[{i}]."{key}" = {item!r}: an extra point '
                                     "has one value per key")  # fmt: skip
        extras.append(("extra", tuple(flat.items())))
    return tuple(axes) + tuple(extras)

