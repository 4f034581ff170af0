"""Networks from elsewhere: LAMMPS data files written by LAMMPS itself, edge lists, networkx."""

from __future__ import annotations

import warnings

import networkx as nx
import numpy as np
import pytest
from scipy.spatial import cKDTree

import lmpnet
from lmpnet import analysis, readers
from lmpnet.engines.lammps.datafile import bond_types, write_data
from lmpnet.engines.lammps.library import lammps_class
from lmpnet.errors import DroppedWarning, NetworkError
from lmpnet.readers import Boundary, edge_list
from lmpnet.springs import Springs

ROUNDOFF = 1e-10


def lammps_network(path, *, dim=2, periodic=False, tilt=0.0, n=120, side=10.0, seed=7,
                   r0=(0.0, 0.0), group=None):  # fmt: skip
    """LAMMPS (the wheel) builds a random crosslinked network and writes its data file: atoms
    at random, two bond types by distance (K = 0.5 and 1.5), the atoms within 1 of the box's
    sides of type 2. Returns LAMMPS's own bond energy at those positions (``run 0``)."""
    lmp = lammps_class()(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    z = "-0.5 0.5" if dim == 2 else f"0 {side}"
    box = (f"prism 0 {side} 0 {side} {z} {tilt} 0 0" if tilt
           else f"block 0 {side} 0 {side} {z}")  # fmt: skip
    bc = "p p p" if periodic else ("f f p" if dim == 2 else "f f f")
    inner = f"1 {side - 1} 1 {side - 1} " + ("INF INF" if dim == 2 else f"1 {side - 1}")
    commands = [
        "units lj", f"dimension {dim}", "atom_style bond", f"boundary {bc}",
        f"region box {box}", "create_box 2 box bond/types 2 extra/bond/per/atom 30",
        "mass * 1.0", f"create_atoms 1 random {n} {seed} NULL overlap 0.4 maxtry 200",
        "pair_style zero 1.7", "pair_coeff * *", "bond_style harmonic",
        "special_bonds lj 0.0 1.0 1.0",  # else the second create_bonds skips 1-3 pairs
        f"bond_coeff 1 0.5 {r0[0]}", f"bond_coeff 2 1.5 {r0[1]}",
        "create_bonds many all all 1 0.0 1.2", "create_bonds many all all 2 1.2 1.7",
        f"region inner block {inner} side out", "set region inner type 2",
        "thermo_style custom pe", "thermo_modify norm no", "run 0",
    ]  # fmt: skip
    try:
        for command in commands:
            lmp.command(command)
        energy = lmp.get_thermo("pe")
        lmp.command(f"write_data {path}")
        if group:
            lmp.command("group held type 2")
            lmp.command(f"group2ndx {group} held")
    finally:
        lmp.close()
    return energy


def energy(network):
    springs = Springs.of(network, "harmonic")
    return float(springs.energy(network.positions))


# -- LAMMPS data files ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "case", [{}, {"r0": (0.3, 0.8)}, {"dim": 3, "n": 300}, {"periodic": True},
             {"periodic": True, "tilt": 2.5}],
    ids=["2d", "rest-lengths", "3d", "periodic", "triclinic"],
)
def test_a_file_lammps_wrote_has_lammps_energy(tmp_path, case):
    """k = 2K and rest_length = r0 (LAMMPS's K (r - r0)^2), and each bond between the closest
    images in a periodic (tilted) box: springs.py's energy of the read network is LAMMPS's."""
    path = tmp_path / "net.data"
    e_lammps = lammps_network(path, **case)
    boundary = Boundary.periodic() if case.get("periodic") else Boundary.types(2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedWarning)
        reading = readers.read(path, boundary=boundary)
    net = reading.network
    assert net.dim == case.get("dim", 2) and net.periodic == bool(case.get("periodic"))
    assert set(np.unique(net.k)) <= {1.0, 3.0} and np.any(net.k == 3.0)
    if "r0" in case:
        assert set(np.unique(net.rest_length)) == {0.3, 0.8}
    assert reading.dropped_edges == 0  # isolated atoms only: every bond LAMMPS has is kept
    assert energy(net) == pytest.approx(e_lammps, rel=ROUNDOFF)
    assert net.params["sha256"] == readers.sha256(path) and net.params["format"] == "lammps"
    assert net.kind == "file" and net.params["file"] == str(path.resolve())
    assert reading.image_flags is not None and reading.image_flags.shape[1] == 3
    if case.get("tilt"):
        assert net.tilt == 2.5 and net.cell == (0.0, 0.0, 10.0, 10.0)
    if not case.get("periodic"):  # LAMMPS bonded exactly the pairs within 1.7 (scipy's count)
        pairs = cKDTree(net.positions).query_pairs(1.7)
        assert {tuple(sorted(e)) for e in net.edges.tolist()} == pairs


