"""`rov-mission`: the Python stand-in for a launch file.

Starts plant_sim, reference_path and adaptive_controller as separate processes (each in its own
process group) with the config files and the command-line overrides, runs a monitor node that
records the ground truth, the reference (/rov/reference), the wrench and the controller state, prints progress,
and at the end writes DIR/metrics.json (the keys of simulate(...).metrics, computed with
rov_adaptive_control.sim.metrics) and DIR/wrench.csv (n, t_s, tau X..N as published). DIR/pids.json names the
processes, DIR/<node>.log holds each node's output.

Exit codes: 0 finished; 2 bad arguments; 3 a node died (named on stderr); 4 a deadline passed;
130 interrupted (SIGINT/SIGTERM). Every child is stopped: SIGINT to its process group, SIGTERM
after a deadline, SIGKILL after another.
"""
import argparse
import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

NODES = (
    ("plant_sim", "rov_adaptive_control.ros.nodes.plant", "plant_sim.yaml"),
    ("reference_path", "rov_adaptive_control.ros.nodes.reference", "reference_path.yaml"),
    ("adaptive_controller", "rov_adaptive_control.ros.nodes.controller", "adaptive_controller.yaml"),
)
EXIT_OK, EXIT_USAGE, EXIT_NODE_DIED, EXIT_DEADLINE, EXIT_INTERRUPTED = 0, 2, 3, 4, 130


def find_config_dir() -> Path:
    """config/ of the source tree (editable install) or share/rov_adaptive_control/config."""
    here = Path(__file__).resolve().parent
    candidates = [here.parents[1] / "config",
                  Path(sys.prefix) / "share" / "rov_adaptive_control" / "config"]
    # colcon install: <install>/lib/python3.x/site-packages/rov_adaptive_control
    for parent in here.parents:
        candidates.append(parent / "share" / "rov_adaptive_control" / "config")
    for c in candidates:
        if (c / "plant_sim.yaml").is_file():
            return c
    raise FileNotFoundError("no config directory with plant_sim.yaml found")


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="rov-mission", description=__doc__.split("\n\n")[0])
    ap.add_argument("--design", choices=("DAC", "DAAC"), default="DAC")
    ap.add_argument("--path", default="paper_mission",
                    help="reference path: paper_mission | helix | lawnmower")
    ap.add_argument("--h", type=float, default=0.05, help="sampling period, s")
    ap.add_argument("--duration", type=float, default=300.0, help="mission time, s")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--noise", choices=("on", "off"), default="off")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--mass-events", choices=("on", "off"), default="on")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID (default: a free one from domain_coordinator)")
    ap.add_argument("--discovery-range", default="LOCALHOST",
                    help="ROS_AUTOMATIC_DISCOVERY_RANGE for every process (default LOCALHOST)")
    ap.add_argument("--out", default="out/mission", help="output directory")
    ap.add_argument("--config-dir", default=None, help="directory of the three yaml files")
    ap.add_argument("--param", action="append", default=[], metavar="NODE:NAME:=VALUE",
                    help="extra parameter override, e.g. adaptive_controller:gamma:=[0.5]")
    ap.add_argument("--timeout", type=float, default=None,
                    help="wall-clock deadline, s (default: none)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    ap.add_argument("--fault-relay", type=int, default=None, metavar="SEED",
                    help="put fault_relay (config/fault_relay.yaml, this seed) on the odometry "
                    "path; in lockstep the plant then re-publishes a lost sample every 50 ms")
    ap.add_argument("--record", metavar="FILE.mcap", default=None,
                    help="record every /rov topic, /clock and /diagnostics (rosbag2 MCAP)")
    ap.add_argument("--foxglove", metavar="PORT", type=int, nargs="?", const=8765, default=None,
                    help="serve the topics live on ws://127.0.0.1:PORT (default 8765)")
    args = ap.parse_args(argv)
    if not (math.isfinite(args.h) and args.h > 0) or not (math.isfinite(args.duration)
                                                           and args.duration > 0):
        ap.error("--h and --duration must be finite and > 0")
    if args.record is not None and not args.record.endswith(".mcap"):
        ap.error(f"--record {args.record!r}: the file name must end in .mcap")
    for p in args.param:
        node, _, rest = p.partition(":")
        if node not in [n for n, *_ in NODES] or ":=" not in rest:
            ap.error(f"--param {p!r}: expected NODE:NAME:=VALUE with NODE one of "
                     f"{[n for n, *_ in NODES]}")
    return args


