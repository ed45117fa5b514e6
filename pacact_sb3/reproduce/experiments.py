"""The paper's experiments (Experiments section), one function each, built from the project's pipeline pieces.

Each writes its heavy outputs (datasets, checkpoints, runs) under ``<out>/<experiment>/`` (the success and
before/after experiments share ``<out>/tasks/<env>/``, a ``pacact demo`` run folder) and its small results
(markdown, JSON, PNG) under ``<out>/<experiment>/report/``.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)

from ..configs import packaged_config
from ..demo import DemoConfig, recording_options, run_demo, train_seeds, validation_history
from .budgets import CONTOUR, Budget
from .stages import Stages, atomic_dir, write_result

ABLATION_VARIANTS = {  # name -> ACTActorCriticPolicy options; everything else equal
    "encoder-value critic (ours)": {},
    "flat-decoder critic": {"critic": "flat_decoder"},
    "CVAE-retained actor": {"keep_cvae": True},
}
ARC_POINTS = 100  # trajectory points, uniform by arc length


def _success(result: dict) -> float:
    return float(np.mean([e["success"] for e in result["episodes"]]))


def _zoo(budget: Budget) -> Path:
    return packaged_config(budget.zoo_config)


def zoo_run(budget: Budget, env_id: str):
    """The budget zoo file's section of ``env_id`` (rl-zoo3 preprocessed)."""
    from ..pac_ppo import PACPPO
    from ..zoo import build_run

    return build_run(_zoo(budget), env_id, algo_cls=PACPPO)


def _read(path: Path) -> dict:
    return json.loads(path.read_text())


def _evaluate(stages: Stages, name: str, out: Path, runner_factory, env_id: str, budget: Budget,
              progress: bool) -> dict:
    """Test evaluation stage (the budget's seeds and episodes); the full result at ``out``."""
    from ..evaluation.rollout import evaluate

    stages.run(name, out, lambda: out.write_text(json.dumps(evaluate(
        runner_factory(), env_id, seeds=list(budget.eval_seeds), episodes=budget.eval_episodes,
        max_steps=budget.eval_max_steps, progress=progress).to_dict())))
    return _read(out)


def collect(stages: Stages, name: str, root: Path, env_id: str, episodes: int, env_kwargs: dict,
            images: bool, environment_state: bool) -> Path:
    """Scripted-expert demonstrations (``pacact collect``) with the zoo section's observation and rendering."""
    from pacact_envs.recording import record_dataset

    stages.run(name, root, lambda: atomic_dir(root, lambda tmp: record_dataset(
        env_id, episodes, tmp, repo_id=f"local/{root.name}", environment_state=environment_state,
        cameras=None if images else (), **recording_options(env_kwargs))))
    return root


def behaviour_cloning(stages: Stages, folder: Path, env_id: str, preset, budget: Budget, seed: int = 0,
                      dataset: Path | None = None, progress: bool = True) -> Path:
    """collect the budget's demonstrations (unless ``dataset`` is given) -> pretrain ACT; the checkpoint's path."""
    from ..pretrain import get_preset, pretrain

    preset = get_preset(preset)
    if dataset is None:
        episodes = budget.demonstrations or preset.episodes
        dataset = collect(stages, f"collect {env_id}", folder / "dataset", env_id, episodes,
                          zoo_run(budget, env_id).env_kwargs, preset.images, preset.environment_state)
    act = folder / f"act_s{seed}"
    stages.run(f"pretrain {env_id} {folder.name} s{seed}", act, lambda: pretrain(
        dataset, act, preset=preset, steps=budget.pretrain_steps, resume=True, seed=seed, progress=progress))
    return act


