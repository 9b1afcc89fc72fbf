"""One figure per panel of the paper's CartPole figure: KL to O and success rate against training episodes.

Each ratio of the panel's Lambda is one line: the mean over seeds, with a shaded 90 % confidence
interval of that mean (Student t over seeds, the interval the paper's learning curves show; none
with a single seed). Written as PNG and SVG, each atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from leaper.ablation.mixtures import PANELS, SYMBOL
from leaper.io import atomic_path
from leaper.stats import mean_ci


def curves(rows: list[dict], panel: str, ratio: float, key: str) -> tuple[np.ndarray, np.ndarray]:
    """Episodes [E] and values [seeds, E] of one (panel, ratio) from ablation.csv rows (seeds aligned on episodes)."""
    sel = [r for r in rows if r["panel"] == panel and abs(float(r["ratio"]) - ratio) < 1e-9]
    seeds = sorted({int(r["seed"]) for r in sel})
    episodes = sorted({int(r["episodes"]) for r in sel})
    table = np.full((len(seeds), len(episodes)), np.nan)
    for r in sel:
        table[seeds.index(int(r["seed"])), episodes.index(int(r["episodes"]))] = float(r[key])
    keep = ~np.any(np.isnan(table), axis=0)  # an episode count not reached by every seed is left out
    return np.asarray(episodes)[keep], table[:, keep]


def plot_panel(rows: list[dict], panel: str, stem: Path) -> list[Path]:
    """Draw panel `panel` from ablation.csv rows into `<stem>.png` and `<stem>.svg`; returns the paths."""
    import logging

    import matplotlib

    matplotlib.use("Agg")
    logging.getLogger("matplotlib").setLevel(logging.WARNING)  # mathtext's per-glyph INFO lines in Hydra's log
    import matplotlib.pyplot as plt

    spec = PANELS[panel]
    ratios = sorted({float(r["ratio"]) for r in rows if r["panel"] == panel})
    colours = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.9, max(len(ratios), 1)))
    fig, (ax_kl, ax_sr) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    n_seeds = 0
    for ratio, colour in zip(ratios, colours):
        w = spec.weights(ratio)
        label = f"r={ratio:g} (S {w['start']:.2g}, U {w['uniform']:.2g}, O {w['optimal']:.2g})"
        for ax, key in ((ax_kl, "kl"), (ax_sr, "success_rate")):
            ep, values = curves(rows, panel, ratio, key)
            if len(ep) == 0:
                continue
            n_seeds = max(n_seeds, values.shape[0])
            mean, lo, hi = mean_ci(values)
            ax.plot(ep, mean, color=colour, label=label if key == "kl" else None)
            if values.shape[0] > 1:
                ax.fill_between(ep, lo, hi, color=colour, alpha=0.2, linewidth=0)
    ax_kl.set(xlabel="training episodes", ylabel=r"KL($\rho_\pi$ || $\mathbb{O}$) [nats]")
    ax_sr.set(xlabel="training episodes", ylabel="success rate from S", ylim=(-0.02, 1.02))
    ax_kl.legend(fontsize=7, title=f"r = share of {SYMBOL[spec.first]} (P({SYMBOL[spec.fixed]}) = {spec.fixed_weight:g})", title_fontsize=7)
    fig.suptitle(f"({panel}) {spec.label}  --  mean and 90% CI over {n_seeds} seed(s)")
    out = []
    for ext in ("png", "svg"):
        path = Path(f"{stem}.{ext}")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120)
        out.append(path)
    plt.close(fig)
    return out


def make_figures(rows: list[dict], run_dir: Path) -> list[Path]:
    """`ablation_<panel>.png/.svg` in the run folder for every panel in `rows`."""
    return [p for panel in sorted({r["panel"] for r in rows}) for p in plot_panel(rows, panel, run_dir / f"ablation_{panel}")]
