import pytest

from app.trials.registry import TaskLoadError, builtin_task, builtin_tasks, load_task_file
from conftest import DATA


def test_builtin_tasks_are_registered_with_descriptions():
    tasks = builtin_tasks()
    assert "reach" in tasks
    assert all(cls.description for cls in tasks.values())


def test_unknown_task_lists_the_available_ones():
    with pytest.raises(TaskLoadError, match=r"unknown task 'nope' \(available: .*reach"):
        builtin_task("nope")


def test_user_task_file_loads():
    assert load_task_file(str(DATA / "flaky_task.py")).name == "flaky"


@pytest.mark.parametrize("file, message", [
    ("broken_syntax_task.py", r"broken_syntax_task.py:6: syntax error"),
    ("incomplete_task.py", r"task class Incomplete is missing: judge"),
    ("no_task.py", r"defines no task"),
    ("raises_on_import_task.py", r"raises_on_import_task.py:3: NameError while loading"),
    ("does_not_exist.py", r"task file not found"),
])
def test_broken_task_files_are_reported_in_one_line(file, message):
    with pytest.raises(TaskLoadError, match=message) as caught:
        load_task_file(str(DATA / file))
    assert "\n" not in str(caught.value)


def _task_source(*classes: str, alias: str = "") -> str:
    body = "from app.task_api import Task, Verdict\n"
    for name in classes:
        body += (f"\n\nclass {name}(Task):\n    name = '{name.lower()}'\n    description = 'd'\n"
                 "    def build_tree(self, ctx): pass\n    def judge(self, ctx): return Verdict(True)\n")
    return body + (f"\nTASK = {alias}\n" if alias else "")


def test_a_task_class_bound_to_a_second_name_is_still_one_task(tmp_path):
    file = tmp_path / "aliased_task.py"
    file.write_text(_task_source("Mine", alias="Mine"))
    assert load_task_file(str(file)).name == "mine"


def test_two_task_classes_in_one_file_are_refused(tmp_path):
    file = tmp_path / "two_tasks.py"
    file.write_text(_task_source("First", "Second"))
    with pytest.raises(TaskLoadError, match=r"defines several tasks \(First, Second\)"):
        load_task_file(str(file))
