"""Metal Touch env: API conformance, seeding, F/T physics, rewards, expert success and input validation.

Offline and fast: images are rendered only where they matter, at small sizes.
"""

from __future__ import annotations

# isort: off
import pacact_envs  # noqa: F401  (registers the env ids)

# isort: on
import re
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from pacact_envs import METAL_TOUCH_IDS
from pacact_envs.metal_touch import FORCE_RANGE, MetalTouchEnv, MetalTouchExpert, RewardConfig
from pacact_envs.metal_touch.env import HOME_QPOS
from pacact_envs.metal_touch.scene import REGION_NAMES
from pacact_envs.metal_touch.tasks import stop_position
from stable_baselines3.common.env_checker import check_env as sb3_check_env

ENV_IDS = sorted(METAL_TOUCH_IDS)
IMAGE_KEYS = ("observation.images.front", "observation.images.wrist")


def make(env_id: str = "MetalTouch-Diamond-v0", **kwargs) -> MetalTouchEnv:
    kwargs.setdefault("cameras", ())
    return gym.make(env_id, **kwargs).unwrapped


@pytest.fixture
def state_env():
    env = make()
    yield env
    env.close()


def run_expert(env: MetalTouchEnv, seed: int, variability: float = 1.0, stop_on_done: bool = True) -> list:
    """Roll out the expert; return the list of (obs, reward, terminated, truncated, info) steps."""
    obs, _ = env.reset(seed=seed)
    expert = MetalTouchExpert(env, variability=variability, seed=seed)
    expert.reset()
    steps = []
    for _ in range(400):
        obs, reward, terminated, truncated, info = env.step(expert.act(obs))
        steps.append((obs, reward, terminated, truncated, info))
        if truncated or (stop_on_done and terminated) or (not stop_on_done and not expert._path):
            break
    return steps


def drive_tip(env: MetalTouchEnv, expert: MetalTouchExpert, target: np.ndarray, n_steps: int) -> None:
    """Move the probe tip to a point above ``target`` in small IK steps (probe pointing down)."""
    for _ in range(n_steps):
        expert._q = expert._solve_ik(env.tip_position + 0.5 * (target - env.tip_position))
        env.step(expert._q)


def press(env: MetalTouchEnv, surface: np.ndarray, depth: float, max_hold: int = 40) -> tuple[dict, int]:
    """Hover above ``surface``, press to ``depth`` below it and hold until (nearly) static."""
    expert = MetalTouchExpert(env, variability=0.0, seed=0)
    expert.reset()
    drive_tip(env, expert, surface + [0.0, 0.0, 0.01], 15)
    for z in np.linspace(0.01, -depth, 12):
        expert._q = expert._solve_ik(surface + [0.0, 0.0, z])
        _, _, _, _, info = env.step(expert._q)
    for hold in range(max_hold):
        _, _, _, _, info = env.step(expert._q)
        if np.abs(env.data.qvel).max() < 1e-4:
            return info, hold
    return info, max_hold


def probe_contact_wrench(env: MetalTouchEnv) -> tuple[np.ndarray, np.ndarray]:
    """Sum of the contact forces on the probe (world frame) and their torque about the F/T site."""
    model, data = env.model, env.data
    force, torque, f6 = np.zeros(3), np.zeros(3), np.zeros(6)
    site = data.site_xpos[env._ft_site]
    for i in range(data.ncon):
        contact = data.contact[i]
        if env._probe_geom not in (contact.geom1, contact.geom2):
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        # f6 is in the contact frame (normal from geom1 to geom2) and acts on geom2.
        f_world = contact.frame.reshape(3, 3).T @ f6[:3]
        if contact.geom1 == env._probe_geom:
            f_world = -f_world
        force += f_world
        torque += np.cross(contact.pos - site, f_world)
    return force, torque


