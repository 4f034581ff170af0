"""Running a scene: its realizations in parallel into a results store, then its ensemble stages.

:func:`run_scene` is what ``lmpnet run`` does::

    from lmpnet.run import run_scene
    from lmpnet.scene import load_scene

    report = run_scene(load_scene("quick"), "quick.h5")   # every core; resumes what is there
    print(report.text())

1. The :class:`~lmpnet.store.Store` at ``store_path`` is created with the scene's text and the
   run's provenance (versions, host, seeds, stages), or opened to resume: a store of another
   scene text is refused, and the realizations it already holds (:meth:`Store.done`) are
   skipped. Failures are not done: a resumed run computes them again.
   The scenes are compared parsed (:func:`lmpnet.scene.load_scene`), so a comment or the
   order of the keys does not matter; ``resume=False`` moves an existing store aside.
   A scene with a ``[sweep]`` has one realization per point and seed (``p003_seed_00007``).
2. Each missing seed runs :func:`lmpnet.scene.run_realization` in a worker: a local
   :class:`~concurrent.futures.ProcessPoolExecutor` (``spawn`` workers that do not import the
   calling script, so a plain script needs no ``__main__`` guard, and that ignore Ctrl-C;
   ``processes`` workers, default every core; ``processes=1`` runs in this process), or a Dask
   ``distributed`` cluster
   (``scheduler``). Workers get the scene's text and a seed and return plain arrays; the
   realization is committed by this process as soon as it comes back (atomically, by the
   store), so a run killed at any moment keeps every realization that had come back, and
   loses at most those still running. Any exception in a realization is committed as its
   failure (message, type, traceback) and the others go on; a worker process that dies (a
   crash in LAMMPS) breaks the pool, and the realizations that were in it are run again alone,
   so that only the one that kills its worker is recorded as failed.
3. The ensemble stages (:func:`summarize`; a sweep: :func:`summarize_sweep`, per point) run on
   the realizations read back from the store, all of them, old and new, and are written to the
   store's ``/summary``; then :meth:`Store.consolidate` writes the single run file. Ctrl-C
   stops the workers and consolidates what came back (:class:`Interrupted`).

Every realization depends on its seed only (and LAMMPS runs on one rank in its worker), so the
same seeds give the same results bit for bit in one process, in a pool or on a cluster, in any
order, resumed or not. A tqdm bar on stderr counts the realizations (those skipped included).

Dask (``pip install 'lmpnet[dask]'``): ``scheduler`` is the address of a running scheduler
(``"tcp://127.0.0.1:8786"``) or a ``distributed.Client``. The workers need lmpnet installed;
the results come back to this process, which alone writes the store, so the workers need no
access to its filesystem.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
import traceback
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from lmpnet import analysis, readers
from lmpnet import statistics as stats

# The spawn pools are lmpnet.ensemble's, one per size and process: starting one costs seconds
# (a fresh interpreter imports lmpnet and LAMMPS), and a script or a test suite runs many runs.
from lmpnet.ensemble import _POOLS, _pool, _stop
from lmpnet.errors import ConvergenceError, ParameterError
from lmpnet.records import mapping_to_record, summary_to_mapping
from lmpnet.scene import Plan, Scene, load_scene, plan, run_realization
from lmpnet.store import Store, realization_key

__all__ = [
    "FIGURES", "Interrupted", "RunReport", "aggregate_scalars", "deck_protocol", "draw_figures",
    "read_results", "realization_scalars", "run_scene", "summarize", "summarize_sweep",
    "write_decks",
]  # fmt: skip

_plan_of = plan  # summarize's argument is called plan


# -- the ensemble stages -------------------------------------------------------------------------


def _std(values: np.ndarray) -> float:
    return float(values.std(ddof=1)) if len(values) > 1 else math.nan


def _pool_failure(runs: Sequence[Mapping]) -> dict[str, Any]:
    """Loading-to-failure runs pooled: curves padded with NaN to the longest, per-run scalars."""
    longest = max(runs, key=lambda r: len(r["strains"]))["strains"]
    curves = np.full((len(runs), len(longest)), np.nan)
    for row, r in zip(curves, runs, strict=True):
        row[: len(r["curve"])] = r["curve"]
    lost = np.array([r["rigidity_lost_at"] for r in runs], dtype=float)
    broken = np.array([len(r["broken"]) for r in runs])
    done = lost[np.isfinite(lost)]
    return {"strains": np.asarray(longest), "curve": curves, "rigidity_lost_at": lost,
            "n_broken": broken, "lost_mean": float(done.mean()) if len(done) else math.nan,
            "lost_std": _std(done)}  # fmt: skip


def _collapsed_split(scene: Scene, x: np.ndarray) -> tuple[np.ndarray, dict[str, Any] | None]:
    """``x`` without its collapsed values (``measure.collapsed = "exclude"``) and what was left
    out, or ``x`` itself and None (``"keep"``)."""
    if scene.measure.collapsed == "keep":
        return x, None
    tol = scene.measure.collapsed_tolerance
    keep = x > tol
    return x[keep], {"count": int((~keep).sum()), "tolerance": tol, "of": int(x.size)}


def summarize(
    scene: Scene, plan: Plan | None, results: Sequence[Mapping], failed: Sequence[int] = ()
) -> dict[str, Any]:
    """Run the ensemble stages of ``plan`` but ``figures`` on :func:`run_realization` results.

    ``results`` may also be realizations read back from a store (:func:`read_results`).

    Returns:
        ``{"stages_run", "pool", "rank", "statistics_table"}`` for the stages in the plan:
        ``pool[measure][sample]`` the concatenated samples (``relaxed``, ``initial``,
        ``degrees``) and ``pool["modulus"]`` (``mu``, ``ratio`` per realization, ``mean``,
        ``std``, ``floppy`` per realization) and ``pool["rigidity"]`` (each number of
        :meth:`lmpnet.rigidity.Rigidity.record` per realization) and ``pool["stress_strain"]``
        (``gammas``, ``shear_stress`` one row per realization) and ``pool["failure"]``
        (``strains``, ``curve`` one row per realization, NaN past its end,
        ``rigidity_lost_at`` and ``n_broken`` per realization, ``lost_mean``, ``lost_std`` over
        those that lost rigidity); ``rank[measure][sample]`` a
        :class:`~lmpnet.analysis.Ranking`, and ``unranked[measure][sample]`` why a sample that
        is constant was not ranked (:func:`lmpnet.analysis.spread_problem`);
        ``statistics_table`` the ensemble ``row`` and its markdown ``table``. Standard
        deviations have ``ddof = 1`` (NaN for one realization), as in
        :func:`lmpnet.statistics.ensemble_statistics`. ``seeds`` the seeds summarized,
        ``failed_seeds`` those of ``failed`` (the seeds that failed, left out of every
        aggregate). With ``measure.collapsed = "exclude"`` (the default) the rankings leave out
        the values at or below ``measure.collapsed_tolerance``, and ``excluded[measure][sample]``
        says how many (``count``, ``tolerance``, ``of``); the pools keep every value.
    """
    plan_ = _plan_of(scene) if plan is None else plan
    if not results:
        raise ParameterError("results is empty: an ensemble needs at least one realization")
    out: dict[str, Any] = {}
    stages = plan_.ensemble_stages
    if "pool" in stages:
        pool = {m: {key: np.concatenate([r[m][key] for r in results])
                    for key in results[0][m] if key != "histogram"}
                for m in ("lengths", "stretches", "pores", "degrees")
                if m in results[0]}  # fmt: skip
        if "shear_modulus" in results[0]:
            mu = np.array([r["shear_modulus"]["mu"] for r in results])
            ratio = np.array([r["shear_modulus"]["ratio"] for r in results])
            pool["modulus"] = {"mu": mu, "ratio": ratio, "mean": float(mu.mean()), "std": _std(mu)}
        if "stress_strain" in results[0]:
            curves = np.stack([r["stress_strain"]["shear_stress"] for r in results])
            pool["stress_strain"] = {"gammas": scene.shear.gammas, "shear_stress": curves}
        if "failure" in results[0]:
            pool["failure"] = _pool_failure([r["failure"] for r in results])
        if "rigidity" in results[0]:
            pool["rigidity"] = {key: np.array([r["rigidity"][key] for r in results])
                                for key in results[0]["rigidity"] if key != "summary"}  # fmt: skip
        if "shear_modulus" in results[0] and "verdict" in results[0]["shear_modulus"]:
            pool["modulus"]["floppy"] = np.array([r["shear_modulus"]["verdict"] == "floppy"
                                                  for r in results])  # fmt: skip
        out["pool"] = pool
    if "rank" in stages:
        samples, excluded = {}, {}
        for m in ("lengths", "stretches", "pores"):
            for key, x in out["pool"].get(m, {}).items():
                samples.setdefault(m, {})[key], left_out = _collapsed_split(scene, x)
                if left_out is not None:
                    excluded.setdefault(m, {})[key] = left_out
        constant = {m: {key: why for key, x in pool.items()
                        if (why := analysis.spread_problem(x, f"{m} ({key})"))}
                    for m, pool in samples.items()}  # fmt: skip
        out["rank"] = {m: {key: analysis.rank(x) for key, x in pool.items()
                           if key not in constant[m]} for m, pool in samples.items()}  # fmt: skip
        if any(constant.values()):  # e.g. class I's relaxed lengths: the regular lattice
            out["unranked"] = {m: why for m, why in constant.items() if why}
        if excluded:
            out["excluded"] = excluded
    if "statistics_table" in stages:
        # statistics.ensemble_statistics's mean and std, from the rows the realizations kept.
        rows = [r["statistics"] for r in results]
        row: dict[str, Any] = {"n_realizations": len(rows)}
        for key in stats.SCALARS:
            values = np.array([r[key] for r in rows], dtype=float)
            row[key], row[key + "_std"] = float(values.mean()), _std(values)
        label = scene.network.kind + (f" ({scene.name})" if scene.name else "")
        out["statistics_table"] = {"row": row, "table": stats.statistics_table({label: row})}
    out["stages_run"] = tuple(s for s in stages if s in out)
    out["seeds"] = [int(r["seed"]) for r in results]
    out["failed_seeds"] = [int(seed) for seed in failed]
    return out


# -- the report ----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RunReport:
    """What :func:`run_scene` did.

    Attributes:
        path: the store's run file.
        scene: the scene's name (None for a scene given as text).
        seeds: every seed of the scene.
        computed: keys of the realizations this run computed and committed, in seed order.
        skipped: keys already in the store, not computed again.
        failed: ``{key: error message}`` of the realizations that failed in this run.
        timings: ``{key: seconds}`` each computed or failed realization took in its worker.
        stage_timings: wall seconds of ``realizations`` (all of them, in parallel), ``summary``
            (reading back and the ensemble stages), ``consolidate``, and ``total``.
        runner: where the realizations ran (``"this process"``, ``"2 processes"``,
            ``"dask tcp://..."``).
        summary: :func:`summarize`'s result over every realization in the store, or None (no
            realization succeeded, or the summary failed: ``summary_error``).
        summary_error: why the ensemble stages failed, else None.
        repaired: the store's unreadable files this run moved aside (:meth:`Store.repair`),
            one line each: the file, why, where it went; their realizations were recomputed.
        figures: the PNG files drawn (scenes that measure ``figures``; :func:`draw_figures`).
        points: the number of sweep points (0: the scene has no ``[sweep]``); the
            realizations' keys are then ``p000_seed_00000``...
        replaced: where ``resume=False`` moved the store that was there, or None.
    """

    path: Path
    scene: str | None
    seeds: Sequence[int]
    computed: tuple[str, ...]
    skipped: tuple[str, ...]
    failed: Mapping[str, str]
    timings: Mapping[str, float]
    stage_timings: Mapping[str, float]
    runner: str
    summary: Mapping[str, Any] | None = field(default=None, repr=False)
    summary_error: str | None = None
    repaired: tuple[str, ...] = ()
    figures: tuple[Path, ...] = ()
    points: int = 0
    replaced: str | None = None

    def __post_init__(self) -> None:
        for name in ("failed", "timings", "stage_timings"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    @property
    def ok(self) -> bool:
        """No realization failed and the summary was written."""
        return not self.failed and self.summary_error is None

    def text(self) -> str:
        """The report as lines for a terminal: counts, failures, timings and the summary."""
        t = self.stage_timings
        lines = [
            f"store     {self.path}",
            *([f"replaced  the store that was there (--no-resume) was moved to {self.replaced}"]
              if self.replaced else []),
            f"scene     {self.scene or '(text)'}: "
            + (f"{self.points} sweep points x " if self.points else "")
            + f"{len(self.seeds)} realization(s), seeds {self.seeds[0]}..{self.seeds[-1]}",
            f"ran on    {self.runner}",
            f"computed  {len(self.computed)}: {_keys_text(self.computed)}",
            f"skipped   {len(self.skipped)} (already in the store)",
            f"failed    {len(self.failed)}",
        ]
        if self.repaired:
            lines.append(f"repaired  {len(self.repaired)} unreadable file(s) moved aside:")
            lines += [f"  {note}" for note in self.repaired]
        lines += [f"  {key}: {message.splitlines()[0]}" for key, message in self.failed.items()]
        if self.timings:
            seconds = np.array(list(self.timings.values()))
            lines.append(f"time      {t['total']:.1f} s total, {t['realizations']:.1f} s for the "
                         f"realizations ({seconds.mean():.2f} s each on average, "
                         f"max {seconds.max():.2f} s)")  # fmt: skip
        else:
            lines.append(f"time      {t['total']:.1f} s total")
        if self.summary_error:
            lines.append(f"summary   FAILED: {self.summary_error}")
        elif self.summary is not None and "points" in self.summary:
            lines.append("summary   per sweep point (in /summary/points): mean +- std over "
                         "the seeds that succeeded")  # fmt: skip
            lines += _sweep_lines(self.summary)
        elif self.summary is not None:
            lines.append(f"summary   {', '.join(self.summary['stages_run']) or '-'} (in /summary)")
            lines += _summary_lines(self.summary)
        if self.figures:
            lines.append(f"figures   {len(self.figures)} PNG(s) in {self.figures[0].parent}: "
                         f"{' '.join(p.name for p in self.figures)}")  # fmt: skip
        return "\n".join(lines)


_HEADLINE = {
    "modulus": ("shear_modulus.ratio", "mu/mu0"),
    "lengths": ("lengths.relaxed.mean", "<l1>"),
    "stretches": ("stretches.relaxed.mean", "<l1/l0>"),
    "pores": ("pores.relaxed.mean", "<pore area>"),
    "degrees": ("degrees.degrees.mean", "<z>"),
    "statistics": ("statistics.mean_relaxed_over_initial", "<l1>/<l0>"),
    "rigidity": ("rigidity.mean_degree", "z"),
    "failure": ("failure.rigidity_lost_at", "rigidity lost at"),
}  # fmt: skip
"""The scalar that stands for each measurement in a sweep's one-line summary and figure:
``measure -> (path of realization_scalars, label)``."""


def _sweep_lines(summary: Mapping[str, Any]) -> list[str]:
    lines = []
    for name, entry in summary["points"].items():
        setting = ", ".join(f"{k} = {v!r}" for k, v in entry["setting"].items())
        lines.append(f"  {name} {setting}:")
        if "summary" not in entry:
            lines.append(f"    every seed failed ({', '.join(map(str, entry['failed_seeds']))})")
            continue
        over = _over(entry["summary"])
        headline = [f"{label} = {entry['scalars'][path]['mean']:.6g} +- "
                    f"{entry['scalars'][path]['std']:.3g}"
                    for path, label in _HEADLINE.values() if path in entry["scalars"]]  # fmt: skip
        if headline:
            lines.append(f"    {', '.join(headline)} (mean +- std {over})")
        lines += [f"  {line}" for line in _summary_lines(entry["summary"])
                  if "best law" in line or "not ranked" in line]  # fmt: skip
    return lines


def _keys_text(keys: Sequence[str]) -> str:
    """The keys, or for more than 12 the first three and the last (a sweep has hundreds)."""
    if len(keys) > 12:
        return f"{' '.join(keys[:3])} ... {keys[-1]}"
    return " ".join(keys) or "-"


def _over(summary: Mapping[str, Any]) -> str:
    """``over 10 seeds`` or ``over 8 of 10 seeds; seeds 3, 7 failed, left out``."""
    n, failed = len(summary.get("seeds", ())), list(summary.get("failed_seeds", ()))
    if not failed:
        return f"over {n} seed{'s' if n != 1 else ''}"
    return (f"over {n} of {n + len(failed)} seeds; seed{'s' if len(failed) > 1 else ''} "
            f"{', '.join(map(str, failed))} failed, left out")  # fmt: skip


def _ranking_line(measure, sample, ranking, excluded) -> str:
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


def _summary_lines(summary: Mapping[str, Any]) -> list[str]:
    lines = []
    over = _over(summary)
    modulus = summary.get("pool", {}).get("modulus")
    if modulus is not None:
        lines.append(f"  modulus mu = {modulus['mean']:.6g} +- {modulus['std']:.3g} (std), "
                     f"mu/mu0 = {np.mean(modulus['ratio']):.6g} ({over})")  # fmt: skip
    if modulus is not None and np.any(modulus.get("floppy", False)):
        floppy = int(np.sum(modulus["floppy"]))
        lines.append(f"  {floppy} of {len(modulus['floppy'])} realizations FLOPPY: their mu is "
                     "the held boundary's, not a bulk modulus (lmpnet.rigidity)")  # fmt: skip
    rigid = summary.get("pool", {}).get("rigidity")
    if rigid is not None:
        lines.append(f"  rigidity: z = {rigid['mean_degree'].mean():.4f}, floppy modes "
                     f"{rigid['floppy_modes'].mean():.1f}, {int(rigid['rigid'].sum())} of "
                     f"{len(rigid['rigid'])} rigid, spanning rigid cluster in "
                     f"{int(rigid['spans'].sum())} ({over})")  # fmt: skip
    failure = summary.get("pool", {}).get("failure")
    if failure is not None:
        lost = failure["rigidity_lost_at"]
        lines.append(f"  failure: rigidity lost at strain {failure['lost_mean']:.4g} +- "
                     f"{failure['lost_std']:.2g} (std; {int(np.isfinite(lost).sum())} of "
                     f"{len(lost)} realizations), {np.mean(failure['n_broken']):.1f} springs "
                     f"broken on average ({over})")  # fmt: skip
    for measure, samples in summary.get("rank", {}).items():
        for sample, ranking in samples.items():
            excluded = summary.get("excluded", {}).get(measure, {}).get(sample)
            lines.append(_ranking_line(measure, sample, ranking, excluded) + f" ({over})")
    for samples in summary.get("unranked", {}).values():
        lines += [f"  not ranked: {why}" for why in samples.values()]
    if "statistics_table" in summary:
        lines += ["", f"statistics {over}:", summary["statistics_table"]["table"]]
    return lines


# -- the realizations, in workers ----------------------------------------------------------------

_SCENES: dict[str, Scene] = {}


def _scene_of(text: str) -> Scene:
    """The scene of ``text``, loaded once per worker process."""
    if text not in _SCENES:
        _SCENES[text] = load_scene(text)
    return _SCENES[text]


def _realize(text: str, seed: int) -> tuple[str, dict[str, Any], float]:
    """One realization in a worker: ``("ok", result, seconds)`` or ``("failed", error, seconds)``.

    Errors come back as plain text (message, type, traceback), which always pickles, and the
    state a non-converged relaxation reached as ``reached`` (positions, residual).
    """
    t = time.perf_counter()
    try:
        scene = _scene_of(text)
        return "ok", run_realization(scene, plan(scene), seed), time.perf_counter() - t
    except Exception as error:
        info: dict[str, Any] = {
            "error": str(error),
            "error_type": type(error).__qualname__,
            "traceback": "".join(traceback.format_exception(error)),
        }
        result = getattr(error, "result", None) if isinstance(error, ConvergenceError) else None
        if result is not None:
            info["reached"] = {"positions": result.positions, "residual": result.residual,
                               "force_norm": result.force_norm}  # fmt: skip
        return "failed", info, time.perf_counter() - t


Task = tuple[str, str, int]
"""One realization to compute: ``(key, scene text, seed)``; its outcome comes back by key."""


class _CtrlC:
    """Ctrl-C during a run, raised as ``KeyboardInterrupt`` *and* remembered.

    Python delivers SIGINT as an exception at whatever bytecode runs next, which may be a
    finalizer or weakref callback, where exceptions are printed and ignored: the run would go
    on to the end (seen in a fresh clone). The handler also sets ``seen``, and the scheduling
    loop raises again from there (:meth:`check`, at least every :data:`POLL` seconds). The
    handler is installed in the main thread only, while the run lasts.
    """

    POLL = 0.25

    def __init__(self) -> None:
        self.seen = False
        self._previous = None

    def _handler(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt

    def check(self) -> None:
        if self.seen:
            raise KeyboardInterrupt

    def install(self) -> None:
        self.seen = False
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)

    def restore(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


_CTRL_C = _CtrlC()
"""The run's Ctrl-C (there is one main thread)."""


