"""Pose errors and the proportional twist towards a goal pose (base frame, quaternions x, y, z, w).

The orientation error is the quaternion logarithm of the rotation still to go,

    e_R = 2 log(q_goal * q^-1)  (a rotation vector, rad, base frame),

so omega = K_R e_R turns the tool about the shortest axis; the position error is e_p = p_goal - p
and v = K_p e_p. Both are then clamped in norm to their speed limits, keeping the direction.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from robot_policy.errors import PolicyError

__all__ = ["as_unit_quaternion", "clamp_norm", "orientation_error", "proportional_twist"]

FloatArray = npt.NDArray[np.float64]


def as_unit_quaternion(name: str, quaternion: npt.ArrayLike) -> FloatArray:
    """``quaternion`` (x, y, z, w) normalised, or ``PolicyError`` naming ``name``."""
    try:
        q = np.asarray(quaternion, dtype=float)
    except (TypeError, ValueError) as err:
        raise PolicyError(f"{name} must be a quaternion (x, y, z, w), got {quaternion!r}") from err
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise PolicyError(f"{name} must be a finite quaternion (x, y, z, w), got {quaternion!r}")
    norm = float(np.linalg.norm(q))
    if norm < 1e-6:
        raise PolicyError(f"{name} must be a unit quaternion, got norm {norm:.3g}: {quaternion!r}")
    return q / norm


def clamp_norm(vector: npt.ArrayLike, limit: float) -> FloatArray:
    """``vector`` scaled down, direction kept, so that its Euclidean norm is at most ``limit``."""
    v = np.asarray(vector, dtype=float)
    norm = float(np.linalg.norm(v))
    return v * (limit / norm) if norm > limit else v


def orientation_error(current_xyzw: npt.ArrayLike, goal_xyzw: npt.ArrayLike) -> FloatArray:
    """e_R = 2 log(q_goal q^-1): rotation vector (3,) rad in the base frame, norm <= pi."""
    error = Rotation.from_quat(goal_xyzw) * Rotation.from_quat(current_xyzw).inv()
    return error.as_rotvec()


def proportional_twist(
    position: npt.ArrayLike,
    orientation_xyzw: npt.ArrayLike,
    goal_position: npt.ArrayLike,
    goal_orientation_xyzw: npt.ArrayLike,
    k_position: float,
    k_orientation: float,
    max_linear: float,
    max_angular: float,
) -> FloatArray:
    """Twist (6,) [v (m/s); omega (rad/s)] = [K_p e_p; K_R e_R], each clamped to its limit."""
    e_p = np.asarray(goal_position, dtype=float) - np.asarray(position, dtype=float)
    e_R = orientation_error(orientation_xyzw, goal_orientation_xyzw)
    v = clamp_norm(k_position * e_p, max_linear)
    omega = clamp_norm(k_orientation * e_R, max_angular)
    return np.concatenate([v, omega])
