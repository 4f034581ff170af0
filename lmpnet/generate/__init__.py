"""The networks lmpnet builds, as pure functions of their parameters and a seed.

One registry, one entry point: :func:`make_network` (``kind``, ``seed``, ``dim``, parameters)
calls the generator :func:`generators` names for the kind:

- :mod:`lmpnet.generate.plane`: the paper's four classes in 2D (``"I"``-``"IV"``);
- :mod:`lmpnet.generate.space`: the same four classes in 3D (``dim = 3``);
- :mod:`lmpnet.generate.field`: the field's standard networks in 2D (``"diluted"``,
  ``"mikado"``, ``"delaunay"``, ``"voronoi"``);
- :mod:`lmpnet.generate.steps`: what they share (checks, the held boundary, disorder steps).

The 2D classes' names are re-exported here (``lmpnet.generate.length_disorder``, ...).
"""

from __future__ import annotations

from lmpnet.errors import ParameterError
from lmpnet.generate import field, space
from lmpnet.generate.plane import (
    CLASSES,
    ROW_HEIGHT,
    length_disorder,
    nearest_neighbour,
    periodic_triangular_lattice,
    stiffness_disorder,
    topological_disorder,
    triangular_lattice,
)
from lmpnet.generate.steps import (
    BOUNDARY_AT,
    CHOICES,
    MAX_DL,
    after_class_one,
    check_dl,
    delete_edges,
    hold_at,
    nearest_pairs,
    switch_stiffness,
)
from lmpnet.network import Network
from lmpnet.units import LATTICE_MODULUS, reference_modulus

__all__ = [
    "BOUNDARY_AT",
    "CHOICES",
    "CLASSES",
    "LATTICE_MODULUS",
    "MAX_DL",
    "ROW_HEIGHT",
    "after_class_one",
    "check_dl",
    "delete_edges",
    "generators",
    "hold_at",
    "length_disorder",
    "make_network",
    "nearest_neighbour",
    "nearest_pairs",
    "periodic_triangular_lattice",
    "reference_modulus",
    "stiffness_disorder",
    "switch_stiffness",
    "topological_disorder",
    "triangular_lattice",
]


def generators(dim: int = 2) -> dict:
    """The generator of each class in ``dim`` dimensions: :data:`CLASSES` and the field's
    networks :data:`lmpnet.generate.field.MODELS` (2), or :data:`lmpnet.generate.space.CLASSES`
    (3)."""
    if dim == 2:
        return {**CLASSES, **field.MODELS}
    if dim == 3:
        return space.CLASSES
    raise ParameterError(f"dim = {dim!r}; expected 2 or 3")


def make_network(kind: str, seed: int, dim: int = 2, **params) -> Network:
    """Build a network of class ``kind`` (``"I"``, ``"II"``, ``"III"`` or ``"IV"``; in 2D also
    the field's ``"diluted"``, ``"mikado"``, ``"delaunay"``, ``"voronoi"``,
    :mod:`lmpnet.generate.field`).

    Args:
        kind: the network class.
        seed: the random seed (required; same seed, same network).
        dim: 2 (:mod:`lmpnet.generate.plane`, :mod:`lmpnet.generate.field`) or 3
            (:mod:`lmpnet.generate.space`).
        **params: the class's parameters (see the generator of each class); an unknown name is
            an error that lists the known ones.

    Example:
        >>> net = make_network("I", seed=1)
        >>> net.n_nodes, net.n_edges
        (2900, 8485)
    """
    classes = generators(dim)
    if kind not in classes:
        raise ParameterError(f"kind = {kind!r}; expected one of {', '.join(classes)}")
    generator = classes[kind]
    known = generator.__code__.co_varnames[1 : generator.__code__.co_argcount]
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(unknown)} for class {kind} in {dim}D; known: "
            f"{', '.join(known)}"
        )
    return generator(seed, **params)
