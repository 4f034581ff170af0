"""Scenes: one study in a TOML file, checked against a declared schema, and the plan that runs it.

- :mod:`lmpnet.scene.schema`: the sections, one declared dataclass each (:func:`schema` lists
  every key); the format is described there and in ``docs/scenes.md``;
- :mod:`lmpnet.scene.measures`: the measurements, one declaration each (:data:`MEASURES`);
- :mod:`lmpnet.scene.grid`: a ``[sweep]``'s grid of points;
- :mod:`lmpnet.scene.core`: :class:`Scene`, the checks across sections, :func:`build_network`;
- :mod:`lmpnet.scene.loading`: :func:`load_scene`, the bundled scenes;
- :mod:`lmpnet.scene.plan`: :func:`plan` and :func:`run_realization`.
"""

from lmpnet.scene.core import EFFECTS, Scene, build_network
from lmpnet.scene.grid import SweepPoint
from lmpnet.scene.loading import bundled_scenes, describe_bundled, load_scene
from lmpnet.scene.measures import MEASURES, Measure
from lmpnet.scene.plan import STAGES, Plan, plan, run_realization
from lmpnet.scene.schema import (
    COLLAPSED_RULES,
    COLLAPSED_TOLERANCE,
    LAMMPS_KEYS,
    SECTIONS,
    BendingSection,
    EngineSection,
    FailureSection,
    FileSection,
    LawSection,
    MeasureSection,
    NetworkSection,
    ShearSection,
    class_parameters,
    schema,
)

__all__ = [
    "COLLAPSED_RULES", "COLLAPSED_TOLERANCE", "EFFECTS", "LAMMPS_KEYS", "MEASURES", "SECTIONS",
    "STAGES", "BendingSection", "EngineSection", "FailureSection", "FileSection", "LawSection",
    "Measure", "MeasureSection", "NetworkSection", "Plan", "Scene", "ShearSection", "SweepPoint",
    "build_network", "bundled_scenes", "class_parameters", "describe_bundled", "load_scene",
    "plan", "run_realization", "schema",
]  # fmt: skip