def _train_variants(stages: Stages, runs: dict[str, Path], budget: Budget, env_id: str, act: Path,
                    params: dict[str, dict], seeds: tuple[int, ...], timesteps: int | None, validation_freq: int,
                    validation_episodes: int, progress: bool) -> dict[str, dict[int, Path]]:
    """PAC-ACT runs of several variants (zoo overrides ``params[name]``), every seed; their run folders."""
    from ..train import train

    total = int(timesteps or zoo_run(budget, env_id).n_timesteps)
    folders = {}
    for name, log_folder in runs.items():
        run_dirs = {seed: log_folder / "pac_ppo" / f"{env_id}_s{seed}" for seed in seeds}
        kwargs = dict(env_id=env_id, conf=_zoo(budget), pretrained=act, log_folder=log_folder, params=params[name],
                      n_timesteps=total, save_freq=budget.checkpoint_freq, eval_freq=validation_freq,
                      eval_episodes=validation_episodes, eval_max_steps=budget.eval_max_steps)

        def work(run_dirs=run_dirs, kwargs=kwargs) -> None:
            if budget.parallel_seeds and len(run_dirs) > 1:
                train_seeds(run_dirs, kwargs, total, progress)
            else:
                for seed in run_dirs:
                    train(**kwargs, seed=seed, progress_bar=progress, verbose=0)

        stages.run(f"PAC-ACT {name}", [d / "final_model.zip" for d in run_dirs.values()], work)
        folders[name] = run_dirs
    return folders


def _window(history: np.ndarray, n: int, column: int = 1) -> float:
    """Mean validation success (``column`` 2: completion steps) over the last ``n`` evaluations after step 0 (at
    least one)."""
    trained = history[history[:, 0] > 0]
    return float(trained[-n:, column].mean()) if len(trained) else float(history[-1, column])


# ------------------------------------------------------------------------------------------ 1 and 4: per task
def demo_config(budget: Budget, env_id: str) -> DemoConfig:
    """The ``pacact demo`` settings of one task at this budget."""
    validation_freq, validation_episodes = budget.validation(env_id)
    return DemoConfig(env_id=env_id, demonstrations=budget.demonstrations, pretrain_preset=budget.preset(env_id),
                      pretrain_steps=budget.pretrain_steps, pacact_timesteps=budget.pacact_timesteps,
                      pacact_seeds=budget.train_seeds, eval_episodes=budget.eval_episodes,
                      eval_seeds=budget.eval_seeds, validation_freq=validation_freq,
                      validation_episodes=validation_episodes, checkpoint_freq=budget.checkpoint_freq,
                      eval_max_steps=budget.eval_max_steps, parallel=budget.parallel_seeds)


def _task(budget: Budget, out: Path, env_id: str, progress: bool) -> Path:
    """The ``pacact demo`` pipeline of one task at this budget (shared by success and before/after)."""
    folder = out / "tasks" / env_id
    run_demo(folder, demo_config(budget, env_id), zoo_config=_zoo(budget), progress=progress)
    return folder


def _diffusion(stages: Stages, folder: Path, env_id: str, budget: Budget, progress: bool) -> dict | None:
    """Diffusion Policy on the task's dataset, evaluated on the test episodes; None without LeRobot's extra."""
    from ..diffusion import diffusion_available, pretrain_diffusion
    from ..evaluation.runners import LeRobotDiffusionRunner

    if not diffusion_available():
        return None
    checkpoint = folder / "diffusion"
    stages.run(f"pretrain Diffusion Policy {env_id}", checkpoint, lambda: pretrain_diffusion(
        folder / "dataset", checkpoint, preset=budget.diffusion_preset, progress=progress))
    return _evaluate(stages, f"evaluate Diffusion Policy {env_id}", folder / "eval_diffusion.json",
                     lambda: LeRobotDiffusionRunner(checkpoint, name="Diffusion Policy"), env_id, budget, progress)


def success(budget: Budget, out: Path, envs: tuple[str, ...], progress: bool = True) -> Path:
    """Item 1: ACT (BC), Diffusion Policy and PAC-ACT's final models on every task, the same test episodes."""
    stages = Stages(out / "success", "success")
    rows: dict[str, dict] = {}
    demo_seconds, demo_commits = {}, {}  # the tasks' demo stages
    for env_id in envs:
        folder = _task(budget, out, env_id, progress)
        summary = _read(folder / "report" / "summary.json")
        diffusion = _diffusion(stages, folder, env_id, budget, progress)
        rows[env_id] = success_row(summary, None if diffusion is None else _success(diffusion))
        _add_demo_stages(env_id, summary, demo_seconds, demo_commits)
        # the demo's report beside the table (learning curve, tables); its per-episode lists stay in the run folder
        shutil.copytree(folder / "report", out / "success" / "report" / "tasks" / env_id, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("results.json"))
    return write_success(rows, out / "success" / "report", budget, stages, demo_seconds,
                         upstream_commits=demo_commits)