# ------------------------------------------------------------------------------------------ API checks
@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize(
    "kwargs", [{"cameras": ("front", "wrist"), "image_size": 32}, {"cameras": (), "environment_state": True}],
    ids=["images32", "state"],
)
def test_check_env(env_id: str, kwargs: dict) -> None:
    env = make(env_id, **kwargs)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            gym_check_env(env)
            sb3_check_env(env, warn=True)
        # Warnings about the (paper's) un-normalised joint-target action space and 32 px images are expected;
        # any warning about observations outside the space or bad dtypes is not.
        pattern = r"not within|dtype|precision|not equal|non-deterministic"
        bad = [str(w.message) for w in caught if re.search(pattern, str(w.message))]
        assert not bad, bad
        expected_keys = {"observation.state"} | (
            set(IMAGE_KEYS) if kwargs["cameras"] else {"observation.environment_state"}
        )
        assert set(env.observation_space.spaces) == expected_keys
    finally:
        env.close()


# ---------------------------------------------------------------------------------------------- seeding
def test_seeded_reset_reproduces_including_images() -> None:
    envs = [make("MetalTouch-Cross-v0", cameras=("front", "wrist"), image_size=32) for _ in range(2)]
    try:
        action = (HOME_QPOS + [0.1, -0.05, 0.05, 0.0, 0.1, 0.0]).astype(np.float32)
        results = []
        for env in envs:
            obs0, _ = env.reset(seed=7)
            obs1, reward, *_ = env.step(action)
            results.append((obs0, obs1, reward, env.part_position))
        (a0, a1, ra, pa), (b0, b1, rb, pb) = results
        for key in a0:
            np.testing.assert_array_equal(a0[key], b0[key], err_msg=key)
            np.testing.assert_array_equal(a1[key], b1[key], err_msg=key)
        assert ra == rb
        np.testing.assert_array_equal(pa, pb)
        # Images are not blank, and a reset of the same env with the same seed gives the same frame again.
        assert results[0][0]["observation.images.front"].std() > 1.0
        again, _ = envs[0].reset(seed=7)
        wrist = "observation.images.wrist"
        np.testing.assert_array_equal(again[wrist], results[0][0][wrist])
    finally:
        for env in envs:
            env.close()


def test_different_seeds_move_the_part(state_env: MetalTouchEnv) -> None:
    positions = []
    for seed in range(10):
        state_env.reset(seed=seed)
        positions.append(state_env.part_position)
    positions = np.round(np.array(positions), 9)
    assert len({tuple(p) for p in positions}) == 10


def test_part_randomisation_is_within_two_cm(state_env: MetalTouchEnv) -> None:
    nominal = state_env._part_nominal.copy()
    offsets = []
    state_env.reset(seed=0)
    for _ in range(200):
        state_env.reset()
        offsets.append(state_env.part_position - nominal)
        # The simulated body (after mj_forward) sits where the env says the part is.
        part_xpos = state_env.data.xpos[state_env._part_body]
        np.testing.assert_allclose(part_xpos, offsets[-1] + nominal, atol=1e-9)
    offsets = np.array(offsets)
    assert np.all(np.abs(offsets[:, :2]) <= 0.02 + 1e-12)
    np.testing.assert_array_equal(offsets[:, 2], 0.0)
    assert np.all(offsets[:, :2].max(axis=0) - offsets[:, :2].min(axis=0) > 0.035)  # uses most of +-2 cm
    assert np.all(np.abs(offsets[:, :2].mean(axis=0)) < 0.004)  # and is centred
    np.testing.assert_array_equal(state_env._part_nominal, nominal)  # the nominal is never drifted


# ------------------------------------------------------------------------------------------ F/T physics
@pytest.mark.parametrize("stop", ["far", "left", "center"])
def test_force_torque_matches_contact_forces_in_static_press(state_env: MetalTouchEnv, stop: str) -> None:
    state_env.reset(seed=3)
    surface = state_env.part_position + stop_position(stop, state_env.geometry)
    info, hold = press(state_env, surface, depth=0.002)
    assert hold < 40, "the press did not settle"
    force_world, torque_world = probe_contact_wrench(state_env)
    rot = state_env.data.site_xmat[state_env._ft_site].reshape(3, 3)  # sensor frame -> world
    force_site, torque_site = rot.T @ force_world, rot.T @ torque_world
    reading = info["force_torque"].astype(np.float64)

    assert 1.0 < np.linalg.norm(force_world) < FORCE_RANGE[1]
    assert force_world[2] > 0.95 * np.linalg.norm(force_world)  # the part pushes the probe up
    assert info["f_total"] == pytest.approx(np.linalg.norm(force_site), rel=0.02)
    cosine = reading[:3] @ force_site / (np.linalg.norm(reading[:3]) * np.linalg.norm(force_site))
    assert cosine > 0.999
    assert np.linalg.norm(reading[:3] - force_site) < 0.02 * np.linalg.norm(force_site)
    assert np.linalg.norm(reading[3:] - torque_site) < 0.03 * np.linalg.norm(torque_site) + 1e-4
    if stop != "center":
        assert info["regions_touched"][REGION_NAMES.index(stop)]


