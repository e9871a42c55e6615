from app.task_api import Task

missing = undefined_name + 1
