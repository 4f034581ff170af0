"""Networks from elsewhere: LAMMPS data files, edge lists (CSV, ``.npz``) and networkx graphs.

- :mod:`lmpnet.readers.files`: :func:`read` and :func:`read_network`, any format by suffix;
- :mod:`lmpnet.readers.lammps_data`: LAMMPS data files of any atom style with bonds;
- :mod:`lmpnet.readers.edge_list`: ``.npz`` and CSV edge lists, read and written;
- :mod:`lmpnet.readers.reading`: the :class:`Reading` every reader returns, :func:`assemble`
  (where they all end) and :func:`from_networkx`.

The boundary rules (:class:`Boundary`) and what a reader drops: :mod:`lmpnet.assembly`.
"""

from lmpnet.assembly import RULES, Boundary, as_boundary, held_pieces, minimum_images
from lmpnet.readers.edge_list import write_edge_list
from lmpnet.readers.files import FORMATS, read, read_network
from lmpnet.readers.reading import Reading, assemble, from_networkx, sha256

__all__ = [
    "FORMATS",
    "RULES",
    "Boundary",
    "Reading",
    "as_boundary",
    "assemble",
    "from_networkx",
    "held_pieces",
    "minimum_images",
    "read",
    "read_network",
    "sha256",
    "write_edge_list",
]
