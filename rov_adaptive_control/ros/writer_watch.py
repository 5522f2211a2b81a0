"""The ROS side of rov_adaptive_control.single_writer: who publishes a topic, from the graph.

WriterWatch polls get_publishers_info_by_topic (node names and endpoint GIDs) of the
resolved topic name an endpoint uses, and, for a subscription, its matched-publisher count,
and feeds both to a SingleWriter. The graph query costs a few hundred us, so it runs on the
node's 1 Hz health check and whenever the matched count changes; `changed` (the count only,
about 1 us) runs before each message is used, so that a second writer is seen with its first
message: DDS matches a writer with the reader before any of its data can arrive. A reader
that gives a silence (its own stale timeout) lets a restarted writer succeed a killed one
that the graph still lists (single_writer.py), timed on the steady clock. The matched count
can also run ahead of the graph's names (a new writer matched, its name not yet in the
graph cache): while it does, each message re-polls the graph, at most every
NAMES_LAG_POLL_S, so that a successor is named (and admitted) within that time, not at the
next health check, and a flood costs at most one query per NAMES_LAG_POLL_S.
"""
from time import monotonic

from rclpy.qos import QoSCompatibility, qos_check_compatible

from rov_adaptive_control.ros.endpoints import type_name
from rov_adaptive_control.single_writer import SingleWriter, Writer

NAMES_LAG_POLL_S = 0.1


def writers_of(node, topic: str, reader=None) -> list:
    """Writer of each publisher of `topic` (a resolved name) in node's graph; with reader (a
    subscription of the topic) only those it can hear: of its type, with a QoS it can match
    (the others never deliver: endpoints.unheard_note reports them)."""
    found = []
    for info in node.get_publishers_info_by_topic(topic):
        if reader is not None and (info.topic_type != type_name(reader.msg_type) or
                                   qos_check_compatible(info.qos_profile, reader.qos_profile)[0]
                                   == QoSCompatibility.ERROR):
            continue
        found.append(Writer(f"{info.node_namespace.rstrip('/')}/{info.node_name}",
                            bytes(info.endpoint_gid).hex()))
    return found


class WriterWatch:
    """One stream's SingleWriter, fed from node's graph.

    endpoint : the node's subscription of the stream (a reader: its matched count is used), or
    its own publisher of it (a writer watching for a second one: the graph alone).
    what : the stream in words, for the messages.
    silence_s : for a reader, a callable giving the succession's silence in s (the reader's
    stale timeout, read at each message: a live parameter); None: no succession.
    """

    def __init__(self, node, endpoint, what: str, silence_s=None):
        self.node = node
        self.endpoint = endpoint
        self.is_reader = hasattr(endpoint, "get_publisher_count")
        self.rule = SingleWriter(endpoint.topic_name, what)
        self._silence_s = silence_s
        self._polled_s = -float("inf")
        self.poll()

    def _matched(self) -> int:
        return self.endpoint.get_publisher_count() if self.is_reader else 0

    def poll(self) -> None:
        """Query the graph; log an error when a conflict begins, a line when it ends."""
        reader = self.endpoint if self.is_reader else None
        self._polled_s = monotonic()
        if self.rule.observe(writers_of(self.node, self.rule.topic, reader), self._matched()):
            if self.rule.conflict:
                self.node.get_logger().error(self.rule.note())
            else:
                self.node.get_logger().info(f"one writer of {self.rule.what} "
                                            f"({self.rule.topic}) again" + (
                                                f": {self.rule.succession_note}"
                                                if self.rule.counters["successions"] else ""))

    def admit(self, info=None) -> bool:
        """Whether the message just taken (info: its MessageInfo dict, or None) may be used;
        re-polls the graph first when the matched count moved, or while the graph names fewer
        writers than are matched (at most every NAMES_LAG_POLL_S)."""
        if self.is_reader and (
                self._matched() != self.rule.matched or
                (len(self.rule.writers) < self.rule.matched and
                 monotonic() - self._polled_s >= NAMES_LAG_POLL_S)):
            self.poll()
        sequence = None if info is None else info.get("publication_sequence_number")
        if self._silence_s is None:
            return self.rule.admit(sequence)
        self.rule.silence_s = self._silence_s()
        successions = self.rule.counters["successions"]
        admitted = self.rule.admit(sequence, monotonic())
        if self.rule.counters["successions"] != successions:
            self.node.get_logger().warn(self.rule.note())
        return admitted
