"""ROS-free reference paths: eta_r(t), eta_r_dot(t) and v_r(t) from numpy only.

Frames and units as in rov_adaptive_control.model.kinematics: eta NED, nu FRD, SI, radians.
"""
from rov_adaptive_control.sim.reference.base import ReferencePath, ReferenceSample
from rov_adaptive_control.sim.reference.helix import Helix, HelixParams
from rov_adaptive_control.sim.reference.lawnmower import LawnmowerParams, LawnmowerSurvey
from rov_adaptive_control.sim.reference.paper_mission import PaperMission, PaperMissionParams

_PATHS = {
    "paper_mission": (PaperMission, PaperMissionParams),
    "helix": (Helix, HelixParams),
    "lawnmower": (LawnmowerSurvey, LawnmowerParams),
}
PATH_NAMES = tuple(_PATHS)


def make_path(name: str, **kwargs) -> ReferencePath:
    """The path called name, its parameters' fields overridden by kwargs.

    make_path("helix", radius_m=5.0) is Helix(HelixParams(radius_m=5.0)). Raises ValueError
    for an unknown name or invalid parameters, TypeError for an unknown keyword.
    """
    if name not in _PATHS:
        raise ValueError(f"unknown reference path {name!r}; valid names: {', '.join(PATH_NAMES)}")
    path_class, params_class = _PATHS[name]
    return path_class(params_class(**kwargs))


__all__ = ["ReferenceSample", "ReferencePath", "PaperMission", "PaperMissionParams", "Helix",
           "HelixParams", "LawnmowerSurvey", "LawnmowerParams", "make_path", "PATH_NAMES"]
