"""The scene schema: one declared dataclass per TOML section, each field with its :class:`Check`.

A scene says which network, spring law, engine and measurements. The effects switched on
(:attr:`lmpnet.scene.Scene.effects`) and the stages that run (:func:`lmpnet.scene.plan`: only
those the measurements need) are derived from it. An example (every key but
``measure.quantities`` has a default)::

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
like a scene of its own (:attr:`lmpnet.scene.Scene.points`), and ``network.seed``,
``network.realizations``, ``network.dim`` and ``measure.quantities`` cannot be swept.
A list given to a scalar key outside ``[sweep]`` is refused with a pointer to it.

The stiffness switch ``law.D``: ``"class"`` (default) keeps what the class sets: class II puts
its ``stiffness_fraction`` of the edges at ``D = 1`` (stiffness ``k / l0``), the other classes
have ``D = l0`` everywhere. ``"l0"`` and ``"1"`` set every edge (``"1"`` on class III: edge
deletion and 100 % stiffness disorder together). With class II only ``"class"`` is allowed: its
``stiffness_fraction`` is the one place that says which edges are at ``D = 1``.

:func:`lmpnet.scene.load_scene` validates before anything runs: an unknown key, a wrong type, a
value out of range or not among the allowed names is a :class:`~lmpnet.errors.ParameterError`
naming the dotted key, the value and what is allowed
(``unknown key 'engine.min_styl'; allowed: ...``).
Nothing is declared twice: class parameters are the generator's (names and types from its
signature; ranges checked by building the first seed's network, a few ms), LAMMPS options are
:class:`~lmpnet.engines.lammps.engine.LammpsOptions`'s and checked by it. Every string in a scene
is a name from a fixed list, so no scene can put a LAMMPS command (``shell``, ``python``,
``include`` ...) into a deck (whose values are numbers and plain tokens anyway).
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from types import MappingProxyType
from typing import Any

from lmpnet import bending, readers
from lmpnet.checks import Check, is_number
from lmpnet.engines import reference
from lmpnet.engines.lammps.engine import LammpsOptions
from lmpnet.errors import ParameterError
from lmpnet.failure import MODES, UNTIL
from lmpnet.generate import CHOICES, generators
from lmpnet.network import Network
from lmpnet.relaxation import ENGINES, STARTS
from lmpnet.scene.measures import MEASURES
from lmpnet.shear import AVERAGES
from lmpnet.springs import LAWS

__all__ = [
    "COLLAPSED_RULES", "COLLAPSED_TOLERANCE", "LAMMPS_KEYS", "SECTIONS", "BendingSection",
    "EngineSection", "FailureSection", "FileSection", "LawSection", "MeasureSection",
    "NetworkSection", "ShearSection", "class_parameters", "schema",
]  # fmt: skip


# -- declared fields -----------------------------------------------------------------------------


def _field(default, check: Check, doc: str):
    """A declared field: its default, its :class:`Check` and one line of documentation."""
    if isinstance(default, tuple):
        return field(default_factory=lambda: default, metadata={"check": check, "doc": doc})
    return field(default=default, metadata={"check": check, "doc": doc})


def declared(cls) -> dict:
    """The declared fields of a section's dataclass, by name."""
    return {f.name: f for f in fields(cls) if "check" in f.metadata}


def refuse_unknown(path: str, table: Mapping, allowed: Sequence[str], where: str = "") -> None:
    """ParameterError naming the first key of ``table`` not in ``allowed``, and the allowed."""
    unknown = [key for key in table if key not in allowed]
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        raise ParameterError(f"unknown key {key!r}{where}; allowed: {', '.join(allowed)}")


def table_of(path: str, value) -> dict:
    """``value`` if it is a TOML table; else ParameterError naming ``[path]``."""
    if not isinstance(value, dict):
        raise ParameterError(f"{path} = {value!r}: expected a table [{path}]")
    return value


def checked(cls, table: Mapping, path: str, extra: Sequence[str] = (), where: str = "") -> dict:
    """The declared fields of ``cls`` given in ``table``, checked; other keys but ``extra`` fail."""
    fields_ = declared(cls)
    refuse_unknown(path, table, [*fields_, *extra], where)
    return {name: f.metadata["check"](f"{path}.{name}", table[name])
            for name, f in fields_.items() if name in table}  # fmt: skip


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
        values = checked(cls, {k: v for k, v in table.items() if k in declared(cls)},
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
        return {name: getattr(self, name) for name, f in declared(type(self)).items()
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
        values = checked(cls, table, "network", list(parameters), where)
        params = {name: p.default for name, p in parameters.items()}
        params.update({name: _parameter_check(p)(f"network.{name}", table[name])
                       for name, p in parameters.items() if name in table})  # fmt: skip
        return cls(**values, params=params)

    @classmethod
    def _parse_file(cls, table: Mapping, dim: int) -> NetworkSection:
        if "kind" in table:
            raise ParameterError(f"network.kind = {table['kind']!r} with network.file: a network "
                                 "read from a file has no class; give one or the other")
        files = list(declared(FileSection))
        values = checked(cls, table, "network", files, " with network.file")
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


LAMMPS_FIELDS = {f.name: f for f in fields(LammpsOptions)}
# Never from a scene: the folder is the runner's business, per-bond output the plan's.
LAMMPS_KEYS = tuple(name for name in LAMMPS_FIELDS if name not in ("workdir", "per_bond"))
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
        values = checked(cls, table, "engine", extra=LAMMPS_KEYS)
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
            if "float" in str(LAMMPS_FIELDS[key].type) and is_number(value):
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



def _entries(cls, section: str) -> dict[str, tuple[str, Any, str]]:
    out = {}
    for name, f in declared(cls).items():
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
        out[f"engine.{name}"] = ("lammps", LAMMPS_FIELDS[name].default, LAMMPS_FIELDS[name].type)
    return out

