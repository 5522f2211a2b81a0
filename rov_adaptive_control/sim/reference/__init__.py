"""ROS-free reference paths: eta_r(t), eta_r_dot(t) and v_r(t) from numpy only.

Frames and units as in rov_adaptive_control.model.kinematics: eta NED, nu FRD, SI, radians.
Each path can be scaled to a vehicle (make_path's scale and speed_mps): for a BlueROV2-sized
vehicle, SMALL_VEHICLE_SCALE and SMALL_VEHICLE_SPEED_MPS (the paper mission a quarter of its
size at 0.5 m/s: a 20 m x 5 m rounded rectangle, 2.5 m corners, dives from 1.25 m to 3.75 m).
"""
import dataclasses
import math
from rov_adaptive_control.sim.reference.base import ReferencePath, ReferenceSample
from rov_adaptive_control.sim.reference.helix import Helix, HelixParams
from rov_adaptive_control.sim.reference.lawnmower import LawnmowerParams, LawnmowerSurvey
from rov_adaptive_control.sim.reference.paper_mission import PaperMission, PaperMissionParams
from rov_adaptive_control.sim.reference.waypoints import WaypointPath, load_waypoints

_PATHS = {
    "paper_mission": (PaperMission, PaperMissionParams),
    "helix": (Helix, HelixParams),
    "lawnmower": (LawnmowerSurvey, LawnmowerParams),
}
# The paths of parameters (scaled by scale and speed_mps), and the path of a waypoints file
# (sim/reference/waypoints.py): make_path's waypoints_file.
BUILT_IN_PATHS = tuple(_PATHS)
WAYPOINTS = "waypoints"
PATH_NAMES = BUILT_IN_PATHS + (WAYPOINTS,)
# A path for a small vehicle (the BlueROV2 Heavy): a quarter of the size, at 0.5 m/s.
SMALL_VEHICLE_SCALE = 0.25
SMALL_VEHICLE_SPEED_MPS = 0.5


def _scaled(value, scale: float):
    """value (a number or nested tuples of numbers) times scale."""
    if isinstance(value, (tuple, list)):
        return tuple(_scaled(v, scale) for v in value)
    return value * scale


def check_scaling(scale: float, speed_mps: float) -> None:
    """ValueError naming scale or speed_mps (None: the path's own) when it is not finite
    and > 0."""
    for name, value in (("scale", scale), ("speed_mps", speed_mps)):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)
                                      and value > 0.0):
            raise ValueError(f"path {name} must be finite and > 0, got {value!r}")


def scaled_params(params, scale: float = 1.0, speed_mps: float = None):
    """params (a path's parameters) with every field of its LENGTH_FIELDS times scale and its
    speed U_mps replaced by speed_mps (None: kept). scale 1 and speed None: params itself.
    Raises ValueError naming scale or speed_mps when it is not finite and > 0."""
    check_scaling(scale, speed_mps)
    changes = {} if scale == 1.0 else {f: _scaled(getattr(params, f), scale)
                                       for f in params.LENGTH_FIELDS}
    if speed_mps is not None:
        changes["U_mps"] = float(speed_mps)
    return dataclasses.replace(params, **changes) if changes else params


def check_path_source(name: str, waypoints_file: str) -> None:
    """ValueError unless a waypoints file is given exactly when the path is WAYPOINTS (a
    file beside a built-in path would be silently ignored)."""
    if name == WAYPOINTS and not waypoints_file:
        raise ValueError(f"path = {WAYPOINTS!r} needs a waypoints file (waypoints_file, "
                         "rov-sim/rov-mission --waypoints FILE)")
    if name != WAYPOINTS and waypoints_file:
        raise ValueError(f"waypoints_file = {waypoints_file!r} needs path = {WAYPOINTS!r}, "
                         f"got path = {name!r}")


def waypoints_path(waypoints_file: str, scale: float = 1.0,
                   speed_mps: float = None) -> WaypointPath:
    """The WaypointPath of a waypoints file (load_waypoints), every waypoint's x, y, z times
    scale (the angles kept) and, when speed_mps is given, speed_max_mps = speed_mps (m/s)."""
    check_scaling(scale, speed_mps)
    params = load_waypoints(waypoints_file)
    changes = {}
    if scale != 1.0:
        changes["waypoints"] = tuple(tuple(v * scale if i < 3 else v for i, v in enumerate(w))
                                     for w in params.waypoints)
    if speed_mps is not None:
        changes["speed_max_mps"] = float(speed_mps)
    return WaypointPath(dataclasses.replace(params, **changes))


def make_path(name: str, scale: float = 1.0, speed_mps: float = None,
              waypoints_file: str = "", **kwargs) -> ReferencePath:
    """The path called name, its parameters' fields overridden by kwargs, then scaled:
    every length times scale (dimensionless) and the speed U_mps set to speed_mps (m/s;
    None: the path's own), scaled_params. WAYPOINTS: the path of waypoints_file
    (waypoints_path; check_path_source).

    make_path("helix", radius_m=5.0) is Helix(HelixParams(radius_m=5.0)). Raises ValueError
    for an unknown name or invalid parameters, TypeError for an unknown keyword.
    """
    if name not in PATH_NAMES:
        raise ValueError(f"unknown reference path {name!r}; valid names: {', '.join(PATH_NAMES)}")
    check_path_source(name, waypoints_file)
    if name == WAYPOINTS:
        return waypoints_path(waypoints_file, scale, speed_mps)
    path_class, params_class = _PATHS[name]
    return path_class(scaled_params(params_class(**kwargs), scale, speed_mps))


__all__ = ["ReferenceSample", "ReferencePath", "PaperMission", "PaperMissionParams", "Helix",
           "HelixParams", "LawnmowerSurvey", "LawnmowerParams", "make_path", "PATH_NAMES", "BUILT_IN_PATHS",
           "scaled_params", "WAYPOINTS", "check_path_source", "waypoints_path",
           "SMALL_VEHICLE_SCALE", "SMALL_VEHICLE_SPEED_MPS"]