@pytest.mark.parametrize("surface_kind", ["table", "platform"])
def test_hard_press_is_a_force_violation(state_env: MetalTouchEnv, surface_kind: str) -> None:
    state_env.reset(seed=5)
    part = state_env.part_position
    if surface_kind == "table":
        surface = np.array([part[0] - 0.12, part[1], 0.0])
    else:  # the platform corner farthest from the (randomised) part, well clear of the ring
        offset = part[:2] - state_env._part_nominal[:2]
        corner = state_env._part_nominal[:2] - 0.04 * np.where(offset >= 0, 1.0, -1.0)
        surface = np.array([corner[0], corner[1], 2 * state_env.geometry.platform_half_size[2]])
    info, _ = press(state_env, surface, depth=0.04, max_hold=5)
    data, probe = state_env.data, state_env._probe_geom
    touching = {
        state_env.model.geom(int(g1 if g2 == probe else g2)).name
        for g1, g2 in data.contact.geom[: data.ncon]
        if probe in (g1, g2)
    }
    assert touching == {surface_kind}
    assert info["f_total"] > FORCE_RANGE[1]
    assert info["force_violation"] is True
    assert info["reward_terms"]["p_force"] < 0.0
    assert not info["regions_touched"].any()  # pressing the table/platform touches no rubber region


# ------------------------------------------------------------------------------------------------ rewards
@pytest.mark.parametrize("env_id", ["MetalTouch-Contour-v0", "MetalTouch-Diamond-v0"])
def test_each_region_rewarded_exactly_once(env_id: str) -> None:
    env = make(env_id)
    try:
        # Contour's path wraps past the first region again: keep stepping after success until it ends.
        steps = run_expert(env, seed=0, stop_on_done=False)
        touch = env.reward_config.touch_reward
        seen = np.zeros(len(REGION_NAMES), dtype=bool)
        for _, reward, _, _, info in steps:
            terms = info["reward_terms"]
            assert reward == pytest.approx(sum(terms.values()), abs=1e-12)
            new = info["regions_touched"] & ~seen
            assert not (new & seen).any()
            assert terms["r_touch"] == pytest.approx(touch * new.sum())
            seen |= info["regions_touched"]
        r_touch = [info["reward_terms"]["r_touch"] for *_, info in steps]
        assert sum(r_touch) == pytest.approx(4 * touch)
        assert seen.all()
        if env_id == "MetalTouch-Contour-v0":
            # The far region is contacted again at the end of the lap but rewarded only the first time.
            last_new = max(i for i, r in enumerate(r_touch) if r > 0)
            assert last_new < len(steps) - 1
            assert any(info["f_total"] > FORCE_RANGE[0] for *_, info in steps[last_new + 1 :])
    finally:
        env.close()


def test_sparse_reward_only_pays_success() -> None:
    env = make("MetalTouch-Diamond-v0", reward_mode="sparse")
    try:
        steps = run_expert(env, seed=1)
        rewards = [reward for _, reward, *_ in steps]
        assert steps[-1][2] is True and steps[-1][4]["is_success"]
        assert rewards[-1] == 12.0
        assert all(r == 0.0 for r in rewards[:-1])
        assert all(set(info["reward_terms"]) == {"r_success"} for *_, info in steps)
    finally:
        env.close()


def test_reward_config_dict_and_unknown_key() -> None:
    env = make(reward_config={"success_bonus": 3.0, "time_coef": 0.5})
    assert env.reward_config == RewardConfig(success_bonus=3.0, time_coef=0.5)
    env.reset(seed=0)
    _, _, _, _, info = env.step(HOME_QPOS)
    assert info["reward_terms"]["p_time"] == -0.5
    with pytest.raises(ValueError, match="unknown reward_config"):
        make(reward_config={"sucess_bonus": 1.0})


