"""Benchmark: a real-time mission under a 5 kHz flood of odometry the controller refuses.
Prints one JSON object.

Each run is one `rov-mission --mode realtime` (h = 0.05 s: the 20 Hz loop; plant_sim,
reference_path and adaptive_controller as separate processes, LOCALHOST discovery, a domain
from domain_coordinator) and, a flooder process between plant and controller:
the plant publishes on /rov/plant/odometry and the flooder, the one writer of
/rov/odometry (a faulty driver or bridge; a second writer would be refused whole by the
one-writer rule, ros/writer_watch.py), forwards each sample at once and adds --rate_hz
(default 5,000/s) messages of one kind:
  duplicate : copies of the latest sample (the issue's probe: each copy was answered with the
              cached wrench again, 75x);
  future    : the latest sample stamped 10^6 samples ahead (refused by the time rule);
  none      : the forwarding alone (the reference figures).
Figures per run (from the nodes' final /diagnostics and /proc):
  late_fraction : plant_sim's late_wrenches / steps (a sample whose wrench stamped t_n had not
    come by the plant's tick), target <= 0.01;
  controller_cpu_core : the controller process's CPU time (utime + stime, /proc/PID/stat)
    over the flood divided by its wall time, in cores, target <= 0.5;
  wrenches_per_sample : /rov/wrench messages the probe received / steps (1 = one answer
    per sample; the stop wrenches of a failsafe add to it);
  failsafe_trips, repeats, refused_future, sent : the controller's counters, and how many
    messages the flooder published.
--pythonpath DIR runs the nodes from another checkout (DIR/rov_adaptive_control first on
sys.path): the "before" numbers of a change. Usage:
  flock /work/locks/bench.lock .venv/bin/python bench/flood_bench.py [--duration S]
      [--kinds none duplicate future] [--repeats R] [--pythonpath DIR]
"""
import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROV_MISSION = HERE.parent / ".venv" / "bin" / "rov-mission"
H_S = 0.05
FUTURE_SAMPLES = 1_000_000


def spread(values) -> dict:
    arr = np.asarray(values, dtype=float)
    return {"median": float(np.median(arr)), "min": float(arr.min()), "max": float(arr.max())}


def cpu_s(pid: int) -> float:
    """utime + stime of process pid, s."""
    with open(f"/proc/{pid}/stat") as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def flooder(kind: str, rate_hz: float) -> None:
    """The flooding process: the one writer of /rov/odometry (a faulty driver or bridge). It
    forwards each of the plant's samples (/rov/plant/odometry) at once and, from the first
    on, publishes rate_hz more until killed; writes the count sent to stdout every second."""
    import rclpy
    from nav_msgs.msg import Odometry

    from rov_adaptive_control.ros import conversions as rc
    from rov_adaptive_control.ros.parameters import STREAM_QOS

    rclpy.init()
    node = rclpy.create_node("flooder")
    pub = node.create_publisher(Odometry, "/rov/odometry", STREAM_QOS)
    latest = {"msg": None, "flood": None}

    def on_odometry(msg):
        pub.publish(msg)
        latest["msg"] = msg
        flood = Odometry()
        flood.header.frame_id, flood.child_frame_id = msg.header.frame_id, msg.child_frame_id
        flood.pose, flood.twist = msg.pose, msg.twist
        n = rc.sample_index(msg.header.stamp, H_S)
        flood.header.stamp = rc.sample_stamp(n + FUTURE_SAMPLES, H_S) if kind == "future" \
            else msg.header.stamp
        latest["flood"] = flood
    node.create_subscription(Odometry, "/rov/plant/odometry", on_odometry, STREAM_QOS)
    while latest["flood"] is None:
        rclpy.spin_once(node, timeout_sec=0.1)
    t0, sent, reported = time.monotonic(), 0, 0.0
    while True:
        rclpy.spin_once(node, timeout_sec=0.0)
        now = time.monotonic()
        due = int((now - t0) * rate_hz)
        while sent < due:
            pub.publish(latest["flood"])
            sent += 1
        if now - reported >= 1.0:
            reported = now
            print(sent, flush=True)
        time.sleep(0.0005)