def _add_demo_stages(env_id: str, summary: dict, seconds: dict, commits: dict) -> None:
    """Add a task's demo stage times and commits (from its ``summary.json``) under ``"<env id>: <stage>"``."""
    seconds.update({f"{env_id}: {k}": v for k, v in summary["stage_seconds"].items()})
    commits.update({f"{env_id}: {k}": v for k, v in summary.get("stage_commits", {}).items()})


def success_row(summary: dict, diffusion_success: float | None) -> dict:
    """One task's row of the success table: BC and PAC-ACT's final models from its demo ``summary.json``, and
    Diffusion Policy's test success (None where it did not run)."""
    return {
        "ACT (BC)": summary["bc_success"],
        "Diffusion Policy": diffusion_success,
        "PAC-ACT": {"mean": summary["final_success_mean"], "std": summary["final_success_std"],
                    "per_seed": summary["final_success"]},
        "episodes": summary["episodes"],
    }


def write_success(rows: dict[str, dict], report: Path, budget: Budget, stages: Stages,
                  upstream: dict[str, float] | None = None, note: str = "", *,
                  upstream_commits: dict[str, str | None] | None = None) -> Path:
    """``success.json``, ``success.md`` and ``success.png`` of per-task rows (``"ACT (BC)"``, ``"Diffusion Policy"``:
    a success rate or None; ``"PAC-ACT"``: mean, std and per seed; ``"episodes"``).

    :param upstream: wall times of stages run elsewhere (the tasks' demos); ``upstream_commits`` their commits.
    :param note: a line added under the table (where the rows came from, when not from one run).
    """
    from ..diffusion import MISSING_EXTRA, diffusion_available
    from .plots import plot_success

    missing = None if diffusion_available() else MISSING_EXTRA
    write_result(report / "success.json", {"experiment": "success", "tasks": rows, "diffusion_missing": missing,
                                           "pi05": "left out: needs a ~44 GB GPU", "note": note or None},
                 budget, stages, upstream, upstream_commits)
    plot_success(rows, report / "success.png", f"Success across policies ({budget.name} budget)")

    def cell(value) -> str:
        if value is None:
            return "not run"
        return f"{value['mean']:.1%} ± {value['std']:.1%}" if isinstance(value, dict) else f"{value:.1%}"

    header = "| Method | " + " | ".join(rows) + " |\n|---|" + "---|" * len(rows) + "\n"
    lines = [f"| {method} | " + " | ".join(cell(r[method]) for r in rows.values()) + " |"
             for method in ("ACT (BC)", "Diffusion Policy", "PAC-ACT")]
    episodes = {r["episodes"] for r in rows.values()}
    (report / "success.md").write_text(
        f"# Success across policies (budget {budget.name})\n\n{header}" + "\n".join(lines) +
        f"\n\n{sorted(episodes)} deterministic test episodes per task (seeds {list(budget.eval_seeds)}); PAC-ACT: "
        f"mean ± std of the final models of seeds {list(budget.train_seeds)}; Diffusion Policy: the final model of one "
        "training run per task, a single draw of a figure that can vary widely between runs. π0.5 left out (needs a "
        "~44 GB GPU)."
        + (f" Diffusion Policy: {missing}." if missing else "") + (f"\n\n{note}" if note else "")
        + "\n\n![success](success.png)\n")
    return report


