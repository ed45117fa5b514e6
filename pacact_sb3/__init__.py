"""pacact-sb3: post-train LeRobot ACT policies with chunk-level PPO (PAC-ACT) in Stable-Baselines3."""

import os

# Idle OpenMP threads sleep instead of spinning: on 2 shared cores torch ran 5-20x slower with spinning
# threads competing with MuJoCo and other processes (measured). Only effective before torch is imported.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

# Public API, imported lazily (torch + SB3 + LeRobot take seconds). The env ids are the env package's:
# `import pacact_envs` registers them (the library's modules that make envs by id import it).
_LAZY = {"ChunkStepWrapper": ".wrappers", "ReplayFailedStarts": ".wrappers", "ACTActorCriticPolicy": ".policies",
         "PACPPO": ".pac_ppo"}
__all__ = ["ACTActorCriticPolicy", "ChunkStepWrapper", "PACPPO", "ReplayFailedStarts"]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__version__ = "0.1.0"
