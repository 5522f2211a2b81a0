"""The parameters of reference_path (ros/nodes/reference.py)."""
from rov_adaptive_control.parameters.common import (H_S, PATH, PATH_SCALE, PATH_SPEED,
                                                    PATH_TOPIC, REFERENCE_TOPIC,
                                                    WAYPOINTS_FILE, WINDOW_TOPIC,
                                                    min_subscribers, path_source_rule)
from rov_adaptive_control.parameters.declaration import (DOUBLE, INTEGER, NodeParameters,
                                                         ParameterDeclaration)
from rov_adaptive_control.sim.reference.waypoints import WaypointParams

# The waypoint path's defaults: the source of the limits' defaults.
WAYPOINTS = WaypointParams()

P = ParameterDeclaration
REFERENCE_PATH = NodeParameters("reference_path", (
    PATH,
    PATH_SCALE,
    PATH_SPEED,
    WAYPOINTS_FILE,
    H_S,
    P("window_samples", INTEGER, 10, "samples per reference window (t_n ... t_(n+k-1)); at "
      "least 3: odometry n finds t_n and t_(n+1) in the window of t_(n-1) (in real time "
      "/clock t_n follows wrench n)", unit="samples", bounds=(3, 10000)),
    P("path_ds_m", DOUBLE, 0.5, "spacing of the published nav_msgs/Path", unit="m",
      bounds=(1e-3, 1e3)),
    min_subscribers("min_reference_subscribers", "reference_topic"),
    min_subscribers("min_window_subscribers", "window_topic"),
    REFERENCE_TOPIC,
    WINDOW_TOPIC,
    PATH_TOPIC,
    P("speed_max_mps", DOUBLE, WAYPOINTS.speed_max_mps, "speed limit of a path received on "
      "~/path (nav_msgs/Path, straight segments, rest to rest at each pose)", unit="m/s",
      bounds=(1e-3, 100.0), live=True),
    P("accel_max_mps2", DOUBLE, WAYPOINTS.accel_max_mps2, "acceleration limit of a path "
      "received on ~/path and of the stop of ~/hold", unit="m/s^2", bounds=(1e-3, 100.0),
      live=True),
), relations=(path_source_rule,))
