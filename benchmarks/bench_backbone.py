"""How fast can this CPU run ACT's ResNet-18 trunk on two frames, exactly? The floor of the deployed actor.

The ResNet-18 trunk (to ``layer4``, as ACT uses it) on a batch of two ``--size`` frames, one thread, run by each
float32 engine at hand, interleaved, against the arithmetic it does (torch's ``FlopCounterMode``) and this CPU's
float32 matrix-multiply rate on the same thread; bfloat16 autocast (not exact) beside them for scale::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_backbone.py --size 512 --repeats 10

OpenVINO is not a dependency; its rows appear when ``import openvino`` works (e.g. ``pip install --target DIR
openvino`` and ``PYTHONPATH=DIR``), with its precision pinned to f32 (its CPU default on AMX machines is bf16).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import onnxruntime as ort
import torch
import torchvision
from torch.utils.flop_counter import FlopCounterMode


def matmul_gflops(n: int = 2048, repeats: int = 5) -> float:
    """Best float32 GFLOP/s of an n x n matrix product on the current threads."""
    a, b = torch.randn(n, n), torch.randn(n, n)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - start)
    return 2 * n**3 / best / 1e9


def engines(trunk: torch.nn.Module, x: torch.Tensor, onnx_path: Path) -> dict:
    """One callable per engine, each returning the trunk's features as a numpy array."""
    channels_last = trunk.to(memory_format=torch.channels_last)
    x_cl = x.contiguous(memory_format=torch.channels_last)
    options = ort.SessionOptions()
    options.intra_op_num_threads, options.inter_op_num_threads = 1, 1
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    session = ort.InferenceSession(str(onnx_path), options, providers=["CPUExecutionProvider"])
    feed = {session.get_inputs()[0].name: x.numpy()}

    def bf16():
        with torch.autocast("cpu", dtype=torch.bfloat16):
            return channels_last(x_cl).float().numpy()

    fns = {
        "PyTorch, NCHW (LeRobot's layout)": lambda: trunk(x).numpy(),
        "PyTorch, channels-last": lambda: channels_last(x_cl).numpy(),
        "ONNX Runtime (pacact export)": lambda: session.run(None, feed)[0],
    }
    try:
        import openvino as ov
    except ImportError:
        pass
    else:
        compiled = ov.Core().compile_model(str(onnx_path), "CPU", {"INFERENCE_NUM_THREADS": 1,
                                                                   "INFERENCE_PRECISION_HINT": "f32"})
        fns[f"OpenVINO {ov.__version__.split('-')[0]}, f32"] = lambda: compiled(feed)[0]
    fns["PyTorch, channels-last, bf16 autocast (not exact)"] = bf16
    return fns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)

    resnet = torchvision.models.resnet18()
    trunk = torch.nn.Sequential(*list(resnet.children())[:-2]).eval()  # ACT's backbone: up to layer4
    x = torch.randn(2, 3, args.size, args.size)
    with torch.inference_mode(), FlopCounterMode(display=False) as counter:
        reference = trunk(x).numpy()
    gflop = counter.get_total_flops() / 1e9
    with tempfile.TemporaryDirectory() as tmp:
        onnx_path = Path(tmp) / "trunk.onnx"
        torch.onnx.export(trunk, (x,), onnx_path, opset_version=17, dynamo=False)
        with torch.inference_mode():
            fns = engines(trunk, x, onnx_path)
            errors = {name: float(np.abs(fn() - reference).max()) for name, fn in fns.items()}
            seconds = {name: [] for name in fns}
            for _ in range(args.repeats):
                for name, fn in fns.items():
                    start = time.perf_counter()
                    fn()
                    seconds[name].append(time.perf_counter() - start)
    peak = matmul_gflops()
    print(f"ResNet-18 trunk, 2 x {args.size}² frames: {gflop:.1f} GFLOP; float32 matmul on this thread "
          f"{peak:.0f} GFLOP/s (floor {1000 * gflop / peak:.0f} ms)")
    rows = {}
    for name, values in seconds.items():
        mean, best = 1000 * float(np.mean(values)), 1000 * float(np.min(values))
        rows[name] = {"mean_ms": mean, "min_ms": best, "gflops_at_min": gflop / best * 1000,
                      "max_abs_diff": errors[name]}
        print(f"  {name:<52} {mean:8.1f} ms (min {best:7.1f}, {rows[name]['gflops_at_min']:5.0f} GFLOP/s)  "
              f"max |Δ| {errors[name]:.1e}")
    if args.out:
        from pacact_sb3.evaluation.report import provenance

        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"size": args.size, "gflop": gflop, "matmul_gflops": peak,
                                              "rows": rows, "provenance": provenance()}, indent=2))


if __name__ == "__main__":
    main()
