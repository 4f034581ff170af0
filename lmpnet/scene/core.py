"""The scene: its validated sections, the checks across them, and each seed's network.

:class:`Scene` is built by :meth:`Scene.from_dict` from a parsed TOML document (each section by
its dataclass of :mod:`lmpnet.scene.schema`, a ``[sweep]`` by :mod:`lmpnet.scene.grid`), then
checked across sections (a measurement a setting rules out: :attr:`Measure.not_with
<lmpnet.scene.measures.Measure.not_with>`; the memory a realization needs; the generator's own
checks on the first seed). :func:`build_network` gives the network of one seed.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from lmpnet.budget import check_memory, network_size
from lmpnet.checks import quoted, toml_value
from lmpnet.engines.lammps.tables import MAX_TABLE_TYPES, check_table_types
from lmpnet.errors import ParameterError
from lmpnet.generate import make_network
from lmpnet.network import Network
from lmpnet.scene.grid import SweepPoint, parse_sweep, setting_text
from lmpnet.scene.measures import MEASURES
from lmpnet.scene.schema import (
    SECTIONS,
    BendingSection,
    EngineSection,
    FailureSection,
    LawSection,
    MeasureSection,
    NetworkSection,
    ShearSection,
    checked,
    declared,
    refuse_unknown,
    table_of,
)
from lmpnet.springs import Springs

__all__ = ["EFFECTS", "Scene", "build_network"]

EFFECTS = ("own_network", "length_disorder", "stiffness_disorder", "edge_deletion",
           "nearest_neighbour", "periodic", "three_dimensions", "quartic", "rest_length", "shear",
           "bending", "failure", "rigidity")  # fmt: skip
"""The physical effects a scene can switch on, in the order :attr:`Scene.effects` lists them
(a measurement's own effect, :attr:`~lmpnet.scene.measures.Measure.effect`, not listed here
comes last)."""


@dataclass(frozen=True)
class Scene:
    """A validated scene; build it with :func:`load_scene` or :meth:`Scene.from_dict`.

    Attributes:
        network, law, engine, shear, bending, failure, measure: the sections.
        name: the bundled name or the file's stem (None for text); not compared.
        source: the TOML text it was read from, verbatim (provenance); not compared.
    """

    network: NetworkSection
    law: LawSection
    engine: EngineSection
    shear: ShearSection
    bending: BendingSection
    failure: FailureSection
    measure: MeasureSection
    name: str | None = field(default=None, compare=False)
    source: str = field(default="", compare=False, repr=False)
    sweep: tuple[tuple[str, tuple], ...] = ()
    points: tuple[SweepPoint, ...] = field(default=(), compare=False, repr=False)

    @classmethod
    def from_dict(cls, data: Mapping, name: str | None = None, source: str = "") -> Scene:
        """Validate ``data`` (a parsed TOML document) and return the scene.

        With a ``[sweep]`` table, every point of the grid is validated as a scene of its own
        (:attr:`points`); the returned scene's sections are those of the first point.
        """
        refuse_unknown("", data, [*SECTIONS, "sweep"])
        if "sweep" in data:
            return cls._from_sweep(data, name, source)
        tables = {key: table_of(key, data.get(key, {})) for key in SECTIONS}
        law = LawSection(**checked(LawSection, tables["law"], "law"))
        scene = cls(
            network=NetworkSection.parse(tables["network"]),
            law=law,
            engine=EngineSection.parse(tables["engine"], law.name),
            shear=ShearSection(**checked(ShearSection, tables["shear"], "shear")),
            bending=BendingSection(**checked(BendingSection, tables["bending"], "bending")),
            failure=FailureSection(**checked(FailureSection, tables["failure"], "failure")),
            measure=MeasureSection(**checked(MeasureSection, tables["measure"], "measure")),
            name=name,
            source=source,
        )
        if not scene.measure.quantities:
            raise ParameterError("measure.quantities is missing: a scene asks for at least one "
                                 f"of {quoted(tuple(MEASURES))}")  # fmt: skip
        _check_together(scene)
        return scene

    @classmethod
    def _from_sweep(cls, data: Mapping, name: str | None, source: str) -> Scene:
        sweep = parse_sweep(data["sweep"])
        axes = [(key, values) for key, values in sweep if key != "extra"]
        extras = [dict(values) for key, values in sweep if key == "extra"]
        base = {key: table_of(key, value) for key, value in data.items() if key != "sweep"}
        for key, _ in axes:  # an extra point may override what the sections say
            section, _, name_ = key.partition(".")
            if name_ in base.get(section, {}):
                raise ParameterError(f"{key} is set in [{section}] and swept in [sweep]: keep "
                                     "one of the two")  # fmt: skip
        grid = [dict(zip((key for key, _ in axes), values, strict=True))
                for values in itertools.product(*(v for _, v in axes))] if axes else []
        points = []
        for index, setting in enumerate(grid + extras):
            tables = {key: dict(table) for key, table in base.items()}
            for key, value in setting.items():
                section, _, name_ = key.partition(".")
                tables.setdefault(section, {})[name_] = value
            try:
                scene = cls.from_dict(tables, name=name)
            except ParameterError as error:
                raise ParameterError(f"sweep point {setting_text(setting)}: {error}") from error
            points.append(SweepPoint(index, MappingProxyType(setting), scene,
                                     extra=index >= len(grid)))  # fmt: skip
        return replace(points[0].scene, name=name, source=source, sweep=sweep,
                       points=tuple(points))  # fmt: skip

    @property
    def is_sweep(self) -> bool:
        """The scene has a ``[sweep]``: its realizations are :attr:`points` times seeds."""
        return bool(self.sweep)

    @property
    def seeds(self) -> range:
        """The seeds of the realizations: ``seed, seed + 1, ...`` (a range: never a list of a
        billion numbers)."""
        return range(self.network.seed, self.network.seed + self.network.realizations)

    def size(self) -> tuple[int, int]:
        """``(nodes, edges)`` of one realization's network, from the parameters alone
        (:func:`lmpnet.budget.network_size`; angles count as edges)."""
        nodes, edges = network_size(self.network.kind, self.network.dim, self.network.params)
        return nodes, edges * (3 if self.bending.kb > 0 else 1)

    def size_setting(self) -> str:
        """The settings that make the network's size, as ``network.nx = 50, network.ny = 58``."""
        names = {"IV": ("n_nodes", "neighbors"), "delaunay": ("n_nodes",), "voronoi": ("n_cells",),
                 "mikado": ("n_fibres", "length", "side")}.get(self.network.kind,
                                                               ("nx", "ny", "nz"))  # fmt: skip
        return ", ".join(f"network.{name} = {self.network.params[name]!r}" for name in names
                         if name in self.network.params)  # fmt: skip

    def check_memory(self, processes: int = 1) -> None:
        """Refuse a scene whose realization (``processes`` at once) would not fit in memory
        (:func:`lmpnet.budget.check_memory`): a ParameterError naming the size's settings."""
        nodes, edges = self.size()
        opts, points, types = self.engine.lammps, 0, 0
        if opts is not None and opts.style_for(self.law.name) == "table":
            points, types = opts.table_points, min(max(edges, 1), MAX_TABLE_TYPES)
        what = self.size_setting() + (f", engine.table_points = {points}" if types else "")
        check_memory(what, nodes, edges, points, types, processes=processes)

    @property
    def effects(self) -> tuple[str, ...]:
        """The physical effects switched on, derived from the sections (never declared twice)."""
        kind, p, q = self.network.kind, self.network.params, self.measure.quantities
        random_nodes = kind in ("IV", "mikado", "delaunay", "voronoi")
        on = {
            "own_network": self.network.source is not None,
            "length_disorder": random_nodes or p.get("dl", 0.0) > 0,
            "stiffness_disorder": p.get("stiffness_fraction", 0.0) > 0 or self.law.D == "1",
            "edge_deletion": p.get("delete_fraction", 0.0) > 0 or p.get("p", 1.0) < 1,
            "nearest_neighbour": kind == "IV",
            "periodic": p.get("periodic", False),
            "three_dimensions": self.network.dim == 3,
            "quartic": self.law.name == "quartic",
            "rest_length": self.law.rest_length in ("l0", "file") or self.law.rest_length > 0,
            "bending": self.bending.kb > 0,
        }
        on.update({MEASURES[name].effect: True for name in q if MEASURES[name].effect})
        order = [*EFFECTS, *(name for name in on if name not in EFFECTS)]
        return tuple(name for name in order if on.get(name))

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Every setting, defaults filled in, as plain TOML values (no None)."""
        net = self.network
        what = {"kind": net.kind} if net.source is None else net.source.given()
        params = {name: value for name, value in net.params.items() if value is not None}
        out = {"network": {**what, **({"dim": 3} if net.dim == 3 else {}), "seed": net.seed,
                           "realizations": net.realizations, **params}}  # fmt: skip
        if net.source is not None:
            out["network"].pop("periodic", None)  # said by network.boundary
        for section in ("law", "engine", "shear", "bending", "failure", "measure"):
            values = getattr(self, section)
            out[section] = {name: getattr(values, name) for name in declared(type(values))}
        del out["engine"]["max_iterations"]
        out["engine"].update(self.engine.options)
        if not self.shear.gammas:
            del out["shear"]["gammas"]
        if "failure" not in self.measure.quantities:
            del out["failure"]  # a scene that does not load to failure does not say how
        if self.bending.kb == 0:
            del out["bending"]
        elif self.bending.pairs != "straight":
            del out["bending"]["max_deviation"]
        if self.sweep:  # the first point's settings, but the swept ones, which [sweep] lists
            for key, _ in self.sweep:
                section, _, name = key.partition(".")
                if key != "extra":
                    out.get(section, {}).pop(name, None)
            missing = object()
            for point in self.points[1:]:  # a default another point does not share: unsaid
                theirs = point.scene.to_dict()
                for section, table in out.items():
                    for name in list(table):
                        if (f"{section}.{name}" not in point.setting
                                and theirs.get(section, {}).get(name, missing) != table[name]):
                            del table[name]
            out["sweep"] = {key: list(values) for key, values in self.sweep if key != "extra"}
        return out

    def _extra_toml(self) -> list[str]:
        lines = []
        for key, values in self.sweep:
            if key == "extra":
                pairs = (f"{json.dumps(k)} = {toml_value(v)}" for k, v in values)
                lines += ["[[sweep.extra]]", *pairs, ""]
        return lines

    def to_toml(self) -> str:
        """The scene as TOML, every setting explicit: ``load_scene(s.to_toml()) == s``."""
        lines = []
        for section, table in self.to_dict().items():
            lines += [f"[{section}]", *(f"{json.dumps(k) if '.' in k else k} = {toml_value(v)}"
                                        for k, v in table.items()), ""]  # fmt: skip
        return "\n".join(lines + self._extra_toml())

    def with_settings(self, settings: Mapping[str, Any]) -> Scene:
        """This scene with ``settings`` changed, checked as a scene of its own (a sweep's points
        are derived again): dotted keys as ``[sweep]`` has them, e.g.
        ``scene.with_settings({"network.seed": 3, "network.realizations": 2})``.

        Raises:
            ParameterError: a key that is not ``section.name``, or a value the schema refuses
                (naming the key), or a key a sweep sweeps.
        """
        data = tomllib.loads(self.to_toml())
        for key, value in settings.items():
            section, dot, name = str(key).partition(".")
            if not (dot and section and name):
                raise ParameterError(f"setting {key!r}: expected a dotted key such as "
                                     "'network.seed'")  # fmt: skip
            data.setdefault(section, {})[name] = list(value) if isinstance(value, tuple) else value
        return Scene.from_dict(data, name=self.name)



def _check_together(scene: Scene) -> None:
    """Checks across sections, and the generator's own on the first seed."""
    q = scene.measure.quantities
    for key in ("k", "rest_length"):
        if getattr(scene.law, key) == "file" and scene.network.source is None:
            raise ParameterError(f"law.{key} = 'file' needs network.file (a generated network "
                                 "has no file to take it from)")  # fmt: skip
    if scene.network.kind == "II" and scene.law.D != "class":
        raise ParameterError(
            f"law.D = {scene.law.D!r} with network.kind = 'II': class II's stiffness_fraction "
            "says which edges are at D = 1; use law.D = 'class', or class I with law.D = '1'"
        )
    b = scene.bending
    if b.pairs != "straight" and b.max_deviation != BendingSection.max_deviation:
        raise ParameterError(f"bending.max_deviation = {b.max_deviation!r} is for "
                             "bending.pairs = 'straight' only")  # fmt: skip
    if b.rest == "straight" and b.pairs != "straight":
        raise ParameterError("bending.rest = 'straight' (theta0 = pi) is for bending.pairs = "
                             "'straight' (fibres) only")  # fmt: skip
    periodic = scene.network.params.get("periodic", False)
    if b.kb > 0 and scene.network.dim == 3:
        raise ParameterError("bending.kb > 0 with network.dim = 3: bending is 2D only")
    if b.kb > 0 and periodic:
        raise ParameterError("bending.kb > 0 with network.periodic = true: bending is not "
                             "measured across a periodic cell's sides")  # fmt: skip
    settings = {"network.dim = 3": scene.network.dim == 3, "network.periodic = true": periodic,
                "bending.kb > 0": b.kb > 0}  # fmt: skip
    for setting, on in settings.items():
        for name in (name for name in MEASURES if name in q and on):
            if setting in MEASURES[name].not_with:
                why = MEASURES[name].not_with[setting]
                raise ParameterError(f"measure {name!r} with {setting}: {why}")
    if "stress_strain" in q and not scene.shear.gammas:
        raise ParameterError("measure 'stress_strain' needs shear.gammas (a list of strains)")
    if q == ("figures",):
        raise ParameterError("measure.quantities = ['figures']: figures draw the other "
                             "measurements; add at least one of them")  # fmt: skip
    scene.check_memory()  # before building the first seed's network: nothing too big is built
    network = build_network(scene, scene.network.seed)
    opts = scene.engine.lammps
    if opts is not None and opts.style_for(scene.law.name) == "table":
        springs = Springs.of(network, scene.law.name)
        check_table_types(springs, opts.stiffness_bins, f" on seed {scene.network.seed}")


