"""The measurements a scene can ask for (``measure.quantities``): one declaration each.

A :class:`Measure` says everything about one measurement, so adding one is one entry of
:data:`MEASURES` here (and the analysis function it calls): the stages it needs and the
realization stages it brings (their functions), the physical effect it switches on, the settings
it cannot go with, how its results pool over the realizations (``pool``), its lines in the
summary, the scalar that stands for it in a sweep, its note in a deck and its figures. The
schema (:mod:`lmpnet.scene.schema`), the plan (:mod:`lmpnet.scene.plan`), the summary
(:mod:`lmpnet.run.summary`), the decks and the figures (:mod:`lmpnet.run.figures`) read it.

The order of the declarations is the order their stages run in.

A stage function is ``stage(scene, plan, seed, state) -> dict``: ``state`` holds what the
stages before it left (``network``, ``relaxed``, ``shear_modulus``), the dict is what the
realization keeps of it. A figure's ``draw(ax, d) -> bool`` draws on ``ax`` from ``d``, a
:class:`lmpnet.run.figures.Drawing` (the realizations read back, their networks, relaxed
positions and pooled lengths, the scene), and says whether it drew anything.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from lmpnet import analysis, plot, rigidity
from lmpnet import statistics as stats
from lmpnet.analysis.affinity import nonaffinity, nonaffinity_bound
from lmpnet.errors import ParameterError
from lmpnet.failure import load_to_failure
from lmpnet.relaxation import Relaxed
from lmpnet.shear import shear, shear_modulus, stress_strain

__all__ = ["MEASURES", "SHEARS", "Figure", "Measure", "record", "relaxed_of"]

StageFunction = Callable[[Any, Any, int, dict], dict]


@dataclass(frozen=True)
class Figure:
    """One PNG: its file name, ``draw(ax, d) -> bool`` and the figure's size in inches."""

    filename: str
    draw: Callable[[Any, Any], bool]
    size: tuple[float, float] = (6.4, 4.8)


@dataclass(frozen=True)
class Measure:
    """One measurement, declared once.

    Attributes:
        stages: the realization stages it needs, its own and others' (``relax``).
        ensemble: the ensemble stages it needs (``pool``, ``rank``, its own).
        per_bond: it reads the engine's per-bond forces (stresses).
        doc: one line for ``lmpnet scenes`` and the docs.
        run: its own realization stages, ``{name: (what it does, function)}``.
        summary: its own ensemble stages, ``{name: (what it does, fn(scene, results))}``; the
            result goes to the summary under the stage's name.
        effect: the physical effect it switches on (:attr:`lmpnet.scene.Scene.effects`).
        not_with: ``{setting: why}`` of the settings it cannot go with
            (``network.dim = 3``, ``network.periodic = true``, ``bending.kb > 0``).
        pool: ``fn(scene, results) -> dict``, its entry of the summary's ``pool``; None: none.
        lines: ``fn(summary, over) -> lines`` of the run report (``over``: ``over 10 seeds``).
        headline: ``(path of realization_scalars, label)`` that stands for it in a sweep.
        deck: the line of a LAMMPS deck's ``PROTOCOL.txt`` about it (``lmpnet deck``); None: a
            measure of the dumps; :data:`SHEARS`: the deck runs its shears.
        figures: its PNGs; a name alone is a figure another measurement declares.
    """

    stages: tuple[str, ...]
    ensemble: tuple[str, ...]
    per_bond: bool
    doc: str
    run: Mapping[str, tuple[str, StageFunction]] = field(default_factory=dict)
    summary: Mapping[str, tuple[str, Callable]] = field(default_factory=dict)
    effect: str | None = None
    not_with: Mapping[str, str] = field(default_factory=dict)
    pool: Callable[[Any, Sequence[Mapping]], dict] | None = None
    lines: Callable[[Mapping, str], list[str]] | None = None
    headline: tuple[str, str] | None = None
    deck: str | None = None
    figures: tuple[Figure | str, ...] = ()


# -- shared by the stages -----------------------------------------------------------------------


def relaxed_of(state: dict, stage: str) -> Relaxed:
    """The relaxed state a stage starts from; ParameterError if ``relax`` did not run."""
    if "relaxed" not in state:  # a hand-made plan without relax
        raise ParameterError(f"stage {stage!r} needs the stage 'relax' before it")
    return state["relaxed"]


