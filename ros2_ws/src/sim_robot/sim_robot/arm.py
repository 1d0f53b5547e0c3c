"""The Panda driven by an end-effector twist and a gripper opening velocity.

At every control tick the held twist (base frame) is resolved to joint velocities by damped least
squares on PyBullet's Jacobian of the tool centre point at the measured configuration. At every
physics step the joint references are integrated from those velocities and tracked by the joint
motors (position plus velocity target, bounded force), so a zero twist holds the pose and the arm
pushes what it meets with bounded effort. At each tick the references are pulled back to within
``_MAX_LAG`` of the measured joints so a blocked arm does not wind up.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pybullet as p

from sim_robot.config import SimConfig
from sim_robot.differential_ik import JointLimits, resolve_twist
from sim_robot.errors import SimRobotError
from sim_robot.scene import ARM_JOINTS, EE_LINK, FINGER_JOINTS

__all__ = ["MAX_OPENING", "PandaArm"]

FloatArray = npt.NDArray[np.float64]

MAX_OPENING = 0.08  # m between the fingers, two prismatic joints of 0.04 m each
_MAX_LAG = 0.05  # rad (arm) between reference and measured joint position
_MAX_GRIPPER_LAG = 0.01  # m of opening: how far the fingers may be squeezed past the contact
_POSITION_GAIN = 0.2  # fraction of the reference error corrected per physics step
_ALL_JOINTS = (*ARM_JOINTS, *FINGER_JOINTS)
_ZEROS = [0.0] * len(_ALL_JOINTS)
_POSITION_GAINS = [_POSITION_GAIN] * len(_ALL_JOINTS)
_VELOCITY_GAINS = [1.0] * len(_ALL_JOINTS)


class PandaArm:
    """Resolved-rate twist control of the Panda body ``robot`` in client ``client``."""

    def __init__(self, client: int, robot: int, config: SimConfig) -> None:
        self._client = client
        self._robot = robot
        self._config = config
        lower, upper, velocity, force = [], [], [], []
        for joint in ARM_JOINTS:
            info = p.getJointInfo(robot, joint, physicsClientId=client)
            lower.append(info[8])
            upper.append(info[9])
            force.append(info[10] * config.arm_force_scale)
            velocity.append(info[11] * config.joint_speed_scale)
        self.limits = JointLimits(np.array(lower), np.array(upper), np.array(velocity))
        self._forces = [*force, config.gripper_force, config.gripper_force]
        self._dt = 1.0 / config.physics_hz
        self._twist = np.zeros(6)
        self._qdot = np.zeros(len(ARM_JOINTS))
        self._gripper_velocity = 0.0
        positions, _ = self.joint_states()
        self._q_ref = positions[: len(ARM_JOINTS)].copy()
        self._opening_ref = float(positions[7] + positions[8])

    def joint_states(self) -> tuple[FloatArray, FloatArray]:
        """Positions and velocities (9,) of the 7 arm joints and the 2 finger joints."""
        states = p.getJointStates(self._robot, _ALL_JOINTS, physicsClientId=self._client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def gripper_opening(self, positions: FloatArray | None = None) -> float:
        """Distance (m) between the fingers, in [0, MAX_OPENING]."""
        if positions is None:
            positions, _ = self.joint_states()
        return float(min(MAX_OPENING, max(0.0, positions[7] + positions[8])))

    def ee_state(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Tool centre point position (3,) m, quaternion (4,) x, y, z, w, twist (6,) m/s, rad/s."""
        link = p.getLinkState(
            self._robot,
            EE_LINK,
            computeLinkVelocity=1,
            computeForwardKinematics=1,
            physicsClientId=self._client,
        )
        twist = np.concatenate([link[6], link[7]])
        return np.array(link[4]), np.array(link[5]), twist

    def set_command(self, twist: FloatArray, gripper_velocity: float) -> None:
        """Hold ``twist`` (6,) and ``gripper_velocity``; the next ``resolve`` makes them qdot."""
        self._twist = np.array(twist, dtype=float)
        self._gripper_velocity = float(gripper_velocity)

    def stop(self) -> None:
        """Zero joint and gripper velocities; the references stay where they are."""
        self._twist = np.zeros(6)
        self._qdot = np.zeros(len(ARM_JOINTS))
        self._gripper_velocity = 0.0

    def resolve(self) -> None:
        """Start of a control tick: bound the reference lag, resolve the held twist at the
        measured configuration."""
        positions, _ = self.joint_states()
        q = positions[: len(ARM_JOINTS)]
        self._q_ref = np.minimum(np.maximum(self._q_ref, q - _MAX_LAG), q + _MAX_LAG)
        opening = float(positions[7] + positions[8])
        self._opening_ref = min(
            max(self._opening_ref, opening - _MAX_GRIPPER_LAG), opening + _MAX_GRIPPER_LAG
        )
        if not self._twist.any():
            self._qdot = np.zeros(len(ARM_JOINTS))
            return
        linear, angular = p.calculateJacobian(
            self._robot, EE_LINK, (0.0, 0.0, 0.0), positions.tolist(), _ZEROS, _ZEROS,
            physicsClientId=self._client,
        )  # fmt: skip
        jacobian = np.vstack([np.asarray(linear), np.asarray(angular)])[:, : len(ARM_JOINTS)]
        try:
            self._qdot = resolve_twist(
                jacobian,
                self._twist,
                q,
                self.limits,
                self._config.control_period,
                self._config.dls_damping,
                self._config.joint_limit_margin,
            )
        except SimRobotError:
            self.stop()
            raise

    def apply(self) -> None:
        """Send the references to the motors for one physics step, then advance them.

        The motor compares the reference with the joint at the start of the step, so the
        reference sent is the one for that instant; sending the advanced one would add the
        position gain's share of a step to the commanded speed.
        """
        finger = self._opening_ref / 2.0
        finger_speed = self._gripper_velocity / 2.0
        p.setJointMotorControlArray(
            self._robot,
            _ALL_JOINTS,
            p.POSITION_CONTROL,
            targetPositions=[*self._q_ref.tolist(), finger, finger],
            targetVelocities=[*self._qdot.tolist(), finger_speed, finger_speed],
            forces=self._forces,
            positionGains=_POSITION_GAINS,
            velocityGains=_VELOCITY_GAINS,
            physicsClientId=self._client,
        )
        limits = self.limits
        self._q_ref = np.minimum(
            np.maximum(self._q_ref + self._qdot * self._dt, limits.lower), limits.upper
        )
        self._opening_ref = min(
            max(self._opening_ref + self._gripper_velocity * self._dt, 0.0), MAX_OPENING
        )
