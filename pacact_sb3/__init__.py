"""pacact-sb3: post-train LeRobot ACT policies with chunk-level PPO (PAC-ACT) in Stable-Baselines3."""

import os

# Software rendering without a display (EGL, surfaceless); a user's own choice wins.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("EGL_PLATFORM", "surfaceless")

import pacact_envs  # noqa: E402,F401  (registers the gymnasium ids)

__version__ = "0.1.0"
