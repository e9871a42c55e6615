"""What lies between two distal pad faces: rays cast from a grid on face a along its
normal to face b, intersected with the towel's triangles, each ray's crossings counted
as plies. The layer pinch (`app/gripper/layer_pinch.py`) forms only where this finds
towel, and holds every separate piece of towel it finds there (`pieces_between_pads`);
kept apart so that it can be tested on synthetic pads and sheets.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from app.spatial import mesh_edges

if TYPE_CHECKING:
    from app.gripper.layer_pinch import PinchRule

RAY_GRID = (5, 9)   # rays across x along pad a's face: 5.5 mm x 5 mm apart


def ray_triangle_crossings(origins, direction, max_t, vertices, triangles) -> np.ndarray:
    """(R, T) distance along `direction` at which each ray crosses each triangle within
    (0, max_t) (Moller-Trumbore), inf where it does not: origins (R, 3), max_t (R,)."""
    if not len(triangles):
        return np.full((len(origins), 0), np.inf)
    v0, v1, v2 = (vertices[triangles[:, k]] for k in range(3))
    e1, e2 = v1 - v0, v2 - v0
    h = np.cross(direction, e2)                      # (T, 3)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origins[:, None, :] - v0[None, :, :]        # (R, T, 3)
    u = np.einsum("rtj,tj->rt", s, h) * inv
    q = np.cross(s, e1[None, :, :])
    v = np.einsum("j,rtj->rt", direction, q) * inv
    t = np.einsum("tj,rtj->rt", e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < max_t[:, None])
    return np.where(hit, t, np.inf)


def plies_crossed(crossings: np.ndarray, same_ply_m: float) -> np.ndarray:
    """How many separate layers each ray crosses, from `ray_triangle_crossings`:
    crossings within `same_ply_m` of the previous one along the ray are the same ply
    (a ray through an edge or vertex crosses every triangle that shares it)."""
    t = np.sort(crossings, axis=1)
    finite = np.isfinite(t)
    if not t.shape[1]:
        return np.zeros(len(t), dtype=int)
    with np.errstate(invalid="ignore"):  # inf - inf past the last crossing
        apart = np.diff(t, axis=1) > same_ply_m
    return (finite & np.column_stack([np.ones(len(t), bool), apart])).sum(axis=1)


def pad_gaps(a, b, points) -> np.ndarray:
    """Distance from points on face a, along a's normal, to face b's plane."""
    return ((b.centre - points) @ b.normal) / (a.normal @ b.normal)


def layer_between_pads(a, b, nodes: np.ndarray, triangles: np.ndarray, ply_m: float, rule: PinchRule,
                       stopped: bool = False):
    """The rays from pad face `a` to face `b` that cross towel (`nodes`, `triangles`)
    where the gap is no wider than one ply (`rule.max_layer_m`) or, with the pads
    `stopped`, than the plies they cross hold them apart (each further ply `ply_m`
    more): rows (y, z on face a, plies crossed), or None when fewer than
    `rule.min_rays` do."""
    if a.normal @ b.normal > -math.cos(math.radians(rule.max_wedge_deg)):
        return None
    nu, nv = RAY_GRID
    y, z = (g.ravel() for g in np.meshgrid(np.linspace(-1, 1, nu) * a.half_width,
                                            np.linspace(-1, 1, nv) * a.half_length))
    origins = a.centre + np.outer(y, a.rotation[:, 1]) + np.outer(z, a.rotation[:, 2])
    gap = pad_gaps(a, b, origins)
    extra_plies = rule.max_plies - 1 if stopped else 0
    usable = ((gap > rule.min_layer_m) & (gap < rule.max_layer_m + extra_plies * ply_m)
              & b.covers(origins + np.outer(gap, a.normal)))
    if usable.sum() < rule.min_rays:
        return None
    near = np.linalg.norm(nodes - (a.centre + b.centre) / 2, axis=1) < 0.08
    triangles = triangles[near[triangles].any(axis=1)]
    plies = np.minimum(plies_crossed(ray_triangle_crossings(origins[usable], a.normal, gap[usable], nodes, triangles),
                                     rule.same_ply_m), 1 + extra_plies)
    crossed = (plies > 0) & (gap[usable] < rule.max_layer_m + (plies - 1) * ply_m)
    if crossed.sum() < rule.min_rays:
        return None
    return np.column_stack([y[usable][crossed], z[usable][crossed], plies[crossed]])


def pieces_between_pads(a, b, rows: np.ndarray, nodes: np.ndarray, triangles: np.ndarray) -> list[np.ndarray]:
    """The separate pieces of towel between the faces, each as its nodes: the corners of
    the triangles that the rays at `rows` (y, z on face a, from `layer_between_pads`)
    cross, joined where a mesh edge joins two of them. A ply folded into a tight loop
    between the pads is one piece; two plies lying on each other, joined only at a crease
    beyond the pads (a folded flap's), are two, and the pads clamp both."""
    origins = a.centre + np.outer(rows[:, 0], a.rotation[:, 1]) + np.outer(rows[:, 1], a.rotation[:, 2])
    hits = ray_triangle_crossings(origins, a.normal, pad_gaps(a, b, origins), nodes, triangles)
    corners = np.unique(triangles[np.isfinite(hits).any(axis=0)])
    parent = {int(i): int(i) for i in corners}

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for u, v in mesh_edges(triangles).tolist():
        if u in parent and v in parent:
            parent[root(u)] = root(v)
    pieces: dict[int, list[int]] = {}
    for i in parent:
        pieces.setdefault(root(i), []).append(i)
    return [np.array(sorted(piece)) for piece in pieces.values()]
