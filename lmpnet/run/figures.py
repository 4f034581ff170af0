"""The figures of a store, as PNG files: each measurement's (its declared
:attr:`~lmpnet.scene.measures.Measure.figures`), or a sweep's headline scalars per point."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from lmpnet import analysis, plot
from lmpnet.errors import ParameterError
from lmpnet.records import stage_network
from lmpnet.run.realization import aggregate_scalars, point_key, read_results, scene_of
from lmpnet.run.summary import HEADLINE
from lmpnet.scene import MEASURES, Scene
from lmpnet.scene.measures import Figure
from lmpnet.store import Store

__all__ = ["FIGURES", "Drawing", "draw_figures"]

FIGURES: Mapping[str, tuple[str, ...]] = MappingProxyType({
    name: tuple(f if isinstance(f, str) else f.filename for f in m.figures)
    for name, m in MEASURES.items() if m.figures
})  # fmt: skip
"""The figures of each measurement (``measure.quantities``) that has any; ``network.png`` (the
first realization) is drawn for every store. ``rigidity`` has none (its numbers are in the
summary); a QQ figure is left out when its sample is constant (nothing to rank)."""

_DECLARED = {f.filename: f for m in MEASURES.values() for f in m.figures
             if isinstance(f, Figure)}  # fmt: skip
"""Every declared figure, by file name, in the order of the declarations."""


@dataclass
class Drawing:
    """What a figure is drawn from: a store's realizations, read back, and its scene.

    Attributes:
        results: the realizations (:func:`lmpnet.run.read_results`), by seed.
        scene: the store's scene.
        name: the scene's name (or the store's stem).
        title: ``name: class K, R realization(s)``.
    """

    results: list[dict[str, Any]]
    scene: Scene
    name: str
    title: str

    @cached_property
    def seeds(self) -> list[int]:
        return [r["seed"] for r in self.results]

    @cached_property
    def networks(self):
        """The realizations' networks (their ``generate`` stage)."""
        return [stage_network(r["generate"]) for r in self.results]

    @cached_property
    def relaxed(self) -> bool:
        """Every realization was relaxed."""
        return all("relax" in r for r in self.results)

    @cached_property
    def pairs(self):
        """``(network, relaxed positions)`` of each realization (relaxed ones only)."""
        return [(n, r["relax"]["positions"]) for n, r in zip(self.networks, self.results,
                                                               strict=True)]  # fmt: skip

    @cached_property
    def lengths(self) -> dict[str, np.ndarray]:
        """The pooled bond lengths: ``initial``, and ``relaxed`` when relaxed."""
        initial = np.concatenate([analysis.bond_lengths(n) for n in self.networks])
        if not self.relaxed:
            return {"initial": initial}
        relaxed = np.concatenate([analysis.bond_lengths(n, x) for n, x in self.pairs])
        return {"relaxed": relaxed, "initial": initial}

    def samples(self, measure: str) -> dict[str, np.ndarray]:
        """A stored sample pooled over the realizations: ``{"relaxed", "initial"}`` as kept."""
        first = self.results[0].get(measure, {})
        return {s: np.concatenate([r[measure][s] for r in self.results])
                for s in ("relaxed", "initial") if s in first}  # fmt: skip


def _network_figure(d: Drawing, save) -> None:
    """``network.png``: the first realization, relaxed, coloured by stretch (else initial)."""
    from matplotlib.figure import Figure as Canvas

    r, net = d.results[0], d.networks[0]
    first = (f"{d.name}: class {r['generate']['kind']}, seed {r['seed']}, "
             f"{d.scene.law.name}")  # fmt: skip
    fig = Canvas(figsize=(8.0, 8.0))
    ax = fig.subplots()
    ax.set_title(first + (", relaxed" if d.relaxed else ", initial"), fontsize="medium")
    # Thin edges scaled to the network's size, so that a paper-size network stays readable.
    width = float(np.clip(25.0 / np.sqrt(net.n_edges), 0.08, 0.8))
    if d.relaxed:
        x = d.pairs[0][1]
        stretch = analysis.stretches(net, x) if np.all(net.l0 > 0) else None
        plot.network(ax, net, x, color_by=stretch, colorbar="stretch l1 / l0", linewidth=width)
    else:
        plot.network(ax, net, linewidth=width)
    ax.legend(loc="upper right", fontsize="small", markerscale=4, framealpha=0.8)  # held nodes
    save(fig, "network.png")