def node_commands(args, config_dir: Path) -> dict:
    """{node name: argv} of the three processes."""
    common = [f"h_s:={args.h!r}"]
    overrides = {
        "plant_sim": common + [f"mode:={args.mode}", f"duration_s:={float(args.duration)!r}",
                               f"noise:={'true' if args.noise == 'on' else 'false'}",
                               f"seed:={args.seed}", f"path:={args.path}",
                               f"mass_events:={'true' if args.mass_events == 'on' else 'false'}",
                               # the monitor, and the recorder: sample 0 waits for both
                               "min_ground_truth_subscribers:="
                               f"{1 + (args.record is not None)}",
                               # the controller, and the recorder
                               f"min_odometry_subscribers:={1 + (args.record is not None)}"],
        "reference_path": common + [f"path:={args.path}"],
        "adaptive_controller": common + [f"design:={args.design}"],
    }
    if args.fault_relay is not None:
        overrides["plant_sim"] += ["odometry_topic:=/rov/plant/odometry",
                                   "republish_period_s:=0.05"]
    for p in args.param:
        node, _, rest = p.partition(":")
        overrides[node].append(rest)
    out = {}
    for name, module, yaml in NODES:
        argv = [sys.executable, "-m", module, "--ros-args", "--params-file",
                str(config_dir / yaml)]
        for o in overrides[name]:
            argv += ["-p", o]
        out[name] = argv
    if args.fault_relay is not None:
        out["fault_relay"] = [sys.executable, "-m", "rov_adaptive_control.ros.nodes.fault_relay",
                              "--ros-args", "--params-file", str(config_dir / "fault_relay.yaml"),
                              "-p", f"seed:={args.fault_relay}"]
    return out


