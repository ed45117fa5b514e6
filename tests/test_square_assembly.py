"""SquareAssembly-v0: env API, seeding, the scripted expert, a LeRobotDataset round trip, zoo sections and a tiny
PAC-ACT learn() (offline, small)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the ids, sets MUJOCO_GL before MuJoCo loads)
import pytest
from pacact_envs.square_assembly import SquareAssemblyEnv, SquareAssemblyExpert

ENV_ID = "SquareAssembly-v0"
IMAGE_SIZE = 32


@pytest.fixture(scope="module")
def env():
    """The registered env with both cameras at a small size, the nut pose in the observation."""
    env = gym.make(ENV_ID, image_size=IMAGE_SIZE, environment_state=True, render_mode="rgb_array", render_size=48)
    yield env
    env.close()


@pytest.fixture(scope="module")
def state_env():
    env = SquareAssemblyEnv(cameras=())
    yield env
    env.close()


def test_registration_and_spaces(env):
    assert env.spec.max_episode_steps == 500
    base = env.unwrapped
    assert base.control_dt == pytest.approx(0.05) and env.metadata["render_fps"] == 20
    spaces = env.observation_space.spaces
    assert spaces["observation.state"].shape == (9,) and spaces["observation.state"].dtype == np.float32
    assert spaces["observation.environment_state"].shape == (7,)
    for cam in ("agentview", "eye_in_hand"):
        assert spaces[f"observation.images.{cam}"].shape == (IMAGE_SIZE, IMAGE_SIZE, 3)
    assert env.action_space.shape == (7,) and np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for cam in ("agentview", "eye_in_hand"):
        image = obs[f"observation.images.{cam}"]
        assert image.dtype == np.uint8 and image.std() > 5  # a rendered scene, not a blank frame
    assert set(info) >= {"force_torque", "f_total", "is_success", "n_regions_touched"}
    assert info["force_torque"].shape == (6,) and info["n_regions_touched"] == 0 and not info["is_success"]
    frame = env.render()
    assert frame.shape == (48, 48, 3) and frame.dtype == np.uint8


def test_check_env(env, state_env):
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's advice about image spaces / normalisation
        gym_check_env(env.unwrapped, skip_render_check=False)
        sb3_check_env(env.unwrapped, warn=False)
        sb3_check_env(state_env, warn=False)


def _rollout(env, seed: int | None, steps: int = 8) -> list[dict]:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(123)
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-1, 1, size=7).astype(np.float32))
        out.append(obs)
    return out


def test_seeded_resets_reproduce(state_env):
    base = state_env
    base.reset(seed=11)
    nut_11 = base.nut_position
    a = _rollout(base, seed=7)
    b = _rollout(base, seed=7)  # same seed, after a different episode: the same episode again
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x["observation.state"], y["observation.state"])
    base.reset(seed=7)
    nut_7 = base.nut_position
    base.reset(seed=7)
    np.testing.assert_array_equal(nut_7, base.nut_position)
    assert np.linalg.norm(nut_7[:2] - nut_11[:2]) > 1e-4  # another seed, another nut placement
    # Unseeded resets continue the seeded stream deterministically.
    base.reset(seed=3)
    base.reset()
    first = base.nut_position
    base.reset(seed=3)
    base.reset()
    np.testing.assert_array_equal(first, base.nut_position)


def test_images_upright_and_render_skipping(env):
    base = env.unwrapped
    obs, _ = env.reset(seed=1)
    image = obs["observation.images.agentview"].astype(float)
    # agentview looks down on the table from the front: the white table fills the bottom, not the top.
    assert image[-8:].mean() > image[:4].mean()
    base.render_observations = False
    try:
        skipped, *_ = env.step(np.zeros(7, np.float32))
    finally:
        base.render_observations = True
    np.testing.assert_array_equal(skipped["observation.images.agentview"], obs["observation.images.agentview"])
    assert skipped["observation.images.agentview"] is not obs["observation.images.agentview"]


def test_expert_succeeds(state_env):
    env = gym.wrappers.TimeLimit(state_env, max_episode_steps=500)
    for seed in (0, 1):
        expert = SquareAssemblyExpert(env, variability=1.0, seed=seed)
        obs, info = env.reset(seed=seed)
        expert.reset()
        progress, peak = [info["n_regions_touched"]], 0.0
        for _ in range(500):
            action = expert.act(obs)
            assert action.shape == (7,) and np.all(np.abs(action) <= 1)
            obs, reward, terminated, truncated, info = env.step(action)
            progress.append(info["n_regions_touched"])
            peak = max(peak, info["f_total"])
            if terminated or truncated:
                break
        assert terminated and info["is_success"] and reward == pytest.approx(1.0), f"seed {seed}"
        assert progress[-1] == 4 and np.all(np.diff(progress) >= 0)  # progress stages never go back
        assert np.isfinite(peak) and peak > 0.1  # the held nut and the contacts load the wrist sensor


def _expert_episode(env, seed: int) -> list[tuple[float, dict]]:
    """(reward, info) of every step of one seeded expert episode."""
    env = gym.wrappers.TimeLimit(env, max_episode_steps=500)
    expert = SquareAssemblyExpert(env, variability=1.0, seed=seed)
    obs, _ = env.reset(seed=seed)
    expert.reset()
    steps = []
    for _ in range(500):
        obs, reward, terminated, truncated, info = env.step(expert.act(obs))
        steps.append((reward, info))
        if terminated or truncated:
            break
    return steps


def test_shaped_reward_pays_each_stage_once(state_env):
    from pacact_envs.square_assembly import STAGE_NAMES, SquareRewardConfig

    sparse = _expert_episode(state_env, seed=3)
    # Sparse mode is robosuite's own reward: 0 on every step, 1 at success; no reward terms.
    assert [r for r, _ in sparse[:-1]] == [0.0] * (len(sparse) - 1) and sparse[-1][0] == pytest.approx(1.0)
    assert all("reward_terms" not in info for _, info in sparse)

    config = SquareRewardConfig(stage_bonus=(1.0, 2.0, 4.0, 8.0), success_bonus=16.0, time_coef=0.01)
    env = SquareAssemblyEnv(cameras=(), reward_mode="shaped", reward_config=config)
    try:
        shaped = _expert_episode(env, seed=3)
    finally:
        env.close()
    assert len(shaped) == len(sparse)  # the reward does not change the episode
    bonus_steps = [t for t, (_, info) in enumerate(shaped) if info["reward_terms"]["stage_bonus"] != 0]
    progress = [info["n_regions_touched"] for _, info in shaped]
    # Each stage pays its own bonus once, on the step it is first reached (stages stay reached afterwards).
    paid = sum(info["reward_terms"]["stage_bonus"] for _, info in shaped)
    assert paid == pytest.approx(sum(config.stage_bonus))
    first = [progress.index(k) for k in range(1, len(STAGE_NAMES) + 1)]
    assert sorted(set(first)) == bonus_steps
    assert sum(info["reward_terms"]["success"] for _, info in shaped) == pytest.approx(16.0)
    for reward, info in shaped:
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
        assert info["reward_terms"]["p_time"] == pytest.approx(-0.01)
        assert info["reward_terms"]["p_force"] == (-config.force_coef if info["f_total"] > 60 else 0.0)
        assert info["reward_terms"]["p_soft_force"] == (-config.soft_force_coef if info["f_total"] > 30 else 0.0)


def test_alignment_potential_telescopes_over_an_expert_episode():
    """align_coef: the alignment term's sum over an episode is align_coef * (phi at the end - phi at the start),
    and the expert, who inserts the nut, ends near phi's maximum 0."""
    from pacact_envs.square_assembly import SquareRewardConfig

    env = SquareAssemblyEnv(cameras=(), reward_mode="shaped", reward_config=SquareRewardConfig(align_coef=2.0))
    try:
        env.reset(seed=3)
        start = env.alignment_potential()
        shaped = _expert_episode(env, seed=3)
        end = env.alignment_potential()
    finally:
        env.close()
    assert shaped[-1][1]["is_success"] and -2.0 <= start < -0.5 and end > -0.2
    paid = sum(info["reward_terms"]["alignment"] for _, info in shaped)
    assert paid == pytest.approx(2.0 * (end - start))
    assert SquareRewardConfig().terms(np.zeros(4, bool), False, 0.0, alignment_gain=0.3)["alignment"] == 0.0


