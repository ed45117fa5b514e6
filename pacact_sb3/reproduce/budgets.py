"""The budgets of ``pacact reproduce``: one frozen dataclass per scale, the single source of its settings."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from ..diffusion import DiffusionPreset, get_diffusion_preset
from ..metrics import PAPER_SEEDS
from ..pretrain import CPU, PRESETS, PretrainPreset, get_preset

CONTOUR, DIAMOND, CROSS, SQUARE = ("MetalTouch-Contour-v0", "MetalTouch-Diamond-v0", "MetalTouch-Cross-v0",
                                   "SquareAssembly-v0")


@dataclass(frozen=True)
class Budget:
    """Every setting of every experiment at one scale.

    :param name: ``tiny``, ``cpu`` or ``paper``.
    :param zoo_config: packaged PAC-ACT zoo file (``zoo_configs/<name>``).
    :param tasks: envs of the success and before/after experiments.
    :param pretrain_presets: ACT pretrain preset per task.
    :param demonstrations: demonstrations per task (None: the preset's ``episodes``).
    :param pretrain_steps: override of the presets' steps (None: the preset's).
    :param diffusion_preset: Diffusion Policy preset (trained on the same datasets as ACT).
    :param pacact_timesteps: PAC-ACT chunk steps per seed (None: the zoo section's ``n_timesteps``).
    :param train_seeds: PAC-ACT training seeds.
    :param eval_seeds: test evaluation seeds (``eval_episodes`` deterministic episodes each).
    :param eval_episodes: test episodes per evaluation seed.
    :param eval_max_steps: step limit of test and validation episodes (None: the env's, Metal Touch 600).
    :param validation_freq: chunk steps between validation evaluations.
    :param validation_episodes: episodes per validation evaluation (seed 1000).
    :param task_validation: per task, ``(validation_freq, validation_episodes)`` instead of the two above.
    :param checkpoint_freq: chunk steps between resumable PAC-ACT checkpoints.
    :param parallel_seeds: train the seeds of a variant at once (one process each).
    :param latency_preset: ACT architecture of the latency experiment (random weights after one BC step).
    :param latency_diffusion_preset: Diffusion Policy architecture of the latency experiment.
    :param latency_image_size: camera resolution of the latency observation.
    :param latency_decisions: timed decisions per policy.
    :param latency_fresh_process: measure each policy in a fresh process (peak memory of that policy alone).
    :param scaling_tasks: envs of the data-scaling experiment.
    :param scaling_demonstrations: dataset sizes.
    :param scaling_seeds: pretraining seeds per size.
    :param ablation_task: env of the architecture and sparse-reward ablations.
    :param ablation_preset: ACT preset of the ablations (with the CVAE, which the CVAE-retained actor needs).
    :param ablation_seeds: training seeds per ablation variant.
    :param ablation_timesteps: chunk steps per ablation run (None: the zoo section's).
    :param ablation_validation_freq: chunk steps between the ablation runs' validation evaluations.
    :param ablation_validation_episodes: episodes per ablation validation evaluation.
    :param final_window: evaluations averaged for the final-window success (paper: the last 20).
    :param smoothing: moving-average window of the ablation curves (paper: 10).
    :param sparse_beta1: KL weights compared under the sparse reward (paper: 3.0 and 0).
    :param sparse_seeds: training seeds per sparse-reward variant (chunk steps and validation: the ablations').
    """

    name: str
    zoo_config: str
    tasks: tuple[str, ...]
    pretrain_presets: Mapping[str, str | PretrainPreset]
    demonstrations: int | None
    pretrain_steps: int | None
    diffusion_preset: str | DiffusionPreset
    pacact_timesteps: int | None
    validation_freq: int
    validation_episodes: int
    checkpoint_freq: int
    latency_preset: str | PretrainPreset
    latency_diffusion_preset: str | DiffusionPreset
    latency_image_size: int
    latency_decisions: int
    scaling_tasks: tuple[str, ...]
    scaling_demonstrations: tuple[int, ...]
    scaling_seeds: tuple[int, ...]
    ablation_preset: str | PretrainPreset
    ablation_timesteps: int | None
    ablation_validation_freq: int
    ablation_validation_episodes: int
    train_seeds: tuple[int, ...] = PAPER_SEEDS
    eval_seeds: tuple[int, ...] = PAPER_SEEDS
    eval_episodes: int = 50
    eval_max_steps: int | None = None
    parallel_seeds: bool = True
    latency_fresh_process: bool = True
    ablation_task: str = CONTOUR
    ablation_seeds: tuple[int, ...] = PAPER_SEEDS
    final_window: int = 20
    smoothing: int = 10
    sparse_beta1: tuple[float, ...] = (3.0, 0.0)
    sparse_seeds: tuple[int, ...] = (42,)
    task_validation: Mapping[str, tuple[int, int]] = field(default_factory=dict)

    def preset(self, env_id: str) -> PretrainPreset:
        """The ACT pretrain preset of ``env_id``."""
        return get_preset(self.pretrain_presets[env_id])

    def validation(self, env_id: str) -> tuple[int, int]:
        """``(validation_freq, validation_episodes)`` of the PAC-ACT runs on ``env_id``."""
        return self.task_validation.get(env_id, (self.validation_freq, self.validation_episodes))

    def validate(self) -> Budget:
        """Check that every named preset and packaged file exists and the sizes make sense; return self.

        :raises ValueError: naming the first bad setting.
        """
        from ..configs import packaged_config

        packaged_config(self.zoo_config)
        for env_id in {*self.tasks, *self.scaling_tasks, self.ablation_task}:
            if env_id not in self.pretrain_presets:
                raise ValueError(f"budget {self.name}: no pretrain preset for {env_id}")
            self.preset(env_id)
        get_preset(self.latency_preset)
        get_diffusion_preset(self.diffusion_preset)
        get_diffusion_preset(self.latency_diffusion_preset)
        if not get_preset(self.ablation_preset).policy_value("use_vae"):
            raise ValueError(f"budget {self.name}: the ablation preset needs use_vae=True (CVAE-retained actor)")
        if min(self.eval_episodes, self.validation_episodes, self.validation_freq, self.latency_decisions,
               self.final_window, self.smoothing, *self.scaling_demonstrations,
               *(n for pair in self.task_validation.values() for n in pair)) < 1:
            raise ValueError(f"budget {self.name}: episode counts, frequencies and windows must be >= 1")
        return self


_TINY_ACT = replace(PRESETS["tiny"], images=False)  # state-only: no rendering in the tests
TINY = Budget(
    name="tiny",
    zoo_config="pac_ppo_tiny.yml",
    tasks=(CONTOUR,),
    pretrain_presets={CONTOUR: _TINY_ACT},
    demonstrations=2,
    pretrain_steps=None,
    diffusion_preset="tiny",
    pacact_timesteps=16,
    train_seeds=(0,),
    eval_seeds=(42,),
    eval_episodes=2,
    eval_max_steps=40,
    validation_freq=8,
    validation_episodes=1,
    checkpoint_freq=8,
    parallel_seeds=False,
    latency_preset=PRESETS["tiny"],
    latency_diffusion_preset="tiny",
    latency_image_size=32,
    latency_decisions=3,
    latency_fresh_process=False,
    scaling_tasks=(CONTOUR,),
    scaling_demonstrations=(1, 2),
    scaling_seeds=(0,),
    ablation_preset=replace(_TINY_ACT, name="tiny_cvae").with_policy(use_vae=True),
    ablation_timesteps=16,
    ablation_validation_freq=8,
    ablation_validation_episodes=1,
    ablation_seeds=(0, 1),
    final_window=2,
    smoothing=2,
    sparse_seeds=(0,),
)

# 2 CPU cores: the presets the project measured (state-only ACT, zoo_configs/pac_ppo_cpu.yml; Diamond and Cross
# cpu_k20 with the touched regions in the state; Square square_cpu_24k, results/SquareAssembly-v0/), the paper's
# seeds and its 150 test episodes.
CPU_BUDGET = Budget(
    name="cpu",
    zoo_config="pac_ppo_cpu.yml",
    tasks=(CONTOUR, DIAMOND, CROSS, SQUARE),
    pretrain_presets={CONTOUR: "cpu", DIAMOND: "cpu_k20", CROSS: "cpu_k20", SQUARE: "square_cpu_24k"},
    demonstrations=None,
    pretrain_steps=None,
    diffusion_preset="cpu",
    pacact_timesteps=None,
    validation_freq=1000,
    validation_episodes=50,
    checkpoint_freq=2000,
    latency_preset="paper",  # the paper's network and inputs (two 512 px cameras): latency needs no training
    latency_diffusion_preset="paper",
    latency_image_size=512,
    latency_decisions=50,
    scaling_tasks=(DIAMOND, CROSS, CONTOUR),
    scaling_demonstrations=(50, 100, 200, 400, 800),
    scaling_seeds=(0, 1),
    ablation_preset=replace(CPU, name="cpu_cvae").with_policy(use_vae=True),  # the cpu preset with the paper's CVAE
    # 9 ablation runs + 2 sparse-reward runs of 1.2e4 chunks (half the zoo section's; at 6,000 no variant had left
    # its BC, results/README.md; the demo's Contour models reach 88.9% +- 6.0% at 1.2e4); 24 evaluations each, the
    # last 5 (20%) the final window
    ablation_timesteps=12_000,
    ablation_validation_freq=500,
    ablation_validation_episodes=20,
    final_window=5,
    sparse_seeds=PAPER_SEEDS,  # a single seed's +3 points were within noise (results/README.md, sparse_reward/)
    # Square's episodes are long (up to 500 steps of robosuite): 50 episodes every 1,000 chunks took ~2/3 of its
    # PAC-ACT time; 30 every 6,000 is the schedule of its measured demo (results/SquareAssembly-v0/demo_c4/)
    task_validation={SQUARE: (6000, 30)},
)

# The paper's scale (a GPU job): 800 demonstrations, ACT and Diffusion Policy 200k BC steps on two 512 px cameras,
# PAC-ACT with zoo_configs/pac_ppo.yml (16 envs, 4e4 chunks x c=8 = 3.2e5 steps), seeds 22/32/42, 150 test episodes;
# ablations up to 154k control steps (1.925e4 chunks).
PAPER = Budget(
    name="paper",
    zoo_config="pac_ppo.yml",
    tasks=(CONTOUR, DIAMOND, CROSS, SQUARE),
    pretrain_presets={CONTOUR: "paper", DIAMOND: "paper", CROSS: "paper", SQUARE: "paper"},
    demonstrations=800,
    pretrain_steps=None,
    diffusion_preset="paper",
    pacact_timesteps=None,
    validation_freq=1000,
    validation_episodes=50,
    checkpoint_freq=2000,
    latency_preset="paper",
    latency_diffusion_preset="paper",
    latency_image_size=512,
    latency_decisions=500,
    scaling_tasks=(DIAMOND, CROSS, CONTOUR),
    scaling_demonstrations=(50, 100, 200, 400, 800),
    scaling_seeds=(0, 1, 2),
    ablation_preset="paper",
    ablation_timesteps=19_250,
    ablation_validation_freq=500,
    ablation_validation_episodes=50,
)

BUDGETS: dict[str, Budget] = {b.name: b for b in (TINY, CPU_BUDGET, PAPER)}


def get_budget(budget: str | Budget) -> Budget:
    """A budget by name (or the budget itself), validated.

    :raises ValueError: on an unknown name or a bad setting.
    """
    if isinstance(budget, Budget):
        return budget.validate()
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r}; known: {sorted(BUDGETS)}")
    return BUDGETS[budget].validate()
