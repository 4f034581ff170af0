"""The units and meaning of every quantity lmpnet stores (the ``units`` of a results store).

lmpnet's units are those of the network: lengths in the lattice spacing ``l_tri``, spring
constants in ``k`` (energy per length squared), so forces are ``k l_tri``, energies
``k l_tri^2``, and a stress (and a shear modulus) is an energy per area: ``k`` in 2D,
``k / l_tri`` in 3D. Pore areas are over ``A0 = sqrt(3)/4 l_tri^2`` (one triangle of the regular
lattice); strains, stretches, counts and ratios are dimensionless (``"1"``).

:func:`describe` gives ``(units, description)`` for a stored name such as
``"relax/positions"`` or ``"pool/modulus/mu"`` (the last components decide; a pooled sample
has the units of what it pools). The store writes them as attributes: each dataset gets
``units`` and ``description``; a group's scalar attributes are described by the group's JSON
attributes ``units_of`` and ``description_of`` (``{name: ...}``).
"""

from __future__ import annotations

__all__ = ["LENGTH", "STRESS", "describe"]

LENGTH = "l_tri"
FORCE = "k l_tri"
ENERGY = "k l_tri^2"
STRESS = "k (2D); k / l_tri (3D)"
AREA = "l_tri^2 (2D); l_tri^3, a volume (3D)"
ONE = "1"
TEXT = "text"

_STRESS_TENSOR = "stress tensor sigma (d, d), virial, tension positive"

