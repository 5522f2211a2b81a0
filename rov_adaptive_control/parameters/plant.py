"""The parameters of plant_sim (ros/nodes/plant.py), and the Scenario they make."""
import math

from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.parameters.common import (APPLIED_WRENCH_TOPIC, GROUND_TRUTH_TOPIC,
                                                    H_S, ODOMETRY_TOPIC, PATH, PATH_SCALE,
                                                    PATH_SPEED, SCENARIO,
                                                    THRUSTER_COMMAND_TOPIC, VEHICLE,
                                                    WAYPOINTS_FILE, WINDOW_TOPIC,
                                                    WRENCH_TOPIC, path_source_rule)
from rov_adaptive_control.parameters.declaration import (BOOL, DOUBLE, DOUBLE_ARRAY, INTEGER,
                                                         STRING, STRING_ARRAY, NodeParameters,
                                                         ParameterDeclaration)
from rov_adaptive_control.model.vehicle import ATTITUDES
from rov_adaptive_control.sim.current import CurrentParams
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.sim.wrench_limit import (WRENCH_LIMIT_BOUNDS, WRENCH_LIMIT_DEFAULT,
                                                   WRENCH_LIMIT_LENGTH, wrench_limit_value)

MODES = ("lockstep", "realtime")
STALE_WRENCH_POLICIES = ("zero", "hold")
# attitude: the vehicle's default_attitude, or one of ATTITUDES.
VEHICLE_ATTITUDE = "vehicle"
CURRENT = CurrentParams()


def thruster_failures(texts) -> tuple:
    """((name, t_s), ...) of "NAME@T_S" texts (thruster name, failure time in s; empty texts
    are ignored); ValueError naming the text otherwise."""
    out = []
    for text in (t for t in texts if t):
        name, at, time_text = text.rpartition("@")[0], "@" in text, text.rpartition("@")[2]
        try:
            t_s = float(time_text)
        except ValueError:
            t_s = math.nan
        if not at or not name or not math.isfinite(t_s) or t_s < 0.0:
            raise ValueError(f"thruster_failures entry {text!r} must be NAME@T_S (a thruster "
                             "name, a time >= 0 in s), e.g. T3@60")
        out.append((name, t_s))
    return tuple(out)


def _failures_problem(texts) -> str:
    try:
        thruster_failures(texts)
    except ValueError as exc:
        return str(exc)
    return ""


def _thrusters_need_a_vehicle_with_them(values: dict) -> None:
    if values["thrusters"] and load_vehicle(values["vehicle"]).thrusters is None:
        raise ValueError(f"thrusters = true needs a vehicle file with thrusters; "
                         f"vehicle = {values['vehicle']!r} has none")
    names = load_vehicle(values["vehicle"]).thrusters
    for name, _ in thruster_failures(values["thruster_failures"]):
        if not values["thrusters"] or name not in names.names:
            raise ValueError(f"thruster_failures names {name!r}: it needs thrusters = true and "
                             f"one of the vehicle's thrusters")


def _lockstep_needs_the_clock(values: dict) -> None:
    if values["mode"] == "lockstep" and not values["publish_clock"]:
        raise ValueError("mode = 'lockstep' needs publish_clock = true, got publish_clock = "
                         "false")