def record(r: Relaxed) -> dict[str, Any]:
    """The diagnostics of one relaxation a realization keeps."""
    return {"converged": r.converged, "force_norm": r.force_norm, "residual": r.residual,
            "error_bound": r.error_bound, "energy": r.energy,
            "iterations": r.iterations}  # fmt: skip


def _std(values: np.ndarray) -> float:
    return float(values.std(ddof=1)) if len(values) > 1 else math.nan


def _per_seed(results: Sequence[Mapping], stage: str, key: str) -> np.ndarray:
    return np.array([r[stage][key] for r in results])


# -- the modulus and the stress-strain curve ----------------------------------------------------


def _shear_modulus(scene, plan, seed, state):
    m = state["shear_modulus"] = shear_modulus(
        relaxed_of(state, "shear_modulus"), gamma=scene.shear.gamma,
        average=scene.shear.average, **plan.relax_options,
    )  # fmt: skip
    return {"mu": m.mu, "mu0": m.mu0, "ratio": m.ratio, "gamma": m.gamma,
            "stress_plus": m.stress_plus, "stress_minus": m.stress_minus,
            "error_bound": m.error_bound, "sheared": [record(s) for s in m.sheared],
            "verdict": m.verdict.verdict, "verdict_reason": m.verdict.reason}  # fmt: skip


def _pool_modulus(scene, results):
    mu, ratio = _per_seed(results, "shear_modulus", "mu"), _per_seed(results, "shear_modulus",
                                                                     "ratio")  # fmt: skip
    out = {"mu": mu, "ratio": ratio, "mean": float(mu.mean()), "std": _std(mu)}
    if "verdict" in results[0]["shear_modulus"]:
        out["floppy"] = _per_seed(results, "shear_modulus", "verdict") == "floppy"
    return out


def _modulus_lines(summary, over):
    modulus = summary["pool"]["modulus"]
    lines = [f"  modulus mu = {modulus['mean']:.6g} +- {modulus['std']:.3g} (std), "
             f"mu/mu0 = {np.mean(modulus['ratio']):.6g} ({over})"]  # fmt: skip
    if np.any(modulus.get("floppy", False)):
        lines.append(f"  {int(np.sum(modulus['floppy']))} of {len(modulus['floppy'])} "
                     "realizations FLOPPY: their mu is the held boundary's, not a bulk modulus "
                     "(lmpnet.rigidity)")  # fmt: skip
    return lines


def _draw_modulus(ax, d):
    plot.per_seed(ax, d.seeds, [r["shear_modulus"]["ratio"] for r in d.results],
                  "shear modulus mu / mu0")  # fmt: skip
    return True


def _stress_strain(scene, plan, seed, state):
    c = stress_strain(relaxed_of(state, "stress_strain"), scene.shear.gammas,
                      average=scene.shear.average, **plan.relax_options)  # fmt: skip
    return {"gammas": c.gammas, "stresses": c.stresses, "shear_stress": c.shear_stress,
            "energies": c.energies,
            "converged": np.array([s.converged for s in c.states])}  # fmt: skip


def _pool_stress_strain(scene, results):
    return {"gammas": scene.shear.gammas,
            "shear_stress": np.stack([r["stress_strain"]["shear_stress"] for r in results])}


def _draw_stress_strain(ax, d):
    plot.stress_strain(ax, [r["stress_strain"]["gammas"] for r in d.results],
                       [r["stress_strain"]["shear_stress"] for r in d.results],
                       [f"seed {r['seed']}" for r in d.results])  # fmt: skip
    return True


# -- the non-affinity of the shear response -----------------------------------------------------


def _nonaffinity(scene, plan, seed, state):
    modulus = state.get("shear_modulus")
    if modulus is not None:  # the modulus's +gamma state, already relaxed
        relaxed, sheared = modulus.relaxed, modulus.sheared[0]
    else:
        relaxed = relaxed_of(state, "nonaffinity")
        sheared = shear(relaxed, scene.shear.gamma, **plan.relax_options)
    return {"value": nonaffinity(relaxed, sheared), "gamma": sheared.gamma - relaxed.gamma,
            "error_bound": nonaffinity_bound(relaxed, sheared)}  # fmt: skip


