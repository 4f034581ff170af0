"""Hard cases: each gives the right answer or a clear error, never a silent wrong one.

"Right" is judged as in test_engine_lammps.py: both energies are strongly convex with modulus
mu (zero rest lengths), so a result with interior force norm F lies within F / mu of the exact
minimum (Relaxed.error_bound), whether it converged or not, and two results within the sum of
their bounds. Stiff networks cannot reach ftol = 1e-10: the round-off floor of the forces grows
with the stiffness (lmpnet.relaxation.force_floor), so their tolerances are set from it.

Small lattices (20 x 20 nodes) are used where they show the same failure as the paper's
2900-node network (cg's "linesearch alpha is zero" at stiffness contrast 1e6 appears at both
sizes); the 2900-node versions of the slow cases are marked slow.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from scipy.spatial import Delaunay

import lmpnet
from lmpnet.engines.lammps import engine
from lmpnet.engines.lammps.datafile import read_data
from lmpnet.relaxation import force_floor
from lmpnet.shear import shear
from lmpnet.springs import Springs

LAWS = ("harmonic", "quartic")


# -- building hard networks ------------------------------------------------------------------


def _small(**params) -> lmpnet.Network:
    return lmpnet.make_network("I", seed=3, nx=20, ny=20, **params)


def _twins(net: lmpnet.Network, distances, seed: int = 1) -> lmpnet.Network:
    """Move one interior node of an edge to ``d`` from its neighbour, per ``d``; D = 1 on all."""
    rng = np.random.default_rng(seed)
    x = net.positions.copy()
    used: set[int] = set()
    for d in distances:
        while True:
            i, j = (int(v) for v in net.edges[rng.integers(net.n_edges)])
            if net.interior[i] and not {i, j} & used:
                break
        used |= {i, j}
        direction = rng.normal(size=2)
        x[i] = x[j] + d * direction / np.linalg.norm(direction)
    return net.replace(positions=x, stiffness_disorder=True)


def _contrast(net: lmpnet.Network, ratio: float = 1e6, seed: int = 0) -> lmpnet.Network:
    """Half the edges (at random) ``ratio`` times stiffer than the others."""
    rng = np.random.default_rng(seed)
    return net.replace(k=np.where(rng.random(net.n_edges) < 0.5, ratio, 1.0))


def _dangling(net: lmpnet.Network, n_each: int = 15, seed: int = 0) -> lmpnet.Network:
    """Interior nodes of degree 1 and 2, and dangling chains (a degree-1 node on a degree-2 one).

    Zero-rest-length springs pull a degree-1 node, and a whole dangling chain, onto the node
    it hangs from: those bonds relax to length 0.
    """
    rng = np.random.default_rng(seed)
    edges_at = [[] for _ in range(net.n_nodes)]
    for b, (i, j) in enumerate(net.edges.tolist()):
        edges_at[i].append(b)
        edges_at[j].append(b)

    def other(b, i):
        a, c = net.edges[b]
        return int(c if a == i else a)

    keep = np.ones(net.n_edges, dtype=bool)
    touched: set[int] = set()
    made = {"degree 1": 0, "degree 2": 0, "chain": 0}
    for i in rng.permutation(np.flatnonzero(net.interior)).tolist():
        near = {other(b, i) for b in edges_at[i]}
        second = {other(b, j) for j in near for b in edges_at[j]}
        if ({i} | near | second) & touched:
            continue
        kind = next((k for k, n in made.items() if n < n_each), None)
        if kind is None:
            break
        own = edges_at[i]
        if kind == "chain":  # i - j - (rest): i keeps only (i, j), j keeps (i, j) and one more
            b_ij = own[0]
            j = other(b_ij, i)
            if not net.interior[j]:
                continue
            keep[[b for b in own if b != b_ij]] = False
            rest = [b for b in edges_at[j] if b != b_ij]
            keep[rest[1:]] = False
        else:
            keep[own[1 if kind == "degree 1" else 2 :]] = False
        made[kind] += 1
        touched |= {i} | near | second
    return net.keep_edges(keep)


# -- checks ----------------------------------------------------------------------------------


def _reference(net, law, **kwargs) -> lmpnet.Relaxed:
    """The reference relaxation at (or near) its round-off floor."""
    kwargs.setdefault("ftol", 1e-30)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the floor, not a failure
        return lmpnet.relax(net, law, engine="reference", strict=False, **kwargs)


def _says_how_well(result: lmpnet.Relaxed) -> None:
    """Every result: finite numbers, and whether and how well it converged."""
    for name in ("positions", "bond_vectors", "bond_lengths", "bond_forces"):
        assert np.isfinite(getattr(result, name)).all(), name
    numbers = [result.energy, result.residual, result.force_norm, result.error_bound]
    assert np.isfinite(numbers).all()
    assert result.converged is (result.force_norm <= result.ftol)
    assert ("NOT converged" in result.summary()) is (not result.converged)


def _agree(result: lmpnet.Relaxed, ref: lmpnet.Relaxed) -> float:
    """Distance to the reference, asserted within the two rigorous bounds."""
    _says_how_well(result)
    _says_how_well(ref)
    error = float(np.linalg.norm(result.positions - ref.positions))
    bound = result.error_bound + ref.error_bound
    assert error <= bound, f"{error:.3g} > bound {bound:.3g}"
    return error


def _styles(result) -> list[str]:
    return [a["min_style"] for a in result.options["attempts"]]


def _floor(net, law) -> float:
    """The estimated round-off floor of the forces at the reference's minimum."""
    return force_floor(Springs.of(net, law), net, _reference(net, law).positions)


