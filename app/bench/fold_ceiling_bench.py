"""`run.py bench fold_ceiling`: how well a perfect hand folds the fold task's towel, as the
task's own judge sees it (a model check of the towel model and the judge, not a robot).

The towel is `fold_towel`'s (self-collision, damping along the springs, 3 mm margin; 10 x
10 at stiffness 40, or 16 x 16 at 25 as its `towel_nodes=16` note says) on a table the
cloth grips (mu 0.5), unrotated. A perfect hand (`app.sim.perfect_fold`) makes fold 1 by
turning the whole near half over (axis 12 mm up: of 7, 12 and 17 mm on the 10 x 10, the one
that passes: 7 lands it 3.5 cm short), the towel settles (1.5 s, as in the task), then fold
2 with each hand in turn: the whole right half, a bar along its edge, or one point (one
pinch, holding each ply there) at the edge or as far in as the robot's grasp (4 cm). Each
fold is judged by `cloth_metrics.fold_passes`, fold 2 against the towel after fold 1, as in
the task. Measured on the build (`cloth6`), session 31: fold 1 0.900 (10 x 10) / 0.944 (16
x 16), passing; fold 2 by one point 4 cm in: 10 x 10 0.793-0.797, the flap 28.8-30.0 mm up
(fails; the robot's fold 2 stands 31 mm, median 0.667), 16 x 16 0.838-0.839, 18 mm (passes),
over towel yaws -4, 0 and 4 deg. A single point at the 10 x 10's edge is chaotic there
(0.774 / 0.833 / 0.775 at those yaws). The turned hand is one family of perfect motions, so
these are references, not proven bounds.
"""
from __future__ import annotations

import dataclasses

import pybullet as p

from app.bench.cloth_contact_bench import TOWEL   # the fold task's cloth, kept in one place for the benches
from app.engine import engine_version
from app.sim.cloth_metrics import fold_metrics, fold_passes
from app.sim.perfect_fold import fold_by_hand
from app.sim.towel import Towel
from app.sim.world import World

STIFFNESS = {10: 40.0, 16: 25.0}      # fold_towel's default and its note for the denser grid
TABLE_FRICTION = 1.0                  # fold_towel's table: the cloth meets mu 0.5
SETTLE_S = 1.5                        # fold_towel.SETTLE_S
ROBOT_INSET_M = 0.04                  # fold_towel's fold2_inset_mm default: where its fold-2 pinch takes the edge
# An unrotated towel: its own x is the world's; fold 1 moves the half nearest the robot
# (lowest x, across the columns), fold 2 the right half (lowest y, across the rows).
FOLD_1, FOLD_2 = ("columns", "low"), ("rows", "low")
FOLD_1_HAND = ("all", 0.012, 0)
FOLD_2_AXIS_M = {"all": 0.015, "edge": 0.013, "point": 0.013}


def fold_2_hands(nodes: int) -> list[tuple[str, float, int]]:
    cell = TOWEL.size_m / (nodes - 1)
    robot_row = int(round(ROBOT_INSET_M / cell))
    return [("all", FOLD_2_AXIS_M["all"], 0), ("edge", FOLD_2_AXIS_M["edge"], 0),
            ("point", FOLD_2_AXIS_M["point"], 0), ("point", FOLD_2_AXIS_M["point"], robot_row)]


def _judged(nodes, before, towel, axes) -> dict:
    m = fold_metrics(nodes, before, towel.triangles, towel.n, *axes)
    return {"mirror": round(m.fold_performance, 3), "drift_mm": round(m.stationary_drift_m * 1000, 1),
            "through": round(m.layer_pass_through, 3), "separation_mm": round(m.layer_separation_m * 1000, 1),
            "passes": fold_passes(m)}


def perfect_folds(nodes: int, fold_2_hand: tuple[str, float, int] | None,
                  fold_1_hand: tuple[str, float, int] = FOLD_1_HAND, **towel_changes) -> dict:
    """Fold 1 and (unless `fold_2_hand` is None) fold 2 by the perfect hand on a fresh towel of
    `nodes` per side (`towel_changes`: other TowelConfig fields); each fold judged. A hand is
    (which nodes, axis height m, rows in from the edge): `perfect_fold.fold_by_hand`."""
    config = dataclasses.replace(TOWEL, nodes_per_side=nodes, spring_stiffness=STIFFNESS.get(nodes, 40.0),
                                 **towel_changes)
    result = {"nodes": nodes}
    with World() as world:
        cid = world.cid
        box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.4, 0.4, 0.02], physicsClientId=cid)
        table = p.createMultiBody(0, box, -1, [config.centre_xy[0], 0, -0.02], physicsClientId=cid)
        p.changeDynamics(table, -1, lateralFriction=TABLE_FRICTION, physicsClientId=cid)
        towel = Towel(cid, config, 0.0)
        world.run_for(config.settle_s)
        before = towel.node_positions()
        for key, axes, hand in (("fold_1", FOLD_1, fold_1_hand), ("fold_2", FOLD_2, fold_2_hand)):
            if hand is None:
                continue
            which, axis_m, rows_in = hand
            fold_by_hand(world, towel, 0.0, *axes, hand=which, axis_height_m=axis_m, rows_in=rows_in)
            world.run_for(SETTLE_S)
            after = towel.node_positions()
            result[key] = _judged(after, before, towel, axes)
            result[key].update(hand=which, axis_mm=axis_m * 1000, inset_mm=round(rows_in * config.size_m / (nodes - 1) * 1000))
            before = after
    return result


def run_fold_ceiling_bench(node_counts: tuple[int, ...] = (10, 16)) -> dict:
    return {"engine": engine_version(),
            "cases": [perfect_folds(n, hand) for n in node_counts for hand in fold_2_hands(n)]}


def format_report(result: dict) -> str:
    lines = [f"PyBullet {result['engine']}. The fold task's towel folded by a perfect hand (fold 1: the whole near "
             "half turned over; fold 2 by the hand given), judged by the task's own rule (mirror >= 0.8, drift <= 30 "
             "mm, < 5% of pairs through, separation 2-25 mm). A model check of the towel and the judge, not a robot.",
             f"{'grid':>6} {'fold 2 hand':<22} | {'fold 1: mirror drift through sep pass':<40}| "
             f"{'fold 2: mirror drift through sep pass'}"]
    for c in result["cases"]:
        hand = c["fold_2"]
        where = {"all": "whole half", "edge": "bar along the edge"}.get(hand["hand"], f"one point {hand['inset_mm']} mm in")
        cells = []
        for fold in (c["fold_1"], c["fold_2"]):
            cells.append(f"{fold['mirror']:>6.3f} {fold['drift_mm']:>5.1f} {fold['through']:>7.3f} "
                         f"{fold['separation_mm']:>5.1f} {'yes' if fold['passes'] else 'no':>4}")
        lines.append(f"{c['nodes']:>3}x{c['nodes']:<2} {where:<22} |   {cells[0]:<37}|   {cells[1]}")
    return "\n".join(lines)
