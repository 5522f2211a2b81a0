"""Benchmark of the three node processes through real DDS on loopback; prints one JSON object.

Every run is one `rov-mission` (plant_sim, reference_path, adaptive_controller and the mission
monitor as separate processes) with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and its own
ROS_DOMAIN_ID from domain_coordinator.domain_id(). This process joins that domain with a probe
node (a best-effort /clock reader, so that the plant's reliable writer never waits on it, and
a reliable /diagnostics reader) and, where needed, reads /proc/<pid>/status of the node
processes named in DIR/pids.json. Every figure is taken `--repeats` times and reported as
{median, min, max} over the repeats (the machine is shared: read the medians, and the spread
as the noise; the load average is reported).

  lockstep_samples_per_s : lock-step loop rate, samples/s. From the probe's /clock readers:
    (n_last - n_first) / (t_recv(n_last) - t_recv(n_first)), t_recv the DDS reception time
    stamp of /clock = t_n; node start-up and discovery (before sample 0) and shutdown (after
    the last sample) are outside that window.
  realtime (h = 0.01 s, wall timer at 100 Hz; --h 0.004 for 250 Hz; --load N CPU-bound
  processes beside it; --rt-priority N / --cpus LIST handed to rov-mission): per run
  ("runs", printed on stderr as each ends; a failed run is {"error": ...} and the others go
  on), then {median, min, max} over the runs that finished and the worst run:
    late_fraction : late_wrenches / steps from the plant's final /diagnostics (a sample whose
      wrench stamped t_n had not arrived by the plant's tick: late or missing), dimensionless,
      with late_by_cause (controller, transport, plant, missing: plant_sim's docstring);
    failsafe_trips : the controller's, from its last /diagnostics;
    load_average_1min_start / _end : os.getloadavg() around the run;
    latency_p99_ms / latency_median_ms / latency_max_ms : odometry n handed to DDS -> wrench
      stamped t_n received, ms, as plant_sim measures it on its own clock (the DDS reception
      time stamp of its wrench reader; a 10 us histogram, late wrenches included) and reports
      in its final /diagnostics (wrench_latency_*_ms). The plant's wait until its next tick,
      where the wrench is applied, is not included (that is what late_fraction counts).
  memory : VmRSS growth of each node process, MB, between the first reading at sample >= 2000
    and the last reading before the plant's last sample (read every 1 s wall).
Usage: python bench/dds_bench.py [--quick] [--repeats R] [--only SECTION ...] [--h H]
  [--duration S] [--load N] [--rt-priority N] [--cpus LIST] [--thrusters off|controller|allocator]
  [--out FILE.json]
The Fast DDS profile is the nodes' (config/fastdds_loopback.xml) unless
FASTRTPS_DEFAULT_PROFILES_FILE names another: the transports are compared that way.
"""
import argparse
import contextlib
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rov_adaptive_control.ros import transport
from rov_adaptive_control.ros.nodes.plant import LATE_CAUSES
from rov_adaptive_control.sim.latency import parse_worst


HERE = Path(__file__).resolve().parent
ROV_MISSION = HERE.parent / ".venv" / "bin" / "rov-mission"
NODE_NAMES = ("plant_sim", "reference_path", "adaptive_controller")
MEMORY_BASELINE_SAMPLE = 2000
# rov-mission arguments of --thrusters: the BlueROV2 Heavy's mission with its thrusters in the
# plant, allocated in the controller or by the thruster_allocator node.
SMALL_VEHICLE = ("--vehicle", "bluerov2_heavy", "--path-scale", "0.25", "--path-speed", "0.5")
THRUSTER_ARGS = {
    "off": (),
    "controller": SMALL_VEHICLE + ("--param", "plant_sim:thrusters:=true"),
    "allocator": SMALL_VEHICLE + ("--thruster-allocator",),
}


def _bench_module(name: str):
    """bench/NAME.py as a module (bench/ is not a package)."""
    spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _core_bench():
    """bench/core_bench.py: cpu_model, spread."""
    return _bench_module("core_bench")


