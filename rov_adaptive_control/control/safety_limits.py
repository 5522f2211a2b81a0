"""The limits of the controller's safety supervisor (control/supervisor.py): their defaults
(SafetyLimits), their ranges (LIMIT_RANGES) and their check (limit_value), declared here once.

The adaptive_controller node's parameters of the same names, declared in
rov_adaptive_control/parameters/controller.py, read their default and their range from here
(as the law parameters read theirs from ControllerConfig), so the control layer stands alone
and imports no declaration; the node's descriptors, config/adaptive_controller.yaml, the
the table of docs/nodes.md and rov-sim's limit flags are made from those declarations.

Where a limit's value is validated: here, in limit_value, and nowhere else. SafetyLimits.validate
applies it to every field, and the Supervisor validates every SafetyLimits it takes; the
declarations of the limits hand a value to limit_value instead of checking it themselves
(their `validator`), so a `ros2 param set`, a rov-sim flag and a SafetyLimits built in Python
are refused by the same rule with the same message. Why here: the limits guard the supervisor,
which the node, the offline simulator and Python callers all build, so the check all of them
get is the core's; a front end's own check would be a second copy of it. (rclpy also refuses
a scalar outside the range its ParameterDescriptor gives, before any callback: that is ROS's,
made from the same range.)
"""
import math
from dataclasses import dataclass, fields

# [lo, hi], inclusive, of each limit (of each element of tau_max).
LIMIT_RANGES = {
    "tau_max": (0.0, 1e9),
    "input_timeout_samples": (1, 1_000_000),
    "reference_timeout_samples": (1, 1_000_000),
    "odometry_timeout_s": (1e-3, 3600.0),
    "reference_timeout_s": (1e-3, 3600.0),
    "clock_timeout_s": (1e-3, 3600.0),
    "applied_wrench_wait_s": (0.0, 60.0),
    "max_abs_position_m": (1.0, 1e9),
    "max_abs_velocity": (1e-3, 1e9),
    "max_speed_m_s": (1e-3, 1e9),
    "rejoin_speed": (1e-3, 1e3),
    "rejoin_acceleration": (1e-4, 1e3),
    "max_estimate_deviation": (1.0, 1e9),
}
# tau_max has one element per DOF (X, Y, Z, K, M, N).
TAU_MAX_LENGTH = 6
# The limits counted in samples (integers); the others are floats.
SAMPLE_COUNTS = ("input_timeout_samples", "reference_timeout_samples")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _in_range(label: str, value, lo, hi) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{label} must be finite, got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{label} = {value!r} is outside [{lo:g}, {hi:g}]")


def limit_value(name: str, value):
    """`value` as the supervisor keeps limit `name` (tau_max: a tuple of 6 floats, N and N m;
    the sample counts: int; the others: float), or ValueError naming the limit and the value:
    the one check of every limit (see the module docstring).

    tau_max takes any sequence of 6 numbers (a list, a tuple, an array); a count must be an
    integer; bools are not numbers; every value must be finite and within LIMIT_RANGES."""
    lo, hi = LIMIT_RANGES[name]
    if name == "tau_max":
        try:
            elements = list(value) if not isinstance(value, (str, bytes, dict)) else None
        except TypeError:
            elements = None
        if elements is None or not all(_is_number(v) for v in elements):
            raise ValueError(f"tau_max must be {TAU_MAX_LENGTH} numbers, got {value!r}")
        if len(elements) != TAU_MAX_LENGTH:
            raise ValueError(f"tau_max must have {TAU_MAX_LENGTH} elements, got "
                             f"{len(elements)}: {value!r}")
        elements = tuple(float(v) for v in elements)
        for i, v in enumerate(elements):
            _in_range(f"tau_max[{i}]", v, lo, hi)
        return elements
    if name in SAMPLE_COUNTS:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{name} must be an integer, got {value!r}")
        _in_range(name, value, lo, hi)
        return int(value)
    if not _is_number(value):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    _in_range(name, value, lo, hi)
    return value


@dataclass(frozen=True)
class SafetyLimits:
    """The supervisor's limits; the field names are the node's parameter names, the
    defaults the node's parameter defaults (config/adaptive_controller.yaml).

    tau_max : (6,) saturation |tau_i| <= tau_max[i], N (X, Y, Z) and N m (K, M, N).
    input_timeout_samples : failsafe when the odometry skips more samples than this.
    reference_timeout_samples : failsafe when the newest reference window is older than
        this many samples at t_n (8: a 10-sample window less the two samples the law needs).
    odometry_timeout_s : failsafe after this long without a new odometry sample (wall s;
        with the supervisor's wait_for_clock mission s of the clock).
    reference_timeout_s : failsafe when an odometry waited this long (wall s; mission s with
        wait_for_clock) for t_n, t_(n+1).
    clock_timeout_s : with wait_for_clock, failsafe when neither a new odometry sample nor
        an advance of the clock came for this long (wall s): the plant, the clock's source,
        stopped, which the rules in mission time cannot see.
    applied_wrench_wait_s : odometry n that comes before the plant's applied wrench of
        sample n-1 waits for it this long at most (wall s; 0: it does not wait, and p_bar's
        tau_(n-1) is then the commanded wrench). The plant sends the two together, in an
        order the controller's executor does not keep; rov-mission sets 5 s in lock-step,
        where the clock stands still meanwhile and the run then equals the offline one.
    max_abs_position_m : odometry / reference positions beyond +-this (m, NED) are refused.
    max_abs_velocity : body velocities and reference rates beyond +-this (m/s, rad/s) are
        refused: finite, but they would overflow the regressor (nu_i nu_j).
    max_speed_m_s : odometry whose position moved faster than this from the previous
        sample's (|delta p| / (k h) over k samples) is refused: no real vehicle jumps.
    rejoin_speed, rejoin_acceleration : the bounds of the re-join trajectory (control/rejoin.py)
        that control starting mid-run (a restarted controller, a re-arm) follows from the
        measured pose to the path, m/s and rad/s, m/s^2 and rad/s^2.
    max_estimate_deviation : failsafe when an estimate block moved more than this
        (Frobenius, units of its entries) from its initial value: runaway adaptation.
    """
    tau_max: tuple = (1e4,) * TAU_MAX_LENGTH
    input_timeout_samples: int = 3
    reference_timeout_samples: int = 8
    odometry_timeout_s: float = 2.0
    reference_timeout_s: float = 2.0
    clock_timeout_s: float = 30.0
    applied_wrench_wait_s: float = 0.0
    max_abs_position_m: float = 1e7
    max_abs_velocity: float = 1e3
    max_speed_m_s: float = 10.0
    rejoin_speed: float = 0.2
    rejoin_acceleration: float = 0.05
    max_estimate_deviation: float = 1e6

    def __post_init__(self):
        # A list or an array of numbers (a ROS parameter, numpy) is kept as a tuple of
        # floats; anything else stays as given, for validate() to name.
        tau_max = self.tau_max
        try:
            numbers = not isinstance(tau_max, (str, bytes, dict)) and \
                all(_is_number(v) for v in tau_max)
        except TypeError:
            numbers = False
        if numbers:
            object.__setattr__(self, "tau_max", tuple(float(v) for v in tau_max))

    def validate(self) -> None:
        """ValueError naming the field and the value for anything out of its range
        (limit_value of every field)."""
        for f in fields(self):
            limit_value(f.name, getattr(self, f.name))
