"""ROS 2 node `adaptive_controller`: the core's DAC / DAAC law between odometry and wrench.

Subscribes /rov/odometry (measured state) and /rov/reference/window (and /clock with
use_sim_time); publishes /rov/wrench (WrenchStamped, base_link_frd, stamped t_n of the
odometry it answers), /rov/controller/state, the internals (below) and /diagnostics; serves
~/arm and ~/disarm (std_srvs/Trigger). ~/disarm stops commanding on request: from then on
every odometry sample is answered with the zero wrench stamped t_n and a zero wrench stamped
with the next sample goes out every h while none comes (as in failsafe, so a plant holding
its last wrench, stale_wrench_policy hold, holds zero too); /diagnostics says DISARMED (WARN,
not a fault); ~/arm resumes, under its usual conditions (fresh odometry and reference).

The node converts messages and hands them to the safety supervisor
(rov_adaptive_control/control/supervisor.py), which owns the law and every rule: which
sample is answered when (odometry n once it and the reference at t_n and t_(n+1) are held,
in order of n; repeats get the cached wrench, older samples are dropped and counted), the
latched failsafe and ~/arm, saturation with the clamped wrench fed back into p_bar, the
estimate runaway and overrun checks, the refusal counters and the health levels. In nominal
operation the safety rules leave every wrench bit-identical to the law's.

What stays here is ROS: the conversions (ros/conversions.py: a non-finite value in any
field, a quaternion with | |q| - 1 | > 0.01 (closer ones are renormalised), another frame_id
or a stamp off the grid n h (h_s, read-only) is refused and reported to the supervisor's
counters), the steady-clock watchdog timer (every h: a stale input gives the zero wrench
within its timeout plus h), the ~/arm service, the parameters and the messages. No status
from another node changes a rule: when the plant stops, the silence is stale input
(failsafe, zero wrench). Stamps are checked against time by the supervisor: with
use_sim_time against the latest /clock, without it against this node's system clock (the
stamps of a real vehicle's driver). An odometry the supervisor would drop whatever its
content (stale, a repeat inside its period, beyond the horizon) is dropped on the stamp
read from its serialized bytes (the odometry subscription is raw), before it is deserialized,
so that a flood costs little.
Onboard mode (sample_source = timer, control/onboard.py): instead of odometry stamped on the
grid, the node's own timer at 1/h (its ROS clock: /clock with use_sim_time) takes the latest
odometry within max_odometry_age_s, stamped anywhere, as sample n = round(t / h); counted in
the diagnostics (onboard_*). Lock-step grid mode stays the default.
With use_sim_time nothing is answered before the first /clock (WARN "waiting for /clock");
/clock has one writer (single_writer.py: while the graph shows more, every /clock is refused
and /diagnostics is ERROR naming them), a jump of it (back, or forward beyond a bound) is
refused until confirmed by the messages after it (the supervisor's clock rule), and a
confirmed backward jump resets the loop (failsafe, initial estimates, history cleared).
The node's ROS clock (the onboard sample timer, message stamps) is set from the /clock
messages this reader admits (ros/sim_time.py: rclpy's own /clock reader is removed).
lock_safety_limits (read-only) makes tau_max, the timeouts and the input ranges read-only;
lock_gains (read-only) refuses every set of the gains that can destabilise the law (design,
K_p, K_v, M_lower, gamma, tau2_rule). Use both on a vehicle in the water, where a wrong
`ros2 param set` from any process could saturate the thrusters or make the estimates run
away; leave them off in simulation, to tune.

/rov/controller/state is a diagnostic_msgs/DiagnosticStatus: every internal of the law's
step is a labelled key/value (eta_err[x] ... U_norm[15], branch, Q, dQ_pred, ...), floats
written with repr so that they read back exactly: the human-readable status.
The same values as numbers that plot directly (PlotJuggler, Foxglove), on topics beside the
state topic (INTERNALS_TOPICS), stamped t_n, for every answered sample, failsafe included:
/rov/controller/wrench_law and wrench_applied (WrenchStamped, base_link_frd: the law's
wrench before and after saturation; zero in failsafe), eta_error (TwistStamped, world_ned:
linear = x, y, z m, angular = phi, theta, psi rad), nu_error (TwistStamped, base_link_frd:
linear = u, v, w m/s, angular = p, q, r rad/s) and internals (std_msgs/Float64MultiArray,
entries labelled in layout.dim[0].label: control/internals.py). Their values come from the
supervisor's answer (the law's step, or the failsafe's tracking errors), not from here.
The state and each internal are built and published only while a reader is matched (they
are volatile: an unmatched reader would get nothing either way), so that a vehicle with
nobody plotting spends nothing on them.

Live parameters (on-set callback): each value is checked by its declaration
(rov_adaptive_control.parameters.controller: type, length, range, one of, gamma's count for the
design; a safety limit by the supervisor's own rule, control/safety_limits.py:limit_value, to
which its declaration hands it), the set is merged with the current values and a candidate
law is built by the core (ControllerConfig.build: symmetry, definiteness, (42)-(43) for DAC at
the running h); on any ValueError the set is refused with that reason and nothing changes. A
valid set is applied at the start of the next sample: gains via law.set_gains (estimates kept);
a change of `design` switches to a new law of that design with fresh initial estimates
(U_i = 0, DAAC U_16 = M_lower) and no history, logged and counted in the diagnostics. The
safety limits other than tau_max take effect at once.
"""
import time
from collections import ChainMap
from dataclasses import replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.endpoints import publisher, subscription, unheard_note
from rov_adaptive_control.ros.sim_time import clock_setter
from rov_adaptive_control.ros.writer_watch import WriterWatch
from rov_adaptive_control.control.internals import internals, labels
from rov_adaptive_control.control.onboard import OnboardSampler
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.control.supervisor import (CONTROL, ERROR, FAILSAFE, REPEAT, STOP,
                                                     WARN, Supervisor)