def run(kind: str, duration_s: float, rate_hz: float, pythonpath: str) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    from rov_adaptive_control.ros import conversions as rc

    with contextlib.ExitStack() as stack:
        import domain_coordinator
        domain = stack.enter_context(domain_coordinator.domain_id())
        out = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="flood_bench_")))
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        if pythonpath:
            env["PYTHONPATH"] = pythonpath
        os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        stack.callback(rclpy.try_shutdown, context=context)
        probe = rclpy.create_node("flood_bench_probe", context=context)
        seen = {"wrenches": 0, "plant": None, "controller": None}

        def on_wrench(_msg):
            seen["wrenches"] += 1

        def on_diag(msg):
            for st in msg.status:
                if st.name in ("plant_sim", "adaptive_controller"):
                    key = "plant" if st.name == "plant_sim" else "controller"
                    seen[key] = rc.status_values(st)
        probe.create_subscription(WrenchStamped, "/rov/wrench", on_wrench, QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=1000,
            reliability=ReliabilityPolicy.BEST_EFFORT))
        probe.create_subscription(DiagnosticArray, "/diagnostics", on_diag, QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=100,
            reliability=ReliabilityPolicy.RELIABLE))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)
        stack.callback(executor.shutdown, timeout_sec=5.0)
        argv = [str(ROV_MISSION), "--mode", "realtime", "--h", repr(H_S), "--duration",
                repr(duration_s), "--out", str(out), "--quiet", "--domain-id", str(domain),
                "--timeout", repr(120.0 + 2 * duration_s),
                "--param", "plant_sim:odometry_topic:=/rov/plant/odometry"]
        mission = subprocess.Popen(argv, env=env, stdin=subprocess.DEVNULL,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        flood = subprocess.Popen(
            [sys.executable, __file__, "--flood-child", kind, "--rate_hz",
             repr(rate_hz if kind != "none" else 0.0)],
            env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True)
        stack.callback(flood.kill)
        pids, cpu0, wall0, cpu1, wall1, sent = None, None, None, None, None, 0
        while mission.poll() is None:
            executor.spin_once(timeout_sec=0.05)
            if pids is None and (out / "pids.json").is_file():
                with contextlib.suppress(json.JSONDecodeError):
                    pids = json.loads((out / "pids.json").read_text())
            plant = seen["plant"]
            running = plant is not None and plant.get("started") == "True" and \
                plant.get("finished") == "False"
            if pids is not None and cpu0 is None and running:
                with contextlib.suppress(OSError):
                    cpu0, wall0 = cpu_s(pids["adaptive_controller"]), time.monotonic()
            if pids is not None and cpu0 is not None and \
                    (plant or {}).get("finished") != "True":
                with contextlib.suppress(OSError):
                    cpu1, wall1 = cpu_s(pids["adaptive_controller"]), time.monotonic()
        err = mission.stderr.read().decode(errors="replace")
        flood.kill()
        lines = flood.stdout.read().split()
        sent = int(lines[-1]) if lines else 0
        for _ in range(20):
            executor.spin_once(timeout_sec=0.05)
        plant, ctrl = seen["plant"], seen["controller"]
        # The plant's final status can be missed by the probe on a loaded machine (the run
        # ends with it): the last one seen then gives the figures up to its time.
        if plant is None or int(plant.get("steps", 0)) == 0 or cpu1 is None:
            raise RuntimeError(f"rov-mission exited {mission.returncode}: no plant status "
                               f"with steps or no CPU reading: {err[-2000:]}")
        steps = int(plant["steps"])
        return {"late_fraction": int(plant["late_wrenches"]) / steps,
                "controller_cpu_core": (cpu1 - cpu0) / (wall1 - wall0),
                "wrenches_per_sample": seen["wrenches"] / steps, "steps": steps,
                "failsafe_trips": int(ctrl["failsafe_trips"]) if ctrl else None,
                "repeats": int(ctrl["repeats"]) if ctrl else None,
                "refused_future": int(ctrl.get("refused_future", 0)) if ctrl else None,
                "sent": sent, "mission_exit": mission.returncode,
                "final_status": plant.get("finished") == "True",
                "load_average": list(os.getloadavg())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--flood-child", choices=("none", "duplicate", "future"), default=None,
                    help=argparse.SUPPRESS)
    ap.add_argument("--rate_hz", type=float, default=5000.0)
    ap.add_argument("--duration", type=float, default=20.0, help="mission s (default 20)")
    ap.add_argument("--kinds", nargs="+", default=["none", "duplicate", "future"],
                    choices=("none", "duplicate", "future"))
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--pythonpath", default="",
                    help="run the nodes from this checkout (the 'before' numbers)")
    args = ap.parse_args()
    if args.flood_child:
        flooder(args.flood_child, args.rate_hz)
        return
    result = {"cores": os.cpu_count(), "load_average_start": list(os.getloadavg()),
              "host_load_note": "load averages are of the whole machine (shared)",
              "h_s": H_S, "rate_hz": args.rate_hz, "mission_s": args.duration,
              "code": args.pythonpath or str(HERE.parent),
              "targets": {"late_fraction": 0.01, "controller_cpu_core": 0.5}}
    for kind in args.kinds:
        runs = []
        for _ in range(args.repeats):
            try:
                runs.append(run(kind, args.duration, args.rate_hz, args.pythonpath))
            except RuntimeError as exc:
                runs.append({"error": str(exc)[:2000]})
        good = [r for r in runs if "error" not in r]
        result[kind] = {"runs": runs}
        for key in ("late_fraction", "controller_cpu_core", "wrenches_per_sample"):
            if good:
                result[kind][key] = spread([r[key] for r in good])
    result["load_average_end"] = list(os.getloadavg())
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
