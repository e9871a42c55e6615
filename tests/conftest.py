import subprocess
import sys
from pathlib import Path

import pytest

from app.sim.scene import build_scene
from app.sim.world import World

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """`python run.py ARGS` as a user would type it, from the project root."""
    return subprocess.run([sys.executable, "run.py", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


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
