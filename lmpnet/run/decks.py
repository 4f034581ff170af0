"""The LAMMPS decks of a scene, to run by hand: what they hold of its protocol, and the files."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from lmpnet.scene import MEASURES, Scene, build_network, plan
from lmpnet.scene.measures import SHEARS
from lmpnet.springs import Springs
from lmpnet.store import realization_key

__all__ = ["deck_protocol", "write_decks"]


def _shears(scene: Scene, stages) -> tuple[list[tuple[str, float, bool]], list[str]]:
    """The sheared relaxations of the modulus and the stress-strain curve, and their notes."""
    shears: list[tuple[str, float, bool]] = []
    notes: list[str] = []
    sheared = [s for s in ("shear_modulus", "stress_strain") if s in stages]
    if sheared and scene.network.params.get("periodic", False):
        notes.append(f"NOT in the deck: {', '.join(sheared)} (a periodic cell is sheared by "
                     "tilting it, which these decks do not do): run it with lmpnet run")
        return shears, notes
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
    return shears, notes


def deck_protocol(scene: Scene) -> tuple[tuple[tuple[str, float, bool], ...], list[str]]:
    """What a scene's deck (:func:`write_decks`) holds of the scene's protocol, and what not.

    Returns:
        ``(shears, notes)``: the sheared relaxations the deck appends after its relaxation
        (``(label, gamma, from_relaxed)``, see :func:`~lmpnet.engines.lammps.write_relax_deck`:
        ``shear_plus``/``shear_minus`` of the modulus, ``strain_001``... of the stress-strain
        curve, by continuation), and one line per stage of the plan saying whether the deck
        runs it, and if not, what does (each measurement's :attr:`Measure.deck
        <lmpnet.scene.measures.Measure.deck>`).
    """
    plan_ = plan(scene)
    stages = plan_.stages
    if "relax" in stages:
        notes = ["in the deck: relax (relax.lmp's minimize, the engine's first attempt: "
                 "the same maxeval, options and start); dumps relax.atoms, relax.bonds"]
    else:
        notes = ["in the deck: no minimize, as in the scene (its measurements need no "
                 "relaxation): the deck evaluates the initial network (run 0) and dumps it"]
    shears, shear_notes = _shears(scene, stages)
    notes += shear_notes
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
    asked = [name for name, m in MEASURES.items() if name in scene.measure.quantities and m.run]
    notes += [MEASURES[name].deck for name in asked if MEASURES[name].deck not in (None, SHEARS)]
    dumps = [name for name in asked if MEASURES[name].deck is None]
    if dumps:
        notes.append(f"NOT in the deck: {', '.join(dumps)} (measured by lmpnet.analysis from "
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
    from lmpnet.engines.lammps import LammpsOptions, write_relax_deck
    from lmpnet.engines.lammps.engine import first_attempt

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
