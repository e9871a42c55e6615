"""One trial: build the scene, tick the task's tree against physics, judge.

The tree ticks once per control period (60 Hz, `WorldConfig.control_dt`), each tick
followed by that period's physics steps, until the root returns SUCCESS or FAILURE
or the task's simulated time limit runs out (status `timeout`). Any exception or an
unhealthy simulation (NaN, exploding bodies) ends the trial with status `error`;
it never escapes `run_trial`.
"""
from __future__ import annotations

import contextlib
import sys
import time
import traceback
from typing import Callable

import py_trees
from py_trees.common import Status
from tqdm import tqdm

from app.native_output import silenced
from app.sim.health import PhysicsError, check_health
from app.scene import SceneConfig, build_scene
from app.sim.video import VideoRecorder
from app.sim.world import World, WorldConfig
from app.task_api.conditions import resolve
from app.task_api.task import TaskContext
from app.trials.records import TrialRecord
from app.trials.registry import TaskRef
from app.trials.seeding import seed_everything

HEALTH_CHECK_PERIOD_S = 0.1


def run_trial(ref: TaskRef, seed: int, overrides: dict | None = None, gui: bool = False,
              debug_dir: str | None = None, video: str | None = None,
              scene_patch: Callable[[SceneConfig], SceneConfig] | None = None,
              signals: bool = False, verbose: bool = False, progress: bool = False,
              video_view: str = "both") -> TrialRecord:
    """`signals`: keep the series the task recorded (`ctx.record`) in the record.
    `verbose`: let PyBullet's GUI print its chatter (threads, OpenGL versions: ~50 lines)
    to stdout; otherwise stdout is silenced while the GUI runs. `progress`: a bar of
    simulated time on stderr (a terminal only). `scene_patch` rewrites the task's scene
    config (benchmarks compare engine settings with it). `video_view`: see app/sim/video.py."""
    quiet = silenced((1,)) if gui and not verbose else contextlib.nullcontext()
    with quiet:
        return _run_trial(ref, seed, overrides, gui, debug_dir, video, scene_patch, signals, progress, video_view)


def _run_trial(ref, seed, overrides, gui, debug_dir, video, scene_patch, signals, progress,
               video_view) -> TrialRecord:
    wall_start = time.perf_counter()
    record = TrialRecord(task=ref.name or str(ref.file), seed=seed, status="error", success=False)
    world = recorder = ctx = None
    try:
        task_class = ref.load()
        record.task = task_class.name
        task = task_class()
        streams = seed_everything(seed)
        conditions = resolve(task.conditions, overrides or {}, streams.conditions)
        record.conditions = conditions
        world = World(WorldConfig(gui=gui))
        scene_config = task.scene_config(conditions)
        if scene_patch is not None:
            scene_config = scene_patch(scene_config)
        scene = build_scene(world, scene_config, rng=streams.sensors)
        ctx = TaskContext(world, scene, conditions, seed, streams.task, debug_dir)
        task.setup(ctx)
        if video:
            recorder = VideoRecorder(scene, video, view=video_view)
            world.add_period_hook(recorder.sample)
        py_trees.blackboard.Blackboard.clear()  # nothing leaks between trials in one process
        root = task.build_tree(ctx)
        status = tick_until_done(root, ctx, task.time_limit_s, realtime=gui, progress=progress)
        verdict = task.judge(ctx)
        record.metrics = dict(verdict.metrics)
        record.success = bool(verdict.success) and status == "success"
        record.status = status if status != "success" or record.success else "failure"
        record.detail = _explain(root) if status != "success" else None
        if status == "success" and not record.success:
            record.detail = "the tree finished but the judge found the task not done"
    except Exception as e:  # any failure inside a trial becomes that trial's error record
        record.status, record.success = "error", False
        record.error = describe_exception(e)
    finally:
        if recorder is not None:
            recorder.close()
        if signals and ctx is not None:
            record.signals = ctx.recorder.to_dict()
        if world is not None:
            record.sim_time_s = world.sim_time
            world.close()
        record.wall_time_s = time.perf_counter() - wall_start
    return record


def tick_until_done(root: py_trees.behaviour.Behaviour, ctx: TaskContext, time_limit_s: float,
                    realtime: bool = False, progress: bool = False) -> str:
    """Tick `root` at the control rate; 'success', 'failure' or 'timeout'.
    `progress`: a bar of simulated time and the running step on stderr (a terminal only)."""
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup(timeout=15.0)
    with tqdm(total=time_limit_s, unit="sim s", file=sys.stderr, disable=None if progress else True,
              bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} sim s [{elapsed}]{postfix}", mininterval=0.5,
              leave=False) as bar:
        return _tick_loop(root, tree, ctx, time_limit_s, realtime, bar)


def _tick_loop(root, tree, ctx, time_limit_s: float, realtime: bool, bar) -> str:
    world = ctx.world
    next_check = HEALTH_CHECK_PERIOD_S
    wall0 = time.perf_counter()
    shown = None
    while True:
        # tick_once, not tree.tick(): the tree's visitor pass walks every node each
        # tick, which costs as much as the physics of this scene (run.py bench sim).
        root.tick_once()
        if root.status == Status.SUCCESS:
            return "success"
        if root.status == Status.FAILURE:
            return "failure"
        if world.sim_time >= time_limit_s:
            tree.interrupt()
            return "timeout"
        world.step_control_period()
        if not bar.disable:
            bar.update(world.config.control_dt)
            tip = root.tip()
            if tip is not None and tip.name != shown:
                shown = tip.name
                bar.set_postfix_str(shown, refresh=False)
        if world.sim_time >= next_check:
            check_health(ctx.scene)
            next_check += HEALTH_CHECK_PERIOD_S
        if realtime:  # in the GUI, play at wall-clock speed so a person can watch
            ctx.scene.prepare_render()
            lag = world.sim_time - (time.perf_counter() - wall0)
            if lag > 0:
                time.sleep(lag)


def _explain(root: py_trees.behaviour.Behaviour) -> str | None:
    """Which leaf failed (or was still running), with its feedback message."""
    leaves = [b for b in root.iterate() if not b.children]
    for wanted in (Status.FAILURE, Status.RUNNING):
        for leaf in leaves:
            if leaf.status == wanted:
                what = "failed" if wanted == Status.FAILURE else "was running"
                return f"{leaf.name} {what}" + (f": {leaf.feedback_message}" if leaf.feedback_message else "")
    return None


def describe_exception(e: BaseException) -> str:
    if isinstance(e, PhysicsError):
        return f"PhysicsError: {e}"
    frames = traceback.extract_tb(e.__traceback__)
    where = f" (at {frames[-1].filename}:{frames[-1].lineno})" if frames else ""
    return f"{type(e).__name__}: {e}{where}"
