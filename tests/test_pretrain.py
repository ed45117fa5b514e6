"""Behaviour cloning through LeRobot: tiny runs on tiny recorded datasets, offline."""

import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import asdict, replace

os.environ["HF_HUB_OFFLINE"] = "1"  # before huggingface_hub is imported: any download attempt fails loudly

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
from lerobot.policies.act.modeling_act import ACTPolicy
from lerobot.policies.factory import make_pre_post_processors
from pacact_envs.recording import record_dataset
from safetensors.torch import load_file

from pacact_sb3.cli import main
from pacact_sb3.diffusion import diffusion_available, get_diffusion_preset, pretrain_diffusion
from pacact_sb3.lerobot_bridge import (
    env_kwargs_from_features,
    load_act_checkpoint,
    observation_to_batch,
    policy_features_from_dataset,
)
from pacact_sb3.pretrain import (
    PRESETS,
    PretrainPreset,
    check_dataset_matches_env,
    get_preset,
    pretrain,
    training_dir,
)

ENV_ID = "MetalTouch-Contour-v0"


@pytest.fixture(scope="module")
def state_dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("data") / "state"
    record_dataset(ENV_ID, 2, root, cameras=(), environment_state=True)
    return root


@pytest.fixture(scope="module")
def image_dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("data") / "images"
    record_dataset(ENV_ID, 1, root, image_size=32)
    return root


def _training_step(out_dir) -> int:
    state = training_dir(out_dir) / "checkpoints" / "last" / "training_state" / "training_step.json"
    return json.loads(state.read_text())["step"]


def _act_in_env(checkpoint) -> np.ndarray:
    """One real env step driven by the checkpoint through its processors, as evaluation runs it."""
    policy, preprocessor, postprocessor = load_act_checkpoint(checkpoint)
    env = gym.make(ENV_ID, **env_kwargs_from_features(policy.config.input_features))
    try:
        obs, _ = env.reset(seed=0)
        policy.reset()
        action = postprocessor(policy.select_action(preprocessor(observation_to_batch(obs))))
        action = action.squeeze(0).numpy()
        env.step(action)
    finally:
        env.close()
    return action


def test_tiny_pretrain_writes_a_lerobot_checkpoint(state_dataset, tmp_path):
    out = pretrain(state_dataset, tmp_path / "act", preset="tiny", steps=2, progress=False)
    for name in ("config.json", "model.safetensors", "policy_preprocessor.json", "policy_postprocessor.json"):
        assert (out / name).is_file()
    # LeRobot's own loaders, offline.
    policy = ACTPolicy.from_pretrained(out)
    assert not policy.config.pretrained_backbone_weights
    assert set(policy.config.input_features) == {"observation.state", "observation.environment_state"}
    preprocessor, _ = make_pre_post_processors(policy.config, pretrained_path=str(out))
    normalizer = next(s for s in preprocessor.steps if type(s).__name__ == "NormalizerProcessorStep")
    meta = LeRobotDatasetMetadata("local/state", root=state_dataset)
    np.testing.assert_allclose(np.asarray(normalizer.stats["action"]["mean"]), meta.stats["action"]["mean"], rtol=1e-6)
    assert "observation.environment_state" in normalizer.stats  # ENV is normalised too

    action = _act_in_env(out)
    assert action.shape == (6,) and np.all(np.isfinite(action))
    info = json.loads((out / "pretrain_info.json").read_text())
    assert info["steps"] == 2 and info["seed"] == 0
    assert info["cpu_capability"] == torch.backends.cpu.get_cpu_capability()  # what rebuilds it bit for bit
    assert list((training_dir(out) / "logs").glob("events.out.tfevents.*"))


def test_tiny_pretrain_on_cameras(image_dataset, tmp_path):
    out = pretrain(image_dataset, tmp_path / "act", preset="tiny", steps=1, progress=False)
    config = ACTPolicy.from_pretrained(out).config
    assert config.input_features["observation.images.front"].shape == (3, 32, 32)
    assert "observation.force" not in config.input_features  # data, never an input
    assert _act_in_env(out).shape == (6,)


def test_resume_continues_the_step_count(state_dataset, tmp_path):
    out = tmp_path / "act"
    pretrain(state_dataset, out, preset="tiny", steps=2, progress=False)
    assert _training_step(out) == 2
    shutil.rmtree(out)  # as if the run had crashed before its final checkpoint
    with pytest.raises(FileExistsError, match="resume=True"):
        pretrain(state_dataset, out, preset="tiny", steps=4, progress=False)
    pretrain(state_dataset, out, preset="tiny", steps=4, resume=True, progress=False)
    assert _training_step(out) == 4
    assert json.loads((out / "pretrain_info.json").read_text())["steps"] == 4
    assert len(list((training_dir(out) / "checkpoints").iterdir())) == 2  # the newest one and ``last``