def _pool_nonaffinity(scene, results):
    value = _per_seed(results, "nonaffinity", "value").astype(float)
    return {"value": value, "mean": float(value.mean()), "std": _std(value)}


def _nonaffinity_lines(summary, over):
    entry = summary["pool"]["nonaffinity"]
    return [f"  non-affinity Gamma = {entry['mean']:.6g} +- {entry['std']:.3g} (std; "
            f"<|u - u_affine|^2> / (gamma^2 l_tri^2) over interior nodes, {over})"]


def _draw_nonaffinity(ax, d):
    plot.per_seed(ax, d.seeds, [r["nonaffinity"]["value"] for r in d.results],
                  "non-affinity Gamma")  # fmt: skip
    return True


# -- samples: lengths, stretches, pores, degrees ------------------------------------------------


def _sample(stage: str, measure, initial: bool) -> StageFunction:
    def run(scene, plan, seed, state):
        out = {"relaxed": measure(relaxed_of(state, stage))}
        if initial and scene.measure.initial:
            out["initial"] = measure(state["network"])
        return out

    return run


def _pooled(name: str):
    def pool(scene, results):
        return {key: np.concatenate([r[name][key] for r in results])
                for key in results[0][name] if key != "histogram"}  # fmt: skip

    return pool


def _degrees(scene, plan, seed, state):
    d = analysis.degrees(state["network"])
    return {"degrees": d, "histogram": analysis.degree_histogram(d)}


def _rankable(sample: np.ndarray) -> bool:
    return sample.size >= analysis.MIN_SAMPLE and analysis.spread_problem(sample) is None


def _draw_lengths(ax, d):
    plot.histogram(ax, d.lengths, xlabel="bond length / l_tri")
    return True


def _draw_qq_lengths(ax, d):
    if not (d.relaxed and _rankable(d.lengths["relaxed"])):
        return False
    plot.law_panel(ax, d.lengths["relaxed"], unit=" / l_tri", title=d.title + ": relaxed lengths")
    return True


def _draw_stretches(ax, d):
    if not (d.relaxed and all(np.all(n.l0 > 0) for n in d.networks)):
        return False
    held = np.concatenate([n.boundary[n.edges].all(axis=1) for n in d.networks])
    stretch = np.concatenate([analysis.stretches(n, x) for n, x in d.pairs])
    plot.stretch_distribution(ax, stretch, held)
    return True


def _draw_pores(ax, d):
    plot.pore_distribution(ax, d.samples("pores"))
    return True


def _draw_qq_pores(ax, d):
    pores = d.samples("pores")
    if "relaxed" not in pores or not _rankable(pores["relaxed"]):
        return False
    plot.law_panel(ax, pores["relaxed"], log=True, unit=" / A0",
                   title=d.title + ": relaxed pore areas")  # fmt: skip
    return True


def _draw_degrees(ax, d):
    plot.degree_distribution(ax, np.concatenate([analysis.degrees(n) for n in d.networks]))
    return True


# -- rigidity, failure, the appendix statistics -------------------------------------------------


def _rigidity(scene, plan, seed, state):
    network = state["network"]
    at_rest = bool(np.all(network.rest_length == network.l0))
    return rigidity.rigidity(network, modulus=at_rest).record()


def _pool_rigidity(scene, results):
    return {key: _per_seed(results, "rigidity", key)
            for key in results[0]["rigidity"] if key != "summary"}  # fmt: skip


def _rigidity_lines(summary, over):
    rigid = summary["pool"]["rigidity"]
    return [f"  rigidity: z = {rigid['mean_degree'].mean():.4f}, floppy modes "
            f"{rigid['floppy_modes'].mean():.1f}, {int(rigid['rigid'].sum())} of "
            f"{len(rigid['rigid'])} rigid, spanning rigid cluster in "
            f"{int(rigid['spans'].sum())} ({over})"]  # fmt: skip


def _failure(scene, plan, seed, state):
    f = scene.failure
    return load_to_failure(relaxed_of(state, "failure"), f.threshold, step=f.step,
                           max_strain=f.max_strain, mode=f.mode, until=f.until,
                           **plan.relax_options).record()  # fmt: skip