def test_lmpnet_own_data_file_reads_back_exactly(tmp_path, networks):
    """write_data (K = c2/2 per bond type) then read (k = 2K): the same springs, bit for bit."""
    net = networks["II"]
    springs = Springs.of(net, "harmonic")
    types = bond_types(springs, "harmonic")
    path = write_data(tmp_path / "network.data", net, net.positions, types)
    back = lmpnet.read_network(path, boundary=Boundary.types(2), cell=net.cell)
    assert np.array_equal(back.positions, net.positions)
    assert np.array_equal(back.edges, net.edges) and np.array_equal(back.boundary, net.boundary)
    assert np.array_equal(Springs.of(back, "harmonic").c2, springs.c2)
    assert back.cell == net.cell


def test_boundary_rules_agree_on_a_lammps_file(tmp_path):
    path, ndx = tmp_path / "net.data", tmp_path / "groups.ndx"
    lammps_network(path, group=ndx)
    by_type = readers.read(path, boundary=Boundary.types(2), strict=False)
    by_group = readers.read(path, boundary=Boundary.group("held", ndx))
    by_layer = readers.read(path)  # the default: within 1 of the box's sides, as LAMMPS set types
    assert np.array_equal(by_type.network.boundary, by_group.network.boundary)
    assert np.array_equal(by_type.network.boundary, by_layer.network.boundary)
    mask = np.zeros(120, dtype=bool)
    mask[:10] = True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedWarning)
        by_mask = readers.read(path, boundary=mask)
    assert set(np.flatnonzero(by_mask.network.boundary)) <= set(range(10))
    with pytest.raises(NetworkError, match="no group 'walls' \\(groups: held\\)"):
        readers.read(path, boundary=Boundary.group("walls", ndx))
    with pytest.raises(NetworkError, match="no atom of type 5 \\(types present: 1, 2\\)"):
        readers.read(path, boundary=Boundary.types(5))


DATA = """LAMMPS data file written by hand

7 atoms
5 bonds
2 atom types
1 bond types

0 4 xlo xhi
0 4 ylo yhi
-0.5 0.5 zlo zhi

Bond Coeffs # harmonic

1 2.0 0.0

Atoms # full

1 1 2 0.0 0.0 0.0 0.0 0 0 0
2 1 1 0.0 1.0 1.0 0.0 0 0 0
3 1 2 0.0 2.0 2.0 0.0 0 0 0
4 1 1 0.0 2.0 0.5 0.0 0 0 0
5 2 1 0.0 3.0 3.0 0.0 0 0 0
6 2 1 0.0 3.2 3.1 0.0 0 0 0
7 3 1 0.0 1.5 1.8 0.0 0 0 0

Bonds

1 1 1 2
2 1 2 3
3 1 2 4
4 1 3 4
5 1 5 6
"""


