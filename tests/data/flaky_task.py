"""A task that goes wrong on purpose, by seed: 1 raises, 2 kills its process, 3 explodes."""
import os

import py_trees
import pybullet as p
from py_trees.common import Status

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
            ball = self.ctx.scene.dynamic_bodies[0]
            p.resetBaseVelocity(ball, [1e4, 0, 0], physicsClientId=self.ctx.world.cid)
            return Status.RUNNING
        return Status.SUCCESS


class Flaky(Task):
    name = "flaky"
    description = "Misbehaves on purpose for seeds 1-3; succeeds otherwise."
    time_limit_s = 2.0

    def setup(self, ctx):
        cid = ctx.world.cid
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.02, physicsClientId=cid)
        ball = p.createMultiBody(0.05, shape, -1, [0.45, 0, 0.9], physicsClientId=cid)
        ctx.scene.dynamic_bodies.append(ball)

    def build_tree(self, ctx):
        return Misbehave(ctx)

    def judge(self, ctx):
        return Verdict(True, {"seed_squared": float(ctx.seed**2)})
