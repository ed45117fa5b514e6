"""The Metal Touch scene, built with MuJoCo's MjSpec from robosuite's UR5e model.

Paper, "Metal Touch Precision Contact Scenario": a 6-DoF arm with a stick-like probe, a carrier platform
(100 mm x 100 mm x 50 mm) fixed on the table, and an annular rubber-metal part on it whose rubber boundary
forms four contact regions. A 6-axis force/torque sensor sits at the wrist, between flange and probe.

Frames: the robot base stands at the world origin on the table top (z = 0); x points away from the robot.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
# Position-servo stiffness (N·m/rad) and damping per joint: the light wrist links need far smaller gains
# than the shoulder (naive uniform gains make wrist_3 unstable, see ENVIRONMENT.md).
JOINT_KP = (3000.0, 3000.0, 2000.0, 500.0, 500.0, 200.0)
JOINT_KV = (300.0, 300.0, 200.0, 30.0, 30.0, 10.0)
JOINT_ARMATURE = (0.5, 0.5, 0.3, 0.05, 0.05, 0.02)
JOINT_RANGE = (-np.pi, np.pi)

REGION_NAMES = ("far", "left", "near", "right")  # ring quadrants centred on +x, +y, -x, -y
CAMERA_NAMES = ("front", "wrist")

# Collision bits: the probe touches the part, platform and table; the arm's links touch the table only.
_PROBE_BIT, _ARM_BIT = 1, 2
# Geom groups: 0 the scene (table, platform, part, ring) and the probe, 1 robosuite's detailed arm meshes,
# 3 the arm's collision meshes (the cheap stand-in for 1). A renderer shows 0 and one of 1 / 3.
ARM_VISUAL_GROUP, ARM_COLLISION_GROUP = 1, 3


@dataclass(frozen=True)
class SceneGeometry:
    """Sizes in metres. Defaults follow the paper (platform 100x100x50 mm, probe radius 1.5 mm)."""

    probe_radius: float = 0.0015
    probe_length: float = 0.10
    probe_mass: float = 0.05
    platform_center: tuple[float, float] = (0.45, 0.0)
    platform_half_size: tuple[float, float, float] = (0.05, 0.05, 0.025)
    metal_radius: float = 0.028
    metal_thickness: float = 0.006
    ring_inner_radius: float = 0.020
    ring_outer_radius: float = 0.028
    ring_height: float = 0.004
    ring_segments: int = 24  # 6 per contact region

    @property
    def metal_top(self) -> float:
        return 2 * self.platform_half_size[2] + self.metal_thickness

    @property
    def ring_top(self) -> float:
        return self.metal_top + self.ring_height


def _robosuite_ur5e_xml() -> Path:
    spec = importlib.util.find_spec("robosuite")
    if spec is None or spec.origin is None:
        raise ImportError("robosuite is needed for its UR5e model: run the project's set-up (make setup)")
    return Path(spec.origin).parent / "models/assets/robots/ur5e/robot.xml"


def build_spec(geometry: SceneGeometry, offscreen_size: int, timestep: float) -> mujoco.MjSpec:
    """Assemble the scene: UR5e with position actuators + probe + F/T sensor, table, platform, part."""
    spec = mujoco.MjSpec.from_file(str(_robosuite_ur5e_xml()))
    spec.modelname = "metal_touch"
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.visual.quality.shadowsize = 0  # software rendering: shadows cost ~30x (ENVIRONMENT.md)
    spec.visual.global_.offwidth = max(640, offscreen_size)
    spec.visual.global_.offheight = max(480, offscreen_size)

    # Torque motors -> joint position servos (absolute joint-position targets, paper's action space).
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for name, kp, kv, armature in zip(JOINT_NAMES, JOINT_KP, JOINT_KV, JOINT_ARMATURE, strict=True):
        joint = spec.joint(name)
        joint.armature = armature
        joint.range = JOINT_RANGE
        act = spec.add_actuator(name=f"servo_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, kv=kv)
        act.ctrlrange = JOINT_RANGE
        act.ctrllimited = True
    for body in spec.bodies:
        body.gravcomp = 1.0  # the controller compensates gravity, as on a real UR5e
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = _ARM_BIT, 0
            geom.group = ARM_COLLISION_GROUP

    _add_probe(spec, geometry)
    _add_world(spec, geometry)
    return spec


def _add_probe(spec: mujoco.MjSpec, g: SceneGeometry) -> None:
    hand = spec.body("right_hand")  # robosuite's flange frame; its +z points out of the tool flange
    wrist_cam = spec.camera("eye_in_hand")
    wrist_cam.name = "wrist"
    wrist_cam.pos = (0.06, 0.0, 0.0)
    probe = hand.add_body(name="probe", pos=(0, 0, 0.005))
    probe.mass = g.probe_mass
    probe.ipos = (0, 0, g.probe_length / 2)
    probe.inertia = (1e-5, 1e-5, 1e-6)
    probe.explicitinertial = True
    probe.gravcomp = 0.0  # the F/T sensor sees the probe's weight; the env removes it (tare)
    probe.add_site(name="ft_site", pos=(0, 0, 0), size=(0.008, 0, 0), rgba=(0.2, 0.2, 0.2, 1))
    probe.add_geom(
        name="probe_flange", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=(0.02, 0.006, 0),
        pos=(0, 0, 0.006), rgba=(0.25, 0.25, 0.25, 1), contype=0, conaffinity=0, mass=0,
    )
    probe.add_geom(
        name="probe", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=(g.probe_radius, 0, 0),
        fromto=(0, 0, 0.012, 0, 0, g.probe_length), rgba=(0.85, 0.75, 0.2, 1),
        contype=_PROBE_BIT, conaffinity=0, condim=3, friction=(0.3, 0.005, 0.0001), mass=0,
    )
    probe.add_site(name="probe_tip", pos=(0, 0, g.probe_length + g.probe_radius), size=(0.002, 0, 0))
    spec.add_sensor(name="ft_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft_site")
    spec.add_sensor(name="ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft_site")


def _add_world(spec: mujoco.MjSpec, g: SceneGeometry) -> None:
    world = spec.worldbody
    both = _PROBE_BIT | _ARM_BIT
    world.add_light(pos=(0.4, 0, 1.5), dir=(0, 0, -1), diffuse=(0.8, 0.8, 0.8), castshadow=False)
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.7, 0.6, 0.02), pos=(0.3, 0, -0.02),
                   rgba=(0.55, 0.45, 0.35, 1), contype=0, conaffinity=both)
    px, py = g.platform_center
    hx, hy, hz = g.platform_half_size
    world.add_geom(name="platform", type=mujoco.mjtGeom.mjGEOM_BOX, size=(hx, hy, hz), pos=(px, py, hz),
                   rgba=(0.3, 0.3, 0.35, 1), contype=0, conaffinity=both)
    part = world.add_body(name="part", pos=(px, py, 2 * hz))  # static body; the env shifts it per reset
    part.add_geom(name="metal", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=(g.metal_radius, g.metal_thickness / 2, 0), pos=(0, 0, g.metal_thickness / 2),
                  rgba=(0.75, 0.77, 0.8, 1), contype=0, conaffinity=both)
    # The rubber ring: a soft boundary of box segments (MuJoCo collides convex shapes only).
    radius = (g.ring_inner_radius + g.ring_outer_radius) / 2
    half_radial = (g.ring_outer_radius - g.ring_inner_radius) / 2
    half_tangent = 1.05 * np.pi * g.ring_outer_radius / g.ring_segments
    colors = ((0.8, 0.15, 0.15, 1), (0.15, 0.6, 0.15, 1), (0.15, 0.3, 0.8, 1), (0.85, 0.6, 0.1, 1))
    per_region = g.ring_segments // len(REGION_NAMES)
    for k in range(g.ring_segments):
        # Region r is centred on angle r * 90 deg, so segment angles start half a region before 0.
        angle = 2 * np.pi * (k + 0.5) / g.ring_segments - np.pi / 4
        region = (k // per_region) % len(REGION_NAMES)
        part.add_geom(
            name=f"ring_{REGION_NAMES[region]}_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
            size=(half_radial, half_tangent, g.ring_height / 2),
            pos=(radius * np.cos(angle), radius * np.sin(angle), g.metal_thickness + g.ring_height / 2),
            quat=(np.cos(angle / 2), 0, 0, np.sin(angle / 2)), rgba=colors[region],
            contype=0, conaffinity=both, solref=(0.01, 1.0), solimp=(0.8, 0.95, 0.002, 0.5, 2),
        )
    world.add_camera(name="front", pos=(px + 0.32, py, 0.32), mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY,
                     targetbody="part", fovy=45)


def region_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Map geom id -> region index (-1 for geoms that are not part of the rubber ring)."""
    lookup = np.full(model.ngeom, -1, dtype=np.int64)
    for geom_id in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom_id) or ""
        if name.startswith("ring_"):
            lookup[geom_id] = REGION_NAMES.index(name.split("_")[1])
    return lookup
