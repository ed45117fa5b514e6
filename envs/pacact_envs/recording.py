"""Record scripted-expert Metal Touch (or Square Assembly) demonstrations as a LeRobotDataset (v3).

Each attempt runs one expert episode into memory; only successful episodes are handed to LeRobot
(``add_frame`` / ``save_episode``), so failed ones never touch the disk. The dataset is written into a
temporary sibling folder and renamed to ``root`` only after ``finalize()``: an interrupted collection
leaves no ``root`` behind, and an existing dataset is replaced (``overwrite=True``) only once the new one
is complete.

Frame ``t`` holds the observation at step ``t``, the F/T reading at that same instant (``observation.force``,
recorded as data, not meant as a policy input) and the action the expert took from it.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

# The package sets MUJOCO_GL before MuJoCo loads.
from . import EVAL_EPISODE_STEPS, METAL_TOUCH_IDS, SQUARE_ASSEMBLY_ID, SQUARE_EPISODE_STEPS
from .metal_touch.scene import CAMERA_NAMES, JOINT_NAMES, REGION_NAMES
from .square_assembly.env import CAMERA_NAMES as SQUARE_CAMERA_NAMES

FPS = 10  # the env's control rate (Hz)
# How the recorded frames were rendered (``{"visual_meshes": bool}``), in the dataset's meta/ and, copied by
# pretraining, in the checkpoint: a policy is post-trained and evaluated on frames rendered the same way.
RENDERING_FILE = "pacact_rendering.json"
ROBOT_TYPE = "ur5e"
FORCE_NAMES = ("fx", "fy", "fz", "tx", "ty", "tz")
# LeRobot's default codec, SVT-AV1, kills the process with SIGFPE on frames smaller than ~25 px: below this
# side, videos are H.264 (libx264) in yuv444p, which also takes odd sizes.
MIN_AV1_IMAGE_SIZE = 32

# --- SquareAssembly-v0 hook: its rate and robot; its features come from the env's spaces ------------------------
SQUARE_FPS = 20
SQUARE_ROBOT_TYPE = "panda"


def env_features(env) -> dict[str, dict[str, Any]]:
    """LeRobot feature spec read off an env's observation and action spaces (plus ``observation.force``).

    Images become videos; other keys float32 vectors, named by the env's ``feature_names`` where it has them.

    :param env: a (possibly wrapped) env with a Dict observation space of LeRobot keys and a Box action space.
    """
    names = getattr(env.unwrapped, "feature_names", {})
    features: dict[str, dict[str, Any]] = {}
    for key, space in env.observation_space.spaces.items():
        if key.startswith("observation.images."):
            features[key] = {"dtype": "video", "shape": tuple(space.shape), "names": ["height", "width", "channels"]}
        else:
            features[key] = {"dtype": "float32", "shape": tuple(space.shape), "names": _names(names, key, space)}
    features["observation.force"] = {"dtype": "float32", "shape": (6,), "names": list(FORCE_NAMES)}
    features["action"] = {
        "dtype": "float32",
        "shape": tuple(env.action_space.shape),
        "names": _names(names, "action", env.action_space),
    }
    return features


def _names(names: dict, key: str, space) -> list[str]:
    return list(names[key]) if key in names else [f"{key.rsplit('.', 1)[-1]}_{i}" for i in range(space.shape[0])]


@dataclass
class RecordingSummary:
    """What :func:`record_dataset` wrote."""

    root: Path
    repo_id: str
    episodes: int  # kept (successful) episodes
    attempts: int
    frames: int
    fps: int
    features: list[str]
    elapsed_s: float
    seeds: list[int] = field(default_factory=list)  # reset/expert seed of each kept episode, in order

    @property
    def discarded(self) -> int:
        return self.attempts - self.episodes

    def __str__(self) -> str:
        return "\n".join(
            [
                f"LeRobotDataset {self.repo_id!r} at {self.root}",
                f"  episodes: {self.episodes} kept, {self.attempts} attempted, {self.discarded} discarded",
                f"  frames:   {self.frames} at {self.fps} fps ({self.frames / self.fps:.1f} s)",
                f"  features: {', '.join(self.features)}",
                f"  elapsed:  {self.elapsed_s:.1f} s",
            ]
        )


def dataset_features(
    cameras: tuple[str, ...], image_size: int, environment_state: bool, progress_state: bool = False
) -> dict[str, dict[str, Any]]:
    """LeRobot feature spec of a Metal Touch recording (user features only; LeRobot adds the indices).

    :param cameras: recorded cameras, stored as videos.
    :param image_size: square image side in pixels.
    :param environment_state: include ``observation.environment_state`` (the part's position).
    :param progress_state: append the regions' touched flags to it (``MetalTouchEnv(progress_state=True)``).
    """
    features: dict[str, dict[str, Any]] = {
        "observation.state": {"dtype": "float32", "shape": (6,), "names": list(JOINT_NAMES)},
    }
    for cam in cameras:
        features[f"observation.images.{cam}"] = {
            "dtype": "video",
            "shape": (image_size, image_size, 3),
            "names": ["height", "width", "channels"],
        }
    if environment_state:
        names = ["x", "y", "z"] + [f"touched_{region}" for region in REGION_NAMES] * progress_state
        features["observation.environment_state"] = {"dtype": "float32", "shape": (len(names),), "names": names}
    features["observation.force"] = {"dtype": "float32", "shape": (6,), "names": list(FORCE_NAMES)}
    features["action"] = {"dtype": "float32", "shape": (6,), "names": list(JOINT_NAMES)}
    return features


def _video_encoder(image_size: int):
    """LeRobot's default encoder (``None``), or H.264 for images too small for SVT-AV1."""
    if image_size >= MIN_AV1_IMAGE_SIZE:
        return None
    from lerobot.configs.video import RGBEncoderConfig

    return RGBEncoderConfig(vcodec="h264", pix_fmt="yuv444p")


def _run_expert_episode(env, expert, seed: int, keys: list[str]) -> tuple[list[dict[str, np.ndarray]], bool]:
    """Run one expert episode; return its frames (observation, force, action at each step) and success."""
    obs, info = env.reset(seed=seed)
    expert.reset()
    frames: list[dict[str, np.ndarray]] = []
    while True:
        action = np.asarray(expert.act(obs), dtype=np.float32)
        frame = {k: np.array(obs[k]) for k in keys}  # copies: an env may reuse its image buffers
        frame["observation.force"] = np.asarray(info["force_torque"], dtype=np.float32)
        frame["action"] = action
        frames.append(frame)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return frames, bool(info.get("is_success", False))


def _check_root(root: Path, overwrite: bool) -> None:
    """Refuse to touch an existing ``root`` unless ``overwrite``, and then only if it is a dataset."""
    if not (root.exists() or root.is_symlink()):
        return
    if not overwrite:
        raise FileExistsError(f"{root} already exists; pass overwrite=True (--overwrite) to replace it")
    is_dataset = (root / "meta" / "info.json").is_file()
    if not root.is_dir() or not (is_dataset or not any(root.iterdir())):
        raise FileExistsError(
            f"{root} exists and is not a LeRobot dataset (no meta/info.json); refusing to overwrite it"
        )


def record_dataset(
    env_id: str,
    episodes: int,
    root: str | os.PathLike,
    repo_id: str | None = None,
    seed: int = 0,
    variability: float = 1.0,
    image_size: int = 96,
    environment_state: bool = False,
    overwrite: bool = False,
    max_steps: int | None = None,
    cameras: tuple[str, ...] | list[str] | None = None,
    visual_meshes: bool = False,
    progress_state: bool = False,
) -> RecordingSummary:
    """Collect successful scripted-expert episodes of a Metal Touch task or Square Assembly into a LeRobotDataset v3.

    Attempt ``i`` resets the env with ``seed + i`` and seeds the expert likewise; failed attempts are
    discarded, until ``episodes`` successes (at most ``2 * episodes + 10`` attempts). Nothing is pushed to
    the Hub; read the result with ``LeRobotDataset(repo_id, root=root)``.

    :param env_id: a Metal Touch gymnasium id, e.g. ``"MetalTouch-Contour-v0"``, or ``"SquareAssembly-v0"``
        (recorded at 20 fps, robot type ``panda``).
    :param episodes: successful episodes to keep (>= 1).
    :param root: dataset folder to create; must not exist unless ``overwrite``.
    :param repo_id: LeRobot repo id stored in the metadata (default ``local/<env_id>``).
    :param seed: seed of the first attempt.
    :param variability: expert variability (0 = the nominal expert).
    :param image_size: square camera resolution in pixels.
    :param environment_state: also record ``observation.environment_state`` (the part's position; Square
        Assembly: the nut's position and quaternion).
    :param overwrite: replace an existing dataset at ``root``, once the new one is complete.
    :param max_steps: step limit of one attempt (an attempt that hits it counts as failed); default 600 for
        Metal Touch (the evaluation limit), 500 for Square Assembly (its horizon).
    :param cameras: recorded cameras (default: all of ``("front", "wrist")``, Square Assembly
        ``("agentview", "eye_in_hand")``; ``()`` for none).
    :param visual_meshes: render the arm with robosuite's detailed meshes (the env option); recorded in
        ``meta/pacact_rendering.json``.
    :param progress_state: Metal Touch: append the regions' touched flags to the environment state
        (``MetalTouchEnv(progress_state=True)``; needs ``environment_state``).
    :return: a :class:`RecordingSummary`.
    :raises ValueError: on an unknown env id, ``episodes < 1`` or ``max_steps < 1``.
    :raises FileExistsError: if ``root`` exists and ``overwrite`` is False.
    :raises RuntimeError: if the expert fails too often to reach ``episodes`` successes.
    """
    square = env_id == SQUARE_ASSEMBLY_ID  # SquareAssembly-v0 hook
    if env_id not in METAL_TOUCH_IDS and not square:
        known = sorted([*METAL_TOUCH_IDS, SQUARE_ASSEMBLY_ID])
        raise ValueError(f"unknown env id {env_id!r}; record_dataset knows {known}")
    if max_steps is None:
        max_steps = SQUARE_EPISODE_STEPS if square else EVAL_EPISODE_STEPS
    if isinstance(episodes, bool) or not isinstance(episodes, int | np.integer) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer) or max_steps < 1:
        raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
    known_cameras = SQUARE_CAMERA_NAMES if square else CAMERA_NAMES
    cameras = known_cameras if cameras is None else tuple(cameras)
    unknown = [c for c in cameras if c not in known_cameras]
    if unknown:
        raise ValueError(f"unknown camera(s) {unknown}; {env_id} has {list(known_cameras)}")
    if progress_state and (square or not environment_state):
        raise ValueError("progress_state needs a Metal Touch env and environment_state=True")
    root = Path(root).expanduser().absolute()
    repo_id = repo_id or f"local/{env_id}"
    _check_root(root, overwrite)

    # Heavy imports only once the arguments are known to be good.
    import av
    import datasets
    import gymnasium as gym
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from tqdm.auto import tqdm

    from .metal_touch import MetalTouchExpert
    from .square_assembly import SquareAssemblyExpert

    expert_class = SquareAssemblyExpert if square else MetalTouchExpert
    fps, robot_type = (SQUARE_FPS, SQUARE_ROBOT_TYPE) if square else (FPS, ROBOT_TYPE)
    start = time.perf_counter()
    features = None if square else dataset_features(cameras, image_size, environment_state, progress_state)
    max_attempts = 2 * int(episodes) + 10
    kept_seeds: list[int] = []
    frames_total = attempts = 0

    os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1 (the default codec): errors only, no banner per video
    bars_were_disabled = datasets.are_progress_bars_disabled()
    datasets.disable_progress_bars()  # a "Map" bar per saved episode would break our own progress bar
    av.logging.set_libav_level(av.logging.WARNING)  # FFmpeg's "moov atom" line per concatenated video
    env = dataset = staging = None
    try:
        env = gym.make(
            env_id,
            max_episode_steps=int(max_steps),
            cameras=cameras,
            image_size=image_size,
            environment_state=environment_state,
            visual_meshes=visual_meshes,
            **({"progress_state": True} if progress_state else {}),
        )
        if square:
            features = env_features(env)
        obs_keys = [k for k in features if k.startswith("observation.") and k != "observation.force"]
        task = env.unwrapped.task_description if square else env.unwrapped.task.description
        root.parent.mkdir(parents=True, exist_ok=True)
        # A fresh sibling folder per run (same filesystem, so the final rename is atomic); LeRobot wants to
        # create the dataset folder itself, hence the dataset lives one level below.
        staging = Path(tempfile.mkdtemp(prefix=f"{root.name}.partial-", dir=root.parent))
        dataset = LeRobotDataset.create(
            repo_id=repo_id,
            fps=fps,
            features=features,
            root=staging / "dataset",
            robot_type=robot_type,
            use_videos=True,
            rgb_encoder=_video_encoder(image_size),
            video_backend="pyav",  # decoding backend of this handle; torchcodec needs a system FFmpeg
        )
        with tqdm(total=int(episodes), desc=f"collect {env_id}", unit="ep") as bar:
            while len(kept_seeds) < episodes:
                if attempts >= max_attempts:
                    raise RuntimeError(
                        f"the {env_id} expert succeeded in only {len(kept_seeds)} of {attempts} attempts "
                        f"(wanted {episodes}); try a lower variability or a larger max_steps ({max_steps})"
                    )
                episode_seed = seed + attempts
                attempts += 1
                expert = expert_class(env, variability=variability, seed=episode_seed)
                frames, success = _run_expert_episode(env, expert, episode_seed, obs_keys)
                if success:
                    for frame in frames:
                        dataset.add_frame({**frame, "task": task})
                    # One encode at a time: save_episode's process pool would fork the whole
                    # interpreter (MuJoCo, EGL, torch) per episode for two tiny videos.
                    dataset.save_episode(parallel_encoding=False)
                    kept_seeds.append(episode_seed)
                    frames_total += len(frames)
                    bar.update(1)
                bar.set_postfix(attempts=attempts, discarded=attempts - len(kept_seeds))
        dataset.finalize()
        _remove_empty_dirs(staging / "dataset" / "images")  # LeRobot's PNG staging, empty once encoded
        (staging / "dataset" / "meta" / RENDERING_FILE).write_text(json.dumps({"visual_meshes": bool(visual_meshes)}))
        _publish(staging / "dataset", root, overwrite)
    finally:
        if dataset is not None:
            # Close LeRobot's parquet writers now (idempotent): left to the GC they would write into the
            # staging folder after it is gone.
            with contextlib.suppress(Exception):
                dataset.finalize()
        if env is not None:
            env.close()
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        if not bars_were_disabled:
            datasets.enable_progress_bars()
        av.logging.set_libav_level(av.logging.INFO)  # FFmpeg's default (PyAV cannot read the old level)

    return RecordingSummary(
        root=root,
        repo_id=repo_id,
        episodes=len(kept_seeds),
        attempts=attempts,
        frames=frames_total,
        fps=fps,
        features=list(features),
        elapsed_s=time.perf_counter() - start,
        seeds=kept_seeds,
    )


def _publish(new: Path, root: Path, overwrite: bool) -> None:
    """Move the finished dataset ``new`` to ``root``; an old dataset there is deleted only afterwards."""
    _check_root(root, overwrite)  # again: something may have appeared at root while we were recording
    old: Path | None = None
    if root.exists() or root.is_symlink():
        old = Path(tempfile.mkdtemp(prefix=f"{root.name}.old-", dir=root.parent)) / "dataset"
        root.rename(old)
    try:
        new.rename(root)
    except BaseException:
        if old is not None:
            old.rename(root)  # put the previous dataset back
        raise
    if old is not None:
        shutil.rmtree(old.parent, ignore_errors=True)


def _remove_empty_dirs(path: Path) -> None:
    """Delete ``path`` if it holds nothing but (nested) empty folders."""
    if path.is_dir() and not any(p.is_file() or p.is_symlink() for p in path.rglob("*")):
        shutil.rmtree(path)
