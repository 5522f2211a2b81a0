"""Read parameters of another node through its get_parameters service, asking again until
an answer comes.

An answer can be lost at start-up: rmw_fastrtps drops a service's response (the server
prints "RuntimeWarning: failed to send response (timeout): client will not receive
response") when the server's response writer has not matched the client's response reader
within the writer's max_blocking_time (100 ms). service_is_ready() on the client's side
only says that the server's request reader has matched, so a request sent as soon as it is
ready meets a server that may not know the client's reader yet: discovery runs per pair of
endpoints, and it is slow beside a loaded machine or under strace. Nothing sends the answer
again, and a client that asks once waits for ever (seen: a lock-step mission that never
took sample 0, its monitor waiting for the controller's K_p). GetParameters changes
nothing, so asking again is safe: a query with no answer after FIRST_WAIT_S asks again,
the wait doubling up to MAX_WAIT_S; the first answer to any of its requests completes it.
"""
import time

from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python

# No answer this long (steady s) after a request: ask again; then twice as long, up to
# MAX_WAIT_S (a loaded server's slow answer still completes the query when it comes).
FIRST_WAIT_S = 1.0
MAX_WAIT_S = 8.0


class ParameterQuery:
    """The values of `names` of node `server` (its full name, e.g. /adaptive_controller).

    Call poll() from the node's executor (a timer) until it returns the values (Python
    values in the order of names); an answer with a value not set (the server has not
    declared it yet) is no answer: the next poll asks again. Only a client of
    get_parameters is made (an AsyncParameterClient would be one of set_parameters too).
    """

    def __init__(self, node, server: str, names):
        self.node = node
        self.server = server
        self.names = list(names)
        self.client = node.create_client(GetParameters, f"{server}/get_parameters")
        self.values = None
        self.asked = 0                  # requests sent
        self._pending = []
        self._wait_s = FIRST_WAIT_S
        self._ask_again_at = 0.0

    def poll(self):
        """The values once answered, else None (a request is sent when due)."""
        if self.values is not None:
            return self.values
        now = time.monotonic()
        if (self._pending and now < self._ask_again_at) or not self.client.service_is_ready():
            return None
        if self._pending:
            self.node.get_logger().info(
                f"no answer from {self.client.srv_name} within {self._wait_s:g} s: asking "
                f"again (request {self.asked + 1}; an answer can be lost at start-up)")
            self._wait_s = min(2.0 * self._wait_s, MAX_WAIT_S)
        future = self.client.call_async(GetParameters.Request(names=self.names))
        future.add_done_callback(self._on_answer)
        self._pending.append(future)
        self.asked += 1
        self._ask_again_at = now + self._wait_s
        return None

    def _on_answer(self, future) -> None:
        if self.values is not None:
            return
        response = future.result()
        values = [] if response is None else \
            [parameter_value_to_python(v) for v in response.values]
        if len(values) == len(self.names) and all(v is not None for v in values):
            self.values = values
        for other in self._pending:     # answered, or not declared yet: ask at the next poll
            if other is not future:
                self.client.remove_pending_request(other)
        self._pending = []
