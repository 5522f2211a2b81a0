"""ROS 2 node `adaptive_controller`: the core's DAC / DAAC law between odometry and wrench.

Subscribes /rov/odometry (measured state) and /rov/reference/window (and /clock with
use_sim_time); publishes /rov/wrench (WrenchStamped, base_link_frd, stamped t_n of the
odometry it answers), /rov/controller/state and /diagnostics; serves ~/arm (std_srvs/Trigger).

Sample rule (deterministic whatever the arrival order): odometry n is answered as soon as the
controller holds odometry n AND the reference at t_n and t_(n+1) (from any window received);
waiting samples are answered in order of n.
A repeat of odometry n (the plant re-publishes while it waits) is answered with the same,
cached wrench; the law is stepped exactly once per sample. Odometry older than the last
answered sample (zero stamps after the first sample included) is dropped and counted, so no
adaptation step ever runs with dt <= 0. Stamps must lie on the grid n h (h_s, read-only).

Safety layer (issue #4); in nominal operation it leaves every wrench bit-identical:
  * inputs: a non-finite value in any field, a quaternion with | |q| - 1 | > 0.01 (closer ones
    are renormalised), another frame_id, an off-grid stamp or a value beyond
    max_abs_position_m / max_abs_velocity is refused, counted per rule (refused_*), warned
    (throttled); it never reaches the law, so state and estimates are untouched.
  * gaps: when the previous stepped sample is not n - 1, DAC's p_bar history is dropped
    (law.forget_history: no update across the gap, the estimates are frozen over it).
  * failsafe (latched, like ArduSub's): it trips when the odometry skips more than
    input_timeout_samples samples, when the newest reference window is older than
    reference_timeout_samples samples at t_n, when no odometry came for odometry_timeout_s or an
    odometry waited reference_timeout_s for its reference (wall clock, steady; from the first
    answered sample on, since waiting for the first reference is start-up), when the law
    fails or gives a non-finite wrench or estimates, when an estimate block runs away
    (max_estimate_deviation), or when /clock jumps back. The wall-clock silence rule is off
    once the simulated plant reports its run finished (plant_sim status on /diagnostics),
    so that the end of a mission is not a fault. In failsafe
    every answer is a zero wrench (and a zero wrench is published every h while no odometry
    comes, for plants that hold the latest wrench); /diagnostics is at ERROR and names the
    reason. Fresh data alone does not resume control: ~/arm does, and only while the
    odometry and the reference are fresh; re-arming drops the p_bar history.
    (The reference is judged by its own rule, reference_timeout_samples: in lock-step the
    reference node may legitimately lag the plant within its window.)
  * clock: with use_sim_time the controller answers nothing before the first /clock (WARN
    "waiting for /clock"). A backward jump of /clock (a restarted plant, a looped bag) resets
    the loop: failsafe, the law restarts from its initial estimates, the sample history is
    cleared (so the new run, from n = 0, is accepted after ~/arm).
  * saturation: each component clamped to +-tau_max; the clamped wrench is what the law's
    p_bar uses as tau_(n-1) (law.set_applied_tau), and saturation is counted.
  * overruns: a step longer than h (wall) is counted and warned.
  * lock_safety_limits (read-only): tau_max and the timeouts become read-only.

/rov/controller/state is a diagnostic_msgs/DiagnosticStatus: every internal of the law's
step is a labelled key/value (eta_err[x] ... U_norm[15], branch, Q, dQ_pred, ...), floats
written with repr so that they read back exactly; a labelled, self-describing standard message
that also carries the string-valued tau2 branch (a Float64MultiArray could not).

Live parameters (on-set callback): each value is checked by its declaration
(rov_adaptive_control.parameters.controller: type, length, range, one of, gamma's count for the
design), the set is merged with the current values and a candidate law is built by the core
(ControllerConfig.build: symmetry, definiteness, (42)-(43) for DAC at the running h); on any
ValueError the set is refused with that reason and nothing changes. A valid
set is applied at the start of the next sample: gains via law.set_gains (estimates kept);
a change of `design` switches to a new law of that design with fresh initial estimates
(U_i = 0, DAAC U_16 = M_lower) and no history, logged and counted in the diagnostics.
"""
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.endpoints import publisher, subscription, unheard_note
from rov_adaptive_control.model.kinematics import GimbalLockError
from rov_adaptive_control.parameters.controller import (ADAPTIVE_CONTROLLER, LAW_PARAMETERS,
                                                        SAFETY_LIMITS, controller_config)