# -- nearly coincident nodes (D = 1: stiffness k / l0 up to 1e8) -----------------------------

DISTANCES = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3)


def test_coincident_nodes_harmonic_default_ftol_is_below_the_floor():
    net = _twins(_small(), DISTANCES)
    assert net.l0.min() < 1.1e-8
    ref = _reference(net, "harmonic")
    # Stiffness 1e8 puts the floor near 1e-7: ftol = 1e-10 is unreachable, and relax says so
    # before (a warning) and after (the error, with the residual reached and the floor).
    with (
        pytest.warns(RuntimeWarning, match="far below the estimated round-off floor"),
        pytest.raises(lmpnet.ConvergenceError, match="below the estimated round-off floor"),
    ):
        lmpnet.relax(net, "harmonic", attempt_maxeval=5000)
    with pytest.warns(RuntimeWarning):
        result = lmpnet.relax(net, "harmonic", strict=False, attempt_maxeval=5000)
    assert not result.converged
    assert result.force_norm <= 3 * result.force_floor
    assert "round-off floor" in result.stop_reason
    _agree(result, ref)


def test_coincident_nodes_harmonic_converges_above_the_floor():
    net = _twins(_small(), DISTANCES)
    result = lmpnet.relax(net, "harmonic", ftol=10 * _floor(net, "harmonic"))
    assert result.converged
    _agree(result, _reference(net, "harmonic"))


def test_coincident_nodes_quartic_mild_recovers_with_hftn():
    # l0 = 1e-4 at D = 1: c4 = k / l0^3 = 1e12. cg spends its attempt without getting close;
    # hftn finishes.
    net = _twins(_small(), (1e-4, 1e-3))
    result = lmpnet.relax(net, "quartic", ftol=1e-6)
    assert result.converged
    assert "hftn" in _styles(result)
    assert result.evaluations == sum(a["evaluations"] for a in result.options["attempts"])
    assert result.iterations == sum(a["iterations"] for a in result.options["attempts"])
    _agree(result, _reference(net, "quartic"))