# --------------------------------------------------------------------------------------- expert success
@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_expert_succeeds_within_force_band(env_id: str, seed: int) -> None:
    env = make(env_id)
    try:
        steps = run_expert(env, seed=seed, variability=1.0)
        obs, reward, terminated, truncated, info = steps[-1]
        assert info["is_success"] and terminated is True and truncated is False
        assert info["n_regions_touched"] == 4
        assert all(not t for _, _, t, _, _ in steps[:-1])  # terminated exactly when the task is done
        peak = max(i["f_total"] for *_, i in steps)
        assert FORCE_RANGE[0] <= peak <= FORCE_RANGE[1]
        assert not any(i["force_violation"] or i["sim_unstable"] for *_, i in steps)
        assert len(steps) < 400
    finally:
        env.close()


# ------------------------------------------------------------------------------------------- bad inputs
def test_unknown_task() -> None:
    with pytest.raises(ValueError, match="unknown Metal Touch task"):
        MetalTouchEnv(task="spiral", cameras=())


@pytest.mark.parametrize("size", [0, -5, 4096, 3.5, "96"])
def test_bad_image_size(size) -> None:
    with pytest.raises(ValueError, match="image_size"):
        MetalTouchEnv(image_size=size)


def test_unknown_camera() -> None:
    with pytest.raises(ValueError, match="unknown camera"):
        MetalTouchEnv(cameras=("front", "top"))


