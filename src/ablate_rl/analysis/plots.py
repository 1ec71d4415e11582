"""Figures: learning curves, KL per update, initial action distributions, aggregates.

Every function takes summary frames (see `scores.curve_summary`) and returns a matplotlib
Figure; `save_figure` writes PNG and PDF. The Agg backend is selected on import.
"""

from __future__ import annotations

import io
import math
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ablate_rl.logger import atomic_write_bytes  # noqa: E402

STEP_LABEL = "environment steps"
#: An arm seen by fewer runs than this on a panel gets no band (a t interval from 2 runs spans
#: 12.7 standard errors): its runs are drawn instead.
MIN_BAND_RUNS = 3


#: Okabe-Ito's colourblind-safe set, ordered so that any first six are told apart on white
COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#000000", "#56B4E9", "#D55E00", "#999999")
LINESTYLES = ("-", "--", ":", "-.")


def palette(names) -> dict[str, str]:
    """One distinct colourblind-safe colour per name, stable in the given order (cycling
    beyond eight; `styles` then tells the arms apart by line style)."""
    names = list(dict.fromkeys(names))
    return {name: COLOURS[i % len(COLOURS)] for i, name in enumerate(names)}


def _factors(label: str) -> list[tuple[str, str]] | None:
    """`init=lecun, algo.warmup_steps=0` -> [(init, lecun), (algo.warmup_steps, 0)]; None for a plain label."""
    parts = [p.partition("=") for p in str(label).split(", ")]
    return [(k, v) for k, _, v in parts] if len(parts) > 1 and all(eq for _, eq, _ in parts) else None


