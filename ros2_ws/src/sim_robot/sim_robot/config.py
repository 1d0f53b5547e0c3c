"""Frozen configuration of the simulated Panda, its scene, task monitor and camera.

Every length is in metres, angles in radians, rates in hertz, times in seconds of simulated time.
The robot base frame ``panda_link0`` coincides with the simulation's world frame and the table top
is the plane z = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial

from we_common import scene_layout
from we_common.checks import (
    finite_number,
    finite_vector,
    int_at_least,
    non_negative_number,
    positive_number,
)
from we_common.interfaces import BASE_FRAME
from we_common.scene_layout import GRIPPER_DOWN_XYZW

from sim_robot.errors import SimRobotError

# BASE_FRAME is we_common.interfaces' and GRIPPER_DOWN_XYZW we_common.scene_layout's (the same
# objects), re-exported for existing callers.
__all__ = [
    "BASE_FRAME",
    "CAMERA_SIZE_RANGE",
    "GRIPPER_DOWN_XYZW",
    "CameraConfig",
    "SceneLayout",
    "SimConfig",
]

CAMERA_SIZE_RANGE = (8, 1024)
"""Inclusive range (px) of the camera image's width and height."""


_finite = partial(finite_number, error=SimRobotError)
_positive = partial(positive_number, error=SimRobotError)
_non_negative = partial(non_negative_number, error=SimRobotError)
_vector = partial(finite_vector, error=SimRobotError)


@dataclass(frozen=True)
class SceneLayout:
    """Where the holder, the utensil-like object and the bin stand on the table (base frame).

    The defaults are the layout of ``we_common.scene_layout``, which the planner's goals and the
    simulated operator share.

    The object is an upright box ``object_size`` (x, y, z extents) standing on the holder's floor;
    the holder is a square cup of inner width ``holder_inner_width`` and height ``holder_height``;
    the bin is pybullet_data's ``tray/traybox.urdf`` scaled by ``bin_scale`` (0.6 m at scale 1).
    """

    holder_position: tuple[float, float] = scene_layout.HOLDER_POSITION
    holder_inner_width: float = 0.04
    holder_wall: float = 0.008
    holder_height: float = 0.07
    holder_floor: float = scene_layout.HOLDER_FLOOR
    object_size: tuple[float, float, float] = scene_layout.OBJECT_SIZE
    object_mass: float = 0.08
    object_friction: float = 1.0
    object_yaw_jitter: float = 0.3
    bin_position: tuple[float, float] = scene_layout.BIN_POSITION
    bin_scale: float = 0.5
    grasp_depth: float = scene_layout.GRASP_DEPTH
    release_height: float = scene_layout.RELEASE_HEIGHT

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "holder_position", _vector("holder_position", self.holder_position, 2)
        )
        object.__setattr__(self, "bin_position", _vector("bin_position", self.bin_position, 2))
        size = _vector("object_size", self.object_size, 3)
        for i, extent in enumerate(size):
            _positive(f"object_size[{i}]", extent)
        object.__setattr__(self, "object_size", size)
        for name in (
            "holder_inner_width",
            "holder_wall",
            "holder_height",
            "holder_floor",
            "object_mass",
            "object_friction",
            "bin_scale",
            "grasp_depth",
            "release_height",
        ):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        object.__setattr__(
            self, "object_yaw_jitter", _non_negative("object_yaw_jitter", self.object_yaw_jitter)
        )
        if max(size[0], size[1]) * math.sqrt(2.0) >= self.holder_inner_width:
            raise SimRobotError(
                f"object_size {size[:2]} does not fit turned in holder_inner_width "
                f"{self.holder_inner_width}"
            )
        if self.grasp_depth >= size[2] - self.holder_height:
            raise SimRobotError(
                f"grasp_depth {self.grasp_depth} reaches into the holder (object height {size[2]}, "
                f"holder height {self.holder_height})"
            )

    @property
    def object_height(self) -> float:
        """Height (m) of the upright object's top above the table."""
        return self.holder_floor + self.object_size[2]

    @property
    def pick_position(self) -> tuple[float, float, float]:
        """Exact grasp point (m, base frame): on the object axis, ``grasp_depth`` below the top."""
        x, y = self.holder_position
        return (x, y, self.object_height - self.grasp_depth)

    @property
    def place_position(self) -> tuple[float, float, float]:
        """Exact release point (m, base frame): above the bin's centre at ``release_height``."""
        x, y = self.bin_position
        return (x, y, self.release_height)

    @property
    def bin_half_width(self) -> float:
        """Half the bin's outer width (m): the traybox is 0.6 m across at scale 1."""
        return 0.3 * self.bin_scale

    @property
    def bin_rim_height(self) -> float:
        """Height (m) of the bin's rim above the table (the traybox walls: 0.134 m at scale 1)."""
        return 0.134 * self.bin_scale


