"""``PandaSim``: one simulated pick-and-place episode in its own PyBullet client.

Usage::

    with PandaSim(SimConfig(seed=3)) as sim:
        obs = sim.reset()
        while not sim.status.done:
            sim.command(twist, gripper_velocity)  # base frame, m/s, rad/s, m/s
            obs = sim.step()                      # one control tick, command held

Each instance owns a ``p.connect(p.DIRECT)`` client (``p.GUI`` when ``config.gui``) and passes
its id to every call, so several live side by side in one process or in worker processes. The
same seed and the same commands give the same trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pybullet as p
from we_common.checks import instance_of, int_at_least
from we_common.geometry import clamp_norm

from sim_robot.arm import PandaArm
from sim_robot.camera import render_rgb
from sim_robot.config import SimConfig
from sim_robot.differential_ik import JointLimits
from sim_robot.errors import SimRobotError
from sim_robot.monitor import ObjectState, TaskMonitor, TaskStatus
from sim_robot.observation import Observation
from sim_robot.scene import FINGER_LINKS, JOINT_NAMES, SceneHandles, build_scene, randomise

__all__ = ["AppliedCommand", "PandaSim"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class AppliedCommand:
    """The command as held by the arm after clamping to the limits; ``clamped`` if it changed."""

    twist: FloatArray
    gripper_velocity: float
    clamped: bool


class PandaSim:
    """The Panda, its scene and task monitor, advanced one control tick at a time."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self._config = instance_of("config", config, SimConfig, SimRobotError, SimConfig)
        self._client = p.connect(p.GUI if self._config.gui else p.DIRECT)
        if self._client < 0:
            raise SimRobotError("could not connect to a PyBullet physics server")
        self._monitor = TaskMonitor(
            self._config.layout, self._config.tilt_threshold, self._config.time_limit
        )
        self._ticks = 0
        self._last_command_tick = 0
        self._has_command = False
        self._scene = build_scene(self._client, self._config)
        self._nominal_state = p.saveState(physicsClientId=self._client)
        self.reset(self._config.seed)

    # -- lifecycle -------------------------------------------------------------------------------

    @property
    def config(self) -> SimConfig:
        """The configuration the simulator was built with."""
        return self._config

    @property
    def client(self) -> int:
        """This instance's PyBullet physics client id."""
        return self._client

    @property
    def handles(self) -> SceneHandles:
        """Body ids of the scene's parts."""
        return self._scene

    @property
    def joint_limits(self) -> JointLimits:
        """URDF position limits and (scaled) speed limits of the 7 arm joints, as enforced."""
        return self._arm.limits

    def reset(self, seed: int | None = None) -> Observation:
        """Start a new episode (``seed`` defaults to the configured one): the saved nominal scene
        restored, then the seed's object yaw and arm jitter applied; a few ticks let it settle."""
        self._require_open()
        seed = self._config.seed if seed is None else seed
        self._seed = int_at_least("seed", seed, 0, SimRobotError)
        # Every episode starts from the same saved nominal state, so an episode's trajectory
        # depends on its seed and commands only, not on the episodes run before it.
        p.restoreState(self._nominal_state, physicsClientId=self._client)
        randomise(self._scene, self._config, np.random.default_rng(self._seed))
        self._arm = PandaArm(self._client, self._scene.robot, self._config)
        self._monitor.reset()
        self._ticks = 0
        self._last_command_tick = 0
        self._has_command = False
        # Let the object settle in the holder before the clock starts.
        for _ in range(self._config.steps_per_tick * 6):
            self._arm.resolve()
            self._arm.apply()
            p.stepSimulation(physicsClientId=self._client)
        self._update_monitor()
        return self.observe()

    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if self._client >= 0:
            p.disconnect(physicsClientId=self._client)
            self._client = -1

    def __enter__(self) -> PandaSim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            if self._client >= 0 and p.isConnected(physicsClientId=self._client):
                p.disconnect(physicsClientId=self._client)
        except Exception:
            pass

    def _require_open(self) -> None:
        if self._client < 0:
            raise SimRobotError("PandaSim is closed")

    # -- commands --------------------------------------------------------------------------------

    @property
    def sim_time(self) -> float:
        """Simulated time (s) since the reset."""
        return self._ticks * self._config.control_period

    @property
    def seed(self) -> int:
        """Seed of the current episode."""
        return self._seed

    def command(self, twist: npt.ArrayLike, gripper_velocity: float) -> AppliedCommand:
        """Hold the end-effector ``twist`` (6,) and gripper opening velocity until replaced.

        Linear (m/s) then angular (rad/s) velocity in ``panda_link0``; ``gripper_velocity`` m/s,
        positive opens. Norms beyond the configured limits are scaled down to them (direction
        kept). A non-finite or misshapen command raises ``SimRobotError`` and stops the arm.
        After ``command_timeout`` s of simulated time without a call, the arm stops.
        """
        self._require_open()
        try:
            xi = np.array(twist, dtype=float).reshape(-1)
            g = float(gripper_velocity)
        except (TypeError, ValueError) as err:
            self._arm.stop()
            raise SimRobotError(
                f"command must be numbers, got {twist!r}, {gripper_velocity!r}"
            ) from err
        if xi.shape != (6,) or not (np.all(np.isfinite(xi)) and np.isfinite(g)):
            self._arm.stop()
            raise SimRobotError(
                f"command must be a finite twist (6,) and gripper velocity, got {xi!r}, {g!r}"
            )
        config = self._config
        linear = clamp_norm(xi[:3], config.max_linear_speed)
        angular = clamp_norm(xi[3:], config.max_angular_speed)
        g_held = float(np.clip(g, -config.max_gripper_speed, config.max_gripper_speed))
        held = np.concatenate([linear, angular])
        self._arm.set_command(held, g_held)
        self._last_command_tick = self._ticks
        self._has_command = True
        clamped = bool(not np.array_equal(held, xi) or g_held != g)
        return AppliedCommand(held, g_held, clamped)

    def stop(self) -> None:
        """Zero command now (as a timeout would)."""
        self._arm.stop()
        self._has_command = False

    def step(self) -> Observation:
        """Advance one control tick (``physics_hz / control_hz`` physics steps) and observe."""
        self._require_open()
        config = self._config
        if self._has_command:
            idle = (self._ticks - self._last_command_tick) * config.control_period
            if idle >= config.command_timeout - 1e-9:
                self.stop()
        # Resolved-rate control: the held twist is re-resolved at every tick's configuration.
        self._arm.resolve()
        for _ in range(config.steps_per_tick):
            self._arm.apply()
            p.stepSimulation(physicsClientId=self._client)
        self._ticks += 1
        self._update_monitor()
        return self.observe()

    # -- observation -----------------------------------------------------------------------------

    def observe(self) -> Observation:
        """The current observation (no time passes)."""
        self._require_open()
        positions, velocities = self._arm.joint_states()
        ee_position, ee_orientation, ee_twist = self._arm.ee_state()
        obj_pos, obj_orn = p.getBasePositionAndOrientation(
            self._scene.object, physicsClientId=self._client
        )
        bin_pos, bin_orn = p.getBasePositionAndOrientation(
            self._scene.bin, physicsClientId=self._client
        )
        return Observation(
            sim_time=self.sim_time,
            ee_position=ee_position,
            ee_orientation=ee_orientation,
            ee_twist=ee_twist,
            gripper_opening=self._arm.gripper_opening(positions),
            joint_names=JOINT_NAMES,
            joint_positions=positions,
            joint_velocities=velocities,
            object_position=np.array(obj_pos),
            object_orientation=np.array(obj_orn),
            bin_position=np.array(bin_pos),
            bin_orientation=np.array(bin_orn),
        )

    def render_camera(self) -> npt.NDArray[np.uint8]:
        """RGB image (height, width, 3) uint8 from the configured camera (headless)."""
        self._require_open()
        return render_rgb(self._client, self._config.camera)

    @property
    def status(self) -> TaskStatus:
        """The task monitor's verdict after the latest tick."""
        return self._monitor.status

    def _update_monitor(self) -> TaskStatus:
        client, scene = self._client, self._scene
        pos, orn = p.getBasePositionAndOrientation(scene.object, physicsClientId=client)
        velocity, _ = p.getBaseVelocity(scene.object, physicsClientId=client)
        contacts = p.getContactPoints(scene.robot, scene.object, physicsClientId=client)
        links = {c[3] for c in contacts}
        state = ObjectState(
            position=np.array(pos),
            orientation=np.array(orn),
            speed=float(np.linalg.norm(velocity)),
            left_finger_contact=FINGER_LINKS[0] in links,
            right_finger_contact=FINGER_LINKS[1] in links,
            robot_contact=bool(links),
            gripper_opening=self._arm.gripper_opening(),
        )
        return self._monitor.update(self.sim_time, state)
