"""Issue 18: sweeps as scenes, collapsed bonds handled, results that come back whole.

What is proven here:

- ``[sweep]`` is validated like every scene key (errors name the key and the value; a list
  given to a scalar key outside ``[sweep]`` points at ``[sweep]``), its grid and extra points
  are scenes of their own, and ``to_toml`` round-trips it;
- ``run_scene`` runs a sweep into one store keyed by point and seed, resumable, summarized per
  point (mean, std and count of every scalar; failed seeds named), and drawn as the measured
  quantity against the swept parameter;
- worker processes work from a plain script without a ``__main__`` guard (a subprocess);
- collapsed values are left out of the rankings by default, said in every summary, and kept on
  request (the lognormal then skipped, and said why);
- ``read_realization(key).relaxed()`` works on scene stores; resuming compares the parsed
  scene (a comment does not block it), says what differs otherwise; ``resume=False`` moves the
  old store aside; Ctrl-C leaves a consolidated store and prints one line;
- class IV keeps the paper's density when only ``n_nodes`` is given; ``to_networkx(plain=True)``
  is writable as GraphML, with the relaxed length on each edge.
"""

from __future__ import annotations

import io
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import networkx as nx
import numpy as np
import pytest

import lmpnet
import lmpnet.run.summary
from lmpnet.errors import ParameterError
from lmpnet.run import draw_figures, realization_scalars, run_scene, summarize
from lmpnet.scene import load_scene, plan, run_realization
from lmpnet.store import Store

SCRIPT = Path(sys.executable).parent / "lmpnet"

SWEEP = """\
# a small sweep: class III, two deletion fractions, both laws
[network]
kind = "III"
nx = 8
ny = 8
realizations = 2

[sweep]
"network.delete_fraction" = [0.1, 0.2]
"law.name" = ["harmonic", "quartic"]

[measure]
quantities = ["modulus", "lengths", "figures"]
"""


def _lengths_scene(collapsed: str = "exclude") -> str:
    return textwrap.dedent(f"""\
        [network]
        kind = "IV"
        n_nodes = 300
        realizations = 2

        [measure]
        quantities = ["lengths"]
        collapsed = "{collapsed}"
        """)


# -- the format ---------------------------------------------------------------------------------


def test_a_list_for_a_scalar_key_points_at_sweep():
    with pytest.raises(ParameterError, match=r"network\.delete_fraction = \[0\.1, 0\.2\]: "
                       r"expected a finite number.*\[sweep\]") as error:  # fmt: skip
        load_scene('[network]\nkind = "III"\ndelete_fraction = [0.1, 0.2]\n'
                   '[measure]\nquantities = ["degrees"]')  # fmt: skip
    assert '"network.delete_fraction" = [0.1, 0.2]' in str(error.value)


def test_a_sweep_is_a_grid_of_scenes_and_round_trips():
    scene = load_scene(SWEEP)
    assert scene.is_sweep and len(scene.points) == 4
    settings = [dict(p.setting) for p in scene.points]
    assert settings[1] == {"network.delete_fraction": 0.1, "law.name": "quartic"}  # first slowest
    assert [p.scene.law.name for p in scene.points] == ["harmonic", "quartic"] * 2
    assert [p.scene.network.params["delete_fraction"] for p in scene.points] == [0.1, 0.1, 0.2, 0.2]
    assert all(not p.scene.is_sweep for p in scene.points)
    again = load_scene(scene.to_toml())
    assert again == scene and [p.setting for p in again.points] == [p.setting for p in scene.points]
    # TOML's own dotted keys are the same sweep
    dotted = SWEEP.replace('"network.delete_fraction"', "network.delete_fraction")
    assert load_scene(dotted) == scene


@pytest.mark.parametrize("sweep, message", [
    ('"network.delete_fractio" = [0.1]', "unknown key 'network.delete_fractio' for class III"),
    ('"network.delete_fraction" = [0.1, 0.95]',
     r"sweep point network.delete_fraction = 0.95: network.delete_fraction = 0.95 asks for"),
    ('"law.name" = ["harmonic", "cubic"]', r"law.name = 'cubic': expected one of"),
    ('"network.delete_fraction" = 0.1', r'sweep."network.delete_fraction" = 0.1: expected a '
                                        "non-empty list"),
    ('"network.delete_fraction" = [0.1, 0.1]', "repeats a value"),
    ('"network.realizations" = [1, 2]', "cannot be swept: every point runs the same seeds"),
    ('"net.x" = [1]', "sweep key 'net.x': expected a scene key 'section.name'"),
    ('"network.nx" = [8]', r"network.nx is set in \[network\] and swept in \[sweep\]"),
])  # fmt: skip
def test_sweep_errors_name_the_key_and_the_value(sweep, message):
    text = f'[network]\nkind = "III"\nnx = 8\nny = 8\n[sweep]\n{sweep}\n' \
           '[measure]\nquantities = ["degrees"]\n'  # fmt: skip
    with pytest.raises(ParameterError, match=message):
        load_scene(text)


