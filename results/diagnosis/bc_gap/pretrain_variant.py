"""`pacact pretrain --preset cpu` with one setting changed (the BC-gap diagnosis, see README.md here): a
PretrainPreset field, or else an override of LeRobot's ACTConfig.

usage: pretrain_variant.py DATASET OUT SEED [field=value ...] [dataset=PATH]   e.g. dim_model=512
"""
import ast
import json
import sys
import time
from dataclasses import fields, replace

from pacact_sb3.pretrain import PRESETS, PretrainPreset, pretrain

dataset, out, seed, *changes = sys.argv[1:]
settings = {k: ast.literal_eval(v) for k, v in (c.split("=", 1) for c in changes if not c.startswith("dataset="))}
dataset = next((c.split("=", 1)[1] for c in changes if c.startswith("dataset=")), dataset)  # dataset=PATH swaps it
own = {f.name for f in fields(PretrainPreset)}
preset = replace(PRESETS["cpu"], **{k: v for k, v in settings.items() if k in own})
preset = preset.with_policy(**{k: v for k, v in settings.items() if k not in own})
start = time.perf_counter()
pretrain(dataset, out, preset=preset, seed=int(seed), overwrite=True, progress=False)
wall_s = time.perf_counter() - start
print(json.dumps({"dataset": dataset, "out": out, "seed": int(seed), "changes": settings, "wall_s": wall_s}))
