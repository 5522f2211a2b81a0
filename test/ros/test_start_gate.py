"""The start gate (ros/start_gate.py): a node's first outputs wait until its writers have
matched the readers asked for, and then reach them in order from sample 0; a reader that
matched late (a volatile writer sends nothing to a reader it has not matched) misses
nothing of the run."""
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from conftest import ControllerDriver
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import CLOCK_QOS, RUN_READER_QOS

H = 0.05


def test_the_reference_holds_its_first_samples_until_its_reader_has_matched(spinner, inbox):
    reference = spinner.add(ReferenceNode(context=spinner.context, parameter_overrides=[
        Parameter("use_sim_time", value=True),
        Parameter("min_reference_subscribers", value=1)]))
    test = spinner.add(Node("clock_source", context=spinner.context))
    clock_pub = test.create_publisher(Clock, "/clock", CLOCK_QOS)
    inbox.wait(lambda _: clock_pub.get_subscription_count() >= 1, what="/clock matched")
    for n in range(3):
        clock_pub.publish(Clock(clock=rc.sample_stamp(n, H)))
    inbox.wait(lambda _: len(reference.start_gate.held) == 3, what="three /clock held")
    assert reference.published == 0 and reference.last_n is None
    # the reader joins after sample 2 was due: it still gets 0, 1, 2, in order
    test.create_subscription(Odometry, "/rov/reference", inbox.callback("reference"),
                             RUN_READER_QOS)
    inbox.wait(lambda ib: len(ib.get("reference")) >= 3, what="the held references")
    assert [rc.sample_index(m.header.stamp, H) for m in inbox.get("reference")] == [0, 1, 2]
    assert reference.start_gate.is_open and reference.start_gate.waited_s > 0.0
    clock_pub.publish(Clock(clock=rc.sample_stamp(3, H)))     # open: at once
    inbox.wait(lambda ib: len(ib.get("reference")) >= 4, what="sample 3")


def test_the_controller_holds_its_first_answer_until_every_state_reader_has_matched(
        spinner, inbox):
    controller = spinner.add(ControllerNode(context=spinner.context, parameter_overrides=[
        Parameter("min_state_subscribers", value=2)]))
    driver = ControllerDriver(spinner, inbox)       # one state reader
    driver.wait_matched()
    driver.publish_window(0)
    driver.odom_pub.publish(driver.odometry_msg())
    inbox.wait(lambda _: len(controller.start_gate.held) >= 1, what="answer 0 held")
    assert inbox.get("wrench") == [] and inbox.get("state") == []
    late = spinner.add(Node("late_state_reader", context=spinner.context))
    late.create_subscription(DiagnosticStatus, "/rov/controller/state",
                             inbox.callback("late state"), RUN_READER_QOS)
    tau = driver.wait_wrench(0)
    inbox.wait(lambda ib: len(ib.get("late state")) >= 1, what="state 0 at the late reader")
    assert rc.status_values(inbox.get("late state")[0])["sample"] == "0"
    assert len(tau) == 6 and controller.start_gate.is_open
