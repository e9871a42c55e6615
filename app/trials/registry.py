"""Finding tasks: the built-in ones in `tasks/`, and users' task files.

A task is referred to by a `TaskRef` (a built-in name, or a file path), which is
what crosses to worker processes: each worker loads the task itself.
"""
from __future__ import annotations

import importlib
import importlib.util
import inspect
import pkgutil
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

import tasks as builtin_package
from app.task_api.conditions import ConditionError
from app.task_api.task import Task, missing_parts

RESERVED_NAMES = {"bench", "experiment", "new-task"}  # CLI sub-commands


class TaskLoadError(Exception):
    """A task cannot be found or loaded; the message is one line for the user."""


@dataclass(frozen=True)
class TaskRef:
    name: str | None = None
    file: str | None = None

    def load(self) -> type[Task]:
        return load_task_file(self.file) if self.file else builtin_task(self.name)


def builtin_tasks() -> dict[str, type[Task]]:
    found: dict[str, type[Task]] = {}
    for info in sorted(pkgutil.iter_modules(builtin_package.__path__), key=lambda i: i.name):
        module = importlib.import_module(f"{builtin_package.__name__}.{info.name}")
        for cls in _task_classes(module):
            found[cls.name] = cls
    return found


def builtin_task(name: str) -> type[Task]:
    available = builtin_tasks()
    if name not in available:
        raise TaskLoadError(f"unknown task '{name}' (available: {', '.join(sorted(available))})")
    return available[name]


def _task_classes(module) -> list[type[Task]]:
    """The Task subclasses a module defines, each once (`TASK = MyTask` is still one task)."""
    found = [obj for _, obj in inspect.getmembers(module, inspect.isclass)
             if issubclass(obj, Task) and obj is not Task and obj.__module__ == module.__name__]
    return list(dict.fromkeys(found))


def load_task_file(path: str) -> type[Task]:
    file = Path(path)
    if not file.is_file():
        raise TaskLoadError(f"task file not found: {path}")
    module_name = f"user_task_{abs(hash(str(file.resolve())))}"
    spec = importlib.util.spec_from_file_location(module_name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # dataclasses and pickling look modules up here
    try:
        spec.loader.exec_module(module)
    except SyntaxError as e:
        raise TaskLoadError(f"{path}:{e.lineno}: syntax error: {e.msg}") from None
    except Exception as e:  # a user's file may raise anything while importing
        line = _line_in(file, e)
        raise TaskLoadError(f"{path}{line}: {type(e).__name__} while loading: {e}") from None
    classes = _task_classes(module)
    if not classes:
        raise TaskLoadError(f"{path}: defines no task (a subclass of app.task_api.Task)")
    if len(classes) > 1:
        names = ", ".join(c.__name__ for c in classes)
        raise TaskLoadError(f"{path}: defines several tasks ({names}); keep one per file")
    cls = classes[0]
    missing = missing_parts(cls)
    if missing:
        raise TaskLoadError(f"{path}: task class {cls.__name__} is missing: {', '.join(missing)}")
    if cls.name in RESERVED_NAMES:
        raise TaskLoadError(f"{path}: task name '{cls.name}' is reserved for a run.py command")
    try:
        for condition in cls.conditions:
            condition.validate_declaration()
    except (ConditionError, AttributeError, TypeError) as e:
        raise TaskLoadError(f"{path}: {e}") from None
    return cls


def _line_in(file: Path, error: BaseException) -> str:
    """':LINE' of the deepest traceback frame inside `file`, or ''."""
    target = str(file.resolve())
    lines = [f.lineno for f in traceback.extract_tb(error.__traceback__)
             if Path(f.filename).resolve().as_posix() == Path(target).as_posix()]
    return f":{lines[-1]}" if lines else ""
