"""Issue #14, floods: odometry the supervisor drops whatever its content (a repeat inside
its period, a stale or a future stamp) is dropped on the stamp read from its serialized
bytes (conversions.header_stamp_ns), never deserialized. The node's odometry subscription
is raw; the test hands its callback the bytes of a 5,000-message flood and counts the
deserializations. (The cost itself is a benchmark: bench/flood_bench.py.)"""
import time

from rclpy.serialization import serialize_message

from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes import controller as controller_module

H = 0.05


def test_a_flood_of_refused_odometry_is_never_deserialized(controller_in_process,
                                                           monkeypatch):
    c = controller_in_process()
    for n in range(3):
        c.sample(n)
    assert c.node.odom_sub.raw
    calls = []
    deserialize = controller_module.deserialize_message
    monkeypatch.setattr(controller_module, "deserialize_message",
                        lambda raw, kind: calls.append(1) or deserialize(raw, kind))
    duplicate = serialize_message(c.odometry_msg(2))
    stale = serialize_message(c.odometry_msg(0))
    # beyond the horizon: without use_sim_time the node's system clock bounds the stamps
    future = serialize_message(c.odometry_msg(int(time.time() / H) + 10**6))
    repeats, stale_count = c.node.counters["repeats"], c.node.counters["stale"]
    for k in range(5_000):
        raw = (duplicate, stale, future)[k % 3]
        c.node._on_odometry_message(raw, {"publication_sequence_number": 100 + k})
    # at most the one repeat per period h answered in the flood's (sub-second) wall time
    assert len(calls) <= 1 + 20
    kinds = [k % 3 for k in range(5_000)]
    assert c.node.counters["repeats"] - repeats == kinds.count(0)
    assert c.node.counters["stale"] - stale_count == kinds.count(1)
    assert c.node.counters["refused_future"] == kinds.count(2)
    # the real next sample, as bytes, is read from them (not deserialized) and answered
    before = len(c.wrenches)
    c.node._on_window(c.window_msg(3))
    c.node._on_odometry_message(serialize_message(c.odometry_msg(3)),
                                {"publication_sequence_number": 10**6})
    assert len(c.wrenches) == before + 1
    assert rc.sample_index(c.wrenches[-1].header.stamp, H) == 3
