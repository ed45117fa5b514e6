"""SquareAssemblyEnv: robosuite's ``NutAssemblySquare`` (robomimic's Square task) as a gymnasium environment.

Panda arm, robosuite 1.5's default Panda composite controller (``BASIC`` with an ``OSC_POSE`` arm part,
``input_type="delta"``, ``input_ref_frame="base"``, kp 150, critically damped) at 20 Hz, as robomimic runs it.

Observation (LeRobot feature keys): ``observation.state`` (9, float32: eef position 3 m, eef quaternion 4
(x, y, z, w, robosuite's ``robot0_eef_quat``), gripper finger qpos 2 m), ``observation.images.agentview`` and
``observation.images.eye_in_hand`` (H x W x 3 uint8, upright), optionally ``observation.environment_state`` (7:
the square nut's position 3 and quaternion 4, x-y-z-w; with ``handle_state`` 10: then the nut handle's position
minus the end effector's, 3 m, base frame). Action: robosuite's 7-D delta action in [-1, 1]:
``[dx, dy, dz]`` (x 0.05 m), ``[dax, day, daz]`` (axis-angle, x 0.5 rad), both in the robot base frame (its
axes are the world's), and the gripper (-1 open, +1 close).

``info``: ``force_torque`` (6, sensor frame: the gripper's ``force_ee`` / ``torque_ee`` sensors with the gripper's
own weight removed; zero at reset), ``f_total`` (its force norm, N), ``is_success`` (robosuite's
``_check_success()``; the episode terminates on it), ``n_regions_touched`` (the progress stage 0..4, Metal
Touch's key reused: 1 grasped (both finger pads touch the nut), 2 lifted (and the nut 5 cm above the table),
3 aligned (the nut within 2 cm of the peg's axis and square to it within 15 degrees), 4 inserted (= success);
stages count in order and never go back), ``stages_reached``, ``sim_unstable``, ``invalid_action``.

Seeding: ``reset(seed=s)`` replaces robosuite's own numpy Generators (joint noise, nut placement) by one drawn
from gymnasium's ``np_random``, so a seed always gives the same episode. Cameras are rendered here with
``mujoco.Renderer`` (upright images, no MSAA, robosuite's offscreen renderer off), and robosuite resets softly
(``hard_reset=False``: ~3 ms instead of rebuilding the model from XML).
"""

from __future__ import annotations

import logging
import weakref
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from .. import SQUARE_EPISODE_STEPS as EPISODE_STEPS  # default horizon (the registered max_episode_steps)
from ..info import SAFETY_FORCE, env_features, step_info
from ..physics import clear_instability, contact_wrench, was_unstable
from ..rendering import make_renderer

# Env camera name -> robosuite camera name.
CAMERAS = {"agentview": "agentview", "eye_in_hand": "robot0_eye_in_hand"}
CAMERA_NAMES = tuple(CAMERAS)
CONTROL_FREQ = 20  # Hz, robomimic's setting
STATE_NAMES = ("eef_x", "eef_y", "eef_z", "eef_qx", "eef_qy", "eef_qz", "eef_qw", "gripper_q0", "gripper_q1")
ENV_STATE_NAMES = ("nut_x", "nut_y", "nut_z", "nut_qx", "nut_qy", "nut_qz", "nut_qw")
HANDLE_STATE_NAMES = ("handle_minus_eef_x", "handle_minus_eef_y", "handle_minus_eef_z")
ACTION_NAMES = ("dx", "dy", "dz", "dax", "day", "daz", "gripper")
TASK_DESCRIPTION = "pick up the square nut by its handle and place it onto the square peg"
# Progress stages behind info["n_regions_touched"] (Metal Touch's progress key, reused): each stage counts once it
# holds after the previous one was reached, so the count never decreases within an episode; success is stage 4.
STAGE_NAMES = ("grasped", "lifted", "aligned", "inserted")
LIFT_HEIGHT = 0.05  # m: "lifted" = grasped and the nut centre this far above its resting height on the table
ALIGN_XY = 0.02  # m: "aligned" = lifted nut centre within this distance of the peg axis ...
ALIGN_YAW = np.deg2rad(15.0)  # ... and its yaw within this of the peg's (modulo 90 degrees)
ALIGNMENT_RANGE_XY = 3 * ALIGN_XY  # m: the alignment potential's distance term saturates beyond this
NUT_HALF_THICKNESS = 0.01  # m: the nut's frame is 2 cm thick
# robosuite's import-time chatter that says nothing about this env (no private macros file, no robosuite_models,
# no mink whole-body IK for GR1, which controller file it loaded).
_QUIET_PREFIXES = (
    "No private macro file found",
    "It is recommended to use a private macro file",
    "To setup, run:",
    "Could not import robosuite_models",
    "Could not load the mink-based whole-body IK",
    "Loading controller configuration from",
)


