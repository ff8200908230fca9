"""Figures of the studies (PNG, matplotlib Agg): win counts with Wilson intervals and the
significance of every comparison (Figs. 7, 8), successful strokes (Fig. 10), Venn diagrams
of agreement across depths (Fig. 6)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from planner.experiments.stats import significance
from planner.figures import pyplot, save


def plot_games(summary: dict, out: str | Path) -> Path:
    """Left: robot wins per arm (bars) with 95 % Wilson intervals; right: the two-sample
    t-test p of every pair of arms, starred as the paper's right-hand panels."""
    plt = pyplot()
    arms = summary["arms"]
    names = [a["name"] for a in arms]
    n = len(arms)
    fig, (ax, axp) = plt.subplots(1, 2, figsize=(11, 0.5 * n + 2.2), dpi=110,
                                  gridspec_kw={"width_ratios": [1.3, 1]})
    y = np.arange(n)[::-1]
    rate = np.array([a["win"]["rate"] or 0.0 for a in arms])
    lo = np.array([a["win"]["ci95"][0] for a in arms])
    hi = np.array([a["win"]["ci95"][1] for a in arms])
    ax.barh(y, rate * 100, color="#4c78a8", xerr=[(rate - lo) * 100, (hi - rate) * 100], capsize=3)
    for yi, a, h in zip(y, arms, hi, strict=True):
        ax.text(h * 100 + 0.5, yi, f"{a['robot_wins']} / {a['games']}", va="center", ha="left", fontsize=8)
    ax.set_yticks(y, [f"{a['label']}  ({k})" for k, a in enumerate(arms, 1)], fontsize=8)
    ax.set_xlabel("robot wins (%), 95 % Wilson interval")
    ax.set_xlim(0, max(5.0, float(hi.max()) * 100 * 1.25))
    ax.set_title(summary["title"], fontsize=9)
    p = np.full((n, n), np.nan)
    for c in summary["comparisons"]:
        i, j = names.index(c["a"]), names.index(c["b"])
        if c["p"] is not None:
            p[i, j] = p[j, i] = c["p"]
    shown = np.where(np.isnan(p), 1.0, np.clip(p, 1e-6, 1.0))
    axp.imshow(-np.log10(shown), cmap="Greens", vmin=0, vmax=4)
    for i in range(n):
        for j in range(n):
            if i != j:
                text = significance(None if np.isnan(p[i, j]) else p[i, j])
                dark = -math.log10(shown[i, j]) > 2
                axp.text(j, i, text, ha="center", va="center", fontsize=7, color="white" if dark else "black")
    ticks = [str(k) for k in range(1, n + 1)]
    axp.set_xticks(range(n), ticks)
    axp.set_yticks(range(n), ticks)
    axp.set_title("two-sample t-test: *** p<0.001, ** <0.01, * <0.05", fontsize=8)
    return save(fig, out, bbox_inches="tight")


def plot_strokes(summary: dict, out: str | Path) -> Path:
    """Fig. 10: share of successful robot strokes per arm with Wilson intervals, and the
    paper's robot-hardware counts beside them."""
    plt = pyplot()
    ours = [(a["label"], a["successful_strokes"]) for a in summary["arms"]]
    paper = [(f"paper, {k}", v) for k, v in summary["strokes"]["paper"].items() if k.startswith("depth")]
    bars = ours + paper
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    x = np.arange(len(bars))
    rate = np.array([b["rate"] or 0.0 for _, b in bars])
    lo = np.array([b["ci95"][0] for _, b in bars])
    hi = np.array([b["ci95"][1] for _, b in bars])
    colors = ["#4c78a8"] * len(ours) + ["#bbbbbb"] * len(paper)
    ax.bar(x, rate * 100, color=colors, yerr=[(rate - lo) * 100, (hi - rate) * 100], capsize=4)
    for xi, (_, b) in zip(x, bars, strict=True):
        ax.text(xi, 1, f"{b['k']}/{b['n']}", ha="center", va="bottom", fontsize=8, color="white")
    ax.set_xticks(x, [label for label, _ in bars], fontsize=8, rotation=15)
    ax.set_ylabel("successful robot strokes (%), 95 % Wilson interval")
    t_ours, t_paper = summary["strokes"]["ours"], summary["strokes"]["paper"]
    ax.set_title(f"{summary['title']}\nours: p = {_p(t_ours['p'])} ({significance(t_ours['p'])}); "
                 f"paper: p = {_p(t_paper['p'])} ({significance(t_paper['p'])})", fontsize=9)
    return save(fig, out, bbox_inches="tight")


def _p(p: float | None) -> str:
    return "n/a" if p is None else f"{p:.2g}"


def plot_venn(summary: dict, out: str | Path) -> Path:
    """Fig. 6: one three-set Venn diagram per scenario of which depths chose the same shot."""
    plt = pyplot()
    from matplotlib_venn import venn3
    from matplotlib_venn.layout.venn3 import DefaultLayoutAlgorithm

    # Unweighted layout: every region drawn, the counts written in it.
    layout = DefaultLayoutAlgorithm(fixed_subset_sizes=(1, 1, 1, 1, 1, 1, 1))

    scenarios = summary["scenarios"]
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5.5 * len(scenarios), 5), dpi=110)
    for ax, (name, s) in zip(np.atleast_1d(axes), scenarios.items(), strict=True):
        if "shot" not in s:
            ax.text(0.5, 0.5, "needs depths 0, 1, 2", ha="center")
            ax.set_axis_off()
            continue
        venn3(subsets=s["shot"]["venn"], set_labels=("depth 0", "depth 1", "depth 2"), ax=ax,
              layout_algorithm=layout)
        pat = s["shot"]["patterns"]
        ax.set_title(f"({'ab'[list(scenarios).index(name)]}) {s['label']}\n{s['states']} states: all agree "
                     f"{pat['all']}, all differ {pat['none']}", fontsize=9)
    fig.suptitle(summary["title"] + " (chosen shot: ball, pocket, ball-in-hand spot)", fontsize=10)
    return save(fig, out, bbox_inches="tight")


def plot_summary(summary: dict, out: str | Path) -> Path:
    """The study's figure, by its kind."""
    if summary["study"] == "fig6":
        return plot_venn(summary, out)
    if summary["study"] == "fig10":
        return plot_strokes(summary, out)
    return plot_games(summary, out)


__all__ = ["plot_games", "plot_strokes", "plot_summary", "plot_venn"]