def styles(names) -> dict[str, tuple[str, str]]:
    """`{name: (colour, linestyle)}`. Two-factor arm labels (`a=x, b=y`) get their colour from
    the first factor and their line style from the second, so the design is readable at a
    glance; other labels get distinct colours (and line styles past eight)."""
    names = list(dict.fromkeys(names))
    parsed = [_factors(n) for n in names]
    pairs = [p for p in parsed if p is not None and len(p) == 2]
    if names and len(pairs) == len(parsed):
        first = palette([p[0][1] for p in pairs])
        second = {v: LINESTYLES[i % len(LINESTYLES)] for i, v in enumerate(dict.fromkeys(p[1][1] for p in pairs))}
        return {n: (first[p[0][1]], second[p[1][1]]) for n, p in zip(names, pairs)}
    colours = palette(names)
    return {n: (colours[n], LINESTYLES[(i // len(COLOURS)) % len(LINESTYLES)]) for i, n in enumerate(names)}


def short_label(label: str) -> str:
    """A display label: `init=lecun, algo.warmup_steps=0` -> `init=lecun, warmup_steps=0`."""
    parsed = _factors(label)
    return ", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in parsed) if parsed else str(label)


def facet_axes(n: int, ncols: int = 3, size=(4.0, 3.0)):
    """A figure with `n` panels on a grid (unused panels removed)."""
    ncols = max(1, min(ncols, n))
    nrows = max(1, math.ceil(n / ncols))
    if n == 1:  # room for the legend and the title
        size = (max(size[0], 5.5), max(size[1], 3.6))
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(size[0] * ncols, size[1] * nrows), squeeze=False, layout="constrained"
    )
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.remove()
    return fig, flat[:n]


def _finish(fig, axes, handles_labels, title, caption: str | None = None):
    """A wrapped title, and below the panels one legend (as many columns as its labels fit)
    headed by the caption; constrained layout keeps all of it inside the figure, which grows by
    the legend's and the caption's height so that the panels keep theirs."""
    handles, labels = handles_labels
    wrap = max(40, int(fig.get_figwidth() * 14))
    caption = textwrap.fill(caption, width=wrap) if caption else None
    caption_lines = caption.count("\n") + 1 if caption else 0
    if handles:
        widest = max(len(str(label)) for label in labels) * 0.075 + 0.8  # inches at the default font
        ncol = max(1, min(len(labels), int(fig.get_figwidth() // widest)))
        rows = math.ceil(len(labels) / ncol)
        fig.set_figheight(fig.get_figheight() + 0.24 * rows + 0.14 * caption_lines)  # inches per line
        fig.legend(
            handles, labels, loc="outside lower center", ncol=ncol, frameon=False, title=caption, title_fontsize=8
        )
    elif caption:
        fig.set_figheight(fig.get_figheight() + 0.14 * caption_lines)
        fig.supxlabel(caption, fontsize=8)
    if title:
        fig.suptitle(textwrap.fill(title, width=max(30, int(fig.get_figwidth() * 9))))
    return fig


def clip_to(values, limits) -> np.ndarray:
    """`values` clipped to `limits` (`(low, high)`, either end None for open; None: unclipped)."""
    values = np.asarray(values, dtype=float)
    if limits is None:
        return values
    low, high = limits
    return np.clip(values, -np.inf if low is None else low, np.inf if high is None else high)


def _log_floor(means: pd.Series, limits: tuple | None) -> tuple:
    """`limits` for a log axis: a band reaching 0 or below stops a decade under the panel's
    smallest positive mean instead of running off the axis."""
    positive = means[means > 0]
    floor = float(positive.min()) / 10 if len(positive) else None
    low, high = limits or (None, None)
    return (max(v for v in (low, floor) if v is not None) if floor is not None else low, high)


def _draw_arm(ax, line, runs, x: str, colour: str, style: str, limits):
    """One arm on one panel: its mean; its band clipped to `limits` where at least MIN_BAND_RUNS
    runs are seen (an error bar for a single step); with fewer runs throughout, its runs drawn thin
    instead (`runs`: rows `run`, `x`, `value`). A series of one point gets a marker."""
    (handle,) = ax.plot(
        line[x], line["mean"], color=colour, ls=style, lw=1.6, marker="o" if len(line) == 1 else None, ms=5
    )
    if runs is not None and len(runs) and line["n"].max() < MIN_BAND_RUNS:
        for _, run in runs.groupby("run", sort=True):
            run = run.sort_values(x)
            ax.plot(
                run[x],
                run["value"],
                color=colour,
                ls=style,
                lw=0.8,
                alpha=0.55,
                marker="o" if len(run) == 1 else None,
                ms=3,
            )
        return handle
    banded = (line["n"] >= MIN_BAND_RUNS).to_numpy() & line["low"].notna().to_numpy()
    low, high = clip_to(line["low"], limits), clip_to(line["high"], limits)
    if len(line) == 1 and banded[0]:
        mean = float(line["mean"].iloc[0])
        ax.errorbar(line[x], line["mean"], yerr=[[mean - low[0]], [high[0] - mean]], color=colour, capsize=4, lw=1.2)
    elif banded.any():
        ax.fill_between(line[x], low, high, where=banded, color=colour, alpha=0.15, lw=0, interpolate=False)
    return handle


def _threshold_lines(ax, thresholds, arms, labels, look) -> dict[str, object]:
    """Dashed horizontal lines of the limits the panel's `arms` train under (`thresholds`:
    `{arm: {what: value}}`), one per distinct (what, value): in the arm's colour when one arm has
    it, black and naming the arms when several share it."""
    shared: dict[tuple[str, float], list[str]] = {}
    for arm in arms:
        for what, value in (thresholds or {}).get(arm, {}).items():
            shared.setdefault((what, float(value)), []).append(arm)
    handles = {}
    for i, ((what, value), owners) in enumerate(sorted(shared.items())):
        alone = len(owners) == 1
        handle = ax.axhline(value, color=look[owners[0]][0] if alone else "k", ls=("--", "-.", ":")[i % 3], lw=1)
        whose = "" if alone else f" ({', '.join(labels.get(a, a) for a in owners)})"
        handles[f"{what} {value:g}{whose}"] = handle
    return handles


def plot_curves(
    summary: pd.DataFrame,
    *,
    hue: str = "arm",
    facet: str = "env",
    x: str = "step",
    hue_order=None,
    labels=None,
    title=None,
    ylabel="return",
    xlabel=STEP_LABEL,
    limits: tuple | None = None,
    runs: pd.DataFrame | None = None,
    thresholds: dict | None = None,
    yscale: str | None = None,
    caption: str | None = None,
):
    """Mean curves with shaded 95% CIs: one panel per `facet`, one colour (and line style) per `hue`.

    `limits`: the range the metric can take (`(low, high)`, None for an open end); bands are
    clipped to it. `runs`: per-run rows (`hue`, `facet`, `run`, `x`, `value`); an arm with fewer
    than MIN_BAND_RUNS runs on a panel is drawn as its runs instead of a band (without `runs`,
    as its mean alone). `thresholds`: `{arm: {what: value}}`, a dashed line per limit an arm
    trains under, on the panels where that arm is drawn.
    """
    hue_order = list(hue_order or sorted(summary[hue].astype(str).unique()))
    labels = {a: short_label(a) for a in hue_order} | dict(labels or {})
    look = styles(hue_order)
    facets = sorted(summary[facet].astype(str).unique())
    fig, axes = facet_axes(len(facets))
    legend: dict[str, object] = {}
    thresholds_legend: dict[str, object] = {}
    for ax, name in zip(axes, facets):
        panel = summary[summary[facet].astype(str) == name]
        panel_runs = None if runs is None else runs[runs[facet].astype(str) == name]
        panel_limits = _log_floor(panel["mean"], limits) if yscale == "log" else limits
        drawn = []
        for arm in hue_order:
            line = panel[panel[hue].astype(str) == arm].sort_values(x)
            if line.empty:
                continue
            arm_runs = None if panel_runs is None else panel_runs[panel_runs[hue].astype(str) == arm]
            handle = _draw_arm(ax, line, arm_runs, x, *look[arm], panel_limits)
            legend.setdefault(labels.get(arm, arm), handle)
            drawn.append(arm)
        for text, handle in _threshold_lines(ax, thresholds, drawn, labels, look).items():
            thresholds_legend.setdefault(text, handle)
        if yscale:
            ax.set_yscale(yscale)
        ax.set_title(name.replace("_", " "))
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
    legend |= thresholds_legend
    return _finish(fig, axes, (list(legend.values()), list(legend)), title, caption)


def plot_kl(summary: pd.DataFrame, *, ylabel="mean KL per update", **kw):
    """KL against steps; `thresholds` (see `plot_curves`) draws the KL limits of the arms that have one."""
    return plot_curves(summary, ylabel=ylabel, **kw)


def plot_initdist(frame: pd.DataFrame, *, facet: str | None = None, title=None, xlabel="action"):
    """Initial action densities, one curve per `scheme`; the mass at the action limits
    (column `mass_at_limits`, when given) is annotated in the legend and on the plot."""
    facet_values = sorted(frame[facet].astype(str).unique()) if facet and facet in frame else [None]
    schemes = list(dict.fromkeys(frame["scheme"].astype(str)))
    colours = palette(schemes)
    fig, axes = facet_axes(len(facet_values), size=(4.5, 3.5))
    legend: dict[str, object] = {}
    for ax, name in zip(axes, facet_values):
        panel = frame if name is None else frame[frame[facet].astype(str) == name]
        notes = []
        for scheme in schemes:
            curve = panel[panel["scheme"].astype(str) == scheme].sort_values("bin_center")
            if curve.empty:
                continue
            (handle,) = ax.plot(curve["bin_center"], curve["density"], color=colours[scheme], lw=1.6)
            legend.setdefault(scheme, handle)
            if "mass_at_limits" in curve and np.isfinite(curve["mass_at_limits"].iloc[0]):
                notes.append((scheme, float(curve["mass_at_limits"].iloc[0])))
        if notes:
            text = "mass at limits\n" + "\n".join(f"{s}: {m:.1%}" for s, m in notes)
            ax.text(
                0.02,
                0.98,
                text,
                transform=ax.transAxes,
                va="top",
                fontsize=8,
                bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.8"},
            )
        for limit in (-1, 1):
            ax.axvline(limit, color="0.5", ls=":", lw=1)
        ax.set_title("" if name is None else str(name).upper())
        ax.set_xlabel(xlabel)
        ax.set_ylabel("density")
        ax.grid(alpha=0.3)
    return _finish(fig, axes, (list(legend.values()), list(legend)), title)


def _interval_panel(ax, names, point, interval, colours, ticklabels, xlabel):
    """Point estimates (dots) with their CIs (bars), one row per name."""
    for i, name in enumerate(names):
        p, (lo, hi) = point[name], interval[name]
        err = [[p - lo], [hi - p]] if np.isfinite(lo) and np.isfinite(hi) else None
        ax.errorbar(p, i, xerr=err, fmt="o", color=colours[name], capsize=4, lw=2, ms=6)
    ax.set_yticks(range(len(names)), [textwrap.fill(t, 24) for t in ticklabels], fontsize=8)
    ax.set_ylim(-0.6, len(names) - 0.4)
    ax.set_xlabel(xlabel)
    ax.grid(alpha=0.3, axis="x")


def plot_aggregate(
    point: dict,
    interval: dict,
    profiles: tuple,
    improvement: tuple | None,
    *,
    taus,
    order=None,
    labels=None,
    title=None,
    score_label: str = "normalised score",
    caption: str | None = None,
):
    """Three panels: IQM with CIs per arm, performance profiles with CI bands, and
    P(arm > baseline) with CIs. `score_label` says what the score is
    (`aggregate.normalised_label`)."""
    order = list(order or point)
    labels = {a: short_label(a) for a in order} | dict(labels or {})
    look = styles(order)
    colours = {a: c for a, (c, _) in look.items()}
    n = 3 if improvement else 2
    fig, grid = plt.subplots(
        1, n, figsize=(5.2 * n, max(3.6, 0.55 * len(order) + 2.4)), layout="constrained", squeeze=False
    )
    axes = list(grid.ravel())
    _interval_panel(axes[0], order, point, interval, colours, [labels[a] for a in order], f"IQM of {score_label}")
    ax = axes[1]
    prof_point, prof_interval = profiles
    for arm in order:
        ax.plot(taus, prof_point[arm], color=look[arm][0], ls=look[arm][1], label=labels[arm])
        ax.fill_between(taus, *prof_interval[arm], color=look[arm][0], alpha=0.15, lw=0)
    ax.set_xlabel(f"τ, {score_label}")
    ax.set_ylabel("fraction of runs scoring > τ")
    ax.grid(alpha=0.3)
    if improvement:
        imp_point, imp_interval = improvement
        pairs = list(imp_point)
        pair_colours = {pair: colours.get(pair[0], "0.5") for pair in pairs}
        ticks = [f"P({labels.get(x, x)} > {labels.get(y, y)})" for x, y in pairs]
        _interval_panel(axes[2], pairs, imp_point, imp_interval, pair_colours, ticks, "probability of improvement")
        axes[2].axvline(0.5, color="k", ls="--", lw=1)
        axes[2].set_xlim(-0.02, 1.02)
    handles = [plt.Line2D([], [], color=look[a][0], ls=look[a][1]) for a in order]
    return _finish(fig, axes, (handles, [labels[a] for a in order]), title, caption)


def save_figure(fig, out_dir: Path, name: str) -> list[Path]:
    """Write `name.png` (150 dpi) and `name.pdf`, close the figure, return the paths. The PDF
    carries no creation date, so redrawing the same data rewrites the same bytes. Each file is
    replaced whole (a full disk leaves the previous one)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.png", out_dir / f"{name}.pdf"]
    png, pdf = io.BytesIO(), io.BytesIO()
    fig.savefig(png, format="png", dpi=150)
    fig.set_layout_engine("none")  # the PDF keeps the layout the PNG's draw computed (computed once)
    fig.savefig(pdf, format="pdf", metadata={"CreationDate": None})
    for path, buffer in zip(paths, (png, pdf)):
        atomic_write_bytes(path, buffer.getvalue())
    plt.close(fig)
    return paths