def before_after(budget: Budget, out: Path, envs: tuple[str, ...], progress: bool = True) -> Path:
    """Item 4: per task, BC (and Diffusion Policy if trained) against the final models: completion, force safety,
    the force distribution and force-safe success figures (``pacact eval --compare``'s report)."""
    from ..evaluation.report import write_report
    from ..evaluation.rollout import EvaluationResult

    stages = Stages(out / "before_after", "before_after")
    report = out / "before_after" / "report"
    tables, demo_seconds, demo_commits = {}, {}, {}
    for env_id in envs:
        folder = _task(budget, out, env_id, progress)
        _add_demo_stages(env_id, _read(folder / "report" / "summary.json"), demo_seconds, demo_commits)
        names = ["eval_bc.json", "eval_diffusion.json", *(f"eval_final_s{s}.json" for s in budget.train_seeds)]
        results = [EvaluationResult.from_dict(_read(folder / n)) for n in names if (folder / n).exists()]
        write_report(results, report / env_id, notes=f"Budget {budget.name}: BC and PAC-ACT's final models.")
        (report / env_id / "results.json").unlink()  # per-episode lists: in the run folder, not in the results
        tables[env_id] = {r.policy: r.summary() for r in results}
    write_result(report / "before_after.json", {"experiment": "before_after", "tasks": tables}, budget, stages,
                 demo_seconds, demo_commits)
    return report


# ---------------------------------------------------------------------------------------------- 2: latency
def latency(budget: Budget, out: Path, progress: bool = True) -> Path:
    """Item 2: per-decision latency (mean ± std, P95, P99) and peak memory of ACT, Diffusion Policy, the PAC-ACT
    actor alone and actor + critic loaded, on the same observation, each in a fresh process."""
    from ..diffusion import MISSING_EXTRA, diffusion_available, get_diffusion_preset, pretrain_diffusion
    from ..pretrain import get_preset, pretrain
    from .latency import ROWS, measure_rows

    folder = out / "latency"
    stages = Stages(folder, "latency")
    preset = replace(get_preset(budget.latency_preset), steps=1, batch_size=2, num_workers=0, save_freq=1)
    env_kwargs = {"image_size": budget.latency_image_size}
    dataset = collect(stages, "collect", folder / "dataset", CONTOUR, 2, env_kwargs, preset.images,
                      preset.environment_state)
    # One BC step: the architecture and the processors of a real checkpoint (latency does not depend on weights).
    stages.run("ACT checkpoint", folder / "act", lambda: pretrain(dataset, folder / "act", preset=preset,
                                                                  progress=progress))
    rows = list(ROWS)
    if diffusion_available():
        dp = replace(get_diffusion_preset(budget.latency_diffusion_preset), steps=1, batch_size=2, num_workers=0,
                     save_freq=1, images=preset.images, environment_state=preset.environment_state)
        stages.run("Diffusion Policy checkpoint", folder / "diffusion", lambda: pretrain_diffusion(
            dataset, folder / "diffusion", preset=dp, progress=progress))
    else:
        rows.remove("Diffusion Policy (LeRobot)")
    result_file = folder / "rows.json"
    stages.run("measure", result_file, lambda: result_file.write_text(json.dumps(measure_rows(
        folder, rows, budget.latency_image_size, budget.latency_decisions, budget.latency_fresh_process,
        progress))))
    measured = _read(result_file)
    report = folder / "report"
    write_result(report / "latency.json", {
        "experiment": "latency", "rows": measured, "image_size": budget.latency_image_size,
        "architecture": preset.name, "diffusion_missing": None if diffusion_available() else MISSING_EXTRA},
        budget, stages)
    lines = ["| Method | Mean (ms) | P95 | P99 | Peak RSS (MB) | CUDA peak (MB) | Parameters |",
             "|---|---|---|---|---|---|---|"]
    for name, row in measured.items():
        cuda = "-" if row["peak_cuda_mb"] is None else f"{row['peak_cuda_mb']:.0f}"
        lines.append(f"| {name} | {row['latency_mean_ms']:.1f} ± {row['latency_std_ms']:.1f} | "
                     f"{row['latency_p95_ms']:.1f} | {row['latency_p99_ms']:.1f} | {row['peak_rss_mb']:.0f} | {cuda} | "
                     f"{row['parameters'] / 1e6:.1f}M |")
    (report / "latency.md").write_text(
        f"# Online inference per decision (budget {budget.name}, `{preset.name}` architecture, "
        f"{budget.latency_image_size} px cameras, {budget.latency_decisions} decisions each)\n\n" + "\n".join(lines)
        + "\n" + ("" if diffusion_available() else f"\nDiffusion Policy not measured: {MISSING_EXTRA}.\n"))
    return report


