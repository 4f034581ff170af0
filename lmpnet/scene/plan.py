"""The plan of a scene: the stages its measurements need, and one realization run through them.

Every stage is declared once: the core ones here (``generate``, ``relax``; the ensemble stages
``pool``, ``rank``, ``figures``), each measurement's own in its
:class:`~lmpnet.scene.measures.Measure`. :data:`STAGES` lists them in the order they run.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from lmpnet import cache
from lmpnet.checks import Check
from lmpnet.errors import ConvergenceError
from lmpnet.relaxation import relax, sessions
from lmpnet.scene.core import Scene, build_network
from lmpnet.scene.measures import MEASURES
from lmpnet.scene.schema import LAMMPS_FIELDS
from lmpnet.store.records import network_to_mapping, relaxed_to_mapping

__all__ = ["STAGES", "Plan", "plan", "run_realization"]


def _generate(scene, plan_, seed, state):
    net = state["network"] = build_network(scene, seed)
    return {**network_to_mapping(net), "n_nodes": net.n_nodes, "n_edges": net.n_edges,
            "area": net.area}  # fmt: skip


def _relax(scene, plan_, seed, state):
    law, engine = scene.law.name, scene.engine.name
    # Through the opt-in cache (lmpnet.cache) only when no later stage uses the engine's session.
    run = cache.relaxed if _reads_relaxed_state_only(plan_) else relax
    r = state["relaxed"] = run(state["network"], law, engine, **plan_.relax_options)
    per_bond = ("bond_forces",) if plan_.needs_per_bond_output else ()
    return relaxed_to_mapping(r, network=False, per_bond=per_bond, extras=False)


def _reads_relaxed_state_only(plan_) -> bool:
    """Whether every measure of ``plan_`` reads the relaxed state only (no shear, failure or
    rigidity stage, which goes on in the relaxation's LAMMPS session)."""
    stages = set(plan_.realization_stages)
    return all(m.effect is None for m in MEASURES.values() if stages & set(m.run))


_CORE = {"generate": ("build the seed's network (build_network); always", _generate),
         "relax": ("lmpnet.relax with [law] and [engine], boundary held; for every measure but "
                   "degrees", _relax)}  # fmt: skip
_RUN = {**{name: run for name, (_, run) in _CORE.items()},
        **{name: run for m in MEASURES.values() for name, (_, run) in m.run.items()}}  # fmt: skip

# fmt: off
STAGES: Mapping[str, tuple[str, str]] = MappingProxyType({
    **{name: ("realization", doc) for name, (doc, _) in _CORE.items()},
    **{name: ("realization", doc) for m in MEASURES.values() for name, (doc, _) in m.run.items()},
    "pool": ("ensemble", "each sample concatenated over the realizations; modulus mean, std"),
    "rank": ("ensemble", "analysis.rank of each pooled length, stretch and pore sample"),
    **{name: ("ensemble", doc) for m in MEASURES.values() for name, (doc, _) in m.summary.items()},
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
        needs_shear: a sheared stage runs (a measurement whose effect is ``shear``).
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
    wanted, per_bond, shear = {"generate"}, False, False
    for name in scene.measure.quantities:
        wanted.update(MEASURES[name].stages, MEASURES[name].ensemble)
        per_bond |= MEASURES[name].per_bond
        shear |= MEASURES[name].effect == "shear"
    if not scene.measure.rank:
        wanted.discard("rank")
    stages = tuple(s for s in STAGES if s in wanted)
    opts = scene.engine.lammps
    options = {"ftol": scene.engine.ftol, "strict": scene.engine.strict, **scene.engine.options}
    if scene.engine.start != "positions":
        options["start"] = scene.engine.start
    if opts is not None and "per_bond" in LAMMPS_FIELDS:
        options["per_bond"] = per_bond  # the engine leaves per-bond output out when it can
    table = opts is not None and opts.style_for(scene.law.name) == "table"
    return Plan(
        stages=stages,
        needs_relaxation="relax" in stages,
        needs_shear=shear,
        needs_tables=table and "relax" in stages,
        needs_per_bond_output=per_bond,
        relax_options=options,
    )


_plan_of = plan  # run_realization's argument is called plan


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
    with sessions(scene.engine.name):  # one LAMMPS instance for the realization's network
        for stage in plan_.realization_stages:
            t = time.perf_counter()
            try:
                out[stage] = _RUN[stage](scene, plan_, seed, state)
            except ConvergenceError as error:
                raise ConvergenceError(f"seed {seed}, stage {stage}: {error}",
                                       error.result) from error  # fmt: skip
            out["timings"][stage] = time.perf_counter() - t
            out["stages_run"] += (stage,)
    return out
