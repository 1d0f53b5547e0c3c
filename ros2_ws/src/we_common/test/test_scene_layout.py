"""The scene layout's derived points follow from its primary values."""

from __future__ import annotations

from we_common import scene_layout as layout


def test_the_grasp_point_is_grasp_depth_below_the_objects_top_on_its_axis():
    x, y, z = layout.PICK_POSITION
    assert (x, y) == layout.HOLDER_POSITION
    assert z == layout.HOLDER_FLOOR + layout.OBJECT_SIZE[2] - layout.GRASP_DEPTH
    assert z == 0.16  # the planner's goal of every earlier run, exactly


def test_the_release_point_is_release_height_above_the_bins_centre():
    assert (*layout.BIN_POSITION, layout.RELEASE_HEIGHT) == layout.PLACE_POSITION


def test_the_grasp_orientation_is_a_unit_quaternion_pointing_the_gripper_down():
    x, y, z, w = layout.GRIPPER_DOWN_XYZW
    assert x * x + y * y + z * z + w * w == 1.0
    # tool z in the base frame: the third column of the rotation matrix
    assert (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)) == (0.0, 0.0, -1.0)
