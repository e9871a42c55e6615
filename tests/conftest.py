import os
import subprocess
import sys
from pathlib import Path

import pytest

from app.scene import build_scene
from app.sim.world import World

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """`python run.py ARGS` as a user would type it, from the project root."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}  # headless, as in CI
    return subprocess.run([sys.executable, "run.py", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, env=env)


def tick(world, node, seconds: float = 8.0):
    """Tick a behaviour at the control rate, physics in between, for up to `seconds`
    of simulated time; returns its final status."""
    from py_trees.common import Status
    node.setup_with_descendants()
    end = world.sim_time + seconds
    while world.sim_time < end:
        node.tick_once()
        if node.status != Status.RUNNING:
            return node.status
        world.step_control_period()
    return node.status


@pytest.fixture
def world():
    w = World()
    yield w
    w.close()


@pytest.fixture(scope="module")
def scene():
    w = World()
    yield build_scene(w)
    w.close()


@pytest.fixture(scope="module")
def wall_scene():
    """The dual-arm scene with a 27 cm wall across the table at x = 0.40 m, added
    after the planning scene (and its fast checker) was built: (scene, planning scene)."""
    from app.sim.props import Box
    from planners.planning_scene import planning_scene
    w = World()
    scene = build_scene(w)
    ps = planning_scene(scene)
    wall = Box((0.01, 0.90, 0.27), fixed=True)
    scene.add_prop("wall", wall, scene.on_table(wall, 0.40, 0.0))
    ps.sync()
    yield scene, ps
    w.close()
