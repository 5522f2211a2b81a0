"""Benchmark: the real-time restart tests. Prints one JSON object.

Each run is a real-time loop (h = 0.05 s, the paper mission, noise on, seed 3): plant_sim,
reference_path and adaptive_controller as separate processes started with rov-mission's
own commands (ros/mission.py: node_commands of `--mode realtime --duration D`), LOCALHOST
discovery, a domain from domain_coordinator, and a probe node here that reads the ground
truth and /diagnostics. At t = --kill-at s of mission time (default 60) one node gets
SIGKILL and a new process of it is started:
  controller : the new controller re-joins from the measured pose (control/rejoin.py);
  reference  : the controller trips its failsafe (reference stale); once the new reference
               node publishes, the probe calls /adaptive_controller/arm until it succeeds.
Figures per run:
  back_within_0_1_m_s : from the restart (controller) or the re-arm (reference) to the first
    sample from which every position error |p - p_r(t_n)| is below 0.1 m until the end
    (null: never), mission s; target <= 30;
  max_error_m : the largest position error from that moment on; pitch_deg: min, max;
  failsafe_trips_after : trips of the new controller (controller) or of the controller after
    the re-arm (reference), from its final /diagnostics; target 0;
  restart_wall_s : kill to the first answered sample of the new process (wall s);
  late_fraction : plant_sim's late_wrenches / steps over the run; load averages.
--pythonpath DIR runs the nodes from another checkout. Usage:
  flock /work/locks/bench.lock .venv/bin/python bench/restart_bench.py
      [--kinds controller reference] [--repeats R] [--kill-at S] [--after S]
"""
import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
H_S = 0.05
BACK_WITHIN_M = 0.1
TARGET_S = 30.0


def back_on_the_path(ns, errors):
    """The first sample from which every error is below BACK_WITHIN_M (None if never)."""
    above = np.nonzero(errors >= BACK_WITHIN_M)[0]
    if len(above) == 0:
        return ns[0]
    return None if above[-1] + 1 >= len(ns) else ns[above[-1] + 1]


def first_back_s(ns, errors, n0):
    """Mission s from n0 to the first sample within BACK_WITHIN_M (None if none)."""
    within = np.nonzero(errors < BACK_WITHIN_M)[0]
    return None if len(within) == 0 else float((ns[within[0]] - n0) * H_S)


