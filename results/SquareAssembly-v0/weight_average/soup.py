"""Weight average of PAC-ACT models trained from one BC: θ = θ_BC + K · mean_i(θ_i − θ_BC), as a LeRobot checkpoint.

K = 1 is the plain average of the models; K = n (their number) adds every model's update to the BC. Prints how the
models' updates relate in weight space (norms, pairwise cosines); without ``--out``, only that. Session 40, issue
13::

    .venv/bin/python results/SquareAssembly-v0/weight_average/soup.py --bc runs/c4_48k/act \
        --models runs/s39/exec/pacact_s48k22 runs/s39/exec/pacact_s48k32 runs/s39/exec/pacact_s48k42 --scale 1 \
        --out runs/s40/soup/k1
    .venv/bin/python results/SquareAssembly-v0/weight_average/soup.py --bc runs/c4_48k/act \
        --models runs/s39/exec/pacact_s22 runs/s39/exec/pacact_s48k22   # one run at 2.4·10⁴ and 4.8·10⁴ chunks
"""

import argparse
import itertools
import shutil
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file


def norm(tensors: dict[str, torch.Tensor]) -> float:
    return float(torch.sqrt(sum((t.double() ** 2).sum() for t in tensors.values())))


def cosine(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> float:
    return float(sum((a[k].double() * b[k].double()).sum() for k in a)) / (norm(a) * norm(b))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bc", required=True, help="the BC's LeRobot checkpoint the models started from")
    parser.add_argument("--models", nargs="+", required=True, help="the models' exported LeRobot checkpoints")
    parser.add_argument("--scale", type=float, default=1.0, help="K")
    parser.add_argument("--out", help="write θ here (a LeRobot checkpoint folder)")
    args = parser.parse_args()
    bc = load_file(Path(args.bc) / "model.safetensors")
    models = [load_file(Path(m) / "model.safetensors") for m in args.models]
    for path, model in zip(args.models, models, strict=True):
        if model.keys() != bc.keys():
            raise SystemExit(f"{path} is not the BC's architecture (other weights)")
    updates = [{k: m[k].double() - bc[k].double() for k in bc} for m in models]
    mean = {k: sum(u[k] for u in updates) / len(updates) for k in bc}
    print(f"|θ_BC| {norm(bc):.2f}; updates |θ_i − θ_BC| " + ", ".join(f"{norm(u):.4f}" for u in updates)
          + f"; their mean {norm(mean):.4f}")
    print("pairwise cosines of the updates: " + ", ".join(
        f"{i}-{j} {cosine(updates[i], updates[j]):+.3f}" for i, j in itertools.combinations(range(len(updates)), 2)))
    if args.out is None:
        return
    out = Path(args.out)
    tmp = out.with_name(f".{out.name}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(args.models[0], tmp)  # config and processors: the models'
    save_file({k: (bc[k].double() + args.scale * mean[k]).to(bc[k].dtype).contiguous() for k in bc},
              tmp / "model.safetensors")
    tmp.rename(out)
    print(f"K = {args.scale:g}: |θ − θ_BC| {args.scale * norm(mean):.4f} -> {out}")


if __name__ == "__main__":
    main()
