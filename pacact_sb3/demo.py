"""`pacact demo`: the whole pipeline on Contour at CPU scale, ending with the paper's before/after table.

collect demonstrations -> pretrain ACT (cpu preset) -> evaluate BC -> post-train with PAC-ACT (cpu zoo
preset) on three seeds at once, validating every few thousand chunks -> keep the best validated checkpoint
-> evaluate it (and each seed's best) on the test episodes -> report (markdown + plots + JSON).

Every stage writes into the run folder and is skipped when its output is already there, so an interrupted
demo resumes where it stopped (pretraining and PAC-ACT training also resume from their own checkpoints)::

    runs/demo/
      dataset/            LeRobotDataset v3 (expert demonstrations)
      act/                LeRobot ACT checkpoint (behaviour cloning); act.training/ its resumable state
      eval_bc.json        BC evaluation
      logs/pac_ppo/<env>_s<seed>/   one PAC-ACT run per seed (config.yml, tb/, checkpoints/, eval/,
                          best_model.zip, final_model.zip)
      eval_pacact_s<seed>.json      each seed's best_model.zip on the test episodes
      eval_pacact.json    the chosen one (best validation success over all seeds)
      act_pacact/         the chosen actor exported as a LeRobot ACT checkpoint
      report/             report.md, results.json, force_distribution.png, force_safe_success.png
"""

from __future__ import annotations

import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .pretrain import PretrainPreset

ZOO_CPU = Path(__file__).resolve().parent.parent / "zoo_configs" / "pac_ppo_cpu.yml"


@dataclass
class DemoConfig:
    """The demo's embedded defaults (2 CPU cores, about 25 minutes)."""

    env_id: str = "MetalTouch-Contour-v0"
    demonstrations: int | None = None  # None: the pretrain preset's (cpu: 30, BC 78.7%; README, "The demo")
    expert_variability: float = 1.0
    pretrain_preset: str | PretrainPreset = "cpu"
    pretrain_steps: int | None = None  # None: the preset's
    pacact_timesteps: int | None = None  # chunk steps per seed; None: the zoo cpu section's n_timesteps
    pacact_seeds: tuple[int, ...] = (0, 1, 2)  # the paper trains three seeds; here one process each, at once
    eval_episodes: int = 50  # per evaluation seed
    eval_seeds: tuple[int, ...] = (22, 32, 42)  # paper's seeds: the same 3 x 50 deterministic episodes for both
    validation_freq: int = 2000  # chunk steps between validation evaluations (seed 1000, disjoint from eval_seeds)
    validation_episodes: int = 50  # the best of them (step 0, the pretrained policy, included) is the one reported
    seed: int = 0  # demonstrations and pretraining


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

    path, env_id, seeds, episodes = args
    return evaluate(SB3Runner(path, name="PAC-ACT"), env_id, seeds=seeds, episodes=episodes, progress=False).to_dict()


def _pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


def _steps_done(run_dir: Path, total: int) -> int:
    """Chunk steps a run has saved so far (``total`` once its final model is written)."""
    from .train import checkpoint_steps, latest_checkpoint

    if (run_dir / "final_model.zip").exists():
        return total
    latest = latest_checkpoint(run_dir)
    return checkpoint_steps(latest) if latest else 0


def train_seeds(run_dirs: dict[int, Path], train_kwargs: dict, total: int, progress: bool) -> None:
    """PAC-ACT on every seed at once (a process each), with one progress bar over all of them."""
    from tqdm.auto import tqdm

    with _pool(len(run_dirs)) as pool:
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


def choose_seed(run_dirs: dict[int, Path]) -> int:
    """The seed whose best validation success is highest (first seed on ties): its best_model.zip is reported."""
    return max(run_dirs, key=lambda seed: validation_history(run_dirs[seed])[:, 1].max())


def _selection_note(run_dirs: dict[int, Path], chosen: int, tests: dict[int, float], cfg: DemoConfig) -> str:
    """Which PAC-ACT checkpoint the tables show, and the validation curves it was picked from."""
    from .train import VALIDATION_SEED

    lines = [f"PAC-ACT: {len(run_dirs)} training seeds; every {cfg.validation_freq} chunk steps each was validated "
             f"on {cfg.validation_episodes} deterministic episodes of seed {VALIDATION_SEED} (disjoint from the test "
             f"seeds; step 0 is the pretrained policy) and kept its best as `best_model.zip`. The tables show "
             f"seed {chosen}'s, the highest validation success; every seed's best on the test episodes:", ""]
    for seed, run_dir in run_dirs.items():
        history = validation_history(run_dir)
        best = int(np.argmax(history[:, 1]))
        curve = ", ".join(f"{int(step)}: {success:.0%}" for step, success, _ in history)
        lines.append(f"- seed {seed}: test success {tests[seed]:.1%} (checkpoint at {int(history[best, 0])} chunk "
                     f"steps); validation success by chunk step: {curve}")
    return "\n".join(lines)