def test_coincident_nodes_quartic_extreme_is_a_clear_error():
    # l0 = 1e-8 at D = 1: c4 = 1e24. No LAMMPS minimizer gets there (cg, hftn and fire each
    # stall); the error lists the attempts and points at the reference engine, whose Newton
    # steps reach the round-off floor.
    net = _twins(lmpnet.make_network("I", seed=3, nx=10, ny=10), (1e-8, 1e-6))
    ref = _reference(net, "quartic")
    assert ref.force_norm <= 3 * ref.force_floor
    with pytest.raises(lmpnet.ConvergenceError) as caught:
        lmpnet.relax(net, "quartic", ftol=1e-5, attempt_maxeval=4000)
    message = str(caught.value)
    assert "attempts (cg" in message and "engine='reference'" in message
    result = caught.value.result
    assert not result.converged and result.force_norm > 1e-5
    assert _styles(result)[0] == "cg" and {"hftn", "fire"} <= set(_styles(result))
    _agree(result, ref)  # not converged, and its bound says how far off it may be


@pytest.mark.slow
@pytest.mark.parametrize("law", LAWS)
def test_coincident_nodes_on_the_paper_lattice(law):
    # 2900 nodes, D = 1, six pairs at 1e-8 ... 1e-3. Measured: harmonic converges at 10x the
    # floor (cg, 3 attempts, 16 s); quartic (c4 up to 1e24) is a clear error after cg, hftn and
    # fire (27 s), where the reference's Newton steps reach the floor.
    net = _twins(lmpnet.make_network("I", seed=3), DISTANCES)
    ref = _reference(net, law)
    if law == "harmonic":
        result = lmpnet.relax(net, law, ftol=10 * _floor(net, law))
        assert result.converged
    else:
        with pytest.raises(lmpnet.ConvergenceError, match="engine='reference'") as caught:
            lmpnet.relax(net, law, ftol=1e-5)
        result = caught.value.result
        assert ref.force_norm <= 1e-5
    _agree(result, ref)


def test_coincident_nodes_with_table_recover_through_fire():
    # A spline with dr ~ 2e-3 misstates the energy of a bond of c4 = 1e12 by up to 4 (its
    # forces are exact: the force is a cubic). Line searches, which compare energies, stop far
    # away (|F|_2 924); fire uses forces only and gets there. Residuals are springs.py's.
    net = _twins(_small(), (1e-4,))
    net = net.replace(stiffness_disorder=net.l0 < 1e-2)  # D = 1 on the twin bond only
    with pytest.raises(lmpnet.ConvergenceError, match="energy spline error up to") as caught:
        lmpnet.relax(net, "quartic", bond_style="table", ftol=1e-7, recover=False)
    assert caught.value.result.force_norm > 1.0
    result = lmpnet.relax(net, "quartic", bond_style="table", ftol=1e-7)
    assert result.converged and _styles(result)[-1] == "fire"
    assert result.options["table_energy_error_bound"] > 1.0
    _agree(result, _reference(net, "quartic"))


# -- stiffness contrast 1e6 --------------------------------------------------------------------


@pytest.mark.parametrize("law", LAWS)
def test_contrast_cg_stops_early_and_recovery_reaches_ftol(law):
    net = _contrast(_small())
    ftol = 1e-5  # the floor is ~1e-7 here (stiffness 1e6)
    assert ftol > 10 * _floor(net, law)
    with pytest.raises(lmpnet.ConvergenceError, match="linesearch alpha is zero") as caught:
        lmpnet.relax(net, law, ftol=ftol, recover=False)
    early = caught.value.result
    assert early.force_norm > 1e3 * ftol  # far from the minimum, although LAMMPS stopped
    assert len(early.options["attempts"]) == 1

    result = lmpnet.relax(net, law, ftol=ftol)
    attempts = result.options["attempts"]
    assert result.converged and attempts[-1]["force_norm"] <= ftol
    assert attempts[0]["stop_reason"] == "linesearch alpha is zero"
    assert attempts[1]["min_style"] == "cg"  # a restart first, with a force-only line search
    assert attempts[0]["line"] == "quadratic" and attempts[1]["line"] == "forcezero"
    assert attempts[1]["why"].endswith("line search forcezero")
    assert len(attempts) >= 3 and attempts[-1]["min_style"] in ("hftn", "fire")
    for attempt in attempts:
        assert attempt["stop_reason"] in result.stop_reason
    assert result.iterations == sum(a["iterations"] for a in attempts)
    assert result.evaluations == sum(a["evaluations"] for a in attempts)
    fire = [a for a in attempts if a["min_style"] == "fire"]
    if fire:  # the time step follows the stiffest springs
        stable = engine.stable_timestep(Springs.of(net, law), net, net.positions)
        assert fire[0]["timestep"] <= 2 * stable < 1e-3
    _agree(result, _reference(net, law))