def test_extra_points_stand_beside_the_grid():
    scene = load_scene("fig6b_modulus_class3")
    extra = [p for p in scene.points if p.extra]
    assert [(p.scene.network.kind, p.scene.law.name) for p in extra] == [
        ("IV", "harmonic"), ("IV", "quartic")]  # fmt: skip
    assert {p.scene.network.kind for p in scene.points if not p.extra} == {"III"}
    assert load_scene(scene.to_toml()) == scene


@pytest.mark.parametrize("name", ["fig4a_qq_lengths_class2", "fig4b_qq_lengths_class3",
                                  "fig6_modulus_class2"])  # fmt: skip
def test_the_papers_figure_4_and_6_scenes_are_single_sweeps(name):
    scene = load_scene(name)
    assert scene.is_sweep and len(scene.points) >= 5 and scene.network.realizations == 10


# -- running a sweep ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    file = folder / "sweep.toml"
    file.write_text(SWEEP)
    scene = load_scene(file)
    report = run_scene(scene, folder / "sweep.h5", processes=2, progress=False)
    return scene, report, folder


def test_a_sweep_runs_into_one_store_keyed_by_point_and_seed(swept):
    scene, report, _folder = swept
    keys = {f"p{p:03d}_seed_{s:05d}" for p in range(4) for s in (0, 1)}
    assert report.ok and set(report.computed) == keys
    with h5py.File(report.path, "r") as f:  # consolidated, one file
        assert set(f["realizations"]) == keys
    point = scene.points[3].scene  # delete_fraction 0.2, quartic
    alone = run_realization(point, plan(point), 1)
    stored = Store(report.path).read_realization("p003_seed_00001").mapping()
    assert np.array_equal(stored["relax"]["positions"], alone["relax"]["positions"])
    assert stored["shear_modulus"]["mu"] == alone["shear_modulus"]["mu"]
    again = run_scene(scene, report.path, processes=1, progress=False)
    assert again.computed == () and len(again.skipped) == 8


def test_a_sweep_is_summarized_per_point_with_mean_std_and_count(swept):
    scene, report, _ = swept
    points = report.summary["points"]
    assert list(points) == ["p000", "p001", "p002", "p003"]
    for point in scene.points:
        entry = points[point.name]
        assert entry["setting"] == dict(point.setting) and entry["seeds"] == 2
        results = [Store(report.path).read_realization(f"{point.name}_seed_{s:05d}").mapping()
                   for s in (0, 1)]  # fmt: skip
        ratio = [r["shear_modulus"]["ratio"] for r in results]
        got = entry["scalars"]["shear_modulus.ratio"]
        assert got["n"] == 2 and got["mean"] == pytest.approx(np.mean(ratio), rel=1e-14)
        assert got["std"] == pytest.approx(np.std(ratio, ddof=1), rel=1e-12)
        assert "lengths.relaxed.mean" in entry["scalars"] and "relax.energy" in entry["scalars"]
    text = report.text()
    assert "p003 network.delete_fraction = 0.2, law.name = 'quartic':" in text
    assert "mu/mu0 = " in text and "(mean +- std over 2 seeds)" in text
    summary = Store(report.path).read_summary().mapping()
    assert summary["points"]["p001"]["scalars"]["shear_modulus.ratio"]["n"] == 2


