"""What every pacact environment tells the library: the ``info`` keys it reports each step (evaluation, wrappers
and training read them) and, per env family, an :class:`EnvFamily` looked up by env id (:func:`env_family`)."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

import numpy as np

SAFETY_FORCE = 60.0  # N: paper, Metal Touch's force-safety threshold; the force metrics of every family count it
FORCE_NAMES = ("fx", "fy", "fz", "tx", "ty", "tz")
UNSTABLE_SIM_REASON = "MuJoCo reported an unstable simulation (bad qpos/qvel/qacc): truncated"
INVALID_ACTION_REASON = "action contained NaN or inf; episode truncated without stepping"


def step_info(force_torque: np.ndarray, progress: int, success: bool, unstable: bool, invalid: bool) -> dict[str, Any]:
    """The shared keys: the wrist F/T reading and its ``f_total``, ``is_success``, ``n_regions_touched`` (Metal
    Touch: regions touched; Square Assembly: progress stages), ``sim_unstable``, ``invalid_action`` and, when
    the episode was cut short, ``truncation_reason``."""
    info: dict[str, Any] = {
        "force_torque": force_torque.astype(np.float32),
        "f_total": float(np.linalg.norm(force_torque[:3])),  # paper: f_total = sqrt(fx^2 + fy^2 + fz^2)
        "is_success": success,
        "n_regions_touched": progress,
        "sim_unstable": unstable,
        "invalid_action": invalid,
    }
    if unstable:
        info["truncation_reason"] = UNSTABLE_SIM_REASON
    if invalid:
        info["truncation_reason"] = INVALID_ACTION_REASON
    return info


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


@dataclass(frozen=True)
class EnvFamily:
    """What evaluation, reports and recording need to know of a family of envs, declared once where its gymnasium
    ids are registered (:mod:`pacact_envs`).

    :param name: e.g. ``"Metal Touch"``.
    :param expert: ``"module:Class"`` of its scripted expert (``Class(env, variability=..., seed=...)``).
    :param robot_type: LeRobot ``robot_type`` of recorded datasets.
    :param eval_max_steps: evaluation limit of an episode, also the step limit of a recorded expert attempt.
    :param success_label: report row of the success rate.
    :param progress_label: report row of the mean ``n_regions_touched``.
    :param force_note: appended to the force-safety table's header (where :data:`SAFETY_FORCE` is not its own).
    :param progress_state: its envs take ``progress_state=True``.
    :param handle_state: its envs take ``handle_state=True``.
    """

    name: str
    expert: str
    robot_type: str
    eval_max_steps: int
    success_label: str
    progress_label: str
    force_note: str = ""
    progress_state: bool = False
    handle_state: bool = False

    def expert_class(self) -> type:
        module, name = self.expert.split(":")
        return getattr(importlib.import_module(module), name)


ENV_FAMILIES: dict[str, EnvFamily] = {}  # env id -> its family, filled as the ids are registered


def env_family(env_id: str) -> EnvFamily:
    """The family of ``env_id``.

    :raises ValueError: for an id no family registered, listing those that are.
    """
    if env_id not in ENV_FAMILIES:
        raise ValueError(f"unknown env id {env_id!r}; registered here: {', '.join(ENV_FAMILIES)}")
    return ENV_FAMILIES[env_id]
