"""Scenes: one study in a TOML file, checked against a declared schema, and the plan that runs it.

A scene says which network, spring law, engine and measurements. The effects switched on
(:attr:`Scene.effects`) and the stages that run (:func:`plan`: only those the measurements need)
are derived from it. An example (every key but ``measure.quantities`` has a default)::

    [network]
    kind = "III"              # I, II, III, IV (lmpnet.generate.CLASSES)
    seed = 0                  # the first seed: realization i has seed + i
    realizations = 10
    delete_fraction = 0.25    # any parameter of the class's generator, checked by the generator
    nx = 50

    [law]
    name = "quartic"          # harmonic | quartic
    k = 1.0                   # spring constant, > 0
    rest_length = 0.0         # eigen length lt, >= 0, or "l0": every spring at rest initially
                              # (at rest held where it is: network.boundary_at = "perturbed")
    D = "class"               # class | l0 | 1 (the stiffness switch, see below)

    [engine]
    name = "lammps"           # lammps | reference
    ftol = 1e-10              # on the 2-norm of the interior force vector (decides convergence)
    strict = true             # a realization that does not converge is an error
    start = "positions"       # positions | harmonic (exact c2 minimum first: fast at scale)
    min_style = "cg"          # ... and every other field of LammpsOptions but workdir
    bond_style = "class2"     # harmonic law: harmonic | table; quartic law: class2 | table

    [shear]
    gamma = 1e-3              # strain step of the modulus's central difference, > 0
    gammas = [0.01, 0.02]     # strains of the stress-strain curve
    average = "virial"        # virial | length_weighted

    [bending]                 # angle springs between edges meeting at a node; kb = 0: none
    kb = 0.01                 # bending stiffness (energy / rad^2), >= 0
    pairs = "consecutive"     # consecutive (every neighbouring pair) | straight (fibres)
    max_deviation = 0.5236    # straight pairs: radians from pi (default 30 degrees)
    rest = "initial"          # initial (theta0 the initial angles) | straight (theta0 = pi)

    [failure]                 # only read when measure.quantities has "failure"
    threshold = 2.5           # breaking stretch l1 / l0, > 0
    step = 0.01               # strain increment, > 0
    max_strain = 1.0          # loaded to at most this strain
    mode = "shear"            # shear | stretch
    until = "rigidity"        # rigidity (stop once it no longer spans) | max_strain

    [measure]
    quantities = ["lengths", "pores", "modulus", "statistics"]
    rank = true               # rank the pooled distributions against the four laws
    initial = false           # also measure lengths and pores of the initial networks
    collapsed = "exclude"     # exclude | keep: values <= collapsed_tolerance in the rankings
    collapsed_tolerance = 1e-6  # collapsed bonds (length 0) and sliver pores

    [sweep]                   # optional: every point of the grid is a scene of its own
    "network.dl" = [0.2, 0.35]  # a dotted key (not set in its own section) and its values;
                              # several keys: their grid, the first varying slowest

A ``[sweep]`` runs every point of its grid (``itertools.product`` of the listed values) over the
same seeds, into one store keyed by point and seed (``p000_seed_00000``); each point is checked
like a scene of its own (:attr:`Scene.points`), and ``network.seed``, ``network.realizations``,
``network.dim`` and ``measure.quantities`` cannot be swept. A list given to a scalar key
outside ``[sweep]`` is refused with a pointer to it.

The stiffness switch ``law.D``: ``"class"`` (default) keeps what the class sets: class II puts
its ``stiffness_fraction`` of the edges at ``D = 1`` (stiffness ``k / l0``), the other classes
have ``D = l0`` everywhere. ``"l0"`` and ``"1"`` set every edge (``"1"`` on class III: edge
deletion and 100 % stiffness disorder together). With class II only ``"class"`` is allowed: its
``stiffness_fraction`` is the one place that says which edges are at ``D = 1``.

:func:`load_scene` validates before anything runs: an unknown key, a wrong type, a value out of
range or not among the allowed names is a :class:`~lmpnet.errors.ParameterError` naming the
dotted key, the value and what is allowed (``unknown key 'engine.min_styl'; allowed: ...``).
Nothing is declared twice: class parameters are the generator's (names and types from its
signature; ranges checked by building the first seed's network, a few ms), LAMMPS options are
:class:`~lmpnet.engines.lammps.engine.LammpsOptions`'s and checked by it. Every string in a scene
is a name from a fixed list, so no scene can put a LAMMPS command (``shell``, ``python``,
``include`` ...) into a deck (whose values are numbers and plain tokens anyway).

Bundled scenes (``lmpnet/scenes/*.toml``) load by name: ``load_scene("quick")``.
"""

from __future__ import annotations

