"""Collect the BC-gap runs (runs/bcgap/<name>/{job.json,eval/results.json}) into results/diagnosis/bc_gap.json.

usage: summarise.py RUNS_DIR OUT_JSON
"""
import collections
import json
import subprocess
import sys
from pathlib import Path

runs, out = Path(sys.argv[1]), Path(sys.argv[2])
commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                        cwd=Path(__file__).parent).stdout.strip()
rows = []
for job_file in sorted(runs.glob("*/job.json")):
    job = json.loads(job_file.read_text())
    res = json.loads((job_file.parent / "eval" / "results.json").read_text())
    res = next(iter(res.values()))
    per_seed = collections.defaultdict(list)
    for ep in res["per_episode"]:
        per_seed[ep["seed"] // 10000].append(ep["success"])
    train_log = job_file.parent / "train.log"
    loss = None
    if job["kind"] == "lerobot":  # LeRobot's last "loss:" log line
        lines = [ln for ln in train_log.read_text().replace("\r", "\n").splitlines() if " loss:" in ln]
        loss = float(lines[-1].split(" loss:")[1].split()[0]) if lines else None
    else:
        info = json.loads((Path(job["ckpt"]) / "pretrain_info.json").read_text())
        loss = info["final_loss"]
    rows.append({
        **job,
        "success_rate": res["success_rate"],
        "success_per_eval_seed": {str(k): sum(v) / len(v) for k, v in sorted(per_seed.items())},
        "force_safe_success_rate": res["force_safe_success_rate"],
        "completion_steps": res["completion_steps"],
        "regions_touched": res["regions_touched"],
        "median_peak_force": res["median_peak_force"],
        "final_train_loss": loss,
    })
commands = {
    "runs": "results/diagnosis/bc_gap/queue.sh results/diagnosis/bc_gap/jobs1.txt",
    "pacact": "pretrain_variant.py /work/main/runs/bc/Contour/dataset runs/bcgap/<name>/ckpt SEED [field=value]"
              " (= pacact pretrain --preset cpu with one PretrainPreset field changed)",
    "lerobot": "lerobot-train with the flags of /work/main/runs/byo/train_lerobot.sh (dataset /work/main/runs/byo/"
               "dataset, --seed=SEED) plus ARGS",
    "eval": "pacact eval --env MetalTouch-Contour-v0 --policy CKPT --episodes 50 --seeds 22 32 42",
    "env": "OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1, 2 cores shared with 4-5 other jobs",
}
note = ("the runs used the pretrain.py of 81045c1; the training loop is unchanged since (9b18c66 only adds "
        "PretrainPreset.lerobot_train_flags)")
out.write_text(json.dumps({"commit": commit, "note": note, "commands": commands, "runs": rows}, indent=1) + "\n")
for r in rows:
    print(f"{r['name']:12s} {r['kind']:8s} seed {r['seed']} {r['args']:28s} success {100 * r['success_rate']:5.1f}% "
          f"safe {100 * r['force_safe_success_rate']:5.1f}% steps {r['completion_steps']:6.1f} "
          f"loss {r['final_train_loss']:.3f} "
          f"train {r['train_s']}s")
