r"""Records: lmpnet's results as the ``(arrays, attrs)`` pairs a :class:`~lmpnet.store.Store` keeps.

A record is two flat mappings: ``arrays`` ``{"a/b/name": array or str}`` (datasets, ``a/b`` the
groups that hold them) and ``attrs`` ``{"a/b/name": value}`` (attributes of those groups). The
converters here turn results into records and back; they know nothing of files (the store's
layout, atomic commits and provenance are :mod:`lmpnet.store`'s)::

    arrays, attrs = relaxed_to_record(lmpnet.relax(network))
    store.write_realization("seed_00003", arrays, {**attrs, "seed": 3})
    read = store.read_realization("seed_00003")
    relaxed = record_to_relaxed(read.arrays, read.attrs)      # what read.relaxed() does

What a store reads back is a :class:`Realization`: a record with its key, status and what the
store noted of its writer; its :meth:`Realization.mapping` is the nested dict of a scene's
realization, its :meth:`Realization.relaxed` the relaxed state of a relaxed record.

Records
-------
A relaxed state (:func:`relaxed_to_record`), at a realization's top level or in a stage group::

    positions (N, 2) f8, bond_vectors (E, 2) f8, bond_lengths (E,) f8, bond_forces (E,) f8
    log                        string dataset, the LAMMPS log (LAMMPS engine only)
    attrs                      law, engine, energy, converged, residual, force_norm, ftol,
                               iterations, evaluations, stop_reason, gamma, error_bound (derived,
                               not read back), timings (JSON), options (JSON)
    network/                   the initial network: positions (N, 2) f8, edges (E, 2) i8,
                               boundary (N,) bool, k, l0, rest_length (E,) f8,
                               stiffness_disorder (E,) bool, cell (4,) f8 = (xlo, ylo, xhi, yhi);
                               angles (A, 3) i8, bending_k, theta0 (A,) f8 (A = 0 without
                               bending; absent in records older than bending);
                               attrs kind, params (JSON), seed (JSON null if None), l_tri
    extras/                    engine diagnostics; LAMMPS: force_vectors (E, 2) f8,
                               lammps/pressure (2, 2) f8, attr lammps/box (JSON [Lx, Ly])
    simulated/                 only with binned stiffness: c2, c4, lt (E,) f8, attr law

A shear modulus (:func:`modulus_to_record`): attrs mu, mu0, ratio, gamma, average, error_bound;
datasets stress_plus, stress_minus (2, 2) and network/ at the top; stage groups relaxed/,
sheared_plus/, sheared_minus/ (relaxed states without network/).

A realization of a scene (:func:`mapping_to_record` of :func:`lmpnet.scene.run_realization`'s
dict): attrs seed, stages_run; a group per stage that ran (``generate/``: the network's arrays
and kind, params, cell, seed, l_tri; ``relax/``: positions and diagnostics, ``relax/log`` the
LAMMPS log as a string dataset, ``relax/options/`` and ``relax/timings/`` groups of attributes;
``lengths/relaxed``, ``pores/initial`` ...: the samples), and ``timings/`` (seconds per stage).
:func:`stage_network` rebuilds the network from ``generate/``.

An ensemble summary (:func:`summary_to_mapping` of :func:`lmpnet.run.summarize`'s dict, then
:func:`mapping_to_record`): ``pool/<measure>/<sample>`` datasets, ``pool/modulus`` (mu, ratio
per realization; attrs mean, std), ``rank/<measure>/<sample>/`` (attrs best, order, n, table,
and ``fits/<law>/`` the figures of each law, :func:`ranking_to_mapping`), ``statistics_table/``
(``row/`` and the markdown ``table``).

Lengths are in units of ``l_tri``; node ``i`` is row ``i``, edge ``b`` row ``b``. Attribute
values that HDF5 cannot hold natively (None, mappings, lists, tuples) are JSON (see
:mod:`lmpnet.store`): tuples come back as lists.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from lmpnet.bending import Bending
from lmpnet.network import Network
from lmpnet.relaxation import Relaxed
from lmpnet.springs import Springs

if TYPE_CHECKING:
    from lmpnet.analysis import Ranking
    from lmpnet.shear import ShearModulus

__all__ = [
    "LONG_TEXT",
    "Realization",
    "mapping_to_record",
    "modulus_to_record",
    "network_to_record",
    "ranking_to_mapping",
    "record_to_arrays",
    "record_to_mapping",
    "record_to_network",
    "record_to_relaxed",
    "relaxed_to_record",
    "stage_network",
    "summary_to_mapping",
]

LONG_TEXT = 1024
"""Strings at least this long (LAMMPS logs) are string datasets, not attributes."""

_NETWORK_ARRAYS = ("positions", "edges", "boundary", "k", "l0", "rest_length", "stiffness_disorder")
_NETWORK_ATTRS = ("kind", "params", "seed", "l_tri")
_NETWORK_ANGLES = ("angles", "bending_k", "theta0")
"""Always written (empty without bending); a record without them (before lmpnet had bending)
is a network without angles."""
_RELAXED_ARRAYS = ("positions", "bond_vectors", "bond_lengths", "bond_forces")
_RELAXED_NUMBERS = ("energy", "converged", "residual", "force_norm", "ftol", "iterations")
_RELAXED_ATTRS = ("law", "engine", *_RELAXED_NUMBERS, "evaluations", "stop_reason", "gamma")


def _need(mapping: Mapping[str, Any], name: str, what: str) -> Any:
    try:
        return mapping[name]
    except KeyError:
        raise KeyError(f"the record has no {what} {name!r} (has {sorted(mapping)})") from None


def _prefixed(prefix: str, mapping: Mapping[str, Any]) -> dict[str, Any]:
    return {f"{prefix}/{name}": value for name, value in mapping.items()}


def _strip(prefix: str, mapping: Mapping[str, Any]) -> dict[str, Any]:
    """The entries of ``mapping`` under ``prefix/``, with paths relative to it (all for "")."""
    if not prefix:
        return dict(mapping)
    n = len(prefix) + 1
    return {path[n:]: value for path, value in mapping.items() if path.startswith(f"{prefix}/")}


def _flatten(prefix: str, mapping: Mapping[str, Any], arrays: dict, attrs: dict) -> None:
    for name, value in mapping.items():
        if isinstance(name, (int, np.integer)) and not isinstance(name, bool):
            name = str(name)  # e.g. degree -> count; comes back as text
        if not isinstance(name, str) or not name or "/" in name:
            raise ValueError(
                f"mapping key {name!r} in {prefix or '/'!r}: expected a name without /"
            )
        path = f"{prefix}/{name}" if prefix else name
        if isinstance(value, Mapping) and value:
            _flatten(path, value, arrays, attrs)
        elif isinstance(value, np.ndarray) or (isinstance(value, str) and len(value) >= LONG_TEXT):
            arrays[path] = value
        else:
            attrs[path] = dict(value) if isinstance(value, Mapping) else value  # {} stays {}


def _unflatten(prefix: str, *sources: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for source in sources:
        for path, value in _strip(prefix, source).items():
            *parents, leaf = path.split("/")
            node = out
            for parent in parents:
                node = node.setdefault(parent, {})
            node[leaf] = value
    return out


def mapping_to_record(mapping: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of a nested mapping (e.g. the per-stage dict of a scene's realization).

    Numpy arrays and strings of at least :data:`LONG_TEXT` characters become datasets, nested
    mappings groups (integer keys written as text), anything else attributes (an empty mapping
    is the attribute ``{}``).

    Raises:
        ValueError: a key that is empty, has a ``/`` or is neither a string nor an integer.
    """
    arrays: dict[str, Any] = {}
    attrs: dict[str, Any] = {}
    _flatten("", mapping, arrays, attrs)
    return arrays, attrs


