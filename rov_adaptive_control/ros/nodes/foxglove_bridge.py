"""ROS 2 node `foxglove_bridge`: serves the /rov topics, /clock and /diagnostics live over the
Foxglove WebSocket protocol (foxglove-sdk server), bound to 127.0.0.1 only.

Each topic found in the graph becomes one Foxglove channel with the ROS type as schema
("pkg/msg/Type", ros2msg text with dependencies, as in the recordings) and message encoding
"cdr"; the CDR bytes go through untouched (raw subscriptions), so Foxglove decodes them exactly
as it decodes a recording. Open Foxglove, "Open connection", ws://127.0.0.1:PORT.

    python -m rov_adaptive_control.ros.nodes.foxglove_bridge --ros-args -p port:=8765
    rov-mission --foxglove 8765
"""
from dataclasses import dataclass

import foxglove
from rclpy.node import Node

from rov_adaptive_control.io.recording import TopicSelection, validate_tap_settings
from rov_adaptive_control.ros.topic_tap import TopicTap
from rov_adaptive_control.ros.parameters import declare, declare_tap_parameters, run_node

# Loopback only: the live view is for this machine; nothing is served to the network.
HOST = "127.0.0.1"
DEFAULT_PORT = 8765


@dataclass(frozen=True)
class BridgeConfig:
    """port: TCP port on 127.0.0.1 (0 = any free port, see FoxgloveBridgeNode.port);
    depth: queue of each subscription, messages; discovery_period_s: graph search period, s."""
    port: int = DEFAULT_PORT
    selection: TopicSelection = TopicSelection()
    depth: int = 10
    discovery_period_s: float = 0.2

    def validate(self) -> None:
        if not 0 <= self.port <= 65535:
            raise ValueError(f"BridgeConfig.port must be in [0, 65535], got {self.port!r}")
        validate_tap_settings("BridgeConfig", self.depth, self.discovery_period_s)
        self.selection.validate()


class FoxgloveBridgeNode(Node):
    """kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__("foxglove_bridge", **kwargs)
        ro = dict(read_only=True)
        declare(self, "port", DEFAULT_PORT, "TCP port of the WebSocket server on 127.0.0.1; 0 "
                "= any free port", lo=0, hi=65535, **ro)
        selection, depth, period_s = declare_tap_parameters(self, "serve", 10)
        self.config = BridgeConfig(port=self.get_parameter("port").value, selection=selection,
                                   depth=depth, discovery_period_s=period_s)
        self.config.validate()
        # A context of its own: the channels of this bridge go to its server only.
        self.fox_context = foxglove.Context()
        self.channels = {}
        self.server = foxglove.start_server(name="rov_adaptive_control", host=HOST,
                                            port=self.config.port, context=self.fox_context)
        self.tap = TopicTap(self, self.config.selection, self.config.depth,
                            self.config.discovery_period_s, self._on_topic, self._on_message)
        self.get_logger().info(f"Foxglove WebSocket server on ws://{HOST}:{self.port}")

    @property
    def port(self) -> int:
        """The port the server listens on (the chosen one when the parameter is 0)."""
        return self.server.port

    def _on_topic(self, tapped) -> None:
        self.channels[tapped.topic] = foxglove.Channel(
            tapped.topic, message_encoding="cdr", context=self.fox_context,
            schema=foxglove.Schema(name=tapped.type_name, encoding="ros2msg",
                                   data=tapped.definition.encode()))

    def _on_message(self, tapped, data, receive_ns, _source_ns, _sequence) -> None:
        self.channels[tapped.topic].log(bytes(data), log_time=receive_ns)

    def destroy_node(self):
        self.server.stop()
        return super().destroy_node()


def main(args=None):
    run_node(FoxgloveBridgeNode, args)


if __name__ == "__main__":
    main()
