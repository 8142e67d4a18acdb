import pytest

from agents.errors import KeyGuardError, NoReply
from agents.runtime import Envelope, Failure, Heartbeat, Performative, Ping, Pong
from agents.runtime.bus import LocalBus, LocalHub, check_key, key_matches
from tests.slowdown import patience


@pytest.fixture
def hub():
    return LocalHub()


def test_key_matching():
    assert key_matches("mm/r/*/status", "mm/r/lmra/status")
    assert not key_matches("mm/r/*/status", "mm/r/a/b/status")
    assert key_matches("mm/**", "mm/r/a/b/status") and key_matches("mm/r/**", "mm/r")
    assert not key_matches("mm/r/a", "mm/r/ab")


@pytest.mark.parametrize(
    "key", ["mm/r/*/inbox", "mm/r/**", "mm/r/a$", "", "mm//r", "/mm/r", "mm/r/"]
)
def test_wildcard_guard(hub, key):
    with pytest.raises(KeyGuardError):
        check_key(key)
    bus = LocalBus(hub, "r", "a")
    with pytest.raises(KeyGuardError):
        bus.publish(key or "x*", Ping())


def test_publish_outside_the_robot_is_refused(hub):
    with pytest.raises(KeyGuardError, match="outside mm/r/"):
        LocalBus(hub, "r", "a").publish("mm/other/a/status", Ping())


def test_typed_subscribe_drops_invalid_and_survives_callback_errors(hub):
    a, b = LocalBus(hub, "r", "a"), LocalBus(hub, "r", "b")
    got = []
    b.subscribe("mm/r/*/status", Heartbeat, lambda key, beat: got.append((key, beat.beat)))
    b.subscribe("mm/r/*/status", Heartbeat, lambda key, beat: 1 / 0)
    a.publish("mm/r/a/status", Heartbeat(agent="a", state="running", beat=3))
    hub.put("mm/r/a/status", b'{"kind": "Heartbeat"}')
    assert got == [("mm/r/a/status", 3)]
    assert b.counters.stream_rejected == 2 and b.counters.callback_errors == 1


def test_latest_keeps_only_the_newest(hub):
    a, b = LocalBus(hub, "r", "a"), LocalBus(hub, "r", "b")
    latest = b.latest("mm/r/a/cmd", Heartbeat)
    assert latest.get() is None
    for beat in range(5):
        a.publish("mm/r/a/cmd", Heartbeat(agent="a", state="running", beat=beat))
    assert latest.get().beat == 4 and latest.get().beat == 4


def test_ask_tell_reply(hub):
    server, client = LocalBus(hub, "r", "server"), LocalBus(hub, "r", "client")
    inbox: list[Envelope] = []

    def serve(envelope: Envelope) -> None:
        inbox.append(envelope)
        if envelope.performative == Performative.REQUEST:
            server.reply(envelope, Pong(payload=envelope.content.payload))

    server.open_inbox(serve)
    client.tell("server", Ping(payload="note"))
    reply = client.ask("server", Ping(payload="q"), timeout=1.0)
    assert reply.content == Pong(payload="q") and reply.in_reply_to == inbox[-1].id
    assert inbox[0].performative == Performative.INFORM and client.pending == 0
    assert server.counters.received == 2 and client.counters.sent == 2


def test_request_without_answer_expires_at_its_deadline(hub):
    now = [0]
    client = LocalBus(hub, "r", "client", now=lambda: now[0])
    LocalBus(hub, "r", "mute").open_inbox(lambda envelope: None)
    future = client.ask_async("mute", Ping(), timeout=2.0)
    now[0] = int(1.9e9)
    assert client.expire() == 0 and not future.done()
    now[0] = int(2.0e9)
    assert client.expire() == 1
    with pytest.raises(NoReply):
        future.result(0)
    with pytest.raises(NoReply, match="did not answer Ping within 0.05 s"):
        client.ask("mute", Ping(), timeout=0.05)


