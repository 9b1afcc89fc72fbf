"""The figures of `leaper report` (matplotlib, PNG and SVG): learning curves and episodes to a success rate.

`draw(figure, out)` writes one `leaper.analysis.report.Figure`. One colour per method in every
panel (the paper's figure); a method's variants differ by line style (curves) or shade (bars).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from leaper.analysis import aggregate as agg
from leaper.analysis.report import Figure, order_key as _order
from leaper.analysis.runs import base_of


def draw(figure: Figure, out: Path) -> list[str]:
    """Write `figure` into the folder `out`; returns the file names (PNG first)."""
    if figure.kind == "learning_curves":
        return plot_learning_curves(figure.data, out, figure.name, **figure.options)
    if figure.kind == "episodes_to_threshold":
        return plot_episodes_to_threshold(figure.data, out, name=figure.name, **figure.options)
    raise ValueError(f"unknown figure kind {figure.kind!r}")


def _save(fig, out: Path, name: str) -> list[str]:
    files = []
    for ext in ("png", "svg"):
        fig.savefig(out / f"{name}.{ext}", dpi=120, bbox_inches="tight")
        files.append(f"{name}.{ext}")
    return files


def plot_learning_curves(curves: list[agg.Curve], out: Path, name: str = "learning_curves",
                         ylabel: str = "success rate (mean, 90 % CI)") -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = sorted({c.env for c in curves})
    # Each panel has its own methods (and variants), so each gets its own legend, below it.
    entries = max(sum(c.env == env for c in curves) for env in envs)
    # Wide enough for the longest legend entry (7 pt text, ~0.055 in a character), so legends never overlap.
    width = max(4.6, 0.055 * max(len(f"{c.method} (n={c.seeds})") for c in curves) + 0.6)
    fig, axes = plt.subplots(1, len(envs), figsize=(width * len(envs), 3.4 + 0.2 * entries), squeeze=False)
    for ax, env in zip(axes[0], envs):
        variants: dict[str, int] = {}
        for c in sorted((c for c in curves if c.env == env), key=lambda c: _order(c.method)):
            # One colour per method in every panel (the paper's figure); a method's variants differ by line style,
            # and past four by a marker too, so no two curves of a panel look alike.
            k = variants.setdefault(base_of(c.method), 0)
            variants[base_of(c.method)] += 1
            colour, style, marker = f"C{_order(c.method)[0]}", ["-", "--", ":", "-."][k % 4], ["", "o", "s", "^", "v", "D"][k // 4 % 6]
            ax.plot(c.episodes, c.mean, color=colour, linestyle=style, marker=marker or None, markersize=3,
                    markevery=max(1, len(c.episodes) // 10), label=f"{c.method} (n={c.seeds})")
            ax.fill_between(c.episodes, np.clip(c.low, 0, 1), np.clip(c.high, 0, 1), color=colour, alpha=0.2)  # a rate's band: in [0, 1]
        ax.set_title(env)
        ax.set_xlabel("training episodes")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=7, frameon=False)
    axes[0][0].set_ylabel(ylabel)
    fig.tight_layout()
    files = _save(fig, out, name)
    plt.close(fig)
    return files


def plot_episodes_to_threshold(rows: list[agg.EpisodesToSuccess], out: Path, threshold: float, name: str | None = None) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = sorted({r.env for r in rows})
    methods = sorted({r.method for r in rows}, key=_order)
    width = 0.8 / max(1, len(methods))
    labelled: dict[str, bool] = {}
    # The learning curves' colours (one per method); a method's variants are paler, in the order they sort.
    shade = {m: sum(base_of(n) == base_of(m) for n in methods[:k]) for k, m in enumerate(methods)}
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(envs), 3.4 + 0.2 * len(methods)))
    for k, method in enumerate(methods):
        for i, env in enumerate(envs):
            r = next((r for r in rows if r.env == env and r.method == method), None)
            if r is None:
                continue
            med, lo, hi = r.percentile(50), r.percentile(20), r.percentile(80)
            x = i + (k - (len(methods) - 1) / 2) * width
            # A median that was never reached is drawn hatched up to the runs' budget, labelled "> budget".
            shown = med if np.isfinite(med) else r.budget
            ax.bar(x, shown, width, color=f"C{_order(method)[0]}", alpha=1.0 / (1 + shade[method]),
                   label=method if not labelled.get(method) else None,
                   hatch=None if np.isfinite(med) else "//")
            labelled[method] = True
            if not np.isfinite(med):
                ax.text(x, shown, f"> {r.budget:.0f}", ha="center", va="bottom", fontsize=7, rotation=90)
            if np.isfinite(lo):
                ax.errorbar(x, shown, yerr=[[shown - lo], [(hi if np.isfinite(hi) else r.budget) - shown]], color="k", capsize=3)
    ax.set_xticks(range(len(envs)), envs)
    ax.set_ylabel(f"episodes to {threshold:.0%} success\n(median, 20th-80th pct.; hatched: not reached)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=7, frameon=False)  # below: never over a bar
    ax.grid(axis="y", alpha=0.3)
    files = _save(fig, out, name or f"episodes_to_{int(threshold * 100)}")
    plt.close(fig)
    return files
