"""Plots (lmpnet.plot): each function draws the expected artists and returns the axes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.colors import LogNorm

from lmpnet import ParameterError, make_network, plot, relax
from lmpnet.analysis import LAWS, goodness_of_fit, qq, rank


@pytest.fixture
def ax():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


@pytest.fixture(scope="module")
def relaxed():
    return relax(make_network("III", seed=1, nx=6, ny=6), engine="reference")


@pytest.fixture(scope="module")
def samples():
    g = np.random.default_rng(0)
    return {"a": g.lognormal(0.0, 0.3, 500), "b": g.normal(1.0, 0.2, 500)}


def test_network_draws_every_edge_in_one_collection(ax, relaxed):
    net = relaxed.network
    assert plot.network(ax, net) is ax
    lines = ax.collections[0]
    assert isinstance(lines, LineCollection) and len(lines.get_segments()) == net.n_edges
    np.testing.assert_allclose(lines.get_segments()[0], net.positions[net.edges[0]])
    held = ax.collections[1].get_offsets()
    assert len(held) == net.boundary.sum()
    assert ax.get_aspect() == 1.0 and ax.get_xlabel() == "x / l_tri"


def test_network_of_a_relaxed_state_is_drawn_at_the_relaxed_positions(ax, relaxed):
    plot.network(ax, relaxed, boundary=False)
    segments = ax.collections[0].get_segments()
    np.testing.assert_allclose(segments[3], relaxed.positions[relaxed.network.edges[3]])
    assert len(ax.collections) == 1


def test_network_coloured_by_stretch_has_a_colour_bar(ax, relaxed):
    plot.network(ax, relaxed, color_by=relaxed.stretches, norm=LogNorm(0.5, 2),
                 colorbar="stretch", window=(1, 1, 3, 3))  # fmt: skip
    lines = ax.collections[0]
    np.testing.assert_array_equal(lines.get_array(), relaxed.stretches)
    assert isinstance(lines.norm, LogNorm)
    assert len(ax.figure.axes) == 2  # the colour bar
    assert ax.figure.axes[1].get_ylabel() == "stretch"
    assert ax.get_xlim() == (1, 3) and ax.get_ylim() == (1, 3)


def test_network_rejects_per_edge_values_of_the_wrong_length(ax, relaxed):
    with pytest.raises(ParameterError, match="one per edge"):
        plot.network(ax, relaxed, color_by=np.ones(3))


def test_network_without_axes_makes_a_figure(relaxed):
    ax = plot.network(None, relaxed.network)
    assert ax.collections
    plt.close(ax.figure)


def test_histogram_one_step_patch_per_sample_on_common_bins(ax, samples):
    assert plot.histogram(ax, samples, bins=20, xlabel="length / l_tri") is ax
    assert len(ax.patches) == 2
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["a", "b"]
    assert ax.get_ylabel() == "probability density" and ax.get_xlabel() == "length / l_tri"
    edges = [p.get_path().vertices[:, 0] for p in ax.patches]
    assert edges[0].min() == edges[1].min() and edges[0].max() == edges[1].max()


def test_histogram_of_a_single_array_has_no_legend(ax, samples):
    plot.histogram(ax, samples["a"], density=False)
    assert len(ax.patches) == 1 and ax.get_legend() is None and ax.get_ylabel() == "count"


def test_histogram_label_count_must_match(ax, samples):
    with pytest.raises(ParameterError, match="2 label"):
        plot.histogram(ax, [samples["a"]], labels=["x", "y"])


def test_qq_draws_thinned_points_and_the_diagonal(ax, samples):
    data = [qq(samples["a"], "lognormal"), goodness_of_fit(samples["b"], "normal")]
    assert plot.qq(ax, data, max_points=100) is ax
    points, other, diagonal = ax.lines
    assert len(points.get_xdata()) == 100 and len(other.get_xdata()) == 100
    assert points.get_ydata()[0] == samples["a"].min()  # the ends are kept
    assert points.get_ydata()[-1] == samples["a"].max()
    assert diagonal.get_label() == "y = x"
    assert ax.get_legend().get_texts()[0].get_text().startswith("lognormal, r = 0.99")


def test_qq_of_one_object_and_log_axes(ax, samples):
    plot.qq(ax, qq(samples["a"], "lognormal"), labels=["mine"], log=True, legend_below=True)
    assert len(ax.lines) == 2 and ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_legend().get_texts()[0].get_text() == "mine"


def test_qq_rejects_raw_samples(ax, samples):
    with pytest.raises(ParameterError, match="QQ or Fit"):
        plot.qq(ax, samples["a"])


def test_law_panel_one_series_per_law_best_first_and_starred(ax, samples):
    ranking = rank(samples["a"])
    assert plot.law_panel(ax, ranking, unit=" / l_tri", title="t") is ax
    assert len(ax.lines) == len(LAWS) + 1  # + the diagonal
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[0].startswith(f"★ {ranking.best}: A² = ")
    assert all(law in " ".join(texts) for law in LAWS)
    assert sum(text.startswith("★") for text in texts) == 1
    assert ax.lines[0].get_markersize() > ax.lines[1].get_markersize()
    assert ax.get_title() == "t" and ax.get_xlabel().endswith(" / l_tri")


def test_law_panel_lists_a_skipped_law_and_takes_a_sample(ax):
    x = np.concatenate([[0.0], np.random.default_rng(1).exponential(1.0, 300)])
    plot.law_panel(ax, x)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(text.startswith("lognormal: skipped") for text in texts)
    assert len([line for line in ax.lines if len(line.get_xdata())]) == 3 + 1


def test_fit_text_has_the_three_figures(samples):
    text = plot.fit_text(goodness_of_fit(samples["b"], "normal"))
    assert "A² = " in text and "(5 %: 0.751)" in text and "KS D = " in text and "r = " in text


def test_pore_distribution_log_log_and_hidden_slivers_counted(ax):
    areas = np.concatenate([[1e-9, 1e-8], np.random.default_rng(2).lognormal(0.0, 1.0, 400)])
    assert plot.pore_distribution(ax, {"relaxed": areas}, bins=15) is ax
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert len(ax.patches) == 1  # one stairs patch
    text = ax.get_legend().get_texts()[0].get_text()
    assert text == "relaxed (2 of 402 pores < 0.001 A0 not shown)"
    assert ax.get_xlabel() == "pore area / A0"


def test_degree_distribution_grouped_bars(ax):
    degrees = {"I": np.array([6, 6, 6, 3, 4]), "IV": np.array([4, 4, 5, 7])}
    assert plot.degree_distribution(ax, degrees) is ax
    assert len(ax.containers) == 2
    heights = [bar.get_height() for bar in ax.containers[0]]
    assert heights[6] == pytest.approx(0.6) and sum(heights) == pytest.approx(1.0)
    assert list(ax.get_xticks()) == [3, 4, 5, 6, 7]
    assert ax.get_ylabel() == "fraction of nodes"


def test_degree_distribution_rejects_non_integers(ax):
    with pytest.raises(ParameterError, match="non-negative integers"):
        plot.degree_distribution(ax, np.array([1.5, 2.0]))


def test_failure_one_curve_and_one_broken_count_per_run(ax):
    from lmpnet.failure import load_to_failure

    net = make_network("I", seed=3, nx=10, ny=10)
    runs = [load_to_failure(relax(net, engine="reference"), t, step=0.1, max_strain=3.0)
            for t in (2.0, 2.4)]  # fmt: skip
    out = plot.failure(ax, runs, ["2.0", "2.4"])
    assert out is ax and len(ax.get_lines()) == 2 + sum(r.rigidity_lost_at is not None
                                                        for r in runs)  # fmt: skip
    broken = ax.twin.get_lines()
    assert len(broken) == 2 and broken[0].get_ydata()[-1] == len(runs[0].broken)
    np.testing.assert_array_equal(ax.get_lines()[0].get_ydata(), runs[0].curve)
    with pytest.raises(ParameterError, match="label"):
        plot.failure(ax, runs, ["one"])
