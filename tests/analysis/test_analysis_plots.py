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