CORE = _core_bench()
SCHED = _bench_module("sched_stats")
# Real time: /proc of the mission's processes and /proc/stat read this often, s.
SCHED_PERIOD_S = 1.0
# ... and the CPU-per-sample window starts this far into the loop, s (start-up is not in it).
SCHED_SKIP_S = 2.0


def vm_rss_mb(pid: int) -> float:
    """VmRSS of process pid, MB (1024 kB); NaN once the process is gone."""
    try:
        with open(f"/proc/{pid}/status") as handle:
            for line in handle:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def _make_probe(context):
    """A node recording reception times (ns, system clock) of /clock by sample n and the
    plant's latest /diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from rov_adaptive_control.ros import conversions as rc

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.BEST_EFFORT)
    # Reliable: the plant's final /diagnostics may go out only once before rov-mission stops
    # the plant, and a real-time run once ended without the probe having it. 1 Hz, off the loop.
    diag_qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE)

    class Probe(Node):
        def __init__(self, h_s: float, clock: bool):
            super().__init__("dds_bench_probe", context=context)
            self.h_s = h_s
            self.clock_recv_ns = {}
            self.plant = None
            self.controller = None
            # No /clock reader in real time: the probe shares the 2 cores with the loop.
            if clock:
                self.create_subscription(Clock, "/clock", self._on_clock, qos)
            self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag,
                                     diag_qos)

        def latest_sample(self) -> int:
            return max(self.clock_recv_ns, default=-1)

        def _on_clock(self, msg, info):
            self.clock_recv_ns.setdefault(rc.sample_index(msg.clock, self.h_s),
                                          info["received_timestamp"])

        def _on_diag(self, msg, _info):
            for st in msg.status:
                if st.name == "plant_sim":
                    self.plant = rc.status_values(st)
                elif st.name == "adaptive_controller":
                    self.controller = rc.status_values(st)

    return Probe


def run_mission(mode: str, h_s: float, duration_s: float, memory: bool = False,
                extra_args=()) -> dict:
    """One rov-mission run in a fresh domain with the probe; returns the probe's records,
    metrics.json and (memory) the RSS readings [(sample, {node: MB})]. extra_args go to
    rov-mission (--rt-priority, --cpus)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    steps = round(duration_s / h_s)
    # a generous wall deadline: start-up, then at least 20 samples/s (lock-step)
    timeout_s = 120.0 + (duration_s if mode == "realtime" else steps / 20.0)
    with contextlib.ExitStack() as stack:
        import domain_coordinator
        domain = stack.enter_context(domain_coordinator.domain_id())
        out = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="dds_bench_")))
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        transport.select_profile()   # the probe loads the nodes' profile (or the user's)
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        stack.callback(rclpy.try_shutdown, context=context)
        probe = _make_probe(context)(h_s, clock=mode == "lockstep")
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)
        stack.callback(executor.shutdown, timeout_sec=5.0)
        argv = [str(ROV_MISSION), "--mode", mode, "--h", repr(h_s), "--duration",
                repr(duration_s), "--out", str(out), "--quiet", "--domain-id", str(domain),
                "--timeout", repr(timeout_s), *extra_args]
        proc = subprocess.Popen(argv, env=env, stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        pids, rss, next_read, next_sched, sched = None, [], 0.0, 0.0, []
        while proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)
            if pids is None and (out / "pids.json").is_file():
                with contextlib.suppress(json.JSONDecodeError):
                    pids = json.loads((out / "pids.json").read_text())
            if memory and time.monotonic() >= next_read:
                next_read = time.monotonic() + 1.0
                n = probe.latest_sample()
                if pids is not None and 0 <= n < steps - 1:
                    rss.append((n, {name: vm_rss_mb(pids[name]) for name in NODE_NAMES}))
            if mode == "realtime" and pids is not None and time.monotonic() >= next_sched:
                next_sched = time.monotonic() + SCHED_PERIOD_S
                plant = probe.plant or {}
                sched.append(SCHED.reading(
                    dict(pids, dds_bench=os.getpid()),
                    sample=int(plant["sample"]) if plant.get("started") == "True" else -1,
                    finished=plant.get("finished") == "True"))
        err = proc.stderr.read().decode(errors="replace")
        if proc.returncode != 0:
            logs = {p.name: p.read_text()[-2000:] for p in out.glob("*.log")}
            raise RuntimeError(f"rov-mission exited {proc.returncode}: {err}\n{logs}")
        for _ in range(20):   # the final /diagnostics is repeated every 1 s
            executor.spin_once(timeout_sec=0.05)
        metrics = json.loads((out / "metrics.json").read_text())
        return dict(steps=steps, clock=probe.clock_recv_ns, plant=probe.plant, metrics=metrics,
                    rss=rss, controller=probe.controller, sched=sched)


