"""``lmpnet deck`` of a scene runs the scene's protocol, or says what it leaves out (issue 16).

Before issue 16 the deck of a modulus scene held only the relaxation, a degrees-only scene got
a ``minimize``, and the deck's ``maxeval`` (1000000) was not the engine's first attempt's
(20000), without a word. Now the deck relaxes with the first attempt's options, then shears as
the scene does (the modulus's +-gamma from the relaxed state, the stress-strain strains by
continuation), each sheared state dumped; ``PROTOCOL.txt`` and the command's output say stage
by stage what is in the deck and what is not. Run with the wheel's ``lmp`` binary, the dumps
are bit for bit those of lmpnet's own run.
"""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

import lmpnet
from lmpnet.cli import main
from lmpnet.engines.lammps import library
from lmpnet.engines.lammps.output import read_atoms, read_bonds
from lmpnet.run import deck_protocol, write_decks
from lmpnet.scene import build_network, load_scene, plan
from lmpnet.shear import shear_modulus, stress_strain

SHEARED = """\
[network]
kind = "III"
nx = 10
ny = 10
seed = 3
[law]
name = "quartic"
[shear]
gammas = [0.01, 0.02, 0.05]
[measure]
quantities = ["modulus", "stress_strain", "lengths"]
"""


def _lmp(folder) -> None:
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    done = subprocess.run([*library.lmp_command(), "-in", "relax.lmp", "-screen", "none"],
                          cwd=folder, env=env, capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]


def test_a_modulus_and_stress_strain_deck_gives_lmpnets_bits(tmp_path):
    scene = load_scene(SHEARED)
    (folder,) = write_decks(scene, tmp_path)
    _lmp(folder)
    net = build_network(scene, 3)
    options = dict(plan(scene).relax_options)
    relaxed = lmpnet.relax(net, "quartic", **options)
    modulus = shear_modulus(relaxed, gamma=scene.shear.gamma, **options)
    curve = stress_strain(relaxed, scene.shear.gammas, **options)
    states = {"relax": relaxed, "shear_plus": modulus.sheared[0],
              "shear_minus": modulus.sheared[1],
              **{f"strain_{n:03d}": s for n, s in enumerate(curve.states, 1)}}  # fmt: skip
    for label, state in states.items():
        x = read_atoms(folder / f"{label}.atoms", net.n_nodes)["positions"]
        bonds = read_bonds(folder / f"{label}.bonds", net.edges)
        np.testing.assert_array_equal(x, state.positions, err_msg=label)
        np.testing.assert_array_equal(bonds["tensions"], state.bond_forces, err_msg=label)
    # The modulus from the deck's two bond dumps, as lmpnet.shear computes it.
    sigma = {}
    for label in ("shear_plus", "shear_minus"):
        b = read_bonds(folder / f"{label}.bonds", net.edges)
        t_over_l = b["tensions"] / b["lengths"]
        sigma[label] = (t_over_l * b["vectors"][:, 0] * b["vectors"][:, 1]).sum() / net.area
    mu = (sigma["shear_plus"] - sigma["shear_minus"]) / (2 * scene.shear.gamma)
    assert mu == pytest.approx(modulus.mu, rel=1e-12)


def test_the_deck_maxeval_is_the_engines_first_attempt(tmp_path):
    scene = load_scene(SHEARED)
    (folder,) = write_decks(scene, tmp_path)
    minimize = [line.split() for line in (folder / "relax.lmp").read_text().splitlines()
                if line.startswith("minimize")]  # fmt: skip
    relaxed = lmpnet.relax(build_network(scene, 3), "quartic", **plan(scene).relax_options)
    first = relaxed.options["attempts"][0]["maxeval"]
    assert first == 20_000
    assert len(minimize) == 1 + 2 + 3 and {int(m[4]) for m in minimize} == {first}


def test_the_protocol_names_what_is_in_the_deck_and_what_is_not(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(SHEARED)
    assert main(["deck", str(path), "-o", str(tmp_path / "d")]) == 0
    out = capsys.readouterr().out
    text = (tmp_path / "d" / "PROTOCOL.txt").read_text()
    for line in text.splitlines():
        assert line in out
    assert "in the deck: shear_modulus: shear_plus, shear_minus" in text
    assert "in the deck: stress_strain: strain_001..strain_003" in text
    assert "NOT in the deck: lengths" in text and "NOT in the deck: the ensemble stages" in text


@pytest.mark.parametrize(("measure", "network", "expected"), [
    ("['degrees']", "", "in the deck: no minimize, as in the scene"),
    ("['failure']", "", "NOT in the deck: failure"),
    ("['rigidity']", "", "NOT in the deck: rigidity"),
    ("['modulus']", "periodic = true\nny = 10\n", "NOT in the deck: shear_modulus"),
])  # fmt: skip
def test_what_a_deck_leaves_out_is_said(tmp_path, measure, network, expected):
    text = f"[network]\nkind = 'I'\nnx = 8\n{network}[measure]\nquantities = {measure}\n"
    if "ny" not in network:
        text = text.replace("nx = 8\n", "nx = 8\nny = 8\n")
    scene = load_scene(text)
    shears, notes = deck_protocol(scene)
    assert shears == () and any(line.startswith(expected) for line in notes), notes
    (folder,) = write_decks(scene, tmp_path)
    deck = (folder / "relax.lmp").read_text()
    relaxes = "in the deck: relax" in notes[0]
    assert ("\nminimize " in deck) == relaxes
    _lmp(folder)
    assert (folder / "relax.atoms").exists()
