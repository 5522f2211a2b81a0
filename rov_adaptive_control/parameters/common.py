"""Declarations several nodes share: the sampling period, the path and the topic names.

One object per parameter, whichever nodes declare it: `rov-mission --h` hands h_s to every
node whose NodeParameters holds H_S. The scenario defaults are those of the offline
simulator's Scenario (sim/scenario.py), so a node and `rov-sim` start from the same numbers.
"""
from rov_adaptive_control.model.vehicle_file import load_vehicle, vehicle_names
from rov_adaptive_control.parameters.declaration import (DOUBLE, INTEGER, STRING,
                                                         STRING_ARRAY, ParameterDeclaration)
from rov_adaptive_control.sim.reference import PATH_NAMES, WAYPOINTS, check_path_source
from rov_adaptive_control.sim.reference.waypoints import load_waypoints
from rov_adaptive_control.sim.scenario import Scenario

# The offline simulator's defaults: the source of every scenario parameter's default.
SCENARIO = Scenario()
# Upper end of "practically unbounded" ranges.
BIG = 1e9

H_S = ParameterDeclaration(
    "h_s", DOUBLE, SCENARIO.h_s, "sampling period h; every node of a mission takes the same "
    "one, and the stamps of the samples lie on the grid n h", unit="s", bounds=(1e-4, 10.0))
PATH = ParameterDeclaration(
    "path", STRING, SCENARIO.path, "reference path: the reference node serves it, the plant "
    "starts at its eta_r(0) + initial_offset", choices=PATH_NAMES)
PATH_SCALE = ParameterDeclaration(
    "path_scale", DOUBLE, SCENARIO.path_scale, "size of the path: every length and depth of "
    "its geometry times this (a BlueROV2: 0.25, the paper mission a quarter of its size); "
    "every node of a mission takes the same one", unit="dimensionless", bounds=(1e-3, 1e3))
PATH_SPEED = ParameterDeclaration(
    "path_speed_mps", DOUBLE, SCENARIO.path_speed_mps, "speed along the path (the paper "
    "mission's and the helix's cruise speed, the lawnmower's mean leg speed); unset: the "
    "path's own (1, 1 and 0.5 m/s; a BlueROV2: 0.5); every node of a mission takes the same "
    "one", unit="m/s", bounds=(1e-3, 100.0))



def _waypoints_problem(value: str) -> str:
    """"" if value is empty or names a waypoints file that loads, else what is wrong."""
    if not value:
        return ""
    try:
        load_waypoints(value)
    except OSError as exc:
        return f"cannot read the waypoints file: {exc.strerror or exc}"
    except ValueError as exc:
        return str(exc).removeprefix(f"{value}: ")
    return ""


WAYPOINTS_FILE = ParameterDeclaration(
    "waypoints_file", STRING, SCENARIO.waypoints_file, f"YAML waypoints file of path = "
    f"{WAYPOINTS} (NED, m, rad; limits; docs/nodes.md, Waypoints file); empty for the "
    "built-in paths; every node of a mission takes the same one",
    check=_waypoints_problem, check_text="empty, or a waypoints file that loads",
    rule=f"set exactly when path = {WAYPOINTS}")


def path_source_rule(values: dict) -> None:
    """The relation of path and waypoints_file (sim.reference.check_path_source)."""
    check_path_source(values["path"], values["waypoints_file"])


def _vehicle_problem(value: str) -> str:
    """"" if value names a vehicle file that passes its checks, else why not."""
    try:
        load_vehicle(value)
    except ValueError as exc:
        return str(exc)
    return ""


VEHICLE = ParameterDeclaration(
    "vehicle", STRING, SCENARIO.vehicle, "vehicle description file: a name in "
    "config/vehicles/ or a path (docs/vehicles.md); every node of a mission takes the same one",
    check=_vehicle_problem, check_text="a vehicle file that passes its checks (known: "
    + ", ".join(vehicle_names()) + ")")


# Topic names are relative: they resolve in the node's namespace (/rov/odometry in the root
# namespace, /vehicle2/rov/odometry under -r __ns:=/vehicle2).
RELATIVE_NAME = "relative names resolve in the node's namespace"


def topic(name: str, default: str, what: str) -> ParameterDeclaration:
    """A read-only topic name parameter."""
    return ParameterDeclaration(name, STRING, default, what, rule=RELATIVE_NAME)


ODOMETRY_TOPIC = topic("odometry_topic", "rov/odometry", "measured state (nav_msgs/Odometry)")
WRENCH_TOPIC = topic("wrench_topic", "rov/wrench",
                     "commanded wrench (geometry_msgs/WrenchStamped)")
WINDOW_TOPIC = topic("window_topic", "rov/reference/window",
                     "reference window (trajectory_msgs/MultiDOFJointTrajectory)")
GROUND_TRUTH_TOPIC = topic("ground_truth_topic", "rov/odometry/ground_truth",
                           "true state (nav_msgs/Odometry)")
REFERENCE_TOPIC = topic("reference_topic", "rov/reference",
                        "eta_r and v_r (nav_msgs/Odometry)")
PATH_TOPIC = topic("path_topic", "rov/reference/path", "whole path (nav_msgs/Path)")
STATE_TOPIC = topic("state_topic", "rov/controller/state",
                    "law internals (diagnostic_msgs/DiagnosticStatus)")
THRUSTER_COMMAND_TOPIC = topic("thruster_command_topic", "rov/thrusters/command",
                               "thruster force commands (sensor_msgs/JointState: name = the "
                               "vehicle file's thrusters, effort in N, stamped t_n)")
APPLIED_WRENCH_TOPIC = topic("applied_wrench_topic", "rov/wrench/applied",
                             "the wrench the plant applied over sample n (geometry_msgs/"
                             "WrenchStamped, stamped t_n), published before sample n+1's "
                             "odometry")
FAILED_THRUSTERS = ParameterDeclaration(
    "failed_thrusters", STRING_ARRAY, [""], "thrusters known to have failed: the allocation "
    "leaves them out from the next sample on (besides those found from the applied wrench's "
    "residual; empty entries are ignored)", live=True)


def min_subscribers(name: str, topic_parameter: str) -> ParameterDeclaration:
    """A read-only start condition (ros/start_gate.py): the node's first outputs wait until
    the writer of topic_parameter's topic has matched this many readers (0: no wait)."""
    return ParameterDeclaration(
        name, INTEGER, 0, f"hold the node's first outputs until the writer on {topic_parameter} "
        "has matched this many readers (a volatile writer sends nothing to a reader it has not "
        "matched; rov-mission counts its monitor and recorder), at most 30 s; 0: no wait",
        bounds=(0, 100))
