"""`run.py bench sim`: what the app's control loop costs on top of bare physics.

Same scene, same run: both arms sweep back and forth between reach targets and
home. The app side is the real trial loop (`tick_until_done`: tree ticks at the
control rate, trajectory sampling, motor commands, health checks, physics steps).
The bare side restores the same start state, commands the same goals once, and
calls only `stepSimulation` for the same number of steps. IK is solved before
timing: it is a one-off per move, not a cost of the control loop.
"""
from __future__ import annotations

import statistics
import time

import py_trees
import pybullet as p

from app.behaviours import MoveArmToJoints
from app.sim.scene import build_scene
from app.sim.world import World
from app.task_api.conditions import resolve
from app.task_api.task import TaskContext
from app.trials.runner import tick_until_done
from app.trials.seeding import seed_everything
from tasks.reach import Reach, flange_target

SWEEPS = 3


def _sweep_tree(scene, goals) -> py_trees.behaviour.Behaviour:
    per_arm = []
    for side, arm in scene.arms.items():
        moves = []
        for i in range(SWEEPS):
            moves += [MoveArmToJoints(f"{side} out {i}", arm, goals[side]),
                      MoveArmToJoints(f"{side} home {i}", arm, scene.home[side])]
        per_arm.append(py_trees.composites.Sequence(f"{side} sweeps", memory=True, children=moves))
    return py_trees.composites.Parallel("both", policy=py_trees.common.ParallelPolicy.SuccessOnAll(),
                                        children=per_arm)


def run_sim_bench(repeats: int = 3) -> dict:
    world = World()
    streams = seed_everything(0)
    conditions = resolve(Reach.conditions, {}, streams.conditions)
    scene = build_scene(world)
    goals = {side: arm.solve_ik(flange_target(conditions, side)) for side, arm in scene.arms.items()}
    ctx = TaskContext(world, scene, conditions, 0, streams.task)
    start_state = p.saveState(physicsClientId=world.cid)
    app_us, bare_us, steps = [], [], 0
    for _ in range(repeats):
        p.restoreState(start_state, physicsClientId=world.cid)
        tree = _sweep_tree(scene, goals)
        step0 = world.step_count
        t0 = time.perf_counter()
        status = tick_until_done(tree, ctx, time_limit_s=world.sim_time + 120.0)
        elapsed = time.perf_counter() - t0
        steps = world.step_count - step0
        if status != "success":
            raise RuntimeError(f"benchmark motion did not complete ({status})")
        app_us.append(elapsed / steps * 1e6)

        p.restoreState(start_state, physicsClientId=world.cid)
        for side, arm in scene.arms.items():
            arm.command(goals[side])
        t0 = time.perf_counter()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=world.cid)
        bare_us.append((time.perf_counter() - t0) / steps * 1e6)
    world.close()
    app, bare = statistics.median(app_us), statistics.median(bare_us)
    return {
        "physics_hz": round(1.0 / world.config.physics_dt),
        "control_hz": round(1.0 / world.config.control_dt),
        "steps_per_round": steps,
        "rounds": repeats,
        "bare_step_us": bare,
        "app_step_us": app,
        "ratio": app / bare,
        "realtime_factor": world.config.physics_dt / (app * 1e-6),
    }


def format_report(r: dict) -> str:
    return (f"scene: dual-arm table, physics {r['physics_hz']} Hz, control {r['control_hz']} Hz, "
            f"{r['steps_per_round']} steps x {r['rounds']} rounds (median)\n"
            f"bare stepSimulation : {r['bare_step_us']:8.1f} us/step\n"
            f"app control loop    : {r['app_step_us']:8.1f} us/step\n"
            f"ratio app/bare      : {r['ratio']:8.3f}\n"
            f"real-time factor    : {r['realtime_factor']:8.1f}x")
