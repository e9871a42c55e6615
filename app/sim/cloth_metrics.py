"""How well a square grid cloth is folded, from its nodes alone (simulator state).

The fold measure is SoftGym's ClothFold: a fold in half along a grid midline pairs
each node of the moving half with its mirror image in the stationary half; a
perfect fold puts every pair together. `fold_error_m` is the mean distance between
paired nodes and `fold_performance` = 1 - error / (the same error of the flat,
unfolded cloth): 0 flat, 1 perfect. The mirror measure alone rewards two halves sunk
into each other (measured with self-collision off: it scores higher), so the layers
are checked too: `layer_pass_through` is the fraction of pairs whose moved node lies
below its stationary partner, `layer_separation_m` the median height of moved nodes
above their partners. `footprint_ratio` is the area the cloth covers seen from
above over its flat area (about 0.5 after one fold, 0.25 after two).
`mirror_error_by_row` splits the error by row of the moving half, edge to fold line:
short, past or aside of the partners, or standing above them. `mesh_crossings` is the
fraction of the cloth's mesh edges that pass through one of its own triangles: a cloth
that went through itself somewhere (the layer check sees only mirrored pairs).

Grid indices follow `Towel`: node k sits at row j = k // n (the towel's own y) and
column i = k % n (its own x). A fold `across="columns"` mirrors column i onto column
n - 1 - i (the fold line runs along the towel's y); `across="rows"` mirrors rows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.spatial import mesh_edges

FOOTPRINT_CELL_M = 0.004


@dataclass(frozen=True)
class FoldMetrics:
    fold_error_m: float
    fold_performance: float
    stationary_drift_m: float
    layer_pass_through: float
    layer_separation_m: float
    footprint_ratio: float
    mesh_crossings: float
    edge_row_error_m: float       # mirror_error_by_row's, summed up: the moving edge's row,
    shift_along_fold_m: float     # the moved half's mean offset along the fold (+ past, - short)
    offset_along_line_m: float    # and aside, along the fold line

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def mirror_pairs(n: int, across: str = "columns", moving: str = "low") -> tuple[np.ndarray, np.ndarray]:
    """(moving node indices, their stationary partners) for a fold in half."""
    if across not in ("columns", "rows") or moving not in ("low", "high"):
        raise ValueError("across must be 'columns' or 'rows', moving 'low' or 'high'")
    j, i = np.divmod(np.arange(n * n), n)
    index = i if across == "columns" else j
    half = index < n // 2 if moving == "low" else index >= n - n // 2
    mirrored = np.where(across == "columns", j * n + (n - 1 - i), (n - 1 - j) * n + i)
    return np.flatnonzero(half), mirrored[half]


def footprint_area(nodes: np.ndarray, triangles: np.ndarray, cell_m: float = FOOTPRINT_CELL_M) -> float:
    """Area (m^2) covered by the cloth's triangles projected on the floor, on a grid."""
    xy = nodes[:, :2]
    low = xy.min(axis=0) - cell_m
    shape = np.ceil((xy.max(axis=0) + cell_m - low) / cell_m).astype(int) + 1
    centres = low + (np.stack(np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij"), -1) + 0.5) * cell_m
    covered = np.zeros(shape, dtype=bool)
    for a, b, c in xy[triangles]:
        lo = np.maximum(((np.minimum(np.minimum(a, b), c) - low) / cell_m).astype(int), 0)
        hi = np.minimum(((np.maximum(np.maximum(a, b), c) - low) / cell_m).astype(int) + 1, shape - 1)
        patch = centres[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1]
        covered[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1] |= _inside_triangle(patch, a, b, c)
    return float(covered.sum()) * cell_m * cell_m


def _inside_triangle(points, a, b, c) -> np.ndarray:
    def side(p, q, r):
        return (p[..., 0] - r[0]) * (q[1] - r[1]) - (q[0] - r[0]) * (p[..., 1] - r[1])
    d1, d2, d3 = side(points, a, b), side(points, b, c), side(points, c, a)
    negative = (d1 < 0) | (d2 < 0) | (d3 < 0)
    positive = (d1 > 0) | (d2 > 0) | (d3 > 0)
    return ~(negative & positive)


def stationary_drift(nodes: np.ndarray, before: np.ndarray, n: int, across: str = "columns",
                     moving: str = "low") -> float:
    """Mean distance the half that should stay put has moved since `before` (m)."""
    stationary = np.setdiff1d(np.arange(n * n), mirror_pairs(n, across, moving)[0])
    return float(np.linalg.norm(nodes[stationary] - before[stationary], axis=1).mean())


def fold_metrics(nodes: np.ndarray, flat_nodes: np.ndarray, triangles: np.ndarray, n: int,
                 across: str = "columns", moving: str = "low") -> FoldMetrics:
    """The fold of `nodes` against the same cloth lying flat as `flat_nodes`."""
    moved, partners = mirror_pairs(n, across, moving)
    error = float(np.linalg.norm(nodes[moved] - nodes[partners], axis=1).mean())
    flat_error = float(np.linalg.norm(flat_nodes[moved] - flat_nodes[partners], axis=1).mean())
    height = nodes[moved, 2] - nodes[partners, 2]
    rows = mirror_error_by_row(nodes, flat_nodes, n, across, moving)
    return FoldMetrics(
        fold_error_m=error,
        fold_performance=1.0 - error / flat_error,
        stationary_drift_m=stationary_drift(nodes, flat_nodes, n, across, moving),
        layer_pass_through=float(np.mean(height < 0.0)),
        layer_separation_m=float(np.median(height)),
        footprint_ratio=footprint_area(nodes, triangles) / footprint_area(flat_nodes, triangles),
        mesh_crossings=mesh_crossings(nodes, triangles),
        edge_row_error_m=float(rows[0, 0]),
        shift_along_fold_m=float(rows[:, 1].mean()),
        offset_along_line_m=float(rows[:, 2].mean()))


# The fold judge (issue 11; `fold_towel` judges each fold with it, `bench fold_ceiling` a
# perfect hand's): mirrored, the half that stays left in place, the moved layer resting on it.
MIN_FOLD_PERFORMANCE = 0.8
MAX_DRIFT_M = 0.03
MAX_PASS_THROUGH = 0.05
LAYER_SEPARATION_M = (0.002, 0.025)


def fold_passes(m: FoldMetrics) -> bool:
    """A fold in half, judged: the halves mirrored, the stationary one left in place,
    and the moved layer resting on it (not sunk into it: the mirror measure alone
    scores two merged halves as a perfect fold)."""
    low, high = LAYER_SEPARATION_M
    return (m.fold_performance >= MIN_FOLD_PERFORMANCE and m.stationary_drift_m <= MAX_DRIFT_M
            and m.layer_pass_through < MAX_PASS_THROUGH and low <= m.layer_separation_m <= high)


def mirror_error_by_row(nodes: np.ndarray, before: np.ndarray, n: int, across: str = "columns",
                        moving: str = "low") -> np.ndarray:
    """Where a fold's mirror error sits: (n // 2, 4) rows of the moving half, from its
    edge to the fold line, each the mean over that row's nodes (m) of the distance to
    the partner, the offset from it along the fold's direction (+: past it, farther from
    the fold line; -: short of it), the offset along the fold line (its size) and the
    height above it. The fold's direction is read from `before` (the cloth before this
    fold): from the moving half's centre to the other's."""
    moved, partners = mirror_pairs(n, across, moving)
    direction = before[partners, :2].mean(axis=0) - before[moved, :2].mean(axis=0)
    direction /= np.linalg.norm(direction)
    along_line = np.array([-direction[1], direction[0]])
    offset = nodes[moved] - nodes[partners]
    columns = np.stack([np.linalg.norm(offset, axis=1), offset[:, :2] @ direction,
                        np.abs(offset[:, :2] @ along_line), offset[:, 2]], axis=1)
    j, i = np.divmod(moved, n)
    index = i if across == "columns" else j
    from_edge = index if moving == "low" else n - 1 - index
    return np.array([columns[from_edge == row].mean(axis=0) for row in range(n // 2)])


def mesh_crossings(nodes: np.ndarray, triangles: np.ndarray) -> float:
    """Fraction of the mesh's edges that pass through a triangle sharing no node with them
    (segment-triangle intersection): 0 for a cloth that never went through itself."""
    triangles = np.asarray(triangles)
    edges = mesh_edges(triangles)
    start = nodes[edges[:, 0]][:, None, :]
    along = (nodes[edges[:, 1]] - nodes[edges[:, 0]])[:, None, :]
    corner = nodes[triangles[:, 0]][None]
    side_1 = (nodes[triangles[:, 1]] - nodes[triangles[:, 0]])[None]
    side_2 = (nodes[triangles[:, 2]] - nodes[triangles[:, 0]])[None]
    # Moller-Trumbore: the edge's point at t in [0, 1] inside the triangle (u, v >= 0, u + v <= 1)
    h = np.cross(along, side_2)
    det = (side_1 * h).sum(-1)
    parallel = np.abs(det) < 1e-12
    det = np.where(parallel, 1.0, det)
    s = start - corner
    q = np.cross(s, side_1)
    u, v, t = (s * h).sum(-1) / det, (along * q).sum(-1) / det, (side_2 * q).sum(-1) / det
    hit = ~parallel & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
    hit &= ~(edges[:, None, :, None] == triangles[None, :, None, :]).any(axis=(2, 3))
    return float(hit.any(axis=1).mean())