def test_contrast_restarts_keep_the_boundary_and_their_folders(tmp_path):
    net = _contrast(_small())
    result = lmpnet.relax(net, "harmonic", ftol=1e-5, workdir=tmp_path)
    attempts = result.options["attempts"]
    assert len(attempts) > 1 and attempts[0]["folder"] == str(tmp_path)
    for attempt in attempts:
        n = attempt["attempt"]
        folder = tmp_path if n == 1 else tmp_path / f"attempt-{n}"
        assert attempt["folder"] == str(folder)
        data = read_data(folder / "network.data")
        # Every restart holds the boundary exactly where it was, and starts where the best
        # attempt so far ended.
        held = net.boundary
        np.testing.assert_array_equal(data["positions"][held], net.start_positions[held])
        assert np.array_equal(data["positions"], net.start_positions) is (n == 1)
        assert f"min_style       {attempt['min_style']}" in (folder / "relax.lmp").read_text()
    assert result.log.count("Minimization stats") == len(attempts)
    assert result.log.count("# ===== lmpnet attempt") == len(attempts)


def test_a_failing_recovery_attempt_is_recorded_not_hidden(monkeypatch):
    # A fire time step far too large makes LAMMPS fail mid-run; that attempt is recorded, and
    # the best state reached before it is what the (not converged) result holds.
    net = _contrast(_small())
    monkeypatch.setattr(engine, "stable_timestep", lambda *args: 10.0)
    monkeypatch.setattr(engine, "RECOVERY_STYLES", ("fire",))
    with pytest.raises(lmpnet.ConvergenceError, match="LAMMPS error") as caught:
        lmpnet.relax(net, "quartic", ftol=1e-5)
    result = caught.value.result
    attempts = result.options["attempts"]
    assert attempts[-1]["min_style"] == "fire"
    assert attempts[-1]["stop_reason"].startswith("LAMMPS error")
    assert result.force_norm == min(a["force_norm"] for a in attempts[:-1])
    _says_how_well(result)


@pytest.mark.slow
@pytest.mark.parametrize("law", LAWS)
def test_contrast_on_the_paper_lattice(law):
    # LAMMPS-NOTES.md's case: 2900 nodes, half the bonds 1e6 stiffer. Measured: cg 1109
    # (harmonic) / 3278 (quartic) iterations to |F| 3 / 9, then hftn (harmonic) or fire.
    net = _contrast(lmpnet.make_network("I", seed=3))
    result = lmpnet.relax(net, law, ftol=1e-5)
    assert result.converged and result.options["attempts"][0]["force_norm"] > 1.0
    _agree(result, _reference(net, law))


# -- quartic springs that shrink to length 0 ---------------------------------------------------


def test_degree_one_and_two_nodes_and_dangling_chains():
    net = _dangling(lmpnet.make_network("I", seed=3))
    degree = net.degree[net.interior]
    assert (degree == 1).sum() >= 30 and (degree == 2).sum() >= 30
    for law in LAWS:
        result = lmpnet.relax(net, law)
        assert result.converged
        # Dangling nodes and chains sit on the node they hang from.
        assert (result.bond_lengths < 1e-9).sum() >= 30
        _agree(result, _reference(net, law, ftol=1e-12))
    # Tables give NaN at length 0: refused before LAMMPS runs.
    with pytest.raises(lmpnet.NetworkError, match="relax to length 0"):
        lmpnet.relax(net, "quartic", bond_style="table")


