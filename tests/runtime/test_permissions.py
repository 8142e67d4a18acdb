"""Each identity may ask only what its role asks: grants, the table, the receiver's check."""

from __future__ import annotations

from typing import Literal

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agents.errors import InvalidValueError
from agents.mission.file import find_mission, load_mission
from agents.mission.swarm import swarm_for
from agents.runtime import (
    AGENTS,
    OPERATORS,
    Agent,
    Content,
    Envelope,
    Performative,
    Permissions,
    PermissionTable,
    SwarmSpec,
)
from agents.runtime.bus import LocalBus, LocalHub
from agents.runtime.security import TOOLS, access_control, roles_of
from tests.procs import ROOT


class Order(Content):
    kind: Literal["TestOrder"] = "TestOrder"
    what: str = ""


class Worker(Agent):
    """A kind of one's own: its foreman (an agent kind) and operators may give it orders."""

    kind = "test_worker"
    accepts = {Order: ("test_foreman", OPERATORS)}

    def on_setup(self) -> None:
        self.done: list[str] = []
        self.decision.on(Order, lambda _envelope, order: self.done.append(order.what))


class Foreman(Agent):
    kind = "test_foreman"


def grasp_swarm() -> SwarmSpec:
    return swarm_for(load_mission(find_mission("grasp_object")))


def senders(table: PermissionTable, receiver: str, content: str) -> tuple[str, ...]:
    return next(
        (r.senders for r in table.rows if (r.receiver, r.content) == (receiver, content)), ()
    )


def test_a_sender_is_named_by_its_kind_its_identity_or_a_group():
    roster = {"boss": "test_foreman", "w1": "test_worker", "sim": "sim"}
    permissions = Permissions(Worker.grants(), roster)
    assert permissions.permits("boss", "TestOrder")  # its kind is granted
    assert not permissions.permits("w1", "TestOrder")  # an agent, but not a foreman
    assert permissions.permits("repl", "TestOrder") and permissions.permits("view", "TestOrder")
    assert permissions.permits("launcher", "TestOrder")  # it holds every credential anyway
    assert not permissions.permits("recorder", "TestOrder")  # an observer asks nothing
    assert not permissions.permits("stranger", "TestOrder")  # nobody of this swarm
    assert not permissions.permits("boss", "Shutdown") and permissions.permits(
        "launcher", "Shutdown"
    )
    everyone = Permissions({"TestOrder": (AGENTS,)}, roster)
    assert all(everyone.permits(name, "TestOrder") for name in roster)
    assert not any(everyone.permits(tool, "TestOrder") for tool in TOOLS)
    unresolved = Permissions(Worker.grants())  # built by hand: a name is its kind
    assert unresolved.permits("test_foreman", "TestOrder")
    assert not unresolved.permits("boss", "TestOrder")


def test_the_grasp_swarm_grants_each_arrow_of_fig6_to_its_sender_alone():
    table = grasp_swarm().permissions()
    assert senders(table, "hara", "GraspObject") == ("sa",)
    assert senders(table, "hmra", "MoveBase") == ("hara",)
    assert senders(table, "lmra", "MoveTo") == ("hmra", "launcher", "repl", "view")
    for command in ("MoveArm", "OpenGripper", "CloseGripper"):
        assert senders(table, "lara", command) == ("hara", "launcher", "repl", "view")
    assert senders(table, "vsa", "LocateObject") == ("hara",)
    assert senders(table, "sa", "GraspMission") == ("launcher", "repl", "view")
    assert senders(table, "sa", "AbortMission") == ("launcher", "repl", "view")
    for low in ("lmra", "lara"):
        assert senders(table, low, "ProtectiveStop") == ("launcher", "repl", "sa", "view")
    assert {r.senders for r in table.rows if r.content == "Shutdown"} == {("launcher",)}
    assert not any("vsa" in r.senders for r in table.rows)  # VSA only answers
    assert not any("recorder" in r.senders or "replay" in r.senders for r in table.rows)


