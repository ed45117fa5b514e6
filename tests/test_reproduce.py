"""`pacact reproduce`: every experiment end to end at the tiny budget, resumption, and the paper budget's settings."""

import json
import re
import shutil
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch

from pacact_sb3.cli import main
from pacact_sb3.diffusion import diffusion_available
from pacact_sb3.reproduce import EXPERIMENTS, get_budget, reproduce
from pacact_sb3.reproduce.budgets import CONTOUR, TINY
from pacact_sb3.reproduce.experiments import ABLATION_VARIANTS, demo_config, n_action_steps, zoo_run
from pacact_sb3.reproduce.plots import moving_average
from pacact_sb3.reproduce.trajectory import uniform_by_arc_length
from pacact_sb3.stage_clock import INTERRUPTED, StageClock

torch.set_num_threads(1)
ROOT = Path(__file__).parents[1]
PROVENANCE = {"command", "commit", "machine", "date", "budget", "budget_settings", "stage_seconds", "wall_seconds",
              "stage_commits"}
STAGE_STARTED = re.compile(r"^\[\w+\] .* \.\.\.$", re.M)  # "[stage tag] name ..." : a stage that ran


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, offline):
    root = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "all", "--budget", "tiny", "--out", str(root / "run"),
                 "--results", str(root / "results")]) == 0
    return root


def _result(root, experiment: str) -> dict:
    data = json.loads((root / "results" / experiment / f"{experiment}.json").read_text())
    assert PROVENANCE <= set(data) and data["budget"] == "tiny" and data["experiment"] == experiment
    assert data["commit"] and data["machine"]["cpu_cores"] >= 1 and data["wall_seconds"] > 0
    assert data["stage_commits"].keys() == data["stage_seconds"].keys()  # every stage, the commit it finished at
    assert set(data["stage_commits"].values()) == {data["commit"]}
    return data


def test_every_experiment_writes_its_report(tiny_run):
    assert sorted(p.name for p in (tiny_run / "results").iterdir()) == sorted(EXPERIMENTS)
    for experiment in EXPERIMENTS:
        _result(tiny_run, experiment)
    for md in (tiny_run / "results").rglob("*.md"):
        assert md.read_text().startswith("#")
    assert not list((tiny_run / "results").rglob("*.safetensors"))  # no checkpoints among the results


def test_success_table_has_every_method(tiny_run):
    data = _result(tiny_run, "success")
    row = data["tasks"][CONTOUR]
    assert row["episodes"] == TINY.eval_episodes * len(TINY.eval_seeds)
    assert 0 <= row["ACT (BC)"] <= 1 and set(row["PAC-ACT"]) == {"mean", "std", "per_seed"}
    assert set(row["PAC-ACT"]["per_seed"]) == {str(s) for s in TINY.train_seeds}
    assert (row["Diffusion Policy"] is None) == (not diffusion_available())
    text = (tiny_run / "results" / "success" / "success.md").read_text()
    assert "Diffusion Policy" in text and "π0.5 left out" in text
    assert (tiny_run / "results" / "success" / "success.png").stat().st_size > 0
    demo_report = tiny_run / "results" / "success" / "tasks" / CONTOUR  # the task's demo report, beside the table
    assert json.loads((demo_report / "summary.json").read_text())["bc_success"] == row["ACT (BC)"]
    assert (demo_report / "learning_curve.png").exists() and not (demo_report / "results.json").exists()


def test_before_after_compares_bc_with_the_final_models(tiny_run):
    data = _result(tiny_run, "before_after")
    policies = data["tasks"][CONTOUR]
    assert {"ACT (BC)", "PAC-ACT s0 final"} <= set(policies)
    assert all(p["episodes"] == 2 and "share_episodes_over_60N" in p for p in policies.values())
    folder = tiny_run / "results" / "before_after" / CONTOUR
    assert {"report.md", "force_distribution.png", "force_safe_success.png"} <= {p.name for p in folder.iterdir()}


