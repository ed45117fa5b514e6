"""Contour Diffusion Policy, the cpu preset with LeRobot's Diffusion schedule (cosine after 500 warm-up steps, as the
paper preset): ``dp_cosine.py OUT [SEED]`` (seed 0 by default), rerun to resume. Then: evaluate on the 50 validation
episodes (seed 1000)."""
import sys
from dataclasses import replace

import torch

from pacact_sb3.diffusion import get_diffusion_preset, pretrain_diffusion

torch.set_num_threads(1)
preset = replace(get_diffusion_preset("cpu"), name="cpu_cosine",
                 scheduler={"type": "diffuser", "name": "cosine", "num_warmup_steps": 500})
pretrain_diffusion("runs/reproduce_cpu/tasks/MetalTouch-Contour-v0/dataset", sys.argv[1], preset=preset,
                   seed=int(sys.argv[2]) if len(sys.argv) > 2 else 0)