def test_the_router_opens_only_the_pairs_of_the_table():
    spec = grasp_swarm()
    inboxes = spec.permissions().inboxes()
    assert "lmra" not in inboxes["vsa"] and "lara" not in inboxes["vsa"]
    assert inboxes["vsa"] == {"hara", "launcher", "repl", "view"}  # its requester, status
    assert inboxes["lmra"] >= {"hmra", "sa"}  # replies to its requesters
    for who, peers in inboxes.items():  # a reply goes back the way its request came
        assert all(who in inboxes[peer] for peer in peers)
    rules = access_control(spec.robot, roles_of(spec.clock_owners()), inboxes)
    puts = {r["id"]: r["key_exprs"] for r in rules["rules"] if r["id"].startswith("put ")}
    robot = spec.robot
    assert f"mm/{robot}/lmra/inbox/vsa" not in puts["put vsa"]
    assert f"mm/{robot}/hara/inbox/vsa" in puts["put vsa"]
    assert f"mm/{robot}/lmra/inbox/hmra" in puts["put hmra"]
    assert "put recorder" not in puts


def test_a_request_outside_its_row_is_refused_counted_and_never_acted_on():
    hub = LocalHub()
    worker = Worker("test_worker", "r")
    worker.permissions = worker.permissions.within(
        {"test_worker": "test_worker", "boss": "test_foreman", "w2": "test_worker"}
    )
    worker.setup(LocalBus(hub, "r", "test_worker"))
    buses = {name: LocalBus(hub, "r", name) for name in ("boss", "w2", "recorder")}
    heard: dict[str, list[Envelope]] = {name: [] for name in buses}
    for name, bus in buses.items():
        bus.open_inbox(heard[name].append)
    buses["w2"].send("test_worker", Order(what="forged"), Performative.REQUEST)
    buses["w2"].tell("test_worker", Order(what="told"))
    buses["recorder"].send("test_worker", Order(what="observer"), Performative.REQUEST)
    buses["w2"].send("test_worker", Order(what="failure"), Performative.FAILURE)
    buses["boss"].send("test_worker", Order(what="real"), Performative.REQUEST)
    worker.step()
    assert worker.done == ["real"]
    assert worker.supervision.counts["not_permitted"] == 4
    refusals = [e for e in heard["w2"] + heard["recorder"]]
    assert len(refusals) == 3  # a failure is not answered with a failure
    assert all(e.performative is Performative.FAILURE for e in refusals)
    assert {e.content.error for e in refusals} == {"not_permitted"}
    assert refusals[0].content.reason == "w2 may not send TestOrder to test_worker"
    assert not heard["boss"]  # Worker answers nothing: its handler returns None
    worker.shutdown()


def test_a_handler_nobody_may_reach_is_an_error_at_setup():
    class Careless(Agent):
        def on_setup(self) -> None:
            self.decision.on(Order, lambda _envelope, _order: None)

    with pytest.raises(InvalidValueError, match=r"Careless handles TestOrder but grants it to no"):
        Careless("careless", "r").setup(LocalBus(LocalHub(), "r", "careless"))


def test_a_kind_of_ones_own_adds_its_rows():
    spec = SwarmSpec.model_validate(
        {
            "robot": "shop",
            "agents": [
                {"name": "boss", "kind": f"{__name__}:Foreman"},
                {"name": "w1", "kind": f"{__name__}:Worker"},
            ],
        }
    )
    table = spec.permissions()
    assert senders(table, "w1", "TestOrder") == ("boss", "launcher", "repl", "view")
    assert table.inboxes()["boss"] == {"w1", "launcher", "repl", "view"}  # orders, status replies


def test_the_security_page_holds_the_grasp_swarms_table():
    page = (ROOT / "docs" / "security.md").read_text(encoding="utf-8")
    assert grasp_swarm().permissions().markdown() in page, "paste `mobman permissions grasp_object`"


@given(
    st.dictionaries(
        st.sampled_from(["a", "b", "c", "d"]),
        st.sampled_from(["ka", "kb"]),
        min_size=1,
    ),
    st.dictionaries(
        st.sampled_from(["X", "Y"]),
        st.lists(st.sampled_from(["ka", "kb", AGENTS, OPERATORS, "launcher", "recorder"])).map(
            tuple
        ),
    ),
)
def test_the_table_says_what_each_receiver_permits(roster, grants):
    table = PermissionTable.of({name: grants for name in roster}, roster)
    identities = set(roster) | set(TOOLS)
    for receiver in roster:
        permissions = Permissions(grants, roster)
        for content in grants:
            allowed = {i for i in identities if permissions.permits(i, content)}
            assert set(senders(table, receiver, content)) == allowed
            assert "recorder" not in allowed and "replay" not in allowed
    inboxes = table.inboxes()
    for row in table.rows:
        assert all(row.receiver in inboxes[s] or s == row.receiver for s in row.senders)
