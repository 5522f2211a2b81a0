"""The nodes' parameters on ROS, made from their declarations (rov_adaptive_control.parameters);
QoS profiles and the main() of every node (no equations here).

Every parameter is declared with a ParameterDescriptor made from its ParameterDeclaration: the
description with the unit, a FloatingPointRange / IntegerRange where it has bounds, read_only
unless it is live (or locked by its switch), the other rules as additional_constraints.
rclpy enforces the type, read-only and the range of scalars before any callback; the on-set
check refuses whatever else the declaration refuses (array lengths and element ranges, one
of, NaN in arrays, the node's relations) with the declaration's reason, and nothing changes.
"""
import gc
import sys

import rclpy
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy._rclpy_pybind11 import InvalidHandle, RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

from rov_adaptive_control.parameters import common
from rov_adaptive_control.parameters.declaration import (BOOL, DOUBLE, DOUBLE_ARRAY, INTEGER,
                                                         STRING, STRING_ARRAY)
from rov_adaptive_control.ros import profiling, scheduling, transport
from rov_adaptive_control.ros.executor import LeanExecutor
from rov_adaptive_control.ros.launcher import die_with_parent

# The nodes' diagnostics, relative like every topic of theirs: /diagnostics in the root
# namespace, NS/diagnostics for a namespaced vehicle (whose controller must not take another
# vehicle's "plant_sim finished" for its own).
DIAGNOSTICS_TOPIC = "diagnostics"

# QoS by role (docs/architecture.md, "QoS"). Every profile is reliable and keep-last.
# The sensor stream (/rov/odometry): volatile, deep enough that real time never blocks on one
# slow reader.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
# Commands and state (wrench, controller state, reference, reference window, ground truth):
# volatile, so that a reader gets only what is published after it matched (a late subscriber,
# a restarted thruster driver or `ros2 topic echo`, never receives an old command), and a
# small depth: at most the last 100 samples are kept for a reader's repairs (5 s at 20 Hz;
# in lock-step, which runs at some 450 samples/s, 0.2 s: with 10 a monitor or recorder that
# lagged 25 ms on a loaded machine lost wrenches of the run).
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
# Readers that keep every sample of a run (the mission monitor, the recorder's readers of
# the mission's topics): STATE_QOS with a deep reader queue, so that a reader that falls
# behind for a while loses nothing. They must match before sample 0: volatile writers keep
# nothing for late readers.
RUN_READER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)
# Only the path is latched: the latest value is kept for late joiners.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)

# The vehicle nodes' topics by role: (default name, relative: in the vehicle's namespace;
# type; QoS of the writer). "clock" is /clock, which rov-mission remaps into a vehicle's
# namespace (docs/architecture.md, "Namespaces"). A tap that must hold a whole run (the
# recorder of rov-mission) subscribes to them before the nodes start;
# test/ros/test_qos_roles.py checks the list against a running loop's graph.
TOPIC_ROLES = (
    (common.ODOMETRY_TOPIC.default, "nav_msgs/msg/Odometry", STREAM_QOS),
    (common.GROUND_TRUTH_TOPIC.default, "nav_msgs/msg/Odometry", STATE_QOS),
    (common.WRENCH_TOPIC.default, "geometry_msgs/msg/WrenchStamped", STATE_QOS),
    # with thrusters (a vehicle file's), the controller's command to the plant
    (common.THRUSTER_COMMAND_TOPIC.default, "sensor_msgs/msg/JointState", STATE_QOS),
    # the wrench the plant applied over a sample: fed back like a measurement
    (common.APPLIED_WRENCH_TOPIC.default, "geometry_msgs/msg/WrenchStamped", STREAM_QOS),
    (common.STATE_TOPIC.default, "diagnostic_msgs/msg/DiagnosticStatus", STATE_QOS),
    # the controller's plottable internals beside its state (ros/nodes/controller.py)
    ("rov/controller/wrench_law", "geometry_msgs/msg/WrenchStamped", STATE_QOS),
    ("rov/controller/wrench_applied", "geometry_msgs/msg/WrenchStamped", STATE_QOS),
    ("rov/controller/eta_error", "geometry_msgs/msg/TwistStamped", STATE_QOS),
    ("rov/controller/nu_error", "geometry_msgs/msg/TwistStamped", STATE_QOS),
    ("rov/controller/internals", "std_msgs/msg/Float64MultiArray", STATE_QOS),
    (common.REFERENCE_TOPIC.default, "nav_msgs/msg/Odometry", STATE_QOS),
    (common.WINDOW_TOPIC.default, "trajectory_msgs/msg/MultiDOFJointTrajectory", STATE_QOS),
    (common.PATH_TOPIC.default, "nav_msgs/msg/Path", LATCHED_QOS),
    ("clock", "rosgraph_msgs/msg/Clock", CLOCK_QOS),
)

