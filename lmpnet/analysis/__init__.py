"""Analysis of relaxed networks: measures and their distributions, pores, fits of four laws.

- :mod:`lmpnet.analysis.measures`: bond lengths, stretches, degrees, pore areas (normalized),
  pooled over an ensemble;
- :mod:`lmpnet.analysis.pores`: the bounded faces of a drawn network, crossings split (shapely);
- :mod:`lmpnet.analysis.laws`: the normal, lognormal, exponential and uniform laws, their
  maximum-likelihood fits and Anderson-Darling cases;
- :mod:`lmpnet.analysis.fits`: QQ data, goodness of fit and the ranking of those laws;
- :mod:`lmpnet.analysis.lammps_io`: a configuration read from a plain LAMMPS run (data file,
  dump), for the same measures.
"""

from lmpnet.analysis.affinity import nonaffinity, nonaffinity_bound
from lmpnet.analysis.fits import (
    CRITERION,
    LAWS,
    MIN_SAMPLE,
    PLOTTING_POSITIONS,
    QQ,
    Fit,
    Ranking,
    check_sample,
    fitted_params,
    goodness_of_fit,
    qq,
    rank,
    spread_problem,
)
from lmpnet.analysis.lammps_io import ATOM_STYLE, read_lammps
from lmpnet.analysis.measures import (
    MEASURES,
    bond_lengths,
    configuration,
    degree_histogram,
    degrees,
    lattice_cell_area,
    pooled,
    pore_areas,
    stretches,
)
from lmpnet.analysis.pores import Faces, count_crossings, faces

__all__ = [
    "ATOM_STYLE",
    "CRITERION",
    "LAWS",
    "MEASURES",
    "MIN_SAMPLE",
    "PLOTTING_POSITIONS",
    "QQ",
    "Faces",
    "Fit",
    "Ranking",
    "bond_lengths",
    "check_sample",
    "configuration",
    "count_crossings",
    "degree_histogram",
    "degrees",
    "faces",
    "fitted_params",
    "goodness_of_fit",
    "lattice_cell_area",
    "nonaffinity",
    "nonaffinity_bound",
    "pooled",
    "pore_areas",
    "qq",
    "rank",
    "read_lammps",
    "spread_problem",
    "stretches",
]
