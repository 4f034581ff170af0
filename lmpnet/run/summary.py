"""The ensemble stages of a scene, on its realizations read back, and their lines in a report.

:func:`summarize` pools each measurement (its :attr:`~lmpnet.scene.measures.Measure.pool`),
ranks the pooled samples of the ranked ones (``rank``) and runs the measurements' own ensemble
stages (:attr:`~lmpnet.scene.measures.Measure.summary`); :func:`summarize_sweep` does it per
point of a sweep. :func:`summary_lines` are the report's lines of a summary.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lmpnet import analysis
from lmpnet.errors import ParameterError
from lmpnet.run.realization import Task, aggregate_scalars, point_key, read_results
from lmpnet.scene import MEASURES, Plan, Scene, plan
from lmpnet.store import Store

__all__ = ["HEADLINE", "summarize", "summarize_sweep", "summary_lines", "sweep_lines"]

_plan_of = plan  # summarize's argument is called plan

HEADLINE = {name: m.headline for name, m in MEASURES.items() if m.headline}
"""The scalar that stands for each measurement in a sweep's one-line summary and figure:
``measure -> (path of realization_scalars, label)`` (:attr:`Measure.headline
<lmpnet.scene.measures.Measure.headline>`)."""


def _collapsed_split(scene: Scene, x: np.ndarray) -> tuple[np.ndarray, dict[str, Any] | None]:
    """``x`` without its collapsed values (``measure.collapsed = "exclude"``) and what was left
    out, or ``x`` itself and None (``"keep"``)."""
    if scene.measure.collapsed == "keep":
        return x, None
    tol = scene.measure.collapsed_tolerance
    keep = x > tol
    return x[keep], {"count": int((~keep).sum()), "tolerance": tol, "of": int(x.size)}


def _rank(scene: Scene, pool: Mapping[str, Any]) -> dict[str, Any]:
    """The ``rank`` stage: ``rank``, and ``unranked`` and ``excluded`` when there are any."""
    samples, excluded = {}, {}
    for m in (name for name, measure in MEASURES.items() if "rank" in measure.ensemble):
        for key, x in pool.get(m, {}).items():
            samples.setdefault(m, {})[key], left_out = _collapsed_split(scene, x)
            if left_out is not None:
                excluded.setdefault(m, {})[key] = left_out
    constant = {m: {key: why for key, x in pooled.items()
                    if (why := analysis.spread_problem(x, f"{m} ({key})"))}
                for m, pooled in samples.items()}  # fmt: skip
    out: dict[str, Any] = {"rank": {m: {key: analysis.rank(x) for key, x in pooled.items()
                                        if key not in constant[m]}
                                    for m, pooled in samples.items()}}  # fmt: skip
    if any(constant.values()):  # e.g. class I's relaxed lengths: the regular lattice
        out["unranked"] = {m: why for m, why in constant.items() if why}
    if excluded:
        out["excluded"] = excluded
    return out


def summarize(
    scene: Scene, plan: Plan | None, results: Sequence[Mapping], failed: Sequence[int] = ()
) -> dict[str, Any]:
    """Run the ensemble stages of ``plan`` but ``figures`` on :func:`run_realization` results.

    ``results`` may also be realizations read back from a store (:func:`read_results`).

    Returns:
        ``{"stages_run", "pool", "rank", "statistics_table"}`` for the stages in the plan:
        ``pool[measure]`` each measurement's pool (:attr:`Measure.pool
        <lmpnet.scene.measures.Measure.pool>`): the concatenated samples (``relaxed``,
        ``initial``, ``degrees``) of lengths, stretches, pores, degrees; ``pool["modulus"]``
        (``mu``, ``ratio`` per realization, ``mean``, ``std``, ``floppy`` per realization);
        ``pool["rigidity"]`` (each number of :meth:`lmpnet.rigidity.Rigidity.record` per
        realization); ``pool["stress_strain"]`` (``gammas``, ``shear_stress`` one row per
        realization); ``pool["failure"]`` (``strains``, ``curve`` one row per realization, NaN
        past its end, ``rigidity_lost_at`` and ``n_broken`` per realization, ``lost_mean``,
        ``lost_std`` over those that lost rigidity); ``rank[measure][sample]`` a
        :class:`~lmpnet.analysis.Ranking`, and ``unranked[measure][sample]`` why a sample that
        is constant was not ranked (:func:`lmpnet.analysis.spread_problem`);
        ``statistics_table`` the ensemble ``row`` (:func:`lmpnet.statistics.aggregate`) and its
        markdown ``table``. Standard deviations have ``ddof = 1`` (NaN for one realization).
        ``seeds`` the seeds summarized, ``failed_seeds`` those of ``failed`` (the seeds that
        failed, left out of every aggregate). With ``measure.collapsed = "exclude"`` (the
        default) the rankings leave out the values at or below
        ``measure.collapsed_tolerance``, and ``excluded[measure][sample]`` says how many
        (``count``, ``tolerance``, ``of``); the pools keep every value.
    """
    plan_ = _plan_of(scene) if plan is None else plan
    if not results:
        raise ParameterError("results is empty: an ensemble needs at least one realization")
    out: dict[str, Any] = {}
    stages = plan_.ensemble_stages
    if "pool" in stages:
        out["pool"] = {name: m.pool(scene, results) for name, m in MEASURES.items()
                       if m.pool is not None and set(m.run) <= set(results[0])}  # fmt: skip
    if "rank" in stages:
        out.update(_rank(scene, out["pool"]))
    for m in MEASURES.values():
        for stage, (_, function) in m.summary.items():
            if stage in stages:
                out[stage] = function(scene, results)
    out["stages_run"] = tuple(s for s in stages if s in out)
    out["seeds"] = [int(r["seed"]) for r in results]
    out["failed_seeds"] = [int(seed) for seed in failed]
    return out


def summaries(scene: Scene, plan_: Plan, store: Store, tasks: Sequence[Task]):
    """The summary of a scene (:func:`summarize`) or of a sweep (:func:`summarize_sweep`),
    over what the store holds; None if nothing."""
    done = store.done()
    if not scene.is_sweep:
        ok = [key for key, _, _ in tasks if key in done]
        if not ok:
            return None
        failed = [seed for key, _, seed in tasks if key not in done]
        return summarize(scene, plan_, read_results(store, ok), failed)
    return summarize_sweep(scene, store)


def summarize_sweep(scene: Scene, store: Store) -> dict[str, Any] | None:
    """A sweep's summary from its store: for each point (``p000``...) its ``setting``, its
    :func:`summarize` (``summary``, over the seeds that succeeded; ``failed_seeds`` named) and
    ``scalars`` (:func:`aggregate_scalars`: mean, std and count of every scalar); ``sweep``
    the swept keys and their values. None if no realization succeeded."""
    done = store.done()
    points: dict[str, Any] = {}
    for point in scene.points:
        keys = {seed: point_key(point, seed) for seed in scene.seeds}
        ok = [keys[s] for s in scene.seeds if keys[s] in done]
        failed = [s for s in scene.seeds if keys[s] not in done]
        entry: dict[str, Any] = {"setting": dict(point.setting), "seeds": len(ok),
                                 "failed_seeds": failed}  # fmt: skip
        if ok:
            results = read_results(store, ok)
            entry["summary"] = summarize(point.scene, plan(point.scene), results, failed)
            entry["scalars"] = aggregate_scalars(results)
        points[point.name] = entry
    if not any("summary" in entry for entry in points.values()):
        return None
    return {"sweep": {key: list(values) for key, values in scene.sweep if key != "extra"},
            "points": points, "stages_run": ("sweep",)}  # fmt: skip


# -- the lines of a report ------------------------------------------------------------------------


def over(summary: Mapping[str, Any]) -> str:
    """``over 10 seeds`` or ``over 8 of 10 seeds; seeds 3, 7 failed, left out``."""
    n, failed = len(summary.get("seeds", ())), list(summary.get("failed_seeds", ()))
    if not failed:
        return f"over {n} seed{'s' if n != 1 else ''}"
    return (f"over {n} of {n + len(failed)} seeds; seed{'s' if len(failed) > 1 else ''} "
            f"{', '.join(map(str, failed))} failed, left out")  # fmt: skip


def ranking_line(measure, sample, ranking, excluded) -> str:
    """One ranking of a pooled sample, in a line: the best law, the order, what was left out."""
    skipped = getattr(ranking, "skipped", None)
    if skipped is None:  # read back from a store: ranking_to_mapping's dict
        best, laws, n, skipped = ranking["best"], ranking["order"], ranking["n"], ranking["skipped"]
    else:
        best, laws, n = ranking.best, ranking.laws, ranking.n
    notes = []
    if excluded is not None:
        notes.append(f"{excluded['count']} of {excluded['of']} values <= "
                     f"{excluded['tolerance']:g} (collapsed) left out"
                     if excluded["count"] else "no collapsed value to leave out")  # fmt: skip
    else:
        notes.append("collapsed values kept")
    notes += [f"{law} skipped: {why}" for law, why in skipped.items()]
    return (f"  {measure} ({sample}): best law {best} (order {', '.join(laws)}; n = {n}; "
            f"{'; '.join(notes)})")  # fmt: skip


def summary_lines(summary: Mapping[str, Any]) -> list[str]:
    """The report's lines of a :func:`summarize` summary: each pooled measurement's lines, the
    rankings, then the lines of the measurements' own ensemble stages (tables)."""
    lines, text = [], over(summary)
    pooled, tables = summary.get("pool", {}), []
    for name, m in MEASURES.items():
        if m.lines is None:
            continue
        if m.summary and any(stage in summary for stage in m.summary):
            tables += m.lines(summary, text)
        elif not m.summary and name in pooled:
            lines += m.lines(summary, text)
    for measure, samples in summary.get("rank", {}).items():
        for sample, ranking in samples.items():
            excluded = summary.get("excluded", {}).get(measure, {}).get(sample)
            lines.append(ranking_line(measure, sample, ranking, excluded) + f" ({text})")
    for samples in summary.get("unranked", {}).values():
        lines += [f"  not ranked: {why}" for why in samples.values()]
    return lines + tables


def sweep_lines(summary: Mapping[str, Any]) -> list[str]:
    """The report's lines of a :func:`summarize_sweep` summary: per point, each measurement's
    headline scalar (mean +- std) and its rankings."""
    lines = []
    for name, entry in summary["points"].items():
        setting = ", ".join(f"{k} = {v!r}" for k, v in entry["setting"].items())
        lines.append(f"  {name} {setting}:")
        if "summary" not in entry:
            lines.append(f"    every seed failed ({', '.join(map(str, entry['failed_seeds']))})")
            continue
        scalars = entry["scalars"]
        headline = [f"{label} = {scalars[path]['mean']:.6g} +- {scalars[path]['std']:.3g}"
                    for path, label in HEADLINE.values() if path in scalars]  # fmt: skip
        if headline:
            lines.append(f"    {', '.join(headline)} (mean +- std {over(entry['summary'])})")
        lines += [f"  {line}" for line in summary_lines(entry["summary"])
                  if "best law" in line or "not ranked" in line]  # fmt: skip
    return lines