def test_bad_input_is_answered_and_counted(hub):
    victim, sender = LocalBus(hub, "r", "victim"), LocalBus(hub, "r", "sender")
    victim.open_inbox(lambda envelope: None)
    failures: list[Envelope] = []
    sender.open_inbox(failures.append)
    good = sender.send("victim", Ping()).to_json()
    bad = [
        b"\xff\xfe\x00",  # not UTF-8
        b"{not json",
        good.replace(b'"Ping"', b'"Nope"'),  # unknown kind
        good.replace(b'"seq":0', b'"seq":NaN'),  # NaN
        good.replace(b'"receiver":"victim"', b'"receiver":"other"'),  # wrong receiver
        b"[1, 2, 3]",
        good.replace(b'"sender":"sender"', b'"sender":"*"'),  # a wildcard sender: no reply
        good.replace(b'"sender":"sender"', b'"sender":"hmra"'),  # not who put it: forged
    ]
    for payload in bad:
        hub.put("mm/r/victim/inbox/sender", payload)
    assert victim.counters.rejected == len(bad) and victim.counters.received == 1
    assert [f.content.error for f in failures] == ["invalid", "invalid", "misaddressed", "forged"]
    assert "sender 'hmra' in an envelope put by 'sender'" in failures[-1].content.reason
    assert all(
        isinstance(f.content, Failure) and f.performative == Performative.FAILURE for f in failures
    )


def test_close_fails_pending_and_refuses_use(hub):
    client = LocalBus(hub, "r", "client")
    future = client.ask_async("nobody", Ping(), timeout=patience(10))
    client.close()
    with pytest.raises(NoReply, match="closed"):
        future.result(0)
    with pytest.raises(Exception, match="closed"):
        client.tell("x", Ping())


def test_tokens(hub):
    seen = []
    watcher = LocalBus(hub, "r", "w")
    a = LocalBus(hub, "r", "a")
    a.declare_token()
    watcher.watch_tokens(lambda name, alive: seen.append((name, alive)))
    b = LocalBus(hub, "r", "b")
    b.declare_token()
    b.close()
    assert seen == [("a", True), ("b", True), ("b", False)]


def test_a_subscription_on_every_key_serves_the_later_narrower_ones(hub):
    """One transport subscription while one on every key is open; each still validates."""
    a, b = LocalBus(hub, "r", "a"), LocalBus(hub, "r", "b")
    before = len(hub._subscribers)
    everything, beats = [], []
    wide = b.subscribe_raw(b.all_keys, lambda key, payload: everything.append(key))
    narrow = b.subscribe("mm/r/*/status", Heartbeat, lambda key, beat: beats.append(beat.beat))
    elsewhere = b.subscribe_raw("mm/other/**", lambda key, payload: everything.append(key))
    assert len(hub._subscribers) == before + 2  # every key's, and the other robot's
    a.publish("mm/r/a/status", Heartbeat(agent="a", state="running", beat=1))
    a.publish("mm/r/a/odom", Ping())
    hub.put("mm/r/a/status", b'{"kind": "Heartbeat"}')  # invalid: the raw route gets it anyway
    assert everything == ["mm/r/a/status", "mm/r/a/odom", "mm/r/a/status"] and beats == [1]
    assert b.counters.stream_rejected == 1
    b.release(wide)  # its own route ends; the narrower one is still served
    a.publish("mm/r/a/status", Heartbeat(agent="a", state="running", beat=2))
    assert beats == [1, 2] and len(everything) == 3
    b.release(narrow)  # the last route: the transport subscription goes
    assert len(hub._subscribers) == before + 1
    again = []
    b.subscribe("mm/r/*/status", Heartbeat, lambda key, beat: again.append(beat.beat))
    assert len(hub._subscribers) == before + 2  # a subscription of its own again
    a.publish("mm/r/a/status", Heartbeat(agent="a", state="running", beat=3))
    assert again == [3] and beats == [1, 2]
    b.release(elsewhere)
    b.close()
    assert len(hub._subscribers) == before