def lockstep_rate(duration_s: float, repeats: int) -> dict:
    """Lock-step loop rate (h = 0.05 s), samples/s, over the samples the probe saw."""
    rates, steps = [], []
    for _ in range(repeats):
        r = run_mission("lockstep", 0.05, duration_s)
        n0, n1 = min(r["clock"]), max(r["clock"])
        rates.append((n1 - n0) / ((r["clock"][n1] - r["clock"][n0]) * 1e-9))
        steps.append(r["metrics"]["steps"])
    return {"mission_s": duration_s, "steps": steps, "samples_per_s": CORE.spread(rates),
            "target_samples_per_s": 250.0}


def realtime_run(h_s: float, duration_s: float, extra_args=()) -> dict:
    """One real-time mission: the plant's late fraction (by cause) and wrench latency from
    its final /diagnostics, the controller's failsafe trips, the load average around it."""
    load_start = os.getloadavg()[0]
    r = run_mission("realtime", h_s, duration_s, extra_args=extra_args)
    # rov-mission's metrics.json holds the plant's final figures (its monitor's reliable
    # /diagnostics reader); the probe's copy is the fallback
    rt = r["metrics"].get("realtime") or {}
    plant = r["plant"] or {}
    if rt.get("from_final_status"):
        plant = {k: rt[k] for k in rt}
        plant["steps"] = rt["plant_steps"]
    elif plant.get("finished") != "True":
        m = r["metrics"]
        raise RuntimeError(
            "no final /diagnostics from plant_sim" + (
                f": the run diverged at t = {m.get('diverged_at_s')} s and ended there "
                f"(plant's latest: {rt.get('late_wrenches')} late of {rt.get('plant_steps')}"
                f" samples, max latency {rt.get('wrench_latency_max_ms')} ms)"
                if not m.get("bounded", True) else ""))
    steps = int(plant["steps"])
    controller = r["controller"] or {}
    return {"late_fraction": int(plant["late_wrenches"]) / steps,
            "late_wrenches": int(plant["late_wrenches"]), "steps": steps,
            "late_by_cause": {c[len("late_"):]: int(plant[c]) for c in LATE_CAUSES},
            "latency_p50_ms": float(plant["wrench_latency_p50_ms"]),
            "latency_p99_ms": float(plant["wrench_latency_p99_ms"]),
            "latency_max_ms": float(plant["wrench_latency_max_ms"]),
            "latency_samples": int(plant["wrench_latency_samples"]),
            "figures_from": "metrics.json" if rt.get("from_final_status") else "probe",
            "failsafe_trips": int(controller.get("failsafe_trips", -1)),
            "load_average_1min_start": load_start,
            "load_average_1min_end": os.getloadavg()[0],
            **sched_figures(r["sched"], h_s, plant.get("wrench_latency_worst", ""))}


def sched_figures(readings: list, h_s: float, worst_text: str) -> dict:
    """The kernel's view of a run (bench/sched_stats.py): "cpu" (each process's CPU per
    sample and as cores, run-queue wait, switches, and the steal time, between the first
    reading SCHED_SKIP_S into the loop and the last before the plant finished) and "worst"
    (each of the plant's worst latencies beside the readings around it)."""
    skip = SCHED_SKIP_S / h_s
    # the plant's status reaches the probe late on a loaded machine: a reading after the
    # nodes ended (no threads) is not of the loop
    running = [r for r in readings if r["sample"] >= skip and not r["finished"]
               and all(r["procs"].get(name) for name in NODE_NAMES)]
    out = {"cpu": SCHED.window_figures(running[0], running[-1], h_s)
           if len(running) >= 2 else None}
    out["worst"] = SCHED.attribute(parse_worst(worst_text), readings)
    return out