# name -> (units, description); "stage/name" entries win over "name" entries.
_UNITS: dict[str, tuple[str, str]] = {
    # the network (generate)
    "generate/positions": (LENGTH, "initial node positions (N, d)"),
    "generate/held_positions": (LENGTH, "where the held nodes are held, one row per held node"),
    "generate/edges": (ONE, "node indices (i, j) of each spring (E, 2)"),
    "generate/images": (ONE, "periodic cell shift of each spring's second node (E, 2)"),
    "generate/boundary": (ONE, "held (boundary) node mask (N,)"),
    "generate/k": ("k", "spring constant of each edge (E,)"),
    "generate/l0": (LENGTH, "initial length l0 of each edge (E,)"),
    "generate/rest_length": (LENGTH, "rest length lt of each edge (E,)"),
    "generate/stiffness_disorder": (ONE, "D = 1 (stiffness k / l0) per edge, else D = l0 (E,)"),
    "generate/angles": (ONE, "node indices (i, c, j) of each angle spring, c its vertex"),
    "generate/bending_k": ("k l_tri^2 / rad^2", "bending stiffness kb of each angle"),
    "generate/theta0": ("rad", "rest angle of each angle spring"),
    "generate/area": (AREA, "the cell's area A (the stress divides by it)"),
    "generate/cell": (LENGTH, "the cell: lower corner then upper corner"),
    "generate/l_tri": (LENGTH, "the lattice spacing (the length unit)"),
    "generate/tilt": (LENGTH, "the periodic cell's tilt"),
    "generate/n_nodes": (ONE, "number of nodes"),
    "generate/n_edges": (ONE, "number of springs"),
    "generate/seed": (ONE, "the random seed"),
    "generate/kind": (TEXT, "the network class"),
    # the relaxation
    "relax/positions": (LENGTH, "relaxed node positions (N, d)"),
    "relax/bond_forces": (FORCE, "tension t = de/dl of each spring, positive when stretched"),
    "relax/log": (TEXT, "the LAMMPS log"),
    "relax/energy": (ENERGY, "total spring energy"),
    "relax/force_norm": (FORCE, "2-norm of the interior force vector"),
    "relax/residual": (FORCE, "largest force on an interior node"),
    "relax/error_bound": (LENGTH, "rigorous bound on |x - x*|_2 (force_norm / mu)"),
    "relax/iterations": (ONE, "minimizer iterations"),
    "relax/evaluations": (ONE, "force evaluations"),
    "relax/converged": (ONE, "force_norm <= ftol"),
    "relax/stop_reason": (TEXT, "why the engine stopped"),
    "relax/law": (TEXT, "the spring law relaxed"),
    "relax/engine": (TEXT, "the engine that relaxed it"),
    "relax/ftol": (FORCE, "the tolerance asked for on force_norm"),
    "relax/gamma": (ONE, "simple-shear strain of the boundary (0: a plain relaxation)"),
    "relax/network_tilt": (LENGTH, "the periodic cell's tilt of a sheared state"),
    # samples (a pooled sample has the same units)
    "lengths/relaxed": (LENGTH, "relaxed bond lengths l1"),
    "lengths/initial": (LENGTH, "initial bond lengths l0"),
    "stretches/relaxed": (ONE, "stretches l1 / l0"),
    "pores/relaxed": ("A0", "relaxed pore areas over A0 = sqrt(3)/4 l_tri^2"),
    "pores/initial": ("A0", "initial pore areas over A0 = sqrt(3)/4 l_tri^2"),
    "degrees/degrees": (ONE, "node degrees"),
    "degrees/histogram": (ONE, "number of nodes of each degree"),
    # the shear modulus
    "shear_modulus/mu": (STRESS, "shear modulus (central difference of sigma_xy)"),
    "shear_modulus/mu0": (STRESS, "the unstressed regular lattice's modulus (sqrt(3) k / 4 in 2D)"),
    "shear_modulus/ratio": (ONE, "mu / mu0"),
    "shear_modulus/gamma": (ONE, "strain step of the central difference"),
    "shear_modulus/error_bound": (STRESS, "bound on the modulus's solver error"),
    "shear_modulus/stress_plus": (STRESS, _STRESS_TENSOR + " at +gamma"),
    "shear_modulus/stress_minus": (STRESS, _STRESS_TENSOR + " at -gamma"),
    "shear_modulus/verdict": (TEXT, "rigid or floppy (lmpnet.rigidity.classify_modulus)"),
    "shear_modulus/verdict_reason": (TEXT, "why"),
    "modulus/mu": (STRESS, "shear modulus of each realization"),
    "modulus/ratio": (ONE, "mu / mu0 of each realization"),
    "modulus/floppy": (ONE, "the realization's modulus is a floppy network's"),
    "modulus/mean": (STRESS, "mean shear modulus"),
    "modulus/std": (STRESS, "standard deviation of the shear modulus (ddof 1)"),
    # the stress-strain curve
    "stress_strain/gammas": (ONE, "shear strains"),
    "stress_strain/stresses": (STRESS, _STRESS_TENSOR + " at each strain (n, d, d)"),
    "stress_strain/shear_stress": (STRESS, "sigma_xy at each strain"),
    "stress_strain/energies": (ENERGY, "total spring energy at each strain"),
    "stress_strain/converged": (ONE, "each strain's relaxation converged"),
    # the loading to failure
    "failure/strains": (ONE, "strain of each increment"),
    "failure/stresses": (STRESS, "Cauchy stress after each increment's avalanche (n, d, d)"),
    "failure/peak_stresses": (STRESS, "stress before each increment's springs broke (n, d, d)"),
    "failure/stress_error": (STRESS, "bound on the loaded stress component's solver error"),
    "failure/curve": (STRESS, "the loaded stress component after each increment"),
    "failure/energies": (ENERGY, "total spring energy after each increment"),
    "failure/n_springs": (ONE, "springs left after each increment"),
    "failure/spanning": (ONE, "the interior still joins the held bottom to the held top"),
    "failure/broken": (ONE, "edge indices of the broken springs, in order"),
    "failure/broken_strain": (ONE, "strain at which each broke"),
    "failure/broken_round": (ONE, "avalanche round in which each broke"),
    "failure/broken_stretch": (ONE, "stretch l1 / l0 at which each broke"),
    "failure/detached": (ONE, "edge indices of springs cut off from the held boundary"),
    "failure/detached_nodes": (ONE, "node indices cut off from the held boundary"),
    "failure/margin": (ONE, "closest stretch to the threshold over its error bound (> 1: certain)"),
    "failure/relaxations": (ONE, "relaxations run"),
    "failure/rigidity_lost_at": (ONE, "strain at which the network stopped spanning (NaN: never)"),
    "failure/n_broken": (ONE, "springs broken in each realization"),
    "failure/lost_mean": (ONE, "mean strain of rigidity loss (over those that lost it)"),
    "failure/lost_std": (ONE, "its standard deviation (ddof 1)"),
    # rigidity
    "rigidity/mean_degree": (ONE, "mean degree z = 2E/N"),
    "rigidity/floppy_modes": (ONE, "floppy modes (pebble game)"),
    "rigidity/maxwell_floppy": (ONE, "floppy modes by Maxwell's count"),
    "rigidity/self_stresses": (ONE, "states of self-stress"),
    "rigidity/rigid": (ONE, "no floppy mode"),
    "rigidity/spans": (ONE, "a rigid cluster joins the held bottom and top rows"),
    "rigidity/largest_cluster": (ONE, "nodes in the largest rigid cluster"),
    "rigidity/ground_fraction": (ONE, "fraction of nodes rigid with the held ground"),
    "rigidity/spanning_fraction": (ONE, "fraction of nodes in the spanning rigid cluster"),
    "rigidity/tensed": (ONE, "springs in tension initially"),
    "rigidity/unstressed": (ONE, "the springs are at rest initially"),
    "rigidity/linear_mu": (STRESS, "linear shear modulus (springs at rest)"),
    "rigidity/linear_mu_affine": (STRESS, "its affine part"),
    "rigidity/linear_mu_held": (STRESS, "its held-held springs' part"),
    "rigidity/linear_mu_network": (STRESS, "the network's part"),
    "rigidity/linear_ratio": (ONE, "linear_mu over the affine modulus"),
    "rigidity/summary": (TEXT, "one line"),
    # statistics (the appendix table)
    "mean_initial_length": (LENGTH, "mean initial bond length <l0>"),
    "mean_relaxed_over_initial": (ONE, "<l1> / <l0>"),
    "mean_degree": (ONE, "mean degree z = 2E/N"),
    "n_nodes": (ONE, "number of nodes"),
    "n_edges": (ONE, "number of springs"),
    "n_realizations": (ONE, "realizations in the row"),
    # rankings of a pooled sample against the four laws (analysis.rank)
    "ad_statistic": (ONE, "Anderson-Darling statistic A^2"),
    "ad_critical": (ONE, "its 5 % critical value"),
    "ad_case": (TEXT, "which Anderson-Darling table applies"),
    "ks_statistic": (ONE, "Kolmogorov-Smirnov D"),
    "ks_pvalue": (ONE, "its p-value"),
    "qq_correlation": (ONE, "QQ correlation r"),
    "n": (ONE, "sample size"),
    "s": (ONE, "lognormal shape parameter"),
    "verdict": (TEXT, "accepted or rejected at 5 %"),
    "fit_method": (TEXT, "how the parameters were fitted"),
    "best": (TEXT, "the closest law"),
    "criterion": (TEXT, "how the laws are ranked"),
    "all_rejected": (ONE, "every law rejected at 5 %"),
    "table": (TEXT, "the ranking or statistics table, markdown"),
    # what a failed realization reached, and other generic names
    "positions": (LENGTH, "node positions (N, d)"),
    "force_norm": (FORCE, "2-norm of the interior force vector"),
    "residual": (FORCE, "largest force on an interior node"),
    # the run's own
    "seconds": ("s", "wall time of the realization in its worker"),
    "seed": (ONE, "the random seed"),
    # what an ensemble summary left out of a pooled sample (measure.collapsed = "exclude")
    "excluded/count": (ONE, "collapsed values left out (at or below the tolerance)"),
    "excluded/of": (ONE, "values in the pooled sample before"),
}
_SAMPLE_UNITS = {"lengths": LENGTH, "pores": "A0", "stretches": ONE}
"""The units of the location and scale of a law fitted to each ranked sample."""


