"""MetalTouchEnv: the paper's precision-contact benchmark as a gymnasium environment.

Observation (LeRobot feature keys): ``observation.state`` (6 joint angles, rad), ``observation.images.front``
and ``observation.images.wrist`` (H x W x 3 uint8), optionally ``observation.environment_state`` (the
part's position, m). Action: 6 absolute joint-position targets (rad) at 10 Hz, clipped to the joint range
(``info["action_clipped"]`` says when). The 6-axis F/T reading is in ``info``, never in the observation.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from ..info import SAFETY_FORCE, env_features, step_info
from ..physics import clear_instability, contact_wrench, was_unstable
from ..rendering import make_renderer
from .scene import CAMERA_NAMES, JOINT_NAMES, JOINT_RANGE, REGION_NAMES, SceneGeometry, build_spec, region_geom_ids
from .tasks import get_task

# Joint configuration with the probe pointing down, 6 cm above the ring at the nominal part centre (found with mink).
HOME_QPOS = np.array([-0.30236, -1.56885, 2.14481, -2.14676, -1.5708, -1.87316])
FORCE_RANGE = (0.5, SAFETY_FORCE)  # N: the paper's safety band; above the upper bound is a force-safety event


@dataclass
class RewardConfig:
    """Coefficients of the paper's r_t = r_touch - p_dist - p_smooth - p_orient - p_time - p_force + r_success."""

    touch_reward: float = 1.0  # per region, the first time it is contacted
    dist_coef: float = 2.0  # per metre of probe-tip displacement in one control step
    smooth_coef: float = 1.0  # per rad^2 of ||a_t - a_{t-1}||^2
    orient_coef: float = 0.1  # per rad of probe-axis deviation from straight down
    time_coef: float = 0.01  # per control step
    force_coef: float = 0.5  # per step above the band, growing with the excess: coef * (f - f_max) / f_max
    success_bonus: float = 12.0  # all four regions reached


