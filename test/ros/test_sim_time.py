"""With use_sim_time the controller and the reference read /clock once (their own checked
reader; rclpy's TimeSource reader is removed, ros/sim_time.py), and their ROS clocks follow
the /clock messages they admit."""
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import CLOCK_QOS
from rov_adaptive_control.ros.sim_time import clock_setter

H = 0.05


def _clock_readers(node):
    return [s for s in node.subscriptions if s.topic_name == "/clock"]


def test_one_clock_reader_each_and_the_ros_clock_follows_it(spinner, inbox):
    sim_time = [Parameter("use_sim_time", value=True), Parameter("h_s", value=H)]
    controller = ControllerNode(context=spinner.context, parameter_overrides=sim_time)
    reference = ReferenceNode(context=spinner.context, parameter_overrides=sim_time)
    for node in (controller, reference):
        assert _clock_readers(node) == [node.clock_sub]
    driver = Node("clock_driver", context=spinner.context)
    pub = driver.create_publisher(Clock, "/clock", CLOCK_QOS)
    for node in (controller, reference, driver):
        spinner.add(node)
    inbox.wait(lambda _: pub.get_subscription_count() >= 2, what="the two /clock readers")
    stamp = rc.sample_stamp(7, H)
    pub.publish(Clock(clock=stamp))
    inbox.wait(lambda _: all(n.get_clock().now().nanoseconds == rc.stamp_to_ns(stamp)
                             for n in (controller, reference)),
               what="both ROS clocks at /clock t_7")


def test_without_sim_time_nothing_is_removed(ros_context):
    node = Node("plain", context=ros_context)
    try:
        before = list(node.subscriptions)
        assert clock_setter(node) is None and list(node.subscriptions) == before
    finally:
        node.destroy_node()
