"""The limits of the controller's safety supervisor (control/supervisor.py), one frozen
dataclass; its field names are the adaptive_controller node's parameter names, its defaults
the node's parameter defaults (config/adaptive_controller.yaml)."""
from dataclasses import dataclass, fields

# [lo, hi] of each limit (the node declares the same ranges for its parameters).
LIMIT_RANGES = {
    "tau_max": (0.0, 1e9),
    "input_timeout_samples": (1, 1_000_000),
    "reference_timeout_samples": (1, 1_000_000),
    "odometry_timeout_s": (1e-3, 3600.0),
    "reference_timeout_s": (1e-3, 3600.0),
    "max_abs_position_m": (1.0, 1e9),
    "max_abs_velocity": (1e-3, 1e9),
    "max_estimate_deviation": (1.0, 1e9),
}


@dataclass(frozen=True)
class SafetyLimits:
    """The supervisor's limits; the field names are the node's parameter names.

    tau_max : (6,) saturation |tau_i| <= tau_max[i], N (X, Y, Z) and N m (K, M, N).
    input_timeout_samples : failsafe when the odometry skips more samples than this.
    reference_timeout_samples : failsafe when the newest reference window is older than
        this many samples at t_n (8: a 10-sample window less the two samples the law needs).
    odometry_timeout_s : failsafe after this long (wall s) without a new odometry sample.
    reference_timeout_s : failsafe when an odometry waited this long (wall s) for t_n, t_(n+1).
    max_abs_position_m : odometry / reference positions beyond +-this (m, NED) are refused.
    max_abs_velocity : body velocities and reference rates beyond +-this (m/s, rad/s) are
        refused: finite, but they would overflow the regressor (nu_i nu_j).
    max_estimate_deviation : failsafe when an estimate block moved more than this
        (Frobenius, units of its entries) from its initial value: runaway adaptation.
    """
    tau_max: tuple = (1e4,) * 6
    input_timeout_samples: int = 3
    reference_timeout_samples: int = 8
    odometry_timeout_s: float = 2.0
    reference_timeout_s: float = 2.0
    max_abs_position_m: float = 1e7
    max_abs_velocity: float = 1e3
    max_estimate_deviation: float = 1e6

    def __post_init__(self):
        # A list or an array (a ROS parameter, numpy) is kept as a tuple of floats.
        try:
            object.__setattr__(self, "tau_max", tuple(float(v) for v in self.tau_max))
        except (TypeError, ValueError):
            pass                        # validate() names it

    def validate(self) -> None:
        """ValueError naming the field and the value for anything out of its range."""
        tau_max = self.tau_max
        if not isinstance(tau_max, tuple) or len(tau_max) != 6:
            raise ValueError(f"SafetyLimits.tau_max must have 6 elements, got {tau_max!r}")
        lo, hi = LIMIT_RANGES["tau_max"]
        for i, v in enumerate(tau_max):
            if not (isinstance(v, float) and lo <= v <= hi):     # False for NaN too
                raise ValueError(f"SafetyLimits.tau_max[{i}] must be in [{lo:g}, {hi:g}] "
                                 f"N or N m, got {v!r}")
        for f in fields(self)[1:]:
            value = getattr(self, f.name)
            lo, hi = LIMIT_RANGES[f.name]
            integer = f.type is int
            if integer and (isinstance(value, bool) or not isinstance(value, int)):
                raise ValueError(f"SafetyLimits.{f.name} must be an integer, got {value!r}")
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and lo <= value <= hi):
                raise ValueError(f"SafetyLimits.{f.name} must be in [{lo:g}, {hi:g}], got "
                                 f"{value!r}")
