"""Parameter declaration helpers and the main() of every node (no equations here).

Every parameter is declared with a ParameterDescriptor: a description that states the unit,
a FloatingPointRange / IntegerRange where one applies, read_only for structure.
"""
import gc
import math

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

from rov_adaptive_control.ros.executor import LeanExecutor

# Reliable, volatile, deep enough that real-time mode never blocks on one slow reader.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
# Streams a recorder must see completely (wrench, ground truth, controller state): a reader
# that matches a few samples late still receives the last 1000 messages.
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The latest value is kept for late joiners (reference window, path).
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)

BIG = 1e9  # upper end of "practically unbounded" ranges


def float_range(lo: float, hi: float, step: float = 0.0) -> list:
    return [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=float(step))]


def int_range(lo: int, hi: int, step: int = 1) -> list:
    return [IntegerRange(from_value=int(lo), to_value=int(hi), step=int(step))]


def declare(node, name: str, default, description: str, *, read_only: bool = False,
            lo=None, hi=None, constraints: str = "", dynamic_typing: bool = False):
    """Declare one parameter with its descriptor; ranges from lo/hi by the default's type.

    rclpy enforces a range on scalar parameters only; on double arrays the range is stated in
    the descriptor (element-wise) and enforced by the node's own validation."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only,
                                     additional_constraints=constraints,
                                     dynamic_typing=dynamic_typing)
    if lo is not None and hi is not None:
        if isinstance(default, bool):
            pass
        elif default in (Parameter.Type.DOUBLE, Parameter.Type.DOUBLE_ARRAY):
            descriptor.floating_point_range = float_range(lo, hi)
        elif isinstance(default, int):
            descriptor.integer_range = int_range(lo, hi)
        elif isinstance(default, float):
            descriptor.floating_point_range = float_range(lo, hi)
        elif isinstance(default, (list, tuple)) and default and isinstance(default[0], float):
            descriptor.floating_point_range = float_range(lo, hi)
    return node.declare_parameter(name, default, descriptor)


def declare_tap_parameters(node, verb: str, depth: int) -> tuple:
    """The read-only parameters of a topic tap (mcap_recorder, foxglove_bridge):
    topic_prefixes, topics, depth (default `depth`) and discovery_period_s. Returns
    (TopicSelection, depth, discovery_period_s) of their values; verb says what the node does
    with a topic ("record", "serve")."""
    from rov_adaptive_control.io.recording import DEFAULT_PREFIXES, DEFAULT_TOPICS, TopicSelection

    ro = dict(read_only=True)
    declare(node, "topic_prefixes", list(DEFAULT_PREFIXES), f"{verb} every topic starting "
            "with one of these", constraints="absolute names", **ro)
    declare(node, "topics", list(DEFAULT_TOPICS), f"{verb} these topics too (exact names)",
            constraints="absolute names", **ro)
    declare(node, "depth", depth, "queue depth of each subscription, messages", lo=1,
            hi=100000, **ro)
    declare(node, "discovery_period_s", 0.2, "look for new topics this often, s", lo=1e-3,
            hi=60.0, **ro)
    g = lambda name: node.get_parameter(name).value  # noqa: E731
    selection = TopicSelection(prefixes=tuple(t for t in g("topic_prefixes") if t),
                               topics=tuple(t for t in g("topics") if t))
    return selection, g("depth"), g("discovery_period_s")


def check_vector(name: str, values, length, lo: float, hi: float, unit: str):
    """A list of floats of the given length(s), finite, within [lo, hi]; ValueError naming
    the rule otherwise."""
    lengths = (length,) if isinstance(length, int) else tuple(length)
    values = list(values)
    if len(values) not in lengths:
        raise ValueError(f"{name} must have {' or '.join(map(str, lengths))} elements, "
                         f"got {len(values)}")
    for i, v in enumerate(values):
        if not math.isfinite(v):
            raise ValueError(f"{name}[{i}] must be finite, got {v!r}")
        if v < lo or v > hi:
            raise ValueError(f"{name}[{i}] = {v!r} {unit} is outside [{lo:g}, {hi:g}]")
    return values


def freeze_startup_objects() -> None:
    """Move every object alive after start-up out of the cyclic collector's reach.

    rclpy, numpy and the messages leave some 10^5 long-lived objects; a full collection walks
    them all and stalls the callback that triggered it by milliseconds, at random samples.
    Frozen, a collection only walks what the loop allocated since."""
    gc.collect()
    gc.freeze()


def run_node(node_class, args=None) -> None:
    """main() body of every node, as ros2/demos demo_nodes_py talker does it, spun by
    LeanExecutor (rclpy's SingleThreadedExecutor with a short hot path)."""
    rclpy.init(args=args)
    node = node_class()
    executor = LeanExecutor()
    freeze_startup_objects()
    try:
        rclpy.spin(node, executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
