"""A task that goes wrong on purpose, by seed: 1 raises, 2 kills its process, 3 explodes,
9 hangs (wall-clock time passes, simulated time does not)."""
import os
import time

import py_trees
import pybullet as p
from py_trees.common import Status

from app.sim.props import Sphere
from app.task_api import Task, Verdict


class Misbehave(py_trees.behaviour.Behaviour):
    def __init__(self, ctx):
        super().__init__("misbehave")
        self.ctx = ctx

    def update(self):
        seed = self.ctx.seed
        if seed == 1:
            raise RuntimeError("deliberate failure in seed 1")
        if seed == 2:
            os._exit(7)  # the worker process dies without reporting
        if seed == 3:
            ball = self.ctx.scene.props["ball"]
            p.resetBaseVelocity(ball.body, [1e4, 0, 0], physicsClientId=self.ctx.world.cid)
            return Status.RUNNING
        if seed == 9:
            time.sleep(3600)
        return Status.SUCCESS


class Flaky(Task):
    name = "flaky"
    description = "Misbehaves on purpose for seeds 1-3; succeeds otherwise."
    time_limit_s = 2.0

    def setup(self, ctx):
        ctx.scene.add_prop("ball", Sphere(0.02, mass_kg=0.05), (0.45, 0, 0.9))

    def build_tree(self, ctx):
        return Misbehave(ctx)

    def judge(self, ctx):
        return Verdict(True, {"seed_squared": float(ctx.seed**2)})
