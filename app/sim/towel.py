"""The towel: a mass-spring soft body on a generated square grid mesh.

Defaults come from measurements on the 2-core machine (DESIGN.md §4): a 10 x 10 grid
costs about 1.4 ms per 480 Hz step; stiffness 40 with damping 0.1 is stable against
rigid contact while dt * sqrt(k / m_node) stays below ~0.55, which at 480 Hz needs
at least 0.6 g per node: 60 g over 100 nodes. Its blue lies inside the paper's HSV
mask [100,100,50]-[130,255,255] as the tiny renderer shades it (H 116, S 224).
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p
import trimesh

GENERATED = Path(__file__).resolve().parents[2] / "assets" / "generated"


@dataclass(frozen=True)
class TowelConfig:
    size_m: float = 0.30
    nodes_per_side: int = 10
    mass_kg: float = 0.06
    spring_stiffness: float = 40.0
    spring_damping: float = 0.1
    friction: float = 0.5
    collision_margin_m: float = 0.005
    # Folding needs both (DESIGN §4): without self-collision folded halves sink into
    # each other; with damping in all directions the cloth slides as one sheet.
    self_collision: bool = False
    damping_all_directions: bool = True
    rgba: tuple[float, float, float, float] = (0.10, 0.25, 0.85, 1.0)
    centre_xy: tuple[float, float] = (0.45, 0.0)
    yaw_rad: float = 0.0
    pitch_rad: float = 0.0        # about the grid's y axis; pi/2 hangs it in a vertical plane (test rigs)
    drop_height_m: float = 0.01   # above the table top, then it settles
    settle_s: float = 1.0


def grid_triangles(n: int) -> np.ndarray:
    """(F, 3) node indices of the grid's triangles: two per square, squares row by row."""
    a = np.array([j * n + i for j in range(n - 1) for i in range(n - 1)])
    pairs = np.stack([np.column_stack([a, a + 1, a + n + 1]), np.column_stack([a, a + n + 1, a + n])], axis=1)
    return pairs.reshape(-1, 3)


def grid_mesh_path(config: TowelConfig) -> str:
    """An OBJ of the flat grid centred on the origin (cached by size and resolution)."""
    n, size = config.nodes_per_side, config.size_m
    path = GENERATED / f"towel_{n}x{n}_{size:.3f}m.obj"
    if path.exists():
        return str(path)
    xs = np.linspace(-size / 2, size / 2, n)
    vertices = np.array([[x, y, 0.0] for y in xs for x in xs])
    faces = grid_triangles(n)
    GENERATED.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=GENERATED, suffix=".obj")
    os.close(fd)
    trimesh.Trimesh(vertices, faces, process=False).export(tmp)
    os.replace(tmp, path)  # parallel workers may write the same file at once
    return str(path)


class Towel:
    def __init__(self, cid: int, config: TowelConfig, table_top_z: float):
        self.cid, self.config = cid, config
        c = config
        orientation = p.getQuaternionFromEuler([0, c.pitch_rad, c.yaw_rad])
        self.body = p.loadSoftBody(
            grid_mesh_path(c), basePosition=[c.centre_xy[0], c.centre_xy[1], table_top_z + c.drop_height_m],
            baseOrientation=orientation, scale=1.0, mass=c.mass_kg, useNeoHookean=0, useBendingSprings=1,
            useMassSpring=1, springElasticStiffness=c.spring_stiffness, springDampingStiffness=c.spring_damping,
            springDampingAllDirections=int(c.damping_all_directions), useSelfCollision=int(c.self_collision),
            frictionCoeff=c.friction, useFaceContact=1,
            collisionMargin=c.collision_margin_m, physicsClientId=cid)
        p.changeVisualShape(self.body, -1, rgbaColor=list(c.rgba), flags=p.VISUAL_SHAPE_DOUBLE_SIDED,
                            physicsClientId=cid)
        self.n = c.nodes_per_side
        self.triangles = grid_triangles(self.n)  # the simulation mesh keeps the OBJ's vertex order

    def node_positions(self) -> np.ndarray:
        _, positions = p.getMeshData(self.body, -1, flags=p.MESH_DATA_SIMULATION_MESH, physicsClientId=self.cid)
        return np.asarray(positions)

    def lowest_node_height(self, table_top_z: float) -> float:
        return float(self.node_positions()[:, 2].min() - table_top_z)

    def edge_midpoints(self) -> dict[str, np.ndarray]:
        """The middle of each edge of the grid, from the simulated nodes: keyed by the
        edge's side in the towel's own frame ('+x', '-x', '+y', '-y')."""
        nodes = self.node_positions().reshape(self.n, self.n, 3)  # [row j (y), column i (x)]
        lo, hi = (self.n - 1) // 2, self.n // 2
        return {"-x": nodes[lo:hi + 1, 0].mean(axis=0), "+x": nodes[lo:hi + 1, -1].mean(axis=0),
                "-y": nodes[0, lo:hi + 1].mean(axis=0), "+y": nodes[-1, lo:hi + 1].mean(axis=0)}
