"""Record a trial as an H.264 MP4 (plays in browsers and common players).

Frames come from PyBullet's tiny renderer, so videos look the same headless or not,
in its default light, with shadows in the overview. The renderer draws cloth in one
flat colour, so for each video frame the towel wears a two-blue checker
(`Towel.show_weave`) that shows its folds and drape, and takes it off again before
anything else renders (the head camera sees the plain towel). Views:
`overview` frames the table and both arms from the front right; `grippers` shows
each gripper close up, seen across its fingers (along the gripper's y axis, so
both fingers and what is between them are visible); `both` (the default) puts the
two close-ups in a column beside the overview. Encoding uses the ffmpeg binary that
the imageio-ffmpeg wheel ships (libx264, yuv420p, fast start).
"""
from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pybullet as p

from app.spatial import quat_to_matrix

VIEWS = ("overview", "grippers", "both")
OVERVIEW_EYE, OVERVIEW_TARGET = (1.20, 0.62, 1.42), (0.38, 0.0, 0.86)
# No light direction or coefficients, and the shadow flag set back off after each frame:
# PyBullet's tiny renderer keeps the last ones it was given for every later image of the
# client, the head camera's too (measured), so a video would change what perception sees.
CLOSE_UP_DISTANCE_M = 0.34     # camera to the fingers
CLOSE_UP_DEPTH_M = 0.15        # the point looked at: this far from the flange along the tool axis


class VideoRecorder:
    """Grabs a frame every 1/fps of simulated time (once per control period at most)."""

    def __init__(self, scene, path: str, fps: int = 15, view: str = "both"):
        if view not in VIEWS:
            raise ValueError(f"video view '{view}': use one of {', '.join(VIEWS)}")
        self.scene, self.fps, self.view = scene, fps, view
        scene.watch()
        # Sizes are multiples of 16 (H.264 macroblocks): no resampling by the encoder.
        self.overview_size = (560, 480) if view == "both" else (640, 480)
        self.close_up_size = (240, 240)
        self.size = {"overview": self.overview_size, "grippers": (2 * 240, 240),
                     "both": (560 + 240, 480)}[view]
        self._writer = imageio_ffmpeg.write_frames(
            path, self.size, fps=fps, codec="libx264", pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
            macro_block_size=16, ffmpeg_log_level="error", output_params=["-movflags", "+faststart"])
        self._writer.send(None)  # start ffmpeg
        w, h = self.overview_size
        self._overview = (p.computeViewMatrix(OVERVIEW_EYE, OVERVIEW_TARGET, (0, 0, 1)),
                          p.computeProjectionMatrixFOV(42, w / h, 0.05, 5.0))
        self._close_projection = p.computeProjectionMatrixFOV(40, 1.0, 0.02, 2.0)
        self._next = 0.0
        self.frames = 0

    def _render(self, size, view, projection, shadow: int = 1) -> np.ndarray:
        w, h = size
        rgba = p.getCameraImage(w, h, view, projection, renderer=p.ER_TINY_RENDERER, shadow=shadow,
                                physicsClientId=self.scene.world.cid)[2]
        return np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]

    def _close_up(self, side: str) -> np.ndarray:
        flange = self.scene.arms[side].flange_pose()
        axes = quat_to_matrix(flange.orientation)
        target = np.asarray(flange.position) + CLOSE_UP_DEPTH_M * axes[:, 2]
        # Across the fingers, from the side facing the overview camera, a little from above.
        across = axes[:, 1] if np.dot(axes[:, 1], np.subtract(OVERVIEW_EYE, target)) > 0 else -axes[:, 1]
        eye = target + CLOSE_UP_DISTANCE_M * across + np.array([0.0, 0.0, 0.08])
        view = p.computeViewMatrix(eye.tolist(), target.tolist(), (-axes[:, 2]).tolist())
        # No shadows up close: they would double the render time (measured: 96 vs 49 ms a view).
        return self._render(self.close_up_size, view, self._close_projection, shadow=0)

    def sample(self) -> None:
        world = self.scene.world
        if world.sim_time + 1e-9 < self._next:
            return
        self._next += 1.0 / self.fps
        self.scene.prepare_render()
        towel = self.scene.towel
        if towel is not None:
            towel.show_weave(True)   # for this frame only: the head camera sees the plain towel
        parts = []
        if self.view in ("overview", "both"):
            parts.append(self._render(self.overview_size, *self._overview))
        if self.view in ("grippers", "both"):
            close = [self._close_up(side) for side in ("left", "right") if side in self.scene.arms]
            parts.append(np.vstack(close) if self.view == "both" else np.hstack(close))
        if towel is not None:
            towel.show_weave(False)
        # Shadows off again for whoever renders next (a one-pixel image is enough to set it).
        p.getCameraImage(1, 1, renderer=p.ER_TINY_RENDERER, shadow=0, physicsClientId=self.scene.world.cid)
        frame = np.hstack(parts) if len(parts) > 1 else parts[0]
        self._writer.send(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        self._writer.close()
