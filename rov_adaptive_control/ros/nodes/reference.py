"""ROS 2 node `reference_path`: serves eta_r, eta_r_dot and v_r of a core reference path.

Topics (frames world_ned / base_link_frd):
  /rov/reference         nav_msgs/Odometry at t_n: pose = eta_r, twist = v_r (body frame).
  /rov/reference/window  trajectory_msgs/MultiDOFJointTrajectory, header stamp t_n, points
                         t_n, t_(n+1), ..., t_(n+window_samples-1): transforms = eta_r,
                         velocities = eta_r_dot in the EARTH frame (Euler-angle rates for the
                         angular part), exactly what the law needs at t_n and t_(n+1).
                         Reliable, volatile (STATE_QOS): a late joiner gets the next one.
  /rov/reference/path    nav_msgs/Path of one lap (polyline), transient-local, once.
  ~/hold (std_srvs/Trigger) and ~/path (nav_msgs/Path in world_ned, subscribed): switch
                         the reference at the first sample no window has carried yet (no
                         sample already sent changes): ~/hold stops from the reference's
                         pose and rate there at a constant deceleration within
                         accel_max_mps2, then holds that pose (eta_r_dot = 0); a path
                         stops the same way, then goes along its poses from the held one,
                         straight segments rest to rest within speed_max_mps and
                         accel_max_mps2 (sim/reference/waypoints.py). /rov/reference/path is
                         re-published with what is ahead.
  /diagnostics           status `reference_path` once a second (steady clock): the path,
                         the last sample, published / skipped / refused counts; WARN while
                         waiting for /clock or after a skipped or refused /clock within the
                         last RECENT_WINDOW_S (rov_adaptive_control.health); ERROR while
                         /clock has more than one writer (single_writer.py: every /clock is
                         refused then), naming them.

Timing: with use_sim_time = true it follows /clock: every Clock message t_n (on the sample grid)
publishes the reference and the window for n. Otherwise a wall timer at 1/h publishes sample
n = 0, 1, 2, ... stamped n h (mission time since the node started).
A /clock sample lost on the way (this node more than the /clock depth behind, in real-time
mode) still gets its /rov/reference, published when the next /clock arrives.
Ordering: the window published at t_(n-1) already covers t_n and t_(n+1) (window_samples
>= 3; in real time the plant publishes /clock t_n only after wrench n), and the controller
in any case waits until it holds the reference for both t_n and t_(n+1) before it answers
odometry n, so the result never depends on which message arrives first.
"""
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry, Path
from rclpy.clock import Clock as RclClock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from rov_adaptive_control.health import RECENT_WINDOW_S, RecentCounts
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.endpoints import publisher, subscription
from rov_adaptive_control.ros.sim_time import clock_setter
from rov_adaptive_control.ros.start_gate import StartGate
from rov_adaptive_control.ros.writer_watch import WriterWatch
from rov_adaptive_control.parameters.reference import REFERENCE_PATH
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.sim.reference.hold import Spliced, StopAndHold
from rov_adaptive_control.sim.reference.waypoints import WaypointParams, WaypointPath
from rov_adaptive_control.ros.parameters import (CLOCK_QOS, DIAGNOSTICS_TOPIC, LATCHED_QOS,
                                                 RUN_READER_QOS, STATE_QOS,
                                                 declare_parameters, run_node)


# At most this many lost /clock samples get their /rov/reference late (a recorder's depth).
MAX_CATCH_UP = RUN_READER_QOS.depth
DIAGNOSTICS_PERIOD_S = 1.0


