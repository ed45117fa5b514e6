"""Figures of ``pacact reproduce`` (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    fig.clf()
    return path


def plot_data_scaling(summary: dict[str, dict[int, dict]], path: Path, budget: str) -> Path:
    """BC success against demonstrations, one curve per task; the band is ± std over the pretraining seeds."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for env_id, by_n in summary.items():
        sizes = sorted(by_n)
        mean = np.array([100 * by_n[n]["mean"] for n in sizes])
        std = np.array([100 * by_n[n]["std"] for n in sizes])
        ax.plot(sizes, mean, "o-", label=env_id.removeprefix("MetalTouch-").removesuffix("-v0"))
        ax.fill_between(sizes, mean - std, mean + std, alpha=0.2)
    sizes = sorted({n for by_n in summary.values() for n in by_n})
    ax.set(xscale="log", xlabel="demonstrations", ylabel="BC success (%)", ylim=(0, 102),
           title=f"ACT behaviour cloning against data ({budget} budget)")
    ax.set_xticks(sizes, [str(n) for n in sizes])
    ax.minorticks_off()
    ax.legend()
    return _save(fig, path)


def plot_success(rows: dict[str, dict], path: Path, title: str) -> Path:
    """The paper's success comparison: one group of bars per task, one bar per method (PAC-ACT: the final models'
    mean, its error bar their std); a method that did not run on a task has no bar."""
    plt = _pyplot()
    methods = ("ACT (BC)", "Diffusion Policy", "PAC-ACT")
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(rows), 4))
    x = np.arange(len(rows))
    width = 0.8 / len(methods)
    for i, method in enumerate(methods):
        cells = [row[method] for row in rows.values()]
        mean = [np.nan if c is None else 100 * (c["mean"] if isinstance(c, dict) else c) for c in cells]
        std = [100 * c["std"] if isinstance(c, dict) else 0.0 for c in cells]
        bars = ax.bar(x + (i - 1) * width, mean, width, yerr=std if any(std) else None, capsize=3, label=method)
        ax.bar_label(bars, fmt="%.0f", fontsize=7)
    ax.set_xticks(x, [env_id.removeprefix("MetalTouch-").removesuffix("-v0") for env_id in rows])
    ax.set(ylabel="test success (%)", ylim=(0, 105), title=title)
    ax.legend(fontsize=8)
    return _save(fig, path)


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average (the first points average what there is)."""
    cumsum = np.cumsum(np.r_[0.0, values])
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (cumsum[1:] - cumsum[np.maximum(np.arange(1, len(values) + 1) - window, 0)]) / counts


def plot_smoothed_curves(curves: dict[str, dict[int, list]], window: int, path: Path, title: str) -> Path:
    """Validation success against chunk steps per variant: the seeds' mean, ``window``-point moving average."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, by_seed in curves.items():
        histories = [np.asarray(h) for h in by_seed.values()]
        n = min(len(h) for h in histories)
        steps = histories[0][:n, 0]
        success = 100 * np.stack([h[:n, 1] for h in histories])
        smooth = np.stack([moving_average(s, window) for s in success])
        ax.plot(steps, smooth.mean(0), lw=2, label=name)
        ax.fill_between(steps, smooth.min(0), smooth.max(0), alpha=0.15)
    ax.axhline(95, color="tab:red", ls=":", label="95%")
    ax.set(xlabel="chunk steps", ylabel=f"validation success (%), {window}-eval. moving avg.", ylim=(0, 102),
           title=title)
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def plot_sparse_reward(variants: dict[str, dict], path: Path, title: str) -> Path:
    """(a) rollout success, (b) cumulative success, (c) top-view probe path of one validation rollout."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (name, v) in enumerate(variants.items()):
        color = colors[i % len(colors)]
        for ax, key in zip(axes[:2], ("rollout_success", "cumulative_success"), strict=True):
            for seed, curve in v[key].items():  # one colour per variant, one line per seed
                if curve:
                    curve = np.asarray(curve)
                    ax.plot(curve[:, 0], 100 * curve[:, 1], color=color, lw=1, label=f"{name}, seed {seed}")
        xy = 1000 * np.asarray(v["trajectory"]["xy"])
        outcome = "success" if v["trajectory"]["success"] else "failure"
        axes[2].plot(xy[:, 0], xy[:, 1], ".-", ms=3, lw=0.5, color=color,
                     label=f"{name}, seed {v['trajectory']['seed']} ({outcome})")
        part = 1000 * np.asarray(v["trajectory"]["part_position"])
        axes[2].plot(part[0], part[1], "kx")
    axes[0].axhline(95, color="tab:red", ls="--", lw=1)
    axes[0].set(xlabel="chunk steps", ylabel="rollout success (%, last 100 episodes)", ylim=(0, 102),
                title="rollout success")
    axes[1].set(xlabel="chunk steps", ylabel="cumulative mean rollout success (%)", ylim=(0, 102),
                title="cumulative success")
    axes[2].set(xlabel="x (mm), points uniform by arc length", ylabel="y (mm)", aspect="equal",
                title="probe tip, one validation rollout (x: part)")
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:  # no rollout curve before a training episode has ended
            ax.legend(fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)