def draw_figures(store: Store | str | os.PathLike, folder: str | os.PathLike) -> list[Path]:
    """Draw the figures of what a store's scene measured, as PNG files (:mod:`lmpnet.plot`).

    The scene's ``measure.quantities`` decide what is drawn (:data:`FIGURES`), each from the
    stored arrays only; nothing the scene did not measure is drawn. ``network.png`` (the first
    realization, relaxed, edges coloured by stretch ``l1 / l0``; the initial network if nothing
    was relaxed) is drawn always; then each measurement's declared figures
    (:attr:`Measure.figures <lmpnet.scene.measures.Measure.figures>`): pooled histograms of
    lengths and stretches, QQ panels against the four laws, pore areas, degrees, ``mu / mu0``
    per realization, the stress-strain curves, the loadings to failure.
    A sweep's store gets ``sweep_<measure>.png`` instead (:func:`_draw_sweep`).

    Args:
        store: a :class:`~lmpnet.store.Store` or its path.
        folder: where the PNGs go (made if needed).

    Returns:
        The files written.

    Raises:
        ParameterError: the store holds no successful realization.
    """
    from matplotlib.figure import Figure as Canvas

    store = store if isinstance(store, Store) else Store(store)
    scene = scene_of(store.scene_text)
    if scene.is_sweep:
        return _draw_sweep(store, scene, Path(folder))
    results = read_results(store)
    if not results:
        raise ParameterError(f"the store at {store.path} holds no successful realization")
    name = store.provenance.get("scene_name") or store.path.stem
    title = f"{name}: class {results[0]['generate']['kind']}, {len(results)} realization(s)"
    d = Drawing(results, scene, name, title)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []

    def save(fig, filename):
        fig.savefig(folder / filename, dpi=150, bbox_inches="tight")
        written.append(folder / filename)

    _network_figure(d, save)
    wanted = {f for m in scene.measure.quantities for f in FIGURES.get(m, ())}
    for filename, figure in _DECLARED.items():
        if filename not in wanted:
            continue
        fig = Canvas(figsize=figure.size)
        ax = fig.subplots()
        ax.set_title(title, fontsize="medium")
        if figure.draw(ax, d):
            save(fig, filename)
    return written


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _sweep_rows(store: Store, scene: Scene) -> list[tuple]:
    """``(point, scalars, seeds that succeeded, seeds that failed)`` of each point."""
    done, rows = store.done(), []
    for point in scene.points:
        keys = [point_key(point, seed) for seed in scene.seeds]
        ok = [key for key in keys if key in done]
        failed = [seed for seed, key in zip(scene.seeds, keys, strict=True) if key not in done]
        scalars = aggregate_scalars(read_results(store, ok)) if ok else {}
        rows.append((point, scalars, len(ok), failed))
    if not any(n for _, _, n, _ in rows):
        raise ParameterError(f"the store at {store.path} holds no successful realization")
    return rows


def _draw_series(ax, series, x_key, others) -> tuple[list[str], dict]:
    """One line (mean +- std) per value of the other swept keys; notes of failed seeds."""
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
    return notes, colors


def _draw_levels(ax, levels, colors, others) -> None:
    """The extra points beside the grid: dashed, in the colour of the series beside them."""
    for point, value, n in levels:
        if value is None:
            continue
        color = colors.get(tuple(point.setting.get(key) for key in others))
        line = ax.axhline(value["mean"], ls="--", lw=1, color=color,
                          label=f"{point.label} ({n} seeds, +- std shaded)")  # fmt: skip
        if np.isfinite(value["std"]):
            ax.axhspan(value["mean"] - value["std"], value["mean"] + value["std"],
                       color=line.get_color(), alpha=0.15)  # fmt: skip


def _draw_sweep(store: Store, scene: Scene, folder: Path) -> list[Path]:
    """A sweep store's figures: ``sweep_<measure>.png``, the measure's headline scalar
    (:data:`~lmpnet.run.summary.HEADLINE`) against the first numeric swept key, mean +- std
    over the seeds, one line per value of the other swept keys; each point's seed count and
    failed seeds said."""
    from matplotlib.figure import Figure as Canvas

    numeric = [key for key, values in scene.sweep if key != "extra" and _numeric(values)]
    x_key = numeric[0] if numeric else None
    others = [key for key, _ in scene.sweep if key not in ("extra", x_key)]
    rows = _sweep_rows(store, scene)
    name = store.provenance.get("scene_name") or store.path.stem
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for measure in (m for m in scene.measure.quantities if m in HEADLINE):
        path, label = HEADLINE[measure]
        fig = Canvas(figsize=(6.4, 4.8))
        ax = fig.subplots()
        series: dict[tuple, list] = {}
        levels = []
        for point, scalars, n, failed in rows:
            if x_key is not None and x_key not in point.setting:  # an extra point: a level
                levels.append((point, scalars.get(path), n))
                continue
            group = tuple(point.setting.get(key) for key in others)
            series.setdefault(group, []).append((point, scalars.get(path), n, failed))
        notes, colors = _draw_series(ax, series, x_key, others)
        _draw_levels(ax, levels, colors, others)
        ax.set_xlabel(x_key or "sweep point")
        ax.set_ylabel(f"{label} ({path})")
        ax.set_title(f"{name}: class {scene.network.kind}, mean +- std over "
                     f"{len(scene.seeds)} seeds per point", fontsize="medium")  # fmt: skip
        if ax.get_legend_handles_labels()[0]:
            ax.legend(frameon=False, fontsize="small")
        if notes:
            fig.text(0.01, -0.02, "; ".join(notes), fontsize="small", wrap=True)
        fig.savefig(folder / f"sweep_{measure}.png", dpi=150, bbox_inches="tight")
        written.append(folder / f"sweep_{measure}.png")
    return written