def run_line(i: int, runs: int, rec: dict) -> str:
    if "error" in rec:
        return f"run {i + 1}/{runs}: FAILED: {rec['error'][:300]}"
    causes = ", ".join(f"{k} {v}" for k, v in rec["late_by_cause"].items())
    return (f"run {i + 1}/{runs}: late {100 * rec['late_fraction']:.3f}% "
            f"({rec['late_wrenches']} of {rec['steps']}: {causes}), latency p50 "
            f"{rec['latency_p50_ms']:.2f} p99 {rec['latency_p99_ms']:.2f} max "
            f"{rec['latency_max_ms']:.1f} ms, failsafe trips {rec['failsafe_trips']}, load "
            f"{rec['load_average_1min_start']:.2f}-{rec['load_average_1min_end']:.2f}"
            + sched_line(rec))


def sched_line(rec: dict) -> str:
    """The kernel's figures of a run in a few words: CPU per sample per process, steal,
    and the worst latency's interval."""
    cpu = rec.get("cpu")
    if not cpu:
        return ""
    text = "; CPU us/sample " + ", ".join(
        f"{name} {p['cpu_us_per_sample']:.0f}" for name, p in cpu["processes"].items()) \
        + f"; steal {cpu['steal_ms']:.0f} ms in {cpu['window_s']:.0f} s"
    worst = (rec.get("worst") or [None])[0]
    if worst and worst.get("interval_s") is not None:
        waits = ", ".join(f"{name} {p['run_queue_wait_ms']:.1f}"
                          for name, p in worst["processes"].items())
        text += (f"; worst {worst['latency_ms']:.1f} ms: steal {worst['steal_ms']:.1f} ms, "
                 f"run-queue wait ms {waits} in those {worst['interval_s']:.2f} s")
    return text


def realtime_figures(duration_s: float, repeats: int, h_s: float = 0.01, extra_args=(),
                     load: int = 0, on_run=None) -> dict:
    """Real-time mode: every run's late/missing fraction (by cause), latency p50/p99/max,
    ms, and load average; a failed run is kept as {"error": ...} and the others go on. The
    summary is over the runs that finished: median/min/max of each figure, the worst run."""
    runs = []
    with cpu_load(load):
        for i in range(repeats):
            try:
                rec = realtime_run(h_s, duration_s, extra_args)
            except (RuntimeError, OSError, ValueError, KeyError) as exc:
                rec = {"error": str(exc)[:4000]}
            rec["run"] = i + 1
            runs.append(rec)
            print(run_line(i, repeats, rec), file=sys.stderr, flush=True)
            if on_run is not None:
                on_run(runs)
    return realtime_summary(runs, h_s, duration_s, extra_args, load)


def realtime_summary(runs: list, h_s: float, duration_s: float, extra_args, load) -> dict:
    ok = [r for r in runs if "error" not in r]
    out = {"h_s": h_s, "mission_s": duration_s, "rov_mission_args": list(extra_args),
           "cpu_bound_processes": load, "runs": runs, "finished_runs": len(ok),
           "failed_runs": len(runs) - len(ok)}
    if ok:
        for key in ("late_fraction", "latency_p50_ms", "latency_p99_ms", "latency_max_ms"):
            out[key] = CORE.spread([r[key] for r in ok])
        worst = max(ok, key=lambda r: (r["late_fraction"], r["latency_max_ms"]))
        out["worst_run"] = worst["run"]
        out["failsafe_trips_total"] = sum(max(r["failsafe_trips"], 0) for r in ok)
    return out


