"""MuJoCo physics both env families share: the instability check around a step and the wrist F/T reading."""

from __future__ import annotations

import mujoco
import numpy as np

_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def clear_instability(data: mujoco.MjData) -> None:
    """Zero MuJoCo's bad qpos/qvel/qacc warning counters before a step.

    MuJoCo flags an unstable state with such a warning and auto-resets mjData (which also zeroes the counters
    before re-counting): cleared first, any count after the step means the step was unstable.
    """
    for warning in _INSTABILITY_WARNINGS:
        data.warning[warning].number = 0


def was_unstable(data: mujoco.MjData) -> bool:
    """Whether MuJoCo counted a bad qpos/qvel/qacc since :func:`clear_instability`."""
    return any(data.warning[warning].number > 0 for warning in _INSTABILITY_WARNINGS)


def contact_wrench(raw_force: np.ndarray, raw_torque: np.ndarray, site_rotation: np.ndarray, weight: np.ndarray,
                   com: np.ndarray, site_position: np.ndarray) -> np.ndarray:
    """The load a wrist F/T sensor reads from contacts: its raw (force, torque) sensor data, in the sensor frame,
    less the weight of what hangs below it (the tool's own weight and its moment about the site).

    :param site_rotation: the sensor site's 3x3 orientation (world).
    :param weight: the hanging tool's weight (N, world).
    :param com: the tool's centre of mass (world); ``site_position`` the sensor site's.
    """
    weight_in_site = site_rotation.T @ weight
    com_offset = site_rotation.T @ (com - site_position)
    force = -(raw_force + weight_in_site)
    torque = -(raw_torque + _cross3(com_offset, weight_in_site))
    return np.concatenate([force, torque])


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~20 us per call, more than the rest of a Metal Touch step)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