def write(tmp_path, text, name="net.data"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_what_touches_no_held_node_is_dropped_and_counted(tmp_path):
    path = write(tmp_path, DATA)
    with pytest.warns(DroppedWarning, match="3 node\\(s\\) \\(1 isolated\\) and 1 edge\\(s\\) "
                                            "in 2 piece\\(s\\)"):  # fmt: skip
        reading = readers.read(path, boundary=Boundary.types(2))
    assert (reading.dropped_nodes, reading.dropped_edges, reading.dropped_pieces) == (3, 1, 2)
    assert reading.network.params["dropped_nodes"] == 3
    assert reading.node_ids.tolist() == [1, 2, 3, 4] and reading.edge_ids.tolist() == [1, 2, 3, 4]
    assert np.all(reading.network.k == 4.0)  # k = 2K
    with pytest.raises(NetworkError, match="strict: nothing is dropped") as error:
        readers.read(path, boundary=Boundary.types(2), strict=True)
    assert str(path) in str(error.value) and "first node 5" in str(error.value)


@pytest.mark.parametrize(
    "old, new, message",
    [
        ("4 1 1 0.0 2.0 0.5", "4 1 1 0.0 2.0 x0.5", r"line 21 \(Atoms\), field y: 'x0.5' is not a "
                                                     "number"),
        ("3 1 2 4\n", "3 1 2 9\n", r"line 30 \(Bonds\): bond 3 joins atom\(s\) \[2, 9\], not all"),
        ("3 1 2 4\n", "3 1 2 2\n", r"line 30 \(Bonds\): bond 3 joins atom 2 to itself"),
        ("4 1 3 4\n", "4 1 2 1\n", r"lines 28 and 31 \(Bonds\): bonds 1 and 4 both join atoms "
                                   r"\[1, 2\]"),
        ("Bond Coeffs # harmonic", "Bond Coeffs # fene", "'Bond Coeffs # fene': lmpnet reads "
                                                         "bond_style harmonic"),
        ("1 2.0 0.0", "1 -2.0 0.0", r"bond type 1: harmonic coefficients \(K, r0\) = "
                                    r"\(-2.0, 0.0\); expected K > 0"),
        ("Atoms # full", "Atoms # hybrid", "atom style 'hybrid' is not one lmpnet knows"),
        ("2 1 1 0.0 1.0 1.0 0.0", "2 1 1 0.0 1.0 1.0 0.5", r"line 19 \(Atoms\), field z: 0.5 "
                                                           "differs"),
        ("\nBonds\n\n1 1 1 2\n2 1 2 3\n3 1 2 4\n4 1 3 4\n5 1 5 6\n", "", "no Bonds section"),
        ("7 3 1 0.0 1.5 1.8", "6 3 1 0.0 1.5 1.8", r"line 24 \(Atoms\): atom ID 6 repeats"),
    ],
    ids=["coordinate", "unknown-atom", "self-bond", "repeated", "style", "negative-K",
         "atom-style", "2d-z", "no-bonds", "repeated-id"],
)
def test_a_bad_file_is_an_error_naming_file_line_and_value(tmp_path, old, new, message):
    assert old in DATA
    path = write(tmp_path, DATA.replace(old, new))
    with pytest.raises(NetworkError, match=message) as error:
        readers.read(path, boundary=Boundary.types(2), dim=2)
    assert str(path) in str(error.value)


def test_coefficients_from_the_deck_and_atom_styles(tmp_path):
    text = DATA.replace("\nBond Coeffs # harmonic\n\n1 2.0 0.0\n", "")
    path = write(tmp_path, text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedWarning)
        assert np.all(readers.read_network(path, boundary=Boundary.types(2), k=0.7).k == 0.7)
        net = readers.read_network(path, boundary=Boundary.types(2), bond_coeffs={1: (0.25, 0.1)})
        assert np.all(net.k == 0.5) and np.all(net.rest_length == 0.1)
        ignored = readers.read_network(write(tmp_path, DATA, "b.data"), bond_coeffs="ignore",
                                       boundary=Boundary.types(2))  # fmt: skip
        assert np.all(ignored.k == 1.0)
        # A section of another style: the deck's harmonic coefficients replace it.
        fene = write(tmp_path, DATA.replace("Bond Coeffs # harmonic\n\n1 2.0 0.0",
                                            "Bond Coeffs # fene\n\n1 30.0 1.5 1.0 1.0"), "f.data")
        replaced = readers.read_network(fene, boundary=Boundary.types(2),
                                        bond_coeffs={1: (0.25, 0.1)})  # fmt: skip
        assert np.all(replaced.k == 0.5) and np.all(replaced.rest_length == 0.1)
        with pytest.raises(NetworkError, match=r"'Bond Coeffs # fene'.*harmonic coefficients"):
            readers.read_network(fene, boundary=Boundary.types(2))
        # No style comment, and no image flags: MDAnalysis's guess by the column count (full).
        bare = "\n".join(line.rsplit(" ", 3)[0] if line[:1].isdigit() and line.count(" ") == 9
                         else line for line in text.replace("Atoms # full", "Atoms").split("\n"))
        reading = readers.read(write(tmp_path, bare, "c.data"), boundary=Boundary.types(2))
        assert reading.image_flags is None
        assert np.array_equal(reading.network.positions, net.positions)
    with pytest.raises(NetworkError, match="has 10 columns; atom style 'id resid type x y z'"):
        readers.read(path, atom_style="id resid type x y z")


def test_a_periodic_looking_file_read_as_held_warns(tmp_path):
    path = tmp_path / "net.data"
    lammps_network(path, periodic=True)
    with pytest.warns(UserWarning, match="shorter across the box's sides.*Boundary.periodic"):
        readers.read(path, boundary=Boundary.types(2))


# -- edge lists and networkx ---------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_edge_list_round_trip(tmp_path, networks, suffix):
    net = networks["III"].replace(k=np.linspace(0.5, 2.0, networks["III"].n_edges),
                                  rest_length=0.125)  # fmt: skip
    path = edge_list.write_edge_list(net, tmp_path / f"net{suffix}")
    nodes = tmp_path / "net_nodes.csv" if suffix == ".csv" else None
    back = lmpnet.read_network(path, nodes=nodes, boundary="attribute", cell=net.cell)
    for name in ("positions", "edges", "boundary", "k", "rest_length", "l0"):
        assert np.array_equal(getattr(back, name), getattr(net, name)), name
    assert back.cell == net.cell and back.params["format"] == suffix[1:]


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
@pytest.mark.parametrize("kind", ["I", "II"])
def test_an_edge_list_keeps_where_the_boundary_is_held_and_the_stiffness_switch(
    tmp_path, kind, suffix
):
    """Class I held at its lattice sites relaxes to the lattice and class II's springs are
    k / l0: both must survive the file (read with its own boundary column, the default), or
    the read network relaxes to another state."""
    net = lmpnet.make_network(kind, seed=2, nx=10, ny=12)
    path = edge_list.write_edge_list(net, tmp_path / f"net{suffix}")
    back = lmpnet.read_network(path, nodes=tmp_path / "net_nodes.csv" if suffix == ".csv"
                               else None, cell=net.cell)  # fmt: skip
    for name in ("positions", "boundary", "held_positions", "stiffness_disorder", "l0", "k"):
        assert np.array_equal(getattr(back, name), getattr(net, name)), name
    ours = lmpnet.relax(net, "quartic", "reference")
    theirs = lmpnet.relax(back, "quartic", "reference")
    np.testing.assert_array_equal(theirs.positions, ours.positions)


def test_csv_errors_count_lines_as_an_editor_does(tmp_path):
    nodes = write(tmp_path, "# nodes\nid,x,y\n\n10,0,0\n11,1,0\n12,0,1\n", "nodes.csv")
    edges = write(tmp_path, "# edges\ni,j,k\n10,11,1\n\n11,12,abc\n", "edges.csv")
    with pytest.raises(NetworkError, match=r"edges.csv, line 5, field k: 'abc' is not a number"):
        readers.read(edges, nodes=nodes)
    edges.write_text("i,j\n# a comment\n10,11\n11,13\n")
    with pytest.raises(NetworkError, match=r"edges.csv, line 4: edge \[11, 13\] names a node"):
        readers.read(edges, nodes=nodes)


def test_edge_list_csv_errors(tmp_path):
    nodes = write(tmp_path, "id,x,y\n10,0,0\n11,1,0\n12,0,1\n", "nodes.csv")
    edges = write(tmp_path, "i,j,k\n10,11,1.0\n11,12,abc\n", "edges.csv")
    with pytest.raises(NetworkError, match=r"edges.csv, line 3, field k: 'abc' is not a number"):
        readers.read(edges, nodes=nodes)
    edges.write_text("i,j\n10,11\n11,13\n")
    with pytest.raises(NetworkError, match=r"edges.csv, line 3: edge \[11, 13\] names a node"):
        readers.read(edges, nodes=nodes)
    with pytest.raises(NetworkError, match="needs its nodes CSV"):
        readers.read(edges)
    edges.write_text("i,j\n10,11\n11,12\n12,10\n")
    net = readers.read_network(edges, nodes=nodes, boundary=np.array([True, False, False]))
    assert net.n_edges == 3 and net.boundary.tolist() == [True, False, False]
    nodes.write_text("id,x,y\n10,0,0\n10,1,0\n12,0,1\n")
    with pytest.raises(NetworkError, match=r"nodes.csv, line 3, field id: 10 repeats"):
        readers.read(edges, nodes=nodes)


@pytest.mark.parametrize("kind", ["I", "III", "IV", "periodic", "tilted", "3d"])
def test_from_networkx_inverts_to_networkx(kind):
    if kind == "periodic":
        net = lmpnet.make_network("IV", seed=2, n_nodes=300, side=15.0, periodic=True)
    elif kind == "tilted":
        net = lmpnet.make_network("I", seed=2, nx=10, ny=10, periodic=True).replace(tilt=1.5)
    elif kind == "3d":
        net = lmpnet.make_network("III", seed=2, dim=3, nx=6, ny=6, nz=6)
    else:
        net = lmpnet.make_network(kind, seed=2)
    back = lmpnet.Network.from_networkx(net.to_networkx())
    same = ("positions", "boundary", "k", "l0", "rest_length", "stiffness_disorder")
    for name in same:
        assert np.array_equal(getattr(back, name), getattr(net, name)), name
    assert (back.kind, back.seed, back.cell, back.tilt) == (net.kind, net.seed, net.cell, net.tilt)
    if net.held_positions is None:
        assert back.held_positions is None
    else:  # held at the lattice sites (classes I-III), not where the nodes are
        assert np.array_equal(back.held_positions, net.held_positions)
        assert not np.array_equal(back.start_positions, back.positions)
    if net.periodic:  # an undirected graph keeps no edge direction: the same springs
        flip = back.edges[:, 0] != net.edges[:, 0]
        assert np.array_equal(np.where(flip[:, None], back.edges[:, ::-1], back.edges), net.edges)
        assert np.array_equal(np.where(flip[:, None], -back.images, back.images), net.images)
        assert np.allclose(back.lengths(), net.lengths(), rtol=1e-14)
    else:
        assert np.array_equal(back.edges, net.edges)


def test_from_networkx_of_a_plain_graph():
    graph = nx.random_geometric_graph(200, 0.12, seed=3)
    with pytest.warns(DroppedWarning):
        net = lmpnet.Network.from_networkx(graph, boundary=Boundary.layer(0.05))
    assert net.kind == "custom" and net.cell == pytest.approx((0, 0, 1, 1), abs=0.05)
    layout = {v: (3.0 * v, 0.0) for v in range(5)}
    path = nx.path_graph(5)
    net = lmpnet.Network.from_networkx(path, pos=layout, boundary=Boundary.layer(1.5), k=2.0,
                                       cell=(-1, -5, 13, 5))  # fmt: skip
    assert net.boundary.tolist() == [True, False, False, False, True] and np.all(net.k == 2.0)
    del layout[3]
    with pytest.raises(NetworkError, match="node 3 has no position"):
        lmpnet.Network.from_networkx(path, pos=layout)
    with pytest.raises(NetworkError, match=r"expected an undirected networkx\.Graph"):
        lmpnet.Network.from_networkx(nx.DiGraph(path))


# -- both engines, as for every network ----------------------------------------------------------


@pytest.mark.parametrize("source", ["lammps", "periodic", "networkx", "csv"])
def test_engines_agree_on_read_networks(tmp_path, source):
    from lmpnet.shear import shear_modulus

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedWarning)
        if source in ("lammps", "periodic"):
            path = tmp_path / "net.data"
            lammps_network(path, periodic=source == "periodic", n=150)
            net = lmpnet.read_network(
                path, boundary=Boundary.periodic() if source == "periodic" else Boundary.types(2)
            )
        elif source == "networkx":
            graph = nx.random_geometric_graph(150, 0.15, seed=5)
            net = lmpnet.Network.from_networkx(graph, boundary=Boundary.layer(0.08))
        else:
            base = lmpnet.make_network("IV", seed=5, n_nodes=200, side=13.0)
            path = edge_list.write_edge_list(base, tmp_path / "edges.csv")
            net = lmpnet.read_network(path, nodes=tmp_path / "edges_nodes.csv")
    for law in ("harmonic", "quartic"):
        a = lmpnet.relax(net, law, engine="lammps")
        b = lmpnet.relax(net, law, engine="reference", ftol=1e-11)
        assert a.converged and b.converged
        bound = a.error_bound + b.error_bound
        assert np.linalg.norm(a.positions - b.positions) <= bound
        ma, mb = shear_modulus(a), shear_modulus(b)
        assert abs(ma.mu - mb.mu) <= ma.error_bound + mb.error_bound + ROUNDOFF * abs(mb.mu)
        # The paper's analysis: relaxed lengths (each moves at most by two nodes' errors),
        # their ranking, and the pores of the drawing (held networks).
        la, lb = analysis.bond_lengths(a), analysis.bond_lengths(b)
        assert np.abs(la - lb).max() <= 2 * bound
        assert analysis.rank(la).best == analysis.rank(lb).best
        if not net.periodic:
            pa, pb = analysis.pore_areas(a), analysis.pore_areas(b)
            assert len(pa) == len(pb) and pa.sum() == pytest.approx(pb.sum(), rel=1e-6)


