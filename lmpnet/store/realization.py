"""A realization read back from a store: its record, key, status and what the store noted."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from lmpnet.relaxation import Relaxed
from lmpnet.store.records import (
    _strip,
    network_from_mapping,
    record_to_mapping,
    record_to_network,
    record_to_relaxed,
    relaxed_from_mapping,
)

__all__ = ["Realization"]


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
        relax_setting: ``{"law", "engine", "ftol"}`` of the store's scene (given by
            :func:`lmpnet.run.read_realization`, which reads the scene): where :meth:`relaxed`
            finds them for a realization written before its ``relax`` stage recorded them;
            None: unknown.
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
        of ``generate`` (:func:`~lmpnet.store.records.network_from_mapping`) at the positions of
        ``relax``, with the relax stage's diagnostics; bond vectors and lengths are recomputed
        from the positions, and the tensions too when the scene stored no per-bond forces
        (springs.py at those positions, as the engine's own check computes them).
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
        relax = stages["relax"]
        if relax.get("law") is None and self.relax_setting is None:
            raise KeyError(
                f"realization {self.key!r}: its relax stage does not say which "
                "law it relaxed (read it with lmpnet.run.read_realization(store, key), which "
                "takes them from the store's scene)"
            )
        network = network_from_mapping(stages["generate"])
        return relaxed_from_mapping(relax, network, self.relax_setting)