def test_shaped_reward_config():
    from pacact_envs.square_assembly import SquareRewardConfig

    config = SquareRewardConfig.make({"success_bonus": 3.0, "stage_bonus": [0, 1, 1, 1]})
    assert config.stage_bonus == (0.0, 1.0, 1.0, 1.0) and config.success_bonus == 3.0
    terms = config.terms(np.array([False, True, True, False]), success=False, f_total=70.0)
    assert terms["stage_bonus"] == 2.0 and terms["success"] == 0.0
    assert terms["p_soft_force"] == -config.soft_force_coef and terms["p_force"] == -config.force_coef
    with pytest.raises(ValueError, match="unknown reward_config"):
        SquareRewardConfig.make({"touch_reward": 1.0})
    with pytest.raises(ValueError, match="stage_bonus needs 4"):
        SquareRewardConfig(stage_bonus=(1.0, 1.0))
    with pytest.raises(ValueError, match="reward_mode"):
        SquareAssemblyEnv(cameras=(), reward_mode="dense")
    with pytest.raises(ValueError, match="reward_shaping"):
        SquareAssemblyEnv(cameras=(), reward_mode="shaped", reward_shaping=True)


def test_expert_needs_reset(state_env):
    with pytest.raises(RuntimeError, match="reset"):
        SquareAssemblyExpert(state_env).act()
    with pytest.raises(TypeError, match="SquareAssemblyEnv"):
        SquareAssemblyExpert(gym.make("CartPole-v1"))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cameras": ("frontview",)}, "unknown camera"),
        ({"cameras": "agentview"}, "tuple of camera names"),
        ({"cameras": ("agentview", "agentview")}, "repeat"),
        ({"image_size": 8}, "image_size"),
        ({"image_size": 84.0}, "image_size"),
        ({"image_size": True}, "image_size"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_constructor_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SquareAssemblyEnv(**kwargs)


def test_bad_actions(state_env):
    state_env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(7,\)"):
        state_env.step(np.zeros(6))
    with pytest.raises(ValueError, match=r"shape \(7,\)"):
        state_env.step(np.zeros((1, 7)))
    before = state_env.eef_position
    action = np.zeros(7)
    action[2] = np.nan
    obs, reward, terminated, truncated, info = state_env.step(action)
    assert truncated and not terminated and reward == 0.0
    assert info["invalid_action"] and "NaN" in info["truncation_reason"]
    np.testing.assert_array_equal(before, state_env.eef_position)  # nothing was simulated
    assert np.all(np.isfinite(obs["observation.state"]))


def test_dataset_round_trip(tmp_path, offline):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from pacact_envs.recording import record_dataset

    root = tmp_path / "square"
    summary = record_dataset(ENV_ID, 1, root, repo_id="test/square", image_size=IMAGE_SIZE, environment_state=True)
    assert summary.episodes == 1 and summary.fps == 20 and summary.frames < 500
    ds = LeRobotDataset("test/square", root=root)
    assert ds.fps == 20 and ds.num_episodes == 1 and len(ds) == summary.frames
    assert ds.meta.robot_type == "panda"
    assert sorted(ds.meta.video_keys) == ["observation.images.agentview", "observation.images.eye_in_hand"]
    assert ds.features["action"]["names"] == ["dx", "dy", "dz", "dax", "day", "daz", "gripper"]
    assert len(ds.features["observation.state"]["names"]) == 9
    item = ds[len(ds) - 1]
    for key, shape in [
        ("observation.state", (9,)),
        ("observation.environment_state", (7,)),
        ("observation.force", (6,)),
        ("action", (7,)),
        ("observation.images.agentview", (3, IMAGE_SIZE, IMAGE_SIZE)),
        ("observation.images.eye_in_hand", (3, IMAGE_SIZE, IMAGE_SIZE)),
    ]:
        assert tuple(item[key].shape) == shape, key
    assert "square peg" in item["task"]
    actions = np.stack(ds.hf_dataset["action"])
    assert np.all(np.abs(actions) <= 1) and actions[:, 6].min() < 0 < actions[:, 6].max()  # gripper opened/closed


def test_cli_collect_state_only(tmp_path, offline):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from pacact_sb3.cli import main

    root = tmp_path / "square"
    argv = ["collect", "--env", ENV_ID, "--episodes", "1", "--root", str(root), "--repo-id", "test/square"]
    assert main([*argv, "--cameras", "--environment-state", "--handle-state"]) == 0
    ds = LeRobotDataset("test/square", root=root)
    assert ds.meta.video_keys == [] and ds.fps == 20
    assert tuple(ds[0]["observation.environment_state"].shape) == (10,)
    assert ds.features["observation.environment_state"]["names"][7:] == [f"handle_minus_eef_{a}" for a in "xyz"]


def test_handle_state_appends_the_handle_relative_to_the_eef(offline):
    from lerobot.configs.types import FeatureType, PolicyFeature
    from pacact_envs.recording import record_dataset

    from pacact_sb3.lerobot_bridge import env_kwargs_from_features

    env = gym.make(ENV_ID, cameras=(), environment_state=True, handle_state=True)
    plain = gym.make(ENV_ID, cameras=(), environment_state=True)
    try:
        obs, _ = env.reset(seed=3)
        expert = SquareAssemblyExpert(env, seed=0)
        expert.reset()
        for _ in range(20):  # the arm moves towards the handle: the relative position changes
            state, u = obs["observation.environment_state"], env.unwrapped
            np.testing.assert_allclose(state[7:], u.handle_position - u.eef_position, atol=1e-6)
            obs, *_ = env.step(expert.act())
        np.testing.assert_array_equal(plain.reset(seed=3)[0]["observation.environment_state"],
                                      env.reset(seed=3)[0]["observation.environment_state"][:7])
    finally:
        env.close()
        plain.close()
    with pytest.raises(ValueError, match="environment_state"):
        gym.make(ENV_ID, cameras=(), handle_state=True)
    with pytest.raises(ValueError, match="handle_state needs a Square Assembly env"):
        record_dataset("MetalTouch-Contour-v0", 1, "unused", environment_state=True, handle_state=True)
    features = {"observation.state": PolicyFeature(type=FeatureType.STATE, shape=(9,)),
                "observation.environment_state": PolicyFeature(type=FeatureType.ENV, shape=(10,))}
    assert env_kwargs_from_features(features) == {"cameras": (), "environment_state": True, "handle_state": True}


def test_record_bad_camera(tmp_path):
    from pacact_envs.recording import record_dataset

    with pytest.raises(ValueError, match="agentview"):
        record_dataset(ENV_ID, 1, tmp_path / "ds", cameras=("front",))
    assert not (tmp_path / "ds").exists()


def test_zoo_square_sections_parse():
    from pathlib import Path

    from pacact_sb3 import PACPPO, ChunkStepWrapper
    from pacact_sb3.evaluation.rollout import default_max_steps
    from pacact_sb3.zoo import build_run

    configs = Path(__file__).resolve().parents[1] / "zoo_configs"
    paper = build_run(configs / "pac_ppo.yml", ENV_ID, algo_cls=PACPPO)
    assert paper.n_envs == 16 and paper.env_kwargs == {"cameras": ["agentview", "eye_in_hand"], "image_size": 84}
    assert paper.wrapper_specs == [("pacact_sb3.ChunkStepWrapper", {"n_action_steps": 8})]
    assert paper.algo_kwargs["learning_rate"](1.0) == pytest.approx(1e-6) and paper.algo_kwargs["n_epochs"] == 8
    cpu = build_run(configs / "pac_ppo_cpu.yml", ENV_ID, algo_cls=PACPPO)
    assert cpu.env_kwargs == {"cameras": [], "environment_state": True, "handle_state": True, "max_episode_steps": 256,
                              "reward_mode": "shaped"} and cpu.n_envs < 16
    assert cpu.algo_kwargs["normalize_values"] and cpu.algo_kwargs["cut_short"] == "executed"
    assert cpu.algo_kwargs["critic_warmup_steps"] == 4096 and cpu.n_timesteps == 4096 + 24_000  # warm-up + 2.4e4
    assert cpu.wrapper_specs == [("pacact_sb3.ChunkStepWrapper", {"n_action_steps": 4})]  # measured, not the paper's
    assert paper.policy_kwargs["log_std_init"] == -3.0  # paper: delta actions, in action units
    assert cpu.policy_kwargs["log_std_init"] == -2.5 and cpu.policy_kwargs["noise_space"] == "normalized"
    for run in (paper, cpu):
        assert run.algo_kwargs["beta1"] == 3.0 and run.algo_kwargs["beta2"] == 2.0
    env = cpu.env_wrapper(gym.make(ENV_ID, **cpu.env_kwargs))
    assert isinstance(env, ChunkStepWrapper) and env.action_space.shape == (7 * env.n_action_steps,)
    assert env.spec.max_episode_steps == 256 and env.observation_space["observation.environment_state"].shape == (10,)
    env.close()
    assert default_max_steps(ENV_ID) == 500 and default_max_steps("MetalTouch-Contour-v0") == 600


def test_tiny_learn(tmp_path, capsys):
    """A tiny PAC-ACT run on Square learns, evaluates at Square's horizon, and square_diagnosis.py rl-mechanism
    reads its tensorboard log (the β1 term's KL to π_old, the distance d to the BC)."""
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from tiny_act import STATE_ONLY, load_benchmark, make_tiny_checkpoint

    from pacact_sb3 import PACPPO, ChunkStepWrapper
    from pacact_sb3.evaluation.rollout import evaluate
    from pacact_sb3.evaluation.runners import SB3Runner

    torch.set_num_threads(1)
    ckpt = make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY, state_dim=9, env_dim=7,
                                action_dim=7)
    venv = make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs=STATE_ONLY,
                        wrapper_class=ChunkStepWrapper, wrapper_kwargs={"n_action_steps": 8})
    model = PACPPO("ACTPolicy", venv, n_steps=8, batch_size=16, n_epochs=1, seed=0,
                   tensorboard_log=str(tmp_path / "logs/pac_ppo/SquareAssembly-v0_s0/tb"),
                   policy_kwargs={"pretrained_path": str(ckpt), "log_std_init": -3.0})
    assert model.policy.log_std.detach().eq(-3.0).all() and model.action_space.shape == (56,)
    before = model.policy.actor.act.action_head.weight.detach().clone()
    model.learn(total_timesteps=32)  # 32 chunks x 8 = 256 control steps: two updates, the first one logged
    assert model.num_timesteps == 32
    assert not torch.equal(before, model.policy.actor.act.action_head.weight)
    result = evaluate(SB3Runner(model), ENV_ID, seeds=[0], episodes=1, progress=False)
    assert result.max_steps == 500 and result.episodes[0].steps <= 500  # Square's horizon, not Metal Touch's 600
    venv.close()
    capsys.readouterr()
    load_benchmark("square_diagnosis").rl_mechanism(str(tmp_path / "logs"), 8, kl=True)
    run, update, distance = capsys.readouterr().out.splitlines()
    assert run.startswith("SquareAssembly-v0_s0: 32 chunks, no episode finished yet")
    assert update.startswith("  KL to π_old per quarter of the updates ") and "nan" not in update
    assert float(distance.split()[-1]) > 0  # the one update moved the mean away from the frozen baseline


