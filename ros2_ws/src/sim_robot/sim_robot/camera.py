"""Headless RGB image of the scene from the robot's camera (PyBullet's TinyRenderer, CPU only)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pybullet as p

from sim_robot.config import CameraConfig

__all__ = ["render_rgb"]


def render_rgb(client: int, camera: CameraConfig) -> npt.NDArray[np.uint8]:
    """An (height, width, 3) uint8 RGB image of client ``client`` seen from ``camera``."""
    view = p.computeViewMatrix(
        cameraEyePosition=camera.eye,
        cameraTargetPosition=camera.target,
        cameraUpVector=(0.0, 0.0, 1.0),
        physicsClientId=client,
    )
    projection = p.computeProjectionMatrixFOV(
        fov=camera.fov_deg,
        aspect=camera.width / camera.height,
        nearVal=camera.near,
        farVal=camera.far,
        physicsClientId=client,
    )
    _, _, rgba, _, _ = p.getCameraImage(
        camera.width,
        camera.height,
        viewMatrix=view,
        projectionMatrix=projection,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
        physicsClientId=client,
    )
    image = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)
    return np.ascontiguousarray(image[:, :, :3])