class MetalTouchEnv(gym.Env):
    """UR5e with a probe touching the four rubber regions of an annular part (Diamond, Cross, Contour).

    :param task: ``"diamond"``, ``"cross"`` or ``"contour"``.
    :param cameras: cameras rendered into the observation, a subset of ``("front", "wrist")``; ``()`` gives
        the state-only variant.
    :param image_size: square image side in pixels (the paper uses 512; 96 keeps 2 CPU cores fast).
    :param environment_state: add ``observation.environment_state`` (the part's position).
    :param progress_state: with ``environment_state``, append the four regions' touched flags (0/1, in
        ``REGION_NAMES`` order) to it (7 values). Not in the paper: Diamond and Cross revisit a state (the hover
        point above a stop, the centre) with a different next action, so a state-only policy needs to know
        the task's progress (the paper's policies see cameras).
    :param visual_meshes: render robosuite's detailed UR5e meshes (~8x slower software rendering) instead
        of its collision meshes.
    :param probe_radius: probe radius in metres (paper: 1.5 mm, also 2.5 mm).
    :param reward_mode: ``"dense"`` (paper Eq. r_t) or ``"sparse"`` (success bonus only, the ablation).
    :param reward_config: a :class:`RewardConfig` or a dict of its fields.
    :param position_noise: half-range (m) of the uniform shift of the part in the table plane at reset.
    :param control_hz: control frequency; physics runs at ``1 / timestep``.
    :param timestep: MuJoCo timestep in seconds.
    :param render_mode: ``"rgb_array"`` renders the front camera for videos.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        task: str = "contour",
        cameras: tuple[str, ...] | list[str] = CAMERA_NAMES,
        image_size: int = 96,
        environment_state: bool = False,
        progress_state: bool = False,
        visual_meshes: bool = False,
        probe_radius: float = 0.0015,
        reward_mode: str = "dense",
        reward_config: RewardConfig | dict | None = None,
        position_noise: float = 0.02,
        control_hz: float = 10.0,
        timestep: float = 0.002,
        render_mode: str | None = None,
    ) -> None:
        self.task = get_task(task)
        self.cameras = tuple(cameras)
        unknown = [c for c in self.cameras if c not in CAMERA_NAMES]
        if unknown:
            raise ValueError(f"unknown camera(s) {unknown}; Metal Touch has {list(CAMERA_NAMES)}")
        if not isinstance(image_size, int | np.integer) or not 16 <= image_size <= 2048:
            raise ValueError(f"image_size must be an integer in [16, 2048] pixels, got {image_size!r}")
        if reward_mode not in ("dense", "sparse"):
            raise ValueError(f"reward_mode must be 'dense' or 'sparse', got {reward_mode!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if progress_state and not environment_state:
            raise ValueError("progress_state=True appends to observation.environment_state: set environment_state")
        if not 0 < probe_radius < 0.01:
            raise ValueError(f"probe_radius must be in (0, 0.01) m, got {probe_radius}")
        if isinstance(reward_config, dict):
            known = {f.name for f in fields(RewardConfig)}
            if set(reward_config) - known:
                unknown_keys = sorted(set(reward_config) - known)
                raise ValueError(f"unknown reward_config key(s) {unknown_keys}; known: {sorted(known)}")
            reward_config = RewardConfig(**reward_config)
        self.reward_config = reward_config or RewardConfig()
        self.reward_mode = reward_mode
        self.image_size = int(image_size)
        self.position_noise = position_noise
        self.render_mode = render_mode
        self.geometry = SceneGeometry(probe_radius=probe_radius)

        self.model = build_spec(self.geometry, self.image_size, timestep).compile()
        self.data = mujoco.MjData(self.model)
        self.n_substeps = round(1.0 / (control_hz * timestep))
        self.control_dt = self.n_substeps * timestep
        self._region_of_geom = region_geom_ids(self.model)
        self._probe_geom = self.model.geom("probe").id
        self._part_body = self.model.body("part").id
        self._part_nominal = self.model.body_pos[self._part_body].copy()
        self._tip_site = self.model.site("probe_tip").id
        self._ft_site = self.model.site("ft_site").id
        self._probe_body = self.model.body("probe").id
        self._probe_weight = self.model.body("probe").subtreemass[0] * self.model.opt.gravity
        self._qadr = np.array([self.model.joint(n).qposadr[0] for n in JOINT_NAMES])

        # When False, step() does not render and the images of the last rendered frame are returned: the
        # ChunkStepWrapper switches it off on the c-1 inner steps whose observation nobody reads.
        self.render_observations = True
        self._renderer: mujoco.Renderer | None = None
        self._scene_option = mujoco.MjvOption()
        # the scene (group 0) always; the arm as robosuite's visual meshes (1) or its collision meshes (3)
        self._scene_option.geomgroup[:4] = (1, 1, 0, 0) if visual_meshes else (1, 0, 0, 1)

        obs_spaces: dict[str, spaces.Space] = {
            "observation.state": spaces.Box(*JOINT_RANGE, shape=(6,), dtype=np.float32),
        }
        for cam in self.cameras:
            obs_spaces[f"observation.images.{cam}"] = spaces.Box(
                0, 255, shape=(self.image_size, self.image_size, 3), dtype=np.uint8
            )
        self.progress_state = bool(progress_state)
        if environment_state:
            size = 3 + len(REGION_NAMES) * self.progress_state
            obs_spaces["observation.environment_state"] = spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)
        self.observation_space = spaces.Dict(obs_spaces)
        self.action_space = spaces.Box(*JOINT_RANGE, shape=(6,), dtype=np.float32)
        env_state_names = ["x", "y", "z"] + [f"touched_{region}" for region in REGION_NAMES] * self.progress_state
        self.feature_names = {"observation.state": JOINT_NAMES, "observation.environment_state": env_state_names,
                              "action": JOINT_NAMES}  # LeRobot feature names
        self._images = {cam: np.zeros((self.image_size, self.image_size, 3), np.uint8) for cam in self.cameras}

    # ----------------------------------------------------------------------------------------------- API
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        offset = self.np_random.uniform(-self.position_noise, self.position_noise, size=2)
        self.model.body_pos[self._part_body] = self._part_nominal + np.array([offset[0], offset[1], 0.0])
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qadr] = HOME_QPOS
        self.data.ctrl[:] = HOME_QPOS
        mujoco.mj_forward(self.model, self.data)
        self.touched = np.zeros(len(REGION_NAMES), dtype=bool)
        self._prev_action = HOME_QPOS.astype(np.float64)
        self._prev_tip = self.tip_position.copy()
        self._steps = 0
        obs = self._observation(render=True)
        return obs, self._info(np.zeros(6), {}, unstable=False, invalid=False)

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        action = np.array(action, dtype=np.float64)  # a copy: kept as _prev_action, callers may reuse buffers
        if action.shape != (6,):
            raise ValueError(f"MetalTouch action must have shape (6,) (joint-position targets), got {action.shape}")
        if not np.all(np.isfinite(action)):
            # Never feed NaN/inf to MuJoCo: end the episode instead, and say why.
            info = self._info(self._read_force_torque(), {}, unstable=False, invalid=True)
            return self._observation(render=False), 0.0, False, True, info

        # Targets beyond the joint range are clipped; the reward (smoothness) sees the executed, clipped target.
        requested, action = action, np.clip(action, *JOINT_RANGE)
        self.data.ctrl[:] = action
        clear_instability(self.data)
        mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
        self._steps += 1
        unstable = was_unstable(self.data)
        force_torque = self._read_force_torque()
        f_total = float(np.linalg.norm(force_torque[:3]))  # paper: f_total = sqrt(fx^2 + fy^2 + fz^2)
        new_regions = self._update_touched(f_total)
        success = bool(self.touched.all())
        terms = self._reward_terms(action, f_total, new_regions, success)
        reward = float(sum(terms.values()))
        self._prev_action = action
        self._prev_tip = self.tip_position.copy()
        info = self._info(force_torque, terms, unstable=unstable, invalid=False,
                          clipped=bool(np.any(action != requested)))
        return self._observation(render=self.render_observations), reward, success and not unstable, unstable, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return self._render_camera("front")

    def close(self) -> None:
        if self._renderer is not None:
            self._close_renderer()  # explicit close: renderers left to the GC print EGL errors at exit
            self._renderer = None

    @property
    def task_description(self) -> str:
        return self.task.description

    def lerobot_features(self) -> dict[str, dict]:
        """LeRobot feature spec of a recording (:func:`~pacact_envs.info.env_features`), in the order Metal Touch
        datasets have: state, cameras, environment state, force, action."""
        features = env_features(self)
        order = ["observation.state", *(f"observation.images.{cam}" for cam in self.cameras),
                 "observation.environment_state", "observation.force", "action"]
        return {key: features[key] for key in order if key in features}

    # ------------------------------------------------------------------------------------------- physics
    @property
    def tip_position(self) -> np.ndarray:
        return self.data.site_xpos[self._tip_site]

    @property
    def part_position(self) -> np.ndarray:
        return self.model.body_pos[self._part_body].copy()

    def _read_force_torque(self) -> np.ndarray:
        """Wrist F/T reading of the contact load, in the sensor frame, with the probe's own weight removed."""
        raw = self.data.sensordata[:6]
        return contact_wrench(raw[:3], raw[3:], self.data.site_xmat[self._ft_site].reshape(3, 3), self._probe_weight,
                              self.data.xipos[self._probe_body], self.data.site_xpos[self._ft_site])

    def _update_touched(self, f_total: float) -> np.ndarray:
        """Mark regions in contact with the probe (at >= 0.5 N); return the newly touched ones."""
        new = np.zeros_like(self.touched)
        if f_total < FORCE_RANGE[0] or self.data.ncon == 0:
            return new
        pairs = self.data.contact.geom[: self.data.ncon]
        for g1, g2 in pairs:
            other = g2 if g1 == self._probe_geom else g1 if g2 == self._probe_geom else -1
            region = self._region_of_geom[other] if other >= 0 else -1
            if region >= 0 and not self.touched[region]:
                self.touched[region] = new[region] = True
        return new

    def _reward_terms(self, action: np.ndarray, f_total: float, new_regions: np.ndarray, success: bool) -> dict:
        """Paper Eq. (10), r_t: each term separately, signed as it enters the reward."""
        cfg = self.reward_config
        r_success = cfg.success_bonus if success else 0.0
        if self.reward_mode == "sparse":
            return {"r_success": r_success}
        probe_axis = self.data.site_xmat[self._tip_site].reshape(3, 3)[:, 2]
        orient_error = float(np.arccos(np.clip(-probe_axis[2], -1.0, 1.0)))
        excess = max(0.0, f_total - FORCE_RANGE[1]) / FORCE_RANGE[1]
        return {
            "r_touch": cfg.touch_reward * float(new_regions.sum()),
            "p_dist": -cfg.dist_coef * float(np.linalg.norm(self.tip_position - self._prev_tip)),
            "p_smooth": -cfg.smooth_coef * float(np.sum((action - self._prev_action) ** 2)),
            "p_orient": -cfg.orient_coef * orient_error,
            "p_time": -cfg.time_coef,
            "p_force": -cfg.force_coef * min(excess, 10.0) if f_total > FORCE_RANGE[1] else 0.0,
            "r_success": r_success,
        }

    # --------------------------------------------------------------------------------------- observation
    def _observation(self, render: bool) -> dict[str, np.ndarray]:
        # Clipped to the space: soft joint limits and unstable (truncated) steps can overshoot +-pi.
        obs = {"observation.state": np.clip(self.data.qpos[self._qadr], *JOINT_RANGE).astype(np.float32)}
        for cam in self.cameras:
            if render:
                self._images[cam] = self._render_camera(cam)
            # A fresh array either way: callers may keep or modify what they are given.
            obs[f"observation.images.{cam}"] = self._images[cam] if render else self._images[cam].copy()
        if "observation.environment_state" in self.observation_space.spaces:
            progress = self.touched.astype(np.float32) if self.progress_state else np.zeros(0, np.float32)
            obs["observation.environment_state"] = np.concatenate([self.part_position.astype(np.float32), progress])
        return obs

    def _render_camera(self, camera: str) -> np.ndarray:
        if self._renderer is None:
            self._renderer, self._close_renderer = make_renderer(self, self.model, self.image_size)
        self._renderer.update_scene(self.data, camera=camera, scene_option=self._scene_option)
        return self._renderer.render().copy()

    def _info(self, force_torque: np.ndarray, terms: dict, unstable: bool, invalid: bool,
              clipped: bool = False) -> dict[str, Any]:
        info = step_info(force_torque, int(self.touched.sum()), bool(self.touched.all()), unstable, invalid)
        info.update(force_violation=info["f_total"] > FORCE_RANGE[1], regions_touched=self.touched.copy(),
                    reward_terms=terms, action_clipped=clipped)
        return info
