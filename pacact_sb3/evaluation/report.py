"""Tables (markdown, shaped like the paper's), JSON and plots for one or several evaluated policies."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from pacact_envs.info import SAFETY_FORCE, env_family

from ..metrics import FORCE_PROTOCOL_STEPS
from .rollout import EvaluationResult


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def markdown_tables(results: list[EvaluationResult]) -> str:
    """The paper's before/after, force-safety and inference-efficiency tables, one column per policy."""
    summaries = [r.summary() for r in results]
    names = [s["policy"] for s in summaries]
    env_id = results[0].env_id
    family = env_family(env_id)

    def row(label: str, fmt) -> list[str]:
        return [label] + [fmt(s) for s in summaries]

    task = _table(["Metric", *names], [
        row(family.success_label, lambda s: f"{s['success_rate']:.1%}"),
        row(family.progress_label, lambda s: f"{s['regions_touched']:.2f}"),
        row("Completion steps", lambda s: f"{s['completion_steps']:.1f}"),
        row("Episode duration", lambda s: f"{s['episode_duration_s']:.1f}s"),
        row("Force-safe success (max f < 60 N)", lambda s: f"{s['force_safe_success_rate']:.1%}"),
    ])
    force = _table(["Metric", *names], [
        row("Median peak force", lambda s: f"{s['median_peak_force']:.2f}N"),
        row("Mean force (μ ± σ)", lambda s: f"{s['mean_force']:.2f} ± {s['std_force']:.2f}N"),
        row("Maximum peak force", lambda s: f"{s['max_peak_force']:.1f}N"),
        row("Ratio of force readings > 30N", lambda s: f"{s['share_readings_over_30N']:.1%}"),
        row("Ratio of force readings > 60N", lambda s: f"{s['share_readings_over_60N']:.1%}"),
        row("Ratio of episodes with force > 60N", lambda s: f"{s['share_episodes_over_60N']:.0%}"),
    ])
    latency = _table(["Method", "Mean (ms)", "P95", "P99", "Peak RSS (MB)", "CUDA (MB)"], [
        [s["policy"], f"{s['latency_mean_ms']:.1f} ± {s['latency_std_ms']:.1f}", f"{s['latency_p95_ms']:.1f}",
         f"{s['latency_p99_ms']:.1f}", f"{s['peak_rss_mb']:.0f}",
         "-" if s["peak_cuda_mb"] is None else f"{s['peak_cuda_mb']:.0f}"]
        for s in summaries
    ])
    n = summaries[0]["episodes"]
    return (
        f"## Task completion ({env_id}, {n} deterministic episodes, limit {results[0].max_steps} steps)\n\n"
        f"{task}\n\n## Force safety ({n} episodes, first {FORCE_PROTOCOL_STEPS} steps each{family.force_note})\n\n"
        f"{force}\n\n"
        f"## Online inference (per decision)\n\n{latency}\n"
    )


def plot_forces(results: list[EvaluationResult], out_dir: Path) -> list[Path]:
    """Paper's force figure: (a) contact-force distribution, (b) force-safe success with completion steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    summaries = [r.summary() for r in results]
    names = [s["policy"] for s in summaries]

    fig, ax = plt.subplots(figsize=(6, 4))
    readings = [np.concatenate([e.forces[:FORCE_PROTOCOL_STEPS] for e in r.episodes]) for r in results]
    top = max(SAFETY_FORCE * 1.5, max(float(x.max()) for x in readings))
    bins = np.linspace(0, top, 60)
    for name, x in zip(names, readings, strict=True):
        ax.hist(x[x > 0.05], bins=bins, alpha=0.5, label=name)  # readings in contact only
    ax.axvline(SAFETY_FORCE, color="red", linestyle="--", label="60 N safety threshold")
    ax.set(xlabel="f_total (N)", ylabel="control steps", yscale="log", title="Contact-force distribution")
    ax.legend()
    distribution = out_dir / "force_distribution.png"
    fig.tight_layout()
    fig.savefig(distribution, dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.bar(names, [100 * s["force_safe_success_rate"] for s in summaries], color="tab:green", alpha=0.7)
    ax.set(ylabel="force-safe success (%)", ylim=(0, 105), title="Force-safe success and completion steps")
    if len(names) > 3:  # long policy names side by side overlap
        ax.tick_params(axis="x", labelrotation=30)
        plt.setp(ax.get_xticklabels(), ha="right")
    steps_axis = ax.twinx()
    steps_axis.plot(names, [s["completion_steps"] for s in summaries], "o-", color="tab:blue")
    steps_axis.set_ylabel("completion steps")
    efficiency = out_dir / "force_safe_success.png"
    fig.tight_layout()
    fig.savefig(efficiency, dpi=120)
    plt.close(fig)
    return [distribution, efficiency]


def plot_learning_curves(histories: dict[int, np.ndarray], start_success: float, path: Path, title: str = "",
                         threshold: float = 0.95, ylabel: str = "validation success (%)") -> Path:
    """The paper's convergence figure: validation success against chunk steps for each training seed, their
    mean ± std band, the pretrained policy before any update as a dashed line and the 95% threshold.

    :param histories: per training seed, rows (chunk step, success rate, ...) of its validation evaluations.
    :param start_success: validation success at step 0: the BC policy executing the wrapper's c actions per chunk
        (the BC itself where c = c0, as on Metal Touch; Square executes 8 of its 10).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for seed, history in histories.items():
        ax.plot(history[:, 0], 100 * history[:, 1], "-", alpha=0.5, lw=1, label=f"seed {seed}")
    steps = [h[:, 0] for h in histories.values()]
    if all(len(s) == len(steps[0]) and np.array_equal(s, steps[0]) for s in steps):
        success = 100 * np.stack([h[:, 1] for h in histories.values()])
        mean, std = success.mean(0), success.std(0)
        ax.plot(steps[0], mean, "k-", lw=2, label="mean")
        ax.fill_between(steps[0], mean - std, mean + std, color="k", alpha=0.15, label="± std")
    ax.axhline(100 * start_success, color="tab:gray", ls="--", label="before any update (step 0)")
    ax.axhline(100 * threshold, color="tab:red", ls=":", label=f"{threshold:.0%}")
    ax.set(xlabel="chunk steps", ylabel=ylabel, ylim=(0, 102), title=title)
    ax.legend(loc="lower right", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def git_commit() -> str | None:
    """The git commit of this package's checkout (None outside a git checkout)."""
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def provenance() -> dict:
    """How a result was made: the command, the git commit, the machine and the date."""
    import os
    import sys
    from datetime import UTC, datetime

    import torch

    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else None
    return {"command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]), "commit": git_commit(),
            "machine": {"cpu_cores": os.cpu_count(), "gpu": gpu},
            "date": datetime.now(UTC).isoformat(timespec="seconds")}


def write_report(results: list[EvaluationResult], out_dir: str | Path, notes: str = "") -> Path:
    """Write results.json, report.md and the plots under ``out_dir``; return the report's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    payload = {r.policy: {**r.summary(), "per_episode": [
        {"seed": e.seed, "success": e.success, "steps": e.steps, "regions": e.regions_touched,
         "peak_force": e.peak_force} for e in r.episodes]} for r in results}
    (out_dir / "results.json").write_text(json.dumps(payload, indent=2))
    plots = plot_forces(results, out_dir)
    images = "\n".join(f"![{p.stem}]({p.name})" for p in plots)
    report = out_dir / "report.md"
    report.write_text(f"# Evaluation report\n\n{notes}\n\n{markdown_tables(results)}\n{images}\n")
    return report