# -- class III at the largest deletion fraction ------------------------------------------------


def test_class_iii_largest_deletion_fraction_and_beyond():
    with pytest.raises(lmpnet.ParameterError, match="could be deleted") as caught:
        lmpnet.make_network("III", seed=3, delete_fraction=1.0)
    most = int(re.search(r"only (\d+)", str(caught.value)).group(1))
    base = lmpnet.make_network("I", seed=3)
    net = lmpnet.make_network("III", seed=3, delete_fraction=most / base.n_edges)
    assert net.n_edges == base.n_edges - most
    assert net.degree[net.interior].min() == 3
    # At the limit: every remaining edge has an end of degree 3 or less, so none is deletable.
    assert np.minimum(*net.degree[net.edges].T).max() <= 3
    assert net.degree.mean() < 3.6  # far below the rigidity threshold of 4
    for law in LAWS:
        _agree(lmpnet.relax(net, law), _reference(net, law, ftol=1e-12))
    with pytest.raises(lmpnet.ParameterError, match=f"only {most} "):
        lmpnet.make_network("III", seed=3, delete_fraction=(most + 1) / base.n_edges)


# -- large disorder: crossing edges and inverted triangles --------------------------------------


def _inverted_triangles(net: lmpnet.Network) -> int:
    """Triangles of the lattice whose orientation the disorder flipped."""
    regular = lmpnet.make_network("I", seed=3, dl=0.0)
    triangles = Delaunay(regular.positions).simplices
    a, b, c = (net.positions[triangles[:, k]] for k in range(3))
    ra, rb, rc = (regular.positions[triangles[:, k]] for k in range(3))

    def signed(p, q, r):
        u, v = q - p, r - p
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    return int((np.sign(signed(a, b, c)) != np.sign(signed(ra, rb, rc))).sum())


@pytest.mark.parametrize("kind", ["I", "III"])
@pytest.mark.parametrize("law", LAWS)
def test_largest_length_disorder(kind, law):
    net = lmpnet.make_network(kind, seed=3, dl=0.5)
    if kind == "I":
        assert _inverted_triangles(net) > 10  # the start is tangled
    _agree(lmpnet.relax(net, law), _reference(net, law, ftol=1e-12))


# -- floppy pieces: refused before LAMMPS runs ---------------------------------------------------


def test_a_piece_without_boundary_is_refused_when_the_network_is_built():
    net = _small()
    island = np.flatnonzero(np.linalg.norm(net.positions - net.positions.mean(0), axis=1) < 2.1)
    inside = np.isin(net.edges, island)
    cut = inside.any(axis=1) & ~inside.all(axis=1)  # edges from the island to the rest
    with pytest.raises(lmpnet.NetworkError, match=r"touches no boundary node"):
        net.keep_edges(~cut)
    with pytest.raises(lmpnet.NetworkError, match=r"node \d+ is interior and has no edge"):
        net.keep_edges(~np.isin(net.edges, island[:1]).any(axis=1))
    # Holding nothing in a connected network is refused too.
    with pytest.raises(lmpnet.NetworkError, match="no node is held"):
        net.replace(boundary=np.zeros(net.n_nodes, dtype=bool), held_positions=None)
    # Two pieces, each held by one node; releasing the second piece's node makes it floppy.
    two = lmpnet.Network(
        positions=[[0, 0], [1, 1], [5, 0], [6, 1]], edges=[[0, 1], [2, 3]],
        boundary=np.array([True, False, True, False]),
    )  # fmt: skip
    assert lmpnet.relax(two, engine="reference").converged
    with pytest.raises(lmpnet.NetworkError, match=r"nodes \[2, 3\] form a piece"):
        two.replace(boundary=np.array([True, False, False, False]))


