"""ROS 2 node `adaptive_controller`: the core's DAC / DAAC law between odometry and wrench.

Subscribes /rov/odometry (measured state) and /rov/reference/window; publishes /rov/wrench
(WrenchStamped, base_link_frd, stamped t_n of the odometry it answers), /rov/controller/state
and /diagnostics.

Sample rule (deterministic whatever the arrival order): odometry n is answered as soon as the
controller holds odometry n AND the reference at t_n and t_(n+1) (from any window received);
waiting samples are answered in order of n.
A repeat of odometry n (the plant re-publishes while it waits) is answered with the same,
cached wrench; the law is stepped exactly once per sample. Odometry older than the last
answered sample is ignored. Stamps must lie on the grid n h (h_s, read-only), else the message
is refused and counted.

/rov/controller/state is a diagnostic_msgs/DiagnosticStatus: every internal of the law's
step is a labelled key/value (eta_err[x] ... U_norm[15], branch, Q, dQ_pred, ...), floats
written with repr so that they read back exactly; a labelled, self-describing standard message
that also carries the string-valued tau2 branch (a Float64MultiArray could not).

Live parameters (on-set callback): a set is merged with the current values, a candidate law is
built by the core (ControllerConfig.build: shapes, signs, NaN, (42)-(43) for DAC at the running
h); on any ValueError the set is refused with the core's reason and nothing changes. A valid
set is applied at the start of the next sample: gains via law.set_gains (estimates kept);
a change of `design` switches to a new law of that design with fresh initial estimates
(U_i = 0, DAAC U_16 = M_lower) and no history, logged and counted in the diagnostics.
"""

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import MultiDOFJointTrajectory

from rov_adaptive_control import ros_conversions as rc
from rov_adaptive_control.gains import DAAC_BLOCKS, DAC_BLOCKS, TAU2_RULES
from rov_adaptive_control.kinematics import GimbalLockError
from rov_adaptive_control.laws import DESIGNS
from rov_adaptive_control.ros_params import (BIG, RECORD_QOS, STREAM_QOS, check_vector, declare,
                                             run_node)
from rov_adaptive_control.simulation import ControllerConfig
from rov_plant_sim.parameters import PAPER_M_LOWER

# The latest windows, also those published before this node joined (transient-local).
WINDOW_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Odometry samples kept while they wait for their reference (oldest dropped, counted stale).
MAX_PENDING = 100
LIVE_PARAMETERS = ("design", "K_p", "K_v", "M_lower", "gamma", "tau2_rule", "tau_max")
GAIN_MAX = 1e9
DEFAULT_TAU_MAX = [1e4] * 6