# ----------------------------------------------------------------------------------------- 3: data scaling
def data_scaling(budget: Budget, out: Path, envs: tuple[str, ...], progress: bool = True) -> Path:
    """Item 3: BC success against the number of demonstrations, one curve per task, the pretraining seeds' spread.

    Datasets of every size are recorded from reset seed 0 on, so each is a prefix of the next."""
    from ..evaluation.runners import LeRobotACTRunner
    from .plots import plot_data_scaling

    folder = out / "data_scaling"
    stages = Stages(folder, "data_scaling")
    points: dict[str, dict[int, dict[int, float]]] = {}
    for env_id in envs:
        preset = budget.preset(env_id)
        env_kwargs = zoo_run(budget, env_id).env_kwargs
        points[env_id] = {}
        for n in budget.scaling_demonstrations:
            task = folder / env_id / f"n{n}"
            dataset = collect(stages, f"collect {env_id} n={n}", task / "dataset", env_id, n, env_kwargs,
                              preset.images, preset.environment_state)
            points[env_id][n] = {}
            for seed in budget.scaling_seeds:
                act = behaviour_cloning(stages, task, env_id, preset, budget, seed=seed, dataset=dataset,
                                        progress=progress)
                result = _evaluate(stages, f"evaluate {env_id} n={n} s{seed}", task / f"eval_s{seed}.json",
                                   lambda act=act, n=n: LeRobotACTRunner(act, name=f"ACT n={n}"), env_id, budget,
                                   progress)
                points[env_id][n][seed] = _success(result)
    report = folder / "report"
    summary = {env_id: {n: {"per_seed": s, "mean": float(np.mean(list(s.values()))),
                            "std": float(np.std(list(s.values())))} for n, s in by_n.items()}
               for env_id, by_n in points.items()}
    write_result(report / "data_scaling.json", {"experiment": "data_scaling", "success": summary,
                                                "episodes": budget.eval_episodes * len(budget.eval_seeds)},
                 budget, stages)
    plot_data_scaling(summary, report / "data_scaling.png", budget.name)
    sizes = budget.scaling_demonstrations
    lines = ["| Task | " + " | ".join(str(n) for n in sizes) + " |", "|---|" + "---|" * len(sizes)]
    lines += [f"| {env_id} | " + " | ".join(f"{by_n[n]['mean']:.1%} ± {by_n[n]['std']:.1%}" for n in sizes) + " |"
              for env_id, by_n in summary.items()]
    (report / "data_scaling.md").write_text(
        f"# BC success against demonstrations (budget {budget.name}, pretraining seeds {list(budget.scaling_seeds)}, "
        f"{budget.eval_episodes * len(budget.eval_seeds)} test episodes)\n\n" + "\n".join(lines) + "\n")
    return report


# ------------------------------------------------------------------------------------------- 5: ablations
def parameter_counts(checkpoint: Path, env_id: str, env_kwargs: dict, n_action_steps: int) -> dict[str, dict[str, int]]:
    """Actor and critic parameters of every ablation variant built on an ACT ``checkpoint`` (what PAC-ACT trains;
    the frozen baseline is not counted)."""
    import gymnasium as gym

    from ..policies import ACTActorCriticPolicy
    from ..wrappers import ChunkStepWrapper

    env = ChunkStepWrapper(gym.make(env_id, **env_kwargs), n_action_steps=n_action_steps)
    counts = {}
    for name, options in ABLATION_VARIANTS.items():
        policy = ACTActorCriticPolicy(env.observation_space, env.action_space, lambda _: 1e-6,
                                      pretrained_path=checkpoint, n_action_steps=n_action_steps, **options)
        actor, critic = (sum(p.numel() for p in module.parameters()) for module in (policy.actor, policy.critic))
        counts[name] = {"actor": actor, "critic": critic, "actor_critic": actor + critic}
    env.close()
    return counts


