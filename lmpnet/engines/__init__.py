"""The engines that relax a network: :mod:`lmpnet.engines.reference` (numpy/scipy: the exact
sparse solve and Newton) and :mod:`lmpnet.engines.lammps` (LAMMPS through its Python module).

Each has ``relax(network, springs, start, ftol, **options) -> EngineResult``;
:func:`lmpnet.relax` chooses one, checks what it returns and makes the
:class:`~lmpnet.relaxation.Relaxed` of it.
"""

from lmpnet.engines.result import EngineResult

__all__ = ["EngineResult"]
