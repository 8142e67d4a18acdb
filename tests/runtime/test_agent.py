from typing import Literal

import pytest

from agents.errors import NoReply, ReplyError
from agents.runtime import (
    AGENTS,
    OPERATORS,
    AgentState,
    ClockTick,
    Content,
    Envelope,
    Heartbeat,
    Performative,
    Ping,
    Pong,
    StatusRequest,
    modules,
)
from agents.runtime.agent import Agent
from agents.runtime.bus import LocalBus, LocalHub
from agents.runtime.clock import SimClock
from agents.runtime.directory import Directory
from agents.runtime.modules import CallItem
from agents.runtime.testing import Echo, EchoAgent, Note, Relay, Slow
from tests.slowdown import patience


class Boom(Content):
    kind: Literal["TestBoom"] = "TestBoom"


class Unhandled(Content):
    kind: Literal["TestUnhandled"] = "TestUnhandled"


class Fragile(Agent):
    accepts = {Boom: (OPERATORS,)}

    def on_setup(self):
        self.decision.on(Boom, self._boom)

    def _boom(self, envelope, boom):
        raise RuntimeError("kaboom")


@pytest.fixture
def world():
    hub = LocalHub()
    clock = SimClock()
    client = LocalBus(hub, "r", "repl", now=clock.now)  # an operator: it may ping, ask status
    replies: list[Envelope] = []
    client.open_inbox(replies.append)
    return hub, clock, client, replies


def start(hub, clock, agent_cls, name):
    agent = agent_cls(name, "r", clock=clock)
    bus = LocalBus(hub, "r", name, now=clock.now)
    clock.attach(bus)
    agent.setup(bus)
    return agent


def test_lifecycle_states_and_ping(world):
    hub, clock, client, replies = world
    agent = EchoAgent("echo", "r", clock=clock)
    assert agent.state == "configured"
    agent.setup(LocalBus(hub, "r", "echo", now=clock.now))
    assert agent.state == "ready"
    request = client.send("echo", Ping(payload="p"), Performative.REQUEST)
    agent.step()
    assert replies[-1].content == Pong(payload="p") and replies[-1].in_reply_to == request.id
    agent.shutdown()
    assert agent.state == "stopped"


def test_handler_error_is_a_failure_and_unhandled_is_refused(world):
    hub, clock, client, replies = world
    agent = start(hub, clock, Fragile, "fragile")
    client.send("fragile", Boom(), Performative.REQUEST)
    client.send("fragile", Unhandled(), Performative.REQUEST)
    client.send("fragile", Unhandled(), Performative.INFORM)  # nothing to refuse
    agent.step()
    assert [r.performative for r in replies] == [Performative.FAILURE, Performative.REFUSE]
    assert "RuntimeError: kaboom" in replies[0].content.reason
    assert (
        agent.supervision.counts["handler_errors"] == 1
        and agent.supervision.counts["unhandled"] == 2
    )


def test_open_request_gets_a_failure_at_its_deadline_on_sim_time(world):
    hub, clock, client, replies = world
    agent = start(hub, clock, EchoAgent, "echo")
    future = client.ask_async("echo", Slow(delay=-1), timeout=1.0)  # the handler never answers
    agent.step()
    clock.advance(int(0.9e9))
    agent.supervision.check_deadlines()
    assert not future.done()
    clock.advance(int(1.0e9))
    agent.supervision.check_deadlines()
    reply = future.result(0)
    assert reply.performative == Performative.FAILURE and reply.content.error == "deadline"
    assert agent.supervision.counts["deadline_failures"] == 1


def test_late_answer_follows_the_sim_clock(world):
    hub, clock, client, replies = world
    agent = start(hub, clock, EchoAgent, "echo")
    future = client.ask_async("echo", Slow(delay=0.5), timeout=patience(5.0))
    agent.step()
    for t in range(1, 10):  # ticks of 0.1 s of simulation time
        hub.put("mm/r/clock", ClockTick(time=int(t * 1e8)).model_dump_json().encode())
        agent.step()
        if future.done():
            break
    assert future.result(0).content == Echo(text="late") and clock.now() == int(5e8)


