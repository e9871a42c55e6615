"""`run.py bench planning`: OMPL planners on a fixed, seeded set of dual-arm queries.

Query families, all in the dual-arm table scene with both grippers:
- single_arm: the left arm between collision-free random tool poses over the table;
- cluttered: the same among four boxes standing on the table;
- dual_arm: both arms at once (12 joints) to independent random poses.
Start and goal are random collision-free IK solutions; the direct-edge shortcut is
off, so every query is the planner's. Per planner and family: success rate within
the budget, median and 95th-percentile plan time, median joint-space path length,
and the fraction of returned paths that pass a dense re-check (1 mrad steps, no
contact anywhere; it must be 1.0). Also: collision checks per second along edges, ruckig time
per segment, and the joint tracking error when planned paths are executed.
Each planner runs once per checker on the same queries: `exact` searches with the
PyBullet `CollisionWorld`, `fast` with its Pinocchio/coal mirror
(planners/fast_collision.py); both re-check the final path in the exact world.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from tqdm import tqdm

from app.behaviours import MoveArmToJoints
from app.sim.props import Box
from app.scene import FLANGE_DOWN, build_scene
from app.sim.world import World
from app.task_api.task import TaskContext
from app.spatial import Pose, matrix_to_quat, quat_to_matrix
from app.trials.runner import tick_until_done
from app.trials.seeding import seed_everything
from planners.ompl_planner import PLANNERS, PlannerSettings, path_valid, plan_joint_path
from planners.planning_scene import planning_scene
from planners.trajectory import time_parametrise
from app.behaviours.arm_motion import arm_limits

CLUTTER = [((0.42, 0.12), (0.04, 0.04, 0.10)), ((0.52, -0.10), (0.05, 0.03, 0.12)),
           ((0.36, -0.02), (0.03, 0.05, 0.08)), ((0.55, 0.22), (0.04, 0.04, 0.15))]
Y_RANGE = {"left": (-0.05, 0.35), "right": (-0.35, 0.05)}


def _random_pose(rng, table_z: float, side: str) -> Pose:
    tilt, yaw = rng.uniform(0, np.radians(30)), rng.uniform(-np.pi / 4, np.pi / 4)
    rot_y = np.array([[np.cos(tilt), 0, np.sin(tilt)], [0, 1, 0], [-np.sin(tilt), 0, np.cos(tilt)]])
    rot_z = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    position = (rng.uniform(0.32, 0.60), rng.uniform(*Y_RANGE[side]), table_z + rng.uniform(0.08, 0.35))
    return Pose(position, matrix_to_quat(rot_z @ rot_y @ quat_to_matrix(FLANGE_DOWN)))


def _random_valid(rng, scene, ps, side: str, others: dict) -> np.ndarray:
    arm = scene.arms[side]
    while True:
        flange = arm.tcp_to_flange(_random_pose(rng, scene.table_top_z, side))
        for q in arm.kinematics.candidates(flange, scene.home[side], random_seeds=4):
            if ps.valid({side: q, **others}):
                return q


def make_queries(scene, ps, family: str, n: int, seed: int) -> list[tuple[list[str], np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    queries = []
    for _ in range(n):
        if family == "dual_arm":
            ends = []
            for _ in range(2):
                left = _random_valid(rng, scene, ps, "left", {"right": scene.home["right"]})
                right = _random_valid(rng, scene, ps, "right", {"left": left})
                ends.append(np.concatenate([left, right]))
            queries.append((["left", "right"], ends[0], ends[1]))
        else:
            others = {"right": scene.home["right"]}
            queries.append((["left"], _random_valid(rng, scene, ps, "left", others),
                            _random_valid(rng, scene, ps, "left", others)))
    return queries


def _scene(cluttered: bool):
    world = World()
    scene = build_scene(world)
    ps = planning_scene(scene)
    if cluttered:
        for i, ((x, y), half) in enumerate(CLUTTER):
            box = Box(tuple(2 * h for h in half), fixed=True)
            scene.add_prop(f"box{i}", box, scene.on_table(box, x, y))
    ps.sync()
    ps.set_joints("right", scene.home["right"])
    return world, scene, ps


def _stats(results, dense_ok, lengths) -> dict:
    times = [r.plan_time_s * 1000 for r in results if r.ok]
    return {"queries": len(results), "success_rate": sum(r.ok for r in results) / len(results),
            "median_ms": float(np.median(times)) if times else None,
            "p95_ms": float(np.percentile(times, 95)) if times else None,
            "path_length": float(np.median(lengths)) if lengths else None,
            "dense_valid_fraction": (sum(dense_ok) / len(dense_ok)) if dense_ok else None}


CHECKERS = ("exact", "fast")


def run_planning_bench(queries: int = 54, planners=tuple(PLANNERS), budget_s: float = 2.0,
                       checkers=CHECKERS) -> dict:
    per_family = {"single_arm": queries // 3, "cluttered": queries // 3, "dual_arm": queries - 2 * (queries // 3)}
    out = {"queries": sum(per_family.values()), "budget_s": budget_s, "checkers": list(checkers), "planners": {}}
    scenes = {"open": _scene(False), "cluttered": _scene(True)}
    query_sets = {}
    for family, n in per_family.items():
        _, scene, ps = scenes["cluttered" if family == "cluttered" else "open"]
        query_sets[family] = make_queries(scene, ps, family, n, seed=len(query_sets))
    total = len(planners) * len(checkers) * sum(len(qs) for qs in query_sets.values())
    with tqdm(total=total, desc="bench planning", unit="query", file=sys.stderr, disable=None, leave=False) as bar:
        for name in planners:
            for checker in checkers:
                label = f"{name}/{checker}"
                out["planners"][label] = {}
                for family, qs in query_sets.items():
                    _, scene, ps = scenes["cluttered" if family == "cluttered" else "open"]
                    out["planners"][label][family] = _run_family(scene, ps, qs, PlannerSettings(
                        planner=name, time_budget_s=budget_s, try_direct=False, checker=checker), bar)
    _, scene, ps = scenes["open"]
    out["checks_per_s"] = {"exact": _check_rate(scene, ps.world), "fast": _check_rate(scene, ps.fast)}
    out["ruckig_us_per_segment"] = _ruckig_rate(scene)
    out["tracking_error_deg"] = _tracking_error(scene, query_sets["single_arm"][:5])
    for world, _, _ in scenes.values():
        world.close()
    return out


def _run_family(scene, ps, queries, settings: PlannerSettings, bar) -> dict:
    seed_everything(0)
    results, dense_ok, lengths = [], [], []
    for robots, start, goal in queries:
        lower = np.concatenate([scene.arms[r].lower for r in robots])
        upper = np.concatenate([scene.arms[r].upper for r in robots])
        if robots == ["left"]:
            ps.set_joints("right", scene.home["right"])
        r = plan_joint_path(ps.world, robots, start, goal, lower, upper, settings, checker=ps.fast)
        results.append(r)
        if r.ok:
            dense_ok.append(path_valid(ps.world, robots, r.path, step_rad=0.001, margin_m=0.0))
            lengths.append(float(np.sum(np.linalg.norm(np.diff(r.path, axis=0), axis=1))))
        bar.update(1)
    return _stats(results, dense_ok, lengths)


def _check_rate(scene, checker, seconds: float = 1.0) -> float:
    rng = np.random.default_rng(1)
    arm = scene.arms["left"]
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        a, b = rng.uniform(arm.lower, arm.upper) * 0.5, rng.uniform(arm.lower, arm.upper) * 0.5
        for f in np.linspace(0, 1, 20):
            checker.is_valid({"left": a + (b - a) * f})
            n += 1
    return n / (time.perf_counter() - t0)


def _ruckig_rate(scene, n: int = 2000) -> float:
    rng = np.random.default_rng(2)
    arm = scene.arms["left"]
    limits = arm_limits([arm])
    pairs = [(rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)) for _ in range(n)]
    t0 = time.perf_counter()
    for a, b in pairs:
        time_parametrise([a, b], limits)
    return (time.perf_counter() - t0) / n * 1e6


def _tracking_error(scene, queries) -> float:
    """Largest joint tracking error (deg) while executing planned moves in the simulation."""
    worst = 0.0
    for _, start, goal in queries:
        for q in (start, goal):
            move = MoveArmToJoints("bench move", scene, "left", q)
            ctx = TaskContext(scene.world, scene, {}, 0, np.random.default_rng(0))
            tick_until_done(move, ctx, scene.world.sim_time + 30.0)
            worst = max(worst, move.tracking_error_rad)
    return float(np.degrees(worst))


def format_report(r: dict) -> str:
    lines = [f"{r['queries']} queries, budget {r['budget_s']:g} s per query",
             "planner/checker    family       success  median ms   p95 ms  path rad  dense valid"]
    for planner, families in r["planners"].items():
        for family, s in families.items():
            fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
            lines.append(f"{planner:<18} {family:<11} {100 * s['success_rate']:7.0f}% {fmt(s['median_ms'], '10.1f')}"
                         f" {fmt(s['p95_ms'], '8.1f')} {fmt(s['path_length'], '9.2f')} "
                         f"{fmt(s['dense_valid_fraction'], '12.2f')}")
    rates = ", ".join(f"{k} {v:.0f}" for k, v in r["checks_per_s"].items())
    lines.append(f"collision checks per second (along edges): {rates}")
    lines.append(f"ruckig per 6-DOF segment: {r['ruckig_us_per_segment']:.1f} us")
    lines.append(f"largest joint tracking error executing planned moves: {r['tracking_error_deg']:.3f} deg")
    return "\n".join(lines)
