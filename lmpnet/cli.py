"""The ``lmpnet`` command.

lmpnet scenes [NAME]        the bundled scenes, one line each (NAME: its file and its plan)
lmpnet run SCENE            a scene's realizations, in parallel, into a results store
lmpnet deck SCENE -o DIR    the LAMMPS input of each realization, to run with lmp or mpiexec
lmpnet plot RESULTS.h5      the figures of a store, as PNG files
lmpnet info                 what LAMMPS build is loaded, and from where
lmpnet --version            lmpnet's version; -v before the command logs what happens (stderr)

Also ``python -m lmpnet ...``.

Exit status: 0 success; 1 a realization, a deck or the summary failed (everything else was
done and kept), or the store is another scene's; 2 bad usage, an invalid scene or no such
store (nothing ran); 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import textwrap
from pathlib import Path

__all__ = ["build_parser", "main"]


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown after each option that has one; descriptions and epilogs as written."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if action.default in (None, False) or "default:" in (action.help or ""):
            return action.help or ""
        return super()._get_help_string(action)


def _scene(argument: str):
    """A scene from a path (any existing file) or a bundled name."""
    from lmpnet.scene import load_scene

    return load_scene(Path(argument) if os.path.isfile(argument) else argument)


def _info(args: argparse.Namespace) -> int:
    import lmpnet
    from lmpnet.engines.lammps.library import info

    facts = info()
    yes = {True: "yes", False: "NO"}
    print(f"lmpnet {lmpnet.__version__}")
    print(f"LAMMPS version   {facts['version']}")
    print(f"library          {facts['library']}")
    print(f"python module    {facts['python_module']}")
    print(f"MPI library      {facts['mpi_library']}")
    print(f"MPI support      {yes[facts['mpi_support']]}")
    print(f"OpenMP support   {yes[facts['openmp_support']]}")
    print(f"exceptions       {yes[facts['exceptions']]}")
    for name, present in facts["required_packages"].items():
        print(f"package {name:<8} {yes[present]}")
    for name, present in facts["bond_styles"].items():
        print(f"bond_style {name:<9} {yes[present]}")
    print(f"lmp              {facts['lmp']}")
    print(f"mpiexec          {facts['mpiexec']}")
    print(f"packages ({len(facts['packages'])}): {' '.join(facts['packages'])}")
    return 0 if all(facts["required_packages"].values()) else 1


def _scenes(args: argparse.Namespace) -> int:
    from lmpnet.scene import bundled_scenes, describe_bundled, plan

    if args.name is None:
        names = bundled_scenes()
        width = max(map(len, names))
        for name in names:
            print(f"{name:<{width}}  {describe_bundled(name)}")
        return 0
    scene = _scene(args.name)
    print((scene.source or scene.to_toml()).rstrip())
    print(f"\n# seeds {scene.seeds[0]}..{scene.seeds[-1]}; effects: {', '.join(scene.effects)}")
    print("# stages:\n" + "\n".join(f"#   {line}" for line in plan(scene).describe().splitlines()))
    return 0


def _run(args: argparse.Namespace) -> int:
    from lmpnet.errors import ParameterError
    from lmpnet.run import run_scene

    scene = _scene(args.scene)
    name = f"{scene.name or 'scene'}.h5"
    out = args.out or name
    if Path(out).is_dir():
        raise ParameterError(f"--out {out!r} is a directory; expected the store's run file, "
                             f"e.g. {str(Path(out) / name)!r}")  # fmt: skip
    report = run_scene(scene, out, processes=args.processes, scheduler=args.scheduler,
                       progress=not args.no_progress, resume=not args.no_resume)  # fmt: skip
    print(report.text())
    if not report.figures:
        print(f"\nfigures: lmpnet plot {report.path}")
    return 0 if report.ok else 1


def _deck(args: argparse.Namespace) -> int:
    from lmpnet.engines.lammps.library import lmp_command, mpiexec_command
    from lmpnet.run import deck_protocol, write_decks

    scene = _scene(args.scene)
    seeds = scene.seeds if args.seed is None else [args.seed]
    failed = 0
    written = []
    for seed in seeds:
        try:
            written += write_decks(scene, args.output, [seed])
        except ValueError as error:  # ParameterError, NetworkError: this seed only
            print(f"seed {seed}: no deck: {error}", file=sys.stderr)
            failed += 1
    print(f"wrote {len(written)} deck(s) into {Path(args.output)}/: "
          f"{', '.join(str(p.relative_to(args.output)) for p in written)}")  # fmt: skip
    _, notes = deck_protocol(scene)
    where = Path(args.output) / ("p000" if scene.is_sweep else "") / "PROTOCOL.txt"
    print(f"the scene's protocol (also in {where}{', one per point' if scene.is_sweep else ''}):")
    print("\n".join(f"  {line}" for line in notes))
    if written:
        try:
            lmp = " ".join(lmp_command())
            mpiexec = " ".join(mpiexec_command(2))
        except Exception:  # pragma: no cover - a broken installation: print the plain names
            lmp, mpiexec = "lmp", "mpiexec -n 2"
        folder = shlex.quote(str(written[0]))  # a folder with spaces is one word
        deck = shlex.quote(str(written[0] / "relax.lmp"))
        print(f"run one in its folder (writes relax.atoms, relax.bonds, log.lammps):\n"
              f"    cd {folder} && lmp -in relax.lmp\n"
              f"    cd {folder} && mpiexec -n 2 lmp -in relax.lmp\n"
              f"or from anywhere: lmp -var dir {folder} -in {deck}\n"
              f"(this installation's lmp: {lmp}; mpiexec: {mpiexec})\n"
              "read it: lmpnet.analysis.read_lammps('network.data', 'relax.atoms')")  # fmt: skip
    return 1 if failed else 0


def _plot(args: argparse.Namespace) -> int:
    from lmpnet.errors import ParameterError
    from lmpnet.run import draw_figures

    path = Path(args.results)
    if not path.exists() and not path.with_name(path.name + ".d").is_dir():
        raise ParameterError(f"no store at {path} (make one with `lmpnet run SCENE --out "
                             f"{path}`)")  # fmt: skip
    if path.is_file() and path.read_bytes()[:8] != b"\x89HDF\r\n\x1a\n":
        raise ParameterError(f"RESULTS.h5 = {str(path)!r} is not an HDF5 file (a store is "
                             "the file `lmpnet run` writes)")  # fmt: skip
    folder = Path(args.output) if args.output else path.with_name(f"{path.stem}_figures")
    for file in draw_figures(path, folder):
        print(file)
    return 0


_RUN_EPILOG = """\
examples:
  lmpnet run quick                         the README's quick start: quick.h5
  lmpnet run fig6_modulus_class2 --out modulus.h5 --processes 2
  lmpnet run my_scene.toml --scheduler tcp://127.0.0.1:8786
  lmpnet run quick --out quick.h5          again: computes nothing, rewrites the summary