import inspect
import itertools
import json
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from lmpnet import analysis, bending, readers, rigidity
from lmpnet import statistics as stats
from lmpnet.budget import check_memory, network_size
from lmpnet.checks import Check, is_number, quoted, toml_value
from lmpnet.engines import reference
from lmpnet.engines.lammps.datafile import bond_types
from lmpnet.engines.lammps.engine import LammpsOptions
from lmpnet.engines.lammps.tables import MAX_TABLE_TYPES
from lmpnet.errors import ConvergenceError, ParameterError
from lmpnet.failure import MODES, UNTIL, load_to_failure
from lmpnet.generate import CHOICES, generators, make_network
from lmpnet.network import Network
from lmpnet.relaxation import ENGINES, STARTS, Relaxed, relax
from lmpnet.shear import AVERAGES, shear_modulus, stress_strain
from lmpnet.springs import LAWS, Springs
from lmpnet.store.records import network_to_mapping, relaxed_to_mapping

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "MEASURES", "STAGES", "EngineSection", "FailureSection", "LawSection", "MeasureSection",
    "NetworkSection", "Plan", "Scene", "ShearSection", "SweepPoint", "build_network",
    "bundled_scenes", "class_parameters", "describe_bundled", "load_scene", "plan",
    "run_realization", "schema",
]  # fmt: skip

# -- declared fields -----------------------------------------------------------------------------


def _field(default, check: Check, doc: str):
    """A declared field: its default, its :class:`Check` and one line of documentation."""
    if isinstance(default, tuple):
        return field(default_factory=lambda: default, metadata={"check": check, "doc": doc})
    return field(default=default, metadata={"check": check, "doc": doc})


def _declared(cls) -> dict:
    return {f.name: f for f in fields(cls) if "check" in f.metadata}


def _unknown(path: str, table: Mapping, allowed: Sequence[str], where: str = "") -> None:
    unknown = [key for key in table if key not in allowed]
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        raise ParameterError(f"unknown key {key!r}{where}; allowed: {', '.join(allowed)}")


def _table(path: str, value) -> dict:
    if not isinstance(value, dict):
        raise ParameterError(f"{path} = {value!r}: expected a table [{path}]")
    return value


def _checked(cls, table: Mapping, path: str, extra: Sequence[str] = (), where: str = "") -> dict:
    """The declared fields of ``cls`` given in ``table``, checked; other keys but ``extra`` fail."""
    declared = _declared(cls)
    _unknown(path, table, [*declared, *extra], where)
    return {name: f.metadata["check"](f"{path}.{name}", table[name])
            for name, f in declared.items() if name in table}  # fmt: skip


# -- the sections --------------------------------------------------------------------------------


def class_parameters(kind: str, dim: int = 2) -> dict[str, inspect.Parameter]:
    """The parameters of class ``kind``'s generator in ``dim`` dimensions
    (:func:`lmpnet.generate.generators`), seed aside."""
    parameters = inspect.signature(generators(dim)[kind]).parameters
    return {name: p for name, p in parameters.items() if name != "seed"}


def _parameter_check(p: inspect.Parameter) -> Check:
    # The type comes from the generator's default; the range is the generator's to check.
    if isinstance(p.default, str):
        return Check("choice", CHOICES[p.name])
    if isinstance(p.default, bool):
        return Check("bool")
    return Check("integer") if isinstance(p.default, int) else Check("number")


_BOUNDARY_RULES = ("layer", "types", "group", "periodic", "attribute")
_RULE_OF = {"boundary_width": "layer", "boundary_types": "types", "boundary_group": "group",
            "index_file": "group"}  # fmt: skip


@dataclass(frozen=True)
class FileSection:
    """``[network] file = "..."``: a network read by :func:`lmpnet.readers.read` instead of
    generated, and the rule that says which of its nodes are held (:class:`~lmpnet.readers.
    Boundary`). Paths are relative to the working directory; they are read in Python, never
    written into a deck. Empty strings are unset."""

    file: str = _field("", Check("text"), "the network's file: LAMMPS data, .npz or edges .csv")
    nodes: str = _field("", Check("text"), "the nodes CSV of an edges CSV")
    format: str = _field("auto", Check("choice", ("auto", *readers.FORMATS)), "file format")
    boundary: str = _field("layer", Check("choice", _BOUNDARY_RULES), "which nodes are held")
    boundary_width: float = _field(1.0, Check("number", lo=0.0, lo_open=True),
                                   "layer: width at the cell's sides")  # fmt: skip
    boundary_types: tuple[str, ...] = _field((), Check("labels"), "types: the held atom types")
    boundary_group: str = _field("", Check("text"), "group: the LAMMPS group's name")
    index_file: str = _field("", Check("text"), "group: the file LAMMPS's group2ndx wrote")
    strict: bool = _field(False, Check("bool"), "refuse nodes that touch no held node")

    @classmethod
    def parse(cls, table: Mapping) -> FileSection:
        values = _checked(cls, {k: v for k, v in table.items() if k in _declared(cls)},
                          "network")  # fmt: skip
        section = cls(**values)
        if not section.file:
            raise ParameterError("network.file = '': expected the path of the network's file")
        for key, rule in _RULE_OF.items():
            if key in values and section.boundary != rule:
                raise ParameterError(f"network.{key} is for network.boundary = {rule!r}, not "
                                     f"{section.boundary!r}")  # fmt: skip
            if section.boundary == rule and key not in values and key != "boundary_width":
                raise ParameterError(f"network.boundary = {rule!r} needs network.{key}")
        return section

    def rule(self) -> readers.Boundary:
        if self.boundary == "layer":
            return readers.Boundary.layer(self.boundary_width)
        if self.boundary == "types":
            return readers.Boundary.types(*self.boundary_types)
        if self.boundary == "group":
            return readers.Boundary.group(self.boundary_group, self.index_file)
        return readers.as_boundary(self.boundary)

    def read(self, dim: int) -> Network:
        """The network of the file (``readers.read_network``)."""
        return readers.read_network(
            self.file, boundary=self.rule(), strict=self.strict, dim=dim,
            format=None if self.format == "auto" else self.format, nodes=self.nodes or None,
        )  # fmt: skip

    def given(self) -> dict[str, Any]:
        """The settings that differ from the defaults (what ``to_toml`` writes)."""
        return {name: getattr(self, name) for name, f in _declared(type(self)).items()
                if getattr(self, name) != f.default and getattr(self, name) != ()}  # fmt: skip