def record_to_mapping(arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The nested mapping of :func:`mapping_to_record`'s record (tuples come back as lists)."""
    return _unflatten("", arrays, attrs)


def network_to_record(network: Network) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of a network: every field (``cell`` as a ``(4,)`` array, ``(6,)`` in
    3D; ``images`` and ``tilt`` only if periodic)."""
    arrays = {name: getattr(network, name) for name in _NETWORK_ARRAYS}
    arrays["cell"] = np.array(network.cell, dtype=float)
    arrays.update({name: getattr(network, name) for name in _NETWORK_ANGLES})
    attrs = {name: getattr(network, name) for name in _NETWORK_ATTRS}
    attrs["params"] = dict(network.params)
    if network.periodic:
        arrays["images"], attrs["tilt"] = network.images, network.tilt
    if network.held_positions is not None:
        arrays["held_positions"] = network.held_positions
    return arrays, attrs


def _network_fields(arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> dict[str, Any]:
    fields = {name: _need(arrays, name, "network array") for name in _NETWORK_ARRAYS}
    fields.update({name: _need(attrs, name, "network attribute") for name in _NETWORK_ATTRS})
    fields["cell"] = tuple(float(c) for c in _need(arrays, "cell", "network array"))
    fields.update({name: arrays[name] for name in _NETWORK_ANGLES if name in arrays})
    fields["images"], fields["tilt"] = None, 0.0  # held at its boundary
    if "images" in arrays:  # periodic
        fields["images"], fields["tilt"] = arrays["images"], float(_need(attrs, "tilt", "attr"))
    fields["held_positions"] = arrays.get("held_positions")  # absent: held at positions
    return fields


def record_to_network(arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> Network:
    """The :class:`~lmpnet.network.Network` of :func:`network_to_record`'s record (validated)."""
    return Network(**_network_fields(arrays, attrs))


def relaxed_to_record(
    relaxed: Relaxed, *, network: bool = True
) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` holding every field of ``relaxed`` (see "File layout").

    Args:
        relaxed: a relaxed or sheared state.
        network: include the network under ``network/`` (leave it out for stages that share
            the realization's network).
    """
    arrays = {name: getattr(relaxed, name) for name in _RELAXED_ARRAYS}
    attrs = {name: getattr(relaxed, name) for name in _RELAXED_ATTRS}
    attrs.update(timings=dict(relaxed.timings), options=dict(relaxed.options))
    attrs["error_bound"] = relaxed.error_bound  # derived (one sparse eigenvalue): for readers
    if relaxed.log is not None:
        arrays["log"] = relaxed.log
    _flatten("extras", relaxed.extras, arrays, attrs)
    if relaxed.simulated is not None:
        simulated = relaxed.simulated
        arrays.update({f"simulated/{n}": getattr(simulated, n) for n in ("c2", "c4", "lt")})
        attrs["simulated/law"] = simulated.law
    if network:
        net_arrays, net_attrs = network_to_record(relaxed.network)
        arrays.update(_prefixed("network", net_arrays))
        attrs.update(_prefixed("network", net_attrs))
    elif relaxed.network.periodic:  # a sheared periodic state's cell is tilted: keep the tilt
        attrs["network_tilt"] = relaxed.network.tilt
    return arrays, attrs


def record_to_arrays(
    arrays: Mapping[str, Any], attrs: Mapping[str, Any], network: Network | None = None
) -> dict[str, Any]:
    """The fields of the :class:`~lmpnet.relaxation.Relaxed` in a record, as plain values.

    ``network`` is the network's fields as a dict (from ``network/``), or ``network`` if given;
    ``simulated`` is None or ``{"law", "c2", "c4", "lt"}``; ``extras`` is nested dicts.
    """
    fields = {name: _need(arrays, name, "array") for name in _RELAXED_ARRAYS}
    fields.update({name: _need(attrs, name, "attribute") for name in _RELAXED_ATTRS})
    fields["timings"] = attrs.get("timings", {})
    fields["options"] = attrs.get("options", {})
    fields["log"] = arrays.get("log")
    fields["extras"] = _unflatten("extras", arrays, attrs)
    simulated = _unflatten("simulated", arrays, attrs)
    fields["simulated"] = simulated or None
    if network is None:
        network = _network_fields(_strip("network", arrays), _strip("network", attrs))
    fields["network"] = network
    return fields


def record_to_relaxed(
    arrays: Mapping[str, Any], attrs: Mapping[str, Any], network: Network | None = None
) -> Relaxed:
    """The :class:`~lmpnet.relaxation.Relaxed` of :func:`relaxed_to_record`'s record.

    Args:
        arrays, attrs: the record (e.g. a :class:`Realization`'s, or one of its groups).
        network: the network, for a record written with ``network=False``.
    """
    fields = record_to_arrays(arrays, attrs, network)
    net = fields["network"]
    if isinstance(net, Network) and "network_tilt" in attrs:
        net = net.replace(tilt=float(attrs["network_tilt"]))
    if not isinstance(net, Network):
        net = Network(**net)
    simulated = fields["simulated"]
    if simulated is not None:
        simulated = Springs(
            edges=net.edges,
            n_nodes=net.n_nodes,
            bending=Bending.of(net),
            shift=net.shifts,
            **simulated,
        )
    return Relaxed(**{**fields, "network": net, "simulated": simulated})


def modulus_to_record(
    modulus: ShearModulus,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs, groups)`` of a shear modulus, for ``write_realization(key, *record)``.

    The network is stored once, at the top; the stages ``relaxed``, ``sheared_plus`` and
    ``sheared_minus`` are relaxed states without it (they share it).
    """
    net_arrays, net_attrs = network_to_record(modulus.relaxed.network)
    arrays = {
        **_prefixed("network", net_arrays),
        "stress_plus": modulus.stress_plus,
        "stress_minus": modulus.stress_minus,
    }
    attrs = _prefixed("network", net_attrs)
    for name in ("mu", "mu0", "ratio", "gamma", "average", "error_bound"):
        attrs[name] = getattr(modulus, name)
    if modulus.verdict is not None:
        attrs["verdict"], attrs["verdict_reason"] = modulus.verdict.verdict, modulus.verdict.reason
    states = (modulus.relaxed, *modulus.sheared)
    groups = {
        name: relaxed_to_record(state, network=False)
        for name, state in zip(("relaxed", "sheared_plus", "sheared_minus"), states, strict=True)
    }
    return arrays, attrs, groups


# -- a realization read back --------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Realization:
    """One realization read back from a store (:meth:`lmpnet.store.Store.read_realization`).

    Attributes:
        key: its key.
        status: ``"ok"`` or ``"failed"``.
        arrays: ``{"path": array or str}``, every dataset; ``"relaxed/positions"`` is the dataset
            ``positions`` of the stage group ``relaxed``.
        attrs: ``{"path": value}``, the run's attributes as written (``"relaxed/energy"`` is the
            attribute ``energy`` of the group ``relaxed``), JSON ones decoded.
        info: what the store recorded: ``written_at``, ``written_by``, ``lmpnet_version``,
            ``lammps_version``; for a failure ``error``, ``error_type`` and ``traceback``.
        relax_setting: ``{"law", "engine", "ftol"}`` of the store's scene (from
            :meth:`~lmpnet.store.Store.read_realization`): where :meth:`relaxed` finds them for
            a realization written before its ``relax`` stage recorded them; None: unknown.
    """

    key: str
    status: str
    arrays: Mapping[str, Any]
    attrs: Mapping[str, Any]
    info: Mapping[str, Any]
    relax_setting: Mapping[str, Any] | None = None

    @property
    def error(self) -> str | None:
        """The error message of a failure, else None."""
        return self.info.get("error")

    @property
    def groups(self) -> list[str]:
        """The names of its top-level groups (stages, ``network``, ``extras``...)."""
        names = {path.split("/", 1)[0] for path in (*self.arrays, *self.attrs) if "/" in path}
        return sorted(names)

    def group(self, name: str) -> tuple[dict[str, Any], dict[str, Any]]:
        """``(arrays, attrs)`` of the group ``name``, with paths relative to it."""
        arrays, attrs = _strip(name, self.arrays), _strip(name, self.attrs)
        if not (arrays or attrs):
            raise KeyError(f"realization {self.key!r} has no group {name!r} (has {self.groups})")
        return arrays, attrs

    def relaxed(self, group: str | None = None) -> Relaxed:
        """The :class:`~lmpnet.relaxation.Relaxed` stored at the top level or in ``group``.

        A stage without its own ``network/`` uses the realization's. A realization of a scene
        (``lmpnet run``: stages ``generate`` and ``relax``) gives its relaxed state: the network
        of ``generate`` (:func:`stage_network`) at the positions of ``relax``, with the relax
        stage's diagnostics; bond vectors and lengths are recomputed from the positions, and
        the tensions too when the scene stored no per-bond forces (springs.py at those
        positions, as the engine's own check computes them).
        """
        if group is None and "positions" not in self.arrays and "relax/positions" in self.arrays:
            return self._scene_relaxed()
        arrays, attrs = (self.arrays, self.attrs) if group is None else self.group(group)
        network = None
        if "network/positions" not in arrays:
            network = record_to_network(*self.group("network"))
        return record_to_relaxed(arrays, attrs, network)

    def mapping(self) -> dict[str, Any]:
        """Its arrays and attributes as one nested dict (:func:`record_to_mapping`)."""
        return record_to_mapping(self.arrays, self.attrs)

    def _scene_relaxed(self) -> Relaxed:
        stages = self.mapping()
        if "generate" not in stages:
            raise KeyError(
                f"realization {self.key!r} has a relax stage but no generate stage "
                f"(has {self.groups}): no network to put its positions on"
            )
        network = stage_network(stages["generate"])
        relax = stages["relax"]
        law, engine, ftol = relax.get("law"), relax.get("engine"), relax.get("ftol")
        if law is None:  # written before the relax stage recorded them: the store's scene
            if self.relax_setting is None:
                raise KeyError(
                    f"realization {self.key!r}: its relax stage does not say which "
                    "law it relaxed (read it with Store.read_realization)"
                )
            law, engine, ftol = (self.relax_setting[name] for name in ("law", "engine", "ftol"))
        springs = Springs.of(network, law)
        x = np.asarray(relax["positions"], dtype=float)
        vectors = springs.bond_vectors(x)
        lengths = np.linalg.norm(vectors, axis=1)
        forces = relax.get("bond_forces")
        if forces is None:
            forces = springs.bond_tension(lengths)
        return Relaxed(
            network=network, law=law, engine=engine, positions=x, energy=float(relax["energy"]),
            bond_vectors=vectors, bond_lengths=lengths, bond_forces=forces,
            converged=bool(relax["converged"]), residual=float(relax["residual"]),
            force_norm=float(relax["force_norm"]), ftol=float(ftol),
            iterations=int(relax["iterations"]), evaluations=int(relax["evaluations"]),
            stop_reason=str(relax["stop_reason"]), timings=relax.get("timings", {}),
            options=relax.get("options", {}), log=relax.get("log"),
        )  # fmt: skip


# -- scene realizations and ensemble summaries ---------------------------------------------------

_STAGE_NETWORK = (*_NETWORK_ARRAYS, "kind", "params")


def stage_network(stage: Mapping[str, Any]) -> Network:
    """The network of a realization's ``generate`` stage (a run_realization dict or its record).

    Args:
        stage: the ``generate`` mapping: the network's arrays, ``kind``, ``params``, ``cell``
            and (from lmpnet 0.1 on) ``seed`` and ``l_tri``.
    """
    fields = {name: _need(stage, name, "generate entry") for name in _STAGE_NETWORK}
    cell = stage.get("cell")
    optional = {name: stage[name] for name in _NETWORK_ANGLES if name in stage}  # bent
    if "images" in stage:  # periodic
        optional.update(images=stage["images"], tilt=float(stage["tilt"]))
    if "held_positions" in stage:  # held elsewhere than at positions (boundary_at "lattice")
        optional["held_positions"] = stage["held_positions"]
    return Network(**fields, cell=None if cell is None else tuple(float(c) for c in cell),
                   seed=stage.get("seed"), l_tri=float(stage.get("l_tri", 1.0)),
                   **optional)  # fmt: skip


_FIT_FIELDS = ("n", "qq_correlation", "ks_statistic", "ks_pvalue", "ad_statistic",
               "ad_critical", "ad_case", "fit_method")  # fmt: skip


def ranking_to_mapping(ranking: Ranking) -> dict[str, Any]:
    """The figures of a :class:`~lmpnet.analysis.fits.Ranking` as plain values (no QQ points).

    Returns:
        ``{"best", "order" (laws, best first), "n", "criterion", "all_rejected", "table"
        (markdown), "skipped" ({law: why}), "fits": {law: {"params", "verdict", "n",
        "qq_correlation", "ks_statistic", "ks_pvalue", "ad_statistic", "ad_critical",
        "ad_case", "fit_method"}}}``. The QQ points are derived: ``analysis.qq(sample, law)``
        on the pooled sample recomputes them.
    """
    fits = {
        f.law: {"params": dict(f.params), "verdict": f.verdict,
                **{name: getattr(f, name) for name in _FIT_FIELDS}}
        for f in ranking.fits
    }  # fmt: skip
    return {
        "best": ranking.best,
        "order": list(ranking.laws),
        "n": ranking.n,
        "criterion": ranking.criterion,
        "all_rejected": ranking.all_rejected,
        "table": ranking.table(),
        "skipped": dict(ranking.skipped),
        "fits": fits,
    }


def summary_to_mapping(summary: Mapping[str, Any]) -> dict[str, Any]:
    """An ensemble summary (:func:`lmpnet.run.summarize`) with plain values only, for a store.

    Each :class:`~lmpnet.analysis.fits.Ranking` under ``rank`` becomes
    :func:`ranking_to_mapping`'s dict; the rest is kept as it is.
    """
    from lmpnet.analysis import Ranking

    def plain(value):
        if isinstance(value, Ranking):
            return ranking_to_mapping(value)
        if isinstance(value, Mapping):
            return {key: plain(item) for key, item in value.items()}
        return value

    return plain(summary)
