"""ROS 2 node `rov_foxglove_bridge` (not `foxglove_bridge`, the official Foxglove bridge's
name): serves the rov/ topics, clock and diagnostics of its namespace (/rov/..., /clock,
/diagnostics in the root namespace) live over the Foxglove WebSocket protocol (foxglove-sdk
server), bound to 127.0.0.1 only. Executables: `rov_foxglove_bridge`, and `foxglove_bridge`,
the same node under its former executable name.

Read-only, and for pages of this machine only: the SDK's server listens on a private
loopback port (any free one) and is reached through an OriginGate (io/origin_gate.py) on
`port`, which refuses (HTTP 403) a WebSocket handshake whose Origin is not local
(http(s)://localhost, 127.0.0.1 or [::1]; no Origin: a local non-browser client) and relays
only subscribe / unsubscribe requests. The SDK server offers no client publish, services or
parameters. There is no authentication: any local process can read what is served.

Each topic found in the graph becomes one Foxglove channel with the ROS type as schema
("pkg/msg/Type", ros2msg text with dependencies, as in the recordings) and message encoding
"cdr"; the CDR bytes go through untouched (raw subscriptions), so Foxglove decodes them exactly
as it decodes a recording. Open Foxglove, "Open connection", ws://127.0.0.1:PORT.

`diagnostics` (relative: in the bridge's namespace), once a second: status
`rov_foxglove_bridge` with clients_connected, clients_total, refused_origins,
dropped_requests, resubscribed (subscriptions the gate sent again after the SDK refused them
in its advertise race), channels, messages_served and the port; WARN while an Origin was refused or
a client request dropped within the last 10 s (ros/tap_status.py).

    rov_foxglove_bridge --ros-args -p port:=8765
    rov-mission --foxglove 8765
"""
import foxglove
from rclpy.node import Node

from rov_adaptive_control.io.origin_gate import OriginGate
from rov_adaptive_control.parameters.taps import FOXGLOVE_BRIDGE
from rov_adaptive_control.ros.nodes.recorder import tap_selection
from rov_adaptive_control.ros.parameters import declare_parameters, run_node
from rov_adaptive_control.ros.tap_status import TapStatus
from rov_adaptive_control.ros.topic_tap import TopicTap

# Loopback only: the live view is for this machine; nothing is served to the network.
HOST = "127.0.0.1"


class FoxgloveBridgeNode(Node):
    """kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__(FOXGLOVE_BRIDGE.node, **kwargs)
        p = declare_parameters(self, FOXGLOVE_BRIDGE)
        # A context of its own: the channels of this bridge go to its server only.
        self.fox_context = foxglove.Context()
        self.channels = {}
        # No capabilities: nothing but subscriptions; reached only through the gate.
        self.server = foxglove.start_server(name="rov_adaptive_control", host=HOST, port=0,
                                            context=self.fox_context, capabilities=[])
        try:
            self.gate = OriginGate(HOST, p["port"], self.server.port)
        except OSError:
            self.server.stop()
            raise
        self.tap = TopicTap(self, tap_selection(p, self.get_namespace()), p["depth"],
                            p["discovery_period_s"],
                            self._on_topic, self._on_message)
        self.messages_served = 0
        self.tap_status = TapStatus(self, self.counters, ("refused_origins", "dropped_requests"),
                                lambda: (("port", self.port),))
        self.get_logger().info(f"Foxglove WebSocket server on ws://{HOST}:{self.port}")

    def counters(self) -> dict:
        """The bridge's counters for /diagnostics: clients connected now and in all, pages
        refused for their Origin, client requests not relayed, subscriptions sent again,
        channels, messages served."""
        gate = self.gate.counters
        return {"clients_connected": gate["clients_connected"], "clients_total": gate["clients"],
                "refused_origins": gate["refused_origins"],
                "dropped_requests": gate["dropped_requests"],
                "resubscribed": gate["resubscribed"],
                "channels": len(self.channels), "messages_served": self.messages_served}

    @property
    def port(self) -> int:
        """The port the clients connect to (the chosen one when the parameter is 0)."""
        return self.gate.port

    def _on_topic(self, tapped) -> None:
        self.channels[tapped.topic] = foxglove.Channel(
            tapped.topic, message_encoding="cdr", context=self.fox_context,
            schema=foxglove.Schema(name=tapped.type_name, encoding="ros2msg",
                                   data=tapped.definition.encode()))

    def _on_message(self, tapped, data, receive_ns, _source_ns, _sequence) -> None:
        self.channels[tapped.topic].log(bytes(data), log_time=receive_ns)
        self.messages_served += 1

    def destroy_node(self):
        self.gate.stop()
        self.server.stop()
        return super().destroy_node()


def main(args=None):
    run_node(FoxgloveBridgeNode, args)


if __name__ == "__main__":
    main()