def _in_process(tasks: Sequence[Task]) -> Iterator[tuple[str, tuple]]:
    for key, text, seed in tasks:
        yield key, _realize(text, seed)


def _in_pool(tasks: Sequence[Task], processes: int, task=_realize) -> Iterator[tuple[str, tuple]]:
    """``(key, outcome)`` of ``task(text, seed)`` as they finish, in a pool of ``processes``.

    At most ``processes + 1`` realizations are in the pool at once (one queued per worker
    keeps them busy while this process writes). A worker that dies (a crash in LAMMPS) breaks
    the pool and every realization in it; those are run again alone, one at a time, in a fresh
    pool, so the one that dies alone is the culprit and is reported failed, and the others
    complete. ``task`` is a module-level function (workers import it by name). When this
    generator is left early (Ctrl-C, an error, ``close()``), the workers are stopped at once.
    """
    queue, suspects = deque(tasks), deque()
    running: dict[Future, Task] = {}
    pool, alone, broken, finished_all = None, False, False, False
    try:
        while queue or suspects or running:
            if not running:
                if broken or pool is None:
                    pool, broken = _pool(processes), False
                alone = bool(suspects)
                if alone:
                    item = suspects.popleft()
                    running[pool.submit(task, item[1], item[2])] = item
            while not (alone or broken) and queue and len(running) <= processes:
                item = queue.popleft()
                running[pool.submit(task, item[1], item[2])] = item
            finished, _ = wait(running, timeout=_CtrlC.POLL, return_when=FIRST_COMPLETED)
            _CTRL_C.check()  # a Ctrl-C swallowed elsewhere still stops the run
            outcomes = []
            for future in finished:
                item = running.pop(future)
                try:
                    outcomes.append((item[0], future.result()))
                except BrokenProcessPool as error:
                    if alone:
                        outcomes.append((item[0], ("failed", _worker_died(error), math.nan)))
                    else:
                        suspects.append(item)
                    if not broken:
                        broken = True
                        _POOLS.pop(processes, None)
                        pool.shutdown(wait=False, cancel_futures=True)
            yield from outcomes
        finished_all = True
    finally:
        for future in running:
            future.cancel()  # on an interrupt or an error here: start no more
        if not finished_all and pool is not None and running:
            _stop(pool)  # and stop those running: nothing is left computing for no one


