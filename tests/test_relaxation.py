"""lmpnet.relax: the one entry point, its arguments and its result type."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import lmpnet
from lmpnet.relaxation import sheared_positions


@pytest.fixture(scope="module")
def net():
    return lmpnet.make_network("III", seed=5)


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_start_positions_set_where_the_boundary_is_held(net, engine):
    start = net.start_positions + np.array([0.3, -0.2])  # a rigid translation of everything
    moved = lmpnet.relax(net, "harmonic", engine, positions=start)
    plain = lmpnet.relax(net, "harmonic", engine)
    np.testing.assert_array_equal(moved.positions[net.boundary], start[net.boundary])
    # Zero-rest harmonic springs: translating the boundary translates the minimum.
    shift = moved.positions - plain.positions - np.array([0.3, -0.2])
    assert np.linalg.norm(shift) <= moved.error_bound + plain.error_bound + 1e-12


def test_gamma_shears_the_start(net):
    result = lmpnet.relax(net, "harmonic", gamma=0.1)
    assert result.gamma == 0.1
    expected = sheared_positions(net, net.start_positions, 0.1)
    np.testing.assert_allclose(result.positions[net.boundary], expected[net.boundary], atol=1e-14)


@pytest.mark.parametrize("law", ["harmonic", "quartic"])
@pytest.mark.parametrize("gamma", [0.0, 0.05])
def test_a_harmonic_start_reaches_the_same_minimum(net, law, gamma):
    exact = lmpnet.relax(net, law, "reference", gamma=gamma, ftol=1e-11)
    plain = lmpnet.relax(net, law, gamma=gamma)
    warm = lmpnet.relax(net, law, gamma=gamma, start="harmonic")
    assert (
        warm.converged and warm.options["relax_start"] == "harmonic" and warm.timings["start"] > 0
    )
    assert plain.options["relax_start"] == "positions" and "start" not in plain.timings
    assert np.linalg.norm(warm.positions - exact.positions) <= warm.error_bound + exact.error_bound
    np.testing.assert_array_equal(warm.positions[net.boundary], plain.positions[net.boundary])
    if law == "harmonic":  # the start is the minimum: LAMMPS only confirms it
        assert warm.iterations <= 1 < plain.iterations
    else:
        assert warm.iterations < plain.iterations


def test_bad_arguments_are_named(net):
    with pytest.raises(lmpnet.ParameterError, match="law = 'linear'"):
        lmpnet.relax(net, "linear")
    with pytest.raises(lmpnet.ParameterError, match="engine = 'petsc'"):
        lmpnet.relax(net, engine="petsc")
    with pytest.raises(lmpnet.ParameterError, match="ftol = -1"):
        lmpnet.relax(net, ftol=-1.0)
    with pytest.raises(lmpnet.ParameterError, match="gamma = nan"):
        lmpnet.relax(net, gamma=float("nan"))
    with pytest.raises(lmpnet.ParameterError, match="start = 'exact'; expected one of"):
        lmpnet.relax(net, start="exact")
    bad = net.positions.copy()
    bad[17] = [np.inf, 0.0]
    with pytest.raises(lmpnet.NetworkError, match=r"positions\[17\]"):
        lmpnet.relax(net, positions=bad)
    with pytest.raises(lmpnet.NetworkError, match=r"positions\.shape"):
        lmpnet.relax(net, positions=net.positions[:-1])


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        (("str",), {}, r"network = 'str': expected a lmpnet.Network"),
        ((None,), {}, r"network = None: expected a lmpnet.Network .* not a NoneType"),
        ((), {"ftol": "1e-10"}, r"ftol = '1e-10'; expected a finite tolerance > 0"),
        ((), {"ftol": True}, r"ftol = True; expected a finite tolerance"),
        ((), {"gamma": "0.1"}, r"gamma = '0.1'; expected a finite strain"),
        ((), {"strict": "no"}, r"strict = 'no'; expected True or False"),
        ((), {"strict": 0}, r"strict = 0; expected True or False"),
        ((), {"engine": ["lammps"]}, r"engine = \['lammps'\]; expected one of"),
    ],
)
def test_wrong_types_are_named_errors(net, args, kwargs, message):
    # Were a numpy TypeError (ftol = "1e-10"), an AttributeError (relax("str")), or taken as
    # true (strict = "no") before issue 16.
    with pytest.raises(lmpnet.ParameterError, match=message):
        lmpnet.relax(*(args or (net,)), **kwargs)


def test_result_is_read_only_and_pickles(net):
    result = lmpnet.relax(net, "quartic")
    with pytest.raises(ValueError, match="read-only"):
        result.positions[0, 0] = 1.0
    with pytest.raises(TypeError):
        result.options["min_style"] = "sd"
    again = pickle.loads(pickle.dumps(result))
    np.testing.assert_array_equal(again.positions, result.positions)
    assert again.network.params == dict(net.params)
    assert again.summary() == result.summary()
    assert again.extras["lammps"]["box"] == result.extras["lammps"]["box"]


def test_summary_and_derived_quantities(net):
    result = lmpnet.relax(net, "harmonic", engine="reference")
    assert "converged" in result.summary() and "exact sparse solve" in result.summary()
    np.testing.assert_allclose(result.stretches, result.bond_lengths / net.l0)
    np.testing.assert_allclose(result.displacements, result.positions - net.positions)
    assert result.error_bound < 1e-8
    assert np.isnan(lmpnet.relax(net.replace(rest_length=0.2), engine="reference").error_bound)
