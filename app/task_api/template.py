"""The task file `run.py new-task NAME` writes: a commented task that runs as is."""
from __future__ import annotations

import re
from pathlib import Path

NAME_PATTERN = re.compile(r"[a-z][a-z0-9_]*\Z")

TEMPLATE = '''"""{name}: the left gripper picks a small box off the table and lifts it.

Written by `run.py new-task {name}`; run it with
    python run.py --task-file {file} --seed 1
and change it into your own task. The trial's lifecycle: scene_config(conditions)
-> the scene is built -> setup(ctx) -> build_tree(ctx) -> the tree is ticked at
60 Hz between physics steps until it succeeds, fails or time_limit_s runs out ->
judge(ctx), which runs even when the tree failed and must read simulator state.
"""
import py_trees

from app.behaviours import PickObject, WaitSim
from app.task_api import Box, Condition, Task, Verdict

SIDE = "left"


class {class_name}(Task):
    name = "{name}"
    description = "The left gripper picks a small box off the table and lifts it."
    # Conditions: fixed with --set NAME=VALUE; randomise=True ones are drawn per seed.
    conditions = (
        Condition("box_size_m", 0.04, 0.02, 0.08, "m", doc="edge of the cube"),
        Condition("box_x", 0.45, 0.40, 0.50, "m", randomise=True, doc="where the box stands, world x"),
    )
    time_limit_s = 15.0  # simulated seconds

    def setup(self, ctx):
        # Props: a spec (Box, Cylinder, Sphere, Mesh) placed by name. The planner avoids
        # it, motions may name it in may_touch, and ctx.scene.props["box"] finds it again.
        size = ctx.conditions["box_size_m"]
        box = Box((size, size, size), mass_kg=0.05, friction=0.8)
        self.box = ctx.scene.add_prop("box", box, ctx.scene.on_table(box, ctx.conditions["box_x"], 0.15))
        # A signal: sampled through the trial, read by the judge, kept with --signals.
        ctx.record("box_height_m", lambda: self.box.lowest_point_z() - ctx.scene.table_top_z, every_s=0.1)

    def build_tree(self, ctx):
        return py_trees.composites.Sequence("{name}", memory=True, children=[
            # open, above the box, down round it, close (Ab/Ad), Holding, lift 10 cm
            PickObject("pick the box", ctx.scene, SIDE, self.box),
            WaitSim("hold it up", ctx.world, 1.0),
        ])

    def judge(self, ctx):
        # From simulator state only: the box's height and the gripper's contacts.
        height = self.box.lowest_point_z() - ctx.scene.table_top_z
        held = ctx.scene.grippers[SIDE].holds(self.box)  # both fingers touch it
        metrics = {{"box_height_m": height, "highest_m": ctx.signals["box_height_m"].max(), "held": held}}
        return Verdict(held and height > 0.05, metrics)
'''


def write_template(name: str, path: Path) -> None:
    """Write the template task called `name` to `path` (which must not exist)."""
    class_name = "".join(part.capitalize() for part in name.split("_") if part) or "MyTask"
    path.write_text(TEMPLATE.format(name=name, class_name=class_name, file=path.name))
