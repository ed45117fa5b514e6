"""Metal Touch: the paper's precision-contact benchmark (UR5e + probe + rubber-metal part)."""

from .env import FORCE_RANGE, MetalTouchEnv, RewardConfig
from .expert import MetalTouchExpert
from .tasks import TASKS, get_task

__all__ = ["FORCE_RANGE", "TASKS", "MetalTouchEnv", "MetalTouchExpert", "RewardConfig", "get_task"]
