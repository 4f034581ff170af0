r"""Records: lmpnet's results as the ``(arrays, attrs)`` pairs a :class:`~lmpnet.store.Store` keeps.

A record is two flat mappings: ``arrays`` ``{"a/b/name": array or str}`` (datasets, ``a/b`` the
groups that hold them) and ``attrs`` ``{"a/b/name": value}`` (attributes of those groups). The
converters here turn results into records and back; they know nothing of files (the store's
layout, atomic commits and provenance are :mod:`lmpnet.store`'s)::

    arrays, attrs = relaxed_to_record(lmpnet.relax(network))
    store.write_realization("seed_00003", arrays, {**attrs, "seed": 3})
    read = store.read_realization("seed_00003")
    relaxed = record_to_relaxed(read.arrays, read.attrs)      # what read.relaxed() does

**One layout per object.** A network and a relaxed state each have one layout, a nested
mapping of names to arrays and values (:func:`network_to_mapping`, :func:`relaxed_to_mapping`),
read back by one reader (:func:`network_from_mapping`, :func:`relaxed_from_mapping`). A
realization's record (:func:`network_to_record`, :func:`relaxed_to_record`) and a scene's stages
(``generate``, ``relax``: :func:`mapping_to_record` of the stage dicts) both write it; they differ
only in how a nested setting (``params``, ``timings``, ``options``) is encoded, a JSON attribute
in the first, a group of attributes in the second, and both readers accept both. A scene's
``relax`` stage is the compact form: without the per-bond vectors and lengths (and the tensions
unless a measurement needs them), which the reader recomputes from the positions. The layouts,
names, shapes and units: ``docs/store.md``.

Lengths are in units of ``l_tri``; node ``i`` is row ``i``, edge ``b`` row ``b``. Attribute
values that HDF5 cannot hold natively (None, mappings, lists, tuples) are JSON
(:mod:`lmpnet.store.hdf5`): tuples come back as lists.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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
    "PER_BOND",
    "mapping_to_record",
    "modulus_to_record",
    "network_from_mapping",
    "network_to_mapping",
    "network_to_record",
    "ranking_to_mapping",
    "record_to_arrays",
    "record_to_mapping",
    "record_to_network",
    "record_to_relaxed",
    "relaxed_from_mapping",
    "relaxed_to_mapping",
    "relaxed_to_record",
    "stage_network",
    "summary_to_mapping",
]

LONG_TEXT = 1024
"""Strings at least this long (LAMMPS logs) are string datasets, not attributes."""

_NETWORK_ARRAYS = ("positions", "edges", "boundary", "k", "l0", "rest_length", "stiffness_disorder")
_NETWORK_ATTRS = ("kind", "params", "seed", "l_tri")
_NETWORK_ANGLES = ("angles", "bending_k", "theta0")
"""Always written (empty without bending); a record without them (before lmpnet had bending, or
a scene's generate stage before the one layout) is a network without angles."""
PER_BOND = ("bond_vectors", "bond_lengths", "bond_forces")
"""A relaxed state's per-bond arrays, ``(E, d)``, ``(E,)``, ``(E,)``: derived from the positions
(the reader recomputes those a record leaves out)."""
_RELAXED_NUMBERS = ("energy", "converged", "residual", "force_norm", "ftol", "iterations")
_RELAXED_ATTRS = ("law", "engine", *_RELAXED_NUMBERS, "evaluations", "stop_reason", "gamma")
_SETTING = ("law", "engine", "ftol")
"""What a scene's relax stage written before lmpnet 0.1 lacks: its scene says it."""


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


# -- a network ------------------------------------------------------------------------------------


def network_to_mapping(network: Network) -> dict[str, Any]:
    """The one layout of a network, as a flat dict of its fields.

    ``positions (N, d)``, ``edges (E, 2)``, ``boundary (N,)`` bool, ``k``, ``l0``,
    ``rest_length (E,)``, ``stiffness_disorder (E,)`` bool, ``cell`` ``(4,)`` (``(6,)`` in 3D)
    array, ``angles (A, 3)``, ``bending_k``, ``theta0 (A,)`` (``A = 0`` without bending),
    ``kind``, ``params`` (a dict), ``seed`` (None if unseeded), ``l_tri``; ``images (E, d)`` and
    ``tilt`` only if periodic, ``held_positions`` only if held elsewhere than at ``positions``.
    """
    out: dict[str, Any] = {name: getattr(network, name) for name in _NETWORK_ARRAYS}
    out["cell"] = np.array(network.cell, dtype=float)
    out.update({name: getattr(network, name) for name in _NETWORK_ANGLES})
    out.update({name: getattr(network, name) for name in _NETWORK_ATTRS})
    out["params"] = dict(network.params)
    if network.periodic:
        out["images"], out["tilt"] = network.images, network.tilt
    if network.held_positions is not None:
        out["held_positions"] = network.held_positions
    return out


def network_to_record(network: Network) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of :func:`network_to_mapping`: its arrays as datasets, the rest
    (``params`` as one JSON attribute) as attributes."""
    fields = network_to_mapping(network)
    arrays = {name: value for name, value in fields.items() if isinstance(value, np.ndarray)}
    return arrays, {name: value for name, value in fields.items() if name not in arrays}


def _network_fields(fields: Mapping[str, Any]) -> dict[str, Any]:
    """:class:`~lmpnet.network.Network`'s keyword arguments from :func:`network_to_mapping`'s
    layout, or from an older one (no angles, ``cell`` a list or absent, no ``seed``/``l_tri``)."""
    out = {name: _need(fields, name, "network entry") for name in (*_NETWORK_ARRAYS, "kind")}
    out["params"] = dict(_need(fields, "params", "network entry"))
    cell = fields.get("cell")
    out["cell"] = None if cell is None else tuple(float(c) for c in cell)
    out.update({name: fields[name] for name in _NETWORK_ANGLES if name in fields})  # bent
    out["seed"], out["l_tri"] = fields.get("seed"), float(fields.get("l_tri", 1.0))
    out["images"], out["tilt"] = None, 0.0  # held at its boundary
    if "images" in fields:  # periodic
        out["images"], out["tilt"] = fields["images"], float(_need(fields, "tilt", "entry"))
    out["held_positions"] = fields.get("held_positions")  # absent: held at positions
    return out


def network_from_mapping(fields: Mapping[str, Any]) -> Network:
    """The network (validated) of :func:`network_to_mapping`'s layout: a record's ``network/``
    group or a scene's ``generate`` stage, as a nested mapping (either encoding of ``params``).

    Also reads the ``generate`` stages of older stores: without the angles of an unbent
    network, ``cell`` a JSON list, and (before lmpnet 0.1) without ``seed`` and ``l_tri``.

    Raises:
        KeyError: a required entry is missing (naming it and what there is).
    """
    return Network(**_network_fields(fields))


def record_to_network(arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> Network:
    """The :class:`~lmpnet.network.Network` of :func:`network_to_record`'s record (validated)."""
    return network_from_mapping(_unflatten("", arrays, attrs))


def stage_network(stage: Mapping[str, Any]) -> Network:
    """The network of a realization's ``generate`` stage (a ``run_realization`` dict or its
    record read back): the old name of :func:`network_from_mapping`, kept working."""
    return network_from_mapping(stage)


# -- a relaxed state -------------------------------------------------------------------------------


def relaxed_to_mapping(
    relaxed: Relaxed,
    *,
    network: bool = True,
    per_bond: Sequence[str] = PER_BOND,
    extras: bool = True,
) -> dict[str, Any]:
    """The one layout of a relaxed (or sheared) state, as a nested dict of its fields.

    ``positions (N, d)``, the per-bond arrays named in ``per_bond`` (of :data:`PER_BOND`),
    ``law``, ``engine``, ``energy``, ``converged``, ``residual``, ``force_norm``, ``ftol``,
    ``iterations``, ``evaluations``, ``stop_reason``, ``gamma``, ``error_bound`` (derived, not
    read back), ``timings`` and ``options`` (dicts), ``log`` (if any); with ``extras``: the
    engine's ``extras`` (LAMMPS: ``force_vectors (E, 2)``, ``lammps/pressure (2, 2)``,
    ``lammps/box``) and ``simulated`` (``c2``, ``c4``, ``lt (E,)``, ``law``; binned stiffness
    only), when there are any.

    Args:
        relaxed: the state.
        network: include its network (:func:`network_to_mapping`) under ``network``; leave it
            out for stages that share the realization's network (a periodic state then keeps
            its cell's tilt as ``network_tilt``).
        per_bond: which per-bond arrays to keep (a scene's ``relax`` stage keeps at most the
            tensions).
        extras: include ``extras`` and ``simulated``.
    """
    out: dict[str, Any] = {"positions": relaxed.positions}
    out.update({name: getattr(relaxed, name) for name in per_bond})
    out.update({name: getattr(relaxed, name) for name in _RELAXED_ATTRS})
    out.update(timings=dict(relaxed.timings), options=dict(relaxed.options))
    out["error_bound"] = relaxed.error_bound  # derived (one sparse eigenvalue): for readers
    if relaxed.log is not None:
        out["log"] = relaxed.log
    if extras and relaxed.extras:
        out["extras"] = relaxed.extras
    if extras and relaxed.simulated is not None:
        simulated = relaxed.simulated
        out["simulated"] = {
            "law": simulated.law,
            **{name: getattr(simulated, name) for name in ("c2", "c4", "lt")},
        }
    if network:
        out["network"] = network_to_mapping(relaxed.network)
    elif relaxed.network.periodic:  # a sheared periodic state's cell is tilted: keep the tilt
        out["network_tilt"] = relaxed.network.tilt
    return out


def relaxed_to_record(
    relaxed: Relaxed, *, network: bool = True
) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of :func:`relaxed_to_mapping` (every field): the arrays and the log
    as datasets, ``extras/`` and ``simulated/`` as groups, ``network/`` as
    :func:`network_to_record`, the rest (``timings``, ``options`` as JSON) as attributes.

    Args:
        relaxed: a relaxed or sheared state.
        network: include the network under ``network/`` (leave it out for stages that share
            the realization's network).
    """
    fields = relaxed_to_mapping(relaxed, network=network)
    fields.pop("network", None)  # written as network_to_record's record below
    arrays = {name: fields.pop(name) for name in ("positions", *PER_BOND, "log") if name in fields}
    attrs: dict[str, Any] = {}
    for group in ("extras", "simulated"):
        if group in fields:
            _flatten(group, fields.pop(group), arrays, attrs)
    attrs.update(fields)
    if network:
        net_arrays, net_attrs = network_to_record(relaxed.network)
        arrays.update(_prefixed("network", net_arrays))
        attrs.update(_prefixed("network", net_attrs))
    return arrays, attrs


def _relaxed_fields(fields: Mapping[str, Any], setting: Mapping[str, Any] | None) -> dict:
    """:class:`~lmpnet.relaxation.Relaxed`'s keyword arguments but the network and the per-bond
    arrays, from :func:`relaxed_to_mapping`'s layout; ``setting`` (``{"law", "engine", "ftol"}``)
    stands in for those a relax stage written before lmpnet 0.1 lacks."""
    if fields.get("law") is None and setting is not None:
        fields = {**fields, **{name: setting[name] for name in _SETTING}}
    out = {name: _need(fields, name, "entry") for name in ("positions", *_RELAXED_ATTRS[:-1])}
    out["gamma"] = fields.get("gamma", 0.0)
    out["timings"], out["options"] = fields.get("timings", {}), fields.get("options", {})
    out["log"] = fields.get("log")
    out["extras"] = dict(fields.get("extras", {}))
    return out


def record_to_arrays(
    arrays: Mapping[str, Any], attrs: Mapping[str, Any], network: Network | None = None
) -> dict[str, Any]:
    """The fields of the :class:`~lmpnet.relaxation.Relaxed` in a full record, as plain values.

    ``network`` is the network's fields as a dict (from ``network/``), or ``network`` if given;
    ``simulated`` is None or ``{"law", "c2", "c4", "lt"}``; ``extras`` is nested dicts.
    """
    fields = _unflatten("", arrays, attrs)
    out = _relaxed_fields(fields, None)
    out.update({name: _need(fields, name, "array") for name in PER_BOND})
    out["simulated"] = fields.get("simulated") or None
    out["network"] = network if network is not None else _network_fields(fields.get("network", {}))
    return out


def relaxed_from_mapping(
    fields: Mapping[str, Any],
    network: Network | None = None,
    setting: Mapping[str, Any] | None = None,
) -> Relaxed:
    """The :class:`~lmpnet.relaxation.Relaxed` of :func:`relaxed_to_mapping`'s layout.

    Per-bond arrays the mapping leaves out are recomputed at its positions (springs.py, as the
    engine's own check computes them): vectors, lengths, and tensions ``de/dl``.

    Args:
        fields: the nested mapping (a record's, a stage group's, or a scene's ``relax`` stage).
        network: the network, for a state stored without its own ``network``.
        setting: ``{"law", "engine", "ftol"}`` for a scene's relax stage that does not record
            them (written before lmpnet 0.1): its scene's.

    Raises:
        KeyError: a required entry is missing (naming it).
    """
    out = _relaxed_fields(fields, setting)
    net = (
        network if network is not None else network_from_mapping(_need(fields, "network", "group"))
    )
    if "network_tilt" in fields:
        net = net.replace(tilt=float(fields["network_tilt"]))
    springs = Springs.of(net, out["law"]) if any(n not in fields for n in PER_BOND) else None
    x = np.asarray(out["positions"], dtype=float)
    vectors = fields["bond_vectors"] if "bond_vectors" in fields else springs.bond_vectors(x)
    lengths = (
        fields["bond_lengths"] if "bond_lengths" in fields else np.linalg.norm(vectors, axis=1)
    )
    forces = fields["bond_forces"] if "bond_forces" in fields else springs.bond_tension(lengths)
    simulated = fields.get("simulated") or None
    if simulated is not None:
        simulated = Springs(
            edges=net.edges,
            n_nodes=net.n_nodes,
            bending=Bending.of(net),
            shift=net.shifts,
            **simulated,
        )
    return Relaxed(
        **out,
        network=net,
        bond_vectors=vectors,
        bond_lengths=lengths,
        bond_forces=forces,
        simulated=simulated,
    )


def record_to_relaxed(
    arrays: Mapping[str, Any], attrs: Mapping[str, Any], network: Network | None = None
) -> Relaxed:
    """The :class:`~lmpnet.relaxation.Relaxed` of :func:`relaxed_to_record`'s record.

    Args:
        arrays, attrs: the record (e.g. a :class:`~lmpnet.store.Realization`'s, or one of its
            groups).
        network: the network, for a record written with ``network=False``.
    """
    return relaxed_from_mapping(_unflatten("", arrays, attrs), network)


# -- a shear modulus, a nested mapping, an ensemble summary ---------------------------------------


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


_FIT_FIELDS = (
    "n",
    "qq_correlation",
    "ks_statistic",
    "ks_pvalue",
    "ad_statistic",
    "ad_critical",
    "ad_case",
    "fit_method",
)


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
        f.law: {
            "params": dict(f.params),
            "verdict": f.verdict,
            **{name: getattr(f, name) for name in _FIT_FIELDS},
        }
        for f in ranking.fits
    }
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
