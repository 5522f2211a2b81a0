"""Hold a node's first outputs until its writers have matched the readers that must see them.

Commands and state are volatile (STATE_QOS): a reader a writer has not matched yet gets
nothing of what the writer publishes meanwhile. Discovery runs per pair of participants, so
a reader that has matched the writer on its side (the monitor's start check) may not yet be
matched on the writer's side; in lock-step a whole short run can go out before it is (seen:
a 2 s mission whose monitor got no controller state at all, beside a loaded machine). The
StartGate of a node holds what it would publish until each of its writers has matched (on
the writer's side: rmw's matched count) at least the number of readers asked for, then
hands the held items over in order and lets every later one through at once.
rov-mission asks for its monitor and recorder (ros/mission.py); 0 (the default of each
min_*_subscribers parameter) holds nothing.
"""
import time

from rclpy.clock import Clock, ClockType

# How often the held gate looks at the matched counts (steady clock), s.
CHECK_PERIOD_S = 0.01
# A gate still short of readers after this long (wall s) opens anyway, with a warning: a
# reader that never comes must not stop the vehicle's commands for good.
OPEN_AFTER_S = 30.0


class StartGate:
    """needs : ((publisher, minimum matched readers), ...); release : called with each held
    item, in order, when the gate opens (in an executor callback of node)."""

    def __init__(self, node, needs, release, open_after_s: float = OPEN_AFTER_S):
        self.node = node
        self.needs = [(pub, int(n)) for pub, n in needs if int(n) > 0]
        self.release = release
        self.open_after_s = open_after_s
        self.held = []
        self.waited_s = 0.0             # how long the first item waited, s (0: none held)
        self.is_open = not self.needs
        self._since = time.monotonic()
        self._timer = None if self.is_open else node.create_timer(
            CHECK_PERIOD_S, self._check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def short(self) -> list:
        """'topic: matched/needed' of each writer below its minimum."""
        return [f"{pub.topic_name}: {pub.get_subscription_count()}/{n}"
                for pub, n in self.needs if pub.get_subscription_count() < n]

    def passes(self, item) -> bool:
        """True when the gate is open (publish item now); else item is held for release."""
        if self.is_open:
            return True
        if not self.held:
            self._first_held = time.monotonic()
        self.held.append(item)
        return False

    def _check(self) -> None:
        short = self.short()
        if short and time.monotonic() - self._since < self.open_after_s:
            return
        if short:
            self.node.get_logger().warn(
                f"start: opening after {self.open_after_s:g} s without every reader matched "
                f"({', '.join(short)}): those readers miss the first samples")
        self.is_open = True
        self.node.destroy_timer(self._timer)
        self._timer = None
        held, self.held = self.held, []
        if held:
            self.waited_s = time.monotonic() - self._first_held
        for item in held:
            self.release(item)
