"""Publishers and subscriptions of the nodes on the control loop, and the QoS check that
stands in for rclpy's default event handlers.

By default rclpy gives every publisher and subscription two event handlers (incompatible
QoS, incompatible type) that log a warning. They are waitables, and every executor wake walks
all of them in Python: some 20 in each loop process. In dds_bench at 100 Hz they took the p99
wrench latency from 1.9-2.1 ms to 2.4-2.6 ms. The loop's nodes create their endpoints without
them. Instead, once a second, they check the publishers on their input topics against the ROS
graph (incompatible_publishers) and report what does not match in /diagnostics and the log.
"""
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import QoSCompatibility, qos_check_compatible

NO_PUBLISHER_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)
NO_SUBSCRIPTION_EVENTS = SubscriptionEventCallbacks(use_default_callbacks=False)


def publisher(node, msg_type, topic: str, qos):
    """node.create_publisher without event handlers."""
    return node.create_publisher(msg_type, topic, qos, event_callbacks=NO_PUBLISHER_EVENTS)


def subscription(node, msg_type, topic: str, callback, qos, **kwargs):
    """node.create_subscription without event handlers (kwargs: raw, callback_group...)."""
    return node.create_subscription(msg_type, topic, callback, qos,
                                    event_callbacks=NO_SUBSCRIPTION_EVENTS, **kwargs)


def type_name(msg_type) -> str:
    """'nav_msgs/msg/Odometry' of the message class nav_msgs.msg.Odometry."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


def incompatible_publishers(node, sub) -> list:
    """'publisher node: why' for each publisher on sub's topic that it will never hear: a
    requested QoS the offer cannot meet (rclpy.qos.qos_check_compatible says ERROR) or
    another message type. A graph query: a few hundred us, for a 1 Hz health check."""
    expected = type_name(sub.msg_type)
    found = []
    for info in node.get_publishers_info_by_topic(sub.topic_name):
        who = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
        if info.topic_type != expected:
            found.append(f"{who}: type {info.topic_type}, not {expected}")
            continue
        compatibility, reason = qos_check_compatible(info.qos_profile, sub.qos_profile)
        if compatibility == QoSCompatibility.ERROR:
            found.append(f"{who}: {reason}")
    return found


def unheard_note(node, what: str, sub) -> str:
    """The health note on sub's unheard publishers (incompatible_publishers), also logged
    (throttled); '' when there are none. what names the input ("odometry", "wrench")."""
    unheard = incompatible_publishers(node, sub)
    if not unheard:
        return ""
    note = f"{what} publisher(s) never heard ({sub.topic_name}): " + "; ".join(unheard)
    node.get_logger().warn(note, throttle_duration_sec=5.0)
    return note