def test_relay_between_two_agents_and_tell(world):
    hub, clock, client, replies = world
    relay, echo = start(hub, clock, EchoAgent, "relay"), start(hub, clock, EchoAgent, "echo")
    future = client.ask_async(
        "relay", Relay(target="echo", text="hello", note=True), timeout=patience(5.0)
    )
    for _ in range(3):
        relay.step()
        echo.step()
    assert future.result(0).content == Echo(text="hello")
    assert echo.supervision.counts["notes"] == 1
    client.tell("echo", Note(text="again"))
    echo.step()
    status = client.ask_async("echo", StatusRequest(), 1.0)
    echo.step()
    assert status.result(0).content.counters["notes"] == 2


def test_heartbeats_and_directory(world):
    hub, clock, client, replies = world
    directory = Directory(LocalBus(hub, "r", "watcher"), patience=0.5).start()
    events = []
    directory.on_join(lambda name, reason: events.append(("join", name)))
    directory.on_leave(lambda name, reason: events.append(("leave", name, reason)))
    beats = []
    client.subscribe("mm/r/echo/status", Heartbeat, lambda key, beat: beats.append(beat))
    agent = start(hub, clock, EchoAgent, "echo")
    agent.supervision.heartbeat()
    assert directory.alive() == {"echo"} and beats[-1].agent == "echo"
    agent.shutdown()  # last heartbeat says stopped, then the token goes
    assert ("join", "echo") in events and events[-1][:2] == ("leave", "echo")
    assert directory.alive() == set()
    directory.close()


def test_a_message_does_not_overtake_the_one_the_agent_has_in_hand(world):
    """The agent's thread has taken an item but not yet its turn: a message arriving then on a
    transport thread is queued behind it, not handled first."""
    hub, clock, client, replies = world
    agent = start(hub, clock, EchoAgent, "echo")
    agent.state = AgentState.RUNNING
    order: list[str] = []
    communication = agent.communication
    communication.call(order.append, "first")
    in_hand = communication.queue.get_nowait()  # taken, not handled: the queue is empty now
    communication.deliver(CallItem(order.append, ("second",)))
    assert order == []
    with communication.turn:
        agent.handle(in_hand)
    communication.handled()
    agent.step()
    assert order == ["first", "second"]
    communication.deliver(CallItem(order.append, ("third",)))  # idle again: handled at once
    assert order == ["first", "second", "third"]


class Follower(Agent):
    def on_setup(self):
        self.perception.follow(self.bus.key("src", "data"), Note)


def test_an_agent_waits_for_each_input_it_follows_until_a_valid_message_arrives(world):
    hub, clock, client, replies = world
    directory = Directory(LocalBus(hub, "r", "watcher")).start()
    agent = start(hub, clock, Follower, "follower")
    assert directory.wait_until_ready(["follower"], 0.0) == {"follower": ["heartbeat"]}
    agent.supervision.heartbeat()
    waiting = {"follower": ["mm/r/src/data"]}
    assert directory.wait_until_ready(["follower"], 0.0) == waiting
    assert directory.wait_until_ready(["follower", "ghost"], 0.0) == {**waiting, "ghost": ["alive"]}
    client.publish_raw("mm/r/src/data", b'{"kind": "Note", "text": 3}')  # invalid: not heard
    agent.step()
    agent.supervision.heartbeat()
    assert directory.wait_until_ready(["follower"], 0.0) == waiting
    client.publish("mm/r/src/data", Note(text="first"))
    agent.supervision.heartbeat()  # heard only once the agent has handled it
    assert directory.wait_until_ready(["follower"], 0.0) == waiting
    agent.step()
    agent.supervision.heartbeat()
    assert directory.wait_until_ready(["follower"], 0.0) == {}
    assert directory.member("follower").waiting_for == ()
    directory.close()


