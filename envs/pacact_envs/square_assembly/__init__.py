"""Square Assembly: robosuite's NutAssemblySquare (robomimic's Square task) with the Panda arm at 20 Hz."""

from .env import ACTION_NAMES, CAMERA_NAMES, STAGE_NAMES, STATE_NAMES, SquareAssemblyEnv, SquareRewardConfig
from .expert import SquareAssemblyExpert

__all__ = ["ACTION_NAMES", "CAMERA_NAMES", "STAGE_NAMES", "STATE_NAMES", "SquareAssemblyEnv", "SquareAssemblyExpert",
           "SquareRewardConfig"]
