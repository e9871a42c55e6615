"""A synthetic RGB-D camera (the paper's head-mounted Azure Kinect).

Images come from PyBullet's tiny renderer, which is deterministic and needs no
display. The camera frame follows the OpenCV convention (x right, y down, z along
the optical axis), so `intrinsics` is the usual pinhole K and a pixel (u, v) with
metric depth z deprojects to z * K^-1 [u, v, 1].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.profiling import timed


@dataclass(frozen=True)
class CameraConfig:
    position: tuple[float, float, float] = (-0.10, 0.0, 1.45)
    target: tuple[float, float, float] = (0.45, 0.0, 0.75)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    width: int = 320
    height: int = 240
    vertical_fov_deg: float = 60.0
    near_m: float = 0.1
    far_m: float = 3.0
    # Standard deviation of additive Gaussian depth noise; 0 = ideal depth.
    depth_noise_std_m: float = 0.0


@dataclass(frozen=True)
class RGBDFrame:
    rgb: np.ndarray            # (H, W, 3) uint8
    depth_m: np.ndarray        # (H, W) float32, metric distance along the optical axis
    segmentation: np.ndarray   # (H, W) int32, PyBullet body unique id (-1 = background)
    intrinsics: np.ndarray     # (3, 3) pinhole K
    world_from_camera: np.ndarray  # (4, 4) pose of the OpenCV camera frame in the world


class RGBDCamera:
    def __init__(self, cid: int, config: CameraConfig = CameraConfig(), rng: np.random.Generator | None = None,
                 watch_rng: np.random.Generator | None = None):
        self.cid = cid
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng(0)
        # Frames that watch a motion (is the towel in the fingers?) draw their noise from a
        # stream of their own: adding or removing a check never changes what the others see.
        self.watch_rng = watch_rng if watch_rng is not None else np.random.default_rng(1)
        c = config
        self._view = p.computeViewMatrix(c.position, c.target, c.up)
        self._projection = p.computeProjectionMatrixFOV(c.vertical_fov_deg, c.width / c.height, c.near_m, c.far_m)
        fy = (c.height / 2.0) / math.tan(math.radians(c.vertical_fov_deg) / 2.0)
        self.intrinsics = np.array([[fy, 0.0, c.width / 2.0], [0.0, fy, c.height / 2.0], [0.0, 0.0, 1.0]])
        self.world_from_camera = self._camera_pose()
        self.before_capture: list = []  # callables that place visual-only bodies (bellows)

    def _camera_pose(self) -> np.ndarray:
        # The view matrix is column-major world->OpenGL-camera (looking down -z, y up);
        # flipping y and z gives the OpenCV frame.
        gl_from_world = np.array(self._view).reshape(4, 4, order="F")
        cv_from_gl = np.diag([1.0, -1.0, -1.0, 1.0])
        return np.linalg.inv(cv_from_gl @ gl_from_world)

    @timed("perception")
    def capture(self, watching: bool = False) -> RGBDFrame:
        c = self.config
        for hook in self.before_capture:
            hook()
        _, _, rgba, depth_buffer, seg = p.getCameraImage(
            c.width, c.height, self._view, self._projection,
            renderer=p.ER_TINY_RENDERER, physicsClientId=self.cid)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(c.height, c.width, 4)[:, :, :3]
        d = np.asarray(depth_buffer, dtype=np.float64).reshape(c.height, c.width)
        depth = c.far_m * c.near_m / (c.far_m - (c.far_m - c.near_m) * d)
        if c.depth_noise_std_m > 0:
            rng = self.watch_rng if watching else self.rng
            depth = depth + rng.normal(0.0, c.depth_noise_std_m, depth.shape)
        seg = np.asarray(seg, dtype=np.int32).reshape(c.height, c.width)
        return RGBDFrame(rgb, depth.astype(np.float32), seg, self.intrinsics.copy(), self.world_from_camera.copy())


def deproject(frame: RGBDFrame, pixels: np.ndarray | None = None) -> np.ndarray:
    """World-frame points of `pixels` ((N, 2) array of (u, v)); all pixels if None,
    returned as (H*W, 3) in row-major pixel order."""
    h, w = frame.depth_m.shape
    if pixels is None:
        v, u = np.mgrid[0:h, 0:w]
        u, v = u.ravel(), v.ravel()
    else:
        pixels = np.asarray(pixels)
        u, v = pixels[:, 0], pixels[:, 1]
    ui = np.clip(np.round(u).astype(int), 0, w - 1)
    vi = np.clip(np.round(v).astype(int), 0, h - 1)
    z = frame.depth_m[vi, ui].astype(np.float64)
    k = frame.intrinsics
    # Pixel centres sit at half-integer image coordinates.
    x = (u + 0.5 - k[0, 2]) / k[0, 0] * z
    y = (v + 0.5 - k[1, 2]) / k[1, 1] * z
    cam = np.stack([x, y, z, np.ones_like(z)], axis=1)
    return (frame.world_from_camera @ cam.T).T[:, :3]
