"""Is the towel in a gripper's fingers? The head camera's answer, as a robot would check.

A pinch that closed on nothing lifts nothing: raised off the table, empty fingers have
no cloth at them, while a held towel hangs from them. So the check counts the towel's
pixels (the detection's blue mask), deprojected with their depth, that lie within
`radius_m` of the tool centre seen from above, at least `min_height_m` above the table
and no more than `below_tcp_m` below the tool centre (cloth hanging from the fingers,
not a heap the fingers stand over); `min_pixels` of them mean "held". The BHG-6 senses
only its chamber pressures (paper §III-A-c), which read the same whether the pads met or
closed on a layer, so the robot's check is visual. Noisy depth (11 mm) scatters a flat
towel's pixels by about that much: `min_height_m` stays several noise widths above it.
No towel there is a miss only where the camera sees the space under the fingers
(`seen`); where the robot's own arm hides it, the check cannot tell.

What it cannot see it cannot check: measured on the engine build, at the top of fold
1's carry (tool centres 7 cm above the table) a holding gripper had 111-155 such pixels
and an empty one 0; lifted 13-15 cm with the towel, 266-278, or 0 where the left arm
hides it (`folds=1` seed 1: a held towel, which a check blind to `seen` let go). At the
top of fold 2's carry the right arm hides the whole towel from the head camera (no towel
pixel within 20 cm of the tool centre, holding or not), and just after the pinch a
crumpled stack under empty fingers stands as high as a held layer (seeds 0 and 7).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.profiling import timed
from app.sim.camera import RGBDFrame, deproject
from app.perception.towel_detection import towel_mask


@dataclass(frozen=True)
class GripView:
    pixels: int        # towel pixels near the tool centre and in the hanging band
    held: bool         # enough of them: towel hangs at the fingers
    seen: bool         # the camera sees the space under the fingers (not hidden by the robot)


@timed("perception")
def towel_at_grip(frame: RGBDFrame, tcp_world, table_top_z: float, radius_m: float = 0.05,
                  min_height_m: float = 0.04, below_tcp_m: float = 0.05, min_pixels: int = 20) -> GripView:
    """What the frame shows at a gripper whose tool centre is at `tcp_world`."""
    tcp = np.asarray(tcp_world, dtype=float)
    mask = towel_mask(frame)
    count = 0
    pixels = np.column_stack(np.nonzero(mask)[::-1]).astype(float)
    if len(pixels):
        points = deproject(frame, pixels)
        near = np.linalg.norm(points[:, :2] - tcp[:2], axis=1) < radius_m
        floor = max(table_top_z + min_height_m, tcp[2] - below_tcp_m)
        count = int(np.count_nonzero(near & (points[:, 2] >= floor)))
    return GripView(count, count >= min_pixels, _space_below_seen(frame, mask, tcp, table_top_z))


def _space_below_seen(frame: RGBDFrame, mask: np.ndarray, tcp: np.ndarray, table_top_z: float,
                      step_m: float = 0.02, window_px: int = 2, in_front_m: float = 0.02) -> bool:
    """Whether most points on the vertical from the tool centre down to the table are in
    view: at each, the median depth of a small window reaches the point (nothing more
    than `in_front_m` in front of it), or towel fills the window (cloth hanging there).
    Fingers held up with nothing in them show the table behind those points; an arm
    between them and the camera hides them, and then an empty view proves nothing."""
    heights = np.arange(tcp[2] - step_m / 2, table_top_z, -step_m)
    if not len(heights):
        return True
    camera_from_world = np.linalg.inv(frame.world_from_camera)
    h, w = frame.depth_m.shape
    visible = 0
    for z in heights:
        cam = camera_from_world @ np.array([tcp[0], tcp[1], z, 1.0])
        u, v, depth = *((frame.intrinsics @ cam[:3])[:2] / cam[2] - 0.5), cam[2]
        ui, vi = int(round(u)), int(round(v))
        if not (0 <= ui < w and 0 <= vi < h) or depth <= 0:
            continue
        rows = slice(max(vi - window_px, 0), vi + window_px + 1)
        cols = slice(max(ui - window_px, 0), ui + window_px + 1)
        if np.mean(mask[rows, cols] > 0) >= 0.5 or np.median(frame.depth_m[rows, cols]) >= depth - in_front_m:
            visible += 1
    return visible >= len(heights) / 2