@pytest.mark.parametrize("shape", [(5,), (7,), (6, 1), (2, 6), ()])
def test_action_of_wrong_shape(state_env: MetalTouchEnv, shape: tuple) -> None:
    state_env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape(f"got {shape}")) as excinfo:
        state_env.step(np.zeros(shape, dtype=np.float32))
    assert "(6,)" in str(excinfo.value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_truncates_without_stepping(state_env: MetalTouchEnv, bad: float) -> None:
    state_env.reset(seed=0)
    state_env.step((HOME_QPOS + 0.05).astype(np.float32))  # moving, so a silent step would change qpos
    qpos, qvel, time = state_env.data.qpos.copy(), state_env.data.qvel.copy(), state_env.data.time
    action = HOME_QPOS.astype(np.float32)
    action[2] = bad
    obs, reward, terminated, truncated, info = state_env.step(action)
    assert truncated is True and terminated is False and reward == 0.0
    assert info["invalid_action"] is True and "NaN" in info["truncation_reason"]
    np.testing.assert_array_equal(state_env.data.qpos, qpos)
    np.testing.assert_array_equal(state_env.data.qvel, qvel)
    assert state_env.data.time == time
    assert np.all(np.isfinite(state_env.data.ctrl))
    np.testing.assert_array_equal(obs["observation.state"], qpos[state_env._qadr].astype(np.float32))


@pytest.mark.parametrize("cause", ["timestep", "qvel"])
def test_sim_instability_truncates_and_reset_recovers(
    state_env: MetalTouchEnv, cause: str, tmp_path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its instability warning to ./MUJOCO_LOG.TXT
    fresh, _ = make().reset(seed=11)
    state_env.reset(seed=11)
    timestep = state_env.model.opt.timestep
    try:
        if cause == "timestep":
            state_env.model.opt.timestep = 10.0  # absurd: the implicit integrator diverges (bad qacc)
        else:
            state_env.data.qvel[:] = 1e12  # beyond mjMAXVAL: bad qvel
        obs, reward, terminated, truncated, info = state_env.step(HOME_QPOS.astype(np.float32))
    finally:
        state_env.model.opt.timestep = timestep
    assert truncated is True and terminated is False
    assert info["sim_unstable"] is True and "unstable" in info["truncation_reason"]
    assert obs in state_env.observation_space
    assert np.isfinite(reward)

    obs, _ = state_env.reset(seed=11)
    np.testing.assert_array_equal(obs["observation.state"], fresh["observation.state"])
    _, _, _, truncated, info = state_env.step(HOME_QPOS.astype(np.float32))
    assert truncated is False and info["sim_unstable"] is False and "truncation_reason" not in info


# -------------------------------------------------------------------------------------------- rendering
def test_render_mode_rgb_array() -> None:
    env = make(render_mode="rgb_array", image_size=48)
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.shape == (48, 48, 3) and frame.dtype == np.uint8
        assert frame.std() > 1.0
    finally:
        env.close()
    plain = make()
    plain.reset(seed=0)
    assert plain.render() is None
    with pytest.raises(ValueError, match="render_mode"):
        MetalTouchEnv(cameras=(), render_mode="human")


def test_render_observations_off_keeps_last_frame() -> None:
    env = make("MetalTouch-Contour-v0", cameras=("front", "wrist"), image_size=32)
    try:
        obs0, _ = env.reset(seed=0)
        env.render_observations = False
        action = (HOME_QPOS + [0.3, 0.2, -0.2, 0.0, 0.0, 0.5]).astype(np.float32)
        obs = obs0
        for _ in range(3):
            obs, *_ = env.step(action)
            for key in IMAGE_KEYS:  # not re-rendered: the last frame (the same object or a copy of it)
                np.testing.assert_array_equal(obs[key], obs0[key])
        assert np.abs(obs["observation.state"] - obs0["observation.state"]).max() > 0.05
        env.render_observations = True
        obs, *_ = env.step(action)
        # Rendering again shows the moved arm: so the frozen frames above were not re-rendered.
        assert not np.array_equal(obs["observation.images.front"], obs0["observation.images.front"])
        assert not np.array_equal(obs["observation.images.wrist"], obs0["observation.images.wrist"])
    finally:
        env.close()


@pytest.mark.parametrize("visual_meshes", [False, True])
def test_front_camera_shows_the_scene_with_either_arm_rendering(visual_meshes: bool) -> None:
    """A segmentation render of the front camera finds the table, the platform, the part and every ring region
    with both arm renderings; the arm is drawn with its visual meshes (group 1) or its collision meshes
    (group 3), never both."""
    from pacact_envs.metal_touch.scene import ARM_COLLISION_GROUP, ARM_VISUAL_GROUP

    env = MetalTouchEnv(cameras=("front",), image_size=96, visual_meshes=visual_meshes)
    env.reset(seed=0)
    renderer = mujoco.Renderer(env.model, 96, 96)
    try:
        renderer.enable_segmentation_rendering()
        renderer.update_scene(env.data, camera="front", scene_option=env._scene_option)
        visible = set(np.unique(renderer.render()[..., 0])) - {-1}
    finally:
        renderer.close()
        env.close()
    names = {env.model.geom(i).name for i in visible}
    assert {"table", "platform", "metal"} <= names
    assert {region for region in REGION_NAMES if any(n.startswith(f"ring_{region}_") for n in names)} == set(
        REGION_NAMES)
    groups = {int(env.model.geom_group[i]) for i in visible}
    shown, hidden = (ARM_VISUAL_GROUP, ARM_COLLISION_GROUP) if visual_meshes else (ARM_COLLISION_GROUP,
                                                                                  ARM_VISUAL_GROUP)
    assert shown in groups and hidden not in groups


def test_progress_state_appends_the_touched_regions() -> None:
    from pacact_sb3.lerobot_bridge import env_kwargs_from_features

    env = make("MetalTouch-Diamond-v0", environment_state=True, progress_state=True)
    try:
        assert env.observation_space["observation.environment_state"].shape == (7,)
        steps = run_expert(env, seed=0)
        for obs, *_, info in steps:
            state = obs["observation.environment_state"]
            np.testing.assert_array_equal(state[:3], env.part_position.astype(np.float32))
            np.testing.assert_array_equal(state[3:], info["regions_touched"].astype(np.float32))
        assert steps[0][0]["observation.environment_state"][3:].sum() == 0 and steps[-1][4]["is_success"]
    finally:
        env.close()
    with pytest.raises(ValueError, match="environment_state"):
        make(progress_state=True)
    from lerobot.configs.types import FeatureType, PolicyFeature

    features = {"observation.state": PolicyFeature(type=FeatureType.STATE, shape=(6,)),
                "observation.environment_state": PolicyFeature(type=FeatureType.ENV, shape=(7,))}
    assert env_kwargs_from_features(features) == {"cameras": (), "environment_state": True, "progress_state": True}
