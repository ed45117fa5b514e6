"""`pacact demo`: the whole pipeline on one Metal Touch task at CPU scale, reporting PAC-ACT's *final* models.

collect demonstrations -> pretrain ACT (cpu preset) -> evaluate BC -> post-train with PAC-ACT (cpu zoo preset)
on three training seeds (the paper's 22, 32, 42; as many at once as there are cores), validating every 1,000
chunks -> export each seed's final model -> evaluate every final model (and, labelled, each seed's best validated
checkpoint) on the test episodes -> report (markdown tables, learning curves, force plots, ``summary.json``).

Every stage writes into the run folder and is skipped when its output is already there, so an interrupted
demo resumes where it stopped (pretraining and PAC-ACT training also resume from their own checkpoints)::

    runs/demo/
      dataset/            LeRobotDataset v3 (expert demonstrations)
      act/                LeRobot ACT checkpoint (behaviour cloning); act.training/ its resumable state
      eval_bc.json        BC on the test episodes
      logs/pac_ppo/<env>_s<seed>/   one PAC-ACT run per seed (config.yml, tb/, checkpoints/, eval/,
                          best_model.zip, final_model.zip)
      act_pacact_s<seed>/ each seed's final actor as a LeRobot ACT checkpoint
      eval_final_s<seed>.json, eval_best_s<seed>.json   test evaluations of the final / best validated models
      report/             report.md, summary.json, learning_curve.png, force_distribution.png, ...
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .configs import packaged_config
from .metrics import PAPER_SEEDS, VALIDATION_SEED
from .stage_clock import StageClock

if TYPE_CHECKING:
    from .pretrain import PretrainPreset

ZOO_CPU = packaged_config("pac_ppo_cpu.yml")  # the repository's zoo_configs/, shipped as package data
# `pacact demo --until NAME`: the stages in order, by their command-line names
STAGES = {"collect": "collect", "pretrain": "pretrain", "evaluate-bc": "evaluate BC", "train": "PAC-ACT training",
          "export": "export", "evaluate": "evaluate PAC-ACT"}
FINAL_WINDOW = 0.2  # the paper's ablation table: mean over the last 20% of the evaluations


@dataclass
class DemoConfig:
    """The demo's embedded defaults (2 CPU cores, about 30 minutes)."""

    env_id: str = "MetalTouch-Contour-v0"
    demonstrations: int | None = None  # None: the pretrain preset's (cpu: 30)
    expert_variability: float = 1.0
    pretrain_preset: str | PretrainPreset = "cpu"
    pretrain_steps: int | None = None  # None: the preset's
    pacact_timesteps: int | None = None  # chunk steps per seed; None: the zoo cpu section's n_timesteps
    pacact_seeds: tuple[int, ...] = PAPER_SEEDS  # the paper's training seeds; one process each, one per core at once
    eval_episodes: int = 50  # per evaluation seed
    eval_seeds: tuple[int, ...] = PAPER_SEEDS  # paper's seeds: the same 3 x 50 deterministic episodes for all
    eval_max_steps: int | None = None  # test and validation episodes' step limit; None: the env family's (600 / 500)
    validation_freq: int = 1000  # chunk steps between validation evaluations (VALIDATION_SEED's episodes)
    validation_episodes: int = 50
    checkpoint_freq: int = 2000  # chunk steps between resumable checkpoints (~90 MB each)
    seed: int = 0  # demonstrations and pretraining
    parallel: bool = True  # seeds and test evaluations in worker processes; False: one after the other, here


def recording_options(env_kwargs: dict) -> dict:
    """``record_dataset`` arguments that record what a zoo section's env observes and renders."""
    return {"image_size": env_kwargs.get("image_size", 96),
            **{flag: bool(env_kwargs.get(flag, False)) for flag in ("progress_state", "handle_state", "visual_meshes")}}


def _train_one(kwargs: dict) -> str:
    """One PAC-ACT seed in a worker process (one thread: the seeds share the cores)."""
    import torch

    torch.set_num_threads(1)
    from .train import train

    return str(train(**kwargs, progress_bar=False, verbose=0))


def _evaluate_one(args: tuple) -> dict:
    """Test evaluation of one SB3 zip in a worker process."""
    import torch

    torch.set_num_threads(1)
    from .evaluation.rollout import evaluate
    from .evaluation.runners import SB3Runner

    path, name, env_id, seeds, episodes, max_steps = args
    return evaluate(SB3Runner(path, name=name), env_id, seeds=seeds, episodes=episodes, max_steps=max_steps,
                    progress=False).to_dict()


