"""WriterWatch (ros/writer_watch.py) while the reader's matched count runs ahead of the
graph's names: a new writer is matched before the graph cache names it. Each message then
re-polls the graph (at most every NAMES_LAG_POLL_S), so a restarted writer whose killed
predecessor is still listed is named, and admitted as its successor, at its next message
after the names arrive, not at the next 1 Hz health check. A fake node and subscription (the
graph calls only, no DDS)."""
from types import SimpleNamespace

from rclpy.qos import QoSProfile
from std_msgs.msg import Int64

from rov_adaptive_control.ros import writer_watch

QOS = QoSProfile(depth=10)


class FakeGraph:
    """The node side (graph queries, logger) and the subscription side (matched count)."""

    def __init__(self):
        self.infos, self.matched, self.queries = [], 0, 0
        self.topic_name, self.msg_type, self.qos_profile = "/probe", Int64, QOS
        self.logged = []

    def add(self, gid: bytes):
        self.infos.append(SimpleNamespace(node_namespace="/", node_name="probe_writer",
                                          endpoint_gid=gid, topic_type="std_msgs/msg/Int64",
                                          qos_profile=QOS))

    def get_publishers_info_by_topic(self, topic):
        self.queries += 1
        return list(self.infos)

    def get_publisher_count(self):
        return self.matched

    def get_logger(self):
        return SimpleNamespace(error=self.logged.append, info=self.logged.append,
                               warn=self.logged.append)


def test_a_successor_is_named_and_admitted_once_the_graph_catches_up(monkeypatch):
    """Mutation caught (today's code): the re-poll only on a moved matched count, so the
    successor's messages stay refused until the next health check."""
    now = [100.0]
    monkeypatch.setattr(writer_watch, "monotonic", lambda: now[0], raising=False)
    graph = FakeGraph()
    graph.add(b"\x01")
    graph.matched = 1
    watch = writer_watch.WriterWatch(graph, graph, "probe", lambda: 1.0)
    assert watch.admit({"publication_sequence_number": 1200})       # the old writer
    now[0] += 4.0                                                   # killed; restarted
    graph.matched = 2                                               # matched, not yet named
    assert not watch.admit({"publication_sequence_number": 1})
    assert watch.rule.refusing and len(watch.rule.writers) == 1
    graph.add(b"\x02")                                              # the graph names it
    now[0] += 0.05
    queries = graph.queries
    assert not watch.admit({"publication_sequence_number": 2})      # within NAMES_LAG_POLL_S
    assert graph.queries == queries
    now[0] += 0.06
    assert watch.admit({"publication_sequence_number": 3})          # re-polled: successor
    assert watch.rule.counters["successions"] == 1 and graph.queries == queries + 1
    now[0] += 0.05
    assert watch.admit({"publication_sequence_number": 4})
    assert graph.queries == queries + 1, "no query once the names match the count"