@dataclass(frozen=True)
class NetworkSection:
    """``[network]``: the class, the realizations, and the class's generator parameters; or a
    file to read (``source``).

    Attributes:
        kind: the network class (``"file"`` for a network read from a file).
        seed: the first seed; realization ``i`` has seed ``seed + i``.
        realizations: how many realizations (1 for a file).
        params: every parameter of the class's generator, defaults filled in (read-only).
        source: the file and its boundary rule, or None (a generated network).
    """

    kind: str = _field("I", Check("choice", tuple(generators(2))), "network class")
    dim: int = _field(2, Check("integer", lo=2), "dimension: 2 (the paper's) or 3")
    seed: int = _field(0, Check("integer", lo=0), "seed of the first realization")
    realizations: int = _field(1, Check("integer", lo=1), "number of realizations")
    params: Mapping[str, Any] = field(default_factory=dict)
    source: FileSection | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    @classmethod
    def parse(cls, table: Mapping) -> NetworkSection:
        dim = Check("integer", lo=2)("network.dim", table.get("dim", cls.dim))
        if dim > 3:
            raise ParameterError(f"network.dim = {dim!r}: expected 2 or 3")
        if "file" in table:
            return cls._parse_file(table, dim)
        kinds = tuple(generators(dim))
        kind = Check("choice", kinds)("network.kind", table.get("kind", cls.kind))
        parameters = class_parameters(kind, dim)
        where = f" for class {kind}" + (" in 3D" if dim == 3 else "")
        values = _checked(cls, table, "network", list(parameters), where)
        params = {name: p.default for name, p in parameters.items()}
        params.update({name: _parameter_check(p)(f"network.{name}", table[name])
                       for name, p in parameters.items() if name in table})  # fmt: skip
        return cls(**values, params=params)

    @classmethod
    def _parse_file(cls, table: Mapping, dim: int) -> NetworkSection:
        if "kind" in table:
            raise ParameterError(f"network.kind = {table['kind']!r} with network.file: a network "
                                 "read from a file has no class; give one or the other")
        files = list(_declared(FileSection))
        values = _checked(cls, table, "network", files, " with network.file")
        if values.get("realizations", 1) != 1:
            raise ParameterError(f"network.realizations = {values['realizations']!r} with "
                                 "network.file: a file is one network (expected 1)")  # fmt: skip
        source = FileSection.parse(table)
        params = {"periodic": True} if source.boundary == "periodic" else {}
        return cls(**{**values, "kind": "file"}, params=params, source=source)


@dataclass(frozen=True)
class LawSection:
    """``[law]``: the spring law and the per-edge values it is given (see the module notes)."""

    name: str = _field("harmonic", Check("choice", LAWS), "spring law")
    k: float | str = _field(1.0, Check("number_or", ("file",), lo=0.0, lo_open=True),
                            "spring constant, every edge ('file': the file's)")  # fmt: skip
    rest_length: float | str = _field(
        0.0,
        Check("number_or", ("l0", "file"), lo=0.0),
        "rest length lt, every edge ('l0': at rest initially; 'file': the file's)",
    )
    D: str = _field("class", Check("choice", ("class", "l0", "1")), "stiffness switch D")


_LAMMPS_FIELDS = {f.name: f for f in fields(LammpsOptions)}
# Never from a scene: the folder is the runner's business, per-bond output the plan's.
LAMMPS_KEYS = tuple(name for name in _LAMMPS_FIELDS if name not in ("workdir", "per_bond"))
"""The ``[engine]`` keys that are :class:`LammpsOptions` fields (checked by LammpsOptions)."""
_ENGINE_KEYS = {"lammps": LAMMPS_KEYS, "reference": reference.OPTIONS}
_NEWTON_STEPS = inspect.signature(reference.relax).parameters["max_iterations"].default