# -- large shear with tables ------------------------------------------------------------------


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("gamma", [1.0, -1.0])
def test_shear_up_to_one_with_tables_follows_the_range(law, gamma):
    net = _small()
    result = lmpnet.relax(net, law, gamma=gamma, bond_style="table")
    assert result.options["table_max"] > 2 * result.bond_lengths.max()
    ref = _reference(net, law, gamma=gamma, ftol=1e-12)
    _agree(result, ref)
    # Tables differ from the exact law by the spline error only; its bound is reported.
    assert abs(result.energy - ref.energy) <= result.options["table_energy_error_bound"] + 1e-9
    # The same strain applied to a relaxed network (lmpnet.shear.shear).
    relaxed = lmpnet.relax(net, law, bond_style="table")
    sheared = shear(relaxed, gamma, bond_style="table")
    assert sheared.options["table_max"] > 2 * sheared.bond_lengths.max()
    _agree(sheared, _reference(net, law, positions=relaxed.positions, gamma=gamma, ftol=1e-12))


def test_a_table_too_short_for_the_shear_is_a_clear_error():
    net = _small()
    sheared = lmpnet.relaxation.sheared_positions(net, net.positions, 1.0)
    longest, longest_sheared = net.lengths().max(), net.lengths(sheared).max()
    table_max = round(float(longest + longest_sheared) / 2, 3)
    assert longest < table_max < longest_sheared
    assert lmpnet.relax(net, "quartic", bond_style="table", table_max=table_max).converged
    with pytest.raises(lmpnet.ParameterError, match="is below the longest start bond"):
        lmpnet.relax(net, "quartic", gamma=1.0, bond_style="table", table_max=table_max)


# -- tolerance below the floor, budgets too small, time limits ----------------------------------


@pytest.mark.parametrize("min_style", ["cg", "hftn"])
def test_ftol_below_the_floor_is_not_converged_with_what_was_reached(min_style):
    net = _small()
    with (
        pytest.warns(RuntimeWarning, match="far below"),
        pytest.raises(lmpnet.ConvergenceError) as caught,
    ):
        lmpnet.relax(net, "quartic", ftol=1e-15, min_style=min_style, attempt_maxeval=3000)
    result = caught.value.result
    assert "below the estimated round-off floor" in str(caught.value)
    assert "round-off floor" in result.stop_reason  # no pointless further attempts
    assert len(result.options["attempts"]) == 1
    assert not result.converged and 1e-15 < result.force_norm <= result.force_floor
    assert result.force_norm <= 1e-11
    _agree(result, _reference(net, "quartic"))


@pytest.mark.parametrize(
    ("options", "counter", "reason"),
    [
        ({"maxiter": 5}, "iterations", "max iterations"),
        ({"maxeval": 7}, "evaluations", "max force evaluations"),
        ({"maxeval": 7, "min_style": "fire", "timestep": 0.01}, "iterations", "max iterations"),
    ],
)
def test_a_budget_too_small_is_not_converged_and_not_retried(options, counter, reason):
    net = _small()
    with pytest.warns(RuntimeWarning, match="did not converge"):
        result = lmpnet.relax(net, "harmonic", strict=False, **options)
    assert not result.converged and result.force_norm > result.ftol
    assert len(result.options["attempts"]) == 1  # the caller's budget is not overridden
    limit = options.get("maxiter", options.get("maxeval"))
    assert getattr(result, counter) == limit  # fire: LAMMPS ignores maxeval, lmpnet does not
    assert reason in result.stop_reason
    _says_how_well(result)