def test_latency_rows(tiny_run):
    rows = _result(tiny_run, "latency")["rows"]
    assert {"ACT (LeRobot, + processors)", "PAC-ACT actor", "PAC-ACT actor + critic loaded"} <= set(rows)
    assert ("Diffusion Policy (LeRobot)" in rows) == diffusion_available()
    for row in rows.values():
        assert row["decisions"] == TINY.latency_decisions and row["latency_p99_ms"] >= row["latency_mean_ms"] > 0
        assert row["peak_rss_mb"] > 0 and row["parameters"] > 0
    assert rows["PAC-ACT actor + critic loaded"]["parameters"] > rows["PAC-ACT actor"]["parameters"]


def test_data_scaling_points(tiny_run):
    data = _result(tiny_run, "data_scaling")
    by_n = data["success"][CONTOUR]
    assert sorted(map(int, by_n)) == list(TINY.scaling_demonstrations)
    assert all(set(p["per_seed"]) == {str(s) for s in TINY.scaling_seeds} for p in by_n.values())
    assert data["episodes"] == 2 and (tiny_run / "results" / "data_scaling" / "data_scaling.png").exists()
    assert json.loads((tiny_run / "run" / "data_scaling" / CONTOUR / "n2" / "dataset" / "meta" / "info.json")
                      .read_text())["total_episodes"] == 2


def test_ablations_variants_and_parameter_counts(tiny_run):
    data = _result(tiny_run, "ablations")
    variants = data["variants"]
    assert list(variants) == list(ABLATION_VARIANTS)
    for v in variants.values():
        assert set(v["final_window"]) == {str(s) for s in TINY.ablation_seeds}
        assert all(len(h) == 3 for h in v["validation"].values())  # steps 0, 8, 16
        assert 0 < v["completion_steps_mean"] <= TINY.eval_max_steps
    params = {name: v["parameters"] for name, v in variants.items()}
    ours = params["encoder-value critic (ours)"]
    assert params["flat-decoder critic"]["critic"] > ours["critic"]  # keeps the decoder
    assert params["CVAE-retained actor"]["actor"] > ours["actor"]  # keeps the CVAE encoder
    assert (tiny_run / "results" / "ablations" / "ablations.png").exists()


def test_sparse_reward_variants(tiny_run):
    data = _result(tiny_run, "sparse_reward")
    assert data["reward_mode"] == "sparse"
    assert [v["beta1"] for v in data["variants"].values()] == [3.0, 0.0]
    run_dir = tiny_run / "run" / "sparse_reward" / "runs" / "beta1_0" / "pac_ppo" / f"{CONTOUR}_s0"
    assert "reward_mode: sparse" in (run_dir / "config.yml").read_text()
    for v in data["variants"].values():
        assert len(v["trajectory"]["xy"]) == 100 and v["trajectory"]["steps"] <= TINY.eval_max_steps
        assert set(v) >= {"rollout_success", "cumulative_success", "final_window_mean", "validation"}
    assert (tiny_run / "results" / "sparse_reward" / "sparse_reward.png").exists()


def test_rerun_skips_every_finished_stage(tiny_run, capsys):
    capsys.readouterr()
    reproduce("all", "tiny", tiny_run / "run", progress=False)
    out = capsys.readouterr().out
    assert not STAGE_STARTED.findall(out), STAGE_STARTED.findall(out)
    assert out.count("already done, skipped") >= 20


