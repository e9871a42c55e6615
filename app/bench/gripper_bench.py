"""`run.py bench gripper`: per-step cost of both grippers' pneumatics and torque law.

Full dual-arm scene, arms holding still, grippers regulating a grasp posture. Times
(a) the bare `stepSimulation`, (b) the gripper system's per-step work alone (joint
state read, control board, chamber dynamics, torque law, TORQUE_CONTROL write), and
(c) the board's share of (b).
"""
from __future__ import annotations

import statistics
import time

import pybullet as p

from app.gripper.modes import AbAd
from app.scene import build_scene
from app.sim.world import World


def _per_call_us(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def run_gripper_bench(steps: int = 4000, repeats: int = 3) -> dict:
    world = World()
    scene = build_scene(world)
    for gripper in scene.grippers.values():
        gripper.command(AbAd(30, 5, 40))
    world.run_for(1.0)
    system = next(iter(scene.grippers.values())).system
    volumes = system.actuation.chamber_volumes(system.actuation.rest)
    cid = world.cid
    bare, hooks, board = [], [], []
    for _ in range(repeats):
        bare.append(_per_call_us(lambda: p.stepSimulation(physicsClientId=cid), steps))
        hooks.append(_per_call_us(system.step, steps))
        board.append(_per_call_us(lambda: system.board.step(volumes), steps))
    world.close()
    bare_us, system_us, board_us = (statistics.median(v) for v in (bare, hooks, board))
    return {"grippers": len(scene.grippers), "chambers": len(system.board.pressure_abs),
            "bare_step_us": bare_us, "gripper_step_us": system_us, "board_step_us": board_us,
            "gripper_over_bare": system_us / bare_us}


def format_report(r: dict) -> str:
    return (f"{r['grippers']} grippers, {r['chambers']} chambers, one control board; us per physics step\n"
            f"bare stepSimulation (full scene) : {r['bare_step_us']:7.1f}\n"
            f"gripper system step (both)       : {r['gripper_step_us']:7.1f}\n"
            f"  of which the control board     : {r['board_step_us']:7.1f}\n"
            f"gripper step / bare step         : {r['gripper_over_bare']:7.3f}")
