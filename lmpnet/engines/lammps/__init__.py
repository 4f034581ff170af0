"""The LAMMPS engine (see :mod:`lmpnet.engines.lammps.engine`)."""

from lmpnet.engines.lammps.engine import (
    LammpsOptions,
    evaluate,
    relax,
    run_deck,
    write_relax_deck,
)
from lmpnet.engines.lammps.library import info

__all__ = ["LammpsOptions", "evaluate", "info", "relax", "run_deck", "write_relax_deck"]