def _pool_failure(scene, results):
    """Curves padded with NaN to the longest, per-run scalars."""
    runs = [r["failure"] for r in results]
    longest = max(runs, key=lambda r: len(r["strains"]))["strains"]
    curves = np.full((len(runs), len(longest)), np.nan)
    for row, r in zip(curves, runs, strict=True):
        row[: len(r["curve"])] = r["curve"]
    lost = np.array([r["rigidity_lost_at"] for r in runs], dtype=float)
    done = lost[np.isfinite(lost)]
    return {"strains": np.asarray(longest), "curve": curves, "rigidity_lost_at": lost,
            "n_broken": np.array([len(r["broken"]) for r in runs]),
            "lost_mean": float(done.mean()) if len(done) else math.nan,
            "lost_std": _std(done)}  # fmt: skip


def _failure_lines(summary, over):
    failure = summary["pool"]["failure"]
    lost = failure["rigidity_lost_at"]
    return [f"  failure: rigidity lost at strain {failure['lost_mean']:.4g} +- "
            f"{failure['lost_std']:.2g} (std; {int(np.isfinite(lost).sum())} of "
            f"{len(lost)} realizations), {np.mean(failure['n_broken']):.1f} springs "
            f"broken on average ({over})"]  # fmt: skip


def _draw_failure(ax, d):
    plot.failure(ax, [r["failure"] for r in d.results], [f"seed {r['seed']}" for r in d.results],
                 mode=d.scene.failure.mode)  # fmt: skip
    return True


def _statistics(scene, plan, seed, state):
    return stats.network_statistics(state["network"], relaxed_of(state, "statistics"))


def _statistics_table(scene, results):
    row = stats.aggregate([r["statistics"] for r in results])
    label = scene.network.kind + (f" ({scene.name})" if scene.name else "")
    return {"row": row, "table": stats.statistics_table({label: row})}


def _statistics_lines(summary, over):
    return ["", f"statistics {over}:", summary["statistics_table"]["table"]]


_FROM_DUMPS = None  # a measure of the dumps: lmpnet.analysis.read_lammps reads them
SHEARS = "shears"
"""A :attr:`Measure.deck` that says: the deck runs its shears (lmpnet.run.decks writes them)."""
_RANKED = ("pool", "rank")
_NO_PORES_3D = "pores are faces of a planar drawing: 2D only"