def _exit_with_parent(parent: int) -> None:
    """Worker initializer: end this process once the one that started it is gone, so a killed demo or reproduce
    run leaves no trainer running on the cores."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(2)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def spawn_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of fresh (spawned) processes that end with this one (:func:`_exit_with_parent`)."""
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_exit_with_parent, initargs=(os.getpid(),))


def _steps_done(run_dir: Path, total: int) -> int:
    """Chunk steps a run has saved so far (``total`` once its final model is written)."""
    from .train import checkpoint_steps, latest_checkpoint

    if (run_dir / "final_model.zip").exists():
        return total
    latest = latest_checkpoint(run_dir)
    return checkpoint_steps(latest) if latest else 0


def train_seeds(run_dirs: dict[int, Path], train_kwargs: dict, total: int, progress: bool) -> None:
    """PAC-ACT on every seed, a process each and as many at once as there are cores, with one progress bar over
    all of them."""
    from tqdm.auto import tqdm

    with spawn_pool(min(len(run_dirs), os.cpu_count() or 1)) as pool:
        futures = [pool.submit(_train_one, {**train_kwargs, "seed": seed}) for seed in run_dirs]
        with tqdm(total=total * len(run_dirs), desc="PAC-ACT (all seeds)", unit="chunk", disable=not progress) as bar:
            while not all(f.done() for f in futures):
                time.sleep(5)
                bar.update(sum(_steps_done(d, total) for d in run_dirs.values()) - bar.n)
        for future in futures:
            future.result()  # a worker's exception surfaces here


def validation_history(run_dir: Path) -> np.ndarray:
    """Rows (chunk step, success rate, completion steps) of a run's validation evaluations."""
    return np.load(run_dir / "eval" / "evaluations.npz")["history"]


def final_window(history: np.ndarray, share: float = FINAL_WINDOW) -> float:
    """Mean validation success over the last ``share`` of the evaluations (at least one; step 0 excluded)."""
    trained = history[history[:, 0] > 0]
    n = max(1, int(round(share * len(trained))))
    return float(trained[-n:, 1].mean())


def _success(result: dict) -> float:
    return float(np.mean([e["success"] for e in result["episodes"]]))