class Impatient(Agent):
    accepts = {Boom: (OPERATORS,)}

    def on_setup(self):
        self.decision.on(Boom, lambda envelope, boom: self.bus.ask("anyone", Ping(), 1.0))


def test_a_blocking_ask_from_a_handler_is_refused(world):
    hub, clock, client, replies = world
    agent = start(hub, clock, Impatient, "impatient")
    future = client.ask_async("impatient", Boom(), 1.0)
    agent.step()
    reply = future.result(0)
    assert (
        reply.performative == Performative.FAILURE
        and "blocking ask from a handler" in reply.content.reason
    )


def test_watch_peers_forgives_a_moment_of_silence_but_not_a_death():
    import threading
    import time

    hub = LocalHub()
    watcher, peer = EchoAgent("watcher", "r"), EchoAgent("peer", "r")
    lost: list[tuple[str, str]] = []
    watcher.setup(LocalBus(hub, "r", "watcher"))
    watcher.watch_peers(lambda name, why: lost.append((name, why)), grace=1.0)
    peer.setup(LocalBus(hub, "r", "peer"))
    stop_watcher, stop_peer = threading.Event(), threading.Event()
    threading.Thread(target=watcher.run, args=(stop_watcher,), daemon=True).start()

    def beat(seconds: float) -> None:
        stop_peer.clear()
        thread = threading.Thread(target=peer.run, args=(stop_peer,), daemon=True)
        thread.start()
        time.sleep(seconds)
        stop_peer.set()
        thread.join(1)

    beat(0.5)
    time.sleep(0.8)  # silent longer than the directory's usual 0.6 s...
    beat(0.5)  # ...and back within the grace
    time.sleep(0.3)
    assert lost == []
    time.sleep(2.0)  # silent for good
    assert lost and lost[0][0] == "peer" and lost[0][1].startswith("silent for")
    assert float(lost[0][1].split()[2]) >= 1.5  # the usual 0.6 s and the 1.0 s grace
    lost.clear()
    beat(0.3)
    peer.shutdown()  # its token goes: lost at once
    time.sleep(0.3)
    assert lost and lost[0][0] == "peer" and "silent" not in lost[0][1]
    stop_watcher.set()
    watcher.shutdown()


class Pingable(EchoAgent):
    """An echo agent any agent may ping (a subclass's row replaces its base's)."""

    accepts = {Ping: (AGENTS, OPERATORS)}


class Asker(Agent):
    """Asks ``echo`` for what a test says, expecting an Echo; records what came back."""

    def on_setup(self):
        self.outcomes: list[object] = []

    def ask_for(self, content, timeout=1.0):
        self.action.ask("echo", content, Echo, timeout, self.outcomes.append, self.outcomes.append)


def test_a_reply_reaches_on_reply_typed_and_anything_else_on_failure_with_its_reason(world):
    hub, clock, client, replies = world
    asker, echo = start(hub, clock, Asker, "asker"), start(hub, clock, Pingable, "echo")

    def settle():
        for _ in range(3):
            echo.step()
            asker.step()

    asker.ask_for(Echo(text="hi", value=1.5))
    settle()
    assert asker.outcomes == [Echo(text="hi", value=1.5)]
    asker.ask_for(Ping(payload="x"))  # answered with a Pong: not what was asked for
    asker.ask_for(Unhandled())  # refused, with the echo agent's reason
    settle()
    wrong, refused = asker.outcomes[1:]
    assert isinstance(wrong, ReplyError) and str(wrong) == (
        "echo: answered Pong (inform) where Echo was due"
    )
    assert (
        isinstance(refused, ReplyError) and refused.reason == "echo does not handle TestUnhandled"
    )
    assert refused.sender == "echo" and refused.kind == "Failure"
    asker.ask_for(Slow(delay=-1), timeout=0.5)  # never answered: NoReply on the agent's clock
    settle()
    clock.advance(int(0.6e9))
    asker.supervision.check_deadlines()
    settle()
    assert isinstance(asker.outcomes[-1], NoReply)
    assert str(asker.outcomes[-1]) == "echo did not answer Slow before its deadline"


