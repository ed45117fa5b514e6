"""Scripted Metal Touch experts: a probe-tip path per task, tracked with mink's differential IK.

The expert plans the whole path at reset from the part's position (known to the simulator), then, every
control step, solves IK for the next tip target starting from its previous joint command. Seeded
variability (speed, press depth, hover height, stop jitter, pauses) makes demonstrations differ, so that
behaviour cloning on them is good but not perfect.
"""

from __future__ import annotations

import mink
import numpy as np

from .env import MetalTouchEnv
from .tasks import inner_track_radius, stop_position

_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # probe axis (site z) along -z


class MetalTouchExpert:
    """Task-space expert for :class:`MetalTouchEnv`.

    :param env: the (possibly wrapped) Metal Touch env it drives.
    :param variability: 0 for the nominal expert; 1 for the default spread of speed, depth and timing.
    :param seed: seed of the variability.
    :param step_length: nominal probe-tip travel per control step (m).
    :param press_depth: nominal commanded depth below the contact surface (m); the servo stiffness turns it
        into the contact force.
    """

    def __init__(
        self,
        env,
        variability: float = 0.0,
        seed: int | None = None,
        step_length: float = 0.003,
        press_depth: float = 0.0015,
        hover_height: float = 0.010,
    ) -> None:
        self.env: MetalTouchEnv = env.unwrapped
        self.variability = variability
        self.rng = np.random.default_rng(seed)
        self.step_length = step_length
        self.press_depth = press_depth
        self.hover_height = hover_height
        self.configuration = mink.Configuration(self.env.model)
        self.tip_task = mink.FrameTask("probe_tip", "site", position_cost=1.0, orientation_cost=0.3)
        self.posture_task = mink.PostureTask(self.env.model, cost=1e-3)
        self._path: list[np.ndarray] = []
        self._q: np.ndarray | None = None

    # -------------------------------------------------------------------------------------------- plan
    def reset(self) -> None:
        """Plan the path for the env's current episode (call after ``env.reset``)."""
        jitter = lambda scale: 1.0 + self.variability * self.rng.uniform(-scale, scale)  # noqa: E731
        step = self.step_length * jitter(0.3)
        depth = self.press_depth * jitter(0.4)
        hover = self.hover_height * jitter(0.3)
        part = self.env.part_position
        task = self.env.task
        points = [self.env.tip_position.copy()]
        if task.continuous:
            points += self._contour_path(part, step, depth, hover)
        else:
            for stop in task.stops:
                target = part + stop_position(stop, self.env.geometry)
                target[:2] += self.variability * self.rng.uniform(-0.001, 0.001, size=2)
                above = target + [0, 0, hover]
                points += self._line(points[-1], above, step)
                points += self._line(above, target - [0, 0, depth], step)
                points += [points[-1]] * (1 + int(self.rng.integers(0, 3) * self.variability))
                points += self._line(points[-1], above, step)
        self._path = points[1:]
        self._q = self.env.data.qpos[self.env._qadr].copy()
        self.posture_task.set_target(self._full_q(self._q))

    def _contour_path(self, part: np.ndarray, step: float, depth: float, hover: float) -> list[np.ndarray]:
        g = self.env.geometry
        radius = inner_track_radius(g) + self.variability * self.rng.uniform(-0.0008, 0.0008)
        z = part[2] + g.metal_thickness + g.ring_height - 0.6 * depth  # sliding adds friction load: press less
        start = part + [radius, 0.0, g.metal_thickness + g.ring_height + hover]
        points = self._line(self.env.tip_position, start, step)
        points += self._line(start, np.array([start[0], start[1], z]), step)
        n = max(8, int(np.ceil(2.1 * np.pi * radius / step)))
        for angle in np.linspace(0.0, 2.1 * np.pi, n)[1:]:
            points.append(np.array([part[0] + radius * np.cos(angle), part[1] + radius * np.sin(angle), z]))
        return points

    @staticmethod
    def _line(start: np.ndarray, end: np.ndarray, step: float) -> list[np.ndarray]:
        n = max(1, int(np.ceil(np.linalg.norm(end - start) / step)))
        return [start + (end - start) * (i / n) for i in range(1, n + 1)]

    # ---------------------------------------------------------------------------------------------- act
    def act(self, observation=None) -> np.ndarray:
        """Joint-position targets for the next control step (holds the last target once the path ends)."""
        if self._q is None:
            raise RuntimeError("call expert.reset() after env.reset() before act()")
        target = self._path.pop(0) if self._path else None
        if target is not None:
            self._q = self._solve_ik(target)
        return self._q.astype(np.float32)

    def _solve_ik(self, tip_target: np.ndarray, iterations: int = 8, dt: float = 0.1) -> np.ndarray:
        self.configuration.update(self._full_q(self._q))
        self.tip_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(_DOWN), tip_target))
        for _ in range(iterations):
            velocity = mink.solve_ik(self.configuration, [self.tip_task, self.posture_task], dt, "quadprog", 1e-3)
            self.configuration.integrate_inplace(velocity, dt)
            if np.linalg.norm(self.tip_task.compute_error(self.configuration)[:3]) < 1e-4:
                break
        return self.configuration.q[self.env._qadr].copy()

    def _full_q(self, arm_q: np.ndarray) -> np.ndarray:
        q = self.env.data.qpos.copy()
        q[self.env._qadr] = arm_q
        return q
