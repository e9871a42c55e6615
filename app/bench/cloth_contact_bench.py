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
without the skip and without the doubled impulse, which also solves cloth on cloth with
the other contacts (app/engine_edits.py), on which the overhanging sheet rests too, 4.8 mm
up (5.4 wholly over). `probe(material=...)` takes any cloth (e.g. a weaker repulsion:
tests/test_fold.py).
The drag probe: the upper sheet, resting on the lower one, is pulled by one edge across it
(6 cm in 2 s) while the lower one lies on a table of a chosen friction. By Coulomb the
lower sheet stays put while the cloth-on-cloth friction (0.25 x the upper sheet's
weight) is less than the table's (the towel's 0.5 x table friction x both sheets'
weight: table friction above ~0.22), and slides on a more slippery table. PyPI's wheel
never moves it, whatever the table (it touches the table, so it takes no cloth impulse).
The engine build does what Coulomb says (1.2 mm on 1.0, 1.3 on 0.3, slides on 0.1); its
earlier version (`cloth2`), which applied cloth-on-cloth impulses after the contact solve
where the table's friction never met them, let it creep on a grippy table (8.9 mm on 1.0,
10.2 on 0.3; docs/folding.md, sessions 22-23).
The cantilever probe (bending): one sheet lying on the grippy table with one cell reaching
past its edge; how far that cell droops after a second and a half. A mass-spring cloth
resists bending only by its bending springs (between nodes two edges apart): without them
the cell hangs straight down; with the towel's (0.1 N/m) it droops 68 deg, with 10 N/m 44.
Re-run after a PyBullet upgrade.
"""
from __future__ import annotations

import dataclasses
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
# sheet ends ~0 mm above it; a resting one 4.8-6.5 mm (about two margins on either engine).
SUPPORTED_M = MARGIN_M


def _sheet_obj(path: Path, nodes: int, z: float, offset) -> None:
    """A flat square grid of `nodes` x `nodes` at the lower sheet's spacing, from its corner
    + offset (m: along x and y alike, or an (x, y) pair)."""
    xs = -SIZE_M / 2 + SIZE_M / (NODES - 1) * np.arange(nodes)
    dx, dy = np.broadcast_to(offset, 2)
    lines = [f"v {x + dx:.6f} {y + dy:.6f} {z:.6f}" for y in xs for x in xs]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in grid_triangles(nodes)]
    path.write_text("\n".join(lines) + "\n")


def _world(cid: int, table_friction: float) -> int:
    p.resetSimulation(p.RESET_USE_DEFORMABLE_WORLD, physicsClientId=cid)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.setTimeStep(1 / HZ, physicsClientId=cid)
    box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.4, 0.4, 0.02], physicsClientId=cid)
    table = p.createMultiBody(0, box, -1, [0, 0, -0.02], physicsClientId=cid)
    p.changeDynamics(table, -1, lateralFriction=table_friction, physicsClientId=cid)
    return table


def _sheets(cid: int, specs, material: TowelConfig) -> list[int]:
    """(name, nodes per side, height, offset) each: flat sheets of the towel's cloth."""
    bodies = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, nodes, z, offset in specs:
            path = Path(tmp) / f"{name}.obj"
            _sheet_obj(path, nodes, z, offset)
            bodies.append(p.loadSoftBody(str(path), basePosition=[0, 0, 0], scale=1,
                                         mass=NODE_MASS_KG * nodes * nodes, physicsClientId=cid,
                                         **cloth_material(material)))
    return bodies


def _nodes(cid: int, body: int) -> np.ndarray:
    _, nodes = p.getMeshData(body, -1, flags=p.MESH_DATA_SIMULATION_MESH, physicsClientId=cid)
    return np.asarray(nodes)


def probe(offset_m: float, seconds: float = 2.0, overhang: bool = True, material: TowelConfig = TOWEL) -> dict:
    """`overhang`: the upper sheet as large as the lower one (shifted, it overhangs the
    lower one's edge); otherwise one node smaller (wholly over it for offsets up to a cell).
    `material`: the sheets' cloth (the fold task's by default)."""
    lower, upper = (nodes[:, 2] for nodes in stacked_sheets(offset_m, int(seconds * HZ), overhang, material))
    separation = float(upper.mean() - lower.mean())
    return {"offset_mm": round(offset_m * 1000, 1), "overhang": overhang, "separation_mm": round(separation * 1000, 2),
            "lowest_upper_node_mm": round(float(upper.min()) * 1000, 2), "held": separation >= SUPPORTED_M}