def test_timeout_stops_minimize(tmp_path):
    net = lmpnet.make_network("III", seed=3)
    with pytest.warns(RuntimeWarning):
        result = lmpnet.relax(
            net, "quartic", ftol=1e-20, timeout=0.3, strict=False, workdir=tmp_path
        )
    deck = (tmp_path / "relax.lmp").read_text()
    assert "timer           timeout 0.3 every 1" in deck
    assert "timer           timeout off every 1" in deck  # lifted for the output's run 0
    assert not result.converged
    assert result.stop_reason.startswith("walltime limit reached")
    assert result.timings["lammps"] < 3.0
    assert len(result.options["attempts"]) == 1  # the time budget is spent: no retry
    _says_how_well(result)
    with pytest.raises(lmpnet.ParameterError, match="timeout = 0"):
        lmpnet.relax(net, timeout=0)


# -- NaN, infinities, overflow, LAMMPS errors mid-run ---------------------------------------------


def _bad_network_fields(net):
    nan, inf = float("nan"), float("inf")
    x = net.positions.copy()
    x[7] = [nan, 0.0]
    yield {"positions": x}, r"positions\[7\]"
    x = net.positions.copy()
    x[9, 1] = -inf
    yield {"positions": x}, r"positions\[9\]"
    for name in ("k", "l0", "rest_length"):
        values = np.ones(net.n_edges)
        values[3] = nan
        yield {name: values}, rf"{name}\[3\] = nan"
        values[3] = inf
        yield {name: values}, rf"{name}\[3\] = inf"
    yield {"cell": (0.0, 0.0, nan, 1.0)}, "cell"
    yield {"cell": (0.0, 0.0, inf, 1.0)}, "cell"
    yield {"l_tri": nan}, "l_tri"


def test_nan_and_inf_inputs_are_refused_naming_the_field():
    net = _small()
    for changes, match in _bad_network_fields(net):
        with pytest.raises(lmpnet.NetworkError, match=match):
            net.replace(**changes)
    nan, inf = float("nan"), float("inf")
    x = net.positions.copy()
    x[30] = [inf, inf]
    for kwargs, match in [
        ({"positions": x}, r"positions\[30\]"),
        ({"gamma": nan}, "gamma = nan"),
        ({"gamma": inf}, "gamma = inf"),
        ({"ftol": nan}, "ftol = nan"),
        ({"ftol": inf}, "ftol = inf"),
        ({"timestep": nan, "min_style": "fire"}, "timestep = nan"),
        ({"dmax": inf}, "dmax = inf"),
        ({"etol": nan}, "etol = nan"),
        ({"table_max": nan, "bond_style": "table"}, "table_max = nan"),
        ({"timeout": inf}, "timeout = inf"),
        ({"recover": "yes"}, "recover = 'yes'"),
    ]:
        with pytest.raises(ValueError, match=match):  # NetworkError or ParameterError
            lmpnet.relax(net, "harmonic", **kwargs)
    relaxed = lmpnet.relax(net, "harmonic", engine="reference")
    with pytest.raises(lmpnet.ParameterError, match="gamma = nan"):
        shear(relaxed, nan)


@pytest.mark.parametrize("engine_name", ["lammps", "reference"])
def test_stiffness_that_overflows_is_refused_before_any_engine_runs(engine_name):
    net = _small().replace(k=1e306)  # finite, but every energy overflows
    with pytest.raises(lmpnet.ParameterError, match="not finite in double precision"):
        lmpnet.relax(net, "quartic", engine=engine_name)


def test_lammps_error_mid_run_is_a_clear_error_with_the_log(tmp_path):
    net = _small()
    with pytest.raises(lmpnet.LammpsError, match=r"Bond atoms .* missing") as caught:
        lmpnet.relax(net, "harmonic", min_style="fire", timestep=100.0, workdir=tmp_path / "a")
    message = str(caught.value)
    assert "at step" in message  # mid-run, not at set-up
    assert "likely unstable" in message and "is stable" in message  # the time step to use
    with open(caught.value.log) as log:
        assert "ERROR" in log.read()
    with pytest.raises(lmpnet.LammpsError, match="table outer cutoff"):
        lmpnet.relax(
            net, "quartic", min_style="fire", timestep=100.0, bond_style="table",
            workdir=tmp_path / "b",
        )  # fmt: skip