def test_stage_clock_counts_the_interrupted_attempts_of_a_stage(tmp_path):
    path = tmp_path / "timings.json"
    clock = StageClock(path, interval=0.05)

    def killed_later() -> None:  # the running stage's time is on disk before it ends
        time.sleep(0.3)
        assert json.loads(path.read_text())[f"collect {INTERRUPTED}"] >= 0.1
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        clock.run("collect", killed_later)
    first = json.loads(path.read_text())[f"collect {INTERRUPTED}"]
    assert first >= 0.3
    resumed = StageClock(path, interval=0.05)  # a new process picks the run up
    seconds = resumed.run("collect", lambda: time.sleep(0.1))
    assert seconds >= first + 0.1
    assert json.loads(path.read_text()) == {"collect": seconds}  # the interrupted entry is folded in
    commits = json.loads((tmp_path / "timings_commits.json").read_text())
    assert list(commits) == ["collect"] and len(commits["collect"]) == 40  # only the finished attempt's commit


def test_stage_clocks_of_two_runs_keep_each_others_stages(tmp_path):
    """Two runs timing other stages into one file (``reproduce --env`` lanes of one folder) lose none of them."""
    path = tmp_path / "timings.json"
    lane_a, lane_b = StageClock(path), StageClock(path)  # both opened before either wrote
    lane_a.run("pretrain Contour", lambda: None)
    lane_b.run("pretrain Square", lambda: None)
    assert set(json.loads(path.read_text())) == {"pretrain Contour", "pretrain Square"}
    assert set(json.loads((tmp_path / "timings_commits.json").read_text())) == {"pretrain Contour", "pretrain Square"}


def test_scaling_seeds_option_adds_a_seed_and_keeps_the_finished_one(tiny_run, tmp_path, capsys):
    capsys.readouterr()
    assert main(["reproduce", "data_scaling", "--budget", "tiny", "--out", str(tiny_run / "run"),
                 "--scaling-seeds", "0", "1", "--results", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "pretrain MetalTouch-Contour-v0 n1 s0: already done" in out  # seed 0's stages are reused
    data = json.loads((tmp_path / "data_scaling" / "data_scaling.json").read_text())
    assert data["budget_settings"]["scaling_seeds"] == [0, 1]
    assert all(set(p["per_seed"]) == {"0", "1"} for p in data["success"][CONTOUR].values())


def test_paper_budget_is_the_papers_scale():
    paper = get_budget("paper")
    config = demo_config(paper, CONTOUR)  # what `pacact reproduce success --budget paper` runs
    preset = paper.preset(CONTOUR)
    assert (config.demonstrations, preset.steps, preset.images) == (800, 200_000, True)
    assert preset.policy_value("use_vae")  # the paper's CVAE
    assert config.pacact_seeds == config.eval_seeds == (22, 32, 42) and config.eval_episodes == 50
    run = zoo_run(paper, CONTOUR)
    chunk = n_action_steps(run.wrapper_specs)
    assert run.n_envs == 16 and run.n_timesteps * chunk == 320_000
    assert run.env_kwargs["cameras"] == ["front", "wrist"] and run.env_kwargs["image_size"] == 512
    assert paper.ablation_timesteps * chunk == 154_000 and paper.final_window == 20 and paper.smoothing == 10
    assert paper.scaling_demonstrations == (50, 100, 200, 400, 800) and paper.latency_image_size == 512
    for name in ("cpu", "tiny"):
        get_budget(name)
    cpu = get_budget("cpu")
    square = demo_config(cpu, "SquareAssembly-v0")  # a per-task validation schedule reaches the demo
    assert (square.validation_freq, square.validation_episodes) == cpu.task_validation["SquareAssembly-v0"]
    assert demo_config(cpu, CONTOUR).validation_freq == cpu.validation_freq
    with pytest.raises(ValueError, match="must be >= 1"):
        replace(cpu, task_validation={CONTOUR: (0, 30)}).validate()
    with pytest.raises(ValueError, match="unknown budget"):
        get_budget("gpu")
    with pytest.raises(ValueError, match="unknown experiment"):
        reproduce("tables", "tiny", "unused")


def test_uniform_by_arc_length_and_moving_average():
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]])  # length 4
    resampled = uniform_by_arc_length(points, 5)
    assert np.allclose(resampled, [[0, 0], [1, 0], [1, 1], [1, 2], [1, 3]])
    assert np.allclose(moving_average(np.array([1.0, 3.0, 5.0, 7.0]), 2), [1, 2, 4, 6])