class ReferenceNode(Node):
    """kwargs go to rclpy.node.Node (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__("reference_path", **kwargs)
        p = declare_parameters(self, REFERENCE_PATH)
        self.h_s = p["h_s"]
        self.window_samples = p["window_samples"]
        self.path = make_path(p["path"], p["path_scale"], p["path_speed_mps"],
                              p["waypoints_file"])
        self._cache = {}
        self._point_cache = {}          # n -> (Transform, Twist) shared by overlapping windows
        self.published = 0
        self.skipped = 0                # /clock samples missed, their references caught up
        self.clock_refused = 0          # /clock messages off the sample grid
        self.last_n = None
        self.path_name = p["path"]
        self.source = p["path"]         # what the reference follows now
        self.switches = 0
        self.paths_refused = 0
        self.path_ds_m = p["path_ds_m"]
        self.recent = RecentCounts()    # the level follows the last RECENT_WINDOW_S

        self.ref_pub = publisher(self, Odometry, p["reference_topic"], STATE_QOS)
        self.window_pub = publisher(self, MultiDOFJointTrajectory, p["window_topic"], STATE_QOS)
        self.path_pub = publisher(self, Path, p["path_topic"], LATCHED_QOS)
        self.path_pub.publish(rc.polyline_to_path(rc.seconds_to_stamp(0.0),
                                                  self.path.polyline(p["path_ds_m"])))
        self.follows_clock = bool(self.get_parameter("use_sim_time").value)
        # The first samples wait until the reference's and the window's writers have
        # matched the readers that must see every sample (ros/start_gate.py): /clock
        # messages (or timer ticks) held, then taken in order.
        self.start_gate = StartGate(self, ((self.ref_pub, p["min_reference_subscribers"]),
                                           (self.window_pub, p["min_window_subscribers"])),
                                    self._on_clock if self.follows_clock
                                    else self.publish_sample)
        self.clock_watch = None
        if self.follows_clock:
            self.clock_sub = subscription(self, Clock, "/clock", self._on_clock_message,
                                          CLOCK_QOS)
            # One writer of /clock (single_writer.py): a second one (any local process) is
            # refused whole, ERROR in /diagnostics naming every writer.
            self.clock_watch = WriterWatch(self, self.clock_sub, "clock")
            # the ROS clock from this reader's admitted messages, not from a second reader
            self._set_ros_clock = clock_setter(self)
            self.timer = None
        else:
            self._tick = 0
            self.timer = self.create_timer(self.h_s, self._on_timer)
        self.diag_pub = publisher(self, DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.hold_srv = self.create_service(Trigger, "~/hold", self._on_hold)
        self.path_sub = subscription(self, Path, "~/path", self._on_path, 10)
        self.diag_timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics,
                                            clock=RclClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"reference_path: {p['path']}, h = {self.h_s} s, window "
                               f"{self.window_samples}, "
                               f"{'following /clock' if self.follows_clock else 'wall timer'}")

    def sample(self, n: int):
        """The core path at t_n = n h (cached; the same float time as simulate())."""
        s = self._cache.get(n)
        if s is None:
            s = self._cache[n] = self.path.sample(n * self.h_s)
        return s

    def publish_sample(self, n: int) -> None:
        stamp = rc.sample_stamp(n, self.h_s)
        samples = [self.sample(n + k) for k in range(self.window_samples)]
        for cache in (self._cache, self._point_cache):
            for old in [k for k in cache if k < n]:
                del cache[old]
        self.window_pub.publish(rc.window_to_bytes(stamp, samples, self.h_s, n,
                                                   self._point_cache))
        self.ref_pub.publish(rc.odometry_to_bytes(stamp, samples[0].eta_r, samples[0].v_r))
        self.published += 1
        self.last_n = n

    def _on_clock_message(self, msg: Clock, info) -> None:
        if self.clock_watch.admit(info):
            if self._set_ros_clock is not None:
                self._set_ros_clock(msg)
            self._on_clock(msg)
        else:
            self.get_logger().warn(f"/clock refused: {self.clock_watch.rule.note()}",
                                   throttle_duration_sec=5.0)

    def _on_clock(self, msg: Clock) -> None:
        if not self.start_gate.passes(msg):
            return
        try:
            n = rc.sample_index(msg.clock, self.h_s)
        except ValueError as exc:
            self.clock_refused += 1
            self.get_logger().warn(f"/clock ignored: {exc}", throttle_duration_sec=5.0)
            return
        if self.last_n is not None and self.last_n < n - 1:
            # /clock samples lost (a reader this far behind in real time): every sample
            # still gets its /rov/reference, so that recorders see no hole; the windows of
            # the past samples would be of no use to the controller any more.
            self.skipped += n - 1 - self.last_n
            self.get_logger().warn(f"/clock skipped from {self.last_n} to {n}: "
                                   f"{self.skipped} samples caught up so far",
                                   throttle_duration_sec=5.0)
            for missed in range(max(self.last_n + 1, n - MAX_CATCH_UP), n):
                self.ref_pub.publish(rc.reference_to_odometry(rc.sample_stamp(missed, self.h_s),
                                                              self.sample(missed)))
        self.publish_sample(n)

    def _wall_s(self) -> float:
        return time.monotonic()         # the steady clock of the diagnostics timer

    # --- switching the path: ~/hold, ~/path ----------------------------------------------
    def switch_sample(self) -> int:
        """The first sample no window has carried yet: a switch starts there, so that no
        reference already sent changes."""
        return 0 if self.last_n is None else self.last_n + self.window_samples

    def _stop(self, n: int) -> StopAndHold:
        """The stop from the current path's reference at sample n, within accel_max_mps2
        (and the waypoint path's angular limit)."""
        s = self.sample(n)
        return StopAndHold(s.eta_r, s.eta_r_dot, self.get_parameter("accel_max_mps2").value,
                           WaypointParams.angular_accel_max_radps2)

    def _switch(self, n: int, then, source: str) -> None:
        self.path = Spliced(self.path, then, n * self.h_s)
        self.source = source
        self.switches += 1
        self.path_pub.publish(rc.polyline_to_path(rc.sample_stamp(n, self.h_s),
                                                  self.path.polyline(self.path_ds_m)))

    def hold(self) -> tuple:
        """(ok, message): stop and hold the pose from switch_sample() on."""
        n = self.switch_sample()
        stop = self._stop(n)
        self._switch(n, stop, "hold")
        x, y, z = (float(v) for v in stop.held[:3])
        message = (f"holding from sample {n} (t = {n * self.h_s:.3f} s): stopping within "
                   f"{stop.stop_s:.2f} s at x {x:.3f}, y {y:.3f}, z {z:.3f} m")
        self.get_logger().warn(message)
        return True, message

    def follow(self, poses) -> str:
        """Stop (as hold) from switch_sample() on, then go along the waypoints `poses`
        (N, 6) from the held pose, rest to rest within speed_max_mps and accel_max_mps2; the
        message."""
        n = self.switch_sample()
        stop = self._stop(n)
        route = WaypointPath(WaypointParams(
            waypoints=tuple(map(tuple, [stop.held, *poses])),
            speed_max_mps=self.get_parameter("speed_max_mps").value,
            accel_max_mps2=self.get_parameter("accel_max_mps2").value))
        self._switch(n, Spliced(stop, route, stop.stop_s), f"path of {len(poses)} poses")
        message = (f"following a path of {len(poses)} poses from sample {n}: "
                   f"{stop.stop_s + route.duration_s:.1f} s to its end")
        self.get_logger().info(message)
        return message

    def _on_hold(self, _request, response):
        response.success, response.message = self.hold()
        return response

    def _on_path(self, msg: Path) -> None:
        try:
            self.follow(rc.path_to_poses(msg))
        except ValueError as exc:       # InputError, a waypoint the path refuses
            self.paths_refused += 1
            self.get_logger().warn(f"path on ~/path refused: {exc}", throttle_duration_sec=5.0)

    def diagnostic_status(self) -> DiagnosticStatus:
        """reference_path's status: WARN while waiting for the first /clock (use_sim_time),
        or while /clock samples were skipped or refused within the last RECENT_WINDOW_S
        (rov_adaptive_control.health); the counters are lifetime totals."""
        now = self._wall_s()
        notes = []
        if self.follows_clock and self.last_n is None:
            notes.append("use_sim_time and no /clock yet: waiting for /clock")
        for key, count in (("clock samples skipped", self.skipped),
                           ("clock messages refused", self.clock_refused),
                           ("paths refused", self.paths_refused)):
            if self.recent.recent(key, count, now):
                notes.append(f"{count} {key}, the last within {RECENT_WINDOW_S:g} s")
        level = DiagnosticStatus.WARN if notes else DiagnosticStatus.OK
        writers = []
        if self.clock_watch is not None:
            self.clock_watch.poll()
            rule = self.clock_watch.rule
            if rule.conflict:
                level = DiagnosticStatus.ERROR
                notes.insert(0, rule.note() + ": refused, no reference follows it")
            writers = [(f"clock_{key}", value) for key, value in rule.counters.items()]
        items = [("path", self.path_name), ("source", self.source),
                 ("switches", self.switches), ("paths_refused", self.paths_refused),
                 ("h_s", rc.fmt(self.h_s)),
                 ("following_clock", self.follows_clock),
                 ("last_sample", -1 if self.last_n is None else self.last_n),
                 ("published", self.published), ("skipped", self.skipped),
                 ("clock_refused", self.clock_refused)] + writers
        return rc.status("reference_path", level, "; ".join(notes) or "ok", items)

    def _publish_diagnostics(self) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [self.diagnostic_status()]
        self.diag_pub.publish(msg)

    def _on_timer(self) -> None:
        n, self._tick = self._tick, self._tick + 1
        if self.start_gate.passes(n):
            self.publish_sample(n)


def main(args=None):
    run_node(ReferenceNode, args, kernels=True)


if __name__ == "__main__":
    main()
