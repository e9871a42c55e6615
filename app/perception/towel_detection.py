"""Towel grasp points from one RGB-D frame (paper §III-C), in five steps:

1. capture the frame;  2. HSV mask of the towel's blue ([100,100,50]-[130,255,255]);
3. region of interest: the largest blue blob;  4. Canny edges of the blob;
5. 2.5D: each edge pixel's ray is cut at the towel's height there, and the
minimum-area rectangle of those points is fitted in metric table coordinates, where
perspective no longer skews it (a rectangle fitted in the image is off by centimetres
for an oblique head camera). The height at an edge pixel is the median depth-derived
height of the blob's rim pixels within LOCAL_HEIGHT_PX of it, where that differs from
the whole blob's median height by more than its noise, else that median: a folded
towel's laid-over edge stands 2-3 cm above the rest, and one plane for all put it
1-3 cm too far out. The rectangle lies at the blob's median height. Its side midpoints
are the grasp points, moved `inset_m` into the towel, as the paper sets them "more
inside the towel".
Of the two pairs of opposite midpoints, the one spread widest across the robot (world
y) gives the left arm's point (larger y) and the right arm's.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from app.profiling import timed
from app.sim.camera import RGBDFrame, deproject

HSV_LOW = (100, 100, 50)
HSV_HIGH = (130, 255, 255)
LOCAL_HEIGHT_PX = 7   # ~3 cm at the towel: ~15 rim pixels, so 11 mm depth noise averages to ~4 mm


@dataclass
class TowelDetection:
    edge_midpoints_world: dict[str, np.ndarray]   # 'left' / 'right': on the towel edge
    grasp_points_world: dict[str, np.ndarray]     # moved inset_m into the towel
    rectangle: tuple                               # cv2.minAreaRect in table coordinates, mm
    midpoints_px: dict[str, np.ndarray]           # the edge midpoints in the image
    corners_world: np.ndarray                      # (4, 3) the rectangle's corners, in order, on the surface
    images: dict[str, np.ndarray] = field(default_factory=dict)

    def grasp(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """(grasp point on the surface, inward xy direction from its edge) for 'left' or 'right'."""
        point = self.grasp_points_world[side]
        return point, point[:2] - self.edge_midpoints_world[side][:2]


def towel_mask(frame: RGBDFrame) -> np.ndarray:
    """255 where a pixel has the towel's blue (HSV_LOW-HSV_HIGH), else 0."""
    bgr = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR)
    return cv2.inRange(cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV), HSV_LOW, HSV_HIGH)


GRASP_INSET_M = 0.04  # grasp points lie this far inside the towel from its edge midpoints


@timed("perception")
def detect_towel(frame: RGBDFrame, inset_m: float = GRASP_INSET_M, keep_images: bool = False) -> TowelDetection | None:
    """None when no towel is in view."""
    mask = cv2.morphologyEx(towel_mask(frame), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask)
    if count < 2:
        return None
    blob = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[blob, cv2.CC_STAT_AREA] < 50:
        return None
    roi = np.where(labels == blob, 255, 0).astype(np.uint8)
    edges = cv2.Canny(roi, 50, 150)
    edge_px = np.column_stack(np.nonzero(edges)[::-1]).astype(float)  # (u, v)
    heights = np.where(roi > 0, deproject(frame)[:, 2].reshape(roi.shape), np.nan)
    surface_z = float(np.nanmedian(heights))
    rim = np.where(cv2.erode(roi, np.ones((3, 3), np.uint8)) > 0, np.nan, heights)
    on_surface = _rays_to_heights(frame, edge_px, _local_heights(rim, edge_px, LOCAL_HEIGHT_PX, surface_z))
    rectangle = cv2.minAreaRect((on_surface[:, :2] * 1000).astype(np.float32))  # mm keeps cv2 precise
    corners = cv2.boxPoints(rectangle) / 1000
    world_mid = [np.array([*(corners[i] + corners[(i + 1) % 4]) / 2, surface_z]) for i in range(4)]
    pairs = [(0, 2), (1, 3)]
    spread = [abs(world_mid[a][1] - world_mid[b][1]) for a, b in pairs]
    a, b = pairs[int(np.argmax(spread))]
    left, right = (a, b) if world_mid[a][1] > world_mid[b][1] else (b, a)
    towel_centre = np.array([*np.array(rectangle[0]) / 1000, surface_z])
    edge = {"left": world_mid[left], "right": world_mid[right]}
    grasp = {}
    for side, point in edge.items():
        inward = towel_centre[:2] - point[:2]
        inward /= np.linalg.norm(inward)
        grasp[side] = np.array([point[0] + inward[0] * inset_m, point[1] + inward[1] * inset_m, point[2]])
    midpoints_px = {side: _project(frame, point) for side, point in edge.items()}
    corners_world = np.column_stack([corners, np.full(4, surface_z)])
    detection = TowelDetection(edge, grasp, rectangle, midpoints_px, corners_world)
    if keep_images:
        corners_px = np.array([_project(frame, np.array([*c, surface_z])) for c in corners])
        detection.images = _step_images(cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR), mask, roi, edges, corners_px,
                                        [midpoints_px["left"], midpoints_px["right"]], frame)
    return detection


