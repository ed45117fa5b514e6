"""Session 53: does the CPU's kernel choice alone change a `square_cpu_24k` pretraining? determinism_STEPS.json::

    .venv/bin/python results/SquareAssembly-v0/bc_levers/determinism.py --steps 100 --commit COMMIT
    .venv/bin/python results/SquareAssembly-v0/bc_levers/determinism.py --steps 1000 --commit COMMIT \
        --settings as_run_sh aten_default mkl_cbwr_compatible   # how far the difference grows

Session 50 found that the same pretraining command, pins and seed give another BC on another machine; the machines
differ in CPU (README's bf16 option was measured on an Intel Xeon with AVX-512 / AMX; session 53's is an AMD EPYC
with AVX2 only), and
PyTorch, MKL and oneDNN each pick their kernels by the CPU's instruction set. On one machine, this runs the preset's
first STEPS optimizer steps (seed 0, one thread, the demo's 600 demonstrations in runs/s46/dataset) in a fresh
process per setting: twice as a user runs it, then with each library held to another code path by its own switch
(ATEN_CPU_CAPABILITY, MKL_ENABLE_INSTRUCTIONS or MKL_CBWR, ONEDNN_MAX_CPU_ISA). Weights bit for bit equal to the
first run's mean that switch changes nothing here; a difference means that library's kernel choice alone gives
another BC, as a different CPU would.
"""

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import torch
from safetensors.torch import load_file

OUT = Path(__file__).parent
RUN = Path("runs/s53/determinism")
SETTINGS = {  # name -> environment added to the one-thread, offline environment of run.sh
    "as_run_sh": {},
    "as_run_sh_again": {},
    "aten_default": {"ATEN_CPU_CAPABILITY": "default"},  # PyTorch's own kernels without AVX2 vectorisation
    "mkl_sse4_2": {"MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},  # MKL's matrix products without AVX / AVX2 (on Intel)
    "mkl_cbwr_compatible": {"MKL_CBWR": "COMPATIBLE"},  # MKL's matrix products on its reproducible generic path
    "onednn_sse41": {"ONEDNN_MAX_CPU_ISA": "SSE41"},  # oneDNN's kernels without AVX / AVX2
}
CHILD = """
from pacact_sb3.pretrain import pretrain
pretrain("runs/s46/dataset", "{out}", preset="square_cpu_24k", steps={steps}, seed=0, num_threads=1, progress=False,
         overwrite=True, log_dir="{out}.tb")
"""


def weights(checkpoint: Path) -> dict[str, torch.Tensor]:
    return load_file(checkpoint / "model.safetensors")


def compared(ours: dict[str, torch.Tensor], first: dict[str, torch.Tensor]) -> dict:
    """Whether two checkpoints' weights are bit for bit equal, and their largest and mean absolute difference."""
    diffs = torch.cat([(ours[name].double() - first[name].double()).abs().flatten() for name in first])
    return {"bit_identical": all(torch.equal(ours[name], first[name]) for name in first),
            "max_abs_diff": float(diffs.max()), "mean_abs_diff": float(diffs.mean())}


def cpu_model() -> str:
    lines = Path("/proc/cpuinfo").read_text().splitlines()
    return next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), "unknown")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=100, help="optimizer steps per run")
    parser.add_argument("--commit", required=True, help="the commit whose code ran")
    parser.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS),
                        help="the settings to run (the first is the one compared with)")
    args = parser.parse_args()
    if not (Path("runs/s46/dataset") / "meta" / "info.json").exists():
        raise SystemExit("no runs/s46/dataset: run the collect of bc_levers/README's Commands first")
    runs = {}
    for name in args.settings:
        extra, out = SETTINGS[name], RUN / f"{name}_{args.steps}"
        env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1", **extra}
        start = time.time()
        subprocess.run([sys.executable, "-c", CHILD.format(out=out, steps=args.steps)], env=env, check=True)
        digest = hashlib.sha256((out / "model.safetensors").read_bytes()).hexdigest()
        runs[name] = {"environment": extra, "seconds": round(time.time() - start, 1), "sha256": digest}
        print(name, runs[name], flush=True)
    first = weights(RUN / f"{args.settings[0]}_{args.steps}")
    for name in args.settings:
        runs[name][f"vs_{args.settings[0]}"] = compared(weights(RUN / f"{name}_{args.steps}"), first)
        print(name, runs[name][f"vs_{args.settings[0]}"])
    report = {"steps": args.steps, "cpu": cpu_model(), "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
              "torch": torch.__version__, "runs": runs,
              "command": f"results/SquareAssembly-v0/bc_levers/determinism.py --steps {args.steps} --settings "
                         + " ".join(args.settings),
              "commit": args.commit, "machine": {"cpu_cores": 2, "gpu": None}}
    (OUT / f"determinism_{args.steps}.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