@pytest.mark.skipif(diffusion_available(), reason="diffusers is installed")
def test_diffusion_without_the_extra_says_what_to_install(tmp_path):
    from pacact_sb3.diffusion import pretrain_diffusion

    with pytest.raises(ImportError, match=r"lerobot\[diffusion\]"):
        pretrain_diffusion(tmp_path / "dataset", tmp_path / "dp", preset="tiny")


@pytest.mark.skipif(not diffusion_available(), reason="LeRobot's diffusion extra (diffusers) is not installed")
def test_diffusion_policy_trains_and_evaluates_like_act(tiny_run, tmp_path):
    from pacact_sb3.diffusion import pretrain_diffusion
    from pacact_sb3.evaluation.rollout import evaluate
    from pacact_sb3.evaluation.runners import LeRobotDiffusionRunner, load_runner

    dataset = tiny_run / "run" / "tasks" / CONTOUR / "dataset"
    checkpoint = pretrain_diffusion(dataset, tmp_path / "dp", preset="tiny", progress=False)
    runner = load_runner(checkpoint)
    assert isinstance(runner, LeRobotDiffusionRunner)
    actions, act = [], runner.act

    def recording_act(observation):
        action, decided = act(observation)
        actions.append(action)
        return action, decided

    runner.act = recording_act
    result = evaluate(runner, CONTOUR, seeds=[42], episodes=1, max_steps=20, progress=False)
    assert len(result.episodes) == 1 and result.summary()["decisions"] >= 1
    first, actions[:] = list(actions), []
    torch.manual_seed(0)
    caller_stream = torch.random.get_rng_state()
    evaluate(runner, CONTOUR, seeds=[42], episodes=1, max_steps=20, progress=False)
    np.testing.assert_array_equal(actions, first)  # the denoising noise is the episode's: a rerun repeats it
    assert torch.equal(torch.random.get_rng_state(), caller_stream)  # a training run's noise is left alone


@pytest.mark.skipif(not diffusion_available(), reason="LeRobot's diffusion extra (diffusers) is not installed")
def test_success_table_from_separate_results(tiny_run, tmp_path):
    """benchmarks/paper/success_from_results.py: the demo's summary and a `pacact eval` of Diffusion Policy on the
    budget's test episodes give reproduce's success table; an evaluation on other episodes is refused."""
    results = tmp_path / "results" / CONTOUR
    results.mkdir(parents=True)
    shutil.copy(tiny_run / "run" / "tasks" / CONTOUR / "report" / "summary.json", results / "summary.json")
    dp = tiny_run / "run" / "tasks" / CONTOUR / "diffusion"
    for name, seed in (("test", TINY.eval_seeds[0]), ("other", 7)):
        assert main(["eval", "--env", CONTOUR, "--policy", str(dp), "--episodes", str(TINY.eval_episodes),
                     "--seeds", str(seed), "--max-steps", "40", "--out", str(tmp_path / name)]) == 0

    def script(evaluation: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "benchmarks/paper/success_from_results.py", "--budget", "tiny",
                               "--results", str(tmp_path / "results"), "--out", str(tmp_path / "report"),
                               "--diffusion", f"{CONTOUR}={tmp_path / evaluation / 'results.json'}"],
                              capture_output=True, text=True, cwd=ROOT)

    assert script("test").returncode == 0
    row = json.loads((tmp_path / "report" / "success.json").read_text())["tasks"][CONTOUR]
    evaluated = json.loads((tmp_path / "test" / "results.json").read_text())
    assert row["Diffusion Policy"] == next(iter(evaluated.values()))["success_rate"]
    assert (tmp_path / "report" / "success.png").exists()
    refused = script("other")
    assert refused.returncode != 0 and "not the budget's" in refused.stderr