def test_square_diagnosis_stages_counts_failures_by_the_last_stage_reached(tmp_path, capsys):
    """benchmarks/square_diagnosis.py stages: both evaluation formats (a demo eval_*.json, pacact eval's
    results.json), failures binned by the stages they reached, successes apart."""
    import json
    import sys

    from tiny_act import load_benchmark

    diagnosis = load_benchmark("square_diagnosis")
    episodes = [{"success": s, "regions": r} for s, r in [(True, 4), (False, 2), (False, 2), (False, 0), (False, 3)]]
    (tmp_path / "demo.json").write_text(json.dumps({"policy": "BC", "episodes": episodes}))
    (tmp_path / "results.json").write_text(json.dumps({"DP": {"episodes": 5, "per_episode": episodes[:2]}}))
    sys.argv = ["square_diagnosis.py", "stages", str(tmp_path / "demo.json"), str(tmp_path / "results.json")]
    diagnosis.main()
    rows = {line.split()[0]: line.split()[1:] for line in capsys.readouterr().out.splitlines()[1:]}
    assert rows["BC"] == ["1/5", "1", "/", "0", "/", "2", "/", "1"]
    assert rows["DP"] == ["1/2", "0", "/", "0", "/", "1", "/", "0"]


def test_square_diagnosis_overlap_counts_episodes_by_how_many_evaluations_fail_them(tmp_path, capsys):
    """benchmarks/square_diagnosis.py overlap: episodes failed by k of the evaluations, beside the independent
    (Poisson-binomial) expectation; evaluations of other episodes are refused."""
    import json
    import sys

    from tiny_act import load_benchmark

    diagnosis = load_benchmark("square_diagnosis")
    outcomes = {"a": [False, False, True, True], "b": [False, False, True, True]}  # the same two failures
    for name, success in outcomes.items():
        episodes = [{"seed": i, "success": ok} for i, ok in enumerate(success)]
        (tmp_path / f"{name}.json").write_text(json.dumps({"policy": name, "episodes": episodes}))
    sys.argv = ["square_diagnosis.py", "overlap", str(tmp_path / "a.json"), str(tmp_path / "b.json")]
    diagnosis.main()
    rows = {int(line.split()[2]): line.split()[3:] for line in capsys.readouterr().out.splitlines()[2:]}
    assert rows == {0: ["2", "1.0"], 1: ["0", "2.0"], 2: ["2", "1.0"]}  # independent at 1/2: 1/4, 1/2, 1/4 of 4
    (tmp_path / "b.json").write_text(json.dumps({"policy": "b", "episodes": [{"seed": 9, "success": True}]}))
    with pytest.raises(SystemExit, match="same test episodes"):
        diagnosis.main()


def test_square_diagnosis_trace_prints_each_failure_every_n_steps(tmp_path, capsys):
    """benchmarks/square_diagnosis.py trace: a failed validation episode (an untrained tiny ACT fails all 500 steps)
    printed every ``every`` steps, with the state the failure analysis reads."""
    import torch
    from tiny_act import STATE_ONLY, load_benchmark, make_tiny_checkpoint

    torch.set_num_threads(1)
    diagnosis = load_benchmark("square_diagnosis")
    ckpt = make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY, state_dim=9, env_dim=7, action_dim=7)
    diagnosis.trace(str(ckpt), 1, every=125)
    lines = capsys.readouterr().out.splitlines()
    header = next(line for line in lines if line.startswith("episode"))
    steps = [line for line in lines if line.startswith("  step")]
    assert header.startswith("episode 0: stage ") and header.endswith("steps 500")
    assert [int(line.split()[1].rstrip(":")) for line in steps] == [0, 125, 250, 375]
    assert all("nut height" in line and "peg axis" in line for line in steps)