@dataclass(frozen=True)
class EngineSection:
    """``[engine]``: the engine, its tolerance, and the options of that engine.

    Attributes:
        name: ``"lammps"`` or ``"reference"``.
        ftol: tolerance on the 2-norm of the interior force vector (decides convergence).
        strict: a relaxation that does not converge raises (else it warns).
        start: where each relaxation starts, see :func:`lmpnet.relax` (``"positions"`` or
            ``"harmonic"``).
        max_iterations: Newton steps of the reference engine (``reference`` only).
        lammps: the :class:`LammpsOptions` (``lammps`` only; any field but ``workdir`` may be
            set in the section, and LammpsOptions checks it).
    """

    name: str = _field("lammps", Check("choice", ENGINES), "engine")
    ftol: float = _field(1e-10, Check("number", lo=0.0, lo_open=True), "force tolerance")
    strict: bool = _field(True, Check("bool"), "a non-converged relaxation is an error")
    start: str = _field("positions", Check("choice", STARTS), "where relaxations start")
    max_iterations: int = _field(_NEWTON_STEPS, Check("integer", lo=0), "reference: Newton steps")
    lammps: LammpsOptions | None = None

    @classmethod
    def parse(cls, table: Mapping, law: str) -> EngineSection:
        values = _checked(cls, table, "engine", extra=LAMMPS_KEYS)
        name = values.get("name", cls.name)
        for engine, keys in _ENGINE_KEYS.items():
            given = [key for key in keys if key in table]
            if given and engine != name:
                raise ParameterError(f"engine.{given[0]} is an option of engine.name = "
                                     f"{engine!r}, not of {name!r}")  # fmt: skip
        if name != "lammps":
            return cls(**values)
        given = {key: table[key] for key in LAMMPS_KEYS if key in table}
        for key, value in given.items():  # a TOML integer in a float field is that float
            if "float" in str(_LAMMPS_FIELDS[key].type) and is_number(value):
                given[key] = float(value)
        try:
            options = LammpsOptions(**given)
            options.style_for(law)
        except ParameterError as error:
            raise ParameterError(f"engine.{error}") from error
        return cls(**values, lammps=options)

    @property
    def options(self) -> dict[str, Any]:
        """The engine options for :func:`lmpnet.relax` (unset LAMMPS options left out)."""
        if self.lammps is None:
            return {"max_iterations": self.max_iterations}
        return {key: value for key, value in asdict(self.lammps).items()
                if key in LAMMPS_KEYS and value is not None}  # fmt: skip


@dataclass(frozen=True)
class ShearSection:
    """``[shear]``: the strains of the sheared measurements (unused unless one is asked for)."""

    gamma: float = _field(1e-3, Check("number", lo=0.0, lo_open=True), "modulus strain step")
    gammas: tuple[float, ...] = _field((), Check("numbers"), "stress-strain strains, in order")
    average: str = _field("virial", Check("choice", AVERAGES), "stress definition")


@dataclass(frozen=True)
class BendingSection:
    """``[bending]``: angle springs (:meth:`lmpnet.network.Network.with_bending`; ``kb = 0``,
    the default, puts none: no angle, no LAMMPS angle command)."""

    kb: float = _field(0.0, Check("number", lo=0.0), "bending stiffness (energy/rad^2)")
    pairs: str = _field("consecutive", Check("choice", bending.PAIRS), "which edge pairs")
    max_deviation: float = _field(bending.DEFAULT_MAX_DEVIATION,
                                  Check("number", lo=0.0, lo_open=True),
                                  "straight pairs: radians from pi")  # fmt: skip
    rest: str = _field("initial", Check("choice", ("initial", "straight")), "rest angles")


@dataclass(frozen=True)
class FailureSection:
    """``[failure]``: the loading to failure (:func:`lmpnet.failure.load_to_failure`; unused
    unless ``failure`` is measured)."""

    threshold: float = _field(2.5, Check("number", lo=0.0, lo_open=True), "breaking stretch l1/l0")
    step: float = _field(0.01, Check("number", lo=0.0, lo_open=True), "strain increment")
    max_strain: float = _field(1.0, Check("number", lo=0.0, lo_open=True), "largest strain")
    mode: str = _field("shear", Check("choice", MODES), "loading mode")
    until: str = _field("rigidity", Check("choice", UNTIL), "when the loading stops")


@dataclass(frozen=True)
class Measure:
    """What one measurement needs: its stages, and whether it reads per-bond engine output."""

    stages: tuple[str, ...]
    ensemble: tuple[str, ...]
    per_bond: bool
    doc: str


# fmt: off
MEASURES: Mapping[str, Measure] = MappingProxyType({
    "lengths": Measure(("relax", "lengths"), ("pool", "rank"), False,
                       "bond lengths l1 / l_tri (positions only)"),
    "stretches": Measure(("relax", "stretches"), ("pool", "rank"), False,
                         "stretches l1 / l0 (positions only)"),
    "pores": Measure(("relax", "pores"), ("pool", "rank"), False,
                     "pore areas over A0 (positions only)"),
    "degrees": Measure(("degrees",), ("pool",), False, "node degrees: topology, no relaxation"),
    "modulus": Measure(("relax", "shear_modulus"), ("pool",), True,
                       "shear modulus: stresses from the per-bond forces"),
    "stress_strain": Measure(("relax", "stress_strain"), ("pool",), True,
                             "stress-strain curve: stresses from the per-bond forces"),
    "statistics": Measure(("relax", "statistics"), ("statistics_table",), False,
                          "the appendix statistics (one column is relaxed / initial length)"),
    "rigidity": Measure(("rigidity",), ("pool",), False,
                        "rigidity of the initial network: Maxwell count, pebble game, rigid "
                        "clusters; the linear modulus when its springs are at rest"),
    "failure": Measure(("relax", "failure"), ("pool",), False,
                       "loading to failure: stress-strain, broken springs, rigidity loss"),
    "figures": Measure((), ("figures",), False, "figures of the other measurements"),
})
# fmt: on
"""The measurements a scene can ask for (``measure.quantities``), and what each needs."""


COLLAPSED_RULES = ("exclude", "keep")
COLLAPSED_TOLERANCE = 1e-6
"""Values at or below this (bond lengths over l_tri, stretches, pore areas over A0) are
collapsed: two nodes pulled onto one point by zero-rest-length springs (class IV has hundreds),
or a sliver pore between them. A point mass at 0 is no part of any of the four laws (exact zeros
rule out the lognormal; ties at the minimum make the Anderson-Darling statistics infinite), so
by default the rankings leave them out and say how many (figures/RESULTS.md does the same)."""