def test_a_learning_rate_schedule_resumes_where_it_stopped(state_dataset, tmp_path, monkeypatch):
    import pacact_sb3.pretrain as module

    cosine = {"type": "cosine_decay_with_warmup", "num_warmup_steps": 0, "num_decay_steps": 4, "peak_lr": 1e-3,
              "decay_lr": 1e-5}
    preset = replace(PRESETS["tiny"], name="tiny_cosine", save_freq=2, scheduler=cosine)
    whole = pretrain(state_dataset, tmp_path / "whole", preset=preset, steps=4, progress=False)
    save = module._save_training_checkpoint

    def crash_after_step_2(train_dir, step, *args):
        save(train_dir, step, *args)
        raise KeyboardInterrupt  # the run killed right after its step-2 checkpoint

    monkeypatch.setattr(module, "_save_training_checkpoint", crash_after_step_2)
    with pytest.raises(KeyboardInterrupt):
        pretrain(state_dataset, tmp_path / "resumed", preset=preset, steps=4, progress=False)
    monkeypatch.setattr(module, "_save_training_checkpoint", save)
    resumed = pretrain(state_dataset, tmp_path / "resumed", preset="tiny", steps=4, resume=True, progress=False)

    def final_lr(out):
        groups = training_dir(out) / "checkpoints" / "last" / "training_state" / "optimizer_param_groups.json"
        return json.loads(groups.read_text())[0]["lr"]

    assert final_lr(whole) == pytest.approx(1e-5 + (1e-3 - 1e-5) * 0.5 * (1 + np.cos(np.pi * 4 / 4)))  # decayed
    assert final_lr(resumed) == final_lr(whole)
    a, b = load_file(whole / "model.safetensors"), load_file(resumed / "model.safetensors")
    assert all(torch.equal(a[k], b[k]) for k in a)  # the resumed run took the same steps at the same rates
    constant = pretrain(state_dataset, tmp_path / "constant", preset=replace(preset, scheduler=None), steps=4,
                        progress=False)
    assert final_lr(constant) == 1e-3


def test_an_unknown_scheduler_is_refused_by_name(state_dataset, tmp_path):
    preset = replace(PRESETS["tiny"], scheduler={"type": "cosine_forever"})
    with pytest.raises(ValueError, match="scheduler type 'cosine_forever' is not one of LeRobot's"):
        pretrain(state_dataset, tmp_path / "act", preset=preset, progress=False)
    assert not (tmp_path / "act").exists()
    with pytest.raises(ValueError, match="unexpected keyword argument 'peak'"):
        get_preset(replace(preset, scheduler={"type": "cosine_decay_with_warmup", "peak": 1e-4}))
    with pytest.raises(ValueError, match="learning-rate schedule"):
        replace(PRESETS["tiny"], scheduler={"type": "diffuser"}).lerobot_train_flags()


