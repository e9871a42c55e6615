"""Everything a task file needs: `from app.task_api import Task, Condition, Verdict`,
and the prop specs `Box`, `Cylinder`, `Sphere`, `Mesh` for `ctx.scene.add_prop`."""
from app.sim.props import Box, Cylinder, Mesh, Prop, Sphere
from app.task_api.conditions import Condition
from app.task_api.task import Task, TaskContext, Verdict

__all__ = ["Box", "Condition", "Cylinder", "Mesh", "Prop", "Sphere", "Task", "TaskContext", "Verdict"]