Each realization is committed to the store when it finishes; a run killed at any moment
leaves a readable store, and the same command resumes it, computing only what is missing
(failed realizations included). A failed realization is recorded with its error
(lmpnet.store.Store(path).failures()) and the others go on. The same seeds give the same
results bit for bit, however they are scheduled. SCENE is a TOML file or a bundled scene
name (lmpnet scenes). A scene with a [sweep] runs every point of its grid over the same seeds
into the one store (keys p000_seed_00000...), summarized per point. Ctrl-C stops the workers,
consolidates the store and says what it kept."""

_DECK_EPILOG = """\
examples:
  lmpnet deck quick -o decks               decks/seed_00000, decks/seed_00001
  lmpnet deck fig5_laws_class3 -o decks --seed 3
  cd decks/seed_00000 && lmp -in relax.lmp
  cd decks/seed_00000 && mpiexec -n 2 lmp -in relax.lmp

Each folder holds network.data, springs.table (table bond styles only) and relax.lmp, exactly
as the LAMMPS engine writes them: on one rank lmp reproduces `lmpnet run` bit for bit (unless
the engine needed recovery attempts, which the deck does not hold). The deck writes
relax.atoms (id type x y z fx fy) and relax.bonds (per bond: atom IDs, length, dx dy, force,
fx fy, energy), which lmpnet.analysis.read_lammps reads (through MDAnalysis)."""

_PLOT_EPILOG = """\
examples:
  lmpnet plot quick.h5                     PNGs into quick_figures/
  lmpnet plot modulus.h5 -o figures/

