"""`run.py bench cloth_contact`: does PyBullet's cloth hold one cloth layer on another?

The fold task (issue 11) needs the folded layer to rest on the layer under it. This
probe isolates that contact from everything else: two flat sheets (28.6 mm between
nodes, the towel's material and margin), the lower one (8 x 8, 20 cm) on a table, the
upper one 6.5 mm above it and shifted sideways (along x and y) by an offset; both are
released and the layers' separation is read after two seconds. The upper sheet is
either as large as the lower one, so that a shifted one overhangs its edge, or one node
smaller (7 x 7), so that shifted by up to a cell it lies wholly over the lower one.
Measured: aligned, or shifted but wholly over the lower sheet, the upper one rests about
two collision margins up; shifted and overhanging, its edge falls onto the table and the
whole sheet then sinks into the lower one (PyPI's wheel). Bullet's cloth-on-cloth
contact is a repulsion impulse that skips a side touching a rigid body (app/engine.py;
PyBullet always turns on face contact with rigid bodies), so once part of the upper
layer touches the table, its neighbours lose their support one after another. A folded
towel's upper layer always touches the table along the crease: that is why the fold
judge fails real folds on PyPI's wheel. `run.py engine build` installs a PyBullet
without the skip and without the doubled impulse (app/engine.py), on which the
overhanging sheet rests too, ~4 mm up: the lower sheet now takes the reaction and is
pressed ~0.5 mm deeper into the table's margin. `probe(material=...)` takes any cloth
(e.g. a weaker repulsion: tests/test_fold.py).
Re-run after a PyBullet upgrade.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pybullet as p

from app.engine import engine_version
from app.sim.towel import TowelConfig, cloth_material, grid_triangles

NODES, SIZE_M, HZ = 8, 0.20, 480
# The folding towel's cloth (tasks/fold_towel.py: self-collision, damping along the springs, 3 mm margin).
TOWEL = TowelConfig(self_collision=True, damping_all_directions=False, collision_margin_m=0.003)
MARGIN_M = TOWEL.collision_margin_m
NODE_MASS_KG = TOWEL.mass_kg / TOWEL.nodes_per_side ** 2
START_GAP_M = 0.0065             # a little over two margins: starts just out of contact
# The upper sheet counts as held if its mean stays a margin above the lower one's: a sunk
# sheet ends ~0 mm above it; a resting one 3.7-6.5 mm (two margins on the wheel, less on the
# engine build, whose lower sheet takes the reaction and is pressed into the table's margin).
SUPPORTED_M = MARGIN_M


def _sheet_obj(path: Path, nodes: int, z: float, offset: float) -> None:
    """A flat square grid of `nodes` x `nodes` at the lower sheet's spacing, from its corner + offset."""
    xs = -SIZE_M / 2 + SIZE_M / (NODES - 1) * np.arange(nodes)
    lines = [f"v {x + offset:.6f} {y + offset:.6f} {z:.6f}" for y in xs for x in xs]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in grid_triangles(nodes)]
    path.write_text("\n".join(lines) + "\n")


def _heights(cid: int, body: int) -> np.ndarray:
    _, nodes = p.getMeshData(body, -1, flags=p.MESH_DATA_SIMULATION_MESH, physicsClientId=cid)
    return np.asarray(nodes)[:, 2]


def probe(offset_m: float, seconds: float = 2.0, overhang: bool = True, material: TowelConfig = TOWEL) -> dict:
    """`overhang`: the upper sheet as large as the lower one (shifted, it overhangs the
    lower one's edge); otherwise one node smaller (wholly over it for offsets up to a cell).
    `material`: the sheets' cloth (the fold task's by default)."""
    upper_nodes = NODES if overhang else NODES - 1
    cid = p.connect(p.DIRECT)
    try:
        p.resetSimulation(p.RESET_USE_DEFORMABLE_WORLD, physicsClientId=cid)
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setTimeStep(1 / HZ, physicsClientId=cid)
        box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.4, 0.4, 0.02], physicsClientId=cid)
        table = p.createMultiBody(0, box, -1, [0, 0, -0.02], physicsClientId=cid)
        p.changeDynamics(table, -1, lateralFriction=1.0, physicsClientId=cid)
        sheets = []
        with tempfile.TemporaryDirectory() as tmp:
            for name, nodes, z, offset in (("lower", NODES, MARGIN_M, 0.0),
                                           ("upper", upper_nodes, MARGIN_M + START_GAP_M, offset_m)):
                path = Path(tmp) / f"{name}.obj"
                _sheet_obj(path, nodes, z, offset)
                sheets.append(p.loadSoftBody(str(path), basePosition=[0, 0, 0], scale=1,
                                             mass=NODE_MASS_KG * nodes * nodes, physicsClientId=cid,
                                             **cloth_material(material)))
        for _ in range(int(seconds * HZ)):
            p.stepSimulation(physicsClientId=cid)
        lower, upper = (_heights(cid, body) for body in sheets)
    finally:
        p.disconnect(cid)
    separation = float(upper.mean() - lower.mean())
    return {"offset_mm": round(offset_m * 1000, 1), "overhang": overhang, "separation_mm": round(separation * 1000, 2),
            "lowest_upper_node_mm": round(float(upper.min()) * 1000, 2), "held": separation >= SUPPORTED_M}


def run_cloth_contact_bench(offsets_mm: tuple[float, ...] = (0, 3, 6, 9, 14)) -> dict:
    cell_mm = SIZE_M / (NODES - 1) * 1000
    return {"engine": engine_version(), "node_spacing_mm": round(cell_mm, 1), "margin_mm": MARGIN_M * 1000,
            "probes": [probe(offset / 1000, overhang=overhang) for overhang in (True, False) for offset in offsets_mm]}


def format_report(result: dict) -> str:
    lines = [f"PyBullet {result['engine']}. Cloth on cloth, sheets {result['node_spacing_mm']} mm between nodes, margin {result['margin_mm']} mm, "
             "the lower one 8 x 8; the upper one (8 x 8: overhangs when shifted; 7 x 7: lies wholly over the "
             "lower one) shifted sideways (along x and y) by the offset:",
             f"{'upper':>6} {'offset mm':>10} {'separation mm':>14} {'lowest upper node mm':>21}  held"]
    for r in result["probes"]:
        lines.append(f"{'8 x 8' if r['overhang'] else '7 x 7':>6} {r['offset_mm']:>10} {r['separation_mm']:>14} "
                     f"{r['lowest_upper_node_mm']:>21}  {'yes' if r['held'] else 'no (fell through)'}")
    return "\n".join(lines)