def _worker_died(error: BaseException) -> dict[str, str]:
    return {
        "error": f"the worker process died running this realization alone: {error}",
        "error_type": type(error).__qualname__,
        "traceback": "".join(traceback.format_exception(error)),
    }


def _on_dask(tasks: Sequence[Task], scheduler) -> Iterator[tuple[str, tuple]]:
    try:
        import distributed
    except ImportError as error:
        raise ImportError(
            f"scheduler = {scheduler!r} needs Dask's distributed ({error}): "
            "pip install 'lmpnet[dask]'"
        ) from error
    own = not isinstance(scheduler, distributed.Client)
    client = distributed.Client(scheduler) if own else scheduler
    try:
        futures = {client.submit(_realize, text, seed, pure=False): key
                   for key, text, seed in tasks}  # fmt: skip
        try:
            for future in distributed.as_completed(futures):
                key = futures[future]
                try:
                    yield key, future.result()
                except Exception as error:  # e.g. KilledWorker: its workers kept dying
                    info = {"error": f"on the Dask cluster: {error}",
                            "error_type": type(error).__qualname__,
                            "traceback": "".join(traceback.format_exception(error))}  # fmt: skip
                    yield key, ("failed", info, math.nan)
        finally:
            client.cancel(list(futures))
    finally:
        if own:
            client.close()


