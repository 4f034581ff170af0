"""The realizations of a scene as tasks, the worker that runs one, and their scalars.

A task is ``(key, scene text, seed)`` (:func:`tasks`): workers get the scene's text, load it
once (:func:`scene_of`) and return an outcome ``(status, value, seconds)`` (:func:`realize`),
plain arrays or the error as text, which always pickles.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from lmpnet.errors import ConvergenceError
from lmpnet.scene import Scene, SweepPoint, load_scene, plan, run_realization
from lmpnet.scheduler import failure_info
from lmpnet.store import Realization, Store, realization_key

__all__ = ["Task", "aggregate_scalars", "point_key", "point_scene", "read_realization",
           "read_results", "realization_of", "realization_scalars", "realize", "scene_of",
           "tasks"]  # fmt: skip

Task = tuple[str, str, int]
"""One realization to compute: ``(key, scene text, seed)``; its outcome comes back by key."""

_SCENES: dict[str, Scene] = {}


def scene_of(text: str) -> Scene:
    """The scene of ``text``, loaded once per process."""
    if text not in _SCENES:
        _SCENES[text] = load_scene(text)
    return _SCENES[text]


def realization_of(text: str, seed: int) -> dict[str, Any]:
    """``run_realization(scene, plan(scene), seed)`` of the scene ``text`` (loaded once per
    process), errors raised: the task of :func:`lmpnet.ensemble.map_tasks` for a scene's
    realizations in memory (a worker imports it by name, from a module the fork server has
    preloaded)."""
    scene = scene_of(text)
    return run_realization(scene, plan(scene), seed)


def realize(text: str, seed: int) -> tuple[str, dict[str, Any], float]:
    """One realization in a worker: ``("ok", result, seconds)`` or ``("failed", error, seconds)``.

    Errors come back as plain text (:func:`lmpnet.scheduler.failure_info`), and the state a
    non-converged relaxation reached as ``reached`` (positions, residual, force norm).
    """
    t = time.perf_counter()
    try:
        scene = scene_of(text)
        return "ok", run_realization(scene, plan(scene), seed), time.perf_counter() - t
    except Exception as error:
        info: dict[str, Any] = failure_info(error)
        result = getattr(error, "result", None) if isinstance(error, ConvergenceError) else None
        if result is not None:
            info["reached"] = {"positions": result.positions, "residual": result.residual,
                               "force_norm": result.force_norm}  # fmt: skip
        return "failed", info, time.perf_counter() - t


def point_key(point: SweepPoint, seed: int) -> str:
    """The store key of a sweep point's realization: ``p003_seed_00007``."""
    return f"{point.name}_{realization_key(seed)}"


def point_scene(scene: Scene, key: str) -> Scene:
    """The scene a realization ``key`` of ``scene``'s store ran: a sweep's point's (by the
    key's ``pNNN`` prefix, :func:`point_key`), else ``scene`` itself."""
    if not scene.is_sweep:
        return scene
    name = key.partition("_")[0]
    for point in scene.points:
        if point.name == name:
            return point.scene
    raise KeyError(f"{key!r} names no point of the sweep ({len(scene.points)} points)")


def tasks(scene: Scene, text: str) -> list[Task]:
    """Every realization of ``scene`` as ``(key, text, seed)``: by seed, or by point and seed
    (a sweep: ``p000_seed_00000``, each point's own scene text)."""
    if not scene.is_sweep:
        return [(realization_key(seed), text, seed) for seed in scene.seeds]
    return [(point_key(point, seed), point.scene.to_toml(), seed)
            for point in scene.points for seed in scene.seeds]  # fmt: skip


def read_realization(store: Store, key: str) -> Realization:
    """Realization ``key`` of ``store``, knowing the law, engine and tolerance of its scene (a
    sweep: its point's), which a relax stage written before it recorded them needs for
    :meth:`~lmpnet.store.Realization.relaxed`.

    The store keeps its scene as text and does not read it (the scene is a floor above it).
    """
    realization = store.read_realization(key)
    try:
        scene = point_scene(scene_of(store.scene_text), key)
    except (ValueError, KeyError, OSError):
        return realization
    setting = {"law": scene.law.name, "engine": scene.engine.name, "ftol": scene.engine.ftol}
    return replace(realization, relax_setting=setting)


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
        std = float(values.std(ddof=1)) if values.size > 1 else math.nan
        out[path] = {"mean": float(values.mean()), "std": std, "n": int(values.size)}
    return out
