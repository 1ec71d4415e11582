"""Figures of two-factor studies: readable styles, the legend inside the figure, a caption."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.colors import to_rgb

from ablate_rl.analysis import plots

ARMS = [f"init={i}, algo.warmup_steps={w}" for i in ("lecun", "kaiming", "orthogonal") for w in (0, 10000)]


def test_two_factor_arms_get_colour_by_first_factor_and_style_by_second():
    look = plots.styles(ARMS)
    assert look[ARMS[0]][0] == look[ARMS[1]][0] != look[ARMS[2]][0]
    assert look[ARMS[0]][1] != look[ARMS[1]][1] and look[ARMS[0]][1] == look[ARMS[2]][1]
    assert plots.short_label(ARMS[1]) == "init=lecun, warmup_steps=10000"


def test_six_plain_arms_get_six_distinct_colours():
    colours = [np.array(to_rgb(c)) for c in plots.palette(list("abcdef")).values()]
    gaps = [np.abs(x - y).sum() for i, x in enumerate(colours) for y in colours[i + 1 :]]
    assert min(gaps) > 0.3  # no two within 0.3 in summed RGB distance


def test_legend_and_caption_fit_inside_the_figure():
    steps = np.arange(0, 11) * 1000
    summary = pd.DataFrame(
        [
            {"arm": a, "env": e, "step": s, "mean": s / 20, "low": s / 25, "high": s / 18, "n": 5}
            for a in ARMS
            for e in ("cartpole_balance", "cheetah_run", "walker_run")
            for s in steps
        ]
    )
    fig = plots.plot_curves(summary, hue_order=ARMS, title="t", caption="Lines: mean; bands: 95% t CI. Seeds: 5.")
    fig.canvas.draw()
    legend = fig.legends[0]
    box = legend.get_window_extent().transformed(fig.transFigure.inverted())
    assert box.x0 >= 0 and box.x1 <= 1 and box.y0 >= 0
    assert legend.get_title().get_text().startswith("Lines: mean")
    assert [t.get_text() for t in legend.get_texts()][1] == "init=lecun, warmup_steps=10000"


def test_redrawing_the_same_figure_rewrites_the_same_pdf_bytes(tmp_path):
    import matplotlib.pyplot as plt

    pdfs = []
    for out in (tmp_path / "a", tmp_path / "b"):
        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, 1])
        pdfs.append(plots.save_figure(fig, out, "f")[1].read_bytes())
    assert b"CreationDate" not in pdfs[0] and pdfs[0] == pdfs[1]


def summary_frame(arms=("a", "b"), steps=(0, 1000, 2000), n=5, mean=500.0, half=700.0) -> pd.DataFrame:
    """A curve summary whose intervals (mean ± half) run past [0, 1000] when half > 500."""
    return pd.DataFrame(
        [
            {
                "arm": a,
                "env": "cartpole_balance",
                "step": s,
                "mean": mean,
                "low": mean - half,
                "high": mean + half,
                "n": n,
            }
            for a in arms
            for s in steps
        ]
    )


def band_ys(ax) -> np.ndarray:
    """The y of every vertex of the panel's shaded bands."""
    paths = [p for c in ax.collections for p in c.get_paths()]
    return np.concatenate([p.vertices[:, 1] for p in paths]) if paths else np.array([])


def horizontal_lines(ax) -> list:
    """The panel's `axhline`s (x from 0 to 1 in axes coordinates)."""
    return [line for line in ax.lines if list(line.get_xdata()) == [0, 1]]


def test_bands_are_clipped_to_the_limits():
    fig = plots.plot_curves(summary_frame(), limits=(0.0, 1000.0))
    ys = band_ys(fig.axes[0])
    assert len(ys) and ys.min() == 0.0 and ys.max() == 1000.0
    unclipped = band_ys(plots.plot_curves(summary_frame()).axes[0])
    assert unclipped.min() == -200.0 and unclipped.max() == 1200.0
    open_top = band_ys(plots.plot_curves(summary_frame(), limits=(0.0, None)).axes[0])
    assert open_top.min() == 0.0 and open_top.max() == 1200.0


