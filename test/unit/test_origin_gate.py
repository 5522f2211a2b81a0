"""OriginGate (io/origin_gate.py) before a stand-in of the SDK server that refuses a
subscription as foxglove-sdk does when a client answers an advertise before the server has
entered the channel in its table ("Unknown channel ID": the race that made
test_client_writes_are_dropped_and_reading_works wait for ever beside a loaded machine)."""
import asyncio
import json
import struct

import pytest

websockets = pytest.importorskip("websockets")

from rov_adaptive_control.io.origin_gate import SUBSCRIBE_RETRIES, OriginGate  # noqa: E402

SUBPROTOCOL = "foxglove.sdk.v1"
CHANNEL = 7
MESSAGE_DATA = 0x01
WAIT_S = 30.0


def unknown_channel(channel: int) -> str:
    return json.dumps({"op": "status", "level": 2, "message": f"Unknown channel ID: {channel}"})


class RacingServer:
    """Advertises CHANNEL, refuses the first `refusals` subscriptions to it as unknown,
    then answers a subscription with one message."""

    def __init__(self, refusals: int):
        self.refusals = refusals
        self.subscribes = 0

    async def session(self, ws):
        await ws.send(json.dumps({"op": "serverInfo", "name": "stand-in", "capabilities": []}))
        await ws.send(json.dumps({"op": "advertise", "channels": [
            {"id": CHANNEL, "topic": "/rov/wrench", "encoding": "cdr",
             "schemaName": "geometry_msgs/msg/WrenchStamped", "schema": ""}]}))
        async for frame in ws:
            msg = json.loads(frame)
            if msg.get("op") != "subscribe":
                continue
            entries = msg.get("subscriptions")
            for entry in entries if isinstance(entries, list) else ():
                if not isinstance(entry, dict) or type(entry.get("channelId")) is not int:
                    continue
                self.subscribes += 1
                if entry["channelId"] != CHANNEL or self.subscribes <= self.refusals:
                    await ws.send(unknown_channel(entry["channelId"]))
                else:
                    await ws.send(struct.pack("<BIQ", MESSAGE_DATA, entry["id"], 0) + b"cdr")


async def through_gate(server: RacingServer, requests: list) -> tuple:
    """(the frames the client got up to a message or a refusal of CHANNEL, the gate's
    counters): the client sends requests once the advertise came."""
    async with websockets.serve(server.session, "127.0.0.1", 0,
                                subprotocols=[SUBPROTOCOL]) as upstream:
        gate = OriginGate("127.0.0.1", 0, upstream.sockets[0].getsockname()[1])
        try:
            async with websockets.connect(f"ws://127.0.0.1:{gate.port}",
                                          subprotocols=[SUBPROTOCOL]) as ws:
                got = []
                while True:
                    frame = await asyncio.wait_for(ws.recv(), WAIT_S)
                    got.append(frame)
                    if isinstance(frame, bytes) or frame == unknown_channel(CHANNEL):
                        return got, dict(gate.counters)
                    if json.loads(frame)["op"] == "advertise":
                        for request in requests:
                            await ws.send(json.dumps(request))
        finally:
            await asyncio.to_thread(gate.stop)     # the stand-in server must go on serving


SUBSCRIBE = {"op": "subscribe", "subscriptions": [{"id": 3, "channelId": CHANNEL}]}


def test_a_subscription_refused_in_the_advertise_race_is_sent_again():
    server = RacingServer(refusals=2)
    got, counters = asyncio.run(through_gate(server, [SUBSCRIBE]))
    assert isinstance(got[-1], bytes) and got[-1][0] == MESSAGE_DATA
    assert struct.unpack_from("<I", got[-1], 1)[0] == 3     # the client's subscription id
    assert unknown_channel(CHANNEL) not in got               # the race stays in the gate
    assert counters["resubscribed"] == 2 and server.subscribes == 3


def test_a_refusal_that_stays_reaches_the_client_after_the_retries():
    server = RacingServer(refusals=SUBSCRIBE_RETRIES + 1)
    got, counters = asyncio.run(through_gate(server, [SUBSCRIBE]))
    assert got[-1] == unknown_channel(CHANNEL)
    assert counters["resubscribed"] == SUBSCRIBE_RETRIES
    assert server.subscribes == SUBSCRIBE_RETRIES + 1


def test_requests_the_gate_cannot_read_pass_unchanged_and_break_nothing():
    """Subscribe requests of odd shapes (any local client can send them) go to the server
    as they are; the session goes on and a good one still gets its messages."""
    odd = [{"op": "subscribe", "subscriptions": 5},
           {"op": "subscribe", "subscriptions": [1, None, {"id": 1, "channelId": "7"}]},
           {"op": "unsubscribe", "subscriptionIds": [[1], {"a": 1}]},
           {"op": "unsubscribe"}]
    server = RacingServer(refusals=1)
    got, counters = asyncio.run(through_gate(server, odd + [SUBSCRIBE]))
    assert isinstance(got[-1], bytes) and counters["resubscribed"] == 1