class Children:
    """The node processes, each in its own session / process group."""

    def __init__(self):
        self.procs = {}
        self.logs = []

    def start(self, name: str, argv: list, env: dict, log_path: Path) -> None:
        log = open(log_path, "wb")
        self.logs.append(log)
        self.procs[name] = subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, start_new_session=True)

    def dead(self) -> list:
        return [(n, p.returncode) for n, p in self.procs.items() if p.poll() is not None]

    def stop(self, deadline_s: float = 10.0) -> None:
        """SIGINT each group, SIGTERM after deadline_s, SIGKILL after as long again."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            alive = [p for p in self.procs.values() if p.poll() is None]
            for p in alive:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(p.pid, sig)
            end = time.monotonic() + deadline_s
            while time.monotonic() < end and any(p.poll() is None for p in alive):
                time.sleep(0.05)
            if all(p.poll() is not None for p in self.procs.values()):
                break
        for p in self.procs.values():
            # the group may hold grandchildren; make sure none survive
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(p.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=deadline_s)
        for log in self.logs:
            log.close()


def run(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    config_dir = Path(args.config_dir) if args.config_dir else find_config_dir()
    with contextlib.ExitStack() as stack:
        domain = args.domain_id
        if domain is None:
            import domain_coordinator
            domain = stack.enter_context(domain_coordinator.domain_id())
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = args.discovery_range
        return _run_in_domain(args, out, config_dir, int(domain))


def _run_in_domain(args, out: Path, config_dir: Path, domain: int) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from rov_adaptive_control.ros.executor import LeanExecutor
    from rov_adaptive_control.ros.parameters import freeze_startup_objects

    stop = {"signal": None}

    def on_signal(signum, _frame):
        stop["signal"] = signum

    old_handlers = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    children = Children()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain,
               signal_handler_options=SignalHandlerOptions.NO)
    monitor = MissionMonitor(args, context=context)
    freeze_startup_objects()
    executor = LeanExecutor(context=context)
    executor.add_node(monitor)
    from rov_adaptive_control.ros.nodes.recorder import MissionTaps
    say = (lambda *_: None) if args.quiet else (lambda s: print(s, flush=True))
    taps = MissionTaps(args.record, args.foxglove, context, executor, say)
    code = EXIT_OK
    try:
        env = dict(os.environ)
        for name, argv in node_commands(args, config_dir).items():
            children.start(name, argv, env, out / f"{name}.log")
        (out / "pids.json").write_text(json.dumps(
            {"rov-mission": os.getpid(), **{n: p.pid for n, p in children.procs.items()}}))
        say(f"rov-mission: {args.design}, {args.path}, h = {args.h} s, {args.duration} s, "
            f"{args.mode}, noise {args.noise}, seed {args.seed}, ROS_DOMAIN_ID={domain}, "
            f"logs in {out}")
        wall_end = None if args.timeout is None else time.monotonic() + args.timeout
        last_print = 0.0
        while True:
            executor.spin_once(timeout_sec=0.05)
            if stop["signal"] is not None:
                print(f"rov-mission: interrupted ({signal.Signals(stop['signal']).name}), "
                      "stopping the nodes", file=sys.stderr)
                code = EXIT_INTERRUPTED
                break
            dead = children.dead()
            if dead:
                name, rc_ = dead[0]
                print(f"rov-mission: node {name} died (exit code {rc_}); stopping the others. "
                      f"See {out / (name + '.log')}", file=sys.stderr)
                code = EXIT_NODE_DIED
                break
            if monitor.complete():
                break
            if wall_end is not None and time.monotonic() > wall_end:
                print(f"rov-mission: deadline of {args.timeout} s passed at t = "
                      f"{monitor.sim_time_s():.2f} s; {monitor.held_line()}", file=sys.stderr)
                code = EXIT_DEADLINE
                break
            if time.monotonic() - last_print > 2.0:
                last_print = time.monotonic()
                say(monitor.progress_line())
    finally:
        taps.close(drain=code == EXIT_OK)   # while the nodes run: their last messages get in
        children.stop()
        executor.shutdown(timeout_sec=5.0)
        monitor.destroy_node()
        rclpy.try_shutdown(context=context)
        for s, h in old_handlers.items():
            signal.signal(s, h)
    if code == EXIT_OK:
        metrics = monitor.metrics()
        (out / "metrics.json").write_text(json.dumps(_nan_to_none(metrics), indent=2,
                                                     default=_json_default, allow_nan=False))
        monitor.write_wrench_csv(out / "wrench.csv")
        say(monitor.progress_line())
        say(f"rov-mission: wrote {out / 'metrics.json'}: rms_pos_m = {metrics['rms_pos_m']:.4g} m, "
            f"bounded = {metrics['bounded']}")
    return code


def _make_monitor_class():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.node import Node

    from rov_adaptive_control.ros import conversions as rc
    from rov_adaptive_control.ros.endpoints import subscription
    from rov_adaptive_control.sim.metrics import error_norms, is_bounded, summarize
    from rov_adaptive_control.sim.reference import make_path
    from rov_adaptive_control.ros.parameters import RECORD_QOS
    from rov_adaptive_control.sim.scenario import Scenario, steady_state_start_s
    from rov_adaptive_control.control.tracking import tracking_errors

    class _MissionMonitor(Node):
        """Records ground truth, reference window, wrench and controller state by sample n
        and turns them into the metrics of simulate() (true states at t_n)."""

        def __init__(self, args, **kwargs):
            super().__init__("mission_monitor", **kwargs)
            self.args = args
            self.h_s = args.h
            self.scenario = Scenario(path=args.path, duration_s=args.duration, h_s=args.h,
                                     noise=args.noise == "on", seed=args.seed,
                                     mass_events=args.mass_events == "on")
            self.ss_start_s = steady_state_start_s(self.scenario, make_path(args.path))
            self.truth, self.refs, self.wrench, self.state = {}, {}, {}, {}
            self.final = None
            self.final_wall_s = None
            self.last_state = None
            self.diverged_at = None
            self.rows = {k: [] for k in ("eta_err", "nu_err", "nu_vr")}
            self.branches = []
            self.k = 0
            self.wall_start = time.perf_counter()
            self.wall_first = None
            self.streams = [subscription(self, msg_type, topic, callback, RECORD_QOS)
                            for msg_type, topic, callback in (
                                (Odometry, "/rov/reference", self._on_reference),
                                (WrenchStamped, "/rov/wrench", self._on_wrench),
                                (DiagnosticStatus, "/rov/controller/state", self._on_state))]
            subscription(self, DiagnosticArray, "/diagnostics", self._on_diag, 50)
            # The plant starts when this node reads its ground truth. That reader comes only
            # once the others have matched their writers, so that none of them joins so late
            # (at ~400 samples/s in lock-step) that sample 0 has left the writer's history.
            self.truth_timer = self.create_timer(0.02, self._subscribe_truth_when_matched)

        def _subscribe_truth_when_matched(self):
            if all(s.get_publisher_count() > 0 for s in self.streams):
                subscription(self, Odometry, "/rov/odometry/ground_truth", self._on_truth,
                             RECORD_QOS)
                self.destroy_timer(self.truth_timer)

        def _on_truth(self, msg):
            n = rc.sample_index(msg.header.stamp, self.h_s)
            if self.wall_first is None:
                self.wall_first = time.perf_counter()
            self.truth[n] = rc.odometry_to_state(msg)
            self._process()

        def _on_reference(self, msg):
            n, sample = rc.odometry_to_reference(msg, self.h_s)
            self.refs[n] = sample
            self._process()

        def _on_wrench(self, msg):
            n = rc.sample_index(msg.header.stamp, self.h_s)
            # After the last sample the controller's failsafe keeps publishing a zero wrench
            # stamped t_steps (the plant went quiet): not a sample of the run.
            if n < self.scenario.steps:
                self.wrench[n] = rc.wrench_to_tau(msg)

        def _on_state(self, msg):
            values = rc.status_values(msg)
            self.state[int(values["sample"])] = values
            self._process()

        def _on_diag(self, msg):
            for st in msg.status:
                if st.name == "plant_sim":
                    values = rc.status_values(st)
                    if values.get("finished") == "True" and self.final is None:
                        self.final = values
                        self.final_wall_s = time.monotonic()
                        self._process()

        def _process(self):
            while self.diverged_at is None and self.k in self.truth and self.k in self.refs:
                k = self.k
                eta, nu = self.truth[k]
                values = self.state.get(k)
                if values is None:
                    # A sample can stay unanswered (real-time mode, or a lock-step timeout): go
                    # on, with the gains last seen, once later samples (real-time) or 5 s after
                    # the end show that it will not come.
                    gains_from = self.last_state or (self.state[min(self.state)]
                                                     if self.state else None)
                    late = (self.args.mode == "realtime" and bool(self.state)
                            and max(self.state) > k + 20) or (
                        self.final is not None and time.monotonic() - self.final_wall_s > 5.0)
                    if gains_from is None or not late:
                        break
                    values = dict(gains_from, tau2_branch="unanswered")
                self.last_state = values
                K_p = np.diag(rc.status_vector(values, "K_p", 6))
                # only the errors at t_n are used (not the prediction to t_(n+1))
                err = tracking_errors(eta, nu, self.refs[k], self.refs[k], K_p, self.h_s)
                tau = rc.status_vector(values, "tau", 6)
                if not (is_bounded(err.eta_err, err.nu_err) and np.all(np.isfinite(tau))):
                    self.diverged_at = k * self.h_s
                    break
                self.rows["eta_err"].append(err.eta_err)
                self.rows["nu_err"].append(err.nu_err)
                self.rows["nu_vr"].append(nu - self.refs[k].v_r)
                self.branches.append(values["tau2_branch"])
                for d in (self.truth, self.state):
                    d.pop(k, None)
                self.refs.pop(k, None)
                self.k += 1

        def steps_expected(self) -> int:
            return self.scenario.steps

        def complete(self) -> bool:
            if self.diverged_at is not None:
                return True
            if self.final is None:
                return False
            self._process()   # a missing sample may be given up now
            if self.k < int(self.final["steps"]):
                return False
            # every wrench recorded, or (a real-time run with unanswered samples) 5 s after
            # the end for stragglers
            return len(self.wrench) >= int(self.final["steps"]) \
                or time.monotonic() - self.final_wall_s > 5.0

        def sim_time_s(self) -> float:
            return self.k * self.h_s

        def held_line(self) -> str:
            """What the monitor holds beyond sample k, by stream: why k does not advance."""
            held = {"ground truth": self.truth, "reference": self.refs,
                    "controller state": self.state, "wrench": self.wrench}
            parts = [f"{name} {len(d)} (from {min(d)})" if d else f"{name} none"
                     for name, d in held.items()]
            final = "plant finished" if self.final is not None else "no final plant status"
            return f"sample {self.k} waits; held: {', '.join(parts)}; {final}"

        def _norms(self):
            arr = {k: np.array(v).reshape(-1, 6) for k, v in self.rows.items()}
            return error_norms(arr["eta_err"], arr["nu_err"], arr["nu_vr"])

        def progress_line(self) -> str:
            if self.k == 0:
                return "rov-mission: waiting for the nodes (sample 0)"
            s = summarize(np.arange(self.k) * self.h_s, self._norms(), self.ss_start_s)
            return (f"t = {self.k * self.h_s:8.2f} s / {self.args.duration:g} s   "
                    f"rms |pos err| {s['rms_pos_m']:.4g} m   rms |att err| "
                    f"{s['rms_att_rad']:.4g} rad   rms |nu err| {s['rms_nu_err']:.4g}")

        def metrics(self) -> dict:
            t = np.arange(self.k) * self.h_s
            wall = time.perf_counter() - (self.wall_first or self.wall_start)
            return {
                "design": self.args.design,
                "path": self.args.path,
                "h_s": self.h_s,
                "duration_s": self.args.duration,
                "seed": self.args.seed,
                "noise": self.args.noise,
                "noise_scale": self.scenario.noise_scale,
                "mass_events": self.scenario.mass_events,
                "bounded": self.diverged_at is None,
                "diverged_at_s": self.diverged_at,
                "ss_start_s": self.ss_start_s,
                **summarize(t, self._norms(), self.ss_start_s),
                "steps": self.k,
                "wall_time_s": wall,
                "real_time_factor": (self.k * self.h_s / wall) if wall > 0 else float("inf"),
                "tau2_branch_counts": {b: self.branches.count(b)
                                       for b in sorted(set(self.branches))},
            }

        def write_wrench_csv(self, path) -> None:
            ns = sorted(self.wrench)
            rows = np.array([[n, n * self.h_s, *self.wrench[n]] for n in ns]).reshape(-1, 8)
            np.savetxt(path, rows, fmt="%.17g", delimiter=",",
                       header="n,t_s,X_N,Y_N,Z_N,K_Nm,M_Nm,N_Nm", comments="")

    return _MissionMonitor


def MissionMonitor(args, **kwargs):  # noqa: N802  (a factory that keeps rclpy imports lazy)
    return _make_monitor_class()(args, **kwargs)


def _nan_to_none(value):
    """NaN (an empty steady-state window) is written as null, as summarize() documents."""
    if isinstance(value, dict):
        return {k: _nan_to_none(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {value!r}")


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        return run(args)
    except FileNotFoundError as exc:
        print(f"rov-mission: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
