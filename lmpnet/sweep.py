"""Shear-modulus sweeps over a generator parameter, each point an ensemble of realizations.

:func:`modulus_sweep` computes :func:`lmpnet.shear.shear_modulus` for every value of one class
parameter (e.g. ``dl`` of class II, ``delete_fraction`` of class III) and every seed, in
parallel over local cores (:func:`lmpnet.ensemble.map_tasks`), and reports the ensemble mean and
spread. The same seeds give the same numbers however the work is scheduled. It runs from a plain
script (no ``if __name__ == "__main__":`` guard needed: the workers do not import the script).

The results stay in memory. For a sweep of any scene key into a resumable results store, with
every measurement, a per-point summary and figures, write it as a scene with ``[sweep]``
(:mod:`lmpnet.scene`) and ``lmpnet run`` it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lmpnet.checks import check_seeds
from lmpnet.ensemble import map_tasks
from lmpnet.errors import ParameterError
from lmpnet.generate import make_network
from lmpnet.shear import shear_modulus

__all__ = ["ModulusSweep", "modulus_sweep"]


@dataclass(frozen=True, eq=False)
class ModulusSweep:
    """Shear moduli over a parameter sweep.

    Attributes:
        kind: network class.
        parameter: the swept parameter name (None: a single point).
        values: ``(n,)`` its values.
        law, engine: the spring law and engine.
        seeds: ``(R,)`` the realizations' seeds.
        mu: ``(n, R)`` moduli; ``mu0``: ``(n, R)`` the ``sqrt(3) k / 4`` of each.
        error_bound: ``(n, R)`` each modulus's solver error bound.
        params: the fixed class parameters.
    """

    kind: str
    parameter: str | None
    values: np.ndarray
    law: str
    engine: str
    seeds: np.ndarray
    mu: np.ndarray
    mu0: np.ndarray
    error_bound: np.ndarray
    params: Mapping[str, Any]

    @property
    def ratio(self) -> np.ndarray:
        """``(n, R)`` ``mu / mu0``."""
        return self.mu / self.mu0

    @property
    def mean(self) -> np.ndarray:
        """``(n,)`` ensemble mean of ``mu / mu0``."""
        return self.ratio.mean(axis=1)

    @property
    def std(self) -> np.ndarray:
        """``(n,)`` sample standard deviation of ``mu / mu0`` over the realizations."""
        return self.ratio.std(axis=1, ddof=1) if self.ratio.shape[1] > 1 else np.zeros(len(self))

    def __len__(self) -> int:
        return len(self.values)

    def table(self) -> str:
        """A markdown table: parameter value, mean and std of ``mu/mu0``, largest error bound."""
        name = self.parameter or "point"
        lines = [
            f"| class {self.kind}, {self.law}: {name} | mu/mu0 (mean) | std | realizations "
            "| max error bound |",
            "|---|---|---|---|---|",
        ]
        for v, m, s, e in zip(
            self.values, self.mean, self.std, self.error_bound.max(axis=1), strict=True
        ):
            value = "(the class's defaults)" if v is None else f"{v:g}"
            lines.append(f"| {value} | {m:.4f} | {s:.4f} | {len(self.seeds)} | {e:.1e} |")
        return "\n".join(lines)


def _modulus(kind, seed, params, law, engine, gamma, options) -> tuple[float, float, float]:
    network = make_network(kind, seed=seed, **params)
    result = shear_modulus(network, law, engine, gamma=gamma, **options)
    return result.mu, result.mu0, result.error_bound


def modulus_sweep(
    kind: str,
    parameter: str | None = None,
    values: Sequence[float] = (None,),
    seeds: Iterable[int] = range(10),
    law: str = "harmonic",
    engine: str = "lammps",
    *,
    gamma: float = 1e-3,
    processes: int | None = None,
    progress: bool = True,
    relax_options: Mapping[str, Any] | None = None,
    **params,
) -> ModulusSweep:
    """Shear modulus of class ``kind`` for each value of ``parameter``, over ``seeds``.

    Example:
        >>> sweep = modulus_sweep("II", "dl", [0.0, 0.2], seeds=[0, 1], nx=8, ny=8,
        ...                       processes=1, progress=False)
        >>> sweep.mu.shape, bool(abs(sweep.mean[0] - 4.0) < 1e-9)
        ((2, 2), True)
    """
    seeds = check_seeds(seeds)
    values = list(values)
    if parameter is None and values != [None]:
        raise ParameterError(f"values = {values!r} given without a parameter to sweep")
    if parameter is not None and (not values or None in values):
        raise ParameterError(f"parameter {parameter!r} needs a list of values; got {values!r}")
    points = [dict(params) if v is None else {**params, parameter: v} for v in values]
    for point in points:  # bad parameters fail here, before any worker starts
        make_network(kind, seed=seeds[0], **point)
    options = dict(relax_options or {})
    tasks = [(kind, seed, point, law, engine, gamma, options) for point in points for seed in seeds]
    label = f"class {kind} {law}" + (f" vs {parameter}" if parameter else "")
    out = np.array(
        map_tasks(_modulus, tasks, processes=processes, progress=progress, desc=label)
    ).reshape(len(points), len(seeds), 3)
    return ModulusSweep(
        kind=kind,
        parameter=parameter,
        values=np.array(values, dtype=object if parameter is None else float),
        law=law,
        engine=engine,
        seeds=np.array(seeds),
        mu=out[..., 0],
        mu0=out[..., 1],
        error_bound=out[..., 2],
        params=dict(params),
    )