def summarize(env_id: str, bc: dict, finals: dict[int, dict], bests: dict[int, dict],
              histories: dict[int, np.ndarray], timings: dict[str, float],
              commits: dict[str, str | None] | None = None) -> dict:
    """``summary.json``: test success of BC and of every seed's final model (best validated beside, labelled),
    the final-window validation mean ± std, the validation curves, and how the figures were made."""
    from .evaluation.report import provenance

    final = {seed: _success(r) for seed, r in finals.items()}
    window = {seed: final_window(h) for seed, h in histories.items()}
    return {
        "env_id": env_id,
        "episodes": len(bc["episodes"]),
        "test_reset_seeds": sorted({e["seed"] // 10_000 for e in bc["episodes"]}),
        "bc_success": _success(bc),
        "final_success": final,
        "final_success_mean": float(np.mean(list(final.values()))),
        "final_success_std": float(np.std(list(final.values()))),
        "best_validated_success": {seed: _success(r) for seed, r in bests.items()},
        "final_window_validation_success": window,
        "final_window_mean": float(np.mean(list(window.values()))),
        "final_window_std": float(np.std(list(window.values()))),
        "bc_validation_success": float(next(iter(histories.values()))[0, 1]),
        "validation": {seed: h[:, :2].tolist() for seed, h in histories.items()},
        "stage_seconds": {k: round(v, 1) for k, v in timings.items()},
        "stage_commits": commits or {},  # the commit of the code that ran each stage (a resumed run may span several)
        **provenance(),
    }


def _notes(cfg: DemoConfig, summary: dict, demonstrations: int, preset_name: str, steps: int, total: int,
           zoo_config: Path, actions_per_chunk: tuple[int, int]) -> str:
    from .evaluation.rollout import default_max_steps

    final, best = summary["final_success"], summary["best_validated_success"]
    lines = [
        f"Set-up: {cfg.env_id}, {demonstrations} scripted-expert demonstrations (variability "
        f"{cfg.expert_variability}), ACT pretrained with the `{preset_name}` preset ({steps} steps), PAC-ACT with "
        f"`{Path(zoo_config).name}` ({total} chunk steps per seed, seeds {list(cfg.pacact_seeds)}); every policy "
        f"evaluated on the same {summary['episodes']} deterministic test episodes (reset seeds seed·10⁴ + "
        f"0..{cfg.eval_episodes - 1} for seeds {list(cfg.eval_seeds)}), limit {default_max_steps(cfg.env_id)} steps. "
        f"Actions executed per chunk (`n_action_steps`): the BC {actions_per_chunk[0]}, as LeRobot runs its "
        f"checkpoint; PAC-ACT {actions_per_chunk[1]}, the zoo section's c (so in its exported checkpoints).",
        "",
        f"**Final models** (what `pacact train` leaves as `final_model.zip`): test success "
        f"{summary['final_success_mean']:.1%} ± {summary['final_success_std']:.1%} over the training seeds "
        f"(BC {summary['bc_success']:.1%}); per seed " + ", ".join(f"{s}: {v:.1%}" for s, v in final.items()) + ".",
        f"Validation ({cfg.validation_episodes} deterministic episodes of seed {VALIDATION_SEED}, never a test "
        f"episode, every {cfg.validation_freq} chunk steps; before any update "
        f"{summary['bc_validation_success']:.0%}): final-window "
        f"mean (last {FINAL_WINDOW:.0%} of the evaluations) {summary['final_window_mean']:.1%} ± "
        f"{summary['final_window_std']:.1%}.",
        "Beside them, labelled, each seed's best validated checkpoint (`best_model.zip`, chosen on validation "
        "episodes only) on the test episodes: " + ", ".join(f"{s}: {v:.1%}" for s, v in best.items()) + ".",
        "",
        "![learning curve](learning_curve.png)",
        "",
        "Stage wall times (s; a resumed stage counts every attempt): "
        + json.dumps({k: round(v) for k, v in summary["stage_seconds"].items()}),
    ]
    return "\n".join(lines)


def run_demo(out: str | Path = "runs/demo", config: DemoConfig | None = None, zoo_config: str | Path = ZOO_CPU,
             progress: bool = True, results_dir: str | Path | None = None, until: str | None = None) -> Path | None:
    """Run (or resume) the demo; return the path of the markdown report.

    :param results_dir: also copy the small result files (report, summary, plots) to ``results_dir/<env id>/``.
    :param until: stop after this stage (a key of :data:`STAGES`, e.g. ``"pretrain"``: the BC an experiment starts
        from) and return None; a later call without it resumes from there.
    """
    from pacact_envs.recording import record_dataset

    from .evaluation.report import markdown_tables, plot_learning_curves, write_report
    from .evaluation.rollout import EvaluationResult, evaluate
    from .evaluation.runners import LeRobotACTRunner, SB3Runner
    from .pac_ppo import PACPPO
    from .pretrain import get_preset, pretrain
    from .zoo import build_run

    cfg = config or DemoConfig()
    if until is not None and until not in STAGES:
        raise ValueError(f"unknown demo stage {until!r}; the stages: {', '.join(STAGES)}")
    if cfg.validation_freq <= 0 or not cfg.pacact_seeds:
        raise ValueError("the demo needs validation_freq > 0 and at least one PAC-ACT seed (it reports the "
                         "validation curves)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    preset = get_preset(cfg.pretrain_preset)
    clock = StageClock(out / "timings.json")  # stage wall times, every attempt of a resumed run counted

    stopped = False  # the `until` stage is behind: the later ones do nothing

    def stage(name: str, done: bool, work) -> None:
        nonlocal stopped
        if stopped:
            return
        stopped = until is not None and name == STAGES[until]
        if done:
            print(f"[demo] {name}: already done, skipped")
            return
        print(f"[demo] {name} ...")
        print(f"[demo] {name}: {clock.run(name, work):.0f} s")

    dataset, act_dir = out / "dataset", out / "act"
    demonstrations = cfg.demonstrations or preset.episodes
    zoo_run = build_run(zoo_config, cfg.env_id, algo_cls=PACPPO)
    env_kwargs = zoo_run.env_kwargs  # the zoo section's observation and rendering
    stage("collect", dataset.exists(), lambda: print(record_dataset(
        cfg.env_id, demonstrations, dataset, seed=cfg.seed, variability=cfg.expert_variability,
        environment_state=preset.environment_state, cameras=None if preset.images else (),
        **recording_options(env_kwargs))))
    stage("pretrain", act_dir.exists(), lambda: pretrain(
        dataset, act_dir, preset=cfg.pretrain_preset, steps=cfg.pretrain_steps, resume=True, seed=cfg.seed,
        log_dir=out / "act_tb"))
    stage("evaluate BC", (out / "eval_bc.json").exists(), lambda: (out / "eval_bc.json").write_text(json.dumps(
        evaluate(LeRobotACTRunner(act_dir, name="ACT (BC)"), cfg.env_id, seeds=list(cfg.eval_seeds),
                 episodes=cfg.eval_episodes, max_steps=cfg.eval_max_steps, progress=progress).to_dict())))

    run_dirs = {seed: out / "logs" / "pac_ppo" / f"{cfg.env_id}_s{seed}" for seed in cfg.pacact_seeds}
    total = int(cfg.pacact_timesteps or zoo_run.n_timesteps)
    train_kwargs = dict(env_id=cfg.env_id, conf=zoo_config, pretrained=act_dir, log_folder=out / "logs",
                        n_timesteps=total, save_freq=cfg.checkpoint_freq, eval_freq=cfg.validation_freq,
                        eval_episodes=cfg.validation_episodes, eval_max_steps=cfg.eval_max_steps)
    stage("PAC-ACT training", all((d / "final_model.zip").exists() for d in run_dirs.values()),
          lambda: train_seeds(run_dirs, train_kwargs, total, progress) if cfg.parallel
          else [_train_one({**train_kwargs, "seed": seed}) for seed in run_dirs])

    def export() -> None:
        for seed, run_dir in run_dirs.items():
            SB3Runner(run_dir / "final_model.zip").model.export_lerobot(out / f"act_pacact_s{seed}")

    stage("export", all((out / f"act_pacact_s{seed}").exists() for seed in run_dirs), export)

    def evaluate_seeds() -> None:
        # each result is written as it arrives, so an interrupted stage resumes with the models still missing
        models = [(kind, seed) for kind in ("final", "best") for seed in run_dirs
                  if not (out / f"eval_{kind}_s{seed}.json").exists()]
        jobs = [(str(run_dirs[seed] / f"{kind}_model.zip"), f"PAC-ACT s{seed} {kind}", cfg.env_id,
                 list(cfg.eval_seeds), cfg.eval_episodes, cfg.eval_max_steps) for kind, seed in models]
        with spawn_pool(min(len(jobs), os.cpu_count() or 1)) if cfg.parallel else nullcontext() as pool:
            results = pool.map(_evaluate_one, jobs) if pool else map(_evaluate_one, jobs)
            for (kind, seed), result in zip(models, results, strict=True):
                (out / f"eval_{kind}_s{seed}.json").write_text(json.dumps(result))

    stage("evaluate PAC-ACT", all((out / f"eval_{kind}_s{seed}.json").exists()
                                  for kind in ("final", "best") for seed in run_dirs), evaluate_seeds)

    if stopped:
        print(f"[demo] stopped after {STAGES[until]!r} (--until {until}); rerun without it to go on")
        return None
    load = lambda name: json.loads((out / name).read_text())  # noqa: E731
    bc = load("eval_bc.json")
    finals = {seed: load(f"eval_final_s{seed}.json") for seed in run_dirs}
    bests = {seed: load(f"eval_best_s{seed}.json") for seed in run_dirs}
    histories = {seed: validation_history(d) for seed, d in run_dirs.items()}
    summary = summarize(cfg.env_id, bc, finals, bests, histories, clock.seconds, clock.commits)
    report_dir = out / "report"
    report_dir.mkdir(parents=True, exist_ok=True)
    (report_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_learning_curves(histories, summary["bc_validation_success"], report_dir / "learning_curve.png",
                         title=f"{cfg.env_id}: validation success of PAC-ACT (cpu preset)")
    results = [EvaluationResult.from_dict(r) for r in (bc, *finals.values())]
    actions_per_chunk = tuple(json.loads((path / "config.json").read_text())["n_action_steps"]
                              for path in (act_dir, out / f"act_pacact_s{cfg.pacact_seeds[0]}"))
    notes = _notes(cfg, summary, demonstrations, preset.name, cfg.pretrain_steps or preset.steps, total, zoo_config,
                   actions_per_chunk)
    report = write_report(results, report_dir, notes=notes)
    print(markdown_tables(results))
    if results_dir is not None:
        target = Path(results_dir) / cfg.env_id
        target.mkdir(parents=True, exist_ok=True)
        for path in report_dir.iterdir():
            if path.suffix in (".md", ".json", ".png") and path.name != "results.json":
                shutil.copy2(path, target / path.name)
        print(f"[demo] results copied to {target}")
    print(f"[demo] report: {report}")
    return report
