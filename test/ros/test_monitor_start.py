"""The mission monitor's start when a parameter service's answer is lost.

rmw_fastrtps drops a response whose reader the server has not matched yet ("failed to send
response (timeout): client will not receive response", ros/parameter_query.py). Seen in a
CI run of test_every_send_of_a_mission_goes_to_loopback (a lock-step mission under strace):
the controller dropped its answer to the monitor's K_p request, the monitor never asked
again and never made its ground-truth reader, and the plant waited for that reader until
rov-mission's no-progress watchdog ended the run (exit 4, sample 0). Here the fake
controller and reference drop their first answer the same way.
"""
from rcl_interfaces.srv import GetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter

from rov_adaptive_control.ros.monitor import MissionMonitor
from rov_adaptive_control.ros.parameter_query import ParameterQuery
from rov_adaptive_control.sim.scenario import Scenario


class LosesFirstAnswer:
    """get_parameters of node `name` (no other parameter service) answering `values`, whose
    first response is dropped as rmw drops a response to an unmatched reader."""

    def __init__(self, spinner, name: str, values: dict):
        self.values = values
        self.requests = 0
        self.sent = 0
        node = spinner.add(Node(name, context=spinner.context,
                                start_parameter_services=False))
        self.service = node.create_service(GetParameters, f"/{name}/get_parameters",
                                           self._answer)
        send = self.service.send_response

        def send_all_but_the_first(response, header):
            self.sent += 1
            if self.sent > 1:
                send(response, header)
        self.service.send_response = send_all_but_the_first

    def _answer(self, request, response):
        self.requests += 1
        response.values = [Parameter(n, value=self.values[n]).get_parameter_value()
                           for n in request.names]
        return response


def test_the_monitor_asks_again_when_an_answer_is_lost(spinner, inbox):
    k_p = [2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    controller = LosesFirstAnswer(spinner, "adaptive_controller", {"K_p": k_p})
    reference = LosesFirstAnswer(spinner, "reference_path", {"h_s": 0.05})
    monitor = spinner.add(MissionMonitor(Scenario(duration_s=1.0), "DAC", "lockstep",
                                         context=spinner.context))
    inbox.wait(lambda _: monitor.K_p is not None, what="the monitor's K_p")
    assert monitor.K_p.diagonal().tolist() == k_p
    inbox.wait(lambda _: reference.sent >= 2 and "h_s not read" not in monitor.held_line(),
               what="the reference's h_s")
    assert controller.requests >= 2 and reference.requests >= 2


def test_a_query_takes_the_first_answer_and_drops_the_other_requests(spinner, inbox):
    """A slow answer still counts: the query keeps every request it sent until one is
    answered, then forgets the others."""
    server = LosesFirstAnswer(spinner, "slow_server", {"h_s": 0.1})
    asker = spinner.add(Node("asker", context=spinner.context))
    query = ParameterQuery(asker, "/slow_server", ["h_s"])
    asker.create_timer(0.02, query.poll)
    inbox.wait(lambda _: query.values is not None, what="the answer")
    assert query.values == [0.1] and query.asked >= 2
    assert query.client._pending_requests == {}