# -- scenes and the store ------------------------------------------------------------------------


def _scene(path, extra="", law='k = "file"'):
    return (f'[network]\nfile = "{path}"\nboundary = "types"\nboundary_types = [2]\n{extra}\n'
            f'[law]\n{law}\n[measure]\nquantities = ["lengths", "pores", "modulus"]\n')  # fmt: skip


def test_a_scene_reads_its_network_and_the_store_keeps_the_file(tmp_path):
    from lmpnet.run import run_scene
    from lmpnet.scene import build_network, load_scene
    from lmpnet.store import Store

    path = tmp_path / "net.data"
    lammps_network(path)
    scene = load_scene(_scene(path))
    assert "own_network" in scene.effects and scene.network.kind == "file"
    assert load_scene(scene.to_toml()) == scene
    net = build_network(scene, 0)
    assert np.array_equal(net.k, lmpnet.read_network(path, boundary=Boundary.types(2)).k)
    assert np.all(build_network(load_scene(_scene(path, law="k = 2.5")), 0).k == 2.5)
    report = run_scene(scene, tmp_path / "run.h5", processes=1, progress=False)
    assert not report.failed
    store = Store(tmp_path / "run.h5")
    origin = store.provenance["network_file"]
    assert origin == {"path": str(path.resolve()), "sha256": readers.sha256(path),
                      "boundary": "types 2"}  # fmt: skip
    stored = store.read_realization("seed_00000").mapping()["generate"]
    assert stored["params"]["sha256"] == origin["sha256"] and stored["kind"] == "file"
    path.write_text(path.read_text().replace("LAMMPS data file", "LAMMPS data file, edited"))
    with pytest.raises(ValueError, match="resuming would mix networks"):
        run_scene(scene, tmp_path / "run.h5", processes=1, progress=False)