ROS_TYPES = {BOOL: Parameter.Type.BOOL, INTEGER: Parameter.Type.INTEGER,
             DOUBLE: Parameter.Type.DOUBLE, STRING: Parameter.Type.STRING,
             DOUBLE_ARRAY: Parameter.Type.DOUBLE_ARRAY,
             STRING_ARRAY: Parameter.Type.STRING_ARRAY}
REFUSED = "refused, nothing changed"


# A node whose parameters are refused at start exits with this (as a bad command line).
EXIT_REFUSED_AT_START = 2


class RefusedAtStart(ValueError):
    """A parameter value (or a combination) the declarations refuse when the node starts:
    run_node prints it in one line and exits EXIT_REFUSED_AT_START."""


class RunEnded(Exception):
    """Raised by a node's callback to end its process with `exit_code` (no traceback): the
    node has logged `message` and published its last diagnostic."""

    def __init__(self, exit_code: int, message: str):
        super().__init__(message)
        self.exit_code = exit_code


def descriptor(declaration, locked: bool = False) -> ParameterDescriptor:
    """The ParameterDescriptor of a declaration; locked: read-only by its locked_by switch.

    A range is given to rclpy as FloatingPointRange (doubles, and each element of a double
    array, where rclpy does not enforce it: the on-set check does) or IntegerRange."""
    out = ParameterDescriptor(description=declaration.described(),
                              read_only=declaration.read_only or locked,
                              additional_constraints=declaration.constraints())
    if declaration.bounds is not None:
        lo, hi = declaration.bounds
        if declaration.kind in (DOUBLE, DOUBLE_ARRAY):
            out.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                           to_value=float(hi), step=0.0)]
        elif declaration.kind == INTEGER:
            out.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return out


def declare_parameters(node, parameters, *, check_sets: bool = True) -> dict:
    """Declare every parameter of `parameters` (a NodeParameters) on node, in order, and
    return their values by name, validated by the declarations and the relations
    (RefusedAtStart, a ValueError naming the parameter and the value: the node does not
    start). A declaration with
    locked_by is read-only when that switch (declared before it) is true.

    check_sets: add the on-set callback that refuses a set the declarations refuse. A node
    with its own on-set callback passes False and calls `refusal` first in it (rclpy calls the
    callback added last first, so a second one would run after the node's own)."""
    for declaration in parameters:
        locked = bool(declaration.locked_by) and \
            node.get_parameter(declaration.locked_by).value is True
        default = ROS_TYPES[declaration.kind] if declaration.default is None \
            else declaration.default
        node.declare_parameter(declaration.name, default, descriptor(declaration, locked))
    try:
        values = parameters.validate(current_values(node, parameters))
    except ValueError as exc:
        raise RefusedAtStart(str(exc)) from None
    if check_sets:
        def on_set(params):
            reason = refusal(parameters, params, current_values(node, parameters))
            return SetParametersResult(successful=not reason, reason=reason)
        node.add_on_set_parameters_callback(on_set)
    return values


def current_values(node, parameters) -> dict:
    """{name: value} of the node's parameters as rclpy holds them (None: unset)."""
    return {name: node.get_parameter_or(name).value for name in parameters.names()}


