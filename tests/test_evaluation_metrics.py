"""Force-safety and task statistics against hand-computed values on synthetic traces."""

import numpy as np
import pytest

from pacact_sb3.metrics import EpisodeRecord, force_safety_stats, latency_stats, task_metrics


def test_force_safety_stats_hand_computed():
    traces = [
        np.array([0.0, 10.0, 40.0, 70.0]),  # peak 70: over 60
        np.array([5.0, 5.0, 5.0, 5.0]),  # peak 5
        np.array([0.0, 31.0, 20.0, 100.0]),  # peak 100: over 60
    ]
    stats = force_safety_stats(traces, successes=[True, True, False], horizon=None)
    readings = np.concatenate(traces)
    assert stats["median_peak_force"] == pytest.approx(70.0)
    assert stats["max_peak_force"] == pytest.approx(100.0)
    assert stats["mean_force"] == pytest.approx(readings.mean())
    assert stats["std_force"] == pytest.approx(readings.std())
    assert stats["share_readings_over_30N"] == pytest.approx(4 / 12)  # 40, 70, 31, 100
    assert stats["share_readings_over_60N"] == pytest.approx(2 / 12)  # 70, 100
    assert stats["share_episodes_over_60N"] == pytest.approx(2 / 3)
    # Only episode 2 succeeded with max force < 60 N.
    assert stats["force_safe_success_rate"] == pytest.approx(1 / 3)


def test_force_safety_horizon_cuts_each_episode():
    trace = np.concatenate([np.full(300, 10.0), np.full(100, 90.0)])
    stats = force_safety_stats([trace], horizon=300)
    assert stats["max_peak_force"] == pytest.approx(10.0)
    assert stats["share_readings_over_60N"] == 0.0
    # Force-safe success still looks at the whole episode.
    assert force_safety_stats([trace], successes=[True])["force_safe_success_rate"] == 0.0


def test_threshold_is_strict():
    stats = force_safety_stats([np.array([30.0, 60.0])], horizon=None)
    assert stats["share_readings_over_30N"] == pytest.approx(0.5)
    assert stats["share_readings_over_60N"] == 0.0


def test_task_metrics_failed_episode_counts_to_limit():
    episodes = [
        EpisodeRecord(seed=0, success=True, steps=100, regions_touched=4, forces=np.zeros(100)),
        EpisodeRecord(seed=1, success=False, steps=600, regions_touched=2, forces=np.zeros(600)),
    ]
    m = task_metrics(episodes, max_steps=600)
    assert m["success_rate"] == 0.5
    assert m["regions_touched"] == 3.0
    assert m["completion_steps"] == 350.0
    assert m["episode_duration_s"] == pytest.approx(35.0)


def test_latency_percentiles():
    stats = latency_stats([0.001 * i for i in range(1, 101)])
    assert stats["latency_mean_ms"] == pytest.approx(50.5)
    assert stats["latency_p95_ms"] == pytest.approx(np.percentile(np.arange(1, 101), 95))
    assert stats["decisions"] == 100


def test_bad_input():
    with pytest.raises(ValueError, match="at least one"):
        force_safety_stats([])
    with pytest.raises(ValueError, match="outcomes"):
        force_safety_stats([np.zeros(3)], successes=[True, False])


@pytest.mark.parametrize(("env_id", "labels", "threshold_note"), [
    ("MetalTouch-Contour-v0", ("Success (4 regions)", "Touched regions (/4)"), False),
    ("SquareAssembly-v0", ("Success (nut on the peg)", "Progress stages reached (/4)"), True),
])
def test_report_labels_follow_the_env(env_id, labels, threshold_note):
    from pacact_sb3.evaluation.report import markdown_tables
    from pacact_sb3.evaluation.rollout import EvaluationResult

    episodes = [EpisodeRecord(seed=0, success=True, steps=50, regions_touched=4, forces=np.array([1.0, 70.0]))]
    result = EvaluationResult("p", env_id, episodes, [0.01], peak_rss_mb=1.0, peak_cuda_mb=None, max_steps=500)
    text = markdown_tables([result])
    assert all(f"| {label} | " in text for label in labels)
    assert ("Metal Touch's 60 N safety threshold" in text) == threshold_note