def run(kind: str, kill_at_s: float, after_s: float, pythonpath: str) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from std_srvs.srv import Trigger

    from rov_adaptive_control.ros import conversions as rc
    from rov_adaptive_control.ros.launcher import PARENT_PID_ENV
    from rov_adaptive_control.ros.mission import find_config_dir, node_commands, parse_args
    from rov_adaptive_control.ros.parameters import RUN_READER_QOS
    from rov_adaptive_control.sim.reference import make_path

    duration_s = kill_at_s + after_s
    name = {"controller": "adaptive_controller", "reference": "reference_path"}[kind]
    with contextlib.ExitStack() as stack:
        import domain_coordinator
        domain = stack.enter_context(domain_coordinator.domain_id())
        out = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="restart_bench_")))
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", **{PARENT_PID_ENV: str(os.getpid())})
        if pythonpath:
            env["PYTHONPATH"] = pythonpath
        os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        args = parse_args(["--mode", "realtime", "--h", repr(H_S), "--duration",
                           repr(duration_s), "--out", str(out), "--domain-id", str(domain),
                           # the probe reads the ground truth; the controller the odometry
                           "--param", "plant_sim:min_ground_truth_subscribers:=1",
                           "--param", "plant_sim:min_odometry_subscribers:=1"])
        commands = node_commands(args, find_config_dir())
        procs = {}

        def start(node: str, tag: str = ""):
            log = open(out / f"{node}{tag}.log", "w")
            stack.callback(log.close)
            procs[node] = subprocess.Popen(commands[node], env=env, stdin=subprocess.DEVNULL,
                                           stdout=log, stderr=subprocess.STDOUT,
                                           start_new_session=True)

        def stop_all():
            for proc in procs.values():
                if proc.poll() is None:
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(proc.pid, signal.SIGINT)
            for proc in procs.values():
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
        stack.callback(stop_all)

        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        stack.callback(rclpy.try_shutdown, context=context)
        probe = rclpy.create_node("restart_bench_probe", context=context)
        truth, status = {}, {}

        def on_truth(msg):
            truth[rc.sample_index(msg.header.stamp, H_S)] = rc.pose_to_eta(msg.pose.pose)

        def on_diag(msg):
            for st in msg.status:
                if st.name in ("plant_sim", "adaptive_controller", "reference_path"):
                    status[st.name] = rc.status_values(st)
        probe.create_subscription(Odometry, "/rov/odometry/ground_truth", on_truth,
                                  RUN_READER_QOS)
        probe.create_subscription(DiagnosticArray, "/diagnostics", on_diag, QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE))
        arm = probe.create_client(Trigger, "/adaptive_controller/arm")
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)
        stack.callback(executor.shutdown, timeout_sec=5.0)
        for node in commands:
            start(node)
        kill_n = round(kill_at_s / H_S)
        steps = round(duration_s / H_S)
        deadline = time.monotonic() + 180.0 + 3 * duration_s

        def spin_until(predicate, what):
            while not predicate():
                if time.monotonic() > deadline:
                    raise RuntimeError(f"deadline passed waiting for {what}")
                for node, proc in procs.items():
                    if proc.poll() is not None:
                        raise RuntimeError(f"{node} exited {proc.returncode} waiting for "
                                           f"{what}: {(out / f'{node}.log').read_text()[-1500:]}")
                executor.spin_once(timeout_sec=0.05)

        spin_until(lambda: max(truth, default=-1) >= kill_n, f"sample {kill_n}")
        load_at_kill = list(os.getloadavg())
        killed_wall = time.monotonic()
        procs[name].kill()
        procs[name].wait()
        stale = dict(status.get("adaptive_controller", {}))
        status.pop(name, None)
        start(name, ".restarted")
        restart_n = max(truth)
        if kind == "controller":
            spin_until(lambda: int(status.get("adaptive_controller", {}).get("samples", 0)) > 0,
                       "the new controller's first sample")
            restart_wall_s = time.monotonic() - killed_wall
            trips_before = 0
        else:
            spin_until(lambda: int(status.get("reference_path", {}).get("published", 0)) > 0,
                       "the new reference's windows")
            restart_wall_s = time.monotonic() - killed_wall
            spin_until(arm.service_is_ready, "the controller's ~/arm service")
            while True:
                future = arm.call_async(Trigger.Request())
                spin_until(future.done, "~/arm")
                if future.result().success:
                    break
                retry = time.monotonic() + 0.5
                spin_until(lambda: time.monotonic() > retry, "the next ~/arm")
            restart_n = max(truth)
            spin_until(lambda: int(status["adaptive_controller"].get("arms", 0)) > 0,
                       "the controller's status after the arm")
            trips_before = int(status["adaptive_controller"]["failsafe_trips"])
        spin_until(lambda: (status.get("plant_sim") or {}).get("finished") == "True",
                   "the run's end")
        for _ in range(30):                      # the controller's last status
            executor.spin_once(timeout_sec=0.05)
        ctrl, plant = status["adaptive_controller"], status["plant_sim"]
        path = make_path("paper_mission")
        ns = np.array([n for n in sorted(truth) if n >= restart_n])
        errors = np.array([np.linalg.norm(truth[n][:3] - path.sample(n * H_S).eta_r[:3])
                           for n in ns])
        pitch = np.degrees([truth[n][4] for n in ns])
        back = back_on_the_path(ns, errors)
        back_s = None if back is None else (back - restart_n) * H_S
        settled = errors[ns >= back] if back is not None else errors
        return {"kind": kind, "kill_at_s": kill_at_s, "restart_n": int(restart_n),
                "restart_wall_s": restart_wall_s,
                "back_within_0_1_m_s": back_s,
                "met": back_s is not None and back_s <= TARGET_S and
                int(ctrl["failsafe_trips"]) == trips_before,
                "max_error_m": float(errors.max()),
                "max_error_after_back_m": float(settled.max()) if len(settled) else None,
                "pitch_deg": [float(pitch.min()), float(pitch.max())],
                "failsafe_trips_after": int(ctrl["failsafe_trips"]) - trips_before,
                "controller_failsafe_before_restart": stale.get("failsafe", ""),
                "rejoins": int(ctrl["rejoins"]), "saturated": int(ctrl["saturated"]),
                "late_fraction": int(plant["late_wrenches"]) / steps,
                "samples_seen": len(truth), "load_average_at_kill": load_at_kill,
                # the one-writer rule's view: a killed node's endpoints stay in the graph
                # until DDS gives up on its participant
                "writer_counters": {
                    f"{node}.{key}": value for node in ("plant_sim", "adaptive_controller")
                    for key, value in status[node].items()
                    if "writer" in key or "interleav" in key or "succession" in key},
                "first_back_s_after_restart": first_back_s(ns, errors, restart_n)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kinds", nargs="+", default=["controller", "reference"],
                    choices=("controller", "reference"))
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--kill-at", type=float, default=60.0, help="mission s (default 60)")
    ap.add_argument("--after", type=float, default=35.0,
                    help="mission s after the kill (default 35)")
    ap.add_argument("--pythonpath", default="",
                    help="run the nodes from this checkout")
    args = ap.parse_args()
    result = {"cores": os.cpu_count(), "load_average_start": list(os.getloadavg()),
              "h_s": H_S, "code": args.pythonpath or str(HERE.parent),
              "targets": {"back_within_0_1_m_s": TARGET_S, "failsafe_trips_after": 0}}
    for kind in args.kinds:
        runs = []
        for _ in range(args.repeats):
            try:
                runs.append(run(kind, args.kill_at, args.after, args.pythonpath))
            except (RuntimeError, KeyError) as exc:
                runs.append({"kind": kind, "error": str(exc)[:2000]})
        result[kind] = {"runs": runs}
    result["load_average_end"] = list(os.getloadavg())
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