# fmt: off
MEASURES: Mapping[str, Measure] = MappingProxyType({
    "modulus": Measure(
        ("relax", "shear_modulus"), ("pool",), True,
        "shear modulus: stresses from the per-bond forces",
        run={"shear_modulus": ("from the relaxed state shear by +gamma and by -gamma, relax "
                               "both, central difference (lmpnet.shear.shear_modulus)",
                               _shear_modulus)},
        effect="shear", pool=_pool_modulus, lines=_modulus_lines,
        headline=("shear_modulus.ratio", "mu/mu0"), deck=SHEARS,
        figures=(Figure("modulus.png", _draw_modulus),)),
    "stress_strain": Measure(
        ("relax", "stress_strain"), ("pool",), True,
        "stress-strain curve: stresses from the per-bond forces",
        run={"stress_strain": ("shear through shear.gammas by continuation "
                               "(lmpnet.shear.stress_strain)", _stress_strain)},
        effect="shear", pool=_pool_stress_strain, deck=SHEARS,
        figures=(Figure("stress_strain.png", _draw_stress_strain),)),
    "lengths": Measure(
        ("relax", "lengths"), _RANKED, False, "bond lengths l1 / l_tri (positions only)",
        run={"lengths": ("analysis.bond_lengths, relaxed (and initial)",
                         _sample("lengths", analysis.bond_lengths, initial=True))},
        pool=_pooled("lengths"), headline=("lengths.relaxed.mean", "<l1>"), deck=_FROM_DUMPS,
        figures=(Figure("lengths.png", _draw_lengths),
                 Figure("qq_lengths.png", _draw_qq_lengths, (6.4, 6.4)))),
    "stretches": Measure(
        ("relax", "stretches"), _RANKED, False, "stretches l1 / l0 (positions only)",
        run={"stretches": ("analysis.stretches, relaxed",  # initially all 1
                           _sample("stretches", analysis.stretches, initial=False))},
        pool=_pooled("stretches"), headline=("stretches.relaxed.mean", "<l1/l0>"),
        deck=_FROM_DUMPS, figures=(Figure("stretches.png", _draw_stretches),)),
    "pores": Measure(
        ("relax", "pores"), _RANKED, False, "pore areas over A0 (positions only)",
        run={"pores": ("analysis.pore_areas, relaxed (and initial)",
                       _sample("pores", analysis.pore_areas, initial=True))},
        not_with={"network.dim = 3": _NO_PORES_3D,
                  "network.periodic = true": "pores are faces of a planar drawing, not of a "
                                             "torus"},
        pool=_pooled("pores"), headline=("pores.relaxed.mean", "<pore area>"), deck=_FROM_DUMPS,
        figures=(Figure("pores.png", _draw_pores),
                 Figure("qq_pores.png", _draw_qq_pores, (6.4, 6.4)))),
    "degrees": Measure(
        ("degrees",), ("pool",), False, "node degrees: topology, no relaxation",
        run={"degrees": ("analysis.degrees of the network (topology only)", _degrees)},
        pool=_pooled("degrees"), headline=("degrees.degrees.mean", "<z>"), deck=_FROM_DUMPS,
        figures=(Figure("degrees.png", _draw_degrees),)),
    "rigidity": Measure(
        ("rigidity",), ("pool",), False,
        "rigidity of the initial network: Maxwell count, pebble game, rigid clusters; the "
        "linear modulus when its springs are at rest",
        run={"rigidity": ("lmpnet.rigidity.rigidity of the initial network (the linear "
                          "modulus only if every spring is at rest there)", _rigidity)},
        effect="rigidity",
        not_with={"network.dim = 3": "the pebble game and the count are 2D only",
                  "network.periodic = true": "the count needs a held boundary",
                  "bending.kb > 0": "the count is for central forces only"},
        pool=_pool_rigidity, lines=_rigidity_lines, headline=("rigidity.mean_degree", "z"),
        deck="NOT in the deck: rigidity (the pebble game and the linear modulus are "
             "numpy/scipy, lmpnet.rigidity), no LAMMPS"),
    "failure": Measure(
        ("relax", "failure"), ("pool",), False,
        "loading to failure: stress-strain, broken springs, rigidity loss",
        run={"failure": ("from the relaxed state load in [failure] steps, breaking springs "
                         "past the threshold (lmpnet.failure.load_to_failure)", _failure)},
        effect="failure",
        not_with={"network.periodic = true": "a periodic cell has no held faces to lose",
                  "bending.kb > 0": "broken springs leave arms whose angle forces diverge"},
        pool=_pool_failure, lines=_failure_lines,
        headline=("failure.rigidity_lost_at", "rigidity lost at"),
        deck="NOT in the deck: failure (breaking springs between relaxations is "
             "lmpnet's loop, lmpnet.failure.load_to_failure): run it with lmpnet run",
        figures=(Figure("failure.png", _draw_failure),)),
    "nonaffinity": Measure(
        ("relax", "nonaffinity"), ("pool",), False,
        "non-affinity Gamma = <|u - u_affine|^2> / (gamma^2 l_tri^2) of the shear response",
        run={"nonaffinity": ("Gamma of the state sheared by +shear.gamma (the modulus's, or "
                             "sheared here) against the affine image of the relaxed state "
                             "(lmpnet.analysis.affinity.nonaffinity)", _nonaffinity)},
        effect="shear", pool=_pool_nonaffinity, lines=_nonaffinity_lines,
        headline=("nonaffinity.value", "Gamma"),
        deck="NOT in the deck: nonaffinity (lmpnet.analysis.affinity.nonaffinity of the "
             "relaxed and the +gamma sheared dumps): run it with lmpnet run",
        figures=(Figure("nonaffinity.png", _draw_nonaffinity),)),
    "statistics": Measure(
        ("relax", "statistics"), ("statistics_table",), False,
        "the appendix statistics (one column is relaxed / initial length)",
        run={"statistics": ("statistics.network_statistics(network, relaxed)", _statistics)},
        summary={"statistics_table": ("mean and std over realizations, as a markdown table",
                                      _statistics_table)},
        lines=_statistics_lines, headline=("statistics.mean_relaxed_over_initial", "<l1>/<l0>"),
        deck=_FROM_DUMPS, figures=("lengths.png", "degrees.png")),  # as distributions
    "figures": Measure((), ("figures",), False, "figures of the other measurements"),
})
# fmt: on
"""The measurements a scene can ask for, in the order their stages run."""