@pytest.mark.skipif(not diffusion_available(), reason="LeRobot's diffusion extra (diffusers) is not installed")
def test_diffusion_pretraining_resumes_and_overwrites_as_act_does(state_dataset, tmp_path, capsys):
    """`pacact pretrain --policy diffusion` takes --resume and --overwrite as the ACT trainer does, and a run resumed
    after 2 of 4 steps ends with the weights of the uninterrupted run."""
    flags = ["pretrain", "--policy", "diffusion", "--preset", "tiny", "--dataset", str(state_dataset)]
    whole, resumed = tmp_path / "whole", tmp_path / "resumed"
    assert main([*flags, "--out", str(whole), "--steps", "4"]) == 0
    assert main([*flags, "--out", str(resumed), "--steps", "2"]) == 0
    assert main([*flags, "--out", str(resumed), "--steps", "4", "--resume"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main([*flags, "--out", str(resumed), "--steps", "4", "--resume", "--overwrite", "--seed", "5"]) == 0
    assert _training_step(resumed) == 4 and json.loads((resumed / "pretrain_info.json").read_text())["steps"] == 4
    a, b = load_file(whole / "model.safetensors"), load_file(resumed / "model.safetensors")
    assert all(torch.equal(a[k], b[k]) for k in a)  # the recorded seed, data order and noise stream went on
    assert main([*flags, "--out", str(resumed), "--steps", "2", "--overwrite"]) == 0  # a fresh start
    assert _training_step(resumed) == 2


@pytest.fixture(scope="module")
def progress_state_dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("data") / "progress"
    record_dataset(ENV_ID, 1, root, cameras=(), environment_state=True, progress_state=True)
    return root


@pytest.mark.parametrize("policy", ["act", "diffusion"])
def test_resume_on_a_dataset_with_other_inputs_is_refused(policy, state_dataset, progress_state_dataset, tmp_path):
    """Resuming on a dataset whose environment state is longer names both inputs and keeps the interrupted run's
    checkpoint."""
    train = pretrain if policy == "act" else pretrain_diffusion
    out = tmp_path / policy
    train(state_dataset, out, preset="tiny", steps=1, progress=False)
    shutil.rmtree(out)  # interrupted before its final checkpoint
    with pytest.raises(ValueError, match=r"environment_state': \(\d+,\).*resume on the dataset"):
        train(progress_state_dataset, out, preset="tiny", steps=2, resume=True, progress=False)
    assert _training_step(out) == 1 and not out.exists()


def test_resume_without_checkpoint_starts_from_scratch(state_dataset, tmp_path):
    out = pretrain(state_dataset, tmp_path / "act", preset="tiny", steps=2, resume=True, progress=False)
    assert _training_step(out) == 2


def test_existing_out_dir_is_never_overwritten(state_dataset, tmp_path):
    out = tmp_path / "act"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        pretrain(state_dataset, out, preset="tiny", progress=False)
    assert (out / "keep.txt").read_text() == "mine"


def test_missing_dataset_raises(tmp_path):
    missing = tmp_path / "no_such_dataset"
    with pytest.raises(FileNotFoundError, match=re.escape(str(missing))):
        pretrain(missing, tmp_path / "act", preset="tiny")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="not a LeRobot dataset"):
        pretrain(tmp_path / "empty", tmp_path / "act", preset="tiny")


def test_dataset_env_mismatch_names_the_key(state_dataset, image_dataset, tmp_path):
    state_meta = LeRobotDatasetMetadata("local/state", root=state_dataset)
    check_dataset_matches_env(state_meta, ENV_ID, {"cameras": (), "environment_state": True})
    with pytest.raises(ValueError, match="observation.environment_state"):
        check_dataset_matches_env(state_meta, ENV_ID, {"cameras": ()})
    with pytest.raises(ValueError, match="observation.images.front"):
        check_dataset_matches_env(state_meta, ENV_ID, {"environment_state": True})
    image_meta = LeRobotDatasetMetadata("local/images", root=image_dataset)
    check_dataset_matches_env(image_meta, ENV_ID, {"image_size": 32})
    with pytest.raises(ValueError, match=r"'observation.images.front'.*\(3, 32, 32\).*\(3, 48, 48\)"):
        check_dataset_matches_env(image_meta, ENV_ID, {"image_size": 48})
    with pytest.raises(ValueError, match="'task'"):
        check_dataset_matches_env(image_meta, "MetalTouch-Diamond-v0", {"image_size": 32})
    # pretrain checks before any training: nothing is written.
    with pytest.raises(ValueError, match="observation.environment_state"):
        pretrain(state_dataset, tmp_path / "act", preset="tiny", env_id=ENV_ID, env_kwargs={"cameras": ()})
    assert not (tmp_path / "act").exists() and not training_dir(tmp_path / "act").exists()


def test_preset_inputs_must_leave_act_an_image_or_environment_state(state_dataset, tmp_path):
    with pytest.raises(ValueError, match="at least one camera or 'observation.environment_state'"):
        pretrain(state_dataset, tmp_path / "act", preset="paper")  # paper: cameras only, none recorded


def test_unknown_preset_raises(state_dataset, tmp_path):
    with pytest.raises(ValueError, match="unknown pretrain preset 'huge'.*cpu"):
        pretrain(state_dataset, tmp_path / "act", preset="huge")
    with pytest.raises(ValueError, match="steps"):
        pretrain(state_dataset, tmp_path / "act", preset="tiny", steps=0)


def test_presets_follow_the_paper():
    paper, cpu = get_preset("paper"), PRESETS["cpu"]
    assert [paper.policy_value(k) for k in ("vision_backbone", "n_encoder_layers", "dim_model")] == ["resnet18", 4, 256]
    assert [paper.policy_value(k) for k in ("chunk_size", "n_action_steps", "use_vae")] == [100, 10, True]
    assert (paper.steps, paper.images) == (200_000, True)
    config = cpu.act_config({}, {})  # the overrides reach LeRobot's config; the rest is LeRobot's default
    assert (config.dim_model, config.dim_feedforward, config.use_vae, config.optimizer_lr) == (256, 1024, False, 1e-4)
    assert (config.chunk_size, config.n_action_steps, config.n_heads, config.kl_weight) == (100, 10, 8, 10.0)
    for preset in PRESETS.values():
        assert preset.policy_value("pretrained_backbone_weights") is None  # never a download
        preset.act_config({}, {})  # a valid ACTConfig (features are checked by the policy, not the config)


def test_cpu_k20_preset_is_the_cpu_preset_with_a_short_chunk():
    cpu, k20 = PRESETS["cpu"], get_preset("cpu_k20")
    assert [k20.policy_value(k) for k in ("chunk_size", "n_action_steps")] == [20, 10] and k20.steps == 2_500
    differs = {k for k, v in vars(k20).items() if vars(cpu)[k] != v}
    assert differs == {"name", "policy", "steps", "save_freq"} and k20.policy == {**cpu.policy, "chunk_size": 20}


def test_square_cpu_decays_its_rate_over_its_own_steps():
    square = get_preset("square_cpu")
    assert (square.steps, square.episodes, square.policy_value("chunk_size")) == (12_000, 600, 20)
    assert square.scheduler["type"] == "cosine_decay_with_warmup"
    assert square.scheduler["num_decay_steps"] == square.steps  # the rate reaches decay_lr at the last step


def test_square_cpu_24k_is_square_cpu_trained_twice_as_long():
    square, long = get_preset("square_cpu"), get_preset("square_cpu_24k")
    differs = {k for k, v in vars(long).items() if vars(square)[k] != v}
    assert differs == {"name", "steps", "scheduler"} and long.steps == 24_000
    assert long.scheduler == {**square.scheduler, "num_decay_steps": long.steps}


def test_an_unknown_act_override_is_refused_by_name(state_dataset, tmp_path):
    typo = PRESETS["tiny"].with_policy(dim_modle=64)
    for build in (lambda: typo.act_config({}, {}), typo.lerobot_train_flags, lambda: typo.policy_value("dim_model"),
                  lambda: pretrain(state_dataset, tmp_path / "act", preset=typo)):
        with pytest.raises(ValueError, match="'dim_modle' is not a field of LeRobot's ACTConfig"):
            build()
    with pytest.raises(ValueError, match="'device' is set from the dataset"):
        PRESETS["tiny"].with_policy(device="cuda").act_config({}, {})
    assert not (tmp_path / "act").exists()


def test_diffusion_presets_are_overrides_of_lerobots_config():
    cpu = get_diffusion_preset("cpu")
    config = cpu.diffusion_config({}, {})
    assert (config.horizon, config.n_action_steps, config.down_dims, config.noise_scheduler_type) == (
        16, 8, (64, 128, 256), "DDIM")
    assert config.use_group_norm and config.pretrained_backbone_weights is None and config.kernel_size == 5
    assert cpu.policy_value("num_train_timesteps") == 100  # LeRobot's default
    with pytest.raises(ValueError, match="'horizn' is not a field of LeRobot's DiffusionConfig"):
        get_diffusion_preset(cpu.with_policy(horizn=32))
    paper = get_diffusion_preset("paper")
    assert paper.scheduler_config() == paper.diffusion_config({}, {}).get_scheduler_preset()  # lerobot-train's
    assert cpu.scheduler_config() == paper.scheduler_config()  # a constant rate left the final model to chance


def test_a_checkpoint_of_the_earlier_flat_preset_layout_resumes_with_the_same_act_config():
    flat = {"name": "cpu", "images": False, "environment_state": True, "steps": 300, "episodes": 30,
            "batch_size": 32, "lr": 1e-4, "lr_backbone": 1e-4, "weight_decay": 1e-4, "grad_clip_norm": 10.0,
            "chunk_size": 100, "n_action_steps": 10, "temporal_ensemble_coeff": None, "vision_backbone": "resnet18",
            "pretrained_backbone_weights": None, "dim_model": 256, "n_heads": 8, "dim_feedforward": 1024,
            "n_encoder_layers": 4, "n_decoder_layers": 1, "use_vae": False, "latent_dim": 32,
            "n_vae_encoder_layers": 4, "kl_weight": 10.0, "dropout": 0.1, "num_workers": 0, "cache_items": True,
            "log_freq": 10, "save_freq": 100}  # what a training checkpoint recorded before the overrides
    cpu = PRESETS["cpu"]
    assert PretrainPreset.from_record(flat).act_config({}, {}) == cpu.act_config({}, {})
    assert PretrainPreset.from_record(json.loads(json.dumps(asdict(cpu)))) == cpu


def test_tiny_pretrain_on_progress_state_runs_in_the_env_it_was_recorded_in(tmp_path):
    from pacact_sb3.evaluation.runners import LeRobotACTRunner

    root = tmp_path / "diamond"
    record_dataset("MetalTouch-Diamond-v0", 1, root, cameras=(), environment_state=True, progress_state=True)
    names = LeRobotDatasetMetadata("local/diamond", root=root).features["observation.environment_state"]["names"]
    assert names == ["x", "y", "z", "touched_far", "touched_left", "touched_near", "touched_right"]
    out = pretrain(root, tmp_path / "act", preset="tiny", steps=1, progress=False)
    runner = LeRobotACTRunner(out)
    assert runner.env_kwargs() == {"cameras": (), "environment_state": True, "progress_state": True}
    env = gym.make("MetalTouch-Diamond-v0", **runner.env_kwargs())
    try:
        runner.check_env(env)
        obs, _ = env.reset(seed=0)
        action, decided = runner.act(obs)
        assert decided and action.shape == (6,) and np.all(np.isfinite(action))
    finally:
        env.close()


def test_pretrain_is_lerobot_train_bit_for_bit(state_dataset, tmp_path):
    """Same preset, dataset and seed: LeRobot's trainer and ``pretrain`` give the same weights (the state-only
    Contour BC gap of 72.7% vs 100% was ``dim_model`` 256 vs LeRobot's default 512, not the loop)."""
    # dropout: the RNG streams must agree
    preset = replace(PRESETS["tiny"], images=False, steps=3).with_policy(dropout=0.1)
    ours = pretrain(state_dataset, tmp_path / "ours", preset=preset, seed=3, num_threads=1, progress=False)
    theirs = tmp_path / "theirs"
    command = [sys.executable, "-c", "from lerobot.scripts.lerobot_train import main; main()",
               "--dataset.repo_id=local/state", f"--dataset.root={state_dataset}", "--policy.device=cpu",
               "--policy.push_to_hub=false", "--wandb.enable=false", f"--output_dir={theirs}", "--seed=3",
               f"--save_freq={preset.steps}", *preset.lerobot_train_flags()]
    done = subprocess.run(command, capture_output=True, text=True,
                          env={**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    a = load_file(ours / "model.safetensors")
    b = load_file(theirs / "checkpoints" / "last" / "pretrained_model" / "model.safetensors")
    assert a.keys() == b.keys()
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)
    untrained = ACTPolicy(preset.act_config(*_features(state_dataset)))  # the runs did move the weights
    assert any(not torch.equal(a[k], v) for k, v in untrained.state_dict().items() if k in a)
    with pytest.raises(ValueError, match="clips"):
        replace(preset, grad_clip_norm=1.0).lerobot_train_flags()


def _features(dataset_root):
    meta = LeRobotDatasetMetadata("local/state", root=dataset_root)
    return policy_features_from_dataset(meta.features, images=False, environment_state=True)


def test_observation_to_batch_matches_lerobot_env_preprocessing():
    from lerobot.envs.utils import preprocess_observation

    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, size=(8, 10, 3), dtype=np.uint8)
    state = rng.standard_normal(6).astype(np.float32)
    batch = observation_to_batch({"observation.images.front": image, "observation.state": state})
    reference = preprocess_observation({"pixels": {"front": image}, "agent_pos": state})
    assert batch["observation.images.front"].shape == (1, 3, 8, 10)
    torch.testing.assert_close(batch["observation.images.front"], reference["observation.images.front"])
    torch.testing.assert_close(batch["observation.state"], reference["observation.state"])
    with pytest.raises(ValueError, match="uint8"):
        observation_to_batch({"observation.images.front": image.astype(np.float32)})


def test_act_runner_counts_its_decisions_as_lerobot_plans_them(state_ckpt):
    """A decision is a select_action call that plans a new chunk: pinned against LeRobot's own action queue."""
    from pacact_sb3.evaluation.runners import LeRobotACTRunner

    runner = LeRobotACTRunner(state_ckpt)
    env = gym.make(ENV_ID, **runner.env_kwargs())
    try:
        obs, _ = env.reset(seed=0)
        runner.reset()
        planned = []
        for _ in range(2 * runner.policy.config.n_action_steps + 1):
            empty = len(runner.policy._action_queue) == 0  # LeRobot refills it when empty (a new chunk)
            planned.append((empty, runner.act(obs)[1]))
        assert [d for _, d in planned] == [e for e, _ in planned] and sum(d for _, d in planned) == 3
    finally:
        env.close()
