"""What :func:`lmpnet.run.run_scene` did: :class:`RunReport`, and :class:`Interrupted`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from lmpnet.run.summary import summary_lines, sweep_lines

__all__ = ["Interrupted", "RunReport"]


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
            lines += sweep_lines(self.summary)
        elif self.summary is not None:
            lines.append(f"summary   {', '.join(self.summary['stages_run']) or '-'} (in /summary)")
            lines += summary_lines(self.summary)
        if self.figures:
            lines.append(f"figures   {len(self.figures)} PNG(s) in {self.figures[0].parent}: "
                         f"{' '.join(p.name for p in self.figures)}")  # fmt: skip
        return "\n".join(lines)


def _keys_text(keys: Sequence[str]) -> str:
    """The keys, or for more than 12 the first three and the last (a sweep has hundreds)."""
    if len(keys) > 12:
        return f"{' '.join(keys[:3])} ... {keys[-1]}"
    return " ".join(keys) or "-"


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_scene`: the workers were stopped and the store consolidated;
    the message says what it kept (one line, as ``lmpnet run`` prints it)."""
