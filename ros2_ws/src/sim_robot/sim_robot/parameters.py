"""The ``sim_robot`` node's parameters: name, type, default, range, meaning (ROS-free).

Each parameter is a :class:`we_common.parameters.ParameterSpec` whose default is read off the
library's frozen configurations (``SimConfig``, ``SceneLayout``, ``CameraConfig``,
``SimSessionConfig``, :class:`NodeSettings`), so no default is written twice; the node declares them
with ``we_common.parameters.declare_parameters``. :func:`settings_from_parameters` checks the
values against the specs (types and ranges, as rclpy does) and builds the frozen configurations,
whose constructors validate them further (e.g. ``control_rate_hz`` must divide the 240 Hz
physics rate). All parameters are read once at start-up, hence read-only. Names follow the naming
rule of docs/conventions.md; a renamed parameter's former name (the config field's, mostly) is
refused at start-up naming the new one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from we_common.parameters import ParameterSpec, check_parameters

from sim_robot.config import CAMERA_SIZE_RANGE, CameraConfig, SceneLayout, SimConfig
from sim_robot.errors import SimRobotError
from sim_robot.session import MIN_REFUSE_FACTOR, SimSessionConfig

__all__ = ["PARAMETERS", "NodeSettings", "settings_from_parameters"]


@dataclass(frozen=True)
class NodeSettings:
    """Everything the node needs, validated: simulator, session, timing and clock settings.

    ``real_time_factor`` is simulated seconds per wall-clock second (> 0); ``publish_clock``
    makes the node the ``/clock`` source and stamp its messages with the simulated time.
    """

    sim: SimConfig = field(default_factory=SimConfig)
    session: SimSessionConfig = field(default_factory=SimSessionConfig)
    real_time_factor: float = 1.0
    publish_clock: bool = False

    def __post_init__(self) -> None:
        rtf = self.real_time_factor
        if isinstance(rtf, bool) or not (isinstance(rtf, int | float) and 0.0 < rtf < math.inf):
            raise SimRobotError(f"real_time_factor must be finite and > 0, got {rtf!r}")
        if not isinstance(self.publish_clock, bool):
            raise SimRobotError(f"publish_clock must be a bool, got {self.publish_clock!r}")


def _spec(
    name: str,
    kind: str,
    default: Any,
    description: str,
    bounds: tuple[float, float] | tuple[int, int] | None = None,
    former: str | None = None,
) -> ParameterSpec:
    # The node reads every parameter once at start-up: all are read-only.
    formers = (former,) if former else ()
    return ParameterSpec(
        name, kind, default, description, bounds, read_only=True, former_names=formers
    )


_NODE = NodeSettings()
_SIM = _NODE.sim
_LAYOUT = _SIM.layout
_CAMERA = _SIM.camera
_SESSION = _NODE.session

PARAMETERS: tuple[ParameterSpec, ...] = (
    _spec("seed", "integer", _SIM.seed, "Base seed of the run: episode k (after k calls of "
                  "~/reset) takes its scene (object yaw, arm jitter) from "
                  "we_common.episode_seeds(seed, k), as the offline evaluation's episode k "
                  "does.", (0, 2**31 - 1)),
    _spec("gui", "bool", _SIM.gui, "Open the PyBullet GUI instead of headless DIRECT mode."),
    _spec("control_rate_hz", "double", _SIM.control_hz, "Control rate (Hz): commands are "
                  "applied and state published once per tick; must divide 240.",
                  (1.0, _SIM.physics_hz), former="control_hz"),
    _spec("real_time_factor", "double", _NODE.real_time_factor, "Simulated seconds per "
                  "wall-clock second (the tick timer runs at control_rate_hz x this).",
                  (0.01, 100.0)),
    _spec("publish_clock", "bool", _NODE.publish_clock, "Publish /clock and stamp every "
                  "message with the simulated time (run the other nodes with "
                  "use_sim_time:=true)."),
    _spec("command_timeout_s", "double", _SIM.command_timeout, "A twist or gripper input "
                  "silent this long (s, simulated) is zeroed.", (0.01, 5.0),
                  former="command_timeout"),
    _spec("max_linear", "double", _SIM.max_linear_speed, "Limit (m/s) on the norm "
                  "of the tool's linear velocity; beyond it commands are scaled down.",
                  (0.01, 2.0), former="max_linear_speed"),
    _spec("max_angular", "double", _SIM.max_angular_speed, "Limit (rad/s) on the "
                  "norm of the tool's angular velocity.", (0.01, 6.0), former="max_angular_speed"),
    _spec("max_gripper", "double", _SIM.max_gripper_speed, "Limit (m/s) on the "
                  "finger opening velocity.", (0.001, 0.2), former="max_gripper_speed"),
    _spec("refuse_factor", "double", _SESSION.refuse_factor, "A command above this "
                  "multiple of a limit is refused (zero twist) instead of clamped.",
                  (MIN_REFUSE_FACTOR, 100.0)),
    _spec("dls_damping_m", "double", _SIM.dls_damping, "Damping lambda of the damped "
                  "least squares (m): larger is steadier near singularities, less exact.",
                  (0.001, 1.0), former="dls_damping"),
    _spec("tilt_threshold_rad", "double", _SIM.tilt_threshold, "Tilt (rad) from upright at "
                  "which an ungrasped object counts as knocked over.", (0.05, 1.5),
                  former="tilt_threshold"),
    _spec("time_limit_s", "double", _SIM.time_limit, "Simulated seconds after which an "
                  "episode fails with a timeout.", (1.0, 3600.0), former="time_limit"),
    _spec("camera_rate_hz", "double", _SESSION.camera_rate, "Camera images per simulated "
                  "second on camera/image_raw (0 disables it).", (0.0, 30.0), former="camera_rate"),
    _spec("camera_width", "integer", _CAMERA.width, "Camera image width (px).",
                  CAMERA_SIZE_RANGE),
    _spec("camera_height", "integer", _CAMERA.height, "Camera image height (px).",
                  CAMERA_SIZE_RANGE),
    _spec("holder_x_m", "double", _LAYOUT.holder_position[0], "Holder centre x (m, "
                  "panda_link0).", (0.2, 0.8), former="holder_x"),
    _spec("holder_y_m", "double", _LAYOUT.holder_position[1], "Holder centre y (m).",
                  (-0.6, 0.6), former="holder_y"),
    _spec("bin_x_m", "double", _LAYOUT.bin_position[0], "Bin centre x (m).", (0.2, 0.8),
                  former="bin_x"),
    _spec("bin_y_m", "double", _LAYOUT.bin_position[1], "Bin centre y (m).", (-0.6, 0.6),
                  former="bin_y"),
    _spec("object_yaw_jitter_rad", "double", _LAYOUT.object_yaw_jitter, "Half-width (rad) "
                  "of the seeded random yaw of the object in the holder.", (0.0, 3.14),
                  former="object_yaw_jitter"),
)  # fmt: skip


def settings_from_parameters(values: Mapping[str, Any]) -> NodeSettings:
    """Build the node's settings from parameter values (missing names take their defaults).

    Unknown names, wrong types (``60`` for a double) and values out of range are refused with a
    ``SimRobotError`` naming the parameter, as rclpy would refuse them at declaration.
    """
    v = check_parameters(PARAMETERS, values, SimRobotError)
    layout = SceneLayout(
        holder_position=(v["holder_x_m"], v["holder_y_m"]),
        bin_position=(v["bin_x_m"], v["bin_y_m"]),
        object_yaw_jitter=v["object_yaw_jitter_rad"],
    )
    sim = SimConfig(
        seed=v["seed"],
        gui=v["gui"],
        control_hz=v["control_rate_hz"],
        command_timeout=v["command_timeout_s"],
        max_linear_speed=v["max_linear"],
        max_angular_speed=v["max_angular"],
        max_gripper_speed=v["max_gripper"],
        dls_damping=v["dls_damping_m"],
        tilt_threshold=v["tilt_threshold_rad"],
        time_limit=v["time_limit_s"],
        layout=layout,
        camera=CameraConfig(width=v["camera_width"], height=v["camera_height"]),
    )
    session = SimSessionConfig(refuse_factor=v["refuse_factor"], camera_rate=v["camera_rate_hz"])
    return NodeSettings(sim, session, v["real_time_factor"], v["publish_clock"])
