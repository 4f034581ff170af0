"""Running a scene: its realizations in parallel into a results store, then its ensemble stages.

- :mod:`lmpnet.run.runner`: :func:`run_scene`, what ``lmpnet run`` does;
- :mod:`lmpnet.run.realization`: the realizations as tasks, the worker, their scalars;
- :mod:`lmpnet.run.summary`: :func:`summarize`, :func:`summarize_sweep` and the report's lines;
- :mod:`lmpnet.run.report`: :class:`RunReport`, :class:`Interrupted`;
- :mod:`lmpnet.run.figures`: :func:`draw_figures`;
- :mod:`lmpnet.run.decks`: :func:`write_decks`, :func:`deck_protocol`.

The workers are :mod:`lmpnet.scheduler`'s. Example::

    from lmpnet.run import run_scene
    from lmpnet.scene import load_scene

    report = run_scene(load_scene("quick"), "quick.h5")   # every core; resumes what is there
    print(report.text())
"""

from lmpnet.run.decks import deck_protocol, write_decks
from lmpnet.run.figures import FIGURES, draw_figures
from lmpnet.run.realization import (
    aggregate_scalars,
    read_realization,
    read_results,
    realization_scalars,
)
from lmpnet.run.report import Interrupted, RunReport
from lmpnet.run.runner import run_scene
from lmpnet.run.summary import summarize, summarize_sweep

__all__ = [
    "FIGURES", "Interrupted", "RunReport", "aggregate_scalars", "deck_protocol", "draw_figures",
    "read_realization", "read_results", "realization_scalars", "run_scene", "summarize",
    "summarize_sweep", "write_decks",
]  # fmt: skip
