"""Running a scene: its realizations in parallel into a results store, then its ensemble stages.

:func:`run_scene` is what ``lmpnet run`` does (the steps are described in ``docs/scenes.md``,
"Running a scene"):

1. the :class:`~lmpnet.store.Store` at ``store_path`` is created with the scene's text and the
   run's provenance, or opened to resume (a store of another scene is refused; the
   realizations it holds are skipped; failures are computed again);
2. each missing realization (:func:`lmpnet.run.realization.tasks`) runs in a worker of
   :mod:`lmpnet.scheduler` (in this process, local workers, or a Dask cluster) and
   is committed by this process as soon as it comes back; a failure is committed as one;
3. the ensemble stages (:func:`lmpnet.run.summarize`) run on what the store holds, then the
   store is consolidated and, when the scene measures ``figures``, its PNGs drawn.

Every realization depends on its seed only, so the same seeds give the same results bit for
bit in one process, in a pool or on a cluster, in any order, resumed or not.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from lmpnet import readers
from lmpnet import scheduler as _scheduler
from lmpnet.budget import check_disk
from lmpnet.errors import ParameterError
from lmpnet.records import mapping_to_record, summary_to_mapping
from lmpnet.run.figures import draw_figures
from lmpnet.run.realization import realize, tasks
from lmpnet.run.report import Interrupted, RunReport
from lmpnet.run.summary import summaries
from lmpnet.scene import Plan, Scene, load_scene, plan
from lmpnet.store import Store

__all__ = ["run_scene"]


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


def _check_budget(scene: Scene, plan_: Plan, store_path, processes: int) -> None:
    """Refuse a run past this machine's memory (a realization per worker) or the store's disk."""
    scene.check_memory(processes=min(processes, scene.network.realizations))
    nodes, edges = scene.size()
    what = f"network.realizations = {scene.network.realizations}"
    check_disk(what, store_path, scene.network.realizations, nodes, edges,
               len(plan_.realization_stages))  # fmt: skip


def _refuse(scene: Scene, store_path) -> None:
    """ParameterError for a run under mpiexec with several ranks, or a folder as the store."""
    from lmpnet.engines.lammps import parallel

    if parallel.launched() and parallel.size() > 1:
        raise ParameterError(
            f"run_scene under mpiexec ({parallel.size()} ranks): a scene's realizations are "
            "spread over processes or a Dask cluster, each one a serial LAMMPS run; to run one "
            "large network on MPI ranks, call lmpnet.relax / lmpnet.shear from a script under "
            "mpiexec (README, Scale and MPI)"
        )
    if Path(store_path).is_dir():
        raise ParameterError(
            f"store_path = {str(store_path)!r} is a directory; expected the store's run file, "
            f"e.g. {str(Path(store_path) / ((scene.name or 'scene') + '.h5'))!r}"
        )


def _open_store(scene: Scene, plan_: Plan, store_path, resume: bool, text: str):
    """The store, created or opened to resume (same scene, same network file), repaired; and
    where ``resume=False`` moved the store that was there."""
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
    return store, replaced


def _commit(store: Store, key: str, seed: int, outcome: tuple) -> str | None:
    """Write one outcome to the store; the error message of a failure, else None."""
    status, value, seconds = outcome
    if status == "ok":
        arrays, attrs = mapping_to_record(value)
        store.write_realization(key, arrays, {**attrs, "seconds": seconds})
        return None
    reached = value.pop("reached", {})
    arrays = {f"reached/{name}": v for name, v in reached.items() if isinstance(v, np.ndarray)}
    attrs = {"seed": seed, "seconds": seconds}
    attrs.update({f"reached/{name}": v for name, v in reached.items()
                  if not isinstance(v, np.ndarray)})  # fmt: skip
    store.write_failure(key, value, attrs, arrays)
    return value["error"]


def _interrupted(store: Store, keys: set, computed: int) -> Interrupted:
    """Ctrl-C: consolidate what came back, and say what the store keeps."""
    kept = len(store.done() & keys)
    try:
        store.consolidate()
        where = f"consolidated in {store.path}"
    except Exception as error:  # pragma: no cover - a second problem: say where the parts are
        where = f"in {store.parts} (not consolidated: {error})"
    return Interrupted(f"interrupted: the store keeps {kept} of {len(keys)} realizations "
                       f"({computed} from this run), {where}; the same command resumes "
                       "it")  # fmt: skip


def _compute(store: Store, scene: Scene, all_tasks, missing, processes, scheduler, progress):
    """Run ``missing`` and commit each outcome as it comes: ``(computed, failed, timings)``."""
    seed_of = {key: seed for key, _, seed in all_tasks}
    outcomes = _scheduler.outcomes(realize, missing, processes, scheduler)
    computed, failed, timings = set(), {}, {}
    bar = tqdm(total=len(all_tasks), initial=len(all_tasks) - len(missing),
               desc=scene.name or "scene", unit="realization", disable=not progress)  # fmt: skip
    try:
        _scheduler.CTRL_C.install()
        for key, outcome in outcomes:
            _scheduler.CTRL_C.check()
            timings[key] = outcome[2]
            error = _commit(store, key, seed_of[key], outcome)
            if error is None:
                computed.add(key)
            else:
                failed[key] = error
            bar.update()
            bar.set_postfix(failed=len(failed), refresh=False)
    except KeyboardInterrupt:
        bar.close()
        outcomes.close()  # the workers are stopped
        raise _interrupted(store, set(seed_of), len(computed)) from None
    finally:
        _scheduler.CTRL_C.restore()
        bar.close()
        outcomes.close()
    return computed, failed, timings


def _summary(scene, plan_, store, all_tasks, figures_folder):
    """Summarize, consolidate, draw: ``(summary, error, figures, seconds of each)``."""
    t1 = time.perf_counter()
    summary, summary_error = None, None
    try:
        summary = summaries(scene, plan_, store, all_tasks)
        if summary is not None:
            arrays, attrs = mapping_to_record(summary_to_mapping(summary))
            ok_keys = sorted(store.done() & {key for key, _, _ in all_tasks})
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
    seconds = {"summary": t2 - t1, "consolidate": t3 - t2, "figures": time.perf_counter() - t3}
    return summary, summary_error, figures, seconds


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
    t0 = time.perf_counter()
    processes = _scheduler.check_processes(processes)
    _refuse(scene, store_path)
    plan_ = plan(scene)
    _check_budget(scene, plan_, store_path, processes)  # before a store or a key is made
    text = scene.source or scene.to_toml()
    store, replaced = _open_store(scene, plan_, store_path, resume, text)
    all_tasks = tasks(scene, text)
    done = store.done()
    skipped = tuple(key for key, _, _ in all_tasks if key in done)
    missing = [task for task in all_tasks if task[0] not in done]
    processes = max(1, min(processes, len(missing)))
    computed, failed, timings = _compute(store, scene, all_tasks, missing, processes, scheduler,
                                         progress)  # fmt: skip
    t1 = time.perf_counter()
    summary, summary_error, figures, seconds = _summary(scene, plan_, store, all_tasks,
                                                        figures_folder)  # fmt: skip
    order = [key for key, _, _ in all_tasks]
    return RunReport(
        path=store.path,
        scene=scene.name,
        seeds=scene.seeds,
        computed=tuple(k for k in order if k in computed),
        skipped=skipped,
        failed={k: failed[k] for k in order if k in failed},
        timings={k: timings[k] for k in order if k in timings},
        stage_timings={"realizations": t1 - t0, **seconds, "total": time.perf_counter() - t0},
        runner=_scheduler.runner(scheduler, processes),
        summary=summary,
        summary_error=summary_error,
        repaired=tuple(store.repaired),
        figures=figures,
        points=len(scene.points) if scene.is_sweep else 0,
        replaced=replaced,
    )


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
