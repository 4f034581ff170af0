"""The Python driver under ``mpiexec -n 2`` (the wheel's mpich) agrees with one rank.

``mpiexec -n 2 python driver.py`` runs the driver on both ranks (:mod:`lmpnet.engines.lammps.
parallel`): rank 0 writes the inputs and reads the outputs, LAMMPS runs distributed, every rank
gets the same results. Two ranks sum forces in another order than one, so the states are not
bitwise equal; each is within its rigorous ``error_bound`` (``force_norm / mu``) of the exact
minimum, hence within the sum of the two bounds of each other. A per-bond tension is a function
of its bond's length, so it differs by at most ``max |e''| * 2 * (position difference)``; the
per-bond rows come from ``write_dump local`` gathered over both ranks and are matched to the
edges by atom IDs (the parser raises unless every bond appears exactly once).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import lmpnet
from lmpnet.engines.lammps import library, parallel
from lmpnet.shear import shear_modulus
from lmpnet.springs import Springs

pytestmark = pytest.mark.mpi

DRIVER = textwrap.dedent(
    """
    import sys
    import numpy as np
    import lmpnet
    from lmpnet.engines.lammps import parallel
    from lmpnet.shear import shear_modulus

    law, out = sys.argv[1], sys.argv[2]
    network = lmpnet.make_network("II", seed=4)
    modulus = shear_modulus(network, law, "lammps")
    relaxed, plus = modulus.relaxed, modulus.sheared[0]
    record = dict(
        rank=parallel.rank(), size=parallel.size(), mu=modulus.mu, mu_bound=modulus.error_bound,
        x=relaxed.positions, t=relaxed.bond_forces, bound=relaxed.error_bound,
        x_plus=plus.positions, t_plus=plus.bond_forces, bound_plus=plus.error_bound,
        log=relaxed.log,
    )
    np.savez(f"{out}-{parallel.rank()}.npz", **record)
    """
)

FAILING_DRIVER = textwrap.dedent(
    """
    import lmpnet
    from lmpnet.engines.lammps import parallel
    from lmpnet.errors import NetworkError

    network = lmpnet.make_network("IV", seed=3)  # has bonds that relax onto length 0
    try:
        lmpnet.relax(network, law="quartic", engine="lammps", bond_style="table")
    except NetworkError as error:
        open(f"caught-{parallel.rank()}.txt", "w").write(str(error))
    """
)


def _run_driver(tmp_path, script: str, *args: str, ranks: int = 2) -> str:
    path = tmp_path / "driver.py"
    path.write_text(script)
    command = [*library.mpiexec_command(ranks), sys.executable, str(path), *args]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, f"{command}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.fixture(scope="module", params=["harmonic", "quartic"])
def runs(request, tmp_path_factory):
    law = request.param
    tmp = tmp_path_factory.mktemp(f"mpi-{law}")
    _run_driver(tmp, DRIVER, law, str(tmp / "run"))
    ranks = [dict(np.load(tmp / f"run-{r}.npz")) for r in (0, 1)]
    serial = shear_modulus(lmpnet.make_network("II", seed=4), law, "lammps")
    return law, ranks, serial


def test_both_ranks_ran_lammps_as_one_job_and_got_the_same_results(runs):
    _, ranks, _ = runs
    assert [int(r["rank"]) for r in ranks] == [0, 1]
    assert all(int(r["size"]) == 2 for r in ranks)
    assert "2 by 1 by 1 MPI processor grid" in str(ranks[0]["log"])
    for name in ("x", "t", "x_plus", "t_plus", "mu"):
        np.testing.assert_array_equal(ranks[0][name], ranks[1][name])


def test_relaxed_and_sheared_states_agree_with_one_rank_within_the_bounds(runs):
    law, ranks, serial = runs
    mpi = ranks[0]
    springs = Springs.of(serial.relaxed.network, law)
    for state, x, t, bound in (
        (serial.relaxed, mpi["x"], mpi["t"], mpi["bound"]),
        (serial.sheared[0], mpi["x_plus"], mpi["t_plus"], mpi["bound_plus"]),
    ):
        tolerance = state.error_bound + float(bound)
        difference = np.linalg.norm(x - state.positions, axis=1).max()
        assert difference <= tolerance
        lengths = state.network.lengths(state.positions)
        stiffest = np.abs(springs.bond_curvature(lengths + 2 * tolerance)).max()
        assert np.abs(t - state.bond_forces).max() <= stiffest * 2 * tolerance + 1e-12


def test_the_shear_modulus_agrees_with_one_rank_within_its_bound(runs):
    _, ranks, serial = runs
    assert abs(float(ranks[0]["mu"]) - serial.mu) <= serial.error_bound + float(
        ranks[0]["mu_bound"]
    )


def test_an_error_on_rank_0_is_raised_on_every_rank_instead_of_hanging(tmp_path):
    _run_driver(tmp_path, FAILING_DRIVER)  # returns: no rank waited forever
    for rank in (0, 1):
        assert "relax to length 0" in (tmp_path / f"caught-{rank}.txt").read_text()


def test_a_scene_run_under_mpiexec_is_refused_with_a_pointer(tmp_path):
    script = (
        "import lmpnet.run, lmpnet.scene\n"
        "from lmpnet.engines.lammps import parallel\n"
        "try:\n"
        "    lmpnet.run.run_scene(lmpnet.scene.load_scene('quick'), 'quick.h5')\n"
        "except lmpnet.ParameterError as error:\n"
        "    open(f'refused-{parallel.rank()}.txt', 'w').write(str(error))\n"
    )
    _run_driver(tmp_path, script)
    for rank in (0, 1):
        text = (tmp_path / f"refused-{rank}.txt").read_text()
        assert text.startswith("run_scene under mpiexec (2 ranks)") and "lmpnet.relax" in text
    assert not (tmp_path / "quick.h5").exists()


def test_serial_runs_have_no_communicator():
    assert parallel.world() is None and parallel.rank() == 0 and parallel.size() == 1
    assert parallel.on_root(sum, [1, 2]) == 3


CELL_DRIVER = textwrap.dedent(
    """
    import json
    import sys
    import numpy as np
    import lmpnet
    from lmpnet.engines.lammps import parallel
    from lmpnet.shear import shear_modulus

    network = lmpnet.make_network(**json.loads(sys.argv[1]))
    modulus = shear_modulus(network, "quartic", "lammps")
    np.savez(f"run-{parallel.rank()}.npz", mu=modulus.mu, mu_bound=modulus.error_bound,
             x=modulus.relaxed.positions, bound=modulus.relaxed.error_bound,
             log=modulus.relaxed.log)
    """
)


@pytest.mark.parametrize(
    ("spec", "grid"),
    [  # bonds across the periodic box's sides are split between the ranks' subdomains
        ({"kind": "III", "seed": 1, "nx": 24, "ny": 24, "periodic": True},
         "2 by 1 by 1 MPI processor grid"),
        ({"kind": "IV", "seed": 2, "dim": 3, "n_nodes": 400, "side": 6.6}, "MPI processor grid"),
    ],
    ids=["periodic", "3d"],
)  # fmt: skip
def test_a_periodic_or_3d_network_on_two_ranks_agrees_with_the_reference(tmp_path, spec, grid):
    _run_driver(tmp_path, CELL_DRIVER, json.dumps(spec))
    ranks = [dict(np.load(tmp_path / f"run-{r}.npz")) for r in (0, 1)]
    assert grid in str(ranks[0]["log"])
    reference = shear_modulus(lmpnet.make_network(**spec), "quartic", "reference")
    run = ranks[0]
    assert float(run["mu"]) == float(ranks[1]["mu"])
    assert abs(run["mu"] - reference.mu) <= run["mu_bound"] + reference.error_bound
    gap = np.linalg.norm(run["x"] - reference.relaxed.positions)
    assert gap <= run["bound"] + reference.relaxed.error_bound