Drawn for what the store's scene measured, and nothing else: network.png (first realization,
coloured by stretch) always; lengths.png and qq_lengths.png (against the four laws, best
marked) for lengths; stretches.png; pores.png, qq_pores.png; degrees.png (also lengths.png and
degrees.png for statistics); modulus.png; stress_strain.png; failure.png. A sweep's store
gets sweep_<measure>.png: the measured quantity against the swept parameter, mean +- std over
the seeds of each point. A scene that measures "figures" gets them from `lmpnet run` itself,
into RESULTS_figures/."""


def _add_info(command) -> None:
    """The ``info`` command."""
    info = command(
        "info",
        "the LAMMPS build: version, packages, MPI/OpenMP, where it was loaded from",
        "The LAMMPS build lmpnet loads: version, packages (MOLECULE and CLASS2 are required), "
        "MPI and OpenMP support, bond styles, and where the library, lmp and mpiexec are. "
        "Exits 1 if a required package is missing.",
    )
    info.set_defaults(run=_info)


def _add_scenes(command) -> None:
    """The ``scenes`` command."""
    scenes = command(
        "scenes",
        "the bundled scenes, one line each (one per figure and table of the paper, and quick)",
        "List the bundled scenes with a one-line description each, or print one scene's TOML "
        "with its seeds, effects and stages.",
        "examples:\n  lmpnet scenes\n  lmpnet scenes quick > my_scene.toml   (then edit it)",
    )
    scenes.add_argument("name", nargs="?", metavar="NAME", default=None,
                        help="a scene to print, bundled or a file (default: list all)")  # fmt: skip
    scenes.set_defaults(run=_scenes)


def _add_run(command) -> None:
    """The ``run`` command."""
    run = command(
        "run",
        "run a scene's realizations in parallel into a results store (resumable)",
        "Run every realization of SCENE (in parallel on the local cores, or on a Dask "
        "cluster) into the results store RESULTS.h5, with a progress bar, then the ensemble "
        "stages into its /summary, and print a report.",
        _RUN_EPILOG,
    )
    run.add_argument("scene", metavar="SCENE", help="a scene file (.toml) or a bundled name")
    run.add_argument("--out", "-o", metavar="RESULTS.h5", default=None,
                     help="the store's run file (default: SCENE_NAME.h5 here)")  # fmt: skip
    run.add_argument("--processes", "-p", metavar="P", type=int, default=None,
                     help="local worker processes (default: every core, "
                     f"{os.cpu_count()} here); 1 runs in this process")  # fmt: skip
    run.add_argument("--scheduler", metavar="ADDRESS", default=None,
                     help="run on the Dask cluster of this scheduler, e.g. tcp://host:8786 "
                     "(needs lmpnet[dask]); --processes is then ignored")  # fmt: skip
    run.add_argument("--no-resume", action="store_true",
                     help="start afresh: a store already at RESULTS.h5 is moved aside to "
                     "RESULTS.h5.replaced-DATE-TIME (its parts with it; nothing is deleted) and "
                     "every realization is computed (default: resume, skipping what the store "
                     "holds, if its scene is the same once parsed)")  # fmt: skip
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(run=_run)


def _add_deck(command) -> None:
    """The ``deck`` command."""
    deck = command(
        "deck",
        "write the LAMMPS input of each realization, to run with lmp or mpiexec",
        "Write, for each realization of SCENE, a folder DIR/seed_XXXXX with network.data, "
        "springs.table (table bond styles) and relax.lmp: the relaxation as the LAMMPS engine "
        "runs it, for `lmp -in relax.lmp` or `mpiexec -n P lmp -in relax.lmp`.",
        _DECK_EPILOG,
    )
    deck.add_argument("scene", metavar="SCENE", help="a scene file (.toml) or a bundled name")
    deck.add_argument("--output", "-o", metavar="DIR", required=True,
                      help="folder for the decks (made if needed)")  # fmt: skip
    deck.add_argument("--seed", type=int, metavar="S", default=None,
                      help="only the realization of seed S (default: every seed)")  # fmt: skip
    deck.set_defaults(run=_deck)


def _add_plot(command) -> None:
    """The ``plot`` command."""
    plot = command(
        "plot",
        "draw the figures of a results store as PNG files",
        "Draw the figures of the realizations in a results store (written by `lmpnet run`).",
        _PLOT_EPILOG,
    )
    plot.add_argument("results", metavar="RESULTS.h5", help="the store's run file")
    plot.add_argument("--output", "-o", metavar="DIR", default=None,
                      help="folder for the PNGs (default: RESULTS_figures beside it)")  # fmt: skip
    plot.set_defaults(run=_plot)


def build_parser() -> argparse.ArgumentParser:
    """The ``lmpnet`` command's parser: one sub-command per ``_add_NAME``."""
    parser = argparse.ArgumentParser(
        prog="lmpnet",
        description="Disordered elastic networks relaxed and sheared with LAMMPS.",
        epilog="Run `lmpnet COMMAND --help` for each command's options and examples.\n"
        "quick start:  lmpnet run quick && lmpnet plot quick.h5",
        formatter_class=_Formatter,
    )
    import lmpnet

    parser.add_argument("--version", action="version", version=f"lmpnet {lmpnet.__version__}")
    parser.add_argument("--verbose", "-v", action="count", default=0,
                        help="log what lmpnet does to stderr as it happens (the LAMMPS engine's "
                        "recovery attempts, store repairs); -vv adds every relaxation")  # fmt: skip
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def command(name, help_, description, epilog=None):
        return commands.add_parser(name, help=help_, description=textwrap.fill(description, 92),
                                   epilog=epilog, formatter_class=_Formatter)  # fmt: skip

    for add in (_add_info, _add_scenes, _add_run, _add_deck, _add_plot):
        add(command)
    return parser


