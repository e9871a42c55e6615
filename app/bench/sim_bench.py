"""`run.py bench sim`: what the app's control loop costs on top of the physics.

Same scene, same run: both arms sweep back and forth between reach targets and
home. Three loops over the same number of steps, each from the same saved state:
- bare: `stepSimulation` only (arm goals commanded once beforehand);
- physics: `World.step`, i.e. bare plus the per-step hooks (the grippers' pneumatics
  and torque law, which are part of the simulated robot, not of the controller);
- app: the real trial loop (`tick_until_done`: tree ticks at the control rate,
  trajectory sampling, motor commands, health checks, and `World.step`).
IK and the trajectories are computed before timing (they are one-off costs of a
move, measured by `run.py bench planning`), and played by `FollowTrajectory`. The
`arms` scene has no grippers (the foundation's scene); `full` has both BHG-6.

`towel`: bare `stepSimulation` of the full scene with the arms still, by what the
towel is doing, each in a fresh world, rounds interleaved: no towel; the towel
lying on the table awake (the rest rule off) and asleep (app/sim/towel_rest.py);
falling through the air, touching nothing. The contact-heavy phases (pinched,
lifted, hanging) are timed inside real trials by `run.py bench trial TASK`.
"""
from __future__ import annotations

import dataclasses
import statistics
import time


import py_trees
import pybullet as p

from app.behaviours import FollowTrajectory
from app.behaviours.arm_motion import arm_limits
from app.scene import SceneConfig, build_scene
from app.sim.towel import TowelConfig
from app.sim.world import World, WorldConfig
from app.task_api.conditions import resolve
from app.task_api.task import TaskContext
from app.trials.runner import tick_until_done
from app.trials.seeding import seed_everything
from planners.trajectory import time_parametrise
from tasks.reach import Reach, flange_target

SWEEPS = 3
SCENES = {"arms": dataclasses.replace(SceneConfig(), gripper=None), "full": SceneConfig()}


def _sweep_tree(scene, goals) -> py_trees.behaviour.Behaviour:
    per_arm = []
    for side, arm in scene.arms.items():
        limits = arm_limits([arm])
        out = time_parametrise([scene.home[side], goals[side]], limits)
        back = time_parametrise([goals[side], scene.home[side]], limits)
        moves = []
        for i in range(SWEEPS):
            moves += [FollowTrajectory(f"{side} out {i}", scene, [side], out),
                      FollowTrajectory(f"{side} home {i}", scene, [side], back)]
        per_arm.append(py_trees.composites.Sequence(f"{side} sweeps", memory=True, children=moves))
    return py_trees.composites.Parallel("both", policy=py_trees.common.ParallelPolicy.SuccessOnAll(),
                                        children=per_arm)


def _time_loop(loop, steps: int) -> float:
    t0 = time.perf_counter()
    loop(steps)
    return (time.perf_counter() - t0) / steps * 1e6


def bench_scene(config: SceneConfig, repeats: int) -> dict:
    world = World()
    streams = seed_everything(0)
    conditions = resolve(Reach.conditions, {}, streams.conditions)
    scene = build_scene(world, config)
    goals = {side: arm.solve_ik(flange_target(conditions, side)) for side, arm in scene.arms.items()}
    ctx = TaskContext(world, scene, conditions, 0, streams.task)
    start_state = p.saveState(physicsClientId=world.cid)
    cid = world.cid

    def bare(steps):
        for _ in range(steps):
            p.stepSimulation(physicsClientId=cid)

    def physics(steps):
        for _ in range(steps):
            world.step()

    def restore_and_command():
        p.restoreState(start_state, physicsClientId=cid)
        for side, arm in scene.arms.items():
            arm.command(goals[side])

    app_us, bare_us, physics_us, steps = [], [], [], 0
    for _ in range(repeats):
        p.restoreState(start_state, physicsClientId=cid)
        step0 = world.step_count
        t0 = time.perf_counter()
        status = tick_until_done(_sweep_tree(scene, goals), ctx, time_limit_s=world.sim_time + 120.0)
        elapsed = time.perf_counter() - t0
        steps = world.step_count - step0
        if status != "success":
            raise RuntimeError(f"benchmark motion did not complete ({status})")
        app_us.append(elapsed / steps * 1e6)
        restore_and_command()
        bare_us.append(_time_loop(bare, steps))
        restore_and_command()
        physics_us.append(_time_loop(physics, steps))
    world.close()
    app, bare_med, phys = (statistics.median(v) for v in (app_us, bare_us, physics_us))
    return {"grippers": len(scene.grippers), "steps_per_round": steps, "bare_step_us": bare_med,
            "physics_step_us": phys, "app_step_us": app, "ratio": app / bare_med,
            "ratio_to_physics": app / phys, "realtime_factor": world.config.physics_dt / (app * 1e-6)}


