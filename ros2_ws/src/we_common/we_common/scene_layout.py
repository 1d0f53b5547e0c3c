"""The pick-and-place scene's layout, defined once (base frame ``panda_link0``, metres).

sim_robot builds its scene from these values (``sim_robot.config.SceneLayout``'s defaults), the
planner takes its nominal goals from them (``robot_policy.config.PlannerConfig``'s defaults) and
the simulated operator knows the scene by them (``sim_operator``): what every party believes about
where things stand comes from here. The table top is the plane z = 0.

The object is an upright box ``OBJECT_SIZE`` standing on the floor of a holder ``HOLDER_FLOOR``
thick at ``HOLDER_POSITION``; it is grasped ``GRASP_DEPTH`` below its top and released
``RELEASE_HEIGHT`` above the centre of the bin at ``BIN_POSITION``.
"""

from __future__ import annotations

__all__ = [
    "BIN_POSITION",
    "GRASP_DEPTH",
    "GRIPPER_DOWN_XYZW",
    "HOLDER_FLOOR",
    "HOLDER_POSITION",
    "OBJECT_SIZE",
    "PICK_POSITION",
    "PLACE_POSITION",
    "RELEASE_HEIGHT",
]

HOLDER_POSITION: tuple[float, float] = (0.55, -0.15)
"""Centre (x, y) of the holder the object stands in (m)."""
HOLDER_FLOOR = 0.01
"""Thickness (m) of the holder's floor: the object's bottom above the table."""
OBJECT_SIZE: tuple[float, float, float] = (0.02, 0.02, 0.18)
"""The upright object's x, y, z extents (m)."""
GRASP_DEPTH = 0.03
"""Depth (m) of the grasp point below the object's top."""
BIN_POSITION: tuple[float, float] = (0.45, 0.30)
"""Centre (x, y) of the bin on the table (m); its base is at z = 0."""
RELEASE_HEIGHT = 0.30
"""Height (m) above the table of the release point over the bin's centre."""

GRIPPER_DOWN_XYZW: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
"""The grasp orientation: tool z along -z of the base (pi about x), quaternion (x, y, z, w)."""

PICK_POSITION: tuple[float, float, float] = (
    HOLDER_POSITION[0],
    HOLDER_POSITION[1],
    HOLDER_FLOOR + OBJECT_SIZE[2] - GRASP_DEPTH,
)
"""The exact grasp point (m): on the object's axis, ``GRASP_DEPTH`` below its top."""
PLACE_POSITION: tuple[float, float, float] = (BIN_POSITION[0], BIN_POSITION[1], RELEASE_HEIGHT)
"""The exact release point (m): ``RELEASE_HEIGHT`` above the bin's centre."""