@dataclass(frozen=True)
class MeasureSection:
    """``[measure]``: what is measured (``quantities``, required), and how."""

    quantities: tuple[str, ...] = _field((), Check("names", tuple(MEASURES)), "measurements")
    rank: bool = _field(True, Check("bool"), "rank pooled lengths, stretches, pores (four laws)")
    initial: bool = _field(False, Check("bool"), "also lengths and pores of the initial network")
    collapsed: str = _field("exclude", Check("choice", COLLAPSED_RULES),
                            "rankings: exclude values <= collapsed_tolerance, or keep them")
    collapsed_tolerance: float = _field(COLLAPSED_TOLERANCE, Check("number", lo=0.0),
                                        "what is collapsed: a length, stretch or pore area <= this")


SECTIONS = {"network": NetworkSection, "law": LawSection, "engine": EngineSection,
            "shear": ShearSection, "bending": BendingSection, "failure": FailureSection,
            "measure": MeasureSection}  # fmt: skip


# -- the scene ----------------------------------------------------------------------------------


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
        _unknown("", data, [*SECTIONS, "sweep"])
        if "sweep" in data:
            return cls._from_sweep(data, name, source)
        tables = {key: _table(key, data.get(key, {})) for key in SECTIONS}
        law = LawSection(**_checked(LawSection, tables["law"], "law"))
        scene = cls(
            network=NetworkSection.parse(tables["network"]),
            law=law,
            engine=EngineSection.parse(tables["engine"], law.name),
            shear=ShearSection(**_checked(ShearSection, tables["shear"], "shear")),
            bending=BendingSection(**_checked(BendingSection, tables["bending"], "bending")),
            failure=FailureSection(**_checked(FailureSection, tables["failure"], "failure")),
            measure=MeasureSection(**_checked(MeasureSection, tables["measure"], "measure")),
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
        sweep = _parse_sweep(data["sweep"])
        axes = [(key, values) for key, values in sweep if key != "extra"]
        extras = [dict(values) for key, values in sweep if key == "extra"]
        base = {key: _table(key, value) for key, value in data.items() if key != "sweep"}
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
                raise ParameterError(f"sweep point {_setting_text(setting)}: {error}") from error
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
            "shear": "modulus" in q or "stress_strain" in q,
            "bending": self.bending.kb > 0,
            "failure": "failure" in q,
            "rigidity": "rigidity" in q,
        }
        return tuple(name for name, active in on.items() if active)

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
            out[section] = {name: getattr(values, name) for name in _declared(type(values))}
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
            for point in self.points[1:]:  # a default an extra point does not share: unsaid
                if not point.extra:
                    continue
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
    scene: Scene
    extra: bool = False

    @property
    def label(self) -> str:
        """``network.delete_fraction = 0.1, law.name = 'quartic'``."""
        return _setting_text(self.setting)

    @property
    def name(self) -> str:
        """The point's part of its realizations' keys: ``p003``."""
        return f"p{self.index:03d}"


_NOT_SWEPT = {
    "network.seed": "every point runs the same seeds (network.seed, network.realizations)",
    "network.realizations": "every point runs the same seeds (network.seed, network.realizations)",
    "network.dim": "the dimension decides which keys a scene has: use one scene per dimension",
    "measure.quantities": "every point measures the same quantities, to compare them",
}  # fmt: skip


def _setting_text(setting: Mapping[str, Any]) -> str:
    return ", ".join(f"{key} = {value!r}" for key, value in setting.items())


def _parse_sweep(value) -> tuple[tuple[str, tuple], ...]:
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

    table = dict(_table("sweep", value))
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
        if key in _NOT_SWEPT:
            raise ParameterError(f"sweep key {key!r} cannot be swept: {_NOT_SWEPT[key]}")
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
            if section not in SECTIONS or not name or "." in name or key in _NOT_SWEPT:
                raise ParameterError(f"sweep.extra[{i}] key {key!r}: expected a scene key "
                                     "'section.name' that can be swept")  # fmt: skip
            if isinstance(item, list) and key != "shear.gammas":
                raise ParameterError(f'sweep.extra[{i}]."{key}" = {item!r}: an extra point '
                                     "has one value per key")  # fmt: skip
        extras.append(("extra", tuple(flat.items())))
    return tuple(axes) + tuple(extras)


