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

from .info import ENV_FAMILIES, EnvFamily  # noqa: E402


def _register(family: EnvFamily, entry_point: str, max_episode_steps: int, ids: dict[str, dict]) -> None:
    """Register each of ``ids`` (env id -> constructor kwargs) with gymnasium, as a member of ``family``."""
    for env_id, kwargs in ids.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, kwargs=kwargs, max_episode_steps=max_episode_steps)
        ENV_FAMILIES[env_id] = family


# --- Metal Touch (UR5e + probe, joint-position targets at 10 Hz) ---------------------------------------------------
TRAIN_EPISODE_STEPS = 512  # paper: RL training episodes end at 512 steps (~51 s at 10 Hz)
METAL_TOUCH = EnvFamily(
    name="Metal Touch",
    expert="pacact_envs.metal_touch.expert:MetalTouchExpert",
    robot_type="ur5e",
    eval_max_steps=600,  # paper: evaluation limit 600 steps (60 s), longer than the training episodes
    success_label="Success (4 regions)",
    progress_label="Touched regions (/4)",
    progress_state=True,
)
METAL_TOUCH_IDS = {
    "MetalTouch-Diamond-v0": "diamond",
    "MetalTouch-Cross-v0": "cross",
    "MetalTouch-Contour-v0": "contour",
}
_register(METAL_TOUCH, "pacact_envs.metal_touch.env:MetalTouchEnv", TRAIN_EPISODE_STEPS,
          {env_id: {"task": task} for env_id, task in METAL_TOUCH_IDS.items()})

# --- SquareAssembly-v0 (robosuite NutAssemblySquare, Panda, OSC_POSE delta actions at 20 Hz) -------------------
SQUARE_ASSEMBLY_ID = "SquareAssembly-v0"
SQUARE_EPISODE_STEPS = 500  # robomimic's Square horizon, also its evaluation limit
SQUARE_ASSEMBLY = EnvFamily(
    name="Square Assembly",
    expert="pacact_envs.square_assembly.expert:SquareAssemblyExpert",
    robot_type="panda",
    eval_max_steps=SQUARE_EPISODE_STEPS,
    # its n_regions_touched counts the 4 progress stages (grasped, lifted, aligned over the peg, inserted)
    success_label="Success (nut on the peg)",
    progress_label="Progress stages reached (/4)",
    force_note=", Metal Touch's 60 N safety threshold",  # the paper's threshold, applied as is
    handle_state=True,
)
_register(SQUARE_ASSEMBLY, "pacact_envs.square_assembly.env:SquareAssemblyEnv", SQUARE_EPISODE_STEPS,
          {SQUARE_ASSEMBLY_ID: {}})

PACACT_ENV_IDS = tuple(ENV_FAMILIES)


def check_env_id(env_id: str) -> None:
    """Refuse an env id gymnasium does not know, listing this package's ids (gymnasium's own message suggests
    the nearest registered name, e.g. "Hopper", whatever the user meant).

    :raises ValueError: naming ``env_id`` and the registered Metal Touch / Square Assembly ids.
    """
    if env_id not in registry:
        raise ValueError(f"unknown env id {env_id!r}; registered here: {', '.join(PACACT_ENV_IDS)}")
