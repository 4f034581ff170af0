"""lmpnet: disordered elastic networks relaxed and sheared with LAMMPS.

The public names are re-exported here; each is defined in the module of its concept.
"""

import logging as _logging

from lmpnet.bending import Bending
from lmpnet.engines.lammps.library import preload_mpi as _preload_mpi
from lmpnet.errors import (
    ConvergenceError,
    LammpsError,
    LammpsNotAvailable,
    NetworkError,
    ParameterError,
)
from lmpnet.generate import make_network
from lmpnet.network import Network
from lmpnet.readers import Boundary, read_network
from lmpnet.relaxation import Relaxed, relax
from lmpnet.springs import Springs
from lmpnet.version import __version__

# Logging is off unless the application turns it on (``lmpnet -v``, or logging.basicConfig):
# a library's loggers get a NullHandler, so Python's last-resort handler prints nothing.
_logging.getLogger("lmpnet").addHandler(_logging.NullHandler())

# The LAMMPS wheel's libmpi.so.12 sits off the loader path: load it now, so that LAMMPS loads
# after `import lmpnet` with no LD_LIBRARY_PATH (see lmpnet.engines.lammps.library).
_preload_mpi()

__all__ = [
    "Bending",
    "Boundary",
    "ConvergenceError",
    "LammpsError",
    "LammpsNotAvailable",
    "Network",
    "NetworkError",
    "ParameterError",
    "Relaxed",
    "Springs",
    "__version__",
    "make_network",
    "read_network",
    "relax",
]