def test_a_sweep_is_drawn_against_the_swept_parameter(swept):
    _, report, folder = swept
    assert {p.name for p in report.figures} == {"sweep_modulus.png", "sweep_lengths.png"}
    out = subprocess.run([str(SCRIPT), "plot", str(report.path), "-o", str(folder / "again")],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert (folder / "again" / "sweep_modulus.png").stat().st_size > 10_000


def test_failed_seeds_are_named_beside_every_aggregate(tmp_path):
    text = textwrap.dedent("""\
        [network]
        kind = "III"
        seed = 1
        realizations = 4
        nx = 8
        ny = 8

        [sweep]
        "network.delete_fraction" = [0.2, 0.4]

        [measure]
        quantities = ["lengths", "degrees"]
        """)  # seeds 3 and 4 cannot reach 40 %
    report = run_scene(load_scene(text), tmp_path / "f.h5", processes=1, progress=False)
    assert sorted(report.failed) == ["p001_seed_00003", "p001_seed_00004"]
    entry = report.summary["points"]["p001"]
    assert entry["seeds"] == 2 and entry["failed_seeds"] == [3, 4]
    assert entry["scalars"]["lengths.relaxed.mean"]["n"] == 2
    assert "over 2 of 4 seeds; seeds 3, 4 failed, left out" in report.text()


def test_a_plain_script_without_a_main_guard_runs_workers(tmp_path):
    script = tmp_path / "study.py"
    script.write_text(
        textwrap.dedent(f"""\
        from lmpnet.run import run_scene
        from lmpnet.scene import load_scene
        from lmpnet.sweep import modulus_sweep

        print("study starts")
        sweep = modulus_sweep("II", "dl", [0.0, 0.2], seeds=[0, 1], nx=6, ny=6, processes=2,
                              progress=False)
        print("sweep", sweep.mu.shape)
        report = run_scene(load_scene({SWEEP!r}), {str(tmp_path / "s.h5")!r}, processes=2,
                           progress=False)
        print("run", report.ok, report.runner)
        """)
    )
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300, cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("study starts") == 1  # the workers did not run the script again
    assert "sweep (2, 2)" in out.stdout and "run True 2 processes" in out.stdout


# -- collapsed values ---------------------------------------------------------------------------


def _summary(text: str):
    scene = load_scene(text)
    results = [run_realization(scene, None, seed) for seed in scene.seeds]
    return scene, results, summarize(scene, None, results)


def test_collapsed_lengths_are_left_out_of_the_ranking_and_said():
    _scene, results, summary = _summary(_lengths_scene())
    pooled = np.concatenate([r["lengths"]["relaxed"] for r in results])
    collapsed = int((pooled <= 1e-6).sum())
    assert collapsed > 0  # class IV has collapsed bonds
    excluded = summary["excluded"]["lengths"]["relaxed"]
    assert excluded == {"count": collapsed, "tolerance": 1e-6, "of": pooled.size}
    ranking = summary["rank"]["lengths"]["relaxed"]
    assert ranking.n == pooled.size - collapsed and not ranking.skipped
    assert summary["pool"]["lengths"]["relaxed"].size == pooled.size  # the pool keeps them
    report_lines = "\n".join(lmpnet.run.summary.summary_lines(summary))
    assert f"{collapsed} of {pooled.size} values <= 1e-06 (collapsed) left out" in report_lines


def test_kept_collapsed_lengths_are_ranked_and_said():
    _, results, summary = _summary(_lengths_scene("keep"))
    pooled = np.concatenate([r["lengths"]["relaxed"] for r in results])
    ranking = summary["rank"]["lengths"]["relaxed"]
    assert ranking.n == pooled.size and "excluded" not in summary
    assert "collapsed values kept" in "\n".join(lmpnet.run.summary.summary_lines(summary))


def test_a_skipped_law_is_said_with_its_reason():
    sample = np.concatenate([np.zeros(5), np.random.default_rng(0).uniform(0.5, 1.5, 200)])
    ranking = lmpnet.analysis.rank(sample)
    line = lmpnet.run.summary.ranking_line("lengths", "relaxed", ranking, None)
    assert "lognormal skipped: the lognormal law needs positive data; the sample has 5" in line


# -- the store round trip -----------------------------------------------------------------------


def test_relaxed_comes_back_from_a_scene_store(swept):
    scene, report, _ = swept
    relaxed = Store(report.path).read_realization("p001_seed_00000").relaxed()
    point = scene.points[1].scene
    direct = lmpnet.relax(lmpnet.scene.build_network(point, 0), point.law.name)
    assert relaxed.law == "quartic" and relaxed.converged
    assert np.array_equal(relaxed.positions, direct.positions)
    assert np.array_equal(relaxed.network.edges, direct.network.edges)
    assert np.allclose(relaxed.bond_lengths, direct.bond_lengths, rtol=0, atol=1e-14)
    assert np.allclose(relaxed.bond_forces, direct.bond_forces, rtol=0, atol=1e-12)


def test_relaxed_comes_back_from_a_plain_scene_store(tmp_path):
    scene = load_scene("quick")
    report = run_scene(scene, tmp_path / "q.h5", processes=1, progress=False)
    relaxed = Store(report.path).read_realization("seed_00001").relaxed()
    assert relaxed.network.seed == 1 and relaxed.converged
    assert np.array_equal(relaxed.positions, run_realization(scene, None, 1)["relax"]["positions"])


def test_resuming_compares_the_parsed_scene(tmp_path):
    text = _lengths_scene()
    path = tmp_path / "r.h5"
    run_scene(load_scene(text), path, processes=1, progress=False)
    commented = load_scene("# one more comment line\n" + text.replace("[measure]", "[measure]\n"))
    again = run_scene(commented, path, processes=1, progress=False)
    assert again.computed == () and len(again.skipped) == 2
    other = load_scene(text.replace("realizations = 2", "realizations = 3"))
    with pytest.raises(ValueError, match=r"holds another scene: network.realizations = 2 in the "
                       r"store, 3 now; .*--no-resume"):  # fmt: skip
        run_scene(other, path, processes=1, progress=False)


def test_no_resume_moves_the_old_store_aside_and_starts_afresh(tmp_path):
    text = _lengths_scene()
    path = tmp_path / "r.h5"
    run_scene(load_scene(text), path, processes=1, progress=False)
    other = load_scene(text.replace("realizations = 2", "realizations = 1"))
    fresh = run_scene(other, path, processes=1, progress=False, resume=False)
    assert fresh.computed == ("seed_00000",) and fresh.replaced is not None
    old = Path(fresh.replaced)
    assert old.name.startswith("r.h5.replaced-") and Store(old).done() == {
        "seed_00000",
        "seed_00001",
    }
    assert Store(path).done() == {"seed_00000"}
    assert f"was moved to {old}" in fresh.text()


def _interrupted_run(tmp_path, wait_for_a_realization: bool):
    scene_file = tmp_path / "slow.toml"
    scene_file.write_text(
        textwrap.dedent("""\
        [network]
        kind = "II"
        realizations = 8

        [measure]
        quantities = ["modulus"]
        """)
    )
    path = tmp_path / "slow.h5"
    env = dict(os.environ)
    env.pop("LD_LIBRARY_PATH", None)
    run = subprocess.Popen([str(SCRIPT), "run", str(scene_file), "--out", str(path), "-p", "2",
                            "--no-progress"], env=env, text=True, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and run.poll() is None:
        if Path(f"{path}.d/meta.h5").exists() and (not wait_for_a_realization
                                                   or Store(path).done()):  # fmt: skip
            break
        time.sleep(0.01)
    time.sleep(0.2)
    os.killpg(run.pid, signal.SIGINT)  # as Ctrl-C does: the whole process group
    try:
        _out, err = run.communicate(timeout=120)
    except subprocess.TimeoutExpired:  # a hung run must not outlive the test (it once held
        os.killpg(run.pid, signal.SIGKILL)  # MPI tests up for their whole timeout)
        _out, err = run.communicate()
        pytest.fail(f"lmpnet run did not exit within 120 s of Ctrl-C (killed):\n{err[-2000:]}")
    return run.returncode, err, path


@pytest.mark.parametrize("wait", [False, True], ids=["early", "after-one"])
def test_ctrl_c_prints_one_line_and_leaves_a_consolidated_store(tmp_path, wait):
    code, err, path = _interrupted_run(tmp_path, wait)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 130 and len(lines) == 1, err
    assert lines[0].startswith("lmpnet run: interrupted: the store keeps ")
    assert "the same command resumes it" in lines[0] and "Traceback" not in err
    assert path.exists()
    with h5py.File(path, "r") as f:
        kept = len(f["realizations"])
    assert f"keeps {kept} of 8 realizations" in lines[0]
    if wait:
        assert kept >= 1


# -- smaller ------------------------------------------------------------------------------------


def test_class_iv_keeps_the_papers_density_with_n_nodes_alone():
    assert lmpnet.make_network("IV", seed=0).params["side"] == 49.0
    small = lmpnet.make_network("IV", seed=0, n_nodes=674)
    assert small.params["side"] == pytest.approx(math.sqrt(674 / (2696 / 49**2)), rel=1e-15)
    assert small.params["side"] == pytest.approx(24.5, rel=1e-15)
    assert lmpnet.make_network("IV", seed=0, n_nodes=674, side=30.0).params["side"] == 30.0


def test_to_networkx_plain_writes_graphml_with_relaxed_lengths():
    net = lmpnet.make_network("IV", seed=1, n_nodes=200)
    relaxed = lmpnet.relax(net, "harmonic", engine="reference")
    graph = net.to_networkx(relaxed.positions, plain=True)
    buffer = io.BytesIO()
    nx.write_graphml(graph, buffer)
    back = nx.read_graphml(io.BytesIO(buffer.getvalue()), node_type=int)
    lengths = np.array([back.edges[i, j]["length"] for i, j in net.edges.tolist()])
    assert np.array_equal(lengths, relaxed.bond_lengths)  # GraphML keeps doubles' 17 digits
    pos = {v: (d["x"], d["y"]) for v, d in back.nodes(data=True)}
    again = lmpnet.Network.from_networkx(back, pos=pos, boundary="attribute")
    assert np.array_equal(again.positions, relaxed.positions)
    assert np.array_equal(again.boundary, net.boundary)


def test_realization_scalars_leave_flags_seeds_and_timings_out():
    scalars = realization_scalars({"seed": 3, "timings": {"relax": 1.0}, "relax": {
        "converged": True, "energy": 2.5, "options": {"ftol": 1e-10}},
        "lengths": {"relaxed": np.array([1.0, 3.0])}})  # fmt: skip
    assert scalars == {"relax.energy": 2.5, "lengths.relaxed.mean": 2.0}


def test_draw_figures_on_a_plain_store_has_integer_seed_ticks(tmp_path):
    report = run_scene(load_scene("quick"), tmp_path / "q.h5", processes=1, progress=False)
    assert report.ok
    files = draw_figures(report.path, tmp_path / "figs")
    assert any(p.name == "network.png" for p in files)


def test_a_sweep_gets_one_deck_folder_per_point(tmp_path):
    from lmpnet.run import write_decks

    written = write_decks(load_scene(SWEEP), tmp_path / "decks", seeds=[0])
    assert [str(p.relative_to(tmp_path / "decks")) for p in written] == [
        f"p{i:03d}/seed_00000" for i in range(4)]  # fmt: skip

    def style(point):
        deck = (tmp_path / f"decks/{point}/seed_00000/relax.lmp").read_text().splitlines()
        return next(line.split()[1] for line in deck if line.startswith("bond_style"))

    assert [style(f"p{i:03d}") for i in range(4)] == ["harmonic", "class2"] * 2  # the laws


def test_a_sweep_over_the_class_writes_back_without_one_class_defaults():
    # class I's defaults (nx, ny, dl, ...) are no parameters of class IV: to_toml says neither's
    text = ('[network]\nrealizations = 1\n[sweep]\n"network.kind" = ["I", "IV"]\n'
            '[measure]\nquantities = ["lengths"]\n')  # fmt: skip
    scene = load_scene(text)
    again = load_scene(scene.to_toml())
    assert again == scene
    assert [p.scene.network.kind for p in again.points] == ["I", "IV"]
    assert "nx" not in scene.to_dict()["network"]


def test_with_settings_changes_keys_and_checks_them():
    scene = load_scene("fig4b_qq_lengths_class3")
    small = scene.with_settings({"network.realizations": 2, "network.nx": 12, "network.ny": 14})
    assert small.is_sweep and len(small.points) == len(scene.points)
    assert all(p.scene.network.params["nx"] == 12 for p in small.points)
    assert small.network.realizations == 2 and small.name == scene.name
    assert [p.setting for p in small.points] == [p.setting for p in scene.points]
    with pytest.raises(ParameterError, match=r"network\.nx = 1\.5: expected an integer"):
        scene.with_settings({"network.nx": 1.5})
    with pytest.raises(ParameterError, match="swept in \\[sweep\\]"):
        scene.with_settings({"network.delete_fraction": 0.1})
    with pytest.raises(ParameterError, match="expected a dotted key"):
        scene.with_settings({"realizations": 2})


def test_a_sweep_realizations_key_names_its_point():
    from lmpnet.run.realization import point_key, point_scene

    scene = load_scene(SWEEP)
    for point in scene.points:
        assert point_scene(scene, point_key(point, 7)) == point.scene
    assert point_key(scene.points[3], 7) == "p003_seed_00007"
    with pytest.raises(KeyError, match="names no point"):
        point_scene(scene, "p099_seed_00000")