@pytest.mark.parametrize(
    "extra, law, message",
    [
        ('kind = "I"', 'k = "file"', "network.kind = 'I' with network.file"),
        ("realizations = 2", 'k = "file"', "a file is one network"),
        ('boundary_group = "held"', 'k = "file"', "network.boundary_group is for "
                                                  "network.boundary = 'group', not 'types'"),
        ("nx = 5", 'k = "file"', "unknown key 'network.nx' with network.file"),
        ("", 'k = "files"', "law.k = 'files': expected a finite number > 0 or one of 'file'"),
    ],
)
def test_scene_file_errors(tmp_path, extra, law, message):
    from lmpnet.errors import ParameterError
    from lmpnet.scene import load_scene

    path = tmp_path / "net.data"
    path.write_text(DATA)
    with pytest.raises(ParameterError, match=message):
        load_scene(_scene(path, extra, law))


def test_scene_errors_before_anything_runs(tmp_path):
    from lmpnet.errors import ParameterError
    from lmpnet.scene import load_scene

    with pytest.raises(ParameterError, match=r"network: .*missing\.data: no such file"):
        load_scene(_scene(tmp_path / "missing.data"))
    with pytest.raises(ParameterError, match=r"law\.k = 'file' needs network\.file"):
        load_scene('[law]\nk = "file"\n[measure]\nquantities = ["degrees"]')
    text = f'[network]\nfile = "{tmp_path / "a.data"}"\nboundary = "types"\n'
    with pytest.raises(ParameterError, match=r"network\.boundary = 'types' needs "
                                             r"network\.boundary_types"):  # fmt: skip
        load_scene(text + '[measure]\nquantities = ["degrees"]')


def test_scenes_know_the_field_generators():
    from lmpnet.scene import load_scene, run_realization

    scene = load_scene('[network]\nkind = "mikado"\nn_fibres = 80\nlength = 3.0\nside = 8.0\n'
                       '[measure]\nquantities = ["degrees"]')  # fmt: skip
    out = run_realization(scene, None, 0)
    assert out["generate"]["kind"] == "mikado" and "length_disorder" in scene.effects
    with pytest.raises(lmpnet.ParameterError, match=r"network\.kind = 'mikado'"):
        load_scene('[network]\nkind = "mikado"\ndim = 3\n[measure]\nquantities = ["degrees"]')