REWARD_MODES = ("sparse", "shaped")


@dataclass(frozen=True)
class SquareRewardConfig:
    """Coefficients of the shaped Square reward (``reward_mode="shaped"``). Not from the paper, which gives no
    Square reward; in the spirit of Metal Touch's r_touch (a one-time bonus per progress made) with penalties on
    what the force-safety tables count. Per control step::

        r_t = sum of stage_bonus[i] over the stages first reached at t     (grasped, lifted, aligned, inserted)
            + success_bonus                       at success (the step robosuite's _check_success() holds)
            - soft_force_coef                     if f_total > soft_force_limit  (the tables' "> 30 N" readings)
            - force_coef                          if f_total > force_limit       (the tables' "> 60 N" readings)
            - time_coef
            + align_coef * (phi(s_t) - phi(s_t-1)),  phi = -(min(d_xy / 0.06 m, 1) + |yaw error| / 45 deg)

    ``phi`` is the nut's pose at the peg: d_xy its centre's distance to the peg axis, the yaw error modulo 90
    degrees. Its differences telescope over an episode (the sum is phi at the end minus phi at the start,
    whatever the path), so the term pays for centring the nut over the peg, and takes it back if the nut moves
    away, without a bonus for hovering; default 0 (off).

    Stages never go back within an episode (``info["stages_reached"]``), so each bonus is paid at most once:
    hovering, re-grasping or wiggling at the peg earns nothing after the first time. The force penalties are
    sized to the bonuses (at most 9 per episode): with 0.05 / 0.5 the square_cpu BC policy's stochastic episodes
    returned -20 to -60 (it presses the nut or table above 60 N in ~half its episodes), penalties 5x all bonuses.
    """

    stage_bonus: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)  # grasped, lifted, aligned, inserted
    success_bonus: float = 5.0  # on top of the "inserted" stage bonus (the same step)
    soft_force_limit: float = 30.0  # N
    soft_force_coef: float = 0.01  # per step above soft_force_limit
    force_limit: float = SAFETY_FORCE  # N (Metal Touch's 60 N threshold; the paper gives none for Square)
    force_coef: float = 0.1  # per step above force_limit (on top of the soft penalty)
    time_coef: float = 0.0  # per control step
    align_coef: float = 0.0  # scale of the alignment potential's differences (0: off)

    def __post_init__(self) -> None:
        bonus = tuple(float(b) for b in self.stage_bonus)
        if len(bonus) != len(STAGE_NAMES):
            raise ValueError(f"stage_bonus needs {len(STAGE_NAMES)} values ({', '.join(STAGE_NAMES)}), got {bonus}")
        object.__setattr__(self, "stage_bonus", bonus)
        if not 0 < self.soft_force_limit <= self.force_limit:
            raise ValueError(
                f"need 0 < soft_force_limit <= force_limit, got {self.soft_force_limit}, {self.force_limit}"
            )

    @classmethod
    def make(cls, config: SquareRewardConfig | dict | None) -> SquareRewardConfig:
        """The config itself, one built from a dict of its fields, or the defaults (None)."""
        if config is None or isinstance(config, cls):
            return config or cls()
        if not isinstance(config, dict):
            raise ValueError(f"reward_config must be a SquareRewardConfig or a dict, got {type(config).__name__}")
        unknown = set(config) - {f.name for f in fields(cls)}
        if unknown:
            known = [f.name for f in fields(cls)]
            raise ValueError(f"unknown reward_config field(s) {sorted(unknown)}; known: {known}")
        return cls(**config)

    def terms(self, new_stages: np.ndarray, success: bool, f_total: float, alignment_gain: float = 0.0
              ) -> dict[str, float]:
        """The reward's terms for one step (their sum is the reward); ``alignment_gain``: phi(s_t) - phi(s_t-1)."""
        return {
            "stage_bonus": float(np.dot(self.stage_bonus, new_stages)),
            "success": self.success_bonus if success else 0.0,
            "p_soft_force": -self.soft_force_coef if f_total > self.soft_force_limit else 0.0,
            "p_force": -self.force_coef if f_total > self.force_limit else 0.0,
            "p_time": -self.time_coef,
            "alignment": self.align_coef * alignment_gain,
        }


