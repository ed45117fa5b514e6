"""The ``info`` keys every pacact environment reports each step (evaluation, wrappers and training read them)."""

from __future__ import annotations

from typing import Any

import numpy as np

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
