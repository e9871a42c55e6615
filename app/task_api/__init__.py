"""Everything a task file needs: `from app.task_api import Task, Condition, Verdict`."""
from app.task_api.conditions import Condition
from app.task_api.task import Task, TaskContext, Verdict

__all__ = ["Condition", "Task", "TaskContext", "Verdict"]