_NOT_WITH = {
    "network.dim = 3": {"pores": "pores are faces of a planar drawing: 2D only",
                        "rigidity": "the pebble game and the count are 2D only"},
    "network.periodic = true": {"pores": "pores are faces of a planar drawing, not of a torus",
                                "failure": "a periodic cell has no held faces to lose",
                                "rigidity": "the count needs a held boundary"},
    "bending.kb > 0": {"failure": "broken springs leave arms whose angle forces diverge",
                       "rigidity": "the count is for central forces only"},
}  # fmt: skip
"""The measurements a setting rules out, and why (checked before anything runs)."""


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
        for name, why in _NOT_WITH[setting].items():
            if on and name in q:
                raise ParameterError(f"measure {name!r} with {setting}: {why}")
    if "stress_strain" in q and not scene.shear.gammas:
        raise ParameterError("measure 'stress_strain' needs shear.gammas (a list of strains)")
    if q == ("figures",):
        raise ParameterError("measure.quantities = ['figures']: figures draw the other "
                             "measurements; add at least one of them")  # fmt: skip
    _check_memory(scene)  # before building the first seed's network: nothing too big is built
    network = build_network(scene, scene.network.seed)
    opts = scene.engine.lammps
    if opts is not None and opts.style_for(scene.law.name) == "table":
        types = bond_types(Springs.of(network, scene.law.name), "table", opts.stiffness_bins)
        if types.n_types > MAX_TABLE_TYPES:
            raise ParameterError(
                f"engine.bond_style = 'table' gives {types.n_types} bond types on seed "
                f"{scene.network.seed} (more than {MAX_TABLE_TYPES} take minutes to read): set "
                f"engine.stiffness_bins <= {MAX_TABLE_TYPES}, or use the exact bond style"
            )


def _check_memory(scene: Scene, processes: int = 1) -> None:
    """Refuse a scene whose realization (``processes`` at once) would not fit in memory."""
    nodes, edges = scene.size()
    opts, points, types = scene.engine.lammps, 0, 0
    if opts is not None and opts.style_for(scene.law.name) == "table":
        points, types = opts.table_points, min(max(edges, 1), MAX_TABLE_TYPES)
    what = scene.size_setting() + (f", engine.table_points = {points}" if types else "")
    check_memory(what, nodes, edges, points, types, processes=processes)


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


def _entries(cls, section: str) -> dict[str, tuple[str, Any, str]]:
    out = {}
    for name, f in _declared(cls).items():
        default = f.default_factory() if callable(f.default_factory) else f.default
        out[f"{section}.{name}"] = (f.metadata["check"].kind, default,
                                    f.metadata["check"].allowed())  # fmt: skip
    return out


def schema(kind: str = "I", dim: int = 2) -> dict[str, tuple[str, Any, str]]:
    """Every key a scene of class ``kind`` in ``dim`` dimensions may set:
    ``{dotted key: (kind, default, allowed)}``; ``kind = "file"``: the keys of a network read
    from a file (:class:`FileSection`) instead of a class's.

    Each entry's kind is a :class:`Check` kind, or ``lammps`` for the options LammpsOptions
    checks (``allowed`` is then the field's annotation, e.g. ``"str"``).
    """
    out = {}
    for section, cls in SECTIONS.items():
        out.update(_entries(cls, section))
    if kind == "file":
        del out["network.kind"]
        out.update(_entries(FileSection, "network"))
    else:
        for name, p in class_parameters(kind, dim).items():
            check = _parameter_check(p)
            out[f"network.{name}"] = (check.kind, p.default,
                                      f"{check.allowed()} (generator's range)")  # fmt: skip
    for name in LAMMPS_KEYS:
        out[f"engine.{name}"] = ("lammps", _LAMMPS_FIELDS[name].default, _LAMMPS_FIELDS[name].type)
    return out


# -- loading -------------------------------------------------------------------------------------

_BUNDLED_NAME = re.compile(r"^[A-Za-z0-9_]+$")


def bundled_scenes() -> tuple[str, ...]:
    """The names of the bundled scenes (``lmpnet/scenes/*.toml``)."""
    folder = resources.files("lmpnet.scenes")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def describe_bundled(name: str) -> str:
    """The one-line description of a bundled scene: the first sentence of its leading comment."""
    if name not in bundled_scenes():
        raise ParameterError(f"scene {name!r} is not bundled ({', '.join(bundled_scenes())})")
    text = resources.files("lmpnet.scenes").joinpath(f"{name}.toml").read_text()
    words = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words += line.lstrip("#").split()
    comment = " ".join(words)
    return comment[: comment.index(". ") + 1] if ". " in comment else comment


def _read(source: str | Path) -> tuple[str, str | None]:
    if isinstance(source, Path):
        return source.read_text(), source.stem
    if not isinstance(source, str):
        raise ParameterError(f"scene = {source!r}: expected a path, a bundled name or TOML text")
    if any(c in source for c in "\n=[") or not source.strip():
        return source, None
    if source.endswith(".toml") or "/" in source or "\\" in source:
        return Path(source).read_text(), Path(source).stem
    resource = resources.files("lmpnet.scenes").joinpath(f"{source}.toml")
    if not _BUNDLED_NAME.fullmatch(source) or not resource.is_file():
        raise ParameterError(
            f"scene {source!r} is not a bundled scene ({', '.join(bundled_scenes())}), a path "
            "to a .toml file, or TOML text"
        )
    return resource.read_text(), source


def load_scene(source: str | Path) -> Scene:
    """Read and validate a scene.

    Args:
        source: a :class:`~pathlib.Path` or a string ending in ``.toml`` (a file), the name of
            a bundled scene (``"quick"``, see :func:`bundled_scenes`), or TOML text.

    Raises:
        ParameterError: invalid TOML, or anything the schema refuses (the message names the
            dotted key, the value and what is allowed). Nothing has run when it is raised.

    Example:
        >>> scene = load_scene('[network]\\nnx = 6\\nny = 5\\n[measure]\\nquantities = ["degrees"]')
        >>> plan(scene).stages
        ('generate', 'degrees', 'pool')
    """
    text, name = _read(source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"scene {name or '(text)'}: not valid TOML: {error}") from error
    return Scene.from_dict(data, name=name, source=text)