def test_handlers_get_the_content_typed_by_its_class():
    seen = []

    class Typed(Agent):
        accepts = {Echo: (AGENTS,)}

        def on_setup(self):
            self.decision.on(Echo, lambda envelope, echo: seen.append((envelope.sender, echo)))

    hub = LocalHub()
    client = LocalBus(hub, "r", "client")
    agent = Typed("typed", "r")
    agent.setup(LocalBus(hub, "r", "typed"))
    client.tell("typed", Echo(text="x"))
    agent.step()
    assert seen == [("client", Echo(text="x"))] and isinstance(seen[0][1], Echo)


class Reading(Content):
    kind: Literal["TestStampedReading"] = "TestStampedReading"
    stamp: int
    value: float = 0.0


def test_a_repeated_reading_waits_its_keepalive_on_both_clocks_but_not_for_a_newcomer(
    monkeypatch,
):
    hub = LocalHub()
    agent = EchoAgent("sensor", "r")
    agent.setup(LocalBus(hub, "r", "sensor"))
    heard: list[int] = []
    reader = LocalBus(hub, "r", "reader")
    reader.subscribe(reader.key("sensor", "reading"), Reading, lambda _k, m: heard.append(m.stamp))
    monkeypatch.setattr(modules, "JOIN_WINDOW", 0.0)  # nobody joins
    say = agent.action.publish_changed
    assert say("reading", Reading(stamp=0), keepalive=1.0)
    assert not say("reading", Reading(stamp=500_000_000), keepalive=1.0)  # 0.5 s by the stamps
    # 5 s by the stamps (--speed 5 goes that fast) but not a second of wall time: not yet
    assert not say("reading", Reading(stamp=5_000_000_000), keepalive=1.0)
    assert say("reading", Reading(stamp=5_000_000_000, value=1.0), keepalive=1.0)  # news: at once
    monkeypatch.setattr(modules, "JOIN_WINDOW", 10.0)
    LocalBus(hub, "r", "newcomer").declare_token()
    assert agent.action.joining()  # its token came: it hears the next repeat by the stamps
    assert say("reading", Reading(stamp=6_000_000_000, value=1.0), keepalive=1.0)
    assert heard == [0, 5_000_000_000, 6_000_000_000]
    agent.shutdown()


def test_a_peer_watch_while_serving_hears_beats_only_with_a_request_open():
    import threading
    import time

    hub = LocalHub()
    watcher, peer = EchoAgent("watcher", "r"), EchoAgent("peer", "r")
    lost: list[tuple[str, str]] = []
    watcher.setup(LocalBus(hub, "r", "watcher"))
    directory = watcher.watch_peers(lambda *who: lost.append(who), grace=0.0, while_serving=True)
    peer.setup(LocalBus(hub, "r", "peer"))
    peer.supervision.heartbeat()  # one beat, then silent (it never runs): frozen
    stop = threading.Event()
    threading.Thread(target=watcher.run, args=(stop,), daemon=True).start()
    try:
        time.sleep(1.0)  # longer than the patience, but nothing is served: not judged
        assert not directory.listening and lost == [] and "peer" in directory.alive()
        client = LocalBus(hub, "r", "client")
        client.open_inbox(lambda _envelope: None)
        client.ask_async("watcher", Slow(delay=-1.0), 10.0)  # never answered: open
        deadline = time.monotonic() + patience(3.0)
        while not lost and time.monotonic() < deadline:
            time.sleep(0.02)
        assert directory.listening
        assert lost and lost[0][0] == "peer" and lost[0][1].startswith("silent for"), lost
    finally:
        stop.set()
        watcher.shutdown()
