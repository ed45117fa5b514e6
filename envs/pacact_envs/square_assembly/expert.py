"""Scripted Square Assembly expert: a closed-loop pick-and-place on the simulator's nut and peg poses.

Every control step the expert reads the nut's handle, centre and yaw from the simulator and outputs robosuite's
7-D delta action (an operational-space position/orientation step and the gripper command):

``approach`` above the handle with the fingers across it -> ``descend`` -> ``grasp`` (close) -> ``lift`` the nut
clear of the peg -> ``carry`` it over the square peg and turn it square to the peg -> ``lower`` it down the peg ->
``release`` -> ``retreat`` upwards.

Recoveries: fingers that land on the nut's frame back up and aim further out on the handle; a nut that slips
out of the fingers sends the expert back to ``approach``; a nut that jams on the peg's top is lifted and
re-aligned. Seeded variability (speed, hover and lift heights, grasp offsets, pauses, small action noise) makes
demonstrations differ. The observation is not used: the expert reads privileged simulator state.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .env import SquareAssemblyEnv, wrap, yaw_of

POS_SCALE = 0.05  # m per unit action (OSC_POSE output_max)
ROT_SCALE = 0.5  # rad per unit action
PEG_HALF_HEIGHT = 0.1  # m
# Joint 7 (the wrist's roll) turns the fingers; keep commanded heading changes inside its range with a margin.
_Q7_MARGIN = 0.2  # rad


def _rotvec(rot: np.ndarray) -> np.ndarray:
    """Axis-angle vector (rad) of a 3x3 rotation matrix."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    vel = np.empty(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