def build_network(scene: Scene, seed: int) -> Network:
    """The network of one realization: the class's generator (or the file, read), then the
    law's per-edge values (``"file"``: the file's own stiffness or rest lengths).

    The generator's errors (a range, an unreachable deletion fraction) come back naming the
    scene key: ``network.delete_fraction = 0.9 asks for ...``; a reader's name the file.
    """
    section, law = scene.network, scene.law
    try:
        if section.source is not None:
            network = section.source.read(section.dim)
        else:
            network = make_network(section.kind, seed=seed, dim=section.dim, **section.params)
        changes = {}
        if law.k != "file" and np.any(network.k != law.k):
            changes["k"] = law.k
        rest = {"l0": network.l0, "file": network.rest_length}.get(law.rest_length,
                                                                   law.rest_length)  # fmt: skip
        if np.any(network.rest_length != rest):
            changes["rest_length"] = rest
        if law.D != "class":
            changes["stiffness_disorder"] = law.D == "1"
        network = network.replace(**changes) if changes else network
        b = scene.bending
        if b.kb > 0:
            network = network.with_bending(
                b.kb, b.pairs, b.max_deviation if b.pairs == "straight" else None,
                theta0=np.pi if b.rest == "straight" else None,
            )  # fmt: skip
        return network
    except ValueError as error:
        text = str(error)
        named = any(text.startswith(f"{key} =") for key in [*section.params, "seed"])
        raise ParameterError(("network." if named else "network: ") + text) from error
    except MemoryError as error:  # the estimate (lmpnet.budget) let it through: say so
        raise ParameterError(f"{scene.size_setting()}: the network of seed {seed} does not fit "
                             "in this process's memory") from error

