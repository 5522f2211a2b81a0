"""A user-supplied path: straight segments between waypoints, time-parametrised within a
speed and an acceleration limit.

Earth frame NED, m and rad. Each waypoint is a pose [x, y, z, psi] (phi = theta = 0) or
[x, y, z, phi, theta, psi]. The vehicle starts at rest at the first waypoint and stops at
every waypoint (rest to rest): on segment k the pose moves along the straight line
eta_k + sigma (eta_(k+1) - eta_k), each angle the shorter way round (its change wrapped to
(-pi, pi]), with sigma(t) a trapezoidal profile (constant acceleration, cruise, constant
deceleration; a triangle on short segments). The profile's rate and acceleration are the
largest that keep the translation within speed_max_mps and accel_max_mps2 and every angle
within angular_speed_max_radps and angular_accel_max_radps2, so eta_r_dot is continuous and
eta_r's second derivative bounded: the deadbeat law's wrench follows an acceleration, not a
step of the velocity. After the last waypoint the pose is held there (eta_r_dot = 0).

File format (`load_waypoints`; documented in docs/nodes.md, "Waypoints file"), YAML:

    speed_max_mps: 0.5            # optional, defaults of WaypointParams
    accel_max_mps2: 0.1
    angular_speed_max_radps: 0.2
    angular_accel_max_radps2: 0.1
    waypoints:                    # at least one; [x, y, z, psi] or [x, y, z, phi, theta, psi]
      - [0.0, 0.0, 5.0, 0.0]
      - [10.0, 0.0, 5.0, 1.5708]
"""
import math
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.model.kinematics import pitch_is_locked, wrap
from rov_adaptive_control.sim.reference.base import (ReferencePath, check_spacing,
                                                     is_finite_number, require,
                                                     require_positive)

WAYPOINT_KEYS = ("speed_max_mps", "accel_max_mps2", "angular_speed_max_radps",
                 "angular_accel_max_radps2", "waypoints")


def as_poses(waypoints) -> np.ndarray:
    """(N, 6) float poses of waypoints given as [x, y, z, psi] or [x, y, z, phi, theta, psi]
    rows; ValueError naming the first bad one."""
    rows = []
    for i, w in enumerate(waypoints):
        values = list(w) if isinstance(w, (list, tuple, np.ndarray)) else None
        if values is None or len(values) not in (4, 6) or \
                not all(is_finite_number(v) for v in values):
            raise ValueError(f"waypoint {i} must be 4 ([x, y, z, psi]) or 6 ([x, y, z, phi, "
                             f"theta, psi]) finite numbers (m, rad), got {w!r}")
        if len(values) == 4:
            values = values[:3] + [0.0, 0.0] + values[3:]
        if pitch_is_locked(float(values[4])):
            raise ValueError(f"waypoint {i}: theta {values[4]!r} rad is at the gimbal lock "
                             "(+-pi/2)")
        rows.append([float(v) for v in values])
    return np.array(rows, dtype=float).reshape(-1, 6)


@dataclass(frozen=True)
class WaypointParams:
    """waypoints : rows [x, y, z, psi] or [x, y, z, phi, theta, psi] (NED, m, rad), >= 1.
    speed_max_mps, accel_max_mps2 : limits of the translation's speed and acceleration.
    angular_speed_max_radps, angular_accel_max_radps2 : limits of each Euler angle's rate and
    its derivative."""
    waypoints: tuple = ((0.0, 0.0, 0.0, 0.0),)
    speed_max_mps: float = 0.5
    accel_max_mps2: float = 0.1
    angular_speed_max_radps: float = 0.2
    angular_accel_max_radps2: float = 0.1

    def validate(self) -> None:
        """Raise ValueError naming the first bad field and its value."""
        require_positive(self, "speed_max_mps", "accel_max_mps2", "angular_speed_max_radps",
                         "angular_accel_max_radps2")
        require(self, "waypoints", isinstance(self.waypoints, (list, tuple, np.ndarray))
                and len(self.waypoints) >= 1, "hold at least one waypoint")
        as_poses(self.waypoints)