@dataclass(frozen=True)
class CameraConfig:
    """A fixed camera above and behind the robot's shoulder looking down at the workspace."""

    width: int = 160
    height: int = 120
    fov_deg: float = 60.0
    eye: tuple[float, float, float] = (-0.3, 0.05, 1.25)
    target: tuple[float, float, float] = (0.6, 0.05, 0.0)
    near: float = 0.05
    far: float = 3.0

    def __post_init__(self) -> None:
        low, high = CAMERA_SIZE_RANGE
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise SimRobotError(
                    f"camera {name} must be an int in [{low}, {high}], got {value!r}"
                )
        fov = _positive("camera fov_deg", self.fov_deg)
        if fov >= 170.0:
            raise SimRobotError(f"camera fov_deg must be < 170, got {self.fov_deg!r}")
        object.__setattr__(self, "fov_deg", fov)
        object.__setattr__(self, "eye", _vector("camera eye", self.eye, 3))
        object.__setattr__(self, "target", _vector("camera target", self.target, 3))
        near = _positive("camera near", self.near)
        far = _positive("camera far", self.far)
        if far <= near:
            raise SimRobotError(f"camera far {far} must exceed near {near}")
        object.__setattr__(self, "near", near)
        object.__setattr__(self, "far", far)
        if self.eye == self.target:
            raise SimRobotError(f"camera eye and target coincide at {self.eye}")


@dataclass(frozen=True)
class SimConfig:
    """Physics, control and monitoring settings of one simulated episode.

    ``control_hz`` must divide ``physics_hz``: each control tick runs ``physics_hz / control_hz``
    physics steps with the command held. Limits: ``max_linear_speed`` (m/s, norm of the linear
    twist), ``max_angular_speed`` (rad/s, norm), ``max_gripper_speed`` (m/s, opening rate) and
    ``joint_speed_scale`` times the URDF joint velocity limits. ``dls_damping`` is lambda of the
    damped least squares. ``tilt_threshold`` (rad) from upright makes an ungrasped object knocked
    over. ``time_limit`` (s) ends an episode as failed. ``solver_iterations`` of the constraint
    solver: 20 grasps as reliably as PyBullet's default 50 at 30 % less cost per step.
    """

    seed: int = 0
    gui: bool = False
    physics_hz: float = 240.0
    control_hz: float = 60.0
    solver_iterations: int = 20
    command_timeout: float = 0.25
    max_linear_speed: float = 0.5
    max_angular_speed: float = 1.5
    max_gripper_speed: float = 0.1
    joint_speed_scale: float = 1.0
    joint_limit_margin: float = 0.02
    dls_damping: float = 0.03
    arm_force_scale: float = 1.0
    gripper_force: float = 20.0
    initial_joint_jitter: float = 0.02
    tilt_threshold: float = 0.5
    time_limit: float = 60.0
    layout: SceneLayout = field(default_factory=SceneLayout)
    camera: CameraConfig = field(default_factory=CameraConfig)

    def __post_init__(self) -> None:
        object.__setattr__(self, "seed", int_at_least("seed", self.seed, 0, SimRobotError))
        if (
            isinstance(self.solver_iterations, bool)
            or not isinstance(self.solver_iterations, int)
            or not 1 <= self.solver_iterations <= 500
        ):
            raise SimRobotError(
                f"solver_iterations must be an int in [1, 500], got {self.solver_iterations!r}"
            )
        if not isinstance(self.gui, bool):
            raise SimRobotError(f"gui must be a bool, got {self.gui!r}")
        for name in (
            "physics_hz",
            "control_hz",
            "command_timeout",
            "max_linear_speed",
            "max_angular_speed",
            "max_gripper_speed",
            "dls_damping",
            "arm_force_scale",
            "gripper_force",
            "tilt_threshold",
            "time_limit",
        ):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for name in ("joint_limit_margin", "initial_joint_jitter"):
            object.__setattr__(self, name, _non_negative(name, getattr(self, name)))
        scale = _positive("joint_speed_scale", self.joint_speed_scale)
        if scale > 1.0:
            raise SimRobotError(
                f"joint_speed_scale must be in (0, 1], got {self.joint_speed_scale!r}"
            )
        object.__setattr__(self, "joint_speed_scale", scale)
        ratio = self.physics_hz / self.control_hz
        if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9:
            raise SimRobotError(
                f"control_hz {self.control_hz} must divide physics_hz {self.physics_hz}"
            )
        if self.tilt_threshold >= math.pi / 2:
            raise SimRobotError(f"tilt_threshold must be < pi/2 rad, got {self.tilt_threshold!r}")
        if not isinstance(self.layout, SceneLayout):
            raise SimRobotError(f"layout must be a SceneLayout, got {type(self.layout).__name__}")
        if not isinstance(self.camera, CameraConfig):
            raise SimRobotError(f"camera must be a CameraConfig, got {type(self.camera).__name__}")

    @property
    def steps_per_tick(self) -> int:
        """Physics steps per control tick."""
        return round(self.physics_hz / self.control_hz)

    @property
    def control_period(self) -> float:
        """Control period (s)."""
        return 1.0 / self.control_hz
