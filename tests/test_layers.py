"""House rules a linter cannot see: layers point one way; only agents/bus.py imports zenoh."""

import ast

from tests.conftest import ROOT


def imported_modules(path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_kinematics_imports_no_agents_and_no_zenoh():
    for path in (ROOT / "kinematics").rglob("*.py"):
        assert not imported_modules(path) & {"agents", "zenoh", "typer", "rich"}, path


def test_only_bus_imports_zenoh():
    for path in ROOT.glob("agents/**/*.py"):
        if path.relative_to(ROOT).as_posix() != "agents/runtime/bus/_base.py":
            assert "zenoh" not in imported_modules(path), path
