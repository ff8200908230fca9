"""The fitting's figures (paper Figs. 4 and 5, and the κ rank fit): matplotlib, written to
PNG files."""


from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from planner.figures import pyplot, save
from planner.human.kappa_fit import HumanDifficultyFit
from planner.human.pocket_fit import PocketFit

_MEASURE_STYLE = {"aad": ("AAD", "tab:blue", "s"), "kappa": ("κ (8)", "tab:orange", "^"),
                  "kappa_h": ("κh", "tab:green", "o")}


def plot_pocket_probability(fit: PocketFit, out: str | Path) -> Path:
    """Fig. 4: normalised difficulty vs pocket rate per bin for each measure, with the
    regression lines; (a) all strokes, (b) without the easiest bin.  Writes a PNG."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, without, title in ((axes[0], False, "(a) all strokes"), (axes[1], True, "(b) without easy strokes")):
        for key, m in fit.measures.items():
            label, colour, marker = _MEASURE_STYLE[key]
            x = np.array(m.mean_difficulty)
            y = np.array(m.pocket_rate)
            if without:
                x, y = x[:-1], y[:-1]
            line = m.line_without_easiest if without else m.line_all
            r = m.r_without_easiest if without else m.r_all
            ax.plot(x, y, marker, color=colour, label=f"{label}  r = {r:.3f}")
            if line is not None:
                xs = np.linspace(0.0, x.max() if x.size else 1.0, 50)
                ax.plot(xs, line.slope * xs + line.intercept, "-", color=colour, lw=1)
        ax.set_title(title)
        ax.set_xlabel("normalised stroke difficulty (larger = easier)")
        ax.set_xlim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=9)
    axes[0].set_ylabel("pocket probability")
    axes[0].set_ylim(0.0, 1.05)
    fp = fit.fp
    fig.suptitle(f"player {fit.player}: {fit.n_strokes} strokes; fp(κh) = min({fp.ceiling:.3g}, {fp.slope:.3f} κh + "
                 f"{fp.intercept:.3f}), {fp.ceiling:.3g} from κh = {fp.saturation:.2f}")
    fig.tight_layout()
    return save(fig, out, dpi=110)


def plot_rank_fit(fit: HumanDifficultyFit, out: str | Path) -> Path:
    """Observed β_k,25 against each form's predicted absolute rank κ̂_k (stage 2)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    beta = np.array(fit.observed_ranks)
    n = beta.size
    ax.plot([1, n], [1, n], "k:", lw=1)
    for row in fit.forms:
        if row.equivalent_to:
            continue
        mark = "o" if row.form == fit.winner else "x"
        ax.plot(row.predicted_ranks, beta, mark, label=f"{row.form}: Γ1 = {row.gamma1:.0f}, Γ2 = {row.gamma2:.2f}")
    ax.set_xlabel("predicted absolute rank κ̂_k")
    ax.set_ylabel("observed β_k,25 (1 = easiest)")
    ax.set_title(f"human stroke difficulty fit; winner {fit.winner}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save(fig, out, dpi=110)


def plot_gamma_likelihood(
    gammas, likelihood: np.ndarray | Mapping[str, np.ndarray], out: str | Path, *, title: str | None = None
) -> Path:
    """Fig. 5: the likelihood L(γh) of (18) — the share of recorded decisions predicted —
    against γh, the maximum marked.  ``likelihood`` is one curve (same length as
    ``gammas``) or a mapping label -> curve for several players.  Writes a PNG."""
    plt = pyplot()
    g = np.asarray(gammas, dtype=np.float64)
    curves = likelihood if isinstance(likelihood, Mapping) else {"": likelihood}
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, curve in curves.items():
        c = np.asarray(curve, dtype=np.float64)
        if c.shape != g.shape:
            raise ValueError(f"likelihood {label!r}: shape {c.shape} differs from gammas {g.shape}")
        k = int(np.nanargmax(c))
        (h,) = ax.plot(g, c, "-", label=(f"{label}: " if label else "") + f"γ̂h = {g[k]:.2f}")
        ax.plot([g[k]], [c[k]], "o", color=h.get_color())
    ax.set_xlabel("human discount factor γh")
    ax.set_ylabel("share of decisions predicted")
    ax.set_title(title or "MLE of the human discount factor (18)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return save(fig, out, dpi=110)