# -- the plan ------------------------------------------------------------------------------------

# fmt: off
STAGES: Mapping[str, tuple[str, str]] = MappingProxyType({
    "generate": ("realization", "build the seed's network (build_network); always"),
    "relax": ("realization", "lmpnet.relax with [law] and [engine], boundary held; for every "
                             "measure but degrees"),
    "shear_modulus": ("realization", "from the relaxed state shear by +gamma and by -gamma, relax "
                                     "both, central difference (lmpnet.shear.shear_modulus)"),
    "stress_strain": ("realization", "shear through shear.gammas by continuation "
                                     "(lmpnet.shear.stress_strain)"),
    "lengths": ("realization", "analysis.bond_lengths, relaxed (and initial)"),
    "stretches": ("realization", "analysis.stretches, relaxed"),
    "pores": ("realization", "analysis.pore_areas, relaxed (and initial)"),
    "degrees": ("realization", "analysis.degrees of the network (topology only)"),
    "rigidity": ("realization", "lmpnet.rigidity.rigidity of the initial network (the linear "
                                "modulus only if every spring is at rest there)"),
    "failure": ("realization", "from the relaxed state load in [failure] steps, breaking springs "
                               "past the threshold (lmpnet.failure.load_to_failure)"),
    "statistics": ("realization", "statistics.network_statistics(network, relaxed)"),
    "pool": ("ensemble", "each sample concatenated over the realizations; modulus mean, std"),
    "rank": ("ensemble", "analysis.rank of each pooled length, stretch and pore sample"),
    "statistics_table": ("ensemble", "mean and std over realizations, as a markdown table"),
    "figures": ("ensemble", "the PNGs of every measurement that has one (lmpnet.run.FIGURES), "
                            "drawn from the store by run_scene into RESULTS_figures/"),
})
# fmt: on
"""Every stage, in the order stages run: ``name -> (scope, what it does)``. The realization
stages run in :func:`run_realization`, one seed at a time; the ensemble stages after all
realizations, in :func:`lmpnet.run.summarize` (but ``figures``: :func:`lmpnet.run.run_scene`
draws them from the store once it is consolidated, as ``lmpnet plot`` does)."""


@dataclass(frozen=True)
class Plan:
    """The stages a scene needs, and what they need of the engine.

    Attributes:
        stages: the stages to run, in order (names of :data:`STAGES`).
        needs_relaxation: a relax stage runs (not for a degrees-only scene).
        needs_shear: a sheared stage runs (``modulus`` or ``stress_strain`` asked for).
        needs_tables: LAMMPS will write and read spring tables (a ``table`` bond style, and
            something is relaxed).
        needs_per_bond_output: a measure reads the engine's per-bond forces (the stresses of
            ``modulus`` and ``stress_strain``); lengths, stretches, pores need positions only.
        relax_options: the keyword arguments of every :func:`lmpnet.relax` call.
    """

    stages: tuple[str, ...]
    needs_relaxation: bool
    needs_shear: bool
    needs_tables: bool
    needs_per_bond_output: bool
    relax_options: Mapping[str, Any]

    def __post_init__(self) -> None:
        object.__setattr__(self, "relax_options", MappingProxyType(dict(self.relax_options)))

    @property
    def realization_stages(self) -> tuple[str, ...]:
        return tuple(s for s in self.stages if STAGES[s][0] == "realization")

    @property
    def ensemble_stages(self) -> tuple[str, ...]:
        return tuple(s for s in self.stages if STAGES[s][0] == "ensemble")

    def describe(self) -> str:
        """One line per stage: its place, name, scope and what it does."""
        return "\n".join(f"{i}. {s} ({STAGES[s][0]}): {STAGES[s][1]}"
                         for i, s in enumerate(self.stages, 1))  # fmt: skip


def plan(scene: Scene) -> Plan:
    """The stages ``scene``'s measurements need, in :data:`STAGES` order, and their flags."""
    wanted, per_bond = {"generate"}, False
    for name in scene.measure.quantities:
        wanted.update(MEASURES[name].stages, MEASURES[name].ensemble)
        per_bond |= MEASURES[name].per_bond
    if not scene.measure.rank:
        wanted.discard("rank")
    stages = tuple(s for s in STAGES if s in wanted)
    opts = scene.engine.lammps
    options = {"ftol": scene.engine.ftol, "strict": scene.engine.strict, **scene.engine.options}
    if scene.engine.start != "positions":
        options["start"] = scene.engine.start
    if opts is not None and "per_bond" in _LAMMPS_FIELDS:
        options["per_bond"] = per_bond  # the engine leaves per-bond output out when it can
    table = opts is not None and opts.style_for(scene.law.name) == "table"
    return Plan(
        stages=stages,
        needs_relaxation="relax" in stages,
        needs_shear=bool({"shear_modulus", "stress_strain"} & wanted),
        needs_tables=table and "relax" in stages,
        needs_per_bond_output=per_bond,
        relax_options=options,
    )


_plan_of = plan  # run_realization's argument is called plan


# -- one realization -----------------------------------------------------------------------------


def _relaxed(state: dict, stage: str) -> Relaxed:
    if "relaxed" not in state:  # a hand-made plan without relax
        raise ParameterError(f"stage {stage!r} needs the stage 'relax' before it")
    return state["relaxed"]


