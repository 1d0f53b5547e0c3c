"""The pick-and-place scene in one PyBullet client: table, Panda, holder, utensil and bin.

The Panda (``franka_panda/panda.urdf``) stands at the origin of the world, which is its base frame
``panda_link0``, on a table whose top is z = 0. In front of it a square cup (the holder) holds an
upright box-shaped utensil handle; to its left stands pybullet_data's tray as the bin. Every call
names its ``physicsClientId`` so several scenes can live in one process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p
import pybullet_data

from sim_robot.config import SimConfig

__all__ = [
    "ARM_JOINTS",
    "EE_LINK",
    "FINGER_JOINTS",
    "FINGER_LINKS",
    "HOME_CONFIGURATION",
    "JOINT_NAMES",
    "SceneHandles",
    "build_scene",
    "randomise",
]

ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS = (9, 10)
FINGER_LINKS = (9, 10)
EE_LINK = 11  # panda_grasptarget: the tool centre point between the finger pads
JOINT_NAMES = (
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
    "panda_finger_joint1",
    "panda_finger_joint2",
)
# Elbow up, gripper pointing down 0.49 m above the table at x = 0.31 m, fingers open.
HOME_CONFIGURATION = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.04, 0.04)

_TABLE_HALF = (0.6, 0.6, 0.025)
_TABLE_CENTRE = (0.4, 0.0, -0.025)
_FLOOR_Z = -0.75


@dataclass(frozen=True)
class SceneHandles:
    """Body unique ids of the scene's parts in client ``client``."""

    client: int
    robot: int
    table: int
    holder: int
    object: int
    bin: int


def _static_box(client: int, half: tuple[float, ...], centre: tuple[float, ...], rgba) -> int:
    collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    visual = p.createVisualShape(
        p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client
    )
    return p.createMultiBody(0.0, collision, visual, centre, physicsClientId=client)


def _holder(client: int, config: SimConfig) -> int:
    layout = config.layout
    inner = layout.holder_inner_width / 2.0
    wall = layout.holder_wall / 2.0
    outer = inner + layout.holder_wall
    floor = layout.holder_floor / 2.0
    height = layout.holder_height / 2.0
    halves = [
        (outer, outer, floor),
        (wall, outer, height),
        (wall, outer, height),
        (inner, wall, height),
        (inner, wall, height),
    ]
    offsets = [
        (0.0, 0.0, floor),
        (inner + wall, 0.0, height),
        (-inner - wall, 0.0, height),
        (0.0, inner + wall, height),
        (0.0, -inner - wall, height),
    ]
    kinds = [p.GEOM_BOX] * len(halves)
    collision = p.createCollisionShapeArray(
        kinds, halfExtents=halves, collisionFramePositions=offsets, physicsClientId=client
    )
    visual = p.createVisualShapeArray(
        kinds,
        halfExtents=halves,
        visualFramePositions=offsets,
        rgbaColors=[(0.55, 0.35, 0.2, 1.0)] * len(halves),
        physicsClientId=client,
    )
    x, y = layout.holder_position
    return p.createMultiBody(0.0, collision, visual, (x, y, 0.0), physicsClientId=client)


def _utensil(client: int, config: SimConfig) -> int:
    layout = config.layout
    half = tuple(s / 2.0 for s in layout.object_size)
    collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    visual = p.createVisualShape(
        p.GEOM_BOX, halfExtents=half, rgbaColor=(0.9, 0.75, 0.3, 1.0), physicsClientId=client
    )
    body = p.createMultiBody(
        layout.object_mass, collision, visual, _object_home(config), physicsClientId=client
    )
    p.changeDynamics(
        body,
        -1,
        lateralFriction=layout.object_friction,
        spinningFriction=0.001,
        rollingFriction=0.0001,
        physicsClientId=client,
    )
    return body


def _object_home(config: SimConfig) -> tuple[float, float, float]:
    layout = config.layout
    x, y = layout.holder_position
    return (x, y, layout.holder_floor + layout.object_size[2] / 2.0)


def _robot(client: int) -> int:
    robot = p.loadURDF(
        "franka_panda/panda.urdf",
        (0.0, 0.0, 0.0),
        useFixedBase=True,
        flags=p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES,
        physicsClientId=client,
    )
    for joint, q in zip((*ARM_JOINTS, *FINGER_JOINTS), HOME_CONFIGURATION, strict=True):
        p.resetJointState(robot, joint, q, physicsClientId=client)
    for link in FINGER_LINKS:
        p.changeDynamics(
            robot, link, lateralFriction=1.0, spinningFriction=0.001, physicsClientId=client
        )
    # Motors off for every joint; the arm controller drives them explicitly.
    for joint in range(p.getNumJoints(robot, physicsClientId=client)):
        p.setJointMotorControl2(robot, joint, p.VELOCITY_CONTROL, force=0.0, physicsClientId=client)
    return robot


def build_scene(client: int, config: SimConfig) -> SceneHandles:
    """Reset client ``client`` and build the scene in its nominal state (see ``randomise``)."""
    p.resetSimulation(physicsClientId=client)
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    p.setGravity(0.0, 0.0, -9.81, physicsClientId=client)
    p.setPhysicsEngineParameter(
        fixedTimeStep=1.0 / config.physics_hz,
        numSolverIterations=config.solver_iterations,
        deterministicOverlappingPairs=1,
        physicsClientId=client,
    )
    p.loadURDF("plane.urdf", (0.0, 0.0, _FLOOR_Z), physicsClientId=client)
    table = _static_box(client, _TABLE_HALF, _TABLE_CENTRE, (0.8, 0.8, 0.8, 1.0))
    layout = config.layout
    bx, by = layout.bin_position
    bin_id = p.loadURDF(
        "tray/traybox.urdf",
        (bx, by, 0.0),
        globalScaling=layout.bin_scale,
        useFixedBase=True,
        physicsClientId=client,
    )
    holder = _holder(client, config)
    utensil = _utensil(client, config)
    robot = _robot(client)
    return SceneHandles(client, robot, table, holder, utensil, bin_id)


def randomise(scene: SceneHandles, config: SimConfig, rng: np.random.Generator) -> None:
    """Put the episode's initial state in place: the utensil upright in the holder turned by a
    yaw drawn from ``rng``, the arm at home plus a uniform joint jitter, the fingers open."""
    client = scene.client
    layout = config.layout
    yaw = float(rng.uniform(-layout.object_yaw_jitter, layout.object_yaw_jitter))
    p.resetBasePositionAndOrientation(
        scene.object,
        _object_home(config),
        p.getQuaternionFromEuler((0.0, 0.0, yaw)),
        physicsClientId=client,
    )
    p.resetBaseVelocity(scene.object, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=client)
    jitter = rng.uniform(-config.initial_joint_jitter, config.initial_joint_jitter, len(ARM_JOINTS))
    for joint, q in zip(ARM_JOINTS, np.add(HOME_CONFIGURATION[:7], jitter), strict=True):
        p.resetJointState(scene.robot, joint, float(q), 0.0, physicsClientId=client)
    for joint, q in zip(FINGER_JOINTS, HOME_CONFIGURATION[7:], strict=True):
        p.resetJointState(scene.robot, joint, q, 0.0, physicsClientId=client)