from rov_adaptive_control.ros.parameters import (CLOCK_QOS, RECORD_QOS, REFUSED, STREAM_QOS,
                                                 declare_parameters, refusal, run_node)

# The latest windows, also those published before this node joined (transient-local).
WINDOW_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Odometry samples kept while they wait for their reference (oldest dropped, counted stale).
MAX_PENDING = 100
# What a set rebuilds the law from (at the next sample); SAFETY_LIMITS: what
# lock_safety_limits makes read-only (imported here for the node's users). Both from the
# declarations.
LIVE_PARAMETERS = LAW_PARAMETERS
REFUSAL_KINDS = ("stamp", "non_finite", "quaternion", "frame", "range", "structure")
TAU2_BRANCHES = ("root", "real_part", "vertex", "none")
DIAGNOSTICS_PERIOD_S = 1.0
# WARN when an estimate block moved this far (Frobenius) from its initial value: a sign of
# drift (the paper's gains with noise: DAAC's blocks grow past 1e3 before it diverges).
ESTIMATE_WARN_NORM = 1e3


class ControllerNode(Node):
    """kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__("adaptive_controller", **kwargs)
        self._values = {}
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self._declare_parameters()
        g = self._value
        self.h_s = g("h_s")
        self.enforce = g("enforce_sampling_conditions")
        values = {name: g(name) for name in LIVE_PARAMETERS}
        self.law = self._build(values)          # raises ValueError: the node does not start
        self.tau_max = np.asarray(values["tau_max"], dtype=float)
        # Unset K_p / K_v mean the note's choice scaled to h; show the values the core chose.
        fill = [Parameter(name, value=np.diag(getattr(self.law.gains, name)).tolist())
                for name in ("K_p", "K_v") if values[name] is None]
        if fill:
            self.set_parameters(fill)
        self._pending = None
        self.gains_revision = 0
        self.counters = dict(samples=0, repeats=0, stale=0, law_errors=0, gaps=0,
                             saturated=0, overruns=0, failsafe_trips=0, failsafe_answers=0,
                             arms=0, arm_refusals=0, clock_jumps=0, parameter_sets=0,
                             parameter_refusals=0, design_changes=0, stale_windows=0,
                             **{f"refused_{k}": 0 for k in REFUSAL_KINDS})
        self.branch_counts = dict.fromkeys(TAU2_BRANCHES, 0)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._refs = {}                 # n -> ReferenceSample
        self._window_cache = {}         # n -> (raw point, ReferenceSample) of recent windows
        self._window_n = None           # sample index of the newest window's header
        self._window_wall_s = None
        self._odom = {}                 # n -> (eta_m, nu_m) waiting for references
        self._odom_wall_s = None        # when the oldest waiting odometry started to wait
        self._last_answer = None        # (n, WrenchStamped)
        self._last_stepped = None       # n of the last sample the law stepped
        self._last_input_wall_s = None  # last accepted (new) odometry sample, wall
        self._last_saturated = False
        self._state_msgs = {}           # n_blocks -> /rov/controller/state, refilled per sample
        self.failsafe = None            # reason (str) while latched; None = armed
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_diag_wall_s = -np.inf
        self.use_sim_time = bool(g("use_sim_time"))
        self._clock_ns = None           # newest /clock (sim time), ns

        self.wrench_pub = publisher(self, WrenchStamped, g("wrench_topic"), RECORD_QOS)
        self.state_pub = publisher(self, DiagnosticStatus, g("state_topic"), RECORD_QOS)
        self.diag_pub = publisher(self, DiagnosticArray, "/diagnostics", 10)
        self.odom_sub = subscription(self, Odometry, g("odometry_topic"), self._on_odometry,
                                     STREAM_QOS)
        self.window_sub = subscription(self, MultiDOFJointTrajectory, g("window_topic"),
                                       self._on_window, WINDOW_QOS)
        if self.use_sim_time:
            self.clock_sub = subscription(self, ClockMsg, "/clock", self._on_clock, CLOCK_QOS)
        # The simulated plant says when its run is over: silence after that is not a fault.
        self.diag_sub = subscription(self, DiagnosticArray, "/diagnostics",
                                     self._on_diagnostics, 10)
        self.run_finished = False
        self.arm_srv = self.create_service(Trigger, "~/arm", self._on_arm)
        # One period h: a stale input gives the zero wrench within its timeout plus h.
        self.watchdog = self.create_timer(self.h_s, self._on_watchdog, clock=self._steady)
        self.get_logger().info(f"adaptive_controller: {self.law.design}, h = {self.h_s} s")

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

    def _build(self, values: dict):
        """A new law from parameter values, each valid on its own (declarations); ValueError
        (the core's reason) for a combination the core refuses: the gains' symmetry and
        definiteness, (42)-(43) for DAC at the running h, h sigma < 1."""
        config = controller_config(dict(values, enforce_sampling_conditions=self.enforce))
        return config.build(self.h_s)

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Refuse a set that breaks a declaration or the relation of gamma and design (the
        declaration's reason), or whose law the core refuses (the core's reason); a valid
        set of law parameters is applied at the start of the next sample (_apply_pending)."""
        current = {name: self._value(name) for name in ADAPTIVE_CONTROLLER.names()}
        reason = refusal(ADAPTIVE_CONTROLLER, params, current)
        live = sorted(p.name for p in params if p.name in LIVE_PARAMETERS)
        candidate = None
        if not reason and live:
            values = dict(current, **{p.name: p.value for p in params})
            try:
                candidate = self._build(values)
            except ValueError as exc:
                reason = f"{REFUSED}: {exc}"
        if reason:
            self.counters["parameter_refusals"] += 1
            self.get_logger().warn(f"parameter set {sorted(p.name for p in params)} {reason}")
            return SetParametersResult(successful=False, reason=reason)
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
        self.tau_max = tau_max
        if candidate.design != self.law.design:
            self.counters["design_changes"] += 1
            self.get_logger().warn(f"design changed {self.law.design} -> {candidate.design}: "
                                   "new law, estimates reset to their initial values")
            self.law = candidate
        else:
            self.law.set_gains(candidate.gains)   # estimates kept
            self.law.robust = candidate.robust
            self.get_logger().info(f"parameters {names} in effect (revision "
                                   f"{self.gains_revision})")

    # --- failsafe -------------------------------------------------------------------------
    def _wall_s(self) -> float:
        # CLOCK_MONOTONIC, the steady clock of the watchdog timer, without the cost of an
        # rclpy Time object per call (three calls per sample)
        return time.monotonic()

    def trip(self, reason: str) -> None:
        """Latch the failsafe: zero wrench from now on until ~/arm."""
        if self.failsafe is not None:
            return
        self.failsafe = reason
        self.counters["failsafe_trips"] += 1
        self.get_logger().error(f"FAILSAFE: {reason}; zero wrench until re-armed (~/arm)")
        self._publish_diagnostics()

    def _inputs_fresh(self) -> str:
        """'' when odometry and reference are fresh enough to control, else why not."""
        now = self._wall_s()
        if self._last_input_wall_s is None or \
                now - self._last_input_wall_s > self._value("odometry_timeout_s"):
            return "no recent odometry"
        if self._window_wall_s is None or \
                now - self._window_wall_s > self._value("reference_timeout_s"):
            return "no recent reference window"
        if self.use_sim_time and self._clock_ns is None:
            return "waiting for /clock"
        return ""

    def _on_arm(self, _request, response):
        not_ready = self._inputs_fresh()
        if not_ready:
            self.counters["arm_refusals"] += 1
            response.success = False
            response.message = f"not armed: {not_ready}"
        else:
            if self.failsafe is not None:
                self.counters["arms"] += 1
                self.get_logger().warn(f"re-armed after failsafe ({self.failsafe})")
            self.failsafe = None
            self.law.forget_history()   # no p_bar across the failsafe period
            response.success = True
            response.message = "armed"
        self._publish_diagnostics()
        return response

    # --- inputs ---------------------------------------------------------------------------
    def _refuse(self, what: str, exc: ValueError) -> None:
        kind = getattr(exc, "kind", "structure")
        self.counters[f"refused_{kind}"] += 1
        self.get_logger().warn(f"{what} refused ({kind}): {exc}", throttle_duration_sec=5.0)

    def _check_ranges(self, position, rates, what: str) -> None:
        """InputError "range" when a position or a rate is implausibly large: such values are
        finite but would overflow the regressor (nu_i nu_j) and poison the estimates."""
        p_max, v_max = self._value("max_abs_position_m"), self._value("max_abs_velocity")
        if np.abs(position).max() > p_max or np.abs(rates).max() > v_max:
            raise rc.InputError("range", f"{what} beyond +-{p_max:g} m or +-{v_max:g} m/s, "
                                "rad/s")

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.name == "plant_sim" and \
                    any(kv.key == "finished" and kv.value == "True" for kv in s.values):
                if not self.run_finished:
                    self.get_logger().info("plant_sim finished its run: idle, no failsafe on "
                                           "the silence that follows")
                self.run_finished = True

    def _on_clock(self, msg: ClockMsg) -> None:
        ns = rc.stamp_to_ns(msg.clock)
        if self._clock_ns is not None and ns < self._clock_ns:
            self._on_clock_jump(self._clock_ns, ns)
        first = self._clock_ns is None
        self._clock_ns = ns
        if first:
            self.get_logger().info("/clock received: sim time running")
            self._try_step()

    def _on_clock_jump(self, old_ns: int, new_ns: int) -> None:
        """A backward jump: the mission restarted (or a bag looped). The estimates belong to
        the old run and every stored sample to the old time line: reset the law, clear the
        history, failsafe until re-armed."""
        self.counters["clock_jumps"] += 1
        self.run_finished = False
        self.law.reset()
        self._refs.clear()
        self._window_cache.clear()
        self._odom.clear()
        self._window_n = None
        self._last_answer = None
        self._last_stepped = None
        self.trip(f"/clock jumped back from {old_ns * 1e-9:.3f} s to {new_ns * 1e-9:.3f} s: "
                  "estimates reset")

    def _on_window(self, msg: MultiDOFJointTrajectory) -> None:
        try:
            refs = rc.window_to_references(msg, self.h_s, self._window_cache)
            for n, sample in refs.items():
                if self._refs.get(n) is not sample:     # not checked on an earlier window
                    self._check_ranges(sample.eta_r[:3], sample.eta_r_dot, "reference")
        except (ValueError, IndexError) as exc:
            self._refuse("reference window", exc)
            return
        n0 = rc.sample_index(msg.header.stamp, self.h_s)
        if self._window_n is not None and n0 < self._window_n:
            self.counters["stale_windows"] += 1
            return
        self._window_n = n0
        self._window_wall_s = self._wall_s()
        self._refs.update(refs)
        self._try_step()

    def _on_odometry(self, msg: Odometry) -> None:
        try:
            n = rc.sample_index(msg.header.stamp, self.h_s)
            eta_m, nu_m = rc.odometry_to_state(msg)
            self._check_ranges(eta_m[:3], nu_m, "odometry")
        except ValueError as exc:
            self._refuse("odometry", exc)
            return
        if self._last_answer is not None and n <= self._last_answer[0]:
            if n == self._last_answer[0]:
                self.counters["repeats"] += 1
                self.wrench_pub.publish(self._last_answer[1])
            else:
                self.counters["stale"] += 1
            return
        if n in self._odom:
            self.counters["repeats"] += 1
            return
        self._last_input_wall_s = self._wall_s()
        if not self._odom:
            self._odom_wall_s = self._wall_s()
        self._odom[n] = (eta_m, nu_m)
        while len(self._odom) > MAX_PENDING:
            del self._odom[min(self._odom)]
            self.counters["stale"] += 1
        self._try_step()

    def _try_step(self) -> None:
        """Answer the waiting odometry samples in order, each once its references are here."""
        if self.use_sim_time and self._clock_ns is None:
            return                      # waits for /clock (said so in the diagnostics)
        while self._odom:
            n = min(self._odom)
            if n not in self._refs or n + 1 not in self._refs:
                return
            eta_m, nu_m = self._odom.pop(n)
            self._odom_wall_s = self._wall_s()
            self._step(n, eta_m, nu_m)

    def _step(self, n: int, eta_m, nu_m) -> None:
        timeout = self._value("input_timeout_samples")
        previous = None if self._last_answer is None else self._last_answer[0]
        if previous is not None and n - previous > timeout + 1:
            self.trip(f"odometry stale: no sample from {previous} to {n} ({n - previous - 1} "
                      f"missing > input_timeout_samples = {timeout})")
        elif self._window_n is not None and \
                n - self._window_n > self._value("reference_timeout_samples"):
            self.trip(f"reference stale at sample {n}: newest window is from sample "
                      f"{self._window_n} (> reference_timeout_samples = "
                      f"{self._value('reference_timeout_samples')} old)")
        if self.failsafe is not None:
            self._answer_zero(n)
            return
        self._apply_pending()
        if self._last_stepped is not None and n != self._last_stepped + 1:
            self.counters["gaps"] += 1
            self.law.forget_history()   # freeze the estimates over the gap (no p_bar jump)
        U_before = self.law.U.copy()
        started = time.perf_counter()
        try:
            tau = self.law.step(n * self.h_s, eta_m, nu_m, self._refs[n], self._refs[n + 1])
            fault = "" if np.isfinite(tau).all() and np.isfinite(self.law.U).all() else \
                "the law gave a non-finite wrench or estimates"
            deviation = self._estimate_deviation()
            if not fault and deviation > self._value("max_estimate_deviation"):
                fault = (f"estimates diverged: a block moved {deviation:.3g} from its initial "
                         f"value (> max_estimate_deviation = "
                         f"{self._value('max_estimate_deviation'):g})")
        except (GimbalLockError, ValueError, FloatingPointError) as exc:
            fault = f"the law failed: {exc}"
        if fault:
            self.counters["law_errors"] += 1
            self.law.U = U_before       # estimates untouched by the failed step
            self.law.forget_history()
            self.trip(f"{fault} at n = {n}")
            self._answer_zero(n)
            return
        tau_out = np.clip(tau, -self.tau_max, self.tau_max)
        self.law.set_applied_tau(tau_out)   # p_bar's tau_(n-1) is what the thrusters got
        self._last_saturated = bool(np.any(tau_out != tau))
        if self._last_saturated:
            self.counters["saturated"] += 1
        self.branch_counts[self.law.last.tau2_branch] += 1
        self._last_stepped = n
        self._answer(n, tau_out)
        self.counters["samples"] += 1
        self.state_pub.publish(self.state_status(n, self._last_saturated, tau_out))
        elapsed = time.perf_counter() - started
        if elapsed > self.h_s:
            self.counters["overruns"] += 1
            self.get_logger().warn(f"overrun: step {n} took {elapsed * 1e3:.1f} ms > h = "
                                   f"{self.h_s * 1e3:g} ms (overruns: "
                                   f"{self.counters['overruns']})", throttle_duration_sec=5.0)

    def _estimate_deviation(self) -> float:
        """max_i ||U_i - U_i(0)||_F: how far adaptation has moved the estimates."""
        deviation = (self.law.U - self.law.initial_estimates()).reshape(self.law.n_blocks, -1)
        return float(np.sqrt(np.max(np.einsum("ki,ki->k", deviation, deviation))))

    def _answer(self, n: int, tau_out) -> None:
        wrench = rc.tau_to_wrench(rc.sample_stamp(n, self.h_s), tau_out)
        self.wrench_pub.publish(wrench)
        self._last_answer = (n, wrench)
        # References before t_n are never needed again (failsafe answers included, so that
        # a long failsafe does not pile them up).
        for held in (self._refs, self._window_cache):
            for old in [k for k in held if k < n]:
                del held[old]

    def _answer_zero(self, n: int) -> None:
        self.counters["failsafe_answers"] += 1
        self._answer(n, np.zeros(6))

    # --- outputs --------------------------------------------------------------------------
    def state_status(self, n: int, saturated: bool, tau_out) -> DiagnosticStatus:
        """/rov/controller/state of sample n. One message is refilled every sample: building
        some 70 KeyValue messages per sample was the costliest part of the step."""
        d = self.law.last
        gains = self.law.gains
        fmt = rc.fmt
        values = [str(n), fmt(n * self.h_s), self.law.design, d.tau2_branch, fmt(d.Q),
                  fmt(d.delta_Q_pred), str(d.adapted), str(saturated), str(self.gains_revision)]
        for vector in (d.eta_err, d.nu_err, d.tau, tau_out, d.U_norms, np.diag(gains.K_p),
                       np.diag(gains.K_v)):
            values += [fmt(v) for v in vector]
        msg = self._state_message(len(d.U_norms))
        for kv, value in zip(msg.values, values):
            kv.value = value
        return msg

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
        if self.failsafe is None and self._last_input_wall_s is not None and \
                not self.run_finished:
            if now - self._last_input_wall_s > self._value("odometry_timeout_s"):
                self.trip(f"odometry stale: none for {now - self._last_input_wall_s:.2f} s "
                          f"(odometry_timeout_s = {self._value('odometry_timeout_s')})")
            # Before the first answer the controller is starting up, not failing: waiting
            # for the first reference (slow discovery on a loaded machine) publishes nothing.
            elif self._odom and self._last_answer is not None and \
                    now - self._odom_wall_s > self._value("reference_timeout_s"):
                self.trip(f"reference missing: odometry {min(self._odom)} waited "
                          f"{now - self._odom_wall_s:.2f} s for t_n, t_(n+1)")
        if self.failsafe is not None:
            # Answer what waits with zero; with nothing waiting, tell a plant that holds the
            # latest wrench (ZOH) to stop, stamped with the next sample.
            # Not cached as an answer: odometry of that sample must still be taken when it comes.
            for n in sorted(self._odom):
                self._answer_zero(n)
            self._odom.clear()
            next_n = 0 if self._last_answer is None else self._last_answer[0] + 1
            self.wrench_pub.publish(rc.tau_to_wrench(rc.sample_stamp(next_n, self.h_s),
                                                     np.zeros(6)))
        if now - self._last_diag_wall_s >= DIAGNOSTICS_PERIOD_S:
            self._publish_diagnostics()

    def health(self) -> tuple:
        """(level, message, items) of the controller's health."""
        now = self._wall_s()
        level, notes = DiagnosticStatus.OK, []
        if self.failsafe is not None:
            level = DiagnosticStatus.ERROR
            notes.append(f"FAILSAFE: {self.failsafe}")
        if self.run_finished:
            notes.append("plant finished its run: idle")
        if self.use_sim_time and self._clock_ns is None:
            level = max(level, DiagnosticStatus.WARN)
            notes.append("use_sim_time and no /clock yet: waiting for /clock")
            self.get_logger().warn(notes[-1], throttle_duration_sec=5.0)
        if self._last_input_wall_s is None:
            level = max(level, DiagnosticStatus.WARN)
            notes.append("no odometry yet (nothing but zero is published)")
        for what, sub in (("odometry", self.odom_sub), ("reference window", self.window_sub)):
            note = unheard_note(self, what, sub)
            if note:
                level = max(level, DiagnosticStatus.WARN)
                notes.append(note)
        refused = sum(self.counters[f"refused_{k}"] for k in REFUSAL_KINDS)
        U_dev = self._estimate_deviation()
        for bad, note in ((refused, f"{refused} inputs refused"),
                          (self.counters["overruns"], f"{self.counters['overruns']} overruns"),
                          (self._last_saturated, "saturated"),
                          (U_dev > ESTIMATE_WARN_NORM, f"estimates moved {U_dev:.3g} from "
                           "their initial values")):
            if bad:
                level = max(level, DiagnosticStatus.WARN)
                notes.append(note)
        ages = {"odometry_age_s": None if self._last_input_wall_s is None
                else now - self._last_input_wall_s,
                "reference_age_s": None if self._window_wall_s is None
                else now - self._window_wall_s}
        items = [("design", self.law.design), ("armed", self.failsafe is None),
                 ("failsafe", self.failsafe or ""), ("gains_revision", self.gains_revision),
                 ("last_sample", -1 if self._last_answer is None else self._last_answer[0]),
                 ("U_deviation_max", rc.fmt(U_dev)),
                 ("U_norm_total", rc.fmt(np.linalg.norm(self.law.U_norms)))]
        items += [(k, "" if v is None else rc.fmt(v)) for k, v in ages.items()]
        items += list(self.counters.items())
        items += [(f"tau2_{b}", c) for b, c in self.branch_counts.items()]
        return level, "; ".join(notes) or "ok", items

    def _publish_diagnostics(self) -> None:
        self._last_diag_wall_s = self._wall_s()
        level, message, items = self.health()
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [rc.status("adaptive_controller", level, message, items)]
        self.diag_pub.publish(msg)


def main(args=None):
    run_node(ControllerNode, args)


if __name__ == "__main__":
    main()
