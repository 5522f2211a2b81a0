"""The parameters of adaptive_controller (ros/nodes/controller.py), and the ControllerConfig
they make.

Each law parameter's value is checked here on its own (type, length, range, one of). What
ties the values together is checked by the core when the node builds the law from them: the
gains' symmetry and definiteness (control/gains.py), DAC's sampling conditions (42)-(43) at
the running h, h sigma < 1 (control/robust.py). The one relation of this node's interface is
the number of gamma values for the design.

The safety limits (tau_max, the timeouts, the input ranges, max_estimate_deviation) are the
supervisor's: each declaration takes its type, default and range from
control/safety_limits.py and hands a value to that module's limit_value, the one check of a
limit (a SafetyLimits built in Python must be refused as a set is, and the control layer
imports no declaration); this module only adds what ROS needs: description, unit, live and
the lock.
"""
from dataclasses import fields, replace
from functools import partial

from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.control.gains import DAAC_BLOCKS, DAC_BLOCKS, TAU2_RULES
from rov_adaptive_control.control.laws import DESIGNS
from rov_adaptive_control.control.robust import RobustAdaptation
from rov_adaptive_control.control.safety_limits import (LIMIT_RANGES, TAU_MAX_LENGTH,
                                                        SafetyLimits, limit_value)
from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.parameters.common import (APPLIED_WRENCH_TOPIC, BIG, H_S,
                                                    FAILED_THRUSTERS, ODOMETRY_TOPIC,
                                                    STATE_TOPIC,
                                                    THRUSTER_COMMAND_TOPIC, VEHICLE,
                                                    min_subscribers,
                                                    WINDOW_TOPIC, WRENCH_TOPIC)
from rov_adaptive_control.parameters.declaration import (BOOL, DOUBLE, DOUBLE_ARRAY, INTEGER,
                                                         STRING, STRING_ARRAY, NodeParameters,
                                                         ParameterDeclaration)

# The offline simulator's defaults: the source of the law parameters' defaults; the
# supervisor's: the source of the limits' defaults, ranges and check.
CONFIG = ControllerConfig()
ROBUST = CONFIG.robust
LIMITS = SafetyLimits()
SAFETY_FIELDS = {f.name: f.type for f in fields(SafetyLimits)}
GAIN_MAX = 1e9
LOCK = "lock_safety_limits"
LOCK_GAINS = "lock_gains"
# The gains that can destabilise the law: with lock_gains true the node refuses any set of
# them (its on-set check; not read-only descriptors, so that the node can still show the
# values it chose for unset K_p, K_v at start).
LOCKED_GAINS = ("design", "K_p", "K_v", "M_lower", "gamma", "tau2_rule")
BLOCKS = {"DAC": DAC_BLOCKS, "DAAC": DAAC_BLOCKS}
# What a new law is built from at the next sample; tau_max goes with them, so that a new
# limit also starts at a sample boundary.
LAW_PARAMETERS = ("design", "K_p", "K_v", "M_lower", "gamma", "tau2_rule", "tau_max",
                  "projection_bound", "sigma", "dead_zone")


def _gamma_fits_the_design(values: dict) -> None:
    n_blocks = BLOCKS.get(values["design"])
    count = len(values["gamma"])
    if n_blocks is not None and count not in (1, n_blocks):
        raise ValueError(f"gamma must have 1 or {n_blocks} elements for design "
                         f"{values['design']} (one per estimate block), got {count}")


def half_of_a_design_change(values: dict) -> str:
    """'' when gamma's count fits the design; when it fits the other design only (half of a
    change of design and per-block gammas, set one parameter at a time as `ros2 param load`
    does), the reason the pair does not fit yet; ValueError when it fits no design."""
    try:
        _gamma_fits_the_design(values)
        return ""
    except ValueError as exc:
        if len(values["gamma"]) in BLOCKS.values():
            return str(exc)
        raise


P = ParameterDeclaration
# The ROS type of each limit, from the type of its SafetyLimits field.
_LIMIT_KINDS = {tuple: DOUBLE_ARRAY, int: INTEGER, float: DOUBLE}


def _gain(declaration: ParameterDeclaration) -> ParameterDeclaration:
    """A gain of LOCKED_GAINS: its rule says that a set is refused under lock_gains."""
    lock = f"refused while {LOCK_GAINS} is true"
    return replace(declaration, rule=f"{declaration.rule}; {lock}" if declaration.rule
                   else lock)


def _limit(name: str, description: str, unit: str) -> ParameterDeclaration:
    """The declaration of the supervisor's limit `name`: its type, default and range are
    SafetyLimits' and LIMIT_RANGES' (control/safety_limits.py) and its check is the core's
    limit_value; live, and read-only when lock_safety_limits is true."""
    kind = _LIMIT_KINDS[SAFETY_FIELDS[name]]
    default = getattr(LIMITS, name)
    return P(name, kind, list(default) if kind == DOUBLE_ARRAY else default, description,
             unit=unit, bounds=LIMIT_RANGES[name],
             lengths=(TAU_MAX_LENGTH,) if kind == DOUBLE_ARRAY else (), live=True,
             locked_by=LOCK, validator=partial(limit_value, name))


