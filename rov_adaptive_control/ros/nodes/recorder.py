"""ROS 2 node `mcap_recorder`: records every /rov topic, /clock and /diagnostics to one
rosbag2-compatible MCAP file (`ros2 bag info`, `ros2 bag play` and Foxglove open it).

Topics are discovered from the graph (every discovery_period_s) and recorded as the CDR bytes
the middleware delivers (raw subscriptions), under the QoS rosbag2 would request: reliable /
transient-local when every publisher offers it. Commands and state are volatile
(ros/parameters.py): a recorder that joins late records from the next sample on; the
recorder of `rov-mission --record` subscribes to them before the nodes start. The file is complete (summary,
rosbag2 metadata) once the node is destroyed: Ctrl-C, or the end of `rov-mission --record`.
Until then its chunks reach the file every FLUSH_PERIOD_S (io/recording.py: by log time, and
on a timer while nothing comes), so a kill -9 loses at most that much;
`rov-sim recover FILE.mcap` then writes the missing summary.

`diagnostics` (relative: in the recorder's namespace), once a second: status
`mcap_recorder` with topics, topics_not_recordable, messages_written, messages_dropped (a
write the file refused, e.g. a full disk), chunks_flushed and the output; WARN while a
message was dropped or a topic found unrecordable within the last 10 s (ros/tap_status.py).

    mcap_recorder --ros-args -p output:=run.mcap
"""
import time

from rclpy.node import Node

from rov_adaptive_control.io.recording import FLUSH_PERIOD_S, McapBag, TopicSelection
from rov_adaptive_control.parameters.taps import MCAP_RECORDER
from rov_adaptive_control.ros.parameters import TOPIC_ROLES, declare_parameters, run_node
from rov_adaptive_control.ros.tap_status import TapStatus
from rov_adaptive_control.ros.topic_tap import TopicTap


def tap_selection(values: dict, namespace: str) -> TopicSelection:
    """The TopicSelection of a tap's topic_prefixes and topics (empty names left out), the
    relative ones resolved in the tap's namespace."""
    return TopicSelection(prefixes=tuple(t for t in values["topic_prefixes"] if t),
                          topics=tuple(t for t in values["topics"] if t)
                          ).in_namespace(namespace)


class RecorderNode(Node):
    """kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, known=(), **kwargs):
        super().__init__("mcap_recorder", **kwargs)
        p = declare_parameters(self, MCAP_RECORDER)
        self.output = p["output"]
        self.bag = McapBag(self.output)
        self.last_message_wall_s = time.monotonic()
        self.flush_timer = self.create_timer(FLUSH_PERIOD_S, self.bag.flush)
        self.tap = TopicTap(self, tap_selection(p, self.get_namespace()), p["depth"],
                            p["discovery_period_s"],
                            self.bag.add_topic, self._on_message, known)
        self.messages_dropped = 0       # messages the file refused (OSError: disk full...)
        self.tap_status = TapStatus(self, self.counters, ("messages_dropped",
                                                      "topics_not_recordable"),
                                lambda: (("output", self.output),))
        self.get_logger().info(f"recording to {self.output}")

    def counters(self) -> dict:
        """The recorder's counters for /diagnostics: topics recorded and those it cannot
        (no message definition), messages written and dropped, chunks flushed."""
        return {"topics": len(self.bag.counts()),
                "topics_not_recordable": sum(t is None for t in self.tap.topics.values()),
                "messages_written": sum(self.bag.counts().values()),
                "messages_dropped": self.messages_dropped,
                "chunks_flushed": self.bag.chunks_flushed}

    def _on_message(self, tapped, data, receive_ns, source_ns, sequence) -> None:
        try:
            self.bag.write(tapped.topic, data, receive_ns, source_ns or receive_ns, sequence)
        except OSError as exc:          # counted, logged, WARN: the run goes on
            self.messages_dropped += 1
            self.get_logger().error(f"{self.output}: message on {tapped.topic} not written: "
                                    f"{exc}", throttle_duration_sec=5.0)
        self.last_message_wall_s = time.monotonic()

    def drain(self, executor, quiet_s: float = 0.3, deadline_s: float = 5.0) -> None:
        """Spin `executor` until no message came for quiet_s (wall) or deadline_s passed, so
        that what the publishers already sent reaches the file before it is closed."""
        end = time.monotonic() + deadline_s
        while time.monotonic() < end and time.monotonic() - self.last_message_wall_s < quiet_s:
            executor.spin_once(timeout_sec=0.05)

    def destroy_node(self):
        self.bag.close()
        counts = self.bag.counts()
        self.get_logger().info(f"wrote {self.output}: {sum(counts.values())} messages "
                               f"on {len(counts)} topics")
        return super().destroy_node()



class MissionTaps:
    """The optional taps of `rov-mission` in its own process and executor: a RecorderNode
    (record = a .mcap path) and a FoxgloveBridgeNode (foxglove_port = a port), either may be
    None. They join the graph before the vehicle nodes start; the recorder subscribes to the
    vehicle's topics at once (TOPIC_ROLES), so that it holds every sample of the run."""

    def __init__(self, record, foxglove_port, context, executor, say, **node_kwargs):
        """node_kwargs: given to both nodes (namespace)."""
        from rclpy.parameter import Parameter

        self.executor = executor
        self.nodes = []
        self.recorder = None
        if record is not None:
            self.recorder = RecorderNode(known=TOPIC_ROLES, context=context,
                                         parameter_overrides=[Parameter("output",
                                                                        value=str(record))],
                                         **node_kwargs)
            self.nodes.append(self.recorder)
            say(f"rov-mission: recording to {record}")
        if foxglove_port is not None:
            from rov_adaptive_control.ros.nodes.foxglove_bridge import FoxgloveBridgeNode

            bridge = FoxgloveBridgeNode(context=context, parameter_overrides=[
                Parameter("port", value=int(foxglove_port))], **node_kwargs)
            self.nodes.append(bridge)
            say(f"rov-mission: Foxglove live view on ws://127.0.0.1:{bridge.port}")
        for node in self.nodes:
            executor.add_node(node)

    def close(self, drain: bool) -> None:
        """drain: first let the messages already sent reach the recording."""
        if drain and self.recorder is not None:
            self.recorder.drain(self.executor)
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.nodes = []


def main(args=None):
    run_node(RecorderNode, args)


if __name__ == "__main__":
    main()
