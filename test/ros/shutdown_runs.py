"""Start node processes, bring each into a state, signal it (SIGINT or SIGTERM) and check
that it ends with exit code 0 and no traceback on stderr: the clean-shutdown check of
test/ros/test_clean_shutdown.py (a few runs per node and state) and bench/shutdown_bench.py
(30 per node).

One ROS domain for all (the caller's ROS_DOMAIN_ID, DDS on loopback): each process gets its
own node name and its own topics by remapping, so that runs side by side do not meet.
States: `reference` (wall timer, publishing), `plant` (waiting for its peers),
`controller` (waiting for inputs), `controller_failsafe` (disarmed through ~/disarm, its
watchdog publishing the stop wrench every h: the state of the known race), and the other
nodes running: `recorder` (mcap_recorder writing its file), `bridge` (rov_foxglove_bridge
serving), `fault_relay`, `allocator` (thruster_allocator of the BlueROV2 Heavy).
"""
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time

STATES = ("reference", "plant", "controller", "controller_failsafe", "recorder", "bridge",
          "fault_relay", "allocator")
MODULES = {"reference": "reference", "plant": "plant", "controller": "controller",
           "controller_failsafe": "controller", "recorder": "recorder",
           "bridge": "foxglove_bridge", "fault_relay": "fault_relay", "allocator": "allocator"}
# A short h: the timers fire often, so a signal lands inside a callback as often as it can.
H_S = 0.005
TOPICS = ("/rov/wrench", "/rov/odometry", "/rov/reference/window", "/rov/reference",
          "/rov/reference/path", "/rov/odometry/ground_truth", "/rov/controller/state",
          "/clock")


def command(state: str, k: int) -> list:
    """argv of run k of a node in `state`, with its own node name and topics."""
    argv = [sys.executable, "-m", f"rov_adaptive_control.ros.nodes.{MODULES[state]}",
            "--ros-args", "-r", f"__node:=shutdown_{state}_{k}", "-p", f"h_s:={H_S}"]
    for topic in TOPICS:
        argv += ["-r", f"{topic}:=/shutdown_{state}_{k}{topic}"]
    return argv + STATE_ARGUMENTS.get(state, lambda _k: [])(k)


# What the other nodes need to run side by side: a file of its own, any free port, a vehicle
# with thrusters.
STATE_ARGUMENTS = {
    "recorder": lambda k: ["-p", "output:=" + os.path.join(
        tempfile.gettempdir(), f"shutdown_recorder_{os.getpid()}_{k}.mcap")],
    "bridge": lambda _k: ["-p", "port:=0"],
    "allocator": lambda _k: ["-p", "vehicle:=bluerov2_heavy"],
}


class Run:
    """One node process: started, brought into its state, signalled, ended."""

    def __init__(self, state: str, k: int, sig: int):
        self.state, self.k, self.sig = state, k, sig
        self.name = f"shutdown_{state}_{k}"
        self.proc = subprocess.Popen(command(state, k), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, env=dict(os.environ))
        self.stderr = []
        self.started = threading.Event()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stderr:
            self.stderr.append(line)
            if f"[{self.name}]" in line:     # the node logged: it exists, spinning soon
                self.started.set()

    def finish(self, timeout_s: float) -> tuple:
        """(exit code, stderr) after the process ended (killed after timeout_s)."""
        try:
            code = self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait()
            self.stderr.append(f"<killed: no exit {timeout_s} s after the signal>\n")
        self._reader.join(timeout=10.0)
        return code, "".join(self.stderr)


def bring_into_state(run: Run, helper, deadline_s: float) -> str:
    """'' once run is in its state, else why not. helper : an rclpy node of the caller's
    domain (for the controller's ~/disarm and its stop wrench)."""
    if not run.started.wait(deadline_s):
        return "the node did not start"
    if run.state != "controller_failsafe":
        time.sleep(random.uniform(0.0, 0.3))    # a random moment of its timers
        return ""
    from geometry_msgs.msg import WrenchStamped
    from std_srvs.srv import Trigger

    stops = threading.Event()
    sub = helper.create_subscription(WrenchStamped, f"/{run.name}/rov/wrench",
                                     lambda _msg: stops.set(), 10)
    client = helper.create_client(Trigger, f"/{run.name}/disarm")
    try:
        if not client.wait_for_service(timeout_sec=deadline_s):
            return "no ~/disarm service"
        done = threading.Event()
        future = client.call_async(Trigger.Request())
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(deadline_s) or not future.result().success:
            return "~/disarm did not answer"
        if not stops.wait(deadline_s):
            return "no stop wrench after ~/disarm"
        time.sleep(random.uniform(0.0, 0.05))
        return ""
    finally:
        helper.destroy_subscription(sub)
        helper.destroy_client(client)


def check_runs(helper, states, repeats: int, parallel: int, deadline_s: float = 120.0):
    """Run every state `repeats` times, alternating SIGINT and SIGTERM, `parallel` processes
    at a time; [(state, k, signal name, problem)] of the runs that failed, and the count."""
    from rov_adaptive_control.sim.warm_up import load_kernels

    load_kernels()      # into numba's cache now, so that no node compiles them while it starts
    jobs = [(state, k, (signal.SIGINT, signal.SIGTERM)[k % 2])
            for k in range(repeats) for state in states]
    failures = []
    lock = threading.Lock()

    def worker(batch):
        for state, k, sig in batch:
            run = Run(state, k, sig)
            problem = bring_into_state(run, helper, deadline_s)
            if run.proc.poll() is None:
                run.proc.send_signal(sig)
            code, err = run.finish(deadline_s)
            if not problem and code != 0:
                problem = f"exit code {code}"
            if not problem and "Traceback" in err:
                problem = "traceback on stderr"
            if problem:
                with lock:
                    failures.append((state, k, signal.Signals(sig).name, problem, err))

    batches = [jobs[i::parallel] for i in range(parallel)]
    threads = [threading.Thread(target=worker, args=(b,), daemon=True) for b in batches]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return failures, len(jobs)