def n_action_steps(wrapper_specs: list[tuple[str, dict]]) -> int:
    """c of a zoo section (its ``wrapper_specs``, or a saved run's ``env_wrapper`` as ``(name, kwargs)`` pairs): its
    ChunkStepWrapper's ``n_action_steps`` (the deprecated ``chunk_size`` of an older YAML is read as the wrapper
    reads it: a DeprecationWarning, then c)."""
    from ..networks import check_n_action_steps, renamed_chunk_size

    kwargs = dict(wrapper_specs)["pacact_sb3.ChunkStepWrapper"]
    return check_n_action_steps(renamed_chunk_size(kwargs.get("n_action_steps"), kwargs.get("chunk_size"),
                                                   "ChunkStepWrapper"))


def ablations(budget: Budget, out: Path, progress: bool = True) -> Path:
    """Item 5: encoder-value critic vs flat-decoder critic vs CVAE-retained actor, all else equal (one BC
    checkpoint with the CVAE), every seed; final-window mean ± std, smoothed curves and parameter counts."""
    from .plots import plot_smoothed_curves

    folder = out / "ablations"
    stages = Stages(folder, "ablations")
    env_id = budget.ablation_task
    act = behaviour_cloning(stages, folder / "bc", env_id, budget.ablation_preset, budget, progress=progress)
    run = zoo_run(budget, env_id)
    policy_kwargs = run.policy_kwargs
    params = {name: {"policy_kwargs": {**policy_kwargs, **options}} for name, options in ABLATION_VARIANTS.items()}
    runs = {name: folder / "runs" / str(i) for i, name in enumerate(ABLATION_VARIANTS)}
    folders = _train_variants(stages, runs, budget, env_id, act, params, budget.ablation_seeds,
                              budget.ablation_timesteps, budget.ablation_validation_freq,
                              budget.ablation_validation_episodes, progress)
    parameters = parameter_counts(act, env_id, run.env_kwargs, n_action_steps(run.wrapper_specs))
    variants = {}
    for name, run_dirs in folders.items():
        histories = {seed: validation_history(d) for seed, d in run_dirs.items()}
        window = {seed: _window(h, budget.final_window) for seed, h in histories.items()}
        # success can sit still while the solved episodes get shorter (results/README.md, ablations/)
        steps = {seed: _window(h, budget.final_window, column=2) for seed, h in histories.items()}
        variants[name] = {"final_window": window, "final_window_mean": float(np.mean(list(window.values()))),
                          "final_window_std": float(np.std(list(window.values()))),
                          "final_window_completion_steps": steps,
                          "completion_steps_mean": float(np.mean(list(steps.values()))),
                          "completion_steps_std": float(np.std(list(steps.values()))),
                          "bc_completion_steps": {seed: float(h[0, 2]) for seed, h in histories.items()},
                          "parameters": parameters[name],
                          "validation": {seed: h[:, :2].tolist() for seed, h in histories.items()}}
    report = folder / "report"
    write_result(report / "ablations.json", {"experiment": "ablations", "env_id": env_id, "variants": variants,
                                             "final_window_evaluations": budget.final_window}, budget, stages)
    plot_smoothed_curves({name: v["validation"] for name, v in variants.items()}, budget.smoothing,
                         report / "ablations.png", f"{env_id}: architecture ablations ({budget.name})")
    lines = ["| Variant | Final-window mean success | Std. dev. | Final-window completion steps | "
             "Parameters (actor + critic) |", "|---|---|---|---|---|"]
    lines += [f"| {name} | {v['final_window_mean']:.1%} | ± {v['final_window_std']:.1%} | "
              f"{v['completion_steps_mean']:.1f} ± {v['completion_steps_std']:.1f} | "
              f"{v['parameters']['actor_critic'] / 1e6:.2f}M ({v['parameters']['actor'] / 1e6:.2f}M + "
              f"{v['parameters']['critic'] / 1e6:.2f}M) |" for name, v in variants.items()]
    (report / "ablations.md").write_text(
        f"# Architecture ablations ({env_id}, budget {budget.name}, seeds {list(budget.ablation_seeds)})\n\n"
        + "\n".join(lines) + f"\n\nFinal window: mean validation success over the last {budget.final_window} "
        f"evaluations ({budget.ablation_validation_episodes} deterministic episodes every "
        f"{budget.ablation_validation_freq} chunk steps), mean ± std over the seeds; completion steps: the "
        f"episode's length, the limit for a failure. Curves: "
        f"{budget.smoothing}-evaluation moving average.\n\n![ablations](ablations.png)\n")
    return report