def _down_rotation(heading: float) -> np.ndarray:
    """Gripper orientation pointing straight down with its closing (x) axis at ``heading`` in the xy plane."""
    x = np.array([np.cos(heading), np.sin(heading), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([x, np.cross(z, x), z])


class SquareAssemblyExpert:
    """Closed-loop scripted expert for :class:`~pacact_envs.square_assembly.SquareAssemblyEnv`.

    :param env: the (possibly wrapped) Square Assembly env it drives.
    :param variability: 0 for the nominal expert; 1 for the default spread of speed, heights, offsets, timing.
    :param seed: seed of the variability.
    :param max_speed: nominal largest commanded translation per step (m; robosuite's OSC covers ~1/3 of it).
    """

    def __init__(self, env, variability: float = 0.0, seed: int | None = None, max_speed: float = 0.03) -> None:
        self.env: SquareAssemblyEnv = env.unwrapped
        if not isinstance(self.env, SquareAssemblyEnv):
            raise TypeError(f"SquareAssemblyExpert drives a SquareAssemblyEnv, got {type(self.env).__name__}")
        if variability < 0:
            raise ValueError(f"variability must be >= 0, got {variability}")
        self.variability = float(variability)
        self.rng = np.random.default_rng(seed)
        self.max_speed = float(max_speed)
        self.phase: str | None = None
        q7_joint = self.env.model.joint(self.env.robot.robot_joints[-1])
        self._q7_adr = int(q7_joint.qposadr[0])
        self._q7_range = self.env.model.jnt_range[q7_joint.id].copy()

    # ---------------------------------------------------------------------------------------- episode
    def reset(self) -> None:
        """Draw this episode's variations (call after ``env.reset``)."""
        v = self.variability
        u = lambda lo, hi: float(self.rng.uniform(lo, hi))  # noqa: E731
        self.speed = self.max_speed * (1.0 + v * u(-0.3, 0.1))
        self.hover = 0.08 + v * u(-0.02, 0.02)  # above the handle before descending (m)
        # Grasp point relative to the handle's centre, in the nut's frame: 6 mm outwards along the handle, so that
        # the open fingers (~2.4 cm wide along it) clear the nut's frame, whose outer edge is 1 cm inside the centre.
        self.grasp_offset = np.array([0.006 + v * u(-0.003, 0.003), v * u(-0.002, 0.002), 0.002 + v * u(-0.002, 0.003)])
        self.grasp_steps = 8 + int(round(v * u(0, 4)))
        self.lift_clearance = 0.07 + v * u(-0.015, 0.015)  # nut bottom above the peg's top while carrying (m)
        self.release_steps = 6 + int(round(v * u(0, 3)))
        self.noise = 0.03 * v  # std of the action noise on the translation part (action units)
        self.phase = "approach"
        self._phase_steps = 0
        self._grasp_heading: float | None = None
        self._carry_heading: float | None = None
        self._z_history: list[float] = []  # eef (descend) or nut (lower) heights in this phase, for stall checks

    def _set_phase(self, phase: str) -> None:
        self.phase, self._phase_steps = phase, 0
        self._z_history = []
        if phase == "approach":
            self._grasp_heading = None
        if phase == "carry":
            self._carry_heading = None

    # -------------------------------------------------------------------------------------------- act
    def act(self, observation=None) -> np.ndarray:
        """robosuite's 7-D delta action for the next control step."""
        if self.phase is None:
            raise RuntimeError("call expert.reset() after env.reset() before act()")
        env = self.env
        self._phase_steps += 1
        eef, nut, handle = env.eef_position, env.nut_position, env.handle_position
        nut_rot = env.nut_rotation
        peg_top = env.peg_position[2] + PEG_HALF_HEIGHT
        carry_z = peg_top + self.lift_clearance + 0.01  # nut centre height while carrying

        if self.phase in ("approach", "descend", "grasp"):
            if self._grasp_heading is None or self.phase == "approach":
                self._grasp_heading = self._pick_heading(yaw_of(nut_rot) + np.pi / 2, period=np.pi)
            grasp_point = handle + nut_rot @ self.grasp_offset
            if self.phase == "approach":
                target = grasp_point + [0.0, 0.0, self.hover]
                close = np.linalg.norm((target - eef)[:2]) < 0.004 and abs(target[2] - eef[2]) < 0.02
                done = close and abs(self._heading_error(self._grasp_heading)) < 0.06
                if done or self._phase_steps > 80:
                    self._set_phase("descend")
                return self._action(target, self._grasp_heading, gripper=-1.0)
            if self.phase == "descend":
                self._z_history.append(float(eef[2]))
                if np.linalg.norm(grasp_point - eef) < 0.004 or self._phase_steps > 40:
                    self._set_phase("grasp")
                elif (
                    self._phase_steps > 4
                    and np.linalg.norm((grasp_point - eef)[:2]) < 0.004
                    and eef[2] > grasp_point[2] + 0.005
                    and self._z_history[-4] - eef[2] < 0.001
                ):
                    # The fingers sit on the nut's frame: back up and grasp a little further out on the handle.
                    self.grasp_offset[0] = min(self.grasp_offset[0] + 0.004, 0.018)
                    heading = self._grasp_heading
                    self._set_phase("approach")
                    return self._action(eef + [0.0, 0.0, 0.03], heading, gripper=-1.0)
                # Down only while above the handle: fingertips dragged over the table or nut would push it away.
                target = grasp_point.copy()
                if np.linalg.norm((grasp_point - eef)[:2]) > 0.004:
                    target[2] = max(eef[2], grasp_point[2] + 0.01)
                return self._action(target, self._grasp_heading, gripper=-1.0, speed=0.6 * self.speed)
            if self._phase_steps >= self.grasp_steps:
                self._set_phase("lift")
            return self._action(grasp_point, self._grasp_heading, gripper=1.0, speed=0.5 * self.speed)

        if self.phase in ("lift", "carry", "lower") and self._phase_steps > 6 and self._lost_nut():
            self._set_phase("approach")  # the nut slipped out of the fingers: open, go back and grasp it again
            return self._action(eef + [0.0, 0.0, 0.03], self._heading(), gripper=-1.0)

        if self.phase == "lift":
            target = eef + [0.0, 0.0, carry_z - nut[2]]
            if nut[2] > carry_z - 0.015 or self._phase_steps > 60:
                self._set_phase("carry")
            return self._action(target, self._heading(), gripper=1.0)

        if self.phase == "carry":
            if self._carry_heading is None:
                self._carry_heading = self._pick_carry_heading()
            xy_error = env.peg_position[:2] - nut[:2]
            target = eef + np.array([xy_error[0], xy_error[1], carry_z - nut[2]])
            aligned = np.linalg.norm(xy_error) < 0.004 and abs(env.nut_yaw_error()) < 0.05
            if aligned or self._phase_steps > 120:
                self._set_phase("lower")
            return self._action(target, self._carry_heading, gripper=1.0)

        if self.phase == "lower":
            xy_error = env.peg_position[:2] - nut[:2]
            target = eef + np.array([xy_error[0], xy_error[1], env.nut_rest_z - nut[2]])
            self._z_history.append(float(nut[2]))
            if nut[2] < env.nut_rest_z + 0.025 or (self._phase_steps > 30 and nut[2] < peg_top - 0.03):
                self._set_phase("release")
            elif self._phase_steps > 12 and nut[2] > peg_top - 0.02 and self._z_history[-10] - nut[2] < 0.003:
                self._set_phase("carry")  # jammed on the peg's top: lift back up and re-align
            return self._action(target, self._heading(), gripper=1.0, speed=0.5 * self.speed)

        if self.phase == "release":
            if self._phase_steps >= self.release_steps:
                self._set_phase("retreat")
            return self._action(eef, self._heading(), gripper=-1.0)

        # retreat: straight up, fingers open (the env terminates on success)
        return self._action(eef + [0.0, 0.0, 0.05], self._heading(), gripper=-1.0)

    # --------------------------------------------------------------------------------------- helpers
    def _heading(self) -> float:
        """Current heading of the fingers' closing axis (rad)."""
        return yaw_of(self.env.eef_rotation)

    def _heading_error(self, heading: float) -> float:
        return wrap(heading - self._heading())

    def _lost_nut(self) -> bool:
        """The handle is no longer between the fingers."""
        return not self.env.is_grasping() and np.linalg.norm(self.env.handle_position - self.env.eef_position) > 0.025

    def _pick_carry_heading(self) -> float:
        """Finger heading that turns the nut square to the peg (its yaw matters modulo 90 degrees).

        Of the equivalent nut yaws, the handle should not point away from the robot (+x): holding it there, over
        the peg, would stretch the arm to the edge of its reach. Among the others the smallest wrist turn wins,
        within joint 7's range.
        """
        current, nut_yaw = self._heading(), yaw_of(self.env.nut_rotation)
        base = -self.env.nut_yaw_error()
        q7 = float(self.env.data.qpos[self._q7_adr])
        lo, hi = self._q7_range + [_Q7_MARGIN, -_Q7_MARGIN]
        best, best_cost = current + base, np.inf
        for k in range(-4, 5):
            turn = base + k * np.pi / 2
            cost = abs(turn) + 3.0 * max(0.0, np.cos(nut_yaw + turn) - 0.2) + (0.0 if lo <= q7 - turn <= hi else 10.0)
            if cost < best_cost:
                best, best_cost = current + turn, cost
        return best

    def _pick_heading(self, wanted: float, period: float) -> float:
        """The heading equivalent to ``wanted`` (modulo ``period``) that the wrist reaches with the least turn.

        Turning the fingers' heading by +d turns joint 7 by -d (its axis points down); candidates that would
        push joint 7 past its range are skipped.
        """
        current = self._heading()
        base = wrap(wanted - current, period)
        q7 = float(self.env.data.qpos[self._q7_adr])
        lo, hi = self._q7_range + [_Q7_MARGIN, -_Q7_MARGIN]
        turns = sorted((base + k * period for k in range(-3, 4)), key=abs)
        for turn in turns:
            if lo <= q7 - turn <= hi:
                return current + turn
        return current + turns[0]

    def _action(self, target: np.ndarray, heading: float, gripper: float, speed: float | None = None) -> np.ndarray:
        """Delta action towards ``target`` (eef position) and ``heading``.

        The horizontal and the vertical step are capped at ``speed`` separately, so that a long way down never
        starves the horizontal correction.
        """
        delta = np.asarray(target, dtype=np.float64) - self.env.eef_position
        limit = self.speed if speed is None else speed
        horizontal = float(np.linalg.norm(delta[:2]))
        if horizontal > limit:
            delta[:2] *= limit / horizontal
        delta[2] = np.clip(delta[2], -limit, limit)
        action = np.zeros(7)
        action[:3] = 1.5 * delta / POS_SCALE
        if self.noise > 0:
            action[:3] += self.rng.normal(0.0, self.noise, size=3)
        rot_error = _rotvec(_down_rotation(heading) @ self.env.eef_rotation.T)
        angle = float(np.linalg.norm(rot_error))
        if angle > 0.2:
            rot_error *= 0.2 / angle
        action[3:6] = 1.5 * rot_error / ROT_SCALE
        action[6] = gripper
        return np.clip(action, -1.0, 1.0).astype(np.float32)
