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

import numpy as np

from .episodes import run_episode
from .info import ENV_FAMILIES

# How the recorded frames were rendered (``{"visual_meshes": bool}``), in the dataset's meta/ and, copied by
# pretraining, in the checkpoint: a policy is post-trained and evaluated on frames rendered the same way.
RENDERING_FILE = "pacact_rendering.json"
# LeRobot's default codec, SVT-AV1, kills the process with SIGFPE on frames smaller than ~25 px: below this
# side, videos are H.264 (libx264) in yuv444p, which also takes odd sizes.
MIN_AV1_IMAGE_SIZE = 32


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


def _video_encoder(image_size: int):
    """LeRobot's default encoder (``None``), or H.264 for images too small for SVT-AV1."""
    if image_size >= MIN_AV1_IMAGE_SIZE:
        return None
    from lerobot.configs.video import RGBEncoderConfig

    return RGBEncoderConfig(vcodec="h264", pix_fmt="yuv444p")


def _run_expert_episode(env, expert, seed: int, keys: list[str]) -> tuple[list[dict[str, np.ndarray]], bool]:
    """Run one expert episode; return its frames (observation, force, action at each step) and success."""
    frames: list[dict[str, np.ndarray]] = []

    def keep(obs: dict[str, np.ndarray], info: dict, action: np.ndarray) -> None:
        frame = {k: np.array(obs[k]) for k in keys}  # copies: an env may reuse its image buffers
        frame["observation.force"] = np.asarray(info["force_torque"], dtype=np.float32)
        frame["action"] = action
        frames.append(frame)

    info, _ = run_episode(env, expert.reset, lambda obs: np.asarray(expert.act(obs), dtype=np.float32), seed,
                          before_step=keep)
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


STAGING_OWNER = "owner.pid"  # in a staging folder: the process recording into it


def _remove_stale_staging(root: Path) -> None:
    """Delete the staging folders that killed recordings of ``root`` left (their owner process is gone)."""
    for staging in root.parent.glob(f"{root.name}.partial-*"):
        try:
            os.kill(int((staging / STAGING_OWNER).read_text()), 0)
        except (OSError, ValueError):  # no owner file, or no such process
            shutil.rmtree(staging, ignore_errors=True)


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
    handle_state: bool = False,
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
    :param handle_state: Square Assembly: append the handle's position relative to the end effector to the
        environment state (``SquareAssemblyEnv(handle_state=True)``; needs ``environment_state``).
    :return: a :class:`RecordingSummary`.
    :raises ValueError: on an unknown env id, ``episodes < 1`` or ``max_steps < 1``.
    :raises FileExistsError: if ``root`` exists and ``overwrite`` is False.
    :raises RuntimeError: if the expert fails too often to reach ``episodes`` successes.
    """
    if env_id not in ENV_FAMILIES:
        raise ValueError(f"unknown env id {env_id!r}; record_dataset knows {sorted(ENV_FAMILIES)}")
    family = ENV_FAMILIES[env_id]
    if max_steps is None:
        max_steps = family.eval_max_steps
    if isinstance(episodes, bool) or not isinstance(episodes, int | np.integer) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer) or max_steps < 1:
        raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
    if progress_state and not (family.progress_state and environment_state):
        having = " or ".join(sorted({f.name for f in ENV_FAMILIES.values() if f.progress_state}))
        raise ValueError(f"progress_state needs a {having} env and environment_state=True")
    if handle_state and not (family.handle_state and environment_state):
        having = " or ".join(sorted({f.name for f in ENV_FAMILIES.values() if f.handle_state}))
        raise ValueError(f"handle_state needs a {having} env and environment_state=True")
    root = Path(root).expanduser().absolute()
    repo_id = repo_id or f"local/{env_id}"
    _check_root(root, overwrite)

    # Heavy imports only once the arguments are known to be good.
    import av
    import datasets
    import gymnasium as gym
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from tqdm.auto import tqdm

    expert_class = family.expert_class()
    start = time.perf_counter()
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
            image_size=image_size,
            environment_state=environment_state,
            visual_meshes=visual_meshes,
            **({} if cameras is None else {"cameras": tuple(cameras)}),  # the env refuses an unknown camera
            **({"progress_state": True} if progress_state else {}),
            **({"handle_state": True} if handle_state else {}),
        )
        features = env.unwrapped.lerobot_features()
        obs_keys = [k for k in features if k.startswith("observation.") and k != "observation.force"]
        fps = env.metadata["render_fps"]
        root.parent.mkdir(parents=True, exist_ok=True)
        # A fresh sibling folder per run (same filesystem, so the final rename is atomic); LeRobot wants to
        # create the dataset folder itself, hence the dataset lives one level below.
        _remove_stale_staging(root)
        staging = Path(tempfile.mkdtemp(prefix=f"{root.name}.partial-", dir=root.parent))
        (staging / STAGING_OWNER).write_text(str(os.getpid()))
        dataset = LeRobotDataset.create(
            repo_id=repo_id,
            fps=fps,
            features=features,
            root=staging / "dataset",
            robot_type=family.robot_type,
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
                        dataset.add_frame({**frame, "task": env.unwrapped.task_description})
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