def _runner(scheduler, processes: int) -> str:
    if scheduler is not None:
        address = getattr(scheduler, "scheduler", None)
        return f"dask {getattr(address, 'address', None) or scheduler}"
    return "this process" if processes == 1 else f"{processes} processes"


# -- the run -------------------------------------------------------------------------------------


def _provenance(scene: Scene, plan_: Plan) -> dict[str, Any]:
    out = {
        "scene_name": scene.name,
        "seeds": list(scene.seeds),
        "stages": list(plan_.stages),
        "effects": list(scene.effects),
        "relax_options": dict(plan_.relax_options),
    }
    source = scene.network.source
    if source is not None:  # a network read from a file: where from, and which bytes
        out["network_file"] = {
            "path": str(Path(source.file).resolve()), "sha256": readers.sha256(source.file),
            "boundary": source.rule().describe(),
            **({"nodes": str(Path(source.nodes).resolve()),
                "nodes_sha256": readers.sha256(source.nodes)} if source.nodes else {}),
        }  # fmt: skip
    return out


def _check_processes(processes) -> int:
    if processes is None:
        return os.cpu_count() or 1
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise ParameterError(f"processes = {processes!r}; expected an integer >= 1 or None")
    return processes


def _check_budget(scene: Scene, plan_: Plan, store_path, processes: int) -> None:
    """Refuse a run past this machine's memory (a realization per worker) or the store's disk."""
    from lmpnet.budget import check_disk
    from lmpnet.scene import _check_memory

    _check_memory(scene, processes=min(processes, scene.network.realizations))
    nodes, edges = scene.size()
    what = f"network.realizations = {scene.network.realizations}"
    check_disk(what, store_path, scene.network.realizations, nodes, edges,
               len(plan_.realization_stages))  # fmt: skip


def read_results(store: Store, keys: Sequence[str] | None = None) -> list[dict[str, Any]]:
    """The realizations of ``store`` as :func:`~lmpnet.scene.run_realization` dicts, by key.

    Args:
        store: the store.
        keys: which ones (default: every committed realization, sorted, i.e. by seed).

    The dicts are those the realizations returned, read back: arrays bit for bit, tuples as
    lists, integer mapping keys (a degree histogram) as text.
    """
    keys = store.realizations() if keys is None else keys
    return [store.read_realization(key).mapping() for key in keys]