def _quiet_robosuite() -> None:
    """Drop robosuite's irrelevant start-up log lines (its logger, before robosuite is first imported)."""
    logger = logging.getLogger("robosuite_logs")
    if not any(getattr(f, "_pacact_quiet", False) for f in logger.filters):

        def keep(record: logging.LogRecord) -> bool:
            return not str(record.msg).startswith(_QUIET_PREFIXES)

        keep._pacact_quiet = True  # type: ignore[attr-defined]
        logger.addFilter(keep)


def yaw_of(rot: np.ndarray) -> float:
    """Heading (rad) of the x axis of a 3x3 rotation matrix in the world's xy plane."""
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def wrap(angle: float, period: float = 2 * np.pi) -> float:
    """Wrap ``angle`` into ``[-period / 2, period / 2)``."""
    return float((angle + period / 2) % period - period / 2)


class SquareAssemblyEnv(gym.Env):
    """robosuite NutAssemblySquare (Panda, OSC_POSE delta control at 20 Hz) with LeRobot observation keys.

    :param cameras: cameras rendered into the observation, a subset of ``("agentview", "eye_in_hand")``;
        ``()`` gives the state-only variant (no renderer is created).
    :param image_size: square image side in pixels (robomimic: 84).
    :param environment_state: add ``observation.environment_state`` (nut position and quaternion).
    :param handle_state: with ``environment_state``, append the handle's position relative to the end effector
        (3, m, base frame): what the grasp approach steers by, otherwise a rotation of the nut's pose the policy
        must learn (README, "Square Assembly").
    :param visual_meshes: draw the Panda arm and its mount with robosuite's detailed visual meshes (~30 ms per
        84 px frame in software rendering) instead of their collision meshes in grey (~6 ms); the gripper, nut,
        pegs and table always use their visual geoms.
    :param reward_mode: ``"sparse"`` (default): robosuite's own reward (its sparse success reward, 1 at success,
        or with ``reward_shaping`` its staged dense one); ``"shaped"``: one-time stage bonuses, a success bonus and
        force penalties (:class:`SquareRewardConfig`, not from the paper).
    :param reward_config: coefficients of the shaped reward: a :class:`SquareRewardConfig` or a dict of its fields.
    :param reward_shaping: robosuite's staged dense reward instead of its sparse success reward (``"sparse"``
        mode only). It pays every step for reaching towards and hovering over the nut and peg, so a policy can
        collect it without finishing.
    :param render_mode: ``"rgb_array"``: :meth:`render` returns the agentview camera.
    :param render_size: side in pixels of the frames :meth:`render` returns.
    :param initialization_noise: robosuite's joint noise at reset (``"default"``: Gaussian, 0.02 rad).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_FREQ}

    def __init__(
        self,
        cameras: tuple[str, ...] | list[str] = CAMERA_NAMES,
        image_size: int = 84,
        environment_state: bool = False,
        handle_state: bool = False,
        visual_meshes: bool = False,
        reward_shaping: bool = False,
        reward_mode: str = "sparse",
        reward_config: SquareRewardConfig | dict | None = None,
        render_mode: str | None = None,
        render_size: int = 256,
        initialization_noise: str | dict | None = "default",
    ) -> None:
        if isinstance(cameras, str):
            raise ValueError(f"cameras must be a tuple of camera names, not the string {cameras!r}")
        self.cameras = tuple(cameras)
        unknown = [c for c in self.cameras if c not in CAMERAS]
        if unknown:
            raise ValueError(f"unknown camera(s) {unknown}; SquareAssembly has {list(CAMERA_NAMES)}")
        if len(set(self.cameras)) != len(self.cameras):
            raise ValueError(f"cameras must not repeat, got {list(self.cameras)}")
        for name, size in (("image_size", image_size), ("render_size", render_size)):
            if isinstance(size, bool) or not isinstance(size, int | np.integer) or not 16 <= size <= 1024:
                raise ValueError(f"{name} must be an integer in [16, 1024] pixels, got {size!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if handle_state and not environment_state:
            raise ValueError("handle_state=True appends to observation.environment_state: set environment_state")
        if reward_mode not in REWARD_MODES:
            raise ValueError(f"reward_mode must be one of {REWARD_MODES}, got {reward_mode!r}")
        if reward_mode == "shaped" and reward_shaping:
            raise ValueError("reward_shaping (robosuite's staged reward) applies to reward_mode='sparse' only")
        self.reward_mode = reward_mode
        self.handle_state = bool(handle_state)
        self.reward_config = SquareRewardConfig.make(reward_config)
        self.image_size = int(image_size)
        self.render_size = int(render_size)
        self.render_mode = render_mode
        self.visual_meshes = bool(visual_meshes)
        self.task_description = TASK_DESCRIPTION
        # LeRobot feature names (lerobot_features reads them).
        self.feature_names = {
            "observation.state": STATE_NAMES,
            "observation.environment_state": ENV_STATE_NAMES + (HANDLE_STATE_NAMES if handle_state else ()),
            "action": ACTION_NAMES,
        }

        _quiet_robosuite()
        import robosuite
        from robosuite.controllers import load_composite_controller_config

        # robosuite 1.5's default for Panda: BASIC composite controller, right arm OSC_POSE with delta input.
        self.controller_config = load_composite_controller_config(robot="Panda")
        self._env = robosuite.make(
            "NutAssemblySquare",
            robots="Panda",
            controller_configs=self.controller_config,
            initialization_noise=initialization_noise,
            reward_shaping=reward_shaping,
            has_renderer=False,
            has_offscreen_renderer=False,  # cameras are rendered here (upright, no MSAA), never by robosuite
            use_camera_obs=False,
            use_object_obs=True,
            control_freq=CONTROL_FREQ,
            horizon=EPISODE_STEPS,
            ignore_done=True,  # gymnasium's TimeLimit ends episodes; robosuite would raise after its horizon
            hard_reset=False,  # keep one MjModel: a hard reset rebuilds it from XML each episode (and the renderer)
        )
        self.control_dt = 1.0 / CONTROL_FREQ
        self.model: mujoco.MjModel = self._env.sim.model._model
        self.data: mujoco.MjData = self._env.sim.data._data
        self.robot = self._env.robots[0]
        self.nut = self._env.nuts[self._env.nut_id]
        self.nut_body = self._env.obj_body_id[self.nut.name]
        self.handle_site = self.model.site(self.nut.important_sites["handle"]).id
        self.peg_body = self._env.peg1_body_id  # the square peg
        self.eef_site = self.robot.eef_site_id["right"]
        self.nut_rest_z = float(self._env.table_offset[2]) + NUT_HALF_THICKNESS  # nut centre lying on the table
        # Wrist F/T: the Panda gripper's force_ee / torque_ee sensors at its ft_frame site (robot.ee_force / ee_torque).
        sensors = self.robot.gripper["right"].important_sensors
        force_sensor, torque_sensor = self.model.sensor(sensors["force_ee"]), self.model.sensor(sensors["torque_ee"])
        self._force_adr = int(force_sensor.adr[0])
        self._torque_adr = int(torque_sensor.adr[0])
        self._ft_site = int(force_sensor.objid[0])
        self._ft_body = int(self.model.site_bodyid[self._ft_site])
        self._gripper_weight = self.model.body_subtreemass[self._ft_body] * self.model.opt.gravity
        self._finger_pads = self.robot.gripper["right"]

        self.render_observations = True  # False: step() skips rendering (ChunkStepWrapper's inner steps)
        self._renderers: dict[int, mujoco.Renderer] = {}
        self._renderer_finalizers: list[weakref.finalize] = []
        self._scene_option = self._prepare_rendering()

        state_high = np.array([3, 3, 3, 1, 1, 1, 1, 0.1, 0.1], dtype=np.float32)
        obs_spaces: dict[str, spaces.Space] = {
            "observation.state": spaces.Box(-state_high, state_high, dtype=np.float32),
        }
        for cam in self.cameras:
            obs_spaces[f"observation.images.{cam}"] = spaces.Box(
                0, 255, shape=(self.image_size, self.image_size, 3), dtype=np.uint8
            )
        if environment_state:
            env_high = np.array([3, 3, 3, 1, 1, 1, 1] + [3, 3, 3] * handle_state, dtype=np.float32)
            obs_spaces["observation.environment_state"] = spaces.Box(-env_high, env_high, dtype=np.float32)
        self.observation_space = spaces.Dict(obs_spaces)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(7,), dtype=np.float32)
        self._images = {cam: np.zeros((self.image_size, self.image_size, 3), np.uint8) for cam in self.cameras}
        self._rs_obs: dict[str, np.ndarray] = {}
        self.stages = np.zeros(len(STAGE_NAMES), dtype=bool)

    # ----------------------------------------------------------------------------------------------- API
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        # robosuite draws the joint noise (env.rng) and the nut placement (its samplers' rng) from numpy
        # Generators it created itself: replace them by one derived from gymnasium's np_random, so that
        # reset(seed=s) always gives the same episode and unseeded resets continue the seeded stream.
        rng = np.random.default_rng(int(self.np_random.integers(2**63)))
        self._env.rng = rng
        sampler = self._env.placement_initializer
        sampler.rng = rng
        for sub in getattr(sampler, "samplers", {}).values():
            sub.rng = rng
        self._rs_obs = self._env.reset()
        self.stages[:] = False
        self._steps = 0
        self._alignment = self.alignment_potential()
        # No step has run: the sensor holds no meaningful load yet (mj_forward after the reset sees the arm
        # unsupported by its controller), so the reset reading is zero, as in Metal Touch.
        return self._observation(render=True), self._info(unstable=False, invalid=False, force_torque=np.zeros(6))

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (7,):
            raise ValueError(
                f"SquareAssembly action must have shape (7,) (dpos 3, daxis-angle 3, gripper), got {action.shape}"
            )
        if not np.all(np.isfinite(action)):
            # Never feed NaN/inf to the controller: end the episode instead, and say why.
            return self._observation(render=False), 0.0, False, True, self._info(unstable=False, invalid=True)
        clear_instability(self.data)
        self._rs_obs, reward, _, _ = self._env.step(np.clip(action, -1.0, 1.0))
        self._steps += 1
        unstable = was_unstable(self.data)
        before = self.stages.copy()
        success = self._update_stages()
        info = self._info(unstable=unstable, invalid=False)
        if self.reward_mode == "shaped":
            alignment, self._alignment = self._alignment, self.alignment_potential()
            terms = self.reward_config.terms(self.stages & ~before, success, info["f_total"],
                                             self._alignment - alignment)
            info["reward_terms"] = terms
            reward = sum(terms.values())
        obs = self._observation(render=self.render_observations)
        return obs, float(reward), success and not unstable, unstable, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return self._render_camera("agentview", self.render_size)

    def close(self) -> None:
        for finalizer in self._renderer_finalizers:
            finalizer()  # explicit close: renderers left to the GC print EGL errors at exit
        self._renderers.clear()
        self._renderer_finalizers.clear()
        self._env.close()

    def lerobot_features(self) -> dict[str, dict]:
        """LeRobot feature spec of a recording (:func:`~pacact_envs.info.env_features`)."""
        return env_features(self)

    # ------------------------------------------------------------------------------------------ state
    @property
    def eef_position(self) -> np.ndarray:
        """Gripper grip-site position (m, world)."""
        return self.data.site_xpos[self.eef_site].copy()

    @property
    def eef_rotation(self) -> np.ndarray:
        """Gripper grip-site orientation (3x3, world); its x axis is the fingers' closing axis, z the approach."""
        return self.data.site_xmat[self.eef_site].reshape(3, 3).copy()

    @property
    def nut_position(self) -> np.ndarray:
        """Square nut centre (m, world)."""
        return self.data.xpos[self.nut_body].copy()

    @property
    def nut_rotation(self) -> np.ndarray:
        """Square nut orientation (3x3, world); its x axis points from the centre to the handle."""
        return self.data.xmat[self.nut_body].reshape(3, 3).copy()

    @property
    def handle_position(self) -> np.ndarray:
        """Centre of the nut's handle (m, world)."""
        return self.data.site_xpos[self.handle_site].copy()

    @property
    def peg_position(self) -> np.ndarray:
        """Centre of the square peg (m, world; the peg is axis-aligned, 0.2 m tall, top at z + 0.1)."""
        return self.data.xpos[self.peg_body].copy()

    @property
    def gripper_opening(self) -> float:
        """Distance between the two finger joints' positions (m): ~0.08 open, ~0 closed on nothing."""
        q = self._rs_obs["robot0_gripper_qpos"]
        return float(q[0] - q[1])

    def is_grasping(self) -> bool:
        """Both finger pads touch the nut (robosuite's ``_check_grasp``)."""
        return bool(self._env._check_grasp(gripper=self._finger_pads, object_geoms=self.nut.contact_geoms))

    def nut_yaw_error(self) -> float:
        """Nut yaw relative to the square peg, modulo 90 degrees, in [-pi/4, pi/4) (rad)."""
        return wrap(yaw_of(self.nut_rotation), np.pi / 2)

    def nut_peg_distance(self) -> float:
        """Horizontal distance from the nut's centre to the square peg's axis (m)."""
        return float(np.linalg.norm(self.nut_position[:2] - self.peg_position[:2]))

    def alignment_potential(self) -> float:
        """phi of :class:`SquareRewardConfig`: minus the nut's normalised offset from the peg, in [-2, 0]."""
        return -(min(self.nut_peg_distance() / ALIGNMENT_RANGE_XY, 1.0) + abs(self.nut_yaw_error()) / (np.pi / 4))

    # --------------------------------------------------------------------------------------- internals
    def _read_force_torque(self) -> np.ndarray:
        """Wrist F/T reading (sensor frame) of the load on the gripper, with the gripper's own weight removed.

        At rest with an empty gripper it reads ~0; a held nut adds its weight (~0.25 N); contacts add theirs.
        """
        return contact_wrench(self.data.sensordata[self._force_adr : self._force_adr + 3],
                              self.data.sensordata[self._torque_adr : self._torque_adr + 3],
                              self.data.site_xmat[self._ft_site].reshape(3, 3), self._gripper_weight,
                              self.data.subtree_com[self._ft_body], self.data.site_xpos[self._ft_site])

    def _update_stages(self) -> bool:
        """Advance the progress stages (see :data:`STAGE_NAMES`); return robosuite's success."""
        success = bool(self._env._check_success())
        if success:
            self.stages[:] = True
            return True
        nut = self.nut_position
        if not self.stages[0]:
            self.stages[0] = self.is_grasping()
        elif not self.stages[1]:
            self.stages[1] = nut[2] > self.nut_rest_z + LIFT_HEIGHT and self.is_grasping()
        elif not self.stages[2]:
            self.stages[2] = self.nut_peg_distance() < ALIGN_XY and abs(self.nut_yaw_error()) < ALIGN_YAW
        return False

    def _observation(self, render: bool) -> dict[str, np.ndarray]:
        rs = self._rs_obs
        state = np.concatenate([rs["robot0_eef_pos"], rs["robot0_eef_quat"], rs["robot0_gripper_qpos"]])
        space = self.observation_space["observation.state"]
        obs = {"observation.state": np.clip(state, space.low, space.high).astype(np.float32)}
        for cam in self.cameras:
            if render:
                self._images[cam] = self._render_camera(cam, self.image_size)
            # A fresh array either way: callers may keep or modify what they are given.
            obs[f"observation.images.{cam}"] = self._images[cam] if render else self._images[cam].copy()
        if "observation.environment_state" in self.observation_space.spaces:
            nut = [rs[f"{self.nut.name}_pos"], rs[f"{self.nut.name}_quat"]]
            space = self.observation_space["observation.environment_state"]
            if self.handle_state:
                nut.append(self.handle_position - self.eef_position)
            state = np.clip(np.concatenate(nut), space.low, space.high)
            obs["observation.environment_state"] = state.astype(np.float32)
        return obs

    def _prepare_rendering(self) -> mujoco.MjvOption:
        """Cheap software rendering: no MSAA; unless ``visual_meshes``, the arm drawn with its collision meshes.

        Only rendering fields of the model change (geom groups and colours of the arm, offscreen settings); the
        physics does not read them.
        """
        m = self.model
        m.vis.quality.offsamples = 0  # 4x MSAA costs ~2x per frame in software rendering
        size = max(self.image_size, self.render_size)
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), size)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), size)
        option = mujoco.MjvOption()
        option.geomgroup[:] = 0
        option.geomgroup[1] = option.geomgroup[2] = 1  # robosuite's visual groups (its renderer shows 1 and 2)
        if not self.visual_meshes:
            arm_prefixes = (self.robot.robot_model.naming_prefix, "fixed_mount")
            for geom in range(m.ngeom):
                body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[geom]) or ""
                if not body.startswith(arm_prefixes):
                    continue
                if m.geom_group[geom] == 1:
                    m.geom_group[geom] = 3  # hidden: the detailed visual mesh
                elif m.geom_group[geom] == 0:
                    m.geom_group[geom] = 4  # shown: the collision mesh, in a neutral grey
                    m.geom_rgba[geom] = (0.75, 0.75, 0.78, 1.0)
                    m.geom_matid[geom] = -1
            option.geomgroup[4] = 1
        return option

    def _render_camera(self, camera: str, size: int) -> np.ndarray:
        renderer = self._renderers.get(size)
        if renderer is None:
            renderer, close = make_renderer(self, self.model, size)  # closed at exit too if never closed
            self._renderers[size] = renderer
            self._renderer_finalizers.append(close)
        # mujoco.Renderer returns row 0 at the top (robosuite's own renders are upside down, OpenGL order).
        renderer.update_scene(self.data, camera=CAMERAS[camera], scene_option=self._scene_option)
        return renderer.render().copy()

    def _info(self, unstable: bool, invalid: bool, force_torque: np.ndarray | None = None) -> dict[str, Any]:
        force_torque = self._read_force_torque() if force_torque is None else force_torque
        info = step_info(force_torque, int(self.stages.sum()), bool(self.stages[-1]), unstable, invalid)
        info["stages_reached"] = self.stages.copy()
        return info