def _local_heights(heights: np.ndarray, pixels: np.ndarray, radius: int, surface_z: float) -> np.ndarray:
    """Each (u, v) pixel's height: the median of `heights` (NaN where not measured) in the
    square of `radius` around it where that differs from `surface_z` by more than three of
    its standard errors (from the square's own spread), else `surface_z`. The rectangle
    hugs the extreme points, so noise left in every point's height would only widen it. The
    rim, not the blob inside it: a crease's top stands higher than its outermost point."""
    padded = np.pad(heights, radius, constant_values=np.nan)
    windows = np.lib.stride_tricks.sliding_window_view(padded, (2 * radius + 1,) * 2)
    u, v = pixels[:, 0].astype(int), pixels[:, 1].astype(int)
    near = windows[v, u].reshape(len(pixels), -1)
    median = np.nanmedian(near, axis=1)
    spread = 1.4826 * np.nanmedian(np.abs(near - median[:, None]), axis=1)   # a robust standard deviation
    standard_error = 1.25 * spread / np.sqrt(np.sum(np.isfinite(near), axis=1))
    return np.where(np.abs(median - surface_z) > 3 * standard_error, median, surface_z)


def _rays_to_heights(frame: RGBDFrame, pixels: np.ndarray, z: np.ndarray) -> np.ndarray:
    """World points where the pixels' viewing rays reach the heights z (one per pixel)."""
    k_inv = np.linalg.inv(frame.intrinsics)
    rays_cam = (k_inv @ np.column_stack([pixels + 0.5, np.ones(len(pixels))]).T).T
    rotation, origin = frame.world_from_camera[:3, :3], frame.world_from_camera[:3, 3]
    rays = rays_cam @ rotation.T
    t = (z - origin[2]) / rays[:, 2]
    return origin + rays * t[:, None]


def _project(frame: RGBDFrame, point: np.ndarray) -> np.ndarray:
    cam = np.linalg.inv(frame.world_from_camera) @ np.append(point, 1.0)
    uvw = frame.intrinsics @ cam[:3]
    return uvw[:2] / uvw[2] - 0.5


def _step_images(bgr, mask, roi, edges, corners, chosen, frame) -> dict[str, np.ndarray]:
    x, y, w, h = cv2.boundingRect(roi)
    overlay = bgr.copy()
    cv2.drawContours(overlay, [np.round(corners).astype(int)], 0, (0, 255, 255), 1)
    for m in chosen:
        cv2.circle(overlay, tuple(int(c) for c in np.round(m)), 3, (0, 0, 255), -1)
    return {"1_capture": bgr, "1_depth": _depth_with_colour_bar(frame.depth_m), "2_mask": mask,
            "3_roi": cv2.rectangle(cv2.cvtColor(roi, cv2.COLOR_GRAY2BGR), (x, y), (x + w, y + h), (0, 0, 255), 1),
            "4_edges": edges, "5_grasp_points": overlay}


def _depth_with_colour_bar(depth_m: np.ndarray, bar_px: int = 70) -> np.ndarray:
    """The depth image in viridis with a colour bar on its right, labelled in metres."""
    finite = depth_m[np.isfinite(depth_m)]
    near, far = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    scale = 255.0 / max(far - near, 1e-6)
    image = cv2.applyColorMap(np.clip((depth_m - near) * scale, 0, 255).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
    h = image.shape[0]
    ramp = np.linspace(0, 255, h - 20)[:, None].astype(np.uint8)   # near at the top, as labelled
    bar = np.full((h, bar_px, 3), 255, np.uint8)
    bar[10:h - 10, 6:22] = cv2.applyColorMap(np.repeat(ramp, 16, axis=1), cv2.COLORMAP_VIRIDIS)
    for frac in (0.0, 0.5, 1.0):
        y = int(10 + frac * (h - 21))
        cv2.putText(bar, f"{near + frac * (far - near):.2f}", (25, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.33, (0, 0, 0), 1)
    cv2.putText(bar, "depth m", (4, h - 1), cv2.FONT_HERSHEY_SIMPLEX, 0.3, (0, 0, 0), 1)
    return np.hstack([image, bar])


def write_images(detection: TowelDetection, folder: str | Path, prefix: str = "") -> None:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, image in detection.images.items():
        cv2.imwrite(str(folder / f"{prefix}{name}.png"), image)
