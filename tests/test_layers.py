"""House rules a linter cannot see, read from the AST of every module.

- The floors of DESIGN.md ("Layers"): a module imports only its own part of the house and the
  floors below it; parts on the same floor (runtime and control, robot and logs) do not import
  each other. ``agents/__init__.py`` is the package's front door and names the floors only
  lazily, as strings.
- One zenoh importer (``agents/runtime/bus/_zenoh.py``); the command-line libraries only on the
  top floor; kinematics imports none of them.
- Every exception ``agents`` raises is an ``AgentError``: no Python built-in is raised as it is.
- The runtime is domain-free: no agent of the robot is named in its code.

Run alone: ``python3 dev.py test tests/test_layers.py``.
"""

from __future__ import annotations

import ast
import builtins
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import ROOT

# part of the house -> (floor, name); the longest matching prefix decides
PARTS = {
    "kinematics": (0, "kinematics"),
    "agents._lazy": (1, "ground"),
    "agents.errors": (1, "ground"),
    "agents.shipped": (1, "ground"),
    "agents.runtime": (2, "runtime"),
    "agents.control": (2, "control"),
    "agents.robot": (3, "robot"),
    "agents.logs": (3, "logs"),
    "agents.virtual": (4, "virtual"),
    "agents.mission": (5, "mission"),
    "agents.tools": (6, "tools"),
}
FRONT_DOOR = "agents"  # agents/__init__.py
ONLY_IN = {  # third-party import -> the modules (prefixes) that may import it
    "zenoh": ("agents.runtime.bus._zenoh",),
    "typer": ("agents.tools",),
    "rich": ("agents.tools",),
    "prompt_toolkit": ("agents.tools",),
    "matplotlib": ("agents.tools",),
    "mcap": ("agents.logs",),
    "foxglove": ("agents.logs", "agents.mission.view", "agents.tools"),
    "websockets": (),  # the tests' Foxglove client only
}
AGENT_NAMES = {"sa", "hmra", "hara", "vsa", "lmra", "lara"}  # and the simulator's keys, /sim/
BUILTIN_ERRORS = {
    name
    for name, value in vars(builtins).items()
    if isinstance(value, type) and issubclass(value, BaseException)
}


def named_agents(text: str) -> set[str]:
    """The robot's agents a string names: as words, or as chunks of a key (``sim`` only so)."""
    chunks = set(re.split(r"[/\s]+", text))
    return (chunks & AGENT_NAMES) | ({"sim"} & chunks if "/" in text else set())


def modules() -> Iterator[tuple[Path, str]]:
    """Every module of the two import packages, with its dotted name."""
    for top in ("kinematics", "agents"):
        for path in sorted((ROOT / top).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            yield path, ".".join(parts)


def part_of(module: str) -> tuple[int, str] | None:
    """The floor and part of ``module`` (None: not mobman's, or the front door)."""
    best = max(
        (p for p in PARTS if module == p or module.startswith(p + ".")), key=len, default=None
    )
    return None if best is None else PARTS[best]


def imports(path: Path, module: str) -> Iterator[tuple[int, str]]:
    """(line, absolute module) of every import in ``path``, relative ones resolved."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            yield node.lineno, target
            for alias in node.names:  # from agents import shipped: the submodule itself
                yield node.lineno, f"{target}.{alias.name}"


def test_every_module_belongs_to_a_floor():
    homeless = [m for _, m in modules() if m != FRONT_DOOR and part_of(m) is None]
    assert not homeless, f"modules outside every floor of DESIGN.md: {homeless}"


def test_imports_point_down_the_floors():
    wrong = []
    for path, module in modules():
        here = part_of(module)
        if here is None:
            continue
        for line, target in imports(path, module):
            there = part_of(target)
            if there is None or there[1] == here[1]:
                continue
            if there[0] >= here[0]:
                rule = (
                    "a lower floor never imports a higher one"
                    if there[0] > here[0]
                    else "parts of one floor do not import each other"
                )
                wrong.append(
                    f"{path.relative_to(ROOT)}:{line}: imports {target} ({there[1]}, floor "
                    f"{there[0]}) from {here[1]} (floor {here[0]}): {rule}"
                )
    assert not wrong, "\n".join(sorted(set(wrong)))


def test_the_front_door_imports_no_floor_eagerly():
    path = ROOT / "agents" / "__init__.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in tree.body:  # what runs at import time: not the type checker's block
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            continue
        eager = [
            node.module if isinstance(node, ast.ImportFrom) else alias.name
            for alias in getattr(node, "names", [])
            if isinstance(node, ast.Import | ast.ImportFrom)
        ]
        floors = [m for m in eager if m and (part_of(m) or (0, ""))[0] > 1]  # the ground: fine
        assert not floors, f"agents/__init__.py:{node.lineno} imports {floors}; name them lazily"


@pytest.mark.parametrize("library", sorted(ONLY_IN))
def test_libraries_are_imported_where_they_belong(library):
    wrong = []
    for path, module in modules():
        allowed = ONLY_IN[library]
        if any(module == a or module.startswith(a + ".") for a in allowed):
            continue
        for line, target in imports(path, module):
            if target == library or target.startswith(library + "."):
                wrong.append(f"{path.relative_to(ROOT)}:{line}: imports {library}")
    assert not wrong, f"only {ONLY_IN[library]} may import {library}:\n" + "\n".join(wrong)


def test_kinematics_imports_nothing_of_agents():
    wrong = [
        f"{path.relative_to(ROOT)}:{line}: imports {target}"
        for path, module in modules()
        if module.startswith("kinematics")
        for line, target in imports(path, module)
        if target.split(".")[0] == "agents"
    ]
    assert not wrong, "\n".join(wrong)


def test_agents_raise_only_agent_errors():
    wrong = []
    for path, module in modules():
        if not module.startswith("agents"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        lookups = {  # a module's __getattr__ must raise AttributeError: Python's protocol
            id(node)
            for function in ast.walk(tree)
            if isinstance(function, ast.FunctionDef) and function.name == "__getattr__"
            for node in ast.walk(function)
        }
        for node in ast.walk(tree):
            if not isinstance(node, ast.Raise) or node.exc is None or id(node) in lookups:
                continue
            raised = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(raised, ast.Name) and raised.id in BUILTIN_ERRORS:
                wrong.append(f"{path.relative_to(ROOT)}:{node.lineno}: raise {raised.id}")
    assert not wrong, "raise an AgentError subclass (agents/errors.py):\n" + "\n".join(wrong)


def test_the_runtime_names_no_agent_of_the_robot():
    wrong = []
    for path, module in modules():
        if not module.startswith("agents.runtime"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docstrings = {
            id(node.body[0].value)
            for node in ast.walk(tree)
            if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef)
            and node.body
            and isinstance(node.body[0], ast.Expr)
            and isinstance(node.body[0].value, ast.Constant)
        }
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and id(node) not in docstrings
                and named_agents(node.value)
            ):
                wrong.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value!r}")
    assert not wrong, "the runtime knows no agent by name:\n" + "\n".join(wrong)