def run_demo(out: str | Path = "runs/demo", config: DemoConfig | None = None, zoo_config: str | Path = ZOO_CPU,
             progress: bool = True) -> Path:
    """Run (or resume) the demo; return the path of the markdown report."""
    from pacact_envs.recording import record_dataset

    from .evaluation.report import markdown_tables, write_report
    from .evaluation.rollout import EvaluationResult, evaluate
    from .evaluation.runners import LeRobotACTRunner, SB3Runner
    from .pac_ppo import PACPPO
    from .pretrain import get_preset, pretrain
    from .zoo import build_run

    cfg = config or DemoConfig()
    if cfg.validation_freq <= 0 or not cfg.pacact_seeds:
        raise ValueError("the demo needs validation_freq > 0 and at least one PAC-ACT seed (it reports the best "
                         "validated checkpoint)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    preset = get_preset(cfg.pretrain_preset)
    timings: dict[str, float] = {}

    def stage(name: str, done: bool, work) -> None:
        if done:
            print(f"[demo] {name}: already done, skipped")
            return
        print(f"[demo] {name} ...")
        start = time.perf_counter()
        work()
        timings[name] = time.perf_counter() - start
        print(f"[demo] {name}: {timings[name]:.0f} s")

    dataset, act_dir = out / "dataset", out / "act"
    demonstrations = cfg.demonstrations or preset.episodes
    stage("collect", dataset.exists(), lambda: print(record_dataset(
        cfg.env_id, demonstrations, dataset, seed=cfg.seed, variability=cfg.expert_variability,
        environment_state=preset.environment_state, cameras=None if preset.images else ())))
    stage("pretrain", act_dir.exists(), lambda: pretrain(
        dataset, act_dir, preset=cfg.pretrain_preset, steps=cfg.pretrain_steps, resume=True, seed=cfg.seed,
        log_dir=out / "act_tb"))
    stage("evaluate BC", (out / "eval_bc.json").exists(), lambda: (out / "eval_bc.json").write_text(json.dumps(
        evaluate(LeRobotACTRunner(act_dir, name="ACT (BC)"), cfg.env_id, seeds=list(cfg.eval_seeds),
                 episodes=cfg.eval_episodes, progress=progress).to_dict())))

    run_dirs = {seed: out / "logs" / "pac_ppo" / f"{cfg.env_id}_s{seed}" for seed in cfg.pacact_seeds}
    total = int(cfg.pacact_timesteps or build_run(zoo_config, cfg.env_id, algo_cls=PACPPO).n_timesteps)
    train_kwargs = dict(env_id=cfg.env_id, conf=zoo_config, pretrained=act_dir, log_folder=out / "logs",
                        n_timesteps=total, save_freq=cfg.validation_freq, eval_freq=cfg.validation_freq,
                        eval_episodes=cfg.validation_episodes)
    stage("PAC-ACT training", all((d / "final_model.zip").exists() for d in run_dirs.values()),
          lambda: train_seeds(run_dirs, train_kwargs, total, progress))
    chosen = choose_seed(run_dirs)
    stage("export", (out / "act_pacact").exists(),
          lambda: SB3Runner(run_dirs[chosen] / "best_model.zip").model.export_lerobot(out / "act_pacact"))

    def evaluate_seeds() -> None:
        jobs = [(str(d / "best_model.zip"), cfg.env_id, list(cfg.eval_seeds), cfg.eval_episodes)
                for d in run_dirs.values()]
        with _pool(len(jobs)) as pool:
            for seed, result in zip(run_dirs, pool.map(_evaluate_one, jobs), strict=True):
                (out / f"eval_pacact_s{seed}.json").write_text(json.dumps(result))
        (out / "eval_pacact.json").write_text((out / f"eval_pacact_s{chosen}.json").read_text())

    stage("evaluate PAC-ACT", (out / "eval_pacact.json").exists(), evaluate_seeds)

    results = [EvaluationResult.from_dict(json.loads((out / name).read_text()))
               for name in ("eval_bc.json", "eval_pacact.json")]
    tests = {seed: float(np.mean([e["success"] for e in json.loads((out / f"eval_pacact_s{seed}.json").read_text())
                                  ["episodes"]])) for seed in run_dirs}
    (out / "timings.json").write_text(json.dumps(timings, indent=2))
    notes = (
        f"Set-up: {cfg.env_id}, {demonstrations} scripted-expert demonstrations (variability "
        f"{cfg.expert_variability}), ACT pretrained with the `{preset.name}` preset "
        f"({cfg.pretrain_steps or preset.steps} steps, inputs: joints + part position), PAC-ACT with "
        f"`{Path(zoo_config).name}` ({total} chunk steps per seed); both evaluated on the same {cfg.eval_episodes} "
        f"deterministic episodes for each of the seeds {list(cfg.eval_seeds)} (reset seeds seed·10⁴ + "
        f"0..{cfg.eval_episodes - 1}), limit 600 steps.\n\n{_selection_note(run_dirs, chosen, tests, cfg)}\n\n"
        f"Stage times this run (s): {json.dumps({k: round(v) for k, v in timings.items()})}"
    )
    report = write_report(results, out / "report", notes=notes)
    print(markdown_tables(results))
    print(f"[demo] report: {report}")
    return report
