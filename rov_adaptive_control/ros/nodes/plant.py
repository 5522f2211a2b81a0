"""ROS 2 node `plant_sim`: the sampled plant (rov_adaptive_control.sim.plant.PlantSimulator) on topics.

Publishes the measured state (/rov/odometry), the true state (/rov/odometry/ground_truth),
/clock (mission time t_n = n h) and /diagnostics; subscribes /rov/wrench.

Lock-step protocol (mode = lockstep):
  * start: wait until the controller (a subscriber of odometry and a publisher of the wrench),
    the reference (a subscriber of /clock, a publisher of every topic in start_publishers) and
    min_ground_truth_subscribers readers of the ground truth (min_odometry_subscribers of the
    measured state) are matched, then publish sample 0;
  * at sample n: publish /clock = t_n, the ground truth, then the measurement of sample n
    (noise drawn once per sample: 6 eta then 6 nu draws, as simulate() does);
  * advance to t_(n+1) (plant.step with that wrench held, ZOH) only when the wrench stamped
    t_n arrives. Until then sample n is re-published unchanged every republish_period_s (a
    late-joining or restarted controller is fine; the controller answers a repeat with the
    same wrench);
  * timeout rule: when no wrench stamped t_n came within wrench_timeout_s (wall time) the plant
    advances without it (see stale_wrench_policy), counts it in `wrench_timeouts` and warns.
    Wrenches stamped other than t_n are ignored and counted.
  * end: after duration_s (round(duration_s / h) samples, as Scenario.steps) it stops stepping
    and publishes a final diagnostic with finished = true; it keeps spinning until shut down.
Real-time (mode = realtime): the same start condition; then a wall timer at 1/h steps the
plant with the wrench stamped t_n if it came, else by stale_wrench_policy, and counts
`late_wrenches` (no wrench stamped t_n by the tick). It keeps the latest wrench stamped t_n
and the one stamped t_(n+1) apart (a controller in failsafe sends its stop stamped t_(n+1));
others are ignored and counted. /clock is published in both modes (mission time). Once the
controller answers, the tick publishes odometry n alone; /clock t_n, the ground truth of n
and the due diagnostics follow when the wrench stamped t_n is in, or at the next tick when
it is not. Their readers (reference, recorders, monitors) then run after the control
exchange instead of beside it: on 2 cores that took the p99 wrench latency from 4.4 to
2.4 ms (dds_bench).
Late or missing wrenches by cause (real time): each sample counted in `late_wrenches` is
counted once more, when its wrench comes or is given up, as one of
  late_controller: the wrench's source time stamp (the controller's publish) minus odometry
    n's hand-off to DDS is over h/2: the controller answered late;
  late_transport: its reception minus its source time stamp is over 1 ms: DDS delivered late;
  late_plant: neither: the wrench was in this node's reader in time, but the executor took
    it in after the tick (this process was not scheduled, or its tick ran early);
  late_missing: no wrench stamped t_n came within LATENCY_WINDOW_SAMPLES samples (or by the
    end of the run).
A stall of the transport shows as late_transport; an overloaded machine as late_controller
and late_plant.
Wrench latency (both modes): from odometry n handed to DDS to the first wrench stamped t_n
received by this node (the reader's DDS reception time stamp; the wrench is applied at the
next tick in real time, at once in lock-step), in a 10 us histogram; its p50, p99 and max are
in /diagnostics (wrench_latency_*_ms), and the five worst with their sample and when its
odometry was sent (wrench_latency_worst: "ms@n@sent_ns, ...", system clock ns), so that a
benchmark can set each beside the machine's counters of that moment (hypervisor steal, the
processes' run-queue wait).
Perimeter (any local process can publish a wrench): every wrench applied is clamped to the
plant's own wrench_limit (|tau_i| <= wrench_limit[i], counted in `clamped_wrenches`, WARN),
whatever the controller's tau_max. A sample the plant cannot integrate (a stage's pitch at
+-90 deg, where the Euler-angle kinematics are singular, or a non-finite state:
sim.plant.StateLost) ends the run: one fatal log line with the reason, an ERROR diagnostic,
and the process exits with EXIT_STATE_LOST (6; rov-mission then exits 6 too), no traceback.
stale_wrench_policy (what the thrusters get over a sample whose wrench is missing):
  "zero" (default): a wrench is valid for the sample it is stamped for only, as a thruster
  interface with a command timeout of one sample. "hold": the previously applied wrench
  (ZOH of the latest). Holding is unsafe with the paper's deadbeat gains (K_p = I/h,
  K_v = M_lower/h): with 30 % of the samples missing, DAC diverged within 30 s in every seed
  tried, while with "zero" it tracked to ~6 cm (issue #4, fault relay).
"""
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from rov_adaptive_control.health import RECENT_WINDOW_S, RecentCounts
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.endpoints import publisher, subscription, unheard_note
from rov_adaptive_control.ros.writer_watch import WriterWatch
from rov_adaptive_control.sim.latency import LatencyHistogram, worst_text
from rov_adaptive_control.parameters.plant import PLANT_SIM, scenario as plant_scenario
from rov_adaptive_control.ros.parameters import (CLOCK_QOS, DIAGNOSTICS_TOPIC, STATE_QOS,
                                                 STREAM_QOS, RunEnded, declare_parameters,
                                                 run_node)
