"""Agent kinds by entry point: mobman's own, a module:Class path, and a package of one's own."""

from __future__ import annotations

import os
import shutil
import sys

import pytest

from agents.errors import InvalidValueError, UnknownNameError
from agents.robot.sa import SA
from agents.runtime import Swarm, SwarmSpec
from agents.runtime.registry import agent_class, kinds
from agents.runtime.testing import EchoAgent
from tests.conftest import ROOT

EXAMPLE = ROOT / "docs" / "examples" / "my_robot"


def test_mobman_registers_its_agents_and_doubles():
    assert set(kinds()) >= {"sa", "hmra", "hara", "vsa", "lmra", "lara", "sim", "echo", "idle"}
    assert agent_class("sa") is SA
    assert agent_class("agents.runtime.testing:EchoAgent") is EchoAgent


def test_an_unknown_kind_lists_the_known_ones():
    with pytest.raises(UnknownNameError, match=r"unknown agent kind 'nosuch'; known: echo, hara"):
        agent_class("nosuch")
    with pytest.raises(InvalidValueError, match="is not an Agent subclass"):
        agent_class("agents.runtime.keys:Key")
    with pytest.raises(InvalidValueError, match="cannot load agents.nowhere:X"):
        agent_class("agents.nowhere:X")


def test_a_package_of_ones_own_registers_its_agent_the_same_way(tmp_path, monkeypatch):
    """docs/runtime.md's example: an entry point in a dist-info, then ``kind: greeter``."""
    shutil.copy(EXAMPLE / "greeter.py", tmp_path / "greeter.py")
    info = tmp_path / "my_robot-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-robot\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[mobman.agents]\ngreeter = greeter:Greeter\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path), *sys.path]))
    kinds.cache_clear()
    try:
        from greeter import Greet, Greeting

        spec = SwarmSpec.model_validate(
            {"robot": "mine", "agents": [{"name": "hello", "kind": "greeter"}]}
        )
        path = tmp_path / "swarm.yaml"
        path.write_text(spec.model_dump_json())
        with Swarm(spec, path) as swarm:
            assert swarm.summary.alive_after is not None, swarm.summary
            assert swarm.bus is not None
            reply = swarm.bus.ask("hello", Greet(name="mobman"), 10.0)
        assert reply.content == Greeting(text="hello, mobman")
    finally:
        kinds.cache_clear()
