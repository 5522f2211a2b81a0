"""Benchmark: the BlueROV2 Heavy mission offline (issue #17's speed target, >= 500x real time
with the thruster and the current model on); prints one JSON object.

The mission: the paper mission at a quarter of its size, 0.5 m/s (sim.reference
SMALL_VEHICLE_*), 300 s at h = 0.05 s (30 s with --quick), the controller node's defaults for
the vehicle (the vehicle file's K_p and M_lower, tau_max capped at the thrusters' wrench
bound), the plant's default attitude for the vehicle (a unit quaternion). Cases (each DAC and DAAC):
  thrusters_current : thruster allocation in the controller's process, first-order thruster
    dynamics and limits in the plant (Scenario.thrusters), and a current of 0.2 m/s north,
    0.1 m/s east with a Gauss-Markov part (sigma 0.05, 0.05, 0.01 m/s, T_c = 60 s); on the
    leg against the current the path asks for more surge thrust than the thrusters give
    (docs/vehicles.md, 'Check the thrust first'): saturation, bounded;
  thrusters_current_0.3mps : the same at 0.3 m/s, within the thrust;
  wrench_current : the same current, the wrench applied as is (no thruster model);
  wrench_still : neither.
Each figure is simulate()'s real_time_factor (wall clock) and the same per CPU second of this
thread (time.thread_time: what the run would reach with a core to itself), taken --repeats
times after a warm-up run (numba's one-off load is not counted), as {median, min, max}; the
load average at start and end says how shared the cores were. Run it under the bench lock:
  flock /work/locks/bench.lock .venv/bin/python bench/bluerov2_bench.py > bench/bluerov2_bench.json
"""
import argparse
import json
import os
import platform
import sys
import time

import numpy as np

from rov_adaptive_control import compilation
from rov_adaptive_control.cli.sim import vehicle_limits
from rov_adaptive_control.parameters.controller import ADAPTIVE_CONTROLLER, controller_config
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim.current import CurrentParams
from rov_adaptive_control.sim.reference import SMALL_VEHICLE_SCALE, SMALL_VEHICLE_SPEED_MPS
from rov_adaptive_control.sim.scenario import Scenario

VEHICLE = "bluerov2_heavy"
TARGET_REAL_TIME_FACTOR = 500.0
CURRENT = CurrentParams(mean_mps=(0.2, 0.1, 0.0), sigma_mps=(0.05, 0.05, 0.01),
                        time_constant_s=60.0)
CASES = {"thrusters_current": dict(thrusters=True, current=CURRENT),
         "thrusters_current_0.3mps": dict(thrusters=True, current=CURRENT, path_speed_mps=0.3),
         "wrench_current": dict(thrusters=False, current=CURRENT),
         "wrench_still": dict(thrusters=False, current=CurrentParams())}


def spread(values) -> dict:
    return {"median": float(np.median(values)), "min": float(min(values)),
            "max": float(max(values))}


def case_figures(design: str, case: dict, duration_s: float, repeats: int) -> dict:
    scenario = Scenario(**dict(dict(vehicle=VEHICLE, path_scale=SMALL_VEHICLE_SCALE,
                                    path_speed_mps=SMALL_VEHICLE_SPEED_MPS,
                                    duration_s=duration_s), **case))
    config = controller_config(dict(ADAPTIVE_CONTROLLER.defaults(), design=design,
                                    vehicle=VEHICLE))
    limits = vehicle_limits(VEHICLE, {})
    simulate(Scenario(**dict(case, vehicle=VEHICLE, duration_s=1.0)),
             config.build(scenario.h_s), limits=limits)
    factors, cpu_factors, bounded = [], [], []
    for _ in range(repeats):
        cpu_start = time.thread_time()
        metrics = simulate(scenario, config.build(scenario.h_s), limits=limits).metrics
        cpu_s = time.thread_time() - cpu_start
        factors.append(metrics["real_time_factor"])
        cpu_factors.append(metrics["steps"] * scenario.h_s / cpu_s)
        bounded.append(metrics["bounded"])
    figures = {"real_time_factor": spread(factors), "cpu_time_factor": spread(cpu_factors),
               "bounded": all(bounded), "steps": metrics["steps"],
               "rms_pos_m": metrics["rms_pos_m"], "max_pos_m": metrics["max_pos_m"]}
    if "thruster_saturated_samples" in metrics:
        figures["thruster_saturated_fraction"] = \
            metrics["thruster_saturated_samples"] / metrics["steps"]
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="30 s runs, 2 repeats")
    parser.add_argument("--repeats", type=int, help="repeats per figure (default 3)")
    args = parser.parse_args()
    repeats = args.repeats or (2 if args.quick else 3)
    duration_s = 30.0 if args.quick else 300.0
    report = {"python": platform.python_version(), "cpu_count": os.cpu_count(),
              "numba_enabled": compilation.ENABLED, "quick": args.quick,
              "repeats": repeats, "duration_s": duration_s, "vehicle": VEHICLE,
              "target_real_time_factor": TARGET_REAL_TIME_FACTOR,
              "load_average_1min_start": os.getloadavg()[0]}
    for name, case in CASES.items():
        report[name] = {design: case_figures(design, case, duration_s, repeats)
                        for design in ("DAC", "DAAC")}
    report["meets_target"] = all(
        report["thrusters_current"][d]["real_time_factor"]["median"]
        >= TARGET_REAL_TIME_FACTOR for d in ("DAC", "DAAC"))
    report["load_average_1min_end"] = os.getloadavg()[0]
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