def trapezoid(duration_s: float, accel_s: float, rate: float, tau_s: float) -> tuple:
    """(sigma, d sigma/dt) in [0, 1] of a rest-to-rest profile at tau_s after its start:
    constant acceleration for accel_s, cruise at `rate`, constant deceleration, ending at
    duration_s (accel_s = duration_s / 2: a triangle)."""
    if tau_s <= 0.0:
        return 0.0, 0.0
    if tau_s >= duration_s:
        return 1.0, 0.0
    a = rate / accel_s
    if tau_s < accel_s:
        return 0.5 * a * tau_s * tau_s, a * tau_s
    left = duration_s - tau_s
    if left < accel_s:
        return 1.0 - 0.5 * a * left * left, a * left
    return 0.5 * rate * accel_s + rate * (tau_s - accel_s), rate


class WaypointPath(ReferencePath):
    """Rest-to-rest straight segments between the waypoints (module docstring)."""

    def __init__(self, params: WaypointParams = WaypointParams()):
        params.validate()
        self.params = params
        poses = as_poses(params.waypoints)
        # The pose after each segment, the angles unwrapped along the shorter turns.
        points = [poses[0]]
        for pose in poses[1:]:
            step = pose - points[-1]
            step[3:] = [wrap(float(d)) for d in step[3:]]
            if np.any(step != 0.0):         # a repeated waypoint is no segment
                points.append(points[-1] + step)
        self.points = np.array(points)
        self._segments = []                 # (t_start, duration, accel_s, rate, start, step)
        t = 0.0
        for start, end in zip(self.points[:-1], self.points[1:]):
            step = end - start
            length = float(np.linalg.norm(step[:3]))
            turn = float(np.max(np.abs(step[3:])))
            # sigma's largest rate and acceleration within both limits
            rate = min(params.speed_max_mps / length if length > 0.0 else math.inf,
                       params.angular_speed_max_radps / turn if turn > 0.0 else math.inf)
            accel = min(params.accel_max_mps2 / length if length > 0.0 else math.inf,
                        params.angular_accel_max_radps2 / turn if turn > 0.0 else math.inf)
            if rate * rate / accel >= 1.0:  # never reaches the rate: a triangle
                accel_s = math.sqrt(1.0 / accel)
                rate = accel * accel_s
                duration = 2.0 * accel_s
            else:
                accel_s = rate / accel
                duration = 1.0 / rate + accel_s
            self._segments.append((t, duration, accel_s, rate, start, step))
            t += duration
        self.duration_s = t

    def _pose_and_rate(self, t_s: float) -> tuple:
        segments = self._segments
        for t0, duration, accel_s, rate, start, step in segments:
            if t_s < t0 + duration:
                sigma, sigma_dot = trapezoid(duration, accel_s, rate, t_s - t0)
                return start + sigma * step, sigma_dot * step
        return self.points[-1].copy(), np.zeros(6)

    def _poses_and_rates(self, t_s: np.ndarray) -> tuple:
        rows = [self._pose_and_rate(float(t)) for t in t_s]
        return (np.array([r[0] for r in rows]).reshape(-1, 6),
                np.array([r[1] for r in rows]).reshape(-1, 6))

    def polyline(self, ds_m: float) -> np.ndarray:
        """eta_r (N, 6) along the segments at steps of at most ds_m (m) in position; every
        waypoint is a row."""
        check_spacing(ds_m)
        rows = [self.points[0]]
        for _t0, _d, _a, _r, start, step in self._segments:
            n = max(1, math.ceil(float(np.linalg.norm(step[:3])) / ds_m))
            rows += [start + (k / n) * step for k in range(1, n + 1)]
        return np.array(rows)


def load_waypoints(path) -> WaypointParams:
    """The WaypointParams of a YAML waypoints file (module docstring); ValueError naming the
    file and what is wrong."""
    import yaml

    with open(path) as f:
        try:
            data = yaml.safe_load(f)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            what = getattr(exc, "problem", None) or type(exc).__name__
            raise ValueError(f"{path}: not YAML{where}: {what}") from None
    if not isinstance(data, dict) or "waypoints" not in data:
        raise ValueError(f"{path}: a mapping with 'waypoints' expected")
    unknown = sorted(set(data) - set(WAYPOINT_KEYS))
    if unknown:
        raise ValueError(f"{path}: unknown keys {unknown}; valid: {', '.join(WAYPOINT_KEYS)}")
    rows = data["waypoints"]
    if not isinstance(rows, list):
        raise ValueError(f"{path}: waypoints must be a list of [x, y, z, psi] or [x, y, z, "
                         f"phi, theta, psi] rows, got {rows!r}")
    values = dict(data, waypoints=tuple(tuple(w) if isinstance(w, list) else w for w in rows))
    params = WaypointParams(**values)
    try:
        params.validate()
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return params