from rov_adaptive_control.sim.scenario import plant_simulator, scenario_path
from rov_adaptive_control.sim.plant import EXIT_STATE_LOST, StateLost
from rov_adaptive_control.model.thrusters import capped
from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.sim.wrench_limit import WrenchLimit

# A wrench later than this many samples is not timed (its odometry's send time is dropped)
# and a late sample's wrench that has not come by then is counted missing.
LATENCY_WINDOW_SAMPLES = 100
# A late wrench is the transport's when DDS took longer than this to deliver it, ns.
TRANSPORT_LATE_NS = 1_000_000
LATE_CAUSES = ("late_controller", "late_transport", "late_plant", "late_missing")
# The counters whose growth within the last RECENT_WINDOW_S makes the status WARN.
WARN_COUNTERS = ("wrench_timeouts", "late_wrenches", "clamped_wrenches")


class PlantNode(Node):
    """The plant simulator node; kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__("plant_sim", **kwargs)
        p = self._declare_parameters()
        self.mode = p["mode"]
        self.hold_stale = p["stale_wrench_policy"] == "hold"
        self.h_s = p["h_s"]
        scenario = plant_scenario(p)
        path = scenario_path(scenario)
        self.plant = plant_simulator(scenario, path)
        self.noise = self.plant.params.noise
        self.steps = scenario.steps
        # with thrusters, at most what they give (model/thrusters.py, wrench_bound)
        self.wrench_limit = WrenchLimit(capped(p["wrench_limit"],
                                               load_vehicle(scenario.vehicle).wrench_bound()))
        self.sigma_eta = np.asarray(self.noise.sigma_eta) if self.noise.enabled else np.zeros(6)
        self.sigma_nu = np.asarray(self.noise.sigma_nu) if self.noise.enabled else np.zeros(6)

        self.odom_pub = publisher(self, Odometry, p["odometry_topic"], STREAM_QOS)
        self.truth_pub = publisher(self, Odometry, p["ground_truth_topic"], STATE_QOS)
        self.diag_pub = publisher(self, DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.clock_pub = publisher(self, Clock, "/clock", CLOCK_QOS) \
            if p["publish_clock"] else None
        # With thrusters the command is their forces (sensor_msgs/JointState), else a wrench;
        # either way the plant advances on the one stamped t_n and publishes the wrench it
        # applied over the sample before the next sample's messages.
        self.thrusters = self.plant.params.thrusters
        if self.thrusters is None:
            self.wrench_sub = subscription(self, WrenchStamped, p["wrench_topic"],
                                           self._on_wrench, STATE_QOS)
        else:
            self.wrench_sub = subscription(self, JointState, p["thruster_command_topic"],
                                           self._on_thruster_command, STATE_QOS)
        self.wrench_writers = WriterWatch(
            self, self.wrench_sub, "wrench",
            lambda: self.get_parameter("succession_silence_s").value)
        self.applied_pub = publisher(self, WrenchStamped, p["applied_wrench_topic"], STREAM_QOS)

        self.started = False
        self.finished = False
        self.state_lost = ""            # why the run ended early ("" while integrable)
        self.tau_held = np.zeros(6 if self.thrusters is None else self.thrusters.count)
        # realtime: the latest wrench stamped t_n and the one stamped t_(n+1), by sample (a
        # controller in failsafe sends a stop stamped t_(n+1) that must not displace t_n's)
        self.tau_by_sample = {}
        self.counters = dict(wrenches_received=0, wrenches_ignored=0, wrench_timeouts=0,
                             late_wrenches=0, republished=0, invalid_wrenches=0,
                             clamped_wrenches=0, **dict.fromkeys(LATE_CAUSES, 0))
        self._late_unexplained = set()  # realtime: late samples whose wrench has not come
        self.events_applied = []
        self.wrench_latency = LatencyHistogram()
        self._odometry_sent_ns = {}     # n -> when odometry n was first handed to DDS
        self._sample_msgs = None        # (clock, truth, odom) of the current sample, serialized
        self._held_back = None          # realtime: (clock, truth) of sample n until wrench n
        self._sample_wall_s = 0.0
        self._last_publish_wall_s = 0.0
        self._last_diag_wall_s = 0.0
        self.recent = RecentCounts()    # the level follows the last RECENT_WINDOW_S
        self._last_wait_log_s = self._wall_s()
        period = self.h_s if self.mode == "realtime" else min(0.05, p["republish_period_s"])
        self.timer = self.create_timer(period, self._on_timer)
        self.get_logger().info(
            f"plant_sim: mode {self.mode}, h = {self.h_s} s, {self.steps} samples, noise "
            f"{'on' if self.noise.enabled else 'off'} (seed {scenario.seed}), mass events "
            f"{[e.name for e in self.plant.params.mass_events]}, attitude "
            f"{self.plant.attitude}, current mean {list(scenario.current.mean_mps)} m/s sigma "
            f"{list(scenario.current.sigma_mps)} m/s")

    # --- parameters -----------------------------------------------------------------------
    def _declare_parameters(self) -> dict:
        """The parameters of PLANT_SIM (rov_adaptive_control.parameters.plant), validated."""
        p = declare_parameters(self, PLANT_SIM)
        p["start_publishers"] = [t for t in p["start_publishers"] if t]
        return p

    # --- helpers --------------------------------------------------------------------------
    def _wall_s(self) -> float:
        # CLOCK_MONOTONIC, as the controller's: wall intervals only, and no rclpy Time object
        # per call (about four calls per sample)
        return time.monotonic()

    def _peers_ready(self) -> tuple:
        missing = []
        need_odometry = self.get_parameter("min_odometry_subscribers").value
        if self.odom_pub.get_subscription_count() < need_odometry:
            missing.append(f"{need_odometry} odometry subscriber(s) (controller)")
        if self.wrench_sub.get_publisher_count() < 1:
            missing.append("wrench publisher (controller)" if self.thrusters is None else
                           "thruster command publisher (controller or thruster_allocator)")
        if self.clock_pub is not None and self.clock_pub.get_subscription_count() < 1:
            missing.append("/clock subscriber (reference)")
        for topic in self.get_parameter("start_publishers").value:
            if topic and self.count_publishers(topic) < 1:
                missing.append(f"publisher of {topic}")
        need = self.get_parameter("min_ground_truth_subscribers").value
        if self.truth_pub.get_subscription_count() < need:
            missing.append(f"{need} ground-truth subscriber(s)")
        return not missing, missing

    def _make_sample(self) -> None:
        """Measure sample n once (noise drawn here) and keep its messages for re-publishing."""
        n = self.plant.n
        stamp = rc.sample_stamp(n, self.h_s)
        eta_m, nu_m = self.plant.measure()
        # serialized here, once (conversions: the messages are never built)
        truth = rc.odometry_to_bytes(stamp, self.plant.eta, self.plant.nu)
        odom = rc.odometry_to_bytes(stamp, eta_m, nu_m, self.sigma_eta, self.sigma_nu)
        self._sample_msgs = (rc.clock_to_bytes(stamp), truth, odom)
        self._sample_wall_s = self._wall_s()

    def _publish_bookkeeping(self, clock: bytes, truth: bytes) -> None:
        """/clock and the ground truth of a sample; in real time the diagnostics when due
        as well, so that they too stay out of the control exchange."""
        if self.clock_pub is not None:
            self.clock_pub.publish(clock)
        self.truth_pub.publish(truth)
        if self.mode == "realtime" and self._wall_s() - self._last_diag_wall_s >= 1.0:
            self._publish_diagnostics()

    def _release_held_back(self) -> None:
        if self._held_back is not None:
            clock, truth = self._held_back
            self._held_back = None
            self._publish_bookkeeping(clock, truth)

    def _publish_sample(self) -> None:
        clock, truth, odom = self._sample_msgs
        # Before the first wrench the controller may still wait for /clock: no holding back.
        if self.mode == "realtime" and self.counters["wrenches_received"] > 0:
            self._held_back = (clock, truth)
        else:
            self._publish_bookkeeping(clock, truth)
        # The first publication of sample n starts its wrench's latency (a re-publication
        # in lock-step does not restart it). Samples whose wrench never came are dropped
        # here, so that a missing controller cannot grow the table.
        n = self.plant.n
        self._odometry_sent_ns.setdefault(n, time.time_ns())
        for old in [k for k in self._odometry_sent_ns if k < n - LATENCY_WINDOW_SAMPLES]:
            del self._odometry_sent_ns[old]
        self._count_missing(n - LATENCY_WINDOW_SAMPLES)
        self.odom_pub.publish(odom)
        self._last_publish_wall_s = self._wall_s()

    def _advance(self, tau) -> None:
        """plant.step over [t_n, t_(n+1)] with tau held, clamped to wrench_limit; then the
        next sample or the end. A state the plant cannot integrate ends the run (_lost)."""
        n = self.plant.n
        if self.thrusters is not None:
            self.tau_held, clamped, step = np.asarray(tau, dtype=float), False, \
                self.plant.step_forces
        else:
            self.tau_held, clamped = self.wrench_limit.clamp(tau)
            step = self.plant.step
        if clamped:
            self.counters["clamped_wrenches"] += 1
            self.get_logger().warn(f"wrench {np.asarray(tau).tolist()} clamped to wrench_limit "
                                   f"(clamped: {self.counters['clamped_wrenches']})",
                                   throttle_duration_sec=5.0)
        try:
            events = step(self.tau_held)
        except StateLost as exc:
            self._lost(exc)
        self.applied_pub.publish(rc.wrench_to_bytes(rc.sample_stamp(n, self.h_s),
                                                    self.plant.applied_wrench))
        for name in events:
            self.events_applied.append((name, self.plant.t_s))
            self.get_logger().info(f"mass event {name!r} took effect before t = "
                                   f"{self.plant.t_s:.3f} s")
        if self.plant.n >= self.steps:
            self.finished = True
            self._sample_msgs = None
            self._count_missing(self.plant.n)
            self.get_logger().info(f"finished: {self.plant.n} samples, t = {self.plant.t_s:g} s")
            self._publish_diagnostics(final=True)
            return
        self._make_sample()
        self._publish_sample()

    def _lost(self, exc: StateLost) -> None:
        """End the run: the state cannot be integrated (the plant stays at sample n). Logs
        the reason, publishes an ERROR diagnostic and raises RunEnded: the process exits
        with EXIT_STATE_LOST."""
        self.state_lost = str(exc)
        self.get_logger().fatal(f"{exc}; ending the run (exit code {EXIT_STATE_LOST})")
        self._publish_diagnostics(final=True)
        raise RunEnded(EXIT_STATE_LOST, self.state_lost)

    # --- callbacks ------------------------------------------------------------------------
    def _on_wrench(self, msg: WrenchStamped, info) -> None:
        self._take("wrench", lambda: rc.sample_wrench(msg, self.h_s), info)

    def _on_thruster_command(self, msg: JointState, info) -> None:
        """Thruster forces stamped t_n (with thrusters): as a wrench is taken otherwise."""
        self._take("thruster command", lambda: (
            rc.sample_index(msg.header.stamp, self.h_s),
            rc.joint_state_to_forces(msg, self.thrusters.names)), info)

    def _take(self, what: str, convert, info) -> None:
        """The command convert() gives as (n, command), or its refusal (counted, logged)."""
        try:
            n, command = convert()
        except ValueError as exc:
            self.counters["invalid_wrenches"] += 1
            self.get_logger().warn(f"{what} refused: {exc}", throttle_duration_sec=5.0)
            return
        self._on_command(command, n, info)

    def _on_command(self, tau, n: int, info) -> None:
        """A command (a wrench, or with thrusters their forces) stamped t_n."""
        self.counters["wrenches_received"] += 1
        self._measure_latency(n, info)
        single = self.wrench_writers.admit(info)
        if self.mode == "realtime":
            if not self.plant.n <= n <= self.plant.n + 1:
                self.counters["wrenches_ignored"] += 1
                return
            if single:
                self.tau_by_sample[n] = tau
            if n == self.plant.n:
                self._release_held_back()
            return
        if not self.started or self.finished or self._sample_msgs is None \
                or n != self.plant.n:
            self.counters["wrenches_ignored"] += 1   # a repeat or stale answer
            return
        # Two writers: whose wrench this is cannot be told, so none is applied.
        self._advance(tau if single else self._without_wrench())

    def _measure_latency(self, n: int, info) -> None:
        """Odometry n handed to DDS -> the first wrench stamped t_n taken in by this node's
        reader (its DDS reception time stamp, the same system clock), late ones included;
        a late sample's cause once its wrench is in."""
        sent_ns = self._odometry_sent_ns.pop(n, None)
        if sent_ns is None:
            return
        received_ns = info["received_timestamp"]
        self.wrench_latency.add((received_ns - sent_ns) * 1e-9, (n, sent_ns))
        if n in self._late_unexplained:
            self._late_unexplained.discard(n)
            source_ns = info["source_timestamp"]
            if source_ns - sent_ns > 0.5e9 * self.h_s:
                self.counters["late_controller"] += 1
            elif received_ns - source_ns > TRANSPORT_LATE_NS:
                self.counters["late_transport"] += 1
            else:
                self.counters["late_plant"] += 1

    def _count_missing(self, before: int) -> None:
        """Late samples older than `before` whose wrench never came: missing."""
        gone = [k for k in self._late_unexplained if k < before]
        self._late_unexplained.difference_update(gone)
        self.counters["late_missing"] += len(gone)

    def _on_timer(self) -> None:
        now = self._wall_s()
        if self.finished:
            if now - self._last_diag_wall_s >= 1.0:
                self._publish_diagnostics(final=True)   # repeated for late readers
            return
        if not self.started:
            ready, missing = self._peers_ready()
            if not ready:
                if now - self._last_wait_log_s > 5.0:
                    self._last_wait_log_s = now
                    self.get_logger().info("waiting for " + ", ".join(missing))
                return
            self.started = True
            self.get_logger().info("peers matched: publishing sample 0")
            self._make_sample()
            self._publish_sample()
            return
        if self.mode == "realtime":
            self._realtime_tick()
        else:
            self._lockstep_watchdog(now)
            if now - self._last_diag_wall_s >= 1.0:
                self._publish_diagnostics()

    def _without_wrench(self) -> np.ndarray:
        """The wrench over a sample whose own wrench is missing (stale_wrench_policy)."""
        return self.tau_held if self.hold_stale else np.zeros_like(self.tau_held)

    def _realtime_tick(self) -> None:
        self._release_held_back()       # sample n's wrench did not come
        tau = self.tau_by_sample.pop(self.plant.n, None)
        if self.wrench_writers.rule.refusing:
            self.tau_by_sample.clear()  # kept before the second writer was seen
            tau = None
        if tau is None:
            self.counters["late_wrenches"] += 1
            self._late_unexplained.add(self.plant.n)
            tau = self._without_wrench()
        self._advance(tau)

    def _lockstep_watchdog(self, now: float) -> None:
        if now - self._sample_wall_s >= self.get_parameter("wrench_timeout_s").value:
            self.counters["wrench_timeouts"] += 1
            self.get_logger().warn(
                f"no wrench stamped t = {self.plant.t_s:.3f} s within "
                f"{self.get_parameter('wrench_timeout_s').value} s: advancing with "
                f"{'the previous' if self.hold_stale else 'a zero'} wrench "
                f"(timeouts: {self.counters['wrench_timeouts']})")
            self._advance(self._without_wrench())
        elif now - self._last_publish_wall_s >= self.get_parameter("republish_period_s").value:
            self.counters["republished"] += 1
            self._publish_sample()

    def diagnostic_status(self, final: bool = False) -> DiagnosticStatus:
        """plant_sim's status: WARN while a counter of WARN_COUNTERS grew within the last
        RECENT_WINDOW_S (rov_adaptive_control.health) or a wrench publisher is never heard,
        ERROR on a second wrench writer or a lost state; the counters are lifetime totals."""
        now = self._wall_s()
        bad = [f"{self.counters[key]} {key}" for key in WARN_COUNTERS
               if self.recent.recent(key, self.counters[key], now)]
        message = "finished" if self.finished else ("running" if self.started else "waiting")
        if bad:
            message += f"; {', '.join(bad)}, the last within {RECENT_WINDOW_S:g} s"
        unheard = unheard_note(self, "wrench", self.wrench_sub)
        if unheard:
            message += "; " + unheard
        level = DiagnosticStatus.WARN if bad or unheard else DiagnosticStatus.OK
        self.wrench_writers.poll()
        writers = self.wrench_writers.rule
        if writers.conflict and not writers.refusing:
            level, message = max(level, DiagnosticStatus.WARN), writers.note() + "; " + message
        elif writers.conflict:
            level, message = DiagnosticStatus.ERROR, writers.note() + \
                f": applying the {'previous' if self.hold_stale else 'zero'} wrench"
        if self.state_lost:
            level, message = DiagnosticStatus.ERROR, self.state_lost
        items = [("mode", self.mode), ("sample", self.plant.n), ("t_s", rc.fmt(self.plant.t_s)),
                 ("steps", self.steps), ("started", self.started),
                 ("finished", self.finished), ("final", final),
                 ("noise", self.noise.enabled),
                 ("mass_events_applied", ",".join(f"{n}@{t:.3f}" for n, t in self.events_applied))]
        items += list(self.counters.items())
        items += [("wrench_writers", len(writers.writers))] + list(writers.counters.items())
        latency = self.wrench_latency
        items += [("wrench_latency_samples", latency.count)]
        items += [(f"wrench_latency_{name}_ms", rc.fmt(latency.quantile(q) * 1e3))
                  for name, q in (("p50", 0.5), ("p99", 0.99), ("max", 1.0))]
        items += [("wrench_latency_worst", worst_text(latency.worst()))]
        return rc.status("plant_sim", level, message, items)

    def _publish_diagnostics(self, final: bool = False) -> None:
        self._last_diag_wall_s = self._wall_s()
        msg = DiagnosticArray()
        msg.header.stamp = rc.sample_stamp(self.plant.n, self.h_s)
        msg.status = [self.diagnostic_status(final)]
        self.diag_pub.publish(msg)


def main(args=None):
    run_node(PlantNode, args, kernels=True)


if __name__ == "__main__":
    main()