def _record(r: Relaxed) -> dict[str, Any]:
    return {"converged": r.converged, "force_norm": r.force_norm, "residual": r.residual,
            "error_bound": r.error_bound, "energy": r.energy,
            "iterations": r.iterations}  # fmt: skip


def _generate(scene, plan_, seed, state):
    net = state["network"] = build_network(scene, seed)
    return {**network_to_mapping(net), "n_nodes": net.n_nodes, "n_edges": net.n_edges,
            "area": net.area}  # fmt: skip


def _relax(scene, plan_, seed, state):
    law, engine = scene.law.name, scene.engine.name
    r = state["relaxed"] = relax(state["network"], law, engine, **plan_.relax_options)
    per_bond = ("bond_forces",) if plan_.needs_per_bond_output else ()
    return relaxed_to_mapping(r, network=False, per_bond=per_bond, extras=False)


def _shear_modulus(scene, plan_, seed, state):
    m = shear_modulus(_relaxed(state, "shear_modulus"), gamma=scene.shear.gamma,
                      average=scene.shear.average, **plan_.relax_options)  # fmt: skip
    return {"mu": m.mu, "mu0": m.mu0, "ratio": m.ratio, "gamma": m.gamma,
            "stress_plus": m.stress_plus, "stress_minus": m.stress_minus,
            "error_bound": m.error_bound, "sheared": [_record(s) for s in m.sheared],
            "verdict": m.verdict.verdict, "verdict_reason": m.verdict.reason}  # fmt: skip


def _stress_strain(scene, plan_, seed, state):
    c = stress_strain(_relaxed(state, "stress_strain"), scene.shear.gammas,
                      average=scene.shear.average, **plan_.relax_options)  # fmt: skip
    return {"gammas": c.gammas, "stresses": c.stresses, "shear_stress": c.shear_stress,
            "energies": c.energies,
            "converged": np.array([s.converged for s in c.states])}  # fmt: skip


def _failure(scene, plan_, seed, state):
    f = scene.failure
    return load_to_failure(_relaxed(state, "failure"), f.threshold, step=f.step,
                          max_strain=f.max_strain, mode=f.mode, until=f.until,
                           **plan_.relax_options).record()  # fmt: skip


def _rigidity(scene, plan_, seed, state):
    network = state["network"]
    at_rest = bool(np.all(network.rest_length == network.l0))
    return rigidity.rigidity(network, modulus=at_rest).record()


def _sample(stage: str, measure, initial: bool):
    def run(scene, plan_, seed, state):
        out = {"relaxed": measure(_relaxed(state, stage))}
        if initial and scene.measure.initial:
            out["initial"] = measure(state["network"])
        return out

    return run


def _degrees(scene, plan_, seed, state):
    d = analysis.degrees(state["network"])
    return {"degrees": d, "histogram": analysis.degree_histogram(d)}


def _statistics(scene, plan_, seed, state):
    return stats.network_statistics(state["network"], _relaxed(state, "statistics"))


_RUN = {
    "generate": _generate,
    "relax": _relax,
    "shear_modulus": _shear_modulus,
    "stress_strain": _stress_strain,
    "lengths": _sample("lengths", analysis.bond_lengths, initial=True),
    "stretches": _sample("stretches", analysis.stretches, initial=False),  # initially all 1
    "pores": _sample("pores", analysis.pore_areas, initial=True),
    "degrees": _degrees,
    "rigidity": _rigidity,
    "failure": _failure,
    "statistics": _statistics,
}


def run_realization(scene: Scene, plan: Plan | None, seed: int) -> dict[str, Any]:
    """Run the realization stages of ``plan`` for one seed: a pure function of its arguments.

    Nothing is written (the LAMMPS engine's temporary folder goes after a good run), so
    realizations can run in any process, in any order.

    Args:
        scene: the scene.
        plan: its plan (None: ``plan(scene)``).
        seed: the realization's seed (normally one of ``scene.seeds``).

    Returns:
        ``{"seed", "stages_run", "timings", <stage>: {...}}`` with, for each stage that ran,
        its arrays and scalars: ``generate`` the network's arrays; ``relax`` positions and
        diagnostics (``bond_forces`` only if a measure needs them); ``shear_modulus`` ``mu``,
        ``ratio``, stresses; ``stress_strain`` the curve; ``lengths``, ``stretches``, ``pores``
        the ``relaxed`` (and ``initial``) samples; ``degrees``; ``statistics``.
        ``stages_run`` is the tuple of stages in the order they ran.

    Raises:
        ConvergenceError: a relaxation did not converge (``engine.strict``), naming the seed
            and the stage.
    """
    plan_ = _plan_of(scene) if plan is None else plan
    Check("integer", lo=0)("seed", seed)
    state: dict[str, Any] = {}
    out: dict[str, Any] = {"seed": seed, "stages_run": (), "timings": {}}
    for stage in plan_.realization_stages:
        t = time.perf_counter()
        try:
            out[stage] = _RUN[stage](scene, plan_, seed, state)
        except ConvergenceError as error:
            raise ConvergenceError(f"seed {seed}, stage {stage}: {error}", error.result) from error
        out["timings"][stage] = time.perf_counter() - t
        out["stages_run"] += (stage,)
    return out
