"""The paper's evaluation metrics, computed from per-control-step records.

One function per table: :func:`task_metrics` (paper Table "before/after": success, regions, completion
steps, duration) and :func:`force_safety_stats` (paper Table "force safety"). Training logs, evaluation and
reports all call these, so a figure means the same thing everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pacact_envs.info import SAFETY_FORCE

WARNING_FORCE = 30.0  # N: the paper also reports the share of readings above 30 N
FORCE_PROTOCOL_STEPS = 300  # paper: force-safety statistics over 300 steps per episode
PAPER_SEEDS = (22, 32, 42)  # paper: training runs and test evaluations repeat with these three seeds
VALIDATION_SEED = 1000  # validation episodes (reset seeds 1000·10⁴ + i) during training: never a test episode


@dataclass
class EpisodeRecord:
    """One evaluation episode: its outcome and the f_total reading of every control step."""

    seed: int
    success: bool
    steps: int
    regions_touched: int
    forces: np.ndarray = field(repr=False)  # f_total per control step (N)
    control_dt: float = 0.1

    @property
    def peak_force(self) -> float:
        return float(self.forces.max()) if self.forces.size else 0.0


def task_metrics(episodes: list[EpisodeRecord], max_steps: int) -> dict[str, float]:
    """Success rate, mean regions touched (/4), mean completion steps and duration (s).

    Completion steps count until success; a failed episode counts as ``max_steps`` (it ran to the limit),
    as in the paper's before/after table.
    """
    if not episodes:
        raise ValueError("task_metrics needs at least one episode")
    completion = np.array([e.steps if e.success else max_steps for e in episodes], dtype=float)
    dt = episodes[0].control_dt
    return {
        "episodes": len(episodes),
        "success_rate": float(np.mean([e.success for e in episodes])),
        "regions_touched": float(np.mean([e.regions_touched for e in episodes])),
        "completion_steps": float(completion.mean()),
        "episode_duration_s": float(completion.mean() * dt),
    }


def force_safety_stats(
    traces: list[np.ndarray], successes: list[bool] | None = None, horizon: int | None = FORCE_PROTOCOL_STEPS
) -> dict[str, float]:
    """Force-safety statistics over per-step f_total traces (one array per episode).

    :param traces: f_total readings (N), one array per episode.
    :param successes: episode outcomes; when given, adds the force-safe success rate (share of *all*
        episodes that succeeded with max f_total < 60 N).
    :param horizon: only the first ``horizon`` readings of each episode count (paper: 300); None keeps all.
    """
    if not traces:
        raise ValueError("force_safety_stats needs at least one trace")
    cut = [np.asarray(t, dtype=float)[:horizon] for t in traces]
    peaks = np.array([t.max() if t.size else 0.0 for t in cut])
    readings = np.concatenate(cut) if any(t.size for t in cut) else np.zeros(1)
    stats = {
        "median_peak_force": float(np.median(peaks)),
        "mean_force": float(readings.mean()),
        "std_force": float(readings.std()),
        "max_peak_force": float(peaks.max()),
        "share_readings_over_30N": float(np.mean(readings > WARNING_FORCE)),
        "share_readings_over_60N": float(np.mean(readings > SAFETY_FORCE)),
        "share_episodes_over_60N": float(np.mean(peaks > SAFETY_FORCE)),
    }
    if successes is not None:
        if len(successes) != len(traces):
            raise ValueError(f"got {len(successes)} outcomes for {len(traces)} force traces")
        # Force-safe success uses the whole episode, not only the first `horizon` steps.
        full_peaks = np.array([np.max(t) if len(t) else 0.0 for t in traces])
        stats["force_safe_success_rate"] = float(np.mean(np.asarray(successes) & (full_peaks < SAFETY_FORCE)))
    return stats


def latency_stats(seconds: list[float]) -> dict[str, float]:
    """Per-decision latency in milliseconds: mean, std, P95, P99."""
    if not seconds:
        return {"latency_mean_ms": float("nan"), "latency_std_ms": float("nan"),
                "latency_p95_ms": float("nan"), "latency_p99_ms": float("nan"), "decisions": 0}
    ms = np.asarray(seconds) * 1e3
    return {
        "latency_mean_ms": float(ms.mean()),
        "latency_std_ms": float(ms.std()),
        "latency_p95_ms": float(np.percentile(ms, 95)),
        "latency_p99_ms": float(np.percentile(ms, 99)),
        "decisions": int(ms.size),
    }