class ControllerNode(Node):
    """kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__("adaptive_controller", **kwargs)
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
        self.counters = dict(samples=0, repeats=0, stale=0, stamp_errors=0, invalid_inputs=0,
                             saturated=0, parameter_sets=0, parameter_refusals=0,
                             design_changes=0, law_errors=0)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._refs = {}                 # n -> ReferenceSample
        self._odom = {}                 # n -> (eta_m, nu_m) waiting for references
        self._odom_wall_s = None
        self._last_answer = None        # (n, WrenchStamped)
        self._last_input_wall_s = None
        self._status_note = ""
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)

        self.wrench_pub = self.create_publisher(WrenchStamped, g("wrench_topic"), RECORD_QOS)
        self.state_pub = self.create_publisher(DiagnosticStatus, g("state_topic"), RECORD_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.odom_sub = self.create_subscription(Odometry, g("odometry_topic"), self._on_odometry,
                                                 STREAM_QOS)
        self.window_sub = self.create_subscription(MultiDOFJointTrajectory, g("window_topic"),
                                                   self._on_window, WINDOW_QOS)
        self.watchdog = self.create_timer(0.5, self._on_watchdog, clock=self._steady)
        self.get_logger().info(f"adaptive_controller: {self.law.design}, h = {self.h_s} s")

    # --- parameters -----------------------------------------------------------------------
    def _declare_parameters(self) -> None:
        ro = dict(read_only=True)
        declare(self, "design", "DAC", "control law: DAC (Design I) or DAAC (Design II); a "
                "change restarts the estimates", constraints="one of: " + ", ".join(DESIGNS))
        declare(self, "h_s", 0.05, "sampling period h, s (checked against odometry stamps)",
                lo=1e-4, hi=10.0, **ro)
        declare(self, "K_p", Parameter.Type.DOUBLE_ARRAY,
                "diagonal of K_p, 1/s (6 elements, each in [0, 1e9]); unset = I/h", lo=0.0,
                hi=GAIN_MAX, constraints="6 elements >= 0; DAC: max < 2/h (42)")
        declare(self, "K_v", Parameter.Type.DOUBLE_ARRAY,
                "diagonal of K_v, N s/m (x3) and N m s/rad (x3), each in [0, 1e9]; unset = "
                "M_lower/h", lo=0.0, hi=GAIN_MAX,
                constraints="6 elements >= 0; DAC: (2/h) M_lower - K_v > 0 (43)")
        declare(self, "M_lower", [float(v) for v in PAPER_M_LOWER],
                "diagonal of M_lower (lower bound of M), kg (x3) and kg m^2 (x3), each in "
                "(0, 1e9]", lo=0.0, hi=GAIN_MAX, constraints="6 elements > 0")
        declare(self, "gamma", [1.0], "adaptation gains Gamma_i = gamma_i I, dimensionless "
                "scale: 1 element (all blocks) or one per block (15 DAC, 16 DAAC), each in "
                "[0, 1e9]", lo=0.0, hi=GAIN_MAX, constraints="1, 15 (DAC) or 16 (DAAC) elements")
        declare(self, "tau2_rule", "paper", "DAC tau2: paper (eq. (32) root, else (46)) or "
                "vertex (always (46))", constraints="one of: " + ", ".join(TAU2_RULES))
        declare(self, "tau_max", list(DEFAULT_TAU_MAX), "saturation |tau_i| <= tau_max[i]: "
                "N (X, Y, Z) and N m (K, M, N), each in [0, 1e9]; the wrench is clamped",
                lo=0.0, hi=BIG, constraints="6 elements >= 0")
        declare(self, "enforce_sampling_conditions", True, "DAC refuses gains that break "
                "(42)-(43) for h", **ro)
        declare(self, "odometry_timeout_s", 2.0, "warn when no odometry came for this long "
                "(wall s)", lo=1e-3, hi=3600.0)
        declare(self, "reference_timeout_s", 2.0, "warn when odometry n waited this long "
                "(wall s) for the reference at t_n and t_(n+1)", lo=1e-3, hi=3600.0)
        for name, default, desc in (
                ("odometry_topic", "/rov/odometry", "measured state (nav_msgs/Odometry)"),
                ("window_topic", "/rov/reference/window",
                 "reference window (trajectory_msgs/MultiDOFJointTrajectory)"),
                ("wrench_topic", "/rov/wrench", "commanded wrench (geometry_msgs/WrenchStamped)"),
                ("state_topic", "/rov/controller/state",
                 "law internals (diagnostic_msgs/DiagnosticStatus)")):
            declare(self, name, default, desc, **ro)

    def _value(self, name: str):
        """A parameter's value; None for a declared but unset one (K_p, K_v)."""
        return self.get_parameter_or(name).value

    def _build(self, values: dict):
        """A new law from parameter values; ValueError (reason) for anything invalid."""
        design = values["design"]
        if design not in DESIGNS:
            raise ValueError(f"design must be one of {DESIGNS}, got {design!r}")
        n_blocks = DAC_BLOCKS if design == "DAC" else DAAC_BLOCKS
        K_p = None if values["K_p"] is None else \
            check_vector("K_p", values["K_p"], 6, 0.0, GAIN_MAX, "1/s")
        K_v = None if values["K_v"] is None else \
            check_vector("K_v", values["K_v"], 6, 0.0, GAIN_MAX, "N s/m, N m s/rad")
        M_lower = check_vector("M_lower", values["M_lower"], 6, 0.0, GAIN_MAX, "kg, kg m^2")
        if min(M_lower) <= 0.0:
            raise ValueError(f"M_lower must be > 0 (positive definite), got {M_lower}")
        gamma = check_vector("gamma", values["gamma"], (1, n_blocks), 0.0, GAIN_MAX, "")
        check_vector("tau_max", values["tau_max"], 6, 0.0, BIG, "N, N m")
        if values["tau2_rule"] not in TAU2_RULES:
            raise ValueError(f"tau2_rule must be one of {TAU2_RULES}, got {values['tau2_rule']!r}")
        config = ControllerConfig(design=design, K_p=K_p, K_v=K_v, M_lower=tuple(M_lower),
                                  gamma=gamma[0] if len(gamma) == 1 else gamma,
                                  tau2_rule=values["tau2_rule"],
                                  enforce_sampling_conditions=self.enforce)
        return config.build(self.h_s)

    def _on_set_parameters(self, params) -> SetParametersResult:
        live = {p.name: p for p in params if p.name in LIVE_PARAMETERS}
        if not live:
            return SetParametersResult(successful=True)
        values = {name: self._value(name) for name in LIVE_PARAMETERS}
        for name, p in live.items():
            values[name] = p.value
        try:
            candidate = self._build(values)
        except ValueError as exc:
            self.counters["parameter_refusals"] += 1
            reason = f"refused, nothing changed: {exc}"
            self.get_logger().warn(f"parameter set {sorted(live)} {reason}")
            return SetParametersResult(successful=False, reason=reason)
        # Applied at the start of the next sample (_apply_pending).
        self._pending = (candidate, np.asarray(values["tau_max"], dtype=float), sorted(live))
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
            self.get_logger().info(f"parameters {names} in effect (revision "
                                   f"{self.gains_revision})")

    # --- inputs ---------------------------------------------------------------------------
    def _wall_s(self) -> float:
        return self._steady.now().nanoseconds * 1e-9

    def _on_window(self, msg: MultiDOFJointTrajectory) -> None:
        try:
            refs = rc.window_to_references(msg, self.h_s)
        except (ValueError, IndexError) as exc:
            self.counters["stamp_errors"] += 1
            self.get_logger().warn(f"reference window refused: {exc}", throttle_duration_sec=5.0)
            return
        self._refs.update(refs)
        self._try_step()

    def _on_odometry(self, msg: Odometry) -> None:
        self._last_input_wall_s = self._wall_s()
        try:
            n = rc.sample_index(msg.header.stamp, self.h_s)
            eta_m, nu_m = rc.odometry_to_state(msg)
        except ValueError as exc:
            self.counters["stamp_errors" if "stamp" in str(exc) else "invalid_inputs"] += 1
            self.get_logger().warn(f"odometry refused: {exc}", throttle_duration_sec=5.0)
            return
        if self._last_answer is not None and n <= self._last_answer[0]:
            if n == self._last_answer[0]:
                self.counters["repeats"] += 1
                self.wrench_pub.publish(self._last_answer[1])
            else:
                self.counters["stale"] += 1
            return
        if not self._odom:
            self._odom_wall_s = self._wall_s()
        self._odom[n] = (eta_m, nu_m)
        while len(self._odom) > MAX_PENDING:
            del self._odom[min(self._odom)]
            self.counters["stale"] += 1
        self._try_step()

    def _try_step(self) -> None:
        """Answer the waiting odometry samples in order, each once its references are here."""
        while self._odom:
            n = min(self._odom)
            if n not in self._refs or n + 1 not in self._refs:
                return
            eta_m, nu_m = self._odom.pop(n)
            self._odom_wall_s = self._wall_s()
            self._step(n, eta_m, nu_m)

    def _step(self, n: int, eta_m, nu_m) -> None:
        self._apply_pending()
        try:
            tau = self.law.step(n * self.h_s, eta_m, nu_m, self._refs[n], self._refs[n + 1])
        except (GimbalLockError, ValueError, FloatingPointError) as exc:
            self.counters["law_errors"] += 1
            self.get_logger().error(f"law step at n = {n} failed: {exc}; holding no wrench")
            return
        if not np.all(np.isfinite(tau)):
            self.counters["law_errors"] += 1
            self.get_logger().error(f"law gave a non-finite wrench at n = {n}")
            return
        tau_out = np.clip(tau, -self.tau_max, self.tau_max)
        saturated = bool(np.any(tau_out != tau))
        if saturated:
            self.counters["saturated"] += 1
        stamp = rc.sample_stamp(n, self.h_s)
        wrench = rc.tau_to_wrench(stamp, tau_out)
        self.wrench_pub.publish(wrench)
        self._last_answer = (n, wrench)
        self.counters["samples"] += 1
        for old in [k for k in self._refs if k < n]:
            del self._refs[old]
        self.state_pub.publish(self.state_status(n, saturated, tau_out))

    # --- outputs --------------------------------------------------------------------------
    def state_status(self, n: int, saturated: bool, tau_out) -> DiagnosticStatus:
        d = self.law.last
        items = [("sample", n), ("t_s", rc.fmt(n * self.h_s)), ("design", self.law.design),
                 ("tau2_branch", d.tau2_branch), ("Q", rc.fmt(d.Q)),
                 ("delta_Q_pred", rc.fmt(d.delta_Q_pred)), ("adapted", d.adapted),
                 ("saturated", saturated), ("gains_revision", self.gains_revision)]
        items += rc.vector_items("eta_err", d.eta_err, rc.DOF_LABELS)
        items += rc.vector_items("nu_err", d.nu_err, rc.NU_LABELS)
        items += rc.vector_items("tau", d.tau, rc.TAU_LABELS)
        items += rc.vector_items("tau_out", tau_out, rc.TAU_LABELS)
        items += rc.vector_items("U_norm", d.U_norms,
                                 [str(i + 1) for i in range(len(d.U_norms))])
        items += rc.vector_items("K_p", np.diag(self.law.gains.K_p), rc.DOF_LABELS)
        items += rc.vector_items("K_v", np.diag(self.law.gains.K_v), rc.NU_LABELS)
        return rc.status("adaptive_controller/state", DiagnosticStatus.OK, "", items)

    def _on_watchdog(self) -> None:
        now = self._wall_s()
        level, notes = DiagnosticStatus.OK, []
        if self._last_input_wall_s is None or \
                now - self._last_input_wall_s > self.get_parameter("odometry_timeout_s").value:
            level = DiagnosticStatus.WARN
            notes.append("no recent odometry")
        if self._odom and \
                now - self._odom_wall_s > self.get_parameter("reference_timeout_s").value:
            level = DiagnosticStatus.WARN
            notes.append(f"odometry {min(self._odom)} waits for the reference at t_n, t_(n+1)")
            self.get_logger().warn(notes[-1], throttle_duration_sec=5.0)
        if self.counters["law_errors"]:
            level = DiagnosticStatus.ERROR
        items = [("design", self.law.design), ("gains_revision", self.gains_revision),
                 ("last_sample", -1 if self._last_answer is None else self._last_answer[0])]
        items += list(self.counters.items())
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [rc.status("adaptive_controller", level, "; ".join(notes) or "ok", items)]
        self.diag_pub.publish(msg)


def main(args=None):
    run_node(ControllerNode, args)


if __name__ == "__main__":
    main()
