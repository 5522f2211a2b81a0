"""rov-mission --foxglove: a WebSocket client (the `websockets` package, subprotocol
foxglove.sdk.v1) sees the channels of the /rov topics and receives CDR messages of the run."""
import asyncio
import json
import re
import signal
import struct
import time

import pytest

from test_ros_mission import lines_of

MESSAGE_DATA = 0x01   # binary opcode of Message Data: opcode, subscription id u32, time u64
SUBSCRIPTION_ID = 7


def wait_for_port(proc, q, timeout=90.0) -> int:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            line = q.get(timeout=max(0.1, end - time.monotonic()))
        except Exception:
            break
        found = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
        if found:
            return int(found.group(1))
    pytest.fail(f"rov-mission printed no Foxglove address (exit code {proc.poll()})")


async def receive_wrenches(port: int, count: int, timeout_s: float) -> tuple:
    """(advertised channels, [(log time ns, CDR payload)]) of `count` /rov/wrench messages."""
    import websockets

    async def session():
        async with websockets.connect(f"ws://127.0.0.1:{port}",
                                      subprotocols=["foxglove.sdk.v1"]) as ws:
            assert ws.subprotocol == "foxglove.sdk.v1"
            channels, payloads, wrench_id = {}, [], None
            while len(payloads) < count:
                frame = await ws.recv()
                if isinstance(frame, bytes):
                    opcode, sub_id, log_ns = struct.unpack_from("<BIQ", frame)
                    if opcode == MESSAGE_DATA and sub_id == SUBSCRIPTION_ID:
                        payloads.append((log_ns, frame[13:]))
                    continue
                msg = json.loads(frame)
                if msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
                # The server may advertise a channel a moment before it accepts subscriptions
                # to it ("Unknown channel"): subscribe again on every advertise / such status.
                unknown = msg["op"] == "status" and "nknown channel" in msg["message"]
                if "/rov/wrench" in channels and (wrench_id is None or unknown):
                    if unknown:
                        await asyncio.sleep(0.2)
                    wrench_id = channels["/rov/wrench"]["id"]
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": SUBSCRIPTION_ID, "channelId": wrench_id}]}))
            return channels, payloads

    return await asyncio.wait_for(session(), timeout_s)


@pytest.mark.timeout(200)
def test_mission_serves_the_topics_to_a_websocket_client(run_mission):
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import deserialize_message

    proc, _out = run_mission("--duration", "300", "--foxglove", "0")
    port = wait_for_port(proc, lines_of(proc.stdout))
    channels, payloads = asyncio.run(receive_wrenches(port, 3, timeout_s=120.0))

    wrench = channels["/rov/wrench"]
    assert wrench["encoding"] == "cdr" and wrench["schemaEncoding"] == "ros2msg"
    assert wrench["schemaName"] == "geometry_msgs/msg/WrenchStamped"
    assert "MSG: geometry_msgs/Wrench" in wrench["schema"]
    assert {"/rov/odometry/ground_truth", "/clock"} <= set(channels)
    msgs = [deserialize_message(data, WrenchStamped) for _t, data in payloads]
    assert all(m.header.frame_id == "base_link_frd" for m in msgs)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs]
    assert stamps == sorted(stamps)

    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130