def run_scene(
    scene: Scene,
    store_path: str | os.PathLike,
    processes: int | None = None,
    scheduler=None,
    progress: bool = True,
    resume: bool = True,
    figures_folder: str | os.PathLike | None = None,
) -> RunReport:
    """Run every realization of ``scene`` into the store at ``store_path``, then its summary
    (and, when the scene measures ``figures``, its PNGs: :func:`draw_figures`).

    Args:
        scene: the scene (:func:`lmpnet.scene.load_scene`).
        store_path: the run file, e.g. ``"quick.h5"`` (its parts go to ``quick.h5.d``).
        processes: local worker processes; default every core (never more than there are
            realizations to compute); ``1`` runs them in this process, one after another.
            Ignored with ``scheduler``.
        scheduler: a Dask scheduler address (``"tcp://host:8786"``) or a
            ``distributed.Client``: run the realizations on that cluster instead.
        progress: show a progress bar (stderr).
        resume: skip the realizations already in the store (default; the stored scene must
            be the same scene once parsed: comments and key order do not matter). ``False``
            starts afresh: a store already at ``store_path`` is moved aside (renamed
            ``NAME.replaced-YYYYmmdd-HHMMSS``, its parts folder with it; nothing is deleted,
            :attr:`RunReport.replaced` says where) and every realization is computed.
        figures_folder: where a scene that measures ``figures`` gets its PNGs (default:
            ``RESULTS_figures/`` beside the store, as ``lmpnet plot``).

    Returns:
        A :class:`RunReport`; its ``failed`` realizations are in the store as failures.

    Raises:
        ParameterError: a bad ``processes``, or a call under ``mpiexec`` with several ranks.
        ValueError: the store holds another scene's run (the message says what differs).
        Interrupted: Ctrl-C (a ``KeyboardInterrupt``): the workers were stopped and the store
            consolidated with what came back; the message says what was kept.
        ImportError: ``scheduler`` given without Dask's ``distributed``.
    """
    from lmpnet.engines.lammps import parallel

    if parallel.launched() and parallel.size() > 1:
        raise ParameterError(
            f"run_scene under mpiexec ({parallel.size()} ranks): a scene's realizations are "
            "spread over processes or a Dask cluster, each one a serial LAMMPS run; to run one "
            "large network on MPI ranks, call lmpnet.relax / lmpnet.shear from a script under "
            "mpiexec (README, Scale and MPI)"
        )
    t0 = time.perf_counter()
    processes = _check_processes(processes)
    if Path(store_path).is_dir():
        raise ParameterError(
            f"store_path = {str(store_path)!r} is a directory; expected the store's run file, "
            f"e.g. {str(Path(store_path) / ((scene.name or 'scene') + '.h5'))!r}"
        )
    plan_ = plan(scene)
    _check_budget(scene, plan_, store_path, processes)  # before a store or a key is made
    text = scene.source or scene.to_toml()
    provenance = _provenance(scene, plan_)
    replaced = None if resume else _move_aside(Path(store_path))
    store = Store.create(store_path, text, provenance, exist_ok=True,
                         same_scene=lambda stored: _same_scene(stored, scene, store_path))
    stored, now = store.provenance.get("network_file"), provenance.get("network_file")
    same = ("path", "sha256", "nodes_sha256")
    if stored is not None and any(stored.get(k) != (now or {}).get(k) for k in same):
        raise ValueError(f"the network file of the store at {store_path} was "
                         f"{stored['path']} (sha256 {stored['sha256'][:12]}...), now "
                         f"{now['path']} (sha256 {now['sha256'][:12]}...): resuming would mix "
                         "networks (use another store)")  # fmt: skip
    store.repair()  # an unreadable part is moved aside, and computed again below
    tasks = _tasks(scene, text)
    done = store.done()
    skipped = tuple(key for key, _, _ in tasks if key in done)
    missing = [task for task in tasks if task[0] not in done]
    processes = max(1, min(processes, len(missing)))
    if scheduler is not None:
        outcomes = _on_dask(missing, scheduler)
    elif processes == 1:
        outcomes = _in_process(missing)
    else:
        outcomes = _in_pool(missing, processes)

    seed_of = {key: seed for key, _, seed in tasks}
    computed, failed, timings = set(), {}, {}
    bar = tqdm(total=len(tasks), initial=len(skipped), desc=scene.name or "scene",
               unit="realization", disable=not progress)  # fmt: skip
    try:
        _CTRL_C.install()
        for key, (status, value, seconds) in outcomes:
            _CTRL_C.check()
            seed = seed_of[key]
            timings[key] = seconds
            if status == "ok":
                arrays, attrs = mapping_to_record(value)
                store.write_realization(key, arrays, {**attrs, "seconds": seconds})
                computed.add(key)
            else:
                reached = value.pop("reached", {})
                arrays = {f"reached/{name}": v for name, v in reached.items()
                          if isinstance(v, np.ndarray)}  # fmt: skip
                attrs = {"seed": seed, "seconds": seconds}
                attrs.update({f"reached/{name}": v for name, v in reached.items()
                              if not isinstance(v, np.ndarray)})  # fmt: skip
                store.write_failure(key, value, attrs, arrays)
                failed[key] = value["error"]
            bar.update()
            bar.set_postfix(failed=len(failed), refresh=False)
    except KeyboardInterrupt:
        bar.close()
        outcomes.close()  # the workers are stopped
        kept = len(store.done() & set(seed_of))
        try:
            store.consolidate()
            where = f"consolidated in {store.path}"
        except Exception as error:  # pragma: no cover - a second problem: say where the parts are
            where = f"in {store.parts} (not consolidated: {error})"
        raise Interrupted(f"interrupted: the store keeps {kept} of {len(tasks)} realizations "
                          f"({len(computed)} from this run), {where}; the same command resumes "
                          "it") from None  # fmt: skip
    finally:
        _CTRL_C.restore()
        bar.close()
        outcomes.close()
    t1 = time.perf_counter()

    summary, summary_error = None, None
    try:
        summary = _summaries(scene, plan_, store, tasks)
        if summary is not None:
            arrays, attrs = mapping_to_record(summary_to_mapping(summary))
            ok_keys = sorted(store.done() & set(seed_of))
            store.write_summary(arrays, {**attrs, "realizations": ok_keys})
    except Exception as error:
        summary, summary_error = None, f"{type(error).__name__}: {error}"
    t2 = time.perf_counter()
    store.consolidate()
    t3 = time.perf_counter()
    figures: tuple[Path, ...] = ()
    if "figures" in plan_.stages and summary is not None:
        folder = figures_folder or store.path.with_name(f"{store.path.stem}_figures")
        try:
            figures = tuple(draw_figures(store, folder))
        except Exception as error:
            summary_error = f"figures: {type(error).__name__}: {error}"
    t4 = time.perf_counter()
    order = [key for key, _, _ in tasks]
    steps = {"realizations": t1 - t0, "summary": t2 - t1, "consolidate": t3 - t2,
             "figures": t4 - t3, "total": t4 - t0}  # fmt: skip
    return RunReport(
        path=store.path,
        scene=scene.name,
        seeds=scene.seeds,
        computed=tuple(k for k in order if k in computed),
        skipped=skipped,
        failed={k: failed[k] for k in order if k in failed},
        timings={k: timings[k] for k in order if k in timings},
        stage_timings=steps,
        runner=_runner(scheduler, processes),
        summary=summary,
        summary_error=summary_error,
        repaired=tuple(store.repaired),
        figures=figures,
        points=len(scene.points) if scene.is_sweep else 0,
        replaced=replaced,
    )


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_scene`: the workers were stopped and the store consolidated;
    the message says what it kept (one line, as ``lmpnet run`` prints it)."""


def _tasks(scene: Scene, text: str) -> list[Task]:
    """Every realization of ``scene`` as ``(key, text, seed)``: by seed, or by point and seed
    (a sweep: ``p000_seed_00000``, each point's own scene text)."""
    if not scene.is_sweep:
        return [(realization_key(seed), text, seed) for seed in scene.seeds]
    return [(f"{point.name}_{realization_key(seed)}", point.scene.to_toml(), seed)
            for point in scene.points for seed in scene.seeds]  # fmt: skip


def _difference(old: Mapping, new: Mapping, prefix: str = "") -> list[str]:
    out = []
    for key in sorted(set(old) | set(new), key=str):
        a, b = old.get(key, "(unset)"), new.get(key, "(unset)")
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out += _difference(a, b, f"{prefix}{key}.")
        elif a != b and not (isinstance(a, (list, tuple)) and isinstance(b, (list, tuple))
                             and list(a) == list(b)):  # fmt: skip
            out.append(f"{prefix}{key} = {a!r} in the store, {b!r} now")
    return out


def _same_scene(stored_text: str, scene: Scene, path) -> bool:
    """Whether the store's scene is ``scene`` (parsed, not as text: comments, the order of keys
    and defaults written out or not do not matter); else ValueError saying what differs."""
    try:
        old = load_scene(stored_text)
    except ParameterError as error:
        raise ValueError(f"the store at {path} holds a scene this lmpnet cannot read ({error}); "
                         "resuming would mix runs (use another path, or --no-resume)") from None
    if old == scene:
        return True
    what = _difference(old.to_dict(), scene.to_dict()) or ["(the scenes differ)"]
    raise ValueError(f"the store at {path} holds another scene: {'; '.join(what[:4])}; resuming "
                     "would mix runs (use another path, or --no-resume to start afresh)")


def _move_aside(path: Path) -> str | None:
    """``--no-resume``: move an existing store (run file and parts) to ``NAME.replaced-STAMP``
    beside it, so the run starts afresh and nothing is deleted; the new name, or None."""
    parts = Path(f"{path}.d")
    if not (path.exists() or parts.exists()):
        return None
    stamp = time.strftime("%Y%m%d-%H%M%S")
    target = path.with_name(f"{path.name}.replaced-{stamp}")
    n = 1
    while target.exists() or Path(f"{target}.d").exists():
        n += 1
        target = path.with_name(f"{path.name}.replaced-{stamp}-{n}")
    if path.exists():
        path.rename(target)
    if parts.exists():
        parts.rename(f"{target}.d")
    return str(target)


_NOT_SCALARS = {"seed", "timings", "options", "stages_run", "sheared", "params", "histogram",
                "seconds", "cell", "log"}  # fmt: skip
_SAMPLES = ("lengths", "stretches", "pores", "degrees")


def realization_scalars(result: Mapping[str, Any]) -> dict[str, float]:
    """Every scalar of a realization (``run_realization``'s dict, or read back), by dotted path
    (``shear_modulus.ratio``), and the mean of each sample (``lengths.relaxed.mean``); flags
    (booleans), seeds, timings and options left out."""
    out: dict[str, float] = {}

    def walk(prefix: str, mapping: Mapping) -> None:
        for key, value in mapping.items():
            if key in _NOT_SCALARS:
                continue
            path = f"{prefix}.{key}" if prefix else str(key)
            if isinstance(value, Mapping):
                walk(path, value)
            elif isinstance(value, (bool, np.bool_)):
                continue
            elif isinstance(value, (int, float, np.integer, np.floating)):
                out[path] = float(value)
            elif (isinstance(value, np.ndarray) and value.ndim == 1 and value.size
                  and path.split(".")[0] in _SAMPLES and value.dtype.kind in "fiu"):  # fmt: skip
                out[f"{path}.mean"] = float(value.mean())

    walk("", result)
    return out


def aggregate_scalars(results: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """``{path: {"mean", "std", "n"}}`` of :func:`realization_scalars` over ``results`` (std
    with ``ddof = 1``, NaN for one realization)."""
    rows = [realization_scalars(r) for r in results]
    paths = sorted({path for row in rows for path in row})
    out = {}
    for path in paths:
        values = np.array([row[path] for row in rows if path in row])
        out[path] = {"mean": float(values.mean()), "std": _std(values), "n": int(values.size)}
    return out


def _summaries(scene: Scene, plan_: Plan, store: Store, tasks: Sequence[Task]):
    """The summary of a scene (:func:`summarize`) or of a sweep (each point's, and the
    aggregates of every scalar per point), over what the store holds; None if nothing."""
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
        keys = {seed: f"{point.name}_{realization_key(seed)}" for seed in scene.seeds}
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


# -- what a person runs or looks at: decks and figures -------------------------------------------


def deck_protocol(scene: Scene) -> tuple[tuple[tuple[str, float, bool], ...], list[str]]:
    """What a scene's deck (:func:`write_decks`) holds of the scene's protocol, and what not.

    Returns:
        ``(shears, notes)``: the sheared relaxations the deck appends after its relaxation
        (``(label, gamma, from_relaxed)``, see :func:`~lmpnet.engines.lammps.write_relax_deck`:
        ``shear_plus``/``shear_minus`` of the modulus, ``strain_001``... of the stress-strain
        curve, by continuation), and one line per stage of the plan saying whether the deck
        runs it, and if not, what does.
    """
    plan_ = plan(scene)
    stages = plan_.stages
    shears: list[tuple[str, float, bool]] = []
    notes: list[str] = []
    periodic = scene.network.params.get("periodic", False)
    if "relax" in stages:
        notes.append("in the deck: relax (relax.lmp's minimize, the engine's first attempt: "
                     "the same maxeval, options and start); dumps relax.atoms, relax.bonds")
    else:
        notes.append("in the deck: no minimize, as in the scene (its measurements need no "
                     "relaxation): the deck evaluates the initial network (run 0) and dumps it")
    sheared = [s for s in ("shear_modulus", "stress_strain") if s in stages]
    if sheared and periodic:
        notes.append(f"NOT in the deck: {', '.join(sheared)} (a periodic cell is sheared by "
                     "tilting it, which these decks do not do): run it with lmpnet run")
    elif sheared:
        if "shear_modulus" in stages:
            g = scene.shear.gamma
            shears += [("shear_plus", g, True), ("shear_minus", -g, True)]
            notes.append(f"in the deck: shear_modulus: shear_plus, shear_minus (gamma = +-{g!r}"
                         " from the relaxed state, each relaxed); dumps shear_plus.atoms/.bonds,"
                         " shear_minus.atoms/.bonds; mu = (sigma_xy(+) - sigma_xy(-)) / 2 gamma "
                         "from the bond dumps (lmpnet.shear.stress)")
        if "stress_strain" in stages:
            current = 0.0
            for n, gamma in enumerate(scene.shear.gammas, 1):
                delta = gamma - current  # as lmpnet.shear.stress_strain computes it
                shears.append((f"strain_{n:03d}", delta, n == 1))
                current = current + delta
            notes.append(f"in the deck: stress_strain: strain_001..strain_"
                         f"{len(scene.shear.gammas):03d} (each from the one before); dumps "
                         "strain_NNN.atoms/.bonds")
    if scene.engine.start == "harmonic" and "relax" in stages:
        notes.append("differs: engine.start = 'harmonic' (the engine starts each relaxation "
                     "from the exact harmonic solution); the deck starts from the positions")
    if scene.engine.name != "lammps":
        notes.append(f"differs: the scene's engine is {scene.engine.name!r}; the deck is LAMMPS "
                     "with the default LammpsOptions")
    opts = scene.engine.lammps
    if shears and opts is not None and opts.style_for(scene.law.name) == "table":
        notes.append("differs: bond_style table: the shears use the relaxation's tables, the "
                     "engine tabulates each sheared start's range (agreement to the tables' "
                     "accuracy, not bit for bit)")
    if "failure" in stages:
        notes.append("NOT in the deck: failure (breaking springs between relaxations is "
                     "lmpnet's loop, lmpnet.failure.load_to_failure): run it with lmpnet run")
    if "rigidity" in stages:
        notes.append("NOT in the deck: rigidity (the pebble game and the linear modulus are "
                     "numpy/scipy, lmpnet.rigidity), no LAMMPS")
    measures = [s for s in ("lengths", "stretches", "pores", "degrees", "statistics")
                if s in stages]  # fmt: skip
    if measures:
        notes.append(f"NOT in the deck: {', '.join(measures)} (measured by lmpnet.analysis from "
                     "the dumps: lmpnet.analysis.read_lammps('network.data', 'relax.atoms'))")
    ensemble = list(plan_.ensemble_stages)
    if ensemble:
        notes.append(f"NOT in the deck: the ensemble stages {', '.join(ensemble)} (lmpnet run, "
                     "over every realization)")
    notes.append("as run by lmpnet: bit for bit on one rank when LAMMPS converges at its first "
                 "attempt; the engine's recovery attempts after a stalled minimization are not "
                 "in the deck")
    return tuple(shears), notes


def write_decks(
    scene: Scene, folder: str | os.PathLike, seeds: Sequence[int] | None = None
) -> list[Path]:
    """Write the LAMMPS input of each realization's protocol, to run by hand.

    For each seed, ``folder/seed_XXXXX/`` gets ``network.data``, ``springs.table`` (table bond
    styles only) and ``relax.lmp``, written by
    :func:`lmpnet.engines.lammps.write_relax_deck` as the LAMMPS engine writes them, so
    ``lmp -in relax.lmp`` (or ``mpiexec -n P lmp -in relax.lmp``) run in that folder relaxes the
    realization as :func:`run_scene` does, with the engine's first attempt's options (its
    ``maxeval`` is capped at ``attempt_maxeval``), and then, for a scene that measures the
    modulus or a stress-strain curve, shears and relaxes it as :func:`run_scene` does
    (:func:`deck_protocol`). It is bit for bit :func:`run_scene`'s on one rank when LAMMPS
    converges at its first attempt (the engine's recovery attempts after a stalled
    minimization are not in the deck). It writes the dumps ``relax.atoms``
    (``id type x y z fx fy``) and ``relax.bonds`` (per bond: atom IDs, length, ``dx dy``,
    force, ``fx fy``, energy), and ``shear_plus``, ``shear_minus``, ``strain_001``...
    ``.atoms``/``.bonds`` for the shears, which :func:`lmpnet.analysis.read_lammps` and
    MDAnalysis read. ``folder/scene.toml`` keeps the scene and ``folder/PROTOCOL.txt`` says,
    stage by stage, what the decks run and what they leave out. A scene of the reference
    engine gets the default :class:`~lmpnet.engines.lammps.LammpsOptions`.

    A sweep (``[sweep]``) gets one folder per point, ``folder/p003/seed_00000``, each with its
    point's ``scene.toml`` and ``PROTOCOL.txt``.

    Args:
        scene: the scene.
        folder: where to write (made if needed).
        seeds: which realizations (default: every seed of the scene).

    Returns:
        The folders written, in the order of ``seeds`` (point by point for a sweep).

    Raises:
        ParameterError: a seed whose network cannot be built (an unreachable deletion
            fraction), or that a table bond style refuses (``NetworkError``, a ``ValueError``).
    """
    from dataclasses import replace

    from lmpnet.engines.lammps import LammpsOptions, write_relax_deck
    from lmpnet.engines.lammps.engine import first_attempt
    from lmpnet.scene import build_network
    from lmpnet.springs import Springs

    if scene.is_sweep:  # one folder per point: folder/p003/seed_00000, ...
        (Path(folder)).mkdir(parents=True, exist_ok=True)
        (Path(folder) / "scene.toml").write_text(scene.source or scene.to_toml())
        return [path for point in scene.points
                for path in write_decks(point.scene, Path(folder) / point.name, seeds)]  # fmt: skip
    # The engine's first attempt (maxeval capped at attempt_maxeval); every dump written.
    options = first_attempt(replace(scene.engine.lammps or LammpsOptions(), per_bond=True))
    shears, notes = deck_protocol(scene)
    relaxes = "relax" in plan(scene).stages
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scene.toml").write_text(scene.source or scene.to_toml())
    (folder / "PROTOCOL.txt").write_text("".join(f"{line}\n" for line in notes))
    written = []
    for seed in scene.seeds if seeds is None else seeds:
        network = build_network(scene, seed)
        springs = Springs.of(network, scene.law.name)
        target = folder / realization_key(seed)
        write_relax_deck(target, network, springs, network.start_positions, scene.engine.ftol,
                         options, minimize=relaxes, shears=shears)  # fmt: skip
        written.append(target)
    return written


def _rankable(sample: np.ndarray) -> bool:
    return sample.size >= analysis.MIN_SAMPLE and analysis.spread_problem(sample) is None


def _sample(results, measure: str, sample: str):
    if results and measure in results[0] and sample in results[0][measure]:
        return np.concatenate([r[measure][sample] for r in results])
    return None


FIGURES: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "lengths": ("lengths.png", "qq_lengths.png"),
    "stretches": ("stretches.png",),
    "pores": ("pores.png", "qq_pores.png"),
    "degrees": ("degrees.png",),
    "statistics": ("lengths.png", "degrees.png"),  # its mean length and degree, as distributions
    "modulus": ("modulus.png",),
    "stress_strain": ("stress_strain.png",),
    "failure": ("failure.png",),
})  # fmt: skip
"""The figures of each measurement (``measure.quantities``) that has any; ``network.png`` (the
first realization) is drawn for every store. ``rigidity`` has none (its numbers are in the
summary); a QQ figure is left out when its sample is constant (nothing to rank)."""


def draw_figures(store: Store | str | os.PathLike, folder: str | os.PathLike) -> list[Path]:
    """Draw the figures of what a store's scene measured, as PNG files (:mod:`lmpnet.plot`).

    The scene's ``measure.quantities`` decide what is drawn (:data:`FIGURES`), each from the
    stored arrays only; nothing the scene did not measure is drawn:

    - ``network.png``: the first realization, relaxed, edges coloured by stretch ``l1 / l0``
      (the initial network if nothing was relaxed); always;
    - ``lengths.png`` (``lengths``, ``statistics``), ``stretches.png`` (``stretches``): pooled
      histograms of the bond lengths (relaxed, and initial) and of the stretches, computed from
      the stored positions; ``qq_lengths.png`` (``lengths``): the pooled relaxed lengths
      against the four laws, the best marked;
    - ``pores.png``, ``qq_pores.png``: pore areas (``pores``);
    - ``degrees.png``: node degrees (``degrees``, ``statistics``);
    - ``modulus.png``: ``mu / mu0`` per realization (``modulus``); ``stress_strain.png``: the
      curves (``stress_strain``); ``failure.png``: the loadings to failure (``failure``).

    Args:
        store: a :class:`~lmpnet.store.Store` or its path.
        folder: where the PNGs go (made if needed).

    Returns:
        The files written.

    Raises:
        ParameterError: the store holds no successful realization.
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    from lmpnet import plot
    from lmpnet.records import stage_network

    store = store if isinstance(store, Store) else Store(store)
    if _scene_of(store.scene_text).is_sweep:
        return _draw_sweep(store, Path(folder))
    results = read_results(store)
    if not results:
        raise ParameterError(f"the store at {store.path} holds no successful realization")
    name = store.provenance.get("scene_name") or store.path.stem
    kind = results[0]["generate"]["kind"]
    title = f"{name}: class {kind}, {len(results)} realization(s)"
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []

    def save(fig, filename):
        fig.savefig(folder / filename, dpi=150, bbox_inches="tight")
        written.append(folder / filename)

    def axes(title_=title, size=(6.4, 4.8)):
        fig = Figure(figsize=size)
        ax = fig.subplots()
        ax.set_title(title_, fontsize="medium")
        return fig, ax

    measured = set(_scene_of(store.scene_text).measure.quantities)
    wanted = {name for m in measured for name in FIGURES.get(m, ())}
    networks = [stage_network(r["generate"]) for r in results]
    relaxed = all("relax" in r for r in results)
    positions = [r["relax"]["positions"] for r in results] if relaxed else None
    law = _scene_of(store.scene_text).law.name
    first = f"{name}: class {kind}, seed {results[0]['seed']}, {law}"

    # Thin edges scaled to the network's size, so that a paper-size network stays readable.
    width = float(np.clip(25.0 / np.sqrt(networks[0].n_edges), 0.08, 0.8))
    fig, ax = axes(first + (", relaxed" if relaxed else ", initial"), size=(8.0, 8.0))
    if relaxed:
        net, x = networks[0], positions[0]
        stretch = analysis.stretches(net, x) if np.all(net.l0 > 0) else None
        plot.network(ax, net, x, color_by=stretch, colorbar="stretch l1 / l0", linewidth=width)
    else:
        plot.network(ax, networks[0], linewidth=width)
    ax.legend(loc="upper right", fontsize="small", markerscale=4, framealpha=0.8)  # held nodes
    save(fig, "network.png")

    initial = np.concatenate([analysis.bond_lengths(n) for n in networks])
    lengths = {"initial": initial}
    if relaxed:
        pairs = list(zip(networks, positions, strict=True))
        lengths = {"relaxed": np.concatenate([analysis.bond_lengths(n, x) for n, x in pairs]),
                   "initial": initial}  # fmt: skip
    if "lengths.png" in wanted:
        fig, ax = axes()
        plot.histogram(ax, lengths, xlabel="bond length / l_tri")
        save(fig, "lengths.png")
    if "stretches.png" in wanted and relaxed and all(np.all(n.l0 > 0) for n in networks):
        # A bond between two held nodes does not relax: held where it is (class IV, or
        # boundary_at = "perturbed") its stretch is exactly 1, the spike at 1; drawn apart.
        held = np.concatenate([n.boundary[n.edges].all(axis=1) for n in networks])
        stretch = np.concatenate([analysis.stretches(n, x) for n, x in pairs])
        series = {f"interior bonds ({int((~held).sum())})": stretch[~held]}
        if held.any():
            series[f"held ring: both ends held, not relaxed ({int(held.sum())})"] = stretch[held]
        fig, ax = axes()
        plot.histogram(ax, series, density=False, xlabel="stretch l1 / l0")
        ax.set_ylabel("bonds")
        fig.text(0.01, -0.02, "A bond between two held nodes keeps the length the boundary gives "
                 "it; held where it was built, its stretch is exactly 1.", fontsize="small")
        save(fig, "stretches.png")
    if "qq_lengths.png" in wanted and relaxed and _rankable(lengths["relaxed"]):
        fig, ax = axes(size=(6.4, 6.4))
        plot.law_panel(ax, lengths["relaxed"], unit=" / l_tri", title=title + ": relaxed lengths")
        save(fig, "qq_lengths.png")

    pores = {s: _sample(results, "pores", s) for s in ("relaxed", "initial")}
    pores = {s: v for s, v in pores.items() if v is not None}
    if pores:
        fig, ax = axes()
        plot.pore_distribution(ax, pores)
        save(fig, "pores.png")
        if "relaxed" in pores and _rankable(pores["relaxed"]):
            fig, ax = axes(size=(6.4, 6.4))
            plot.law_panel(ax, pores["relaxed"], log=True, unit=" / A0",
                           title=title + ": relaxed pore areas")  # fmt: skip
            save(fig, "qq_pores.png")

    if "degrees.png" in wanted:
        fig, ax = axes()
        plot.degree_distribution(ax, np.concatenate([analysis.degrees(n) for n in networks]))
        save(fig, "degrees.png")

    if "shear_modulus" in results[0]:
        seeds = [r["seed"] for r in results]
        ratio = np.array([r["shear_modulus"]["ratio"] for r in results])
        fig, ax = axes()
        ax.plot(seeds, ratio, "o", label="realization")
        ax.axhline(ratio.mean(), color="k", lw=0.8, ls="--", label=f"mean {ratio.mean():.4g}")
        ax.set_xlabel("seed")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # seeds are integers
        ax.set_ylabel("shear modulus mu / mu0")
        ax.legend(frameon=False)
        save(fig, "modulus.png")
    if "stress_strain" in results[0]:
        fig, ax = axes()
        for r in results:
            ax.plot(r["stress_strain"]["gammas"], r["stress_strain"]["shear_stress"], "o-", ms=3,
                    label=f"seed {r['seed']}")  # fmt: skip
        ax.set_xlabel("shear strain gamma")
        ax.set_ylabel("shear stress sigma_xy")
        ax.legend(frameon=False, fontsize="small")
        save(fig, "stress_strain.png")
    if "failure" in results[0]:
        fig, ax = axes()
        plot.failure(ax, [r["failure"] for r in results], [f"seed {r['seed']}" for r in results],
                     mode=_scene_of(store.scene_text).failure.mode)  # fmt: skip
        save(fig, "failure.png")
    return written


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _draw_sweep(store: Store, folder: Path) -> list[Path]:
    """A sweep store's figures: ``sweep_<measure>.png``, the measure's headline scalar
    (:data:`_HEADLINE`) against the first numeric swept key, mean +- std over the seeds, one
    line per value of the other swept keys; each point's seed count and failed seeds said."""
    from matplotlib.figure import Figure

    scene = _scene_of(store.scene_text)
    done = store.done()
    axes_keys = [key for key, _ in scene.sweep if key != "extra"]
    numeric = [key for key, values in scene.sweep if key != "extra" and _numeric(values)]
    x_key = numeric[0] if numeric else None
    others = [key for key in axes_keys if key != x_key]
    rows = []
    for point in scene.points:
        keys = [f"{point.name}_{realization_key(seed)}" for seed in scene.seeds]
        ok = [key for key in keys if key in done]
        failed = [seed for seed, key in zip(scene.seeds, keys, strict=True) if key not in done]
        scalars = aggregate_scalars(read_results(store, ok)) if ok else {}
        rows.append((point, scalars, len(ok), failed))
    if not any(n for _, _, n, _ in rows):
        raise ParameterError(f"the store at {store.path} holds no successful realization")
    name = store.provenance.get("scene_name") or store.path.stem
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for measure in scene.measure.quantities:
        if measure not in _HEADLINE:
            continue
        path, label = _HEADLINE[measure]
        fig = Figure(figsize=(6.4, 4.8))
        ax = fig.subplots()
        series: dict[tuple, list] = {}
        levels = []
        for point, scalars, n, failed in rows:
            if x_key is not None and x_key not in point.setting:  # an extra point: a level
                levels.append((point, scalars.get(path), n))
                continue
            group = tuple(point.setting.get(key) for key in others)
            series.setdefault(group, []).append((point, scalars.get(path), n, failed))
        notes, colors = [], {}
        for group, items in series.items():
            xs, means, stds = [], [], []
            for i, (point, value, n, failed) in enumerate(items):
                if value is None:
                    continue
                xs.append(float(point.setting[x_key]) if x_key else i)
                means.append(value["mean"])
                stds.append(0.0 if not np.isfinite(value["std"]) else value["std"])
                if failed:
                    notes.append(f"{point.label}: {n} seeds (seeds {', '.join(map(str, failed))} "
                                 "failed)")  # fmt: skip
            text = ", ".join(f"{key} = {v!r}" for key, v in zip(others, group, strict=True))
            drawn = ax.errorbar(xs, means, yerr=stds, marker="o", capsize=3, label=text or None)
            colors[group] = drawn.lines[0].get_color()
            if x_key is None:
                ax.set_xticks(range(len(items)), [item[0].label for item in items],
                              rotation=30, ha="right", fontsize="small")  # fmt: skip
        for point, value, n in levels:  # dashed, in the colour of the series it stands beside
            if value is None:
                continue
            color = colors.get(tuple(point.setting.get(key) for key in others))
            line = ax.axhline(value["mean"], ls="--", lw=1, color=color,
                              label=f"{point.label} ({n} seeds, +- std shaded)")  # fmt: skip
            if np.isfinite(value["std"]):
                ax.axhspan(value["mean"] - value["std"], value["mean"] + value["std"],
                           color=line.get_color(), alpha=0.15)  # fmt: skip
        ax.set_xlabel(x_key or "sweep point")
        ax.set_ylabel(f"{label} ({path})")
        n_seeds = len(scene.seeds)
        ax.set_title(f"{name}: class {scene.network.kind}, mean +- std over {n_seeds} seeds "
                     "per point", fontsize="medium")  # fmt: skip
        if ax.get_legend_handles_labels()[0]:
            ax.legend(frameon=False, fontsize="small")
        if notes:
            fig.text(0.01, -0.02, "; ".join(notes), fontsize="small", wrap=True)
        filename = f"sweep_{measure}.png"
        fig.savefig(folder / filename, dpi=150, bbox_inches="tight")
        written.append(folder / filename)
    return written