def _logging(verbose: int) -> None:
    """``-v``: the ``lmpnet`` loggers at INFO to stderr; ``-vv``: DEBUG. Off by default."""
    import logging

    if not verbose:
        return
    logger = logging.getLogger("lmpnet")
    logger.setLevel(logging.INFO if verbose == 1 else logging.DEBUG)
    if not any(getattr(h, "_lmpnet_cli", False) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s: %(message)s",
                                               "%H:%M:%S"))  # fmt: skip
        handler._lmpnet_cli = True
        logger.addHandler(handler)


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from lmpnet.errors import ParameterError

    _logging(args.verbose)

    try:
        return args.run(args)
    except ParameterError as error:  # an invalid scene or argument: nothing ran
        print(f"lmpnet {args.command}: error: {error}", file=sys.stderr)
        return 2
    except (OSError, ValueError, ImportError) as error:
        # No such store or scene file, a store of another scene, no Dask (or its scheduler).
        print(f"lmpnet {args.command}: error: {error}", file=sys.stderr)
        return 2 if isinstance(error, FileNotFoundError) else 1
    except KeyboardInterrupt as error:
        if args.command == "run":
            said = str(error) or (
                "interrupted; the store keeps every realization that finished: the same "
                "command resumes it"
            )
            print(f"\nlmpnet run: {said}", file=sys.stderr)  # one line, no traceback
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