# Where the samples come from: odometry stamped on the grid n h (lock-step, the simulation's),
# or the node's own timer at 1/h taking the latest odometry (onboard, control/onboard.py).
SAMPLE_SOURCES = ("grid", "timer")

ADAPTIVE_CONTROLLER = NodeParameters("adaptive_controller", (
    P(LOCK, BOOL, False, "true: tau_max, the input timeouts and the input ranges are "
      "read-only for this run (set at start only)"),
    P(LOCK_GAINS, BOOL, False, "true: every set of the gains that can destabilise the law "
      "(design, K_p, K_v, M_lower, gamma, tau2_rule) is refused for this run (set at start "
      "only)"),
    _gain(P("design", STRING, CONFIG.design, "control law: DAC (Design I) or DAAC (Design "
            "II); a change restarts the estimates", choices=DESIGNS, live=True)),
    H_S,
    VEHICLE,
    P("sample_source", STRING, SAMPLE_SOURCES[0], "grid: answer odometry stamped on the grid "
      "n h (lock-step, the simulation's); timer: onboard, the node's own timer at 1/h takes "
      "the latest odometry within max_odometry_age_s, stamped anywhere (an estimator at its "
      "own rate), and answers sample n = round(t / h) of the node's clock",
      choices=SAMPLE_SOURCES),
    P("max_odometry_age_s", DOUBLE, 0.1, "timer mode: the oldest odometry a tick takes (its "
      "stamp against the node's clock); older: the tick is stale (counted, no step)",
      unit="s", bounds=(1e-4, 10.0)),
    _gain(P("K_p", DOUBLE_ARRAY, CONFIG.K_p, "diagonal of K_p; unset = the vehicle file's "
            "controller.K_p, else I/h", unit="1/s",
            bounds=(0.0, GAIN_MAX), lengths=(6,), live=True, rule="DAC: max < 2/h (42)")),
    _gain(P("K_v", DOUBLE_ARRAY, CONFIG.K_v, "diagonal of K_v; unset = M_lower/h",
            unit="N s/m (x3), N m s/rad (x3)", bounds=(0.0, GAIN_MAX), lengths=(6,),
            live=True, rule="DAC: (2/h) M_lower - K_v > 0 (43)")),
    _gain(P("M_lower", DOUBLE_ARRAY, None, "diagonal of M_lower, the lower bound of M (eq. "
            "(60)); unset = the vehicle file's controller.M_lower",
            unit="kg (x3), kg m^2 (x3)", bounds=(0.0, GAIN_MAX), lengths=(6,), live=True,
            rule="> 0 (positive definite)")),
    _gain(P("gamma", DOUBLE_ARRAY, [float(CONFIG.gamma)], "adaptation gains Gamma_i = "
            "gamma_i I: 1 element (all blocks) or one per block", unit="dimensionless",
            bounds=(0.0, GAIN_MAX), live=True,
            rule=f"1 or {DAC_BLOCKS} elements (DAC), 1 or {DAAC_BLOCKS} (DAAC)")),
    _gain(P("tau2_rule", STRING, CONFIG.tau2_rule, "DAC tau2: paper (eq. (32) root, else "
            "(46)) or vertex (always (46))", choices=TAU2_RULES, live=True)),
    P("projection_bound", DOUBLE, 0.0 if ROBUST.projection_bound is None else
      ROBUST.projection_bound, "robust adaptation: radius of ||U_i - U_i(0)||_F per block; "
      "0 = off", unit="units of the block's entries", bounds=(0.0, BIG), live=True),
    P("sigma", DOUBLE, ROBUST.sigma, "robust adaptation: leakage rate towards U(0); 0 = off",
      unit="1/s", bounds=(0.0, BIG), live=True, rule="h sigma < 1"),
    P("dead_zone", DOUBLE, ROBUST.dead_zone, "robust adaptation: no update while |nu~| (the "
      "norm of the 6-vector) is below this; 0 = off", unit="m/s and rad/s",
      bounds=(0.0, BIG), live=True),
    _limit("tau_max", "saturation |tau_i| <= tau_max[i]; the wrench is clamped; with a "
           "vehicle file that has thrusters, to at most what they can give (largest |(T f)_i| "
           "over the thrust limits)",
           "N (X, Y, Z), N m (K, M, N)"),
    P("enforce_sampling_conditions", BOOL, CONFIG.enforce_sampling_conditions, "DAC refuses "
      "gains that break (42)-(43) for h"),
    _limit("input_timeout_samples", "failsafe when the odometry skips more than this many "
           "samples (mission time); rov-mission sets the samples in 0.15 s (at least 3) in "
           "realtime", "samples"),
    _limit("reference_timeout_samples", "failsafe when the newest reference window is older "
           "than this many samples at t_n (mission time); 8 = a 10-sample window less the two "
           "samples the law needs, so that a reference node lagging within its window is not a "
           "fault", "samples"),
    _limit("odometry_timeout_s", "failsafe when no new odometry sample came for this long "
           "(wall time, steady clock; mission time of /clock with use_sim_time, so that a "
           "loaded machine slows a lock-step run, never trips it)", "s"),
    _limit("reference_timeout_s", "failsafe when odometry n waited this long for the reference "
           "at t_n and t_(n+1) (wall time; mission time of /clock with use_sim_time, so that a "
           "slow reference node in lock-step delays the run, never trips it)", "s"),
    _limit("clock_timeout_s", "with use_sim_time: failsafe when neither a new odometry "
           "sample nor an advance of /clock came for this long (wall time, steady clock): the "
           "plant (the clock's source) stopped", "s"),
    _limit("applied_wrench_wait_s", "with use_applied_wrench: how long odometry n that came "
           "before the plant's applied wrench of sample n-1 waits for it (wall time; 0: not at "
           "all, p_bar then takes the commanded wrench); rov-mission sets 5 in lockstep",
           "s"),
    _limit("max_abs_position_m", "odometry / reference positions beyond +-this (NED) are "
           "refused", "m"),
    _limit("max_abs_velocity", "odometry body velocities and reference rates beyond +-this are "
           "refused", "m/s, rad/s"),
    _limit("max_speed_m_s", "odometry whose position moved faster than this from the "
           "previous sample's (|delta p| / (k h), k samples apart) is refused: a real vehicle "
           "does not jump, a forged sample does", "m/s"),
    _limit("rejoin_speed", "control that starts mid-run (a restarted controller, a re-arm) "
           "follows a re-join trajectory from the measured pose to the path, at most this "
           "fast (its pose part)", "m/s, rad/s"),
    _limit("rejoin_acceleration", "the re-join trajectory's acceleration bound",
           "m/s^2, rad/s^2"),
    _limit("max_estimate_deviation", "failsafe when an estimate block moved more than this "
           "(Frobenius) from its initial value: runaway adaptation, whose clamped wrench would "
           "be bounded but meaningless", "units of the block's entries"),
    P("allocate", BOOL, True, "with a vehicle file that has thrusters: allocate each wrench "
      "to them here (control/allocation.py) and publish the thruster commands on "
      "thruster_command_topic; false: a thruster_allocator node does it"),
    FAILED_THRUSTERS,
    P("use_applied_wrench", BOOL, True, "p_bar's tau_(n-1) is the wrench the plant applied "
      "over sample n-1 (applied_wrench_topic) when it came before odometry n; false: the "
      "commanded, clamped wrench"),
    min_subscribers("min_wrench_subscribers", "wrench_topic"),
    min_subscribers("min_state_subscribers", "state_topic"),
    ODOMETRY_TOPIC,
    WINDOW_TOPIC,
    WRENCH_TOPIC,
    STATE_TOPIC,
    THRUSTER_COMMAND_TOPIC,
    APPLIED_WRENCH_TOPIC,
), relations=(_gamma_fits_the_design,))