def test_on_a_log_axis_a_band_reaching_zero_stops_a_decade_below_the_smallest_mean():
    frame = summary_frame()
    frame[["mean", "low", "high"]] = frame[["mean", "low", "high"]] / 1000.0  # KL-sized, bands reach below 0
    ax = plots.plot_kl(frame, limits=(0.0, None), yscale="log").axes[0]
    ys = band_ys(ax)
    assert ax.get_yscale() == "log" and len(ys)
    assert ys.min() == frame["mean"][frame["mean"] > 0].min() / 10 and np.isfinite(ax.get_ylim()).all()


def test_fewer_than_three_runs_are_drawn_as_runs_not_as_a_band():
    summary = summary_frame(arms=("a",), n=2)
    runs = pd.DataFrame(
        [
            {"arm": "a", "env": "cartpole_balance", "run": r, "step": s, "value": v + s / 10}
            for r, v in (("r0", 300.0), ("r1", 700.0))
            for s in (0, 1000, 2000)
        ]
    )
    ax = plots.plot_curves(summary, runs=runs).axes[0]
    assert len(band_ys(ax)) == 0
    ys = sorted(tuple(line.get_ydata()) for line in ax.lines)
    assert ys == [(300.0, 400.0, 500.0), (500.0, 500.0, 500.0), (700.0, 800.0, 900.0)]  # the two runs and the mean
    alone = plots.plot_curves(summary).axes[0]  # no runs given: the mean alone, still no band
    assert len(band_ys(alone)) == 0 and len(alone.lines) == 1
    # at three runs the band is back (and each step with fewer than three is left out of it)
    assert len(band_ys(plots.plot_curves(summary_frame(arms=("a",), n=3), runs=runs).axes[0]))


def test_a_single_point_gets_a_marker_and_an_error_bar():
    ax = plots.plot_curves(summary_frame(steps=(0,), half=100.0)).axes[0]
    assert [line.get_marker() for line in ax.lines].count("o") == 2  # each arm's one-point mean
    assert len(ax.containers) == 2  # and an error bar each: the band of one step
    several = plots.plot_curves(summary_frame()).axes[0]
    assert "o" not in [line.get_marker() for line in several.lines] and not several.containers


def test_threshold_lines_only_for_the_arms_that_train_under_them():
    summary = summary_frame(arms=("a", "b", "c"), mean=0.01, half=0.001)
    labels = {"b": "B", "c": "C"}
    ax = plots.plot_kl(summary, thresholds={}).axes[0]
    assert horizontal_lines(ax) == []
    fig = plots.plot_kl(summary, thresholds={"b": {"KL-cutoff threshold": 0.02}}, labels=labels)
    (line,) = horizontal_lines(fig.axes[0])
    assert list(line.get_ydata()) == [0.02, 0.02]
    assert line.get_color() == plots.styles(["a", "b", "c"])["b"][0]  # one arm's line: that arm's colour
    assert "KL-cutoff threshold 0.02" in [t.get_text() for t in fig.legends[0].get_texts()]
    shared = {"b": {"KL-cutoff threshold": 0.01}, "c": {"KL-cutoff threshold": 0.01}, "x": {"max KL": 0.5}}
    fig = plots.plot_kl(summary, thresholds=shared, labels=labels)
    (line,) = horizontal_lines(fig.axes[0])  # arm x is not drawn: nor is its line
    assert line.get_color() == "k" and "KL-cutoff threshold 0.01 (B, C)" in [
        t.get_text() for t in fig.legends[0].get_texts()
    ]


def test_aggregate_axes_say_how_the_score_is_normalised():
    from ablate_rl.analysis.aggregate import normalised_label

    taus = np.linspace(0, 1, 5)
    profile = ({"a": taus}, {"a": (taus, taus)})
    label = normalised_label(what="final return")
    fig = plots.plot_aggregate({"a": 0.5}, {"a": (0.4, 0.6)}, profile, None, taus=taus, score_label=label)
    assert fig.axes[0].get_xlabel() == "IQM of normalised score (final return / 1000)"
    assert fig.axes[1].get_xlabel() == "τ, normalised score (final return / 1000)"