def refusal(parameters, params, current: dict) -> str:
    """'' when the set `params` (rclpy Parameters) keeps every rule of the declarations and
    the relations over `current` with the set applied; else the reason, naming the parameter
    and the value. Names the declarations do not hold (use_sim_time) are left to rclpy."""
    changes = {p.name: p.value for p in params if p.name in parameters}
    try:
        parameters.validate_changes(changes, current)
    except ValueError as exc:
        return f"{REFUSED}: {exc}"
    return ""


def freeze_startup_objects() -> None:
    """Move every object alive after start-up out of the cyclic collector's reach.

    rclpy, numpy and the messages leave some 10^5 long-lived objects; a full collection walks
    them all and stalls the callback that triggered it by milliseconds, at random samples.
    Frozen, a collection only walks what the loop allocated since."""
    gc.collect()
    gc.freeze()


def _signalled(exc: BaseException) -> bool:
    """exc is what a signal does to start-up: KeyboardInterrupt (SIGINT), or any error of a
    context that rclpy's signal handler has shut down (SIGINT, SIGTERM)."""
    return isinstance(exc, KeyboardInterrupt) or \
        (isinstance(exc, Exception) and not rclpy.ok())


def run_node(node_class, args=None, kernels: bool = False) -> None:
    """main() body of every node, as ros2/demos demo_nodes_py talker does it, spun by
    LeanExecutor (rclpy's SingleThreadedExecutor with a short hot path).

    A node rov-mission started ends with it (ros/launcher.py:die_with_parent).
    kernels : the node runs the core's numba kernels in its loop (the plant, the reference,
    the controller): they are loaded before the node starts (sim/warm_up.py), not mid-run.
    A callback that raises RunEnded ends the process with its exit code, without traceback;
    parameters refused at start (RefusedAtStart) end it with one line on stderr and exit
    EXIT_REFUSED_AT_START.
    Before rclpy starts: the DDS profile (ros/transport.py: loopback only unless the user
    chose otherwise); before the node (its DDS participant and threads): the scheduling
    asked for (ros/scheduling.py); the participant's shared-memory files are made 0600.
    SIGINT and SIGTERM end it with exit code 0 and no traceback in every state: while it
    starts (kernels, constructor), while it spins, and when the signal's shutdown of the
    context meets a callback that is publishing (RCLError / InvalidHandle while the context
    is no longer ok; the same errors while it is ok are raised). test/ros/
    test_clean_shutdown.py and bench/shutdown_bench.py check it.
    """
    die_with_parent()                   # started by rov-mission: end with it
    transport.select_profile()
    rclpy.init(args=args)
    try:
        if kernels:
            from rov_adaptive_control.sim.warm_up import load_kernels  # the core, loop nodes
            load_kernels()
        # after a possible compile, before the node's participant starts its threads
        for line in scheduling.apply_from_environment():
            print(f"{node_class.__name__}: {line}", file=sys.stderr, flush=True)
        with transport.restricted_shared_memory():
            node = node_class()
        executor = LeanExecutor()       # its guard condition needs a valid context too
    except RefusedAtStart as exc:       # one line, no traceback: nothing started
        print(f"{node_class.__name__}: refused at start: {exc}", file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        sys.exit(EXIT_REFUSED_AT_START)
    except BaseException as exc:
        if not _signalled(exc):
            raise
        rclpy.try_shutdown()            # Ctrl-C or SIGTERM while starting: no traceback
        return
    exit_code = 0
    try:
        freeze_startup_objects()
        with profiling.profiled(node_class.__name__):   # ROV_PROFILE_DIR (off: nothing)
            rclpy.spin(node, executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RunEnded as end:
        exit_code = end.exit_code
    except (RCLError, InvalidHandle):
        # A callback that was running when the signal handler shut the context down (a
        # timer publishing: "publisher's context is invalid"); anything else is a fault.
        if rclpy.ok():
            raise
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if exit_code:
        sys.exit(exit_code)
