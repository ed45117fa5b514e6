"""`pacact demo` end to end and the pretrain / eval / train subcommands, all at tiny scale."""

import json
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from lerobot.policies.act.modeling_act import ACTPolicy
from tiny_act import STATE_ONLY, make_tiny_checkpoint, tiny_zoo_yaml

from pacact_sb3.cli import main
from pacact_sb3.demo import DemoConfig, final_window, run_demo
from pacact_sb3.pretrain import get_preset

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("demo")
    zoo = root / "tiny_zoo.yml"
    zoo.write_text(tiny_zoo_yaml(n_action_steps=8, n_steps=8, policy_kwargs="dict(log_std_init=-5.5)"))
    config = DemoConfig(demonstrations=2, pretrain_preset=replace(get_preset("tiny"), images=False),
                        eval_episodes=2, eval_seeds=(42,), pacact_seeds=(0, 1),
                        validation_freq=8, validation_episodes=1)
    report = run_demo(root / "run", config, zoo_config=zoo, progress=False, results_dir=root / "results")
    return root, report, config, zoo


def test_demo_reports_every_seeds_final_model(demo_run):
    root, report, _, _ = demo_run
    run = root / "run"
    text = report.read_text()
    assert "ACT (BC)" in text and "PAC-ACT s0 final" in text and "PAC-ACT s1 final" in text
    assert "Success (4 regions)" in text and "Ratio of episodes with force > 60N" in text
    assert "**Final models**" in text and "best validated checkpoint" in text
    assert "the BC 5, as LeRobot runs its checkpoint; PAC-ACT 8," in text  # tiny preset's c0, the zoo section's c
    summary = json.loads((report.parent / "summary.json").read_text())
    assert summary["episodes"] == 2 and set(summary["final_success"]) == {"0", "1"}
    for seed in ("0", "1"):
        final = json.loads((run / f"eval_final_s{seed}.json").read_text())
        assert summary["final_success"][seed] == np.mean([e["success"] for e in final["episodes"]])
        assert len(summary["validation"][seed]) == 3  # steps 0, 8, 16
    assert summary["commit"] and summary["machine"]["cpu_cores"] >= 1 and summary["env_id"] == ENV_ID
    results = json.loads((report.parent / "results.json").read_text())
    assert set(results) == {"ACT (BC)", "PAC-ACT s0 final", "PAC-ACT s1 final"}
    # Same deterministic episodes for every policy.
    seeds = [[e["seed"] for e in r["per_episode"]] for r in results.values()]
    assert all(s == seeds[0] for s in seeds)
    assert (report.parent / "learning_curve.png").stat().st_size > 1000
    assert (report.parent / "force_distribution.png").stat().st_size > 1000
    assert ACTPolicy.from_pretrained(run / "act_pacact_s1").config.n_action_steps == 8
    copied = root / "results" / ENV_ID
    assert {p.name for p in copied.iterdir()} >= {"report.md", "summary.json", "learning_curve.png"}


def test_demo_resumes_by_skipping_finished_stages(demo_run, capsys):
    root, report, config, zoo = demo_run
    before = (root / "run" / "eval_bc.json").stat().st_mtime
    run_demo(root / "run", config, zoo_config=zoo, progress=False)
    out = capsys.readouterr().out
    assert out.count("already done, skipped") == 6
    assert (root / "run" / "eval_bc.json").stat().st_mtime == before

    # An interrupted evaluation stage re-evaluates only the models whose results are missing.
    kept = (root / "run" / "eval_final_s0.json").stat().st_mtime
    (root / "run" / "eval_best_s1.json").unlink()
    run_demo(root / "run", config, zoo_config=zoo, progress=False)
    assert "[demo] evaluate PAC-ACT ..." in capsys.readouterr().out
    assert json.loads((root / "run" / "eval_best_s1.json").read_text())["policy"] == "PAC-ACT s1 best"
    assert (root / "run" / "eval_final_s0.json").stat().st_mtime == kept


def test_demo_until_stops_after_a_stage_and_resumes_from_it(tmp_path, capsys):
    """--until pretrain leaves the dataset and the BC (what an experiment script starts from) and nothing after; the
    same call without it goes on from there."""
    zoo = tmp_path / "tiny_zoo.yml"
    zoo.write_text(tiny_zoo_yaml(n_action_steps=8, n_steps=8, policy_kwargs="dict(log_std_init=-5.5)"))
    config = DemoConfig(demonstrations=1, pretrain_preset=replace(get_preset("tiny"), images=False),
                        eval_episodes=1, eval_seeds=(42,), pacact_seeds=(0,), validation_freq=8,
                        validation_episodes=1)
    run = tmp_path / "run"
    assert run_demo(run, config, zoo_config=zoo, progress=False, until="pretrain") is None
    assert (run / "act" / "model.safetensors").exists() and not (run / "eval_bc.json").exists()
    assert not (run / "logs").exists() and "stopped after 'pretrain'" in capsys.readouterr().out
    assert run_demo(run, config, zoo_config=zoo, progress=False, until="evaluate-bc") is None
    out = capsys.readouterr().out
    assert out.count("already done, skipped") == 2 and (run / "eval_bc.json").exists()
    with pytest.raises(ValueError, match="unknown demo stage 'pretrian'"):
        run_demo(run, config, zoo_config=zoo, progress=False, until="pretrian")
    with pytest.raises(SystemExit):
        main(["demo", "--until", "pretrian"])
    assert "invalid choice: 'pretrian'" in capsys.readouterr().err


