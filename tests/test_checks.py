"""The one parameter vocabulary: every check names the field, the value and what is allowed."""

import numpy as np
import pytest

from lmpnet.checks import (
    Check,
    check_choice,
    check_flag,
    check_integer,
    check_number,
    check_seed,
    check_seeds,
)
from lmpnet.errors import ParameterError


def test_check_seeds():
    assert check_seeds(range(3)) == [0, 1, 2]
    assert check_seeds(np.array([4, 1])) == [4, 1]
    for bad, match in (([], "empty"), ([1, 1], "repeat"), ([0.5], "0.5"), ([True], "True")):
        with pytest.raises(ParameterError, match=match):
            check_seeds(bad)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: check_number("dl", True), "dl = True; expected a number"),
        (lambda: check_number("dl", np.inf), "dl = inf; expected a finite number"),
        (lambda: check_number("nx", 2.0, integer=True), "nx = 2.0; expected an integer"),
        (lambda: check_number("nx", np.bool_(True), integer=True), "expected an integer"),
        (lambda: check_number("f", 0.0, lo=0.0, lo_open=True), "f = 0.0; expected > 0.0"),
        (lambda: check_number("f", 2, hi=1), "f = 2; expected <= 1"),
        (lambda: check_integer("maxiter", 0, lo=1), "maxiter = 0; expected an integer >= 1"),
        (lambda: check_integer("maxiter", 1.0, lo=1), "maxiter = 1.0; expected an integer"),
        (lambda: check_choice("law", "cubic", ("harmonic", "quartic")),
         "law = 'cubic'; expected one of harmonic, quartic"),
        (lambda: check_choice("law", 3, ("harmonic",)), "law = 3; expected one of harmonic"),
        (lambda: check_flag("strict", "yes"), "strict = 'yes'; expected true or false"),
        (lambda: check_seed(None), "seed = None; expected an integer"),
        (lambda: check_seed(-1), "seed = -1; expected >= 0"),
        (lambda: Check("number", lo=0.0, lo_open=True)("law.k", 0.0),
         "law.k = 0.0: expected a finite number > 0"),
        (lambda: Check("integer", lo=1)("network.realizations", [1, 2]),
         r'network.realizations = \[1, 2\]: expected an integer >= 1 \(one value; to run several, '
         r'list them in \[sweep\]: "network.realizations" = \[1, 2\]\)'),
        (lambda: Check("names", ("a", "b"))("measure.quantities", ["a", "a"]),
         "measure.quantities = \\['a', 'a'\\]: expected a non-empty list of distinct names"),
    ],
)  # fmt: skip
def test_messages_name_field_value_and_what_is_allowed(call, message):
    with pytest.raises(ParameterError, match=message):
        call()


def test_accepted_values_come_back_typed():
    assert check_number("dl", np.float64(0.25), lo=0.0) == 0.25
    assert type(check_integer("n", np.int64(3), lo=1)) is int
    assert check_flag("p", np.bool_(False)) is False
    assert type(check_seed(np.int32(7))) is int
    assert Check("number")("law.k", 2) == 2.0 and type(Check("number")("law.k", 2)) is float
    assert Check("numbers")("shear.gammas", [1, 0.5]) == (1.0, 0.5)
    assert Check("labels")("network.types", [1, "2"]) == ("1", "2")
    assert Check("number_or", ("file",))("law.k", "file") == "file"
