"""`pacact demo`: the whole pipeline on Contour at CPU scale, ending with the paper's before/after table.

collect demonstrations -> pretrain ACT (cpu preset) -> evaluate BC -> post-train with PAC-ACT (cpu zoo
preset) -> evaluate again on the same deterministic seeds -> report (markdown + plots + JSON).

Every stage writes into the run folder and is skipped when its output is already there, so an interrupted
demo resumes where it stopped (pretraining and PAC-ACT training also resume from their own checkpoints)::

    runs/demo/
      dataset/            LeRobotDataset v3 (expert demonstrations)
      act/                LeRobot ACT checkpoint (behaviour cloning); act.training/ its resumable state
      eval_bc.json        BC evaluation summary
      logs/pac_ppo/...    PAC-ACT run (config.yml, tb/, checkpoints/, final_model.zip)
      act_pacact/         the fine-tuned actor exported back as a LeRobot ACT checkpoint
      report/             report.md, results.json, force_distribution.png, force_safe_success.png
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .pretrain import PretrainPreset

ZOO_CPU = Path(__file__).resolve().parent.parent / "zoo_configs" / "pac_ppo_cpu.yml"


@dataclass
class DemoConfig:
    """The demo's embedded defaults (2 CPU cores, about 45 minutes)."""

    env_id: str = "MetalTouch-Contour-v0"
    demonstrations: int | None = None  # None: the pretrain preset's (cpu: 10, so BC is good but not perfect)
    expert_variability: float = 1.0
    pretrain_preset: str | PretrainPreset = "cpu"
    pretrain_steps: int | None = None  # None: the preset's
    pacact_timesteps: int | None = None  # chunk steps; None: the zoo cpu section's n_timesteps
    eval_episodes: int = 50  # per evaluation seed
    eval_seeds: tuple[int, ...] = (22, 32, 42)  # paper's seeds: the same 3 x 50 deterministic episodes for both
    seed: int = 0


def run_demo(out: str | Path = "runs/demo", config: DemoConfig | None = None, zoo_config: str | Path = ZOO_CPU,
             progress: bool = True) -> Path:
    """Run (or resume) the demo; return the path of the markdown report."""
    from pacact_envs.recording import record_dataset

    from .evaluation.report import markdown_tables, write_report
    from .evaluation.rollout import EvaluationResult, evaluate
    from .evaluation.runners import LeRobotACTRunner, SB3Runner
    from .pretrain import get_preset, pretrain
    from .train import train

    cfg = config or DemoConfig()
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

    def evaluate_to(runner, path: Path) -> None:
        result = evaluate(runner, cfg.env_id, seeds=list(cfg.eval_seeds), episodes=cfg.eval_episodes, progress=progress)
        path.write_text(json.dumps(result.to_dict()))

    stage("evaluate BC", (out / "eval_bc.json").exists(),
          lambda: evaluate_to(LeRobotACTRunner(act_dir, name="ACT (BC)"), out / "eval_bc.json"))
    final = out / "logs" / "pac_ppo" / f"{cfg.env_id}_s{cfg.seed}" / "final_model.zip"
    stage("PAC-ACT training", final.exists(), lambda: train(
        cfg.env_id, zoo_config, pretrained=act_dir, log_folder=out / "logs", seed=cfg.seed,
        n_timesteps=cfg.pacact_timesteps, eval_freq=0, progress_bar=progress))
    stage("export", (out / "act_pacact").exists(), lambda: SB3Runner(final).model.export_lerobot(out / "act_pacact"))
    stage("evaluate PAC-ACT", (out / "eval_pacact.json").exists(),
          lambda: evaluate_to(SB3Runner(final, name="PAC-ACT"), out / "eval_pacact.json"))

    results = [EvaluationResult.from_dict(json.loads((out / name).read_text()))
               for name in ("eval_bc.json", "eval_pacact.json")]
    (out / "timings.json").write_text(json.dumps(timings, indent=2))
    notes = (
        f"Set-up: {cfg.env_id}, {demonstrations} scripted-expert demonstrations (variability "
        f"{cfg.expert_variability}), ACT pretrained with the `{preset.name}` preset "
        f"({cfg.pretrain_steps or preset.steps} steps, inputs: joints + part position), PAC-ACT with "
        f"`{Path(zoo_config).name}`; both evaluated on the same {cfg.eval_episodes} deterministic episodes for "
        f"each of the seeds {list(cfg.eval_seeds)} (reset seeds seed·10⁴ + 0..{cfg.eval_episodes - 1}), "
        f"limit 600 steps.\n\n"
        f"Stage times this run (s): {json.dumps({k: round(v) for k, v in timings.items()})}"
    )
    report = write_report(results, out / "report", notes=notes)
    print(markdown_tables(results))
    print(f"[demo] report: {report}")
    return report

