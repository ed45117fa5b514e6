"""The three Metal Touch tasks (paper: Diamond, Cross, Contour) as probe-tip paths over the part.

A task is a sequence of *stops* on the part, in the part's frame (metres, z measured from the part's base):
the expert presses at each stop (Diamond, Cross) or slides through them in contact (Contour). Success for
every task is the same: all four rubber regions touched.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import REGION_NAMES, SceneGeometry


@dataclass(frozen=True)
class Task:
    name: str
    description: str
    stops: tuple[str, ...]  # "center" or a region name, visited in order
    continuous: bool  # True: slide along the ring in contact (Contour) instead of lift-move-press


TASKS: dict[str, Task] = {
    "diamond": Task("diamond", "touch the four side points in sequence", ("far", "left", "near", "right"), False),
    "cross": Task(
        "cross",
        "center -> left -> center -> right -> center -> up -> center -> down",
        ("center", "left", "center", "right", "center", "far", "center", "near"),
        False,
    ),
    "contour": Task("contour", "move continuously along the inner boundary of the rubber ring",
                    ("far", "left", "near", "right", "far"), True),
}


def get_task(name: str) -> Task:
    key = name.lower()
    if key not in TASKS:
        raise ValueError(f"unknown Metal Touch task {name!r}; choose one of {sorted(TASKS)}")
    return TASKS[key]


def stop_position(stop: str, geometry: SceneGeometry) -> np.ndarray:
    """Contact point of a stop in the part frame: ring stops lie on the ring's inner track."""
    if stop == "center":
        return np.array([0.0, 0.0, geometry.metal_thickness])
    angle = REGION_NAMES.index(stop) * np.pi / 2
    r = inner_track_radius(geometry)
    return np.array([r * np.cos(angle), r * np.sin(angle), geometry.metal_thickness + geometry.ring_height])


def inner_track_radius(geometry: SceneGeometry) -> float:
    """Radius of the Contour path: just inside the ring's inner boundary, on the rubber."""
    return geometry.ring_inner_radius + 0.25 * (geometry.ring_outer_radius - geometry.ring_inner_radius)
