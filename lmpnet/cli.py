"""The ``lmpnet`` command.

lmpnet info                 what LAMMPS build is loaded, and from where
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["main"]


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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lmpnet",
        description="Disordered elastic networks relaxed and sheared with LAMMPS.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    info = commands.add_parser(
        "info", help="the LAMMPS build: version, packages, MPI/OpenMP, where it was loaded from"
    )
    info.set_defaults(run=_info)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