from rov_adaptive_control.control.allocation import AllocationLoop
from rov_adaptive_control.model.thrusters import capped
from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.parameters.controller import (ADAPTIVE_CONTROLLER, LAW_PARAMETERS,
                                                        LOCK_GAINS, LOCKED_GAINS,
                                                        SAFETY_LIMITS, controller_config,
                                                        half_of_a_design_change)
from rov_adaptive_control.ros.start_gate import StartGate
from rov_adaptive_control.ros.parameters import (CLOCK_QOS, DIAGNOSTICS_TOPIC, REFUSED,
                                                 STATE_QOS, STREAM_QOS, declare_parameters,
                                                 refusal, run_node)

# What a set rebuilds the law from (at the next sample); SAFETY_LIMITS: what
# lock_safety_limits makes read-only, the fields of the supervisor's SafetyLimits (imported
# here for the node's users). Both from the declarations.
LIVE_PARAMETERS = LAW_PARAMETERS
# The declarations without the design-gamma relation: a set that only breaks that relation,
# with a gamma count of the other design, is half of a design change (_on_set_parameters).
UNPAIRED = replace(ADAPTIVE_CONTROLLER, relations=())
DIAGNOSTICS_PERIOD_S = 1.0
# At most one log line per kind of refusal or overrun per this many seconds.
WARN_PERIOD_S = 5.0
# The plottable internals, on topics beside state_topic (/rov/controller/...): name, type.
INTERNALS_TOPICS = (("wrench_law", WrenchStamped), ("wrench_applied", WrenchStamped),
                    ("eta_error", TwistStamped), ("nu_error", TwistStamped),
                    ("internals", Float64MultiArray))
# The supervisor's health levels as diagnostic_msgs levels.
LEVELS = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR)