def test_pretrain_eval_train_subcommands(demo_run, tmp_path):
    root, _, _, zoo = demo_run
    run = root / "run"
    act = tmp_path / "act"
    assert main(["pretrain", "--dataset", str(run / "dataset"), "--preset", "tiny", "--out", str(act),
                 "--steps", "2"]) == 0
    assert (act / "model.safetensors").exists()
    with pytest.raises(FileExistsError):  # never overwrites a checkpoint unless asked
        main(["--debug", "pretrain", "--dataset", str(run / "dataset"), "--preset", "tiny", "--out", str(act)])

    final = run / "logs" / "pac_ppo" / f"{ENV_ID}_s0" / "final_model.zip"
    out = tmp_path / "eval"
    assert main(["eval", "--env", ENV_ID, "--compare", str(run / "act"), str(final), "--episodes", "1",
                 "--seeds", "7", "--max-steps", "24", "--out", str(out)]) == 0
    assert len(json.loads((out / "results.json").read_text())) == 2
    assert "Median peak force" in (out / "report.md").read_text()

    assert main(["train", "--env", ENV_ID, "-conf", str(zoo), "--pretrained", str(run / "act"),
                 "-f", str(tmp_path / "logs"), "--eval-freq", "0", "--no-progress"]) == 0
    assert (tmp_path / "logs" / "pac_ppo" / f"{ENV_ID}_s0" / "final_model.zip").exists()


def test_eval_rejects_a_policy_that_does_not_exist(tmp_path):
    with pytest.raises(FileNotFoundError, match="no policy"):
        main(["--debug", "eval", "--env", ENV_ID, "--policy", str(tmp_path / "missing"), "--episodes", "1"])


def test_eval_refuses_a_checkpoint_that_does_not_fit_the_env(tmp_path):
    wide = make_tiny_checkpoint(tmp_path / "wide", **STATE_ONLY, action_dim=7)
    with pytest.raises(ValueError, match=r"'action': the policy expects shape \(7,\), the env gives \(6,\)"):
        main(["--debug", "eval", "--env", ENV_ID, "--policy", str(wide), "--episodes", "1", "--out",
              str(tmp_path / "e")])


def test_eval_writes_videos(demo_run, tmp_path):
    root, _, _, _ = demo_run
    out = tmp_path / "eval"
    assert main(["eval", "--env", ENV_ID, "--policy", str(root / "run" / "act"), "--episodes", "1", "--seeds", "3",
                 "--max-steps", "12", "--videos", "1", "--out", str(out)]) == 0
    videos = list(out.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
    import av

    with av.open(str(videos[0])) as container:
        assert sum(1 for _ in container.decode(video=0)) == 12  # one frame per control step


def test_final_window_is_the_mean_of_the_last_fifth_of_trained_evaluations():
    successes = [0.6, 0.7, 0.8, 0.8, 0.9, 0.9, 0.9, 0.9, 0.9, 1.0, 0.8]
    history = np.array([[1000 * i, success, 0.0] for i, success in enumerate(successes)])
    assert final_window(history) == pytest.approx((1.0 + 0.8) / 2)  # 10 trained evaluations -> the last 2
    assert final_window(history[:2]) == pytest.approx(0.7)  # at least one


def test_demo_quick_halves_the_contour_budget_and_refuses_timesteps_beside_it(capsys):
    from pacact_sb3.cli import QUICK_TIMESTEPS, build_parser, demo_config

    full = demo_config(build_parser().parse_args(["demo"]))
    quick = demo_config(build_parser().parse_args(["demo", "--quick"]))
    assert full.pacact_timesteps is None  # the zoo section's n_timesteps
    assert quick.pacact_timesteps == QUICK_TIMESTEPS and quick.validation_freq == 2 * full.validation_freq
    assert main(["demo", "--quick", "--timesteps", "500", "--out", "unused"]) == 2
    assert "--quick or --timesteps" in capsys.readouterr().err


PARENT_THAT_DIES = """
import os, signal, sys, time
from pacact_sb3.demo import spawn_pool
pool = spawn_pool(2)
futures = [pool.submit(time.sleep, 120) for _ in range(2)]
time.sleep(2)  # the workers are up and sleeping
print(" ".join(str(pid) for pid in pool._processes), flush=True)
os.kill(os.getpid(), signal.SIGKILL)
"""


def _running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process states from /proc")
def test_seed_workers_end_when_the_demo_process_is_killed():
    done = subprocess.run([sys.executable, "-c", PARENT_THAT_DIES], capture_output=True, text=True, timeout=120)
    workers = [int(pid) for pid in done.stdout.split()]
    assert done.returncode == -signal.SIGKILL and len(workers) == 2, done.stderr
    deadline = time.monotonic() + 30
    while any(map(_running, workers)) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not any(map(_running, workers)), "a worker outlived the killed parent"
