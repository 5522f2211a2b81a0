"""Clean shutdown, 30 times per node and state; prints one JSON object.

Each run starts one node process (reference_path on its wall timer, plant_sim waiting for its
peers, adaptive_controller waiting for inputs, adaptive_controller disarmed through ~/disarm
with its watchdog publishing the stop wrench every h, mcap_recorder, rov_foxglove_bridge,
fault_relay, thruster_allocator), waits until it is in that state plus a
random moment, sends SIGINT or SIGTERM (alternating) and checks that it exits with code 0 and
prints no traceback. The runs are test/ros/shutdown_runs.py's, which
test/ros/test_clean_shutdown.py runs a few times per state in the suite. DDS on loopback, in
a domain of its own (domain_coordinator).

  runs, failures : per state and in all; seconds : wall time of the whole benchmark.
Usage: flock /work/locks/bench.lock .venv/bin/python bench/shutdown_bench.py [--repeats 30]
       [--parallel 4] [--states controller_failsafe ...]
"""
import argparse
import json
import os
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test" / "ros"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=30, help="runs per state (default 30)")
    ap.add_argument("--parallel", type=int, default=4, help="processes at a time (default 4)")
    ap.add_argument("--states", nargs="+", default=None, help="the states to run (default: "
                    "all of shutdown_runs.STATES)")
    args = ap.parse_args()
    import domain_coordinator
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    import shutdown_runs

    states = args.states or shutdown_runs.STATES
    unknown = set(states) - set(shutdown_runs.STATES)
    if unknown:
        ap.error(f"unknown states {sorted(unknown)}; valid: {', '.join(shutdown_runs.STATES)}")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    with domain_coordinator.domain_id() as domain:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=int(domain))
        helper = rclpy.create_node("shutdown_bench", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(helper)
        spin = threading.Thread(target=executor.spin, daemon=True)
        spin.start()
        started = time.monotonic()
        failures, runs = shutdown_runs.check_runs(helper, states, args.repeats,
                                                  args.parallel)
        seconds = time.monotonic() - started
        executor.shutdown()
        spin.join(timeout=10.0)
        helper.destroy_node()
        rclpy.try_shutdown(context=context)
    result = {
        "repeats_per_state": args.repeats, "parallel": args.parallel, "runs": runs,
        "failures": len(failures), "seconds": round(seconds, 1),
        "load_average_1min": os.getloadavg()[0],
        "per_state": {state: {"runs": args.repeats,
                              "failures": sum(1 for f in failures if f[0] == state)}
                      for state in states},
        "failed": [{"state": s, "run": k, "signal": sig, "problem": p, "stderr_tail": e[-800:]}
                   for s, k, sig, p, e in failures],
    }
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