def describe(path: str) -> tuple[str, str] | None:
    """``(units, description)`` of the stored quantity ``path`` (``"relax/positions"``,
    ``"pool/lengths/relaxed"``, ``"rank/lengths/relaxed/fits/normal/params/loc"``,
    ``"timings/relax"``...), or None for a setting (options, parameters, provenance).
    """
    parts = [p for p in path.split("/") if p]
    if not parts:
        return None
    if parts[0] == "timings":
        return ("s", f"seconds of the stage {parts[-1]}")
    if len(parts) >= 2 and parts[-2] == "timings":  # an engine's own, e.g. relax/timings/parse
        return ("s", f"seconds of the step {parts[-1]}")
    if parts[0] == "excluded" and len(parts) >= 3:  # excluded/<measure>/<sample>/<figure>
        if parts[-1] == "tolerance":
            return (_SAMPLE_UNITS.get(parts[1], ONE), "values at or below it are collapsed")
        return _UNITS.get(f"excluded/{parts[-1]}")
    if parts[0] == "rank" and len(parts) >= 2 and parts[-1] in ("loc", "scale"):
        return (_SAMPLE_UNITS.get(parts[1], ONE), f"{parts[-1]} of the fitted law")
    if parts[0] == "statistics_table" and parts[-1].endswith("_std"):
        found = _UNITS.get(parts[-1][: -len("_std")])
        return None if found is None else (found[0], f"standard deviation of {found[1]}")
    if any(p in ("options", "params", "provenance") for p in parts[:-1]):
        return None  # settings: the scene and LammpsOptions document them
    if len(parts) >= 2 and parts[-2] == "degree_histogram":
        return (ONE, f"number of nodes of degree {parts[-1]}")
    if parts[0] == "pool":
        parts = parts[1:]
    if len(parts) >= 2 and "/".join(parts[-2:]) in _UNITS:
        return _UNITS["/".join(parts[-2:])]
    return _UNITS.get(parts[-1])
