"""Benchmark of the ROS-free core; prints one JSON object.

Figures: the DAC and DAAC control step (median and p99, us), the plant's time per sample
(median and p99, us) and the real-time factor of the 300 s paper mission offline.
Usage: python bench/core_bench.py [--steps N] [--repeats R]
"""
import argparse
import json
import os
import platform
import time

import numpy as np

from rov_adaptive_control.reference import make_path
from rov_adaptive_control.simulation import ControllerConfig, Scenario, plant_params, simulate
from rov_plant_sim.plant import PlantSimulator


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def percentiles_us(samples_s) -> dict:
    arr = np.asarray(samples_s) * 1e6
    return {"median_us": float(np.median(arr)), "p99_us": float(np.percentile(arr, 99)),
            "max_us": float(arr.max())}


def time_loop(steps: int, design: str) -> tuple:
    """Per-sample times of the law's step and of the plant's step along the paper mission."""
    scenario = Scenario(duration_s=steps * 0.05, noise=True)
    path = make_path(scenario.path)
    plant = PlantSimulator(plant_params(scenario, path), scenario.h_s, path.sample(0.0).eta_r)
    law = ControllerConfig(design).build(scenario.h_s)
    law_times, plant_times = [], []
    ref = path.sample(0.0)
    for n in range(steps):
        ref_next = path.sample((n + 1) * scenario.h_s)
        eta_m, nu_m = plant.measure()
        start = time.perf_counter()
        tau = law.step(n * scenario.h_s, eta_m, nu_m, ref, ref_next)
        middle = time.perf_counter()
        plant.step(tau)
        law_times.append(middle - start)
        plant_times.append(time.perf_counter() - middle)
        ref = ref_next
    return law_times, plant_times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=3000, help="samples per timing loop")
    parser.add_argument("--repeats", type=int, default=3, help="offline mission repeats")
    args = parser.parse_args()

    report = {"cpu_model": cpu_model(), "cpu_count": os.cpu_count(),
              "python": platform.python_version(), "numpy": np.__version__}
    plant_times = []
    for design in ("DAC", "DAAC"):
        law_times, plant_design_times = time_loop(args.steps, design)
        report[f"{design.lower()}_step"] = percentiles_us(law_times)
        plant_times += plant_design_times
    report["plant_step_per_sample"] = percentiles_us(plant_times)

    factors, walls = [], []
    for _ in range(args.repeats):
        scenario = Scenario()
        metrics = simulate(scenario, ControllerConfig("DAC").build(scenario.h_s)).metrics
        factors.append(metrics["real_time_factor"])
        walls.append(metrics["wall_time_s"])
    report["offline_paper_mission_300s"] = {
        "real_time_factor_median": float(np.median(factors)),
        "real_time_factor_min": float(np.min(factors)),
        "real_time_factor_max": float(np.max(factors)),
        "wall_time_s_median": float(np.median(walls)), "repeats": args.repeats}
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