P = ParameterDeclaration
PLANT_SIM = NodeParameters("plant_sim", (
    P("mode", STRING, MODES[0], "lockstep: advance to t_(n+1) only on the wrench stamped t_n; "
      "realtime: wall timer at 1/h, ZOH of the latest wrench", choices=MODES,
      rule="lockstep needs publish_clock"),
    VEHICLE,
    PATH,
    PATH_SCALE,
    PATH_SPEED,
    WAYPOINTS_FILE,
    P("initial_offset", DOUBLE_ARRAY, list(SCENARIO.initial_offset), "eta(0) - eta_r(0): x, y, "
      "z, then phi, theta, psi", unit="m (x3), rad (x3)", bounds=(-1e3, 1e3), lengths=(6,)),
    H_S,
    P("substeps", INTEGER, SCENARIO.substeps, "RK4 substeps per sample (wrench held over the "
      "sample)", bounds=(1, 1000)),
    P("noise", BOOL, SCENARIO.noise, "measurement noise on (Gaussian, the case study's "
      "sigmas)"),
    P("noise_scale", DOUBLE, SCENARIO.noise_scale, "factor on the noise sigmas",
      unit="dimensionless", bounds=(0.0, 100.0)),
    P("seed", INTEGER, SCENARIO.seed, "seed of numpy.random.default_rng for the noise",
      bounds=(0, 2**31 - 1)),
    P("mass_events", BOOL, SCENARIO.mass_events, "apply the payload mass steps of the path "
      "(Section V)"),
    P("attitude", STRING, VEHICLE_ATTITUDE, "how the plant integrates the attitude: euler "
      "(zyx angles, refused at pitch +-90 deg), quaternion (a unit quaternion, renormalised, "
      "no singularity), vehicle (the vehicle's default: euler for the paper's ROV)",
      choices=(VEHICLE_ATTITUDE,) + ATTITUDES),
    P("current_mean_mps", DOUBLE_ARRAY, list(CURRENT.mean_mps), "ocean current, constant "
      "part, NED north, east, down (the controller is not told)", unit="m/s",
      bounds=(-10.0, 10.0), lengths=(3,)),
    P("current_sigma_mps", DOUBLE_ARRAY, list(CURRENT.sigma_mps), "ocean current, stationary "
      "standard deviation of the first-order Gauss-Markov part per NED axis (seeded by seed)",
      unit="m/s", bounds=(0.0, 10.0), lengths=(3,)),
    P("current_time_constant_s", DOUBLE, CURRENT.time_constant_s, "ocean current, time "
      "constant of the Gauss-Markov part", unit="s", bounds=(1e-3, 1e6)),
    P("duration_s", DOUBLE, SCENARIO.duration_s, "run length; the plant stops after "
      "round(duration_s / h) samples", unit="s", bounds=(1e-3, 1e7)),
    P("wrench_timeout_s", DOUBLE, 30.0, "lockstep: wall time to wait for the wrench stamped "
      "t_n before advancing without it (counted)", unit="s", bounds=(1e-3, 3600.0), live=True),
    P("republish_period_s", DOUBLE, 1.0, "lockstep: re-publish sample n this often (wall "
      "time) while its wrench is missing", unit="s", bounds=(1e-3, 3600.0), live=True),
    P("succession_silence_s", DOUBLE, 1.0, "a second wrench writer of the first one's node "
      "name (a restarted controller, the killed one still in the DDS graph) is taken as its "
      "successor when no wrench was taken for this long (wall time) before its unbroken "
      "stream (single_writer.py)", unit="s", bounds=(1e-3, 3600.0), live=True),
    P("min_ground_truth_subscribers", INTEGER, 0, "wait for this many ground-truth readers "
      "before sample 0", bounds=(0, 100)),
    P("min_odometry_subscribers", INTEGER, 1, "wait for this many readers of the measured "
      "state before sample 0 (the controller, and a recorder that must hold sample 0)",
      bounds=(1, 100)),
    P("start_publishers", STRING_ARRAY, [WINDOW_TOPIC.default], "topics that must have a "
      "publisher before sample 0 (empty names are ignored)"),
    P("stale_wrench_policy", STRING, STALE_WRENCH_POLICIES[0], "wrench over a sample without "
      "a wrench stamped t_n: zero (a command is valid for its sample only) or hold (the "
      "previous one)", choices=STALE_WRENCH_POLICIES),
    P("wrench_limit", DOUBLE_ARRAY, list(WRENCH_LIMIT_DEFAULT), "the most the vehicle "
      "applies per DOF, whoever commands: |tau_i| <= wrench_limit[i], the rest is clipped "
      "(counted); with a vehicle file that has thrusters, at most what they give (largest "
      "|(T f)_i| over the thrust limits)", unit="N (X, Y, Z), N m (K, M, N)", bounds=WRENCH_LIMIT_BOUNDS,
      lengths=(WRENCH_LIMIT_LENGTH,), validator=wrench_limit_value),
    P("thrusters", BOOL, SCENARIO.thrusters, "take per-thruster force commands (sensor_msgs/"
      "JointState on thruster_command_topic: name = the vehicle file's thrusters, effort in N, "
      "stamped t_n) through the thrusters' first-order dynamics instead of the wrench; needs "
      "a vehicle file with thrusters (docs/thrusters.md)"),
    P("thruster_failures", STRING_ARRAY, [""], "thrusters that fail: NAME@T_S, the force is "
      "zero from the first sample at or after T_S (s); with thrusters (empty entries are "
      "ignored)",
      check=_failures_problem, check_text="each NAME@T_S, a thruster of the vehicle"),
    P("publish_clock", BOOL, True, "publish /clock (mission time t_n); required in lockstep"),
    ODOMETRY_TOPIC,
    GROUND_TRUTH_TOPIC,
    WRENCH_TOPIC,
    THRUSTER_COMMAND_TOPIC,
    APPLIED_WRENCH_TOPIC,
), relations=(_lockstep_needs_the_clock, _thrusters_need_a_vehicle_with_them,
               path_source_rule))


def scenario(values: dict) -> Scenario:
    """The Scenario that plant_sim's values (validated, by name) describe; the scenario
    flags of rov-sim make theirs with it too."""
    return Scenario(path=values["path"], duration_s=values["duration_s"], h_s=values["h_s"],
                    substeps=values["substeps"], noise=values["noise"],
                    noise_scale=values["noise_scale"], seed=values["seed"],
                    mass_events=values["mass_events"], vehicle=values["vehicle"],
                    thrusters=values["thrusters"],
                    thruster_failures=thruster_failures(values["thruster_failures"]),
                    path_scale=values["path_scale"], path_speed_mps=values["path_speed_mps"],
                    waypoints_file=values["waypoints_file"],
                    initial_offset=tuple(values["initial_offset"]),
                    current=CurrentParams(tuple(values["current_mean_mps"]),
                                          tuple(values["current_sigma_mps"]),
                                          values["current_time_constant_s"]),
                    attitude=None if values["attitude"] == VEHICLE_ATTITUDE
                    else values["attitude"])
