"""Data flows one way: a package never imports one above it (README, Layout)."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# package -> packages it must not import (everything above it)
ABOVE = {
    "app/sim": ("app.arm", "app.gripper", "app.scene", "app.perception", "app.behaviours", "app.task_api",
                "app.trials", "app.experiments", "app.bench", "app.cli", "planners", "tasks"),
    "app/arm": ("app.gripper", "app.scene", "app.behaviours", "app.task_api", "app.trials", "planners", "tasks"),
    "app/gripper": ("app.arm", "app.scene", "app.behaviours", "app.task_api", "app.trials", "planners", "tasks"),
    "app/scene": ("app.behaviours", "app.task_api", "app.trials", "app.experiments", "planners", "tasks"),
    "planners": ("app.scene", "app.behaviours", "app.task_api", "app.trials", "app.experiments", "tasks"),
    "app/behaviours": ("app.task_api", "app.trials", "app.experiments", "app.cli", "tasks"),
    "app/task_api": ("app.trials", "app.experiments", "app.cli", "tasks"),
}


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("package", sorted(ABOVE))
def test_package_imports_nothing_above_it(package):
    bad = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for module in imported_modules(path):
            if any(module == up or module.startswith(up + ".") for up in ABOVE[package]):
                bad.append(f"{path.relative_to(ROOT)} imports {module}")
    assert not bad, "; ".join(bad)