@contextlib.contextmanager
def cpu_load(n: int):
    """n CPU-bound processes (busy loops at the default priority) while the block runs."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                              stdin=subprocess.DEVNULL) for _ in range(n)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


def memory_growth(duration_s: float, repeats: int) -> dict:
    """VmRSS growth of each node process from sample >= 2000 to the end of a lock-step run,
    MB; with the RSS at the baseline, MB."""
    growth = {name: [] for name in NODE_NAMES}
    base = {name: [] for name in NODE_NAMES}
    spans = []
    for _ in range(repeats):
        r = run_mission("lockstep", 0.05, duration_s, memory=True)
        after = [(n, v) for n, v in r["rss"] if n >= MEMORY_BASELINE_SAMPLE]
        if len(after) < 2:
            raise RuntimeError("too few RSS readings after the baseline sample")
        (n0, v0), (n1, v1) = after[0], after[-1]
        spans.append([n0, n1])
        for name in NODE_NAMES:
            growth[name].append(v1[name] - v0[name])
            base[name].append(v0[name])
    return {"mission_s": duration_s, "samples": round(duration_s / 0.05),
            "readings_between_samples": spans, "target_growth_mb": 5.0,
            "growth_mb": {n: CORE.spread(v) for n, v in growth.items()},
            "rss_at_baseline_mb": {n: CORE.spread(v) for n, v in base.items()}}


def main() -> None:
    from rclpy.utilities import get_rmw_implementation_identifier

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="short runs: lock-step 200 s mission, real-time 10 s, memory 6000 "
                    "samples (default: 600 s, 60 s, 72,000 samples)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", choices=("lockstep", "realtime", "memory"), action="append",
                    help="run only this section (repeatable; default: all three)")
    ap.add_argument("--h", type=float, default=0.01, help="real time: h, s (0.004: 250 Hz)")
    ap.add_argument("--duration", type=float, default=None,
                    help="real time: mission length, s (default 60, --quick 10)")
    ap.add_argument("--load", type=int, default=0, metavar="N",
                    help="real time: N CPU-bound processes beside the mission")
    ap.add_argument("--rt-priority", type=int, default=None, metavar="N",
                    help="real time: rov-mission --rt-priority N (loop nodes SCHED_FIFO)")
    ap.add_argument("--cpus", default=None, help="real time: rov-mission --cpus LIST")
    ap.add_argument("--thrusters", choices=tuple(THRUSTER_ARGS), default="off",
                    help="real time: off (the paper ROV, the wrench applied as is), "
                    "controller (the BlueROV2 Heavy's mission, thrusters in the plant, "
                    "allocated in the controller's process) or allocator (the same through "
                    "the thruster_allocator node: one more DDS hop)")
    ap.add_argument("--out", default=None, metavar="FILE.json",
                    help="also write the JSON here, rewritten after every real-time run")
    args = ap.parse_args()
    lock_s, rt_s, mem_s = (200.0, 10.0, 300.0) if args.quick else (600.0, 60.0, 3600.0)
    rt_s = args.duration or rt_s
    extra = ([f"--rt-priority={args.rt_priority}"] if args.rt_priority is not None else []) \
        + ([f"--cpus={args.cpus}"] if args.cpus is not None else []) \
        + list(THRUSTER_ARGS[args.thrusters])
    result = {"cpu_model": CORE.cpu_model(), "cores": os.cpu_count(),
              "load_average_start": list(os.getloadavg()), "quick": args.quick,
              "repeats": args.repeats,
              "rmw": get_rmw_implementation_identifier(),
              "fastdds_profile": transport.select_profile()}

    def write(partial=None):
        if args.out:
            Path(args.out).write_text(json.dumps(dict(result, **(partial or {})), indent=2))

    def realtime(duration_s, repeats):
        return realtime_figures(
            duration_s, repeats, args.h, extra, args.load,
            on_run=lambda runs: write({"realtime": realtime_summary(
                runs, args.h, duration_s, extra, args.load)}))

    sections = (("lockstep", lockstep_rate, lock_s), ("realtime", realtime, rt_s),
                ("memory", memory_growth, mem_s))
    for key, figures, duration_s in sections:
        if args.only and key not in args.only:
            continue
        try:
            result[key] = figures(duration_s, args.repeats)
        except RuntimeError as exc:   # a failed run is reported; the other sections still run
            result[key] = {"error": str(exc)[:4000]}
        write()
    result["load_average_end"] = list(os.getloadavg())
    write()
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
