"""Succession over DDS (rov_adaptive_control.single_writer, issue #14): a writer that stopped
but is still in the graph (as a SIGKILLed node is until its DDS lease ends) and a new writer
of the same node name. The reader (a WriterWatch on a real subscription, as the nodes use
it) admits the newcomer's unbroken stream once the stream was silent for its silence, names
the succession, refuses everything again when the old writer speaks, and takes the
newcomer alone once the old writer leaves the graph. The rule itself, with every case:
test/unit/test_single_writer.py; the real SIGKILL: bench/restart_bench.py."""
import threading
import time

import pytest
from std_msgs.msg import Int64

from conftest import DEADLINE_S
from rov_adaptive_control.ros.endpoints import subscription
from rov_adaptive_control.ros.parameters import STREAM_QOS
from rov_adaptive_control.ros.writer_watch import WriterWatch

TOPIC = "/succession_probe"


class Reader:
    """A node whose subscription's messages go through a WriterWatch; verdicts are kept."""

    def __init__(self, spinner, silence_s):
        from rclpy.node import Node

        self.node = spinner.add(Node("succession_reader", context=spinner.context))
        self.cond = threading.Condition()
        self.verdicts = []              # (data, admitted)
        self.sub = subscription(self.node, Int64, TOPIC, self._on_msg, STREAM_QOS)
        self.watch = WriterWatch(self.node, self.sub, "probe", lambda: silence_s)

    def _on_msg(self, msg, info):
        admitted = self.watch.admit(info)
        with self.cond:
            self.verdicts.append((msg.data, admitted))
            self.cond.notify_all()

    def wait(self, predicate, what):
        """Until predicate(self) (re-checked on each message and every 50 ms: the graph
        changes without one); fails after DEADLINE_S."""
        end = time.monotonic() + DEADLINE_S
        with self.cond:
            while not predicate(self):
                if time.monotonic() > end:
                    pytest.fail(f"timed out after {DEADLINE_S} s waiting for {what}")
                self.cond.wait(timeout=0.05)

    def verdict(self, data):
        with self.cond:
            return [ok for d, ok in self.verdicts if d == data]


def wait_graph(reader, count, what):
    reader.wait(lambda r: len(r.node.get_publishers_info_by_topic(TOPIC)) == count and
                r.sub.get_publisher_count() == count, what)


def writer(spinner, reader, count, what):
    """(node, publisher) of a new node named probe_writer, once the reader sees `count`
    writers in the graph and matched."""
    from rclpy.node import Node

    node = spinner.add(Node("probe_writer", context=spinner.context))
    pub = node.create_publisher(Int64, TOPIC, STREAM_QOS)
    wait_graph(reader, count, what)
    return node, pub


@pytest.mark.timeout(240)
def test_a_restarted_writer_succeeds_a_silent_one_of_its_name_until_it_speaks(spinner):
    reader = Reader(spinner, silence_s=1e-3)
    old_node, old = writer(spinner, reader, 1, "the first writer matched")
    for data in range(1, 6):
        old.publish(Int64(data=data))
    reader.wait(lambda r: len(r.verdicts) == 5, what="the first writer's 5 messages")
    assert all(reader.verdict(d) == [True] for d in range(1, 6))

    # the restarted writer: another node of the same name; the old one stays, silent
    _, new = writer(spinner, reader, 2, "both writers in the graph")
    for data in range(101, 111):
        new.publish(Int64(data=data))
    reader.wait(lambda r: len(r.verdicts) == 15, what="the newcomer's 10 messages")
    rule = reader.watch.rule
    assert [reader.verdict(d) for d in range(101, 111)] == [[True]] * 10
    assert rule.conflict and not rule.refusing
    assert rule.counters["successions"] == 1 and rule.counters["succession_admitted"] == 10
    assert rule.note().startswith("succession: /probe_writer (gid ")

    # the old writer was alive: its next message breaks the newcomer's run; all refused
    old.publish(Int64(data=6))
    reader.wait(lambda r: len(r.verdicts) == 16, what="the old writer's message")
    for data in range(111, 116):
        new.publish(Int64(data=data))
    reader.wait(lambda r: len(r.verdicts) == 21, what="the newcomer's next 5")
    assert reader.verdict(6) == [False]
    assert [reader.verdict(d) for d in range(111, 116)] == [[False]] * 5
    assert rule.refusing and rule.note().startswith("2 writers of probe")

    # the old writer leaves the graph: the newcomer is the one writer
    old_node.destroy_publisher(old)
    wait_graph(reader, 1, "the old writer gone")
    new.publish(Int64(data=116))
    reader.wait(lambda r: len(r.verdicts) == 22, what="the newcomer alone")
    assert reader.verdict(116) == [True] and not rule.conflict


@pytest.mark.timeout(240)
def test_two_live_writers_of_one_name_interleaving_are_refused(spinner):
    """Both writers keep publishing (the silence is as short as can be, so a succession may
    begin): the first number that interleaves ends it, and from then on every message of
    either writer is refused."""
    reader = Reader(spinner, silence_s=1e-3)
    _, first = writer(spinner, reader, 1, "the first writer matched")
    first.publish(Int64(data=1))
    reader.wait(lambda r: len(r.verdicts) == 1, what="the first message")
    _, second = writer(spinner, reader, 2, "both writers in the graph")
    for data in range(2, 12):
        second.publish(Int64(data=100 + data))
        first.publish(Int64(data=data))
    reader.wait(lambda r: len(r.verdicts) == 21, what="both writers' messages")
    first.publish(Int64(data=12))
    second.publish(Int64(data=112))
    reader.wait(lambda r: len(r.verdicts) == 23, what="one more of each")
    rule = reader.watch.rule
    assert reader.verdict(12) == [False] and reader.verdict(112) == [False]
    assert rule.refusing and rule.counters["successions"] <= 1
    assert rule.note().startswith("2 writers of probe")