# -------------------------------------------------------------------------------------- 6: sparse reward
def sparse_reward(budget: Budget, out: Path, progress: bool = True) -> Path:
    """Item 6: Contour with ``reward_mode="sparse"``, β1 = 3.0 vs 0: rollout success curves, cumulative success,
    final-window success and the top-view end-effector trajectory of one validation rollout per variant."""
    from .plots import plot_sparse_reward
    from .trajectory import rollout_success, validation_trajectory

    folder = out / "sparse_reward"
    stages = Stages(folder, "sparse_reward")
    env_id = budget.ablation_task
    act = behaviour_cloning(stages, folder / "bc", env_id, budget.preset(env_id), budget, progress=progress)
    env_kwargs = {**zoo_run(budget, env_id).env_kwargs, "reward_mode": "sparse"}
    names = {f"β1 = {beta:g}": beta for beta in budget.sparse_beta1}
    params = {name: {"beta1": beta, "env_kwargs": env_kwargs} for name, beta in names.items()}
    runs = {name: folder / "runs" / f"beta1_{beta:g}" for name, beta in names.items()}
    folders = _train_variants(stages, runs, budget, env_id, act, params, budget.sparse_seeds,
                              budget.ablation_timesteps, budget.ablation_validation_freq,
                              budget.ablation_validation_episodes, progress)
    variants = {}
    for name, run_dirs in folders.items():
        seed, run_dir = next(iter(run_dirs.items()))
        trajectory = run_dir / "trajectory.json"
        stages.run(f"trajectory {name}", trajectory,
                   lambda run_dir=run_dir, trajectory=trajectory: trajectory.write_text(json.dumps(
                       validation_trajectory(run_dir / "final_model.zip", env_id, ARC_POINTS, budget.eval_max_steps))))
        curves = {s: rollout_success(d) for s, d in run_dirs.items()}
        histories = {s: validation_history(d) for s, d in run_dirs.items()}
        window = {s: _window(h, budget.final_window) for s, h in histories.items()}
        variants[name] = {"beta1": names[name], "rollout_success": curves,
                          "cumulative_success": {s: _cumulative(c) for s, c in curves.items()},
                          "final_window": window, "final_window_mean": float(np.mean(list(window.values()))),
                          "validation": {s: h[:, :2].tolist() for s, h in histories.items()},
                          "trajectory": {"seed": seed, **_read(trajectory)}}
    report = folder / "report"
    write_result(report / "sparse_reward.json", {"experiment": "sparse_reward", "env_id": env_id,
                                                 "reward_mode": "sparse", "variants": variants}, budget, stages)
    plot_sparse_reward(variants, report / "sparse_reward.png", f"{env_id}, sparse reward ({budget.name})")
    lines = ["| Variant | Final-window validation success | Last rollout success | Validation trajectory |",
             "|---|---|---|---|"]
    for name, v in variants.items():
        last = [c[-1][1] for c in v["rollout_success"].values() if c]
        lines.append(f"| {name} | {v['final_window_mean']:.1%} | {f'{np.mean(last):.1%}' if last else '-'} | "
                     f"{'success' if v['trajectory']['success'] else 'failure'}, {v['trajectory']['steps']} steps |")
    (report / "sparse_reward.md").write_text(
        f"# Sparse-reward ablation ({env_id}, reward_mode='sparse', budget {budget.name}, seeds "
        f"{list(budget.sparse_seeds)})\n\n" + "\n".join(lines) + "\n\n![sparse reward](sparse_reward.png)\n")
    return report


def _cumulative(curve: list[list[float]]) -> list[list[float]]:
    """Running mean of a rollout-success curve: the success over the run so far."""
    if not curve:
        return []
    steps, values = np.asarray(curve).T
    return np.stack([steps, np.cumsum(values) / np.arange(1, len(values) + 1)], 1).tolist()