class ControllerNode(Node):
    """kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__("adaptive_controller", **kwargs)
        self._values = {}
        self._warned = {}               # event kind -> when it was last logged (monotonic s)
        self.supervisor = None
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self._declare_parameters()
        g = self._value
        self.h_s = g("h_s")
        self.enforce = g("enforce_sampling_conditions")
        # The vehicle file (checked by its declaration): M_lower's default, and with
        # thrusters the largest wrench they can give, which caps tau_max.
        self.vehicle = g("vehicle")
        description = load_vehicle(self.vehicle)
        self.wrench_bound = description.wrench_bound()
        # With thrusters and allocate: the wrench of each sample allocated here, in this
        # process (control/allocation.py), and their commands published beside the wrench.
        self.thruster_loop = AllocationLoop(description.thrusters, self.h_s,
                                            self._known_failed(g("failed_thrusters"),
                                                               description.thrusters)) \
            if description.thrusters is not None and g("allocate") else None
        self.use_applied_wrench = g("use_applied_wrench")
        self._thruster_counters = dict(applied_wrenches=0, applied_wrenches_ignored=0,
                                       applied_wrenches_ahead=0, thruster_failures_found=0)
        values = {name: g(name) for name in LIVE_PARAMETERS}
        law = self._build(values)               # raises ValueError: the node does not start
        self.use_sim_time = bool(g("use_sim_time"))
        self.supervisor = Supervisor(
            law, self.h_s, SafetyLimits(**dict({name: g(name) for name in SAFETY_LIMITS},
                                               tau_max=self._capped(g("tau_max")))),
            wait_for_clock=self.use_sim_time, timer=time.perf_counter,
            on_event=self._on_supervisor_event, before_step=self._apply_pending)
        # Unset K_p / K_v mean the default choice scaled to h (docs/equations.md, 3. The
        # case study: controller settings); show the values the core chose.
        fill = [Parameter(name, value=np.diag(getattr(self.law.gains, name)).tolist())
                for name in ("K_p", "K_v", "M_lower") if values[name] is None]
        if fill:
            self.set_parameters(fill)
        self._pending = None
        self.held = ""                  # why the parameters' law is not in effect ('' if it is)
        self.gains_revision = 0
        self._parameter_counters = dict(parameter_sets=0, parameter_refusals=0,
                                        parameter_holds=0, design_changes=0)
        # One view of every counter: the parameter counters are written here, the
        # supervisor's read through.
        self.counters = ChainMap(self._parameter_counters, self._thruster_counters,
                                 self.supervisor.counters)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._window_cache = {}         # n -> (raw point, ReferenceSample) of recent windows
        self._last_wrench = None        # (n, WrenchStamped) of the last answer
        self._state_msgs = {}           # n_blocks -> /rov/controller/state, refilled per sample
        self._last_diag_wall_s = -np.inf

        self.wrench_pub = publisher(self, WrenchStamped, g("wrench_topic"), STATE_QOS)
        self.state_pub = publisher(self, DiagnosticStatus, g("state_topic"), STATE_QOS)
        self.internals_pubs = {name: publisher(self, msg_type, internals_topic(
            g("state_topic"), name), STATE_QOS) for name, msg_type in INTERNALS_TOPICS}
        self._internals_msgs = {name: msg_type() for name, msg_type in INTERNALS_TOPICS[:4]}
        self._internals_arrays = {}     # n_blocks -> labelled Float64MultiArray
        self.diag_pub = publisher(self, DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.thruster_pub = publisher(self, JointState, g("thruster_command_topic"), STATE_QOS) \
            if self.thruster_loop is not None else None
        # The first answers wait until the wrench's and the state's writers have matched the
        # readers that must see every sample (ros/start_gate.py).
        self.start_gate = StartGate(self, ((self.wrench_pub, g("min_wrench_subscribers")),
                                           (self.state_pub, g("min_state_subscribers"))),
                                    self._publish)
        self._last_thruster_command = None  # (n, JointState) of the last answer
        self.applied_sub = subscription(self, WrenchStamped, g("applied_wrench_topic"),
                                        self._on_applied_wrench_message, STREAM_QOS)
        # Raw (serialized) odometry: the stamp is read from the bytes and a sample the
        # supervisor would drop whatever its content is never deserialized (a flood's cost).
        self.odom_sub = subscription(self, Odometry, g("odometry_topic"),
                                     self._on_odometry_message, STREAM_QOS, raw=True)
        self.window_sub = subscription(self, MultiDOFJointTrajectory, g("window_topic"),
                                       self._on_window_message, STATE_QOS, raw=True)
        # One writer per stream (single_writer.py): each input, and the output, whose second
        # writer would be a second controller on this vehicle.
        # A restarted writer succeeds its killed predecessor (still in the graph until its
        # DDS lease ends) once the stream was silent for the input's own stale timeout.
        def limit(name):
            return lambda: getattr(self.supervisor.limits, name)
        self.writers = {"odometry": WriterWatch(self, self.odom_sub, "odometry",
                                                limit("odometry_timeout_s")),
                        "reference window": WriterWatch(self, self.window_sub,
                                                        "reference window",
                                                        limit("reference_timeout_s")),
                        "applied wrench": WriterWatch(self, self.applied_sub,
                                                      "applied wrench",
                                                      limit("odometry_timeout_s")),
                        "wrench": WriterWatch(self, self.wrench_pub, "wrench")}
        self._set_ros_clock = None
        if self.use_sim_time:
            self.clock_sub = subscription(self, ClockMsg, "/clock", self._on_clock_message,
                                          CLOCK_QOS)
            self.writers["clock"] = WriterWatch(self, self.clock_sub, "clock",
                                                limit("clock_timeout_s"))
            # the ROS clock from this reader's admitted messages, not from a second reader
            self._set_ros_clock = clock_setter(self)
        self.arm_srv = self.create_service(Trigger, "~/arm", self._on_arm)
        self.disarm_srv = self.create_service(Trigger, "~/disarm", self._on_disarm)
        # One period h: a stale input gives the zero wrench within its timeout plus h.
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.watchdog = self.create_timer(self.h_s, self._on_watchdog, clock=self._steady)
        # Onboard mode (sample_source = timer, control/onboard.py): samples on this node's
        # clock (/clock with use_sim_time), the latest odometry within max_odometry_age_s.
        self.onboard = OnboardSampler(self.h_s, g("max_odometry_age_s")) \
            if g("sample_source") == "timer" else None
        if self.onboard is not None:
            self.sample_timer = self.create_timer(self.h_s, self._on_sample_timer)
        self.get_logger().info(f"adaptive_controller: {self.law.design}, h = {self.h_s} s")

    # --- what the supervisor owns, as the parameter code sees it ----------------------------
    @property
    def law(self):
        return self.supervisor.law

    @law.setter
    def law(self, law) -> None:
        self.supervisor.law = law

    @property
    def tau_max(self) -> np.ndarray:
        return self.supervisor.tau_max

    @tau_max.setter
    def tau_max(self, tau_max) -> None:
        self.supervisor.limits = replace(self.supervisor.limits, tau_max=tuple(tau_max))

    @property
    def failsafe(self):
        """The failsafe's reason while latched, None while armed."""
        return self.supervisor.failsafe

    # --- parameters -----------------------------------------------------------------------
    def _declare_parameters(self) -> None:
        """The parameters of ADAPTIVE_CONTROLLER (rov_adaptive_control.parameters.controller),
        each validated on its own; the law built from them checks the rest. Sets are checked
        in _on_set_parameters."""
        declare_parameters(self, ADAPTIVE_CONTROLLER, check_sets=False)

    def _value(self, name: str):
        """A parameter's value; None for a declared but unset one (K_p, K_v).

        Read from a copy kept current by the post-set callback: the sample path reads several
        limits per sample, and rclpy's get_parameter costs microseconds each."""
        if name not in self._values:
            self._values[name] = self.get_parameter_or(name).value
        return self._values[name]

    def _on_parameters_set(self, params) -> None:
        for p in params:
            self._values[p.name] = p.value
            if p.name == "failed_thrusters" and getattr(self, "thruster_loop", None) is not None:
                self.thruster_loop.set_known_failed([v for v in p.value if v])
        # The limits take effect at once; tau_max at the next sample (_apply_pending).
        limits = {p.name: p.value for p in params
                  if p.name in SAFETY_LIMITS and p.name != "tau_max"}
        if limits and self.supervisor is not None:
            self.supervisor.limits = replace(self.supervisor.limits, **limits)

    def _build(self, values: dict):
        """A new law from parameter values, each valid on its own (declarations); ValueError
        (the core's reason) for a combination the core refuses: the gains' symmetry and
        definiteness, (42)-(43) for DAC at the running h, h sigma < 1."""
        config = controller_config(dict(values, enforce_sampling_conditions=self.enforce,
                                        vehicle=self.vehicle))
        return config.build(self.h_s)

    def _capped(self, tau_max) -> tuple:
        """tau_max (6,), at most the thrusters' wrench bound where the vehicle has them."""
        return capped(tau_max, self.wrench_bound)

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Refuse a set that breaks a declaration or the relation of gamma and design (the
        declaration's reason), or whose law the core refuses (the core's reason); a valid
        set of law parameters is applied at the start of the next sample (_apply_pending).

        Half of a design change (`ros2 param load` sets one parameter at a time): a set after
        which gamma has the count of the other design only (DAC 15, DAAC 16) is accepted and
        held: the running law stays as it is, /diagnostics says why (WARN), until a set
        makes design and gamma fit, which then applies every held value at once. The rest
        of a held set is checked as far as it can be: the core builds its law with one
        gamma for all blocks, and a refusal of that refuses the set."""
        current = {name: self._value(name) for name in ADAPTIVE_CONTROLLER.names()}
        locked = sorted(p.name for p in params if p.name in LOCKED_GAINS)
        if locked and current[LOCK_GAINS]:
            reason = f"{REFUSED}: {', '.join(locked)} locked ({LOCK_GAINS} is true)"
        else:
            reason = refusal(UNPAIRED, params, current)
        for p in params:
            if not reason and p.name == "failed_thrusters":
                try:
                    self._known_failed(list(p.value), load_vehicle(self.vehicle).thrusters)
                except ValueError as exc:
                    reason = f"{REFUSED}: {exc}"
        live = sorted(p.name for p in params if p.name in LIVE_PARAMETERS)
        candidate, held = None, ""
        values = dict(current, **{p.name: p.value for p in params})
        if not reason:
            try:
                held = half_of_a_design_change(values)
                if live:
                    checked = dict(values, gamma=values["gamma"][:1]) if held else values
                    candidate = self._build(checked)
            except ValueError as exc:
                reason = f"{REFUSED}: {exc}"
        if reason:
            self.counters["parameter_refusals"] += 1
            self.get_logger().warn(f"parameter set {sorted(p.name for p in params)} {reason}")
            return SetParametersResult(successful=False, reason=reason)
        self.held = held
        if held:
            self.counters["parameter_holds"] += 1
            if "tau_max" in live:       # a safety limit is not held back with the gains
                law = self._pending[0] if self._pending else None
                self._pending = (law, np.asarray(values["tau_max"], dtype=float),
                                 self._pending[2] if self._pending else ["tau_max"])
            note = (f"accepted, held: not in effect until design and gamma fit ({held}); set "
                    "both at once with set_parameters_atomically")
            self.get_logger().warn(f"parameter set {sorted(p.name for p in params)} {note}")
            return SetParametersResult(successful=True, reason=note)
        if candidate is not None:
            self._pending = (candidate, np.asarray(values["tau_max"], dtype=float), live)
        return SetParametersResult(successful=True)

    def _apply_pending(self) -> None:
        if self._pending is None:
            return
        candidate, tau_max, names = self._pending
        self._pending = None
        self.gains_revision += 1
        self.counters["parameter_sets"] += 1
        self.tau_max = self._capped(tau_max)
        if candidate is None:           # tau_max alone (the rest of its set is held)
            self.get_logger().info(f"tau_max in effect (revision {self.gains_revision})")
        elif candidate.design != self.law.design:
            self.counters["design_changes"] += 1
            self.get_logger().warn(f"design changed {self.law.design} -> {candidate.design}: "
                                   "new law, estimates reset to their initial values")
            self.law = candidate
        else:
            self.law.set_gains(candidate.gains)   # estimates kept
            self.law.robust = candidate.robust
            self.get_logger().info(f"parameters {names} in effect (revision "
                                   f"{self.gains_revision})")

    # --- supervisor events, arming --------------------------------------------------------
    def _now_ns(self):
        """The clock stamps are checked against: None with use_sim_time (the supervisor's
        latest /clock), else this node's system time, ns."""
        return None if self.use_sim_time else time.time_ns()

    def _wall_s(self) -> float:
        # CLOCK_MONOTONIC, the steady clock of the watchdog timer, without the cost of an
        # rclpy Time object per call
        return time.monotonic()

    def _on_supervisor_event(self, kind: str, message: str) -> None:
        log = self.get_logger()
        if kind == "failsafe":
            log.error(f"FAILSAFE: {message}; zero wrench until re-armed (~/arm)")
            self._publish_diagnostics()
        elif kind == "clock_jump":
            self._window_cache.clear()  # windows of the old time line
            self._last_wrench = None
        elif kind in ("rearmed", "disarmed", "rejoin"):
            log.warn(message)
        else:
            # "overrun", "refused": one line per kind per WARN_PERIOD_S, checked here, as
            # rclpy's own throttle inspects the caller's frame on every call (a flood).
            now = time.monotonic()
            if now - self._warned.get(kind, -np.inf) >= WARN_PERIOD_S:
                self._warned[kind] = now
                log.warn(message)

    def _on_arm(self, _request, response):
        response.success, response.message = self.supervisor.arm(self._wall_s())
        self._publish_diagnostics()
        return response

    def _on_disarm(self, _request, response):
        response.success, response.message = self.supervisor.disarm()
        self._publish_diagnostics()
        return response

    # --- inputs ---------------------------------------------------------------------------
    def _refuse(self, what: str, exc: ValueError) -> None:
        self.supervisor.refuse(getattr(exc, "kind", "structure"), what, str(exc))

    def _on_clock_message(self, msg: ClockMsg, info) -> None:
        if self._admitted("clock", info):
            if self._set_ros_clock is not None:
                self._set_ros_clock(msg)
            self._on_clock(msg)

    def _on_clock(self, msg: ClockMsg) -> None:
        first = self.supervisor.clock_ns is None
        answers = self.supervisor.clock(rc.stamp_to_ns(msg.clock), self._wall_s())
        if first:
            self.get_logger().info("/clock received: sim time running")
        self._publish(answers)

    def _admitted(self, what: str, info) -> bool:
        """Whether the input `what` just taken comes from its one writer; a refusal is
        counted in the watch and warned (throttled)."""
        watch = self.writers[what]
        if watch.admit(info):
            return True
        self.get_logger().warn(f"{what} refused: {watch.rule.note()}",
                               throttle_duration_sec=5.0)
        return False

    def _on_window_message(self, raw: bytes, info) -> None:
        """A serialized reference window from its one writer, read from its bytes
        (conversions.window_bytes_to_references: the message itself is never built)."""
        if self._admitted("reference window", info):
            self._offer_window(lambda: rc.header_stamp_ns(raw),
                               lambda: rc.window_bytes_to_references(raw, self.h_s,
                                                                     self._window_cache))

    def _on_applied_wrench_message(self, msg: WrenchStamped, info) -> None:
        if self._admitted("applied wrench", info):
            self._on_applied_wrench(msg)

    def _on_odometry_message(self, raw: bytes, info) -> None:
        """Serialized odometry from its one writer: refused or dropped on its stamp alone
        where it can be (stale, a repeat inside its period, beyond the horizon), before the
        conversion that costs most of a message (docs/benchmarks.md, flood_bench); on the
        sample grid the state is then read from the bytes too (conversions.
        odometry_bytes_to_state: the message itself is never built), in timer mode the
        message is deserialized."""
        if not self._admitted("odometry", info):
            return
        if self.onboard is None:
            self._offer_grid_odometry(lambda: rc.header_stamp_ns(raw),
                                      lambda: rc.odometry_bytes_to_state(raw))
            return
        try:
            msg = deserialize_message(raw, Odometry)
        except Exception as exc:       # noqa: BLE001 - any undecodable bytes are a refusal
            self._refuse("odometry", ValueError(f"cannot deserialize: {exc}"))
            return
        self._on_odometry(msg)

    def _on_window(self, msg: MultiDOFJointTrajectory) -> None:
        """A reference window message."""
        self._offer_window(lambda: rc.stamp_to_ns(msg.header.stamp),
                           lambda: rc.window_to_references(msg, self.h_s, self._window_cache))

    def _offer_window(self, stamp_ns, references) -> None:
        """A window: its stamp (stamp_ns(), ns), then, if the supervisor wants it, its
        samples (references(): {n: ReferenceSample}); either's refusal is counted."""
        supervisor = self.supervisor
        now_ns = self._now_ns()
        try:
            n0 = rc.sample_index_ns(stamp_ns(), self.h_s)
            if not supervisor.window_wanted(n0, now_ns):
                return                  # counted; its points are not cached
            refs = references()
        except (ValueError, IndexError) as exc:
            self._refuse("reference window", exc)
            return
        self._publish(supervisor.offer_references(refs, n0, self._wall_s(), now_ns))

    def _clock_s(self) -> float:
        """This node's clock (ROS time: /clock with use_sim_time), s."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _offer_onboard(self, msg: Odometry) -> None:
        """Timer mode: an odometry stamped anywhere becomes the latest (control/onboard.py)."""
        try:
            eta_m, nu_m = rc.odometry_to_state(msg)
        except ValueError as exc:
            self._refuse("odometry", exc)
            return
        self.onboard.offer(rc.stamp_to_seconds(msg.header.stamp), eta_m, nu_m, self._clock_s())

    def _on_sample_timer(self) -> None:
        """Timer mode: sample n = round(t / h) with the latest odometry within the age limit,
        answered by the supervisor as a grid-stamped sample n (every rule applies)."""
        sample = self.onboard.tick(self._clock_s())
        if sample is None:
            return
        n, eta_m, nu_m, _age_s = sample
        wall_s, now_ns = self._wall_s(), self._now_ns()
        if self.supervisor.odometry_wanted(n, wall_s, now_ns):
            self._publish(self.supervisor.offer_odometry(n, eta_m, nu_m, wall_s, now_ns))

    def _on_odometry(self, msg: Odometry) -> None:
        """An odometry message."""
        if self.onboard is not None:
            self._offer_onboard(msg)
            return
        self._offer_grid_odometry(lambda: rc.stamp_to_ns(msg.header.stamp),
                                  lambda: rc.odometry_to_state(msg))

    def _offer_grid_odometry(self, stamp_ns, state) -> None:
        """Odometry on the sample grid: its stamp (stamp_ns(), ns), then, if the supervisor
        wants that sample, its state (state(): eta_m, nu_m); either's refusal is counted."""
        supervisor = self.supervisor
        wall_s, now_ns = self._wall_s(), self._now_ns()
        try:
            n = rc.sample_index_ns(stamp_ns(), self.h_s)
            if not supervisor.odometry_wanted(n, wall_s, now_ns):
                return                  # counted; not worth converting
            eta_m, nu_m = state()
        except ValueError as exc:
            self._refuse("odometry", exc)
            return
        self._publish(supervisor.offer_odometry(n, eta_m, nu_m, wall_s, now_ns))

    # --- outputs --------------------------------------------------------------------------
    def _publish(self, answers) -> None:
        """The supervisor's answers as wrenches (and the law's state of each step); held,
        in order, while the start gate is shut."""
        if not answers or not self.start_gate.passes(answers):
            return
        for answer in answers:
            last = self._last_wrench
            if answer.kind == REPEAT and last is not None and last[0] == answer.n:
                msg = last[1]           # the same message again
            else:
                msg = rc.tau_to_wrench(rc.sample_stamp(answer.n, self.h_s), answer.tau)
            self.wrench_pub.publish(msg)
            if self.thruster_pub is not None:
                self._publish_thruster_command(answer)
            if answer.kind == CONTROL and self.state_pub.get_subscription_count():
                self.state_pub.publish(self.state_status(answer))
            if answer.kind in (CONTROL, FAILSAFE):
                self.publish_internals(answer, msg.header.stamp)
            if answer.kind != STOP:
                self._last_wrench = (answer.n, msg)
        # Windows' points before the last answer are never needed again.
        n = self.supervisor.last_answered
        if n is not None:
            for old in [k for k in self._window_cache if k < n]:
                del self._window_cache[old]

    def _publish_thruster_command(self, answer) -> None:
        """The thruster forces of answer's wrench (sensor_msgs/JointState, stamped t_n); a
        repeated answer repeats them."""
        last = self._last_thruster_command
        if answer.kind == REPEAT and last is not None and last[0] == answer.n:
            msg = last[1]
        else:
            f = self.thruster_loop.command(answer.n, answer.tau).f
            msg = rc.forces_to_joint_state(rc.sample_stamp(answer.n, self.h_s),
                                           self.thruster_loop.allocator.thrusters.names, f)
        self.thruster_pub.publish(msg)
        if answer.kind != STOP:
            self._last_thruster_command = (answer.n, msg)

    def _on_applied_wrench(self, msg: WrenchStamped) -> None:
        """The wrench the plant applied over sample n, which comes before odometry n+1:
        p_bar's tau_n (use_applied_wrench) and the failure detector's input. The input rule
        (within what the thrusters give; the last sample answered, or held ahead) is the
        supervisor's take_applied; its verdict is counted here (`applied_wrenches`,
        `applied_wrenches_ahead`, `applied_wrenches_ignored`). Odometry n+1 that came first
        waits for it up to applied_wrench_wait_s and is answered here."""
        try:
            n, tau = rc.sample_wrench(msg, self.h_s)
        except ValueError as exc:
            self._refuse("applied wrench", exc)
            return
        verdict = self.supervisor.take_applied(n, tau, self.wrench_bound,
                                               self.use_applied_wrench)
        if verdict != "taken":
            self.counters[f"applied_wrenches_{verdict}"] += 1
            return
        self.counters["applied_wrenches"] += 1
        if self.thruster_loop is not None:
            failed = self.thruster_loop.applied(n, tau)
            if failed is not None:
                self.counters["thruster_failures_found"] += 1
                self.get_logger().error(
                    f"thruster {failed} gives no force (allocation residual at t = "
                    f"{n * self.h_s:.3f} s): the other thrusters take its part from the next "
                    "sample on")
        if self.use_applied_wrench:     # odometry n+1 may have come first and waited for it
            self._publish(self.supervisor.answer_waiting(self._wall_s()))

    @staticmethod
    def _known_failed(names, thrusters) -> tuple:
        """failed_thrusters, checked against the vehicle's thrusters (ValueError)."""
        names = [name for name in names if name]
        known = () if thrusters is None else thrusters.names
        unknown = [name for name in names if name not in known]
        if unknown:
            raise ValueError(f"failed_thrusters {unknown} are not thrusters of the vehicle "
                             f"(its thrusters: {list(known)})")
        return tuple(names)

    def state_status(self, answer) -> DiagnosticStatus:
        """/rov/controller/state of a CONTROL answer. One message is refilled every sample:
        building some 70 KeyValue messages per sample was the costliest part of the step."""
        d = answer.step
        gains = self.law.gains
        fmt = rc.fmt
        n = answer.n
        values = [str(n), fmt(n * self.h_s), self.law.design, d.tau2_branch, fmt(d.Q),
                  fmt(d.delta_Q_pred), str(d.adapted), str(answer.saturated),
                  str(self.gains_revision)]
        for vector in (d.eta_err, d.nu_err, d.tau, answer.tau, d.U_norms, np.diag(gains.K_p),
                       np.diag(gains.K_v)):
            values += [fmt(v) for v in vector]
        msg = self._state_message(len(d.U_norms))
        for kv, value in zip(msg.values, values):
            kv.value = value
        return msg

    def publish_internals(self, answer, stamp) -> None:
        """The law's internals of a CONTROL or FAILSAFE answer (its step's values, from the
        core: control/internals.py) on the INTERNALS_TOPICS, stamped t_n."""
        d = answer.step
        pubs, msgs = self.internals_pubs, self._internals_msgs
        if pubs["wrench_law"].get_subscription_count():
            pubs["wrench_law"].publish(rc.fill_wrench(msgs["wrench_law"], stamp, d.tau))
        if pubs["wrench_applied"].get_subscription_count():
            pubs["wrench_applied"].publish(rc.fill_wrench(msgs["wrench_applied"], stamp,
                                                          answer.tau))
        if pubs["eta_error"].get_subscription_count():
            pubs["eta_error"].publish(rc.fill_twist(msgs["eta_error"], stamp, rc.WORLD_FRAME,
                                                    d.eta_err))
        if pubs["nu_error"].get_subscription_count():
            pubs["nu_error"].publish(rc.fill_twist(msgs["nu_error"], stamp, rc.BODY_FRAME,
                                                   d.nu_err))
        if pubs["internals"].get_subscription_count():
            n_blocks = len(d.U_norms)
            array = self._internals_arrays.get(n_blocks)
            if array is None:
                array = self._internals_arrays[n_blocks] = rc.labelled_array(labels(n_blocks))
            array.data = internals(answer, self.h_s).tolist()
            pubs["internals"].publish(array)

    def _state_message(self, n_blocks: int) -> DiagnosticStatus:
        """The state message with its keys, for n_blocks estimate blocks (DAC 15, DAAC 16)."""
        msg = self._state_msgs.get(n_blocks)
        if msg is None:
            keys = ["sample", "t_s", "design", "tau2_branch", "Q", "delta_Q_pred", "adapted",
                    "saturated", "gains_revision"]
            for prefix, labels in (("eta_err", rc.DOF_LABELS), ("nu_err", rc.NU_LABELS),
                                   ("tau", rc.TAU_LABELS), ("tau_out", rc.TAU_LABELS),
                                   ("U_norm", [str(i + 1) for i in range(n_blocks)]),
                                   ("K_p", rc.DOF_LABELS), ("K_v", rc.NU_LABELS)):
                keys += [f"{prefix}[{label}]" for label in labels]
            msg = self._state_msgs[n_blocks] = rc.status(
                "adaptive_controller/state", DiagnosticStatus.OK, "", [(key, "") for key in keys])
        return msg

    def _on_watchdog(self) -> None:
        now = self._wall_s()
        self._publish(self.supervisor.tick(now))
        if now - self._last_diag_wall_s >= DIAGNOSTICS_PERIOD_S:
            self._publish_diagnostics()

    def health(self) -> tuple:
        """(level, message, items) of the controller's health."""
        level, notes, items = self.supervisor.health(self._wall_s())
        if self.supervisor.waiting_for_clock:
            self.get_logger().warn("use_sim_time and no /clock yet: waiting for /clock",
                                   throttle_duration_sec=5.0)
        for what, sub in (("odometry", self.odom_sub), ("reference window", self.window_sub)):
            note = unheard_note(self, what, sub)
            if note:
                level = max(level, WARN)
                notes.append(note)
        for what, watch in self.writers.items():
            watch.poll()
            if watch.rule.conflict and not watch.rule.refusing:
                level = max(level, WARN)
                notes.append(watch.rule.note())
            elif watch.rule.conflict:
                level = ERROR
                notes.insert(0, watch.rule.note() + (
                    ": two controllers on one vehicle" if what == "wrench" else
                    ": refused, not taken into the law"))
            items += [(f"{what.replace(' ', '_')}_{key}", value)
                      for key, value in watch.rule.counters.items()]
        if self.held:
            level = max(level, WARN)
            notes.append(f"parameters held, not in effect: {self.held}")
        items.insert(3, ("gains_revision", self.gains_revision))
        items += list(self._parameter_counters.items())
        if self.onboard is not None:
            items += [(f"onboard_{key}", value) for key, value in self.onboard.counters.items()]
        return LEVELS[level], "; ".join(notes) or "ok", items

    def _publish_diagnostics(self) -> None:
        self._last_diag_wall_s = self._wall_s()
        level, message, items = self.health()
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [rc.status("adaptive_controller", level, message, items)]
        self.diag_pub.publish(msg)


def internals_topic(state_topic: str, name: str) -> str:
    """The topic of internal `name` beside state_topic: /rov/controller/state ->
    /rov/controller/name."""
    base = state_topic.rsplit("/", 1)[0] if "/" in state_topic else ""
    return f"{base}/{name}" if base or state_topic.startswith("/") else name


def main(args=None):
    run_node(ControllerNode, args, kernels=True)


if __name__ == "__main__":
    main()