def stacked_sheets(offset_m: float, steps: int, overhang: bool = True,
                   material: TowelConfig = TOWEL) -> tuple[np.ndarray, np.ndarray]:
    """The two sheets' nodes (lower, upper) after `steps` physics steps, the upper one
    dropped onto the lower one from just out of contact, shifted by `offset_m` (see `probe`)."""
    cid = p.connect(p.DIRECT)
    try:
        _world(cid, table_friction=1.0)
        sheets = _sheets(cid, (("lower", NODES, MARGIN_M, 0.0),
                               ("upper", NODES if overhang else NODES - 1, MARGIN_M + START_GAP_M, offset_m)),
                         material)
        for _ in range(steps):
            p.stepSimulation(physicsClientId=cid)
        lower, upper = (_nodes(cid, body) for body in sheets)
    finally:
        p.disconnect(cid)
    return lower, upper


def drag_probe(table_friction: float, pull_m: float = 0.06, seconds: float = 2.0) -> dict:
    """The upper sheet (7 x 7), settled on the lower one (8 x 8) for 1 s, is pulled by its
    +x edge along +x by `pull_m` in `seconds`; how far the lower sheet moves on a table of
    `table_friction` (the towel's friction 0.5 times it is what the cloth meets)."""
    cid = p.connect(p.DIRECT)
    try:
        _world(cid, table_friction)
        lower, upper = _sheets(cid, (("lower", NODES, MARGIN_M, 0.0),
                                     ("upper", NODES - 1, MARGIN_M + START_GAP_M, 0.0)), TOWEL)
        for _ in range(HZ):
            p.stepSimulation(physicsClientId=cid)
        low0, up0 = _nodes(cid, lower), _nodes(cid, upper)
        n = NODES - 1
        edge = [row * n + n - 1 for row in range(n)]
        start = np.array([up0[edge, 0].mean(), 0.0, 0.08])   # 8 cm above: the anchors hold the edge where it lies
        ball = p.createCollisionShape(p.GEOM_SPHERE, radius=0.005, physicsClientId=cid)
        handle = p.createMultiBody(0.05, ball, -1, start.tolist(), physicsClientId=cid)
        p.setCollisionFilterGroupMask(handle, -1, 0, 0, physicsClientId=cid)
        drive = p.createConstraint(handle, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], start.tolist(),
                                   physicsClientId=cid)
        for node in edge:
            p.createSoftBodyAnchor(upper, node, handle, -1, physicsClientId=cid)
        steps = int(seconds * HZ)
        for k in range(1, steps + 1):
            target = start + [pull_m * k / steps, 0.0, 0.0]
            p.changeConstraint(drive, target.tolist(), maxForce=50, physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
        low1, up1 = _nodes(cid, lower), _nodes(cid, upper)
    finally:
        p.disconnect(cid)
    return {"table_friction": table_friction, "upper_moved_mm": round(float((up1 - up0)[:, 0].mean()) * 1000, 1),
            "lower_moved_mm": round(float(np.linalg.norm((low1 - low0).mean(axis=0)[:2])) * 1000, 2)}


def cantilever_probe(overhang_cells: float = 1.0, seconds: float = 1.5, material: TowelConfig = TOWEL) -> dict:
    """One sheet (8 x 8) flat on a table of friction 1.0, `overhang_cells` of its cells
    reaching past the table's edge; how far its free edge (lowest node) hangs below the
    part lying on the table, and the angle of the overhang below horizontal (90: hangs
    straight down, as a cloth with no bending stiffness)."""
    cell = SIZE_M / (NODES - 1)
    cid = p.connect(p.DIRECT)
    try:
        _world(cid, table_friction=1.0)
        edge_x = 0.4   # _world's table: a box 0.8 m wide centred on the origin
        (sheet,) = _sheets(cid, (("sheet", NODES, MARGIN_M, (edge_x + overhang_cells * cell - SIZE_M / 2, 0.0)),),
                           material)
        for _ in range(int(seconds * HZ)):
            p.stepSimulation(physicsClientId=cid)
        nodes = _nodes(cid, sheet)
        on_table = np.median(nodes[nodes[:, 0] < edge_x - cell, 2])   # lying a margin up
        drop = float(on_table - nodes[:, 2].min())
    finally:
        p.disconnect(cid)
    reach = overhang_cells * cell
    angle = float(np.degrees(np.arcsin(np.clip(drop / reach, 0.0, 1.0))))
    return {"overhang_mm": round(reach * 1000, 1), "bending_stiffness": material.bending_stiffness,
            "drop_mm": round(drop * 1000, 1), "angle_deg": round(angle, 1)}


def run_cloth_contact_bench(offsets_mm: tuple[float, ...] = (0, 3, 6, 9, 14),
                            table_frictions: tuple[float, ...] = (1.0, 0.3, 0.1)) -> dict:
    from app.bench.cloth_crossing_probe import crossing_probe   # it uses this module's cloth and rate
    cell_mm = SIZE_M / (NODES - 1) * 1000
    return {"engine": engine_version(), "node_spacing_mm": round(cell_mm, 1), "margin_mm": MARGIN_M * 1000,
            "probes": [probe(offset / 1000, overhang=overhang) for overhang in (True, False) for offset in offsets_mm],
            "drags": [drag_probe(mu) for mu in table_frictions],
            "cantilevers": [cantilever_probe(1.0, material=dataclasses.replace(TOWEL, bending_stiffness=k))
                            for k in (0.0, TOWEL.bending_stiffness, 1.0, 10.0)],
            "crossings": [crossing_probe(crossing) for crossing in (True, False)]}


def format_report(result: dict) -> str:
    lines = [f"PyBullet {result['engine']}. Cloth on cloth, sheets {result['node_spacing_mm']} mm between nodes, margin {result['margin_mm']} mm, "
             "the lower one 8 x 8; the upper one (8 x 8: overhangs when shifted; 7 x 7: lies wholly over the "
             "lower one) shifted sideways (along x and y) by the offset:",
             f"{'upper':>6} {'offset mm':>10} {'separation mm':>14} {'lowest upper node mm':>21}  held"]
    for r in result["probes"]:
        lines.append(f"{'8 x 8' if r['overhang'] else '7 x 7':>6} {r['offset_mm']:>10} {r['separation_mm']:>14} "
                     f"{r['lowest_upper_node_mm']:>21}  {'yes' if r['held'] else 'no (fell through)'}")
    lines += ["", "Drag: the 7 x 7 sheet pulled 6 cm across the 8 x 8 one in 2 s; by Coulomb the lower sheet stays "
                  "while 0.25 x the upper's weight < 0.5 x table friction x both weights, so for table friction above ~0.22:",
              f"{'table friction':>15} {'upper moved mm':>15} {'lower moved mm':>15}"]
    for r in result.get("drags", []):
        lines.append(f"{r['table_friction']:>15} {r['upper_moved_mm']:>15} {r['lower_moved_mm']:>15}")
    lines += ["", f"Bending: the sheet on the table (friction 1.0) with one cell past its edge; the towel's bending "
                  f"springs are {TOWEL.bending_stiffness} N/m (stretch: {TOWEL.spring_stiffness}):",
              f"{'bending N/m':>12} {'overhang mm':>12} {'drop mm':>8} {'angle deg':>10}"]
    for r in result.get("cantilevers", []):
        lines.append(f"{r['bending_stiffness']:>12} {r['overhang_mm']:>12} {r['drop_mm']:>8} {r['angle_deg']:>10}")
    lines += ["", "Edge on edge: a ribbon (20 mm wide) dropped 20 mm onto another part of itself, crossing it where no "
                  "node of either lies over the other's faces (app/bench/cloth_crossing_probe.py); after 1 s:",
              f"{'B':>8} {'B over A at the four crossings mm':>34} {'B lowest below A mm':>20}  rests on A"]
    for r in result.get("crossings", []):
        heights = " ".join("-" if h is None else f"{h}" for h in r["heights_mm"])
        lines.append(f"{'across A' if r['crossing'] else 'beside A':>8} {heights:>34} {r['b_lowest_below_a_mm']:>20}  "
                     + ("yes" if r["rests_on_a"] else "no (fell through)" if r["crossing"] else "no (nothing under it)"))
    return "\n".join(lines)
