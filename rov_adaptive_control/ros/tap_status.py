"""The /diagnostics status of a tap (the recorder, the Foxglove bridge): its counters, and a
level from the recent window (rov_adaptive_control.health): WARN while a counter of trouble
grew within the last RECENT_WINDOW_S, OK after that quiet period.

Published once a second (steady clock) on `diagnostics`, relative like every node's (so in
the tap's namespace), as one DiagnosticStatus named after the node.
"""
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType

from rov_adaptive_control.health import RECENT_WINDOW_S, RecentCounts
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.endpoints import publisher
from rov_adaptive_control.ros.parameters import DIAGNOSTICS_TOPIC

DIAGNOSTICS_PERIOD_S = 1.0


class TapStatus:
    """counters() -> {name: int} of the tap now; trouble: the names of those whose growth
    warns (said in the message as 'N name, the last within 10 s'); details() -> more
    (key, value) pairs. kwargs: wall_s (a monotonic clock, s; tests)."""

    def __init__(self, node, counters, trouble, details=lambda: (), wall_s=time.monotonic):
        self.node = node
        self.counters = counters
        self.trouble = tuple(trouble)
        self.details = details
        self.wall_s = wall_s
        self.recent = RecentCounts()
        self.pub = publisher(node, DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.timer = node.create_timer(DIAGNOSTICS_PERIOD_S, self.publish,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def status(self) -> DiagnosticStatus:
        counts = self.counters()
        now = self.wall_s()
        notes = [f"{counts[key]} {key.replace('_', ' ')}, the last within "
                 f"{RECENT_WINDOW_S:g} s" for key in self.trouble
                 if self.recent.recent(key, counts[key], now)]
        level = DiagnosticStatus.WARN if notes else DiagnosticStatus.OK
        return rc.status(self.node.get_name(), level, "; ".join(notes) or "ok",
                         list(counts.items()) + list(self.details()))

    def publish(self) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = [self.status()]
        self.pub.publish(msg)
