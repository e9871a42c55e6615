"""Record a trial as an MP4 seen from a fixed camera beside the table."""
from __future__ import annotations

import cv2
import numpy as np
import pybullet as p


class VideoRecorder:
    """Grabs a frame every 1/fps of simulated time (once per control period at most)
    with the tiny renderer, so videos look the same headless or not."""

    def __init__(self, scene, path: str, fps: int = 15, size=(480, 360),
                 eye=(1.05, 0.75, 1.35), target=(0.40, 0.0, 0.85)):
        self.scene, self.fps, self.size = scene, fps, size
        scene.watch()
        self.writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
        if not self.writer.isOpened():
            raise OSError(f"cannot write a video to {path}")
        self._view = p.computeViewMatrix(eye, target, (0, 0, 1))
        self._projection = p.computeProjectionMatrixFOV(50, size[0] / size[1], 0.05, 5.0)
        self._next = 0.0
        self.frames = 0

    def sample(self) -> None:
        world = self.scene.world
        if world.sim_time + 1e-9 < self._next:
            return
        self._next += 1.0 / self.fps
        self.scene.prepare_render()
        w, h = self.size
        rgba = p.getCameraImage(w, h, self._view, self._projection, renderer=p.ER_TINY_RENDERER,
                                physicsClientId=world.cid)[2]
        frame = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]
        self.writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self) -> None:
        self.writer.release()
