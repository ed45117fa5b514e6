"""Simulation environments for pacact-sb3; they know nothing about the method.

Importing this package registers the gymnasium ids ``MetalTouch-{Diamond,Cross,Contour}-v0`` and
``SquareAssembly-v0``.
"""

import os

# Software rendering without a display (EGL, surfaceless), set before anything imports mujoco; a user's own
# choice wins.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("EGL_PLATFORM", "surfaceless")

from gymnasium.envs.registration import register, registry  # noqa: E402

TRAIN_EPISODE_STEPS = 512  # paper: RL training episodes end at 512 steps (~51 s at 10 Hz)
EVAL_EPISODE_STEPS = 600  # paper: evaluation limit 600 steps (60 s)

METAL_TOUCH_IDS = {
    "MetalTouch-Diamond-v0": "diamond",
    "MetalTouch-Cross-v0": "cross",
    "MetalTouch-Contour-v0": "contour",
}

for _env_id, _task in METAL_TOUCH_IDS.items():
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point="pacact_envs.metal_touch.env:MetalTouchEnv",
            kwargs={"task": _task},
            max_episode_steps=TRAIN_EPISODE_STEPS,
        )

# --- SquareAssembly-v0 (robosuite NutAssemblySquare, Panda, OSC_POSE delta actions at 20 Hz) -------------------
SQUARE_ASSEMBLY_ID = "SquareAssembly-v0"
SQUARE_EPISODE_STEPS = 500  # robomimic's Square horizon

if SQUARE_ASSEMBLY_ID not in registry:
    register(
        id=SQUARE_ASSEMBLY_ID,
        entry_point="pacact_envs.square_assembly.env:SquareAssemblyEnv",
        max_episode_steps=SQUARE_EPISODE_STEPS,
    )

PACACT_ENV_IDS = (*METAL_TOUCH_IDS, SQUARE_ASSEMBLY_ID)


def check_env_id(env_id: str) -> None:
    """Refuse an env id gymnasium does not know, listing this package's ids (gymnasium's own message suggests
    the nearest registered name, e.g. "Hopper", whatever the user meant).

    :raises ValueError: naming ``env_id`` and the registered Metal Touch / Square Assembly ids.
    """
    if env_id not in registry:
        raise ValueError(f"unknown env id {env_id!r}; registered here: {', '.join(PACACT_ENV_IDS)}")
