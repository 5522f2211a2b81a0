"""A node's ROS clock set by its own, checked /clock reader instead of a second reader.

With use_sim_time rclpy's TimeSource subscribes /clock for every node (best effort, depth 1)
to set the node's ROS clock. A node that reads /clock itself (the controller, the reference:
reliable, the one-writer rule) then got every sample twice: two DDS deliveries, two wake-ups
of its executor, two callbacks per sample. `clock_setter(node)` removes rclpy's reader and
returns the function that sets the ROS clock from a Clock message; the node calls it for
each /clock it admits, so its ROS clock (timers on it, message stamps) follows only the
messages of the one /clock writer. When rclpy's TimeSource is not shaped as expected (its
private `_clock_sub` and `clock_callback`), nothing is removed and None is returned: the
ROS clock then follows rclpy's reader as before.
"""


def clock_setter(node):
    """Remove node's TimeSource /clock subscription (use_sim_time true); the TimeSource's
    callback that sets the node's ROS clock from a rosgraph_msgs/Clock, or None (nothing
    changed: rclpy's reader is there, or use_sim_time is false)."""
    source = getattr(node, "_time_source", None)
    sub = getattr(source, "_clock_sub", None)
    setter = getattr(source, "clock_callback", None)
    if sub is None or setter is None or sub not in node.subscriptions:
        return None
    node.destroy_subscription(sub)
    source._clock_sub = None
    return setter
