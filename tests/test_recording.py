"""Round-trip tests of :func:`pacact_envs.recording.record_dataset` (offline, tiny datasets)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from pacact_envs.recording import RecordingSummary, record_dataset  # sets MUJOCO_GL before MuJoCo loads

ENV_ID = "MetalTouch-Contour-v0"
REPO_ID = "test/metal-touch-contour"
IMAGE_SIZE = 32


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, offline) -> RecordingSummary:
    root = tmp_path_factory.mktemp("rec") / "dataset"
    return record_dataset(ENV_ID, 2, root, repo_id=REPO_ID, image_size=IMAGE_SIZE, environment_state=True)


@pytest.fixture(scope="module")
def dataset(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    return LeRobotDataset(REPO_ID, root=recorded.root)


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name)


def test_summary(recorded):
    assert recorded.episodes == 2 and recorded.attempts >= 2 and recorded.fps == 10
    assert recorded.seeds == sorted(recorded.seeds) and len(recorded.seeds) == 2
    assert "observation.force" in recorded.features and "observation.environment_state" in recorded.features
    text = str(recorded)
    assert str(recorded.root) in text and REPO_ID in text and "2 kept" in text
    assert _leftovers(recorded.root.parent) == []
    assert not (recorded.root / "images").exists()  # PNG staging cleaned up


def test_round_trip(recorded, dataset):
    assert dataset.fps == 10
    assert dataset.num_episodes == 2 and dataset.meta.total_episodes == 2
    assert len(dataset) == dataset.meta.total_frames == recorded.frames
    info = json.loads((recorded.root / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_episodes"] == 2 and info["fps"] == 10
    assert info["robot_type"] == "ur5e"
    for cam in ("front", "wrist"):
        key = f"observation.images.{cam}"
        assert dataset.features[key]["dtype"] == "video"
        assert list((recorded.root / "videos" / key).rglob("*.mp4"))
    assert dataset.features["observation.force"]["names"] == ["fx", "fy", "fz", "tx", "ty", "tz"]
    assert len(dataset.features["observation.state"]["names"]) == 6

    item = dataset[len(dataset) - 1]
    for cam in ("front", "wrist"):
        image = item[f"observation.images.{cam}"]
        assert tuple(image.shape) == (3, IMAGE_SIZE, IMAGE_SIZE) and image.dtype.is_floating_point
        assert 0.0 <= float(image.min()) and float(image.max()) <= 1.0 and float(image.mean()) > 0.02
    for key, shape in [
        ("observation.state", (6,)),
        ("observation.force", (6,)),
        ("action", (6,)),
        ("observation.environment_state", (3,)),
    ]:
        assert tuple(item[key].shape) == shape, key
    assert item["task"] == "move continuously along the inner boundary of the rubber ring"
    assert int(item["episode_index"]) == 1


def test_force_is_recorded_data(dataset):
    force = np.stack(dataset.hf_dataset["observation.force"])
    assert force.shape == (len(dataset), 6) and np.all(np.isfinite(force))
    assert np.linalg.norm(force[:, :3], axis=1).max() > 0.5  # the probe did press on the rubber
    assert np.allclose(force[0], 0.0)  # frame 0: the reading at reset, before any contact


def test_stats(dataset):
    stats = dataset.meta.stats
    for key in ("observation.state", "action", "observation.force", "observation.images.front"):
        assert {"mean", "std", "min", "max"} <= set(stats[key]), key
    assert np.asarray(stats["observation.images.wrist"]["mean"]).shape == (3, 1, 1)
    assert np.asarray(stats["action"]["mean"]).shape == (6,)


def test_existing_root_is_kept(recorded):
    info = (recorded.root / "meta" / "info.json").read_text()
    with pytest.raises(FileExistsError, match=str(recorded.root)):
        record_dataset(ENV_ID, 1, recorded.root, image_size=16)
    assert (recorded.root / "meta" / "info.json").read_text() == info


def test_overwrite_refuses_non_dataset(tmp_path):
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="not a LeRobot dataset"):
        record_dataset(ENV_ID, 1, tmp_path / "notes", image_size=16, overwrite=True)
    assert (tmp_path / "notes" / "keep.txt").read_text() == "mine"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"env_id": "CartPole-v1", "episodes": 1}, "MetalTouch-Contour-v0"),
        ({"env_id": ENV_ID, "episodes": 0}, "episodes"),
        ({"env_id": ENV_ID, "episodes": 1, "cameras": ("top",)}, "camera"),
    ],
)
def test_bad_input(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        record_dataset(root=tmp_path / "ds", **kwargs)
    assert not (tmp_path / "ds").exists()


def _interrupt_after(monkeypatch: pytest.MonkeyPatch, calls: int) -> None:
    """Make the expert raise KeyboardInterrupt on its ``calls``-th action (Contour episodes last ~65)."""
    from pacact_envs.metal_touch import MetalTouchExpert

    act = MetalTouchExpert.act
    count = {"n": 0}

    def interrupted(self, observation=None):
        count["n"] += 1
        if count["n"] >= calls:
            raise KeyboardInterrupt
        return act(self, observation)

    monkeypatch.setattr(MetalTouchExpert, "act", interrupted)


def test_interrupt_leaves_no_root(tmp_path, monkeypatch):
    _interrupt_after(monkeypatch, 100)  # in the 2nd episode, after the 1st was saved
    root = tmp_path / "ds"
    with pytest.raises(KeyboardInterrupt):
        record_dataset(ENV_ID, 3, root, image_size=16, cameras=("front",))
    assert not root.exists()
    assert list(tmp_path.iterdir()) == []  # no staging folder either


def test_interrupt_keeps_old_dataset_on_overwrite(recorded, tmp_path, monkeypatch):
    root = tmp_path / "ds"
    shutil.copytree(recorded.root, root)
    _interrupt_after(monkeypatch, 100)
    with pytest.raises(KeyboardInterrupt):
        record_dataset(ENV_ID, 3, root, image_size=16, cameras=("front",), overwrite=True)
    assert json.loads((root / "meta" / "info.json").read_text())["total_episodes"] == 2
    assert _leftovers(tmp_path) == []


def test_expert_failing_too_often(tmp_path):
    root = tmp_path / "ds"
    with pytest.raises(RuntimeError, match="succeeded in only 0 of 12 attempts"):
        record_dataset(ENV_ID, 1, root, image_size=16, cameras=(), max_steps=3)
    assert list(tmp_path.iterdir()) == []


def test_cli_collect_overwrite(recorded, tmp_path, capsys, offline):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from pacact_sb3.cli import main

    root = tmp_path / "ds"
    shutil.copytree(recorded.root, root)  # an old 2-episode dataset that --overwrite replaces
    argv = ["collect", "--env", ENV_ID, "--episodes", "1", "--root", str(root), "--image-size", "16"]
    argv += ["--seed", "7", "--repo-id", REPO_ID, "--overwrite"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert str(root) in out and "1 kept" in out
    ds = LeRobotDataset(REPO_ID, root=root)
    assert ds.num_episodes == 1 and ds.fps == 10
    assert tuple(ds[0]["observation.images.front"].shape) == (3, 16, 16)
    assert "observation.environment_state" not in ds.features
    assert _leftovers(tmp_path) == []


def test_failed_attempts_are_discarded(tmp_path, offline):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    # Contour expert episodes last ~55-90 steps: a 65-step limit makes some attempts fail.
    root = tmp_path / "ds"
    summary = record_dataset(ENV_ID, 2, root, repo_id=REPO_ID, cameras=(), max_steps=65)
    assert summary.episodes == 2 and summary.discarded >= 1 and summary.attempts == summary.seeds[-1] + 1
    ds = LeRobotDataset(REPO_ID, root=root)
    assert ds.meta.video_keys == [] and ds.num_episodes == 2 and len(ds) == summary.frames
    lengths = [int(ep["length"]) for ep in ds.meta.episodes]
    assert sum(lengths) == summary.frames and max(lengths) <= 65
    assert {int(i) for i in ds.hf_dataset["episode_index"]} == {0, 1}


def test_cli_collect_camera_choice(tmp_path, offline):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from pacact_sb3.cli import main

    wrist, state = tmp_path / "wrist", tmp_path / "state"
    base = ["collect", "--env", ENV_ID, "--episodes", "1", "--image-size", "16", "--repo-id", REPO_ID]
    assert main([*base, "--root", str(wrist), "--cameras", "wrist"]) == 0
    assert LeRobotDataset(REPO_ID, root=wrist).meta.video_keys == ["observation.images.wrist"]
    assert main([*base, "--root", str(state), "--cameras", "--environment-state"]) == 0  # no name: state-only
    ds = LeRobotDataset(REPO_ID, root=state)
    assert ds.meta.video_keys == [] and "observation.environment_state" in ds.features
    with pytest.raises(ValueError, match="unknown camera"):
        main(["--debug", *base, "--root", str(tmp_path / "bad"), "--cameras", "agentview"])
    assert not (tmp_path / "bad").exists()