def run_sim_bench(repeats: int = 3, scenes=("arms", "full")) -> dict:
    world_config = WorldConfig()
    return {"physics_hz": round(1.0 / world_config.physics_dt), "control_hz": round(1.0 / world_config.control_dt),
            "rounds": repeats, "scenes": {name: bench_scene(SCENES[name], repeats) for name in scenes}}


def format_report(r: dict) -> str:
    lines = [f"physics {r['physics_hz']} Hz, control {r['control_hz']} Hz, median of {r['rounds']} rounds; us per step",
             "scene  grippers  bare step  physics  app loop  app/bare  app/physics  real-time"]
    for name, s in r["scenes"].items():
        lines.append(f"{name:<6} {s['grippers']:>8} {s['bare_step_us']:10.1f} {s['physics_step_us']:8.1f}"
                     f" {s['app_step_us']:9.1f} {s['ratio']:9.3f} {s['ratio_to_physics']:12.3f}"
                     f" {s['realtime_factor']:8.1f}x")
    return "\n".join(lines)


TOWEL_CASES = {
    "no towel": SceneConfig(),
    "on table, awake": SceneConfig(towel=TowelConfig(), towel_rest=None),
    "on table, asleep": SceneConfig(towel=TowelConfig()),
    "in the air": SceneConfig(towel=TowelConfig(drop_height_m=0.5, settle_s=0.0), towel_rest=None),
}
TOWEL_STEPS = 96  # 0.2 s: the falling towel stays clear of the table (it falls 0.2 m)


def _towel_case_us(config: SceneConfig) -> float:
    world = World()
    scene = build_scene(world, config)
    if scene.towel_rest is not None and not scene.towel_rest.asleep:
        raise RuntimeError("benchmark towel did not fall asleep while settling")
    cid = world.cid
    t0 = time.perf_counter()
    for _ in range(TOWEL_STEPS):
        p.stepSimulation(physicsClientId=cid)
    us = (time.perf_counter() - t0) / TOWEL_STEPS * 1e6
    falling = config.towel is not None and config.towel.settle_s == 0.0
    if falling and p.getContactPoints(bodyA=scene.towel.body, physicsClientId=cid):
        raise RuntimeError("the falling benchmark towel touched something")
    world.close()
    return us


def run_towel_bench(repeats: int = 3) -> dict:
    times = {name: [] for name in TOWEL_CASES}
    for _ in range(repeats):
        for name, config in TOWEL_CASES.items():
            times[name].append(_towel_case_us(config))
    return {"physics_hz": round(1.0 / WorldConfig().physics_dt), "rounds": repeats, "steps": TOWEL_STEPS,
            "towel_cases": {n: {"median_us": statistics.median(v), "min_us": min(v), "max_us": max(v)}
                            for n, v in times.items()}}


def format_towel_report(r: dict) -> str:
    base = r["towel_cases"]["no towel"]["median_us"]
    lines = [f"towel scene, bare stepSimulation at {r['physics_hz']} Hz, {r['steps']} steps, "
             f"median of {r['rounds']} rounds (min-max); us per step",
             "case                 median        min-max   x no towel"]
    for name, c in r["towel_cases"].items():
        lines.append(f"{name:<18} {c['median_us']:8.1f} {c['min_us']:8.1f}-{c['max_us']:<8.1f} {c['median_us'] / base:8.1f}")
    return "\n".join(lines)
