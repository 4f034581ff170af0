r"""Rigidity of a held network: Maxwell count, floppy modes, rigid clusters, the linear modulus.

**Which networks can be floppy.** With zero rest length (lmpnet's default) every spring is under
tension and the Hessian of the held network is the ``c2`` graph Laplacian ``L (x) I_2`` plus
positive semi-definite terms (:meth:`lmpnet.springs.Springs.convexity`): positive definite
whenever every piece touches the boundary, which :class:`~lmpnet.network.Network` guarantees.
Such networks are never floppy: no zero modes, and their shear modulus is always positive
(the tension alone gives ``mu = (1/A) sum_b c2 r_{y,b}^2`` for the harmonic law).

Floppy modes and the central-force rigidity transition at mean degree ``z = 2d = 4``
(Maxwell) concern networks whose springs are at rest in the initial state, ``rest_length = l0``
(``network.replace(rest_length=network.l0)``, the *unstressed* networks; a lattice class is at
rest only where it is held at its initial positions too: build it with
``boundary_at="perturbed"``, since the default holds its ring at the lattice sites and so
stresses it). At that state the Hessian is ``R^T C R`` (:mod:`~lmpnet.rigidity.linear_response`),
``R`` the rigidity matrix (:mod:`~lmpnet.rigidity.maxwell`).

The package, a module per concept:

- :func:`maxwell_count`, :func:`rigidity_matrix`, :func:`floppy_modes`
  (:mod:`~lmpnet.rigidity.maxwell`): dofs against constraints; ``dim null(R_I)`` from a dense
  SVD (exact up to a stated rank tolerance; up to a few thousand dofs).
- :func:`~lmpnet.rigidity.pebble.pebble_game` (:mod:`~lmpnet.rigidity.pebble`): the 2D pebble
  game (Jacobs & Thorpe 1995, Jacobs & Hendrickson 1997), combinatorial, exact for generic
  positions, any size: floppy modes, states of self-stress and the rigid-cluster decomposition
  (a label per edge), with the held boundary as one rigid ground.
- :func:`linear_modulus`, :func:`strain_limit` (:mod:`~lmpnet.rigidity.linear_response`): the
  linear shear modulus of the unstressed network, a sparse least squares problem, and the
  strain up to which it holds.
- :mod:`~lmpnet.rigidity.report`: :func:`rigidity`, all of the above as one :class:`Rigidity`
  report, and :func:`classify_modulus`, the floppy / rigid verdict on a measured modulus.

Their run times on the paper's networks: docs/api/analysis.md.
"""

from lmpnet.rigidity.report import *  # noqa: F403 (the package's names are the report's)
from lmpnet.rigidity.report import __all__  # noqa: F401
