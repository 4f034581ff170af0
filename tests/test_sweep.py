"""Shear-modulus sweeps: ensemble numbers, scheduling independence, argument errors."""

from __future__ import annotations

import numpy as np
import pytest

import lmpnet
from lmpnet.shear import shear_modulus
from lmpnet.sweep import modulus_sweep

SMALL = {"nx": 10, "ny": 10}


def test_sweep_equals_direct_moduli_and_ignores_scheduling():
    one = modulus_sweep("III", "delete_fraction", [0.0, 0.2], seeds=[3, 4], processes=1,
                        progress=False, **SMALL)  # fmt: skip
    two = modulus_sweep("III", "delete_fraction", [0.0, 0.2], seeds=[3, 4], processes=2,
                        progress=False, **SMALL)  # fmt: skip
    np.testing.assert_array_equal(one.mu, two.mu)
    direct = shear_modulus(lmpnet.make_network("III", seed=4, delete_fraction=0.2, **SMALL))
    assert one.mu[1, 1] == direct.mu
    assert one.mean[1] == pytest.approx(np.mean(one.mu[1] / one.mu0[1]))
    assert one.std[1] == pytest.approx(np.std(one.mu[1] / one.mu0[1], ddof=1))
    table = one.table()
    assert "delete_fraction" in table and table.count("\n") == 3


def test_single_point_sweep():
    sweep = modulus_sweep("IV", seeds=[1], processes=1, progress=False, n_nodes=150, side=11.0)
    assert sweep.mu.shape == (1, 1) and sweep.std[0] == 0.0


def test_sweep_errors_come_before_any_work():
    with pytest.raises(lmpnet.ParameterError, match="without a parameter"):
        modulus_sweep("II", values=[0.1], progress=False)
    with pytest.raises(lmpnet.ParameterError, match="needs a list of values"):
        modulus_sweep("II", "dl", [], progress=False)
    with pytest.raises(lmpnet.ParameterError, match=r"delete_fraction = 0\.9"):
        modulus_sweep("III", "delete_fraction", [0.1, 0.9], seeds=[0], progress=False)