# What lock_safety_limits makes read-only: the fields of SafetyLimits.
SAFETY_LIMITS = ADAPTIVE_CONTROLLER.locked_by(LOCK)


def _diagonal(values):
    return None if values is None else list(values)


def controller_config(values: dict) -> ControllerConfig:
    """The ControllerConfig that adaptive_controller's values (by name; the law parameters
    and enforce_sampling_conditions) describe; rov-sim makes its own with it too.
    projection_bound 0 is no projection; one gamma is Gamma_i = gamma I for every block;
    M_lower unset is the vehicle file's (values["vehicle"]), and so is K_p unset where the
    file gives controller.K_p."""
    gamma = list(values["gamma"])
    M_lower, K_p = values["M_lower"], values["K_p"]
    if M_lower is None or K_p is None:
        description = load_vehicle(values["vehicle"])
        M_lower = description.M_lower if M_lower is None else M_lower
        K_p = description.K_p if K_p is None else K_p
    bound = values["projection_bound"]
    return ControllerConfig(
        design=values["design"], K_p=_diagonal(K_p), K_v=_diagonal(values["K_v"]),
        M_lower=tuple(M_lower), gamma=gamma[0] if len(gamma) == 1 else gamma,
        tau2_rule=values["tau2_rule"],
        enforce_sampling_conditions=values["enforce_sampling_conditions"],
        robust=RobustAdaptation(projection_bound=None if bound == 0.0 else bound,
                                sigma=values["sigma"], dead_zone=values["dead_zone"]))
