"""Input decks (lmpnet.engines.lammps.deck) and the decks the LAMMPS engine writes.

A deck value is a number (written so that it reads back to the same double), a plain token
(letters, digits, ``_ . -``) or a tuple of those; anything else is refused before LAMMPS sees
it, so no value can add a command (``shell``, ``python``, ``include``), a variable reference, a
comment or a continuation line to a deck.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import lmpnet
from lmpnet.engines.lammps.deck import COMMANDS, Deck, render

# Every command lmpnet's decks may use; nothing that runs programs or reads other inputs.
ALLOWED = COMMANDS


def _value(text: str) -> str:
    """The rendered value of the ``timestep`` block: its one line is ``timestep VALUE``."""
    command, value = text.split()
    assert command == "timestep"
    return value


FLOATS = [
    0.1, 1.0 / 3.0, 2.0 / 7.0, -1e-300, 5e-324, 1.7976931348623157e308, 1e16, 123456789.123456789,
    0.0, -0.0, np.float64(0.005), np.float32(0.1), np.nextafter(1.0, 2.0),
]  # fmt: skip


@pytest.mark.parametrize("value", FLOATS, ids=repr)
def test_floats_round_trip_exactly(value):
    text = _value(render("timestep", timestep=value))
    assert float(text) == float(value)
    assert np.signbit(float(text)) == np.signbit(float(value))


@pytest.mark.parametrize("value", [0, 1, -7, 2**62, np.int64(2**40), np.int32(-3)], ids=repr)
def test_integers_are_written_as_integers(value):
    assert _value(render("timestep", timestep=value)) == str(int(value))


@pytest.mark.parametrize("value", ["cg", "hftn", "T12", "springs.table", "a_b-c.d", "1e-3"])
def test_plain_tokens_are_written_as_they_are(value):
    assert _value(render("timestep", timestep=value)) == value


def test_tuples_are_arguments():
    line = render("timestep", timestep=("table", "spline", 2000, 0.5)).strip()
    assert line.split() == ["timestep", "table", "spline", "2000", "0.5"]


REFUSED = [
    "cg\nshell rm -rf /", "${x}", "$x", "a b", "", " ", "cg#", "#", "a&", "&", "'q'", '"q"',
    "a;b", ";", "`ls`", "x\ty", "cg\r", "cg\r\nshell ls", "shell rm -rf /", "ok\x00",
    True, False, np.bool_(True), float("nan"), float("inf"), -float("inf"), np.float64("nan"),
    np.float32("inf"), None, [1, 2], {"a": 1}, {1}, b"cg", 1 + 2j, (), object(),
]  # fmt: skip


@pytest.mark.parametrize("value", REFUSED, ids=repr)
def test_anything_else_is_refused_naming_key_and_value(value):
    with pytest.raises(lmpnet.ParameterError) as caught:
        render("timestep", timestep=value)
    message = str(caught.value)
    assert "timestep" in message
    assert repr(value) in message


@pytest.mark.parametrize("value", ["cg\n", ("table", "spline\n")], ids=repr)
def test_trailing_newline_is_refused(value):
    with pytest.raises(lmpnet.ParameterError, match="timestep"):
        render("timestep", timestep=value)


@pytest.mark.parametrize("bad", ["a b", "${dir}", None, float("nan"), ("x", ("y", "$z"))])
def test_a_bad_element_of_a_tuple_is_refused(bad):
    with pytest.raises(lmpnet.ParameterError) as caught:
        render("timestep", timestep=("table", "spline", bad))
    assert "timestep" in str(caught.value)


def test_a_missing_placeholder_is_an_error():
    with pytest.raises(lmpnet.ParameterError, match="timestep"):
        render("timestep")
    with pytest.raises(lmpnet.ParameterError, match="min_style"):
        Deck().add("minimize", label="relax")


def test_deck_joins_blocks_in_order():
    deck = Deck().add("timestep", timestep=0.5).add("timestep", timestep=2)
    assert deck.text == "timestep        0.5\ntimestep        2\n"


def _command_lines(deck_text: str) -> list[str]:
    """Every line that is neither blank nor a comment."""
    lines = [line.strip() for line in deck_text.splitlines()]
    return [line for line in lines if line and not line.startswith("#")]


def _commands(deck_text: str) -> list[str]:
    """The first word of every command line."""
    return [line.split()[0] for line in _command_lines(deck_text)]


CASES = [
    # (law, engine options, has a bond_coeff line per type)
    ("harmonic", {}, False),
    ("quartic", {}, False),
    ("quartic", {"bond_style": "table"}, True),
    ("harmonic", {"bond_style": "table"}, True),
]


@pytest.fixture(scope="module")
def small():
    return lmpnet.make_network("I", seed=3, nx=10, ny=9)


@pytest.mark.parametrize(("law", "options", "table"), CASES)
def test_engine_decks_use_only_allowed_commands(small, tmp_path, law, options, table):
    result = lmpnet.relax(small, law, workdir=tmp_path, **options)
    text = (tmp_path / "relax.lmp").read_text()
    commands = _commands(text)
    assert set(commands) <= ALLOWED, set(commands) - ALLOWED
    assert {"shell", "python", "include", "jump", "label", "next"}.isdisjoint(commands)
    # The only variables expanded are the folder ${dir} and the ${quote} around paths (a
    # folder with spaces stays one word); no continuation lines, no other quotes, no comment
    # after a command.
    body = "\n".join(_command_lines(text))
    assert set(re.findall(r"\$\{?\w*\}?", body)) == {"${dir}", "${quote}"}
    assert not any(line.endswith("&") for line in _command_lines(text))
    quoted = [line for line in _command_lines(text) if set("'\"") & set(line)]
    assert quoted == ["variable        quote index '\"'"]
    assert not set("'\";#`") & set(body.replace(quoted[0], ""))
    coeff_lines = [line.split() for line in text.splitlines() if line.startswith("bond_coeff")]
    data = (tmp_path / "network.data").read_text()
    n_types = result.options["n_bond_types"]
    if table:
        assert sorted(int(words[1]) for words in coeff_lines) == list(range(1, n_types + 1))
        for words in coeff_lines:
            assert words[2:] == ["${quote}${dir}/springs.table${quote}", f"T{words[1]}"]
        assert "Bond Coeffs" not in data
        assert commands.index("bond_style") < commands.index("read_data")
    else:
        assert coeff_lines == []  # the exact coefficients are in the data file
        assert "Bond Coeffs" in data
        assert commands.index("bond_style") < commands.index("read_data")


def test_table_deck_has_one_bond_coeff_per_binned_type(tmp_path):
    net = lmpnet.make_network("II", seed=3, nx=10, ny=9)
    result = lmpnet.relax(net, "quartic", workdir=tmp_path, bond_style="table", stiffness_bins=8)
    n_types = result.options["n_bond_types"]
    assert 1 < n_types <= 8
    text = (tmp_path / "relax.lmp").read_text()
    coeff = [line.split() for line in text.splitlines() if line.startswith("bond_coeff")]
    assert [int(words[1]) for words in coeff] == list(range(1, n_types + 1))
    sections = re.findall(r"^T(\d+)$", (tmp_path / "springs.table").read_text(), re.M)
    assert [int(s) for s in sections] == list(range(1, n_types + 1))


@pytest.mark.parametrize(
    ("min_style", "timestep"),
    [("cg", False), ("hftn", False), ("sd", False), ("fire", True), ("quickmin", True)],
)
def test_timestep_only_for_damped_dynamics(small, tmp_path, min_style, timestep):
    lmpnet.relax(small, "harmonic", workdir=tmp_path, min_style=min_style, timestep=0.01)
    commands = _commands((tmp_path / "relax.lmp").read_text())
    assert ("timestep" in commands) is timestep
    assert commands.count("minimize") == 1
    if timestep:
        assert "timestep        0.01" in (tmp_path / "relax.lmp").read_text()
        assert commands.index("timestep") < commands.index("minimize")


def test_templates_are_found_from_a_source_checkout(tmp_path):
    # `python -c` in the repository root imports the source tree: its templates, beside the
    # deck renderer, are used (not those of another checkout an editable install points to).
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    code = (
        "import lmpnet, sys; from lmpnet.engines.lammps.deck import render, template_folder; "
        "print(lmpnet.__file__); print(template_folder()); render('timestep', timestep=0.1)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True
    )
    lines = done.stdout.splitlines()
    assert lines[0].startswith(str(root))  # the source tree was imported
    assert Path(lines[1]) == root / "lmpnet" / "engines" / "lammps" / "templates"


def test_angle_commands_only_with_angles(tmp_path):
    net = lmpnet.make_network("I", seed=3, nx=8, ny=8)
    lmpnet.relax(net, "harmonic", workdir=tmp_path / "plain")
    plain = (tmp_path / "plain" / "relax.lmp").read_text()
    assert "angle" not in plain and "atom_style      bond" in plain
    bent = net.with_bending(0.1)
    lmpnet.relax(bent, "harmonic", workdir=tmp_path / "bent")
    text = (tmp_path / "bent" / "relax.lmp").read_text()
    commands = [words[0] for words in (line.split() for line in _command_lines(text))]
    assert "atom_style      angle" in text and "angle_style     harmonic" in text
    assert commands.index("angle_style") < commands.index("read_data")
    assert commands.count("angle_style") == 1 and "angle_coeff" not in commands
    # Everything else is the plain deck, line for line.
    other = [line for line in text.splitlines() if "angle" not in line and "Bending" not in line
             and "sin(theta)" not in line]  # fmt: skip
    assert other == [line for line in plain.splitlines() if "atom_style" not in line]
