"""Session 53: does the CPU's kernel choice alone change a `square_cpu_24k` pretraining? determinism_STEPS.json::

    .venv/bin/python results/SquareAssembly-v0/bc_levers/determinism.py --steps 100 --commit COMMIT
    .venv/bin/python results/SquareAssembly-v0/bc_levers/determinism.py --steps 1000 --commit COMMIT \
        --settings as_run_sh aten_default mkl_cbwr_compatible   # how far the difference grows
    .venv/bin/python results/SquareAssembly-v0/bc_levers/determinism.py --steps 100 --commit COMMIT --tag zen5 \
        --reference results/SquareAssembly-v0/bc_levers/determinism_100.json   # session 54: on another CPU

Session 50 found that the same pretraining command, pins and seed give another BC on another machine; the machines
differ in CPU (README's bf16 option was measured on an Intel Xeon with AVX-512 / AMX; session 53's is an AMD EPYC
with AVX2 only), and
PyTorch, MKL and oneDNN each pick their kernels by the CPU's instruction set. On one machine, this runs the preset's
first STEPS optimizer steps (seed 0, one thread, the demo's 600 demonstrations in runs/s46/dataset) in a fresh
process per setting: twice as a user runs it, then with each library held to another code path by its own switch
(ATEN_CPU_CAPABILITY, MKL_ENABLE_INSTRUCTIONS or MKL_CBWR, ONEDNN_MAX_CPU_ISA). Weights bit for bit equal to the
first run's mean that switch changes nothing here; a difference means that library's kernel choice alone gives
another BC, as a different CPU would.

Session 54, on another CPU (AVX-512): `--tag` names the record (determinism_STEPS_TAG.json), `--reference` a record
from another machine; each run lists the reference's settings whose weights it matches bit for bit, and the record
keeps the dataset's fingerprint (sha256 of its data files) so that a mismatch can be told from other data.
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
DATASET = Path("runs/s46/dataset")  # the demo's 600 demonstrations (bc_levers/README's collect)
SETTINGS = {  # name -> environment added to the one-thread, offline environment of run.sh
    "as_run_sh": {},
    "as_run_sh_again": {},
    "aten_default": {"ATEN_CPU_CAPABILITY": "default"},  # PyTorch's own kernels without AVX2 vectorisation
    "aten_avx2": {"ATEN_CPU_CAPABILITY": "avx2"},  # PyTorch's AVX2 kernels on a CPU that would pick AVX-512
    "mkl_sse4_2": {"MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},  # MKL's matrix products without AVX / AVX2 (on Intel)
    "mkl_cbwr_compatible": {"MKL_CBWR": "COMPATIBLE"},  # MKL's matrix products on its reproducible generic path
    "onednn_sse41": {"ONEDNN_MAX_CPU_ISA": "SSE41"},  # oneDNN's kernels without AVX / AVX2
    "aten_default_mkl_cbwr": {"ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE"},  # both pinned
}
CHILD = """
from pacact_sb3.pretrain import pretrain
pretrain("{dataset}", "{out}", preset="square_cpu_24k", steps={steps}, seed=0, num_threads=1, progress=False,
         overwrite=True, log_dir="{out}.tb")
"""


def weights(checkpoint: Path) -> dict[str, torch.Tensor]:
    return load_file(checkpoint / "model.safetensors")


def compared(ours: dict[str, torch.Tensor], first: dict[str, torch.Tensor]) -> dict:
    """Whether two checkpoints' weights are bit for bit equal, and their largest and mean absolute difference."""
    diffs = torch.cat([(ours[name].double() - first[name].double()).abs().flatten() for name in first])
    return {"bit_identical": all(torch.equal(ours[name], first[name]) for name in first),
            "max_abs_diff": float(diffs.max()), "mean_abs_diff": float(diffs.mean())}


def dataset_fingerprint(dataset: Path) -> str:
    """sha256 over the dataset's data files (parquet), in path order: equal fingerprints mean the same frames."""
    digest = hashlib.sha256()
    for path in sorted((dataset / "data").rglob("*.parquet")):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def cpu_model() -> str:
    lines = Path("/proc/cpuinfo").read_text().splitlines()
    return next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), "unknown")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=100, help="optimizer steps per run")
    parser.add_argument("--commit", required=True, help="the commit whose code ran")
    parser.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS),
                        help="the settings to run (the first is the one compared with)")
    parser.add_argument("--tag", default="", help="added to the record's name (determinism_STEPS_TAG.json)")
    parser.add_argument("--reference", type=Path, help="a record from another machine to compare sha256s with")
    args = parser.parse_args()
    reference = json.loads(args.reference.read_text())["runs"] if args.reference else {}
    name_tail = f"{args.steps}_{args.tag}" if args.tag else f"{args.steps}"
    if not (DATASET / "meta" / "info.json").exists():
        raise SystemExit(f"no {DATASET}: run the collect of bc_levers/README's Commands first")
    runs = {}
    for name in args.settings:
        extra, out = SETTINGS[name], RUN / f"{name}_{name_tail}"
        env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1", **extra}
        start = time.time()
        child = CHILD.format(dataset=DATASET, out=out, steps=args.steps)
        subprocess.run([sys.executable, "-c", child], env=env, check=True)
        digest = hashlib.sha256((out / "model.safetensors").read_bytes()).hexdigest()
        runs[name] = {"environment": extra, "seconds": round(time.time() - start, 1), "sha256": digest}
        if reference:  # the other machine's settings that gave these very weights
            runs[name]["matches_reference"] = [ref for ref, run in reference.items() if run["sha256"] == digest]
        print(name, runs[name], flush=True)
    first = weights(RUN / f"{args.settings[0]}_{name_tail}")
    for name in args.settings:
        runs[name][f"vs_{args.settings[0]}"] = compared(weights(RUN / f"{name}_{name_tail}"), first)
        print(name, runs[name][f"vs_{args.settings[0]}"])
    report = {"steps": args.steps, "cpu": cpu_model(), "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
              "torch": torch.__version__, "dataset_sha256": dataset_fingerprint(DATASET),
              "runs": runs, "reference": str(args.reference) if args.reference else None,
              "command": f"results/SquareAssembly-v0/bc_levers/determinism.py --steps {args.steps} --settings "
                         + " ".join(args.settings) + (f" --tag {args.tag}" if args.tag else "")
                         + (f" --reference {args.reference}" if args.reference else ""),
              "commit": args.commit, "machine": {"cpu_cores": 2, "gpu": None}}
    (OUT / f"determinism_{name_tail}.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
