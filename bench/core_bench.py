"""Benchmark of the ROS-free core; prints one JSON object (issue #6's targets).

Every timed figure is taken `--repeats` times and reported as {median, min, max} over the
repeats (the machine is shared: read medians, and the spread as the noise):
  compiled_law_kernel, compiled_plant_kernel : whether numba's kernels are enabled, and their
    one-off load (or first compile) time, kept out of every figure below;
  dac_step, daac_step : per-sample time of law.step in-process, median and p99 (us);
  plant_step_per_sample : PlantSimulator.step (RK4, 10 substeps), median and p99 (us);
  offline_paper_mission : real-time factor of simulate() of the 300 s mission (30 s with
    --quick) on one core (after a warm-up run, so that numba's one-off load is not counted;
    it is reported separately);
  integration_error : the plant's per-sample error of the default 10 substeps against a
    100-substep RK4 reference, from the same state with the same wrench, along the paper
    mission, the reference switching masses at the tested plant's instants (not timed);
  pool_speedup : wall time of a Monte Carlo batch on 1 process over that on the started
    pool, and the first pool batch (workers' start included) on its own;
  memory : resident-set growth during one long offline run.
Usage: python bench/core_bench.py [--quick] [--repeats R] [--steps N]
"""
import argparse
import json
import os
import platform
import resource
import sys
import time
from dataclasses import replace

import numpy as np

from rov_adaptive_control import compilation
from rov_adaptive_control.experiments import montecarlo
from rov_adaptive_control.experiments.runner import default_workers, run_all, shutdown_pool
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.sim.scenario import Scenario, plant_params
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim.plant import PlantSimulator

REFERENCE_SUBSTEPS = 100


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def spread(values) -> dict:
    """{median, min, max} of one figure over the repeats."""
    arr = np.asarray(values, dtype=float)
    return {"median": float(np.median(arr)), "min": float(arr.min()), "max": float(arr.max())}


def rss_mb() -> float:
    """Current resident set size, MB (Linux /proc; falls back to the peak RSS)."""
    try:
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def time_loop(steps: int, design: str) -> tuple:
    """Per-sample times (s) of the law's step and of the plant's step along the paper
    mission with noise, in the order simulate() runs them."""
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


def step_figures(steps: int, repeats: int) -> dict:
    """Median and p99 (us) of each repeat's loop, then their spread over the repeats."""
    per_repeat = {"dac_step": [], "daac_step": [], "plant_step_per_sample": []}
    for _ in range(repeats):
        plant_times = []
        for design in ("DAC", "DAAC"):
            law_times, design_plant_times = time_loop(steps, design)
            per_repeat[f"{design.lower()}_step"].append(np.asarray(law_times) * 1e6)
            plant_times += design_plant_times
        per_repeat["plant_step_per_sample"].append(np.asarray(plant_times) * 1e6)
    return {name: {"median_us": spread([np.median(t) for t in runs]),
                   "p99_us": spread([np.percentile(t, 99) for t in runs]),
                   "samples_per_repeat": int(runs[0].size)}
            for name, runs in per_repeat.items()}


def mission_figures(duration_s: float, repeats: int) -> dict:
    """Real-time factor of the offline paper mission (DAC, noise off) on this one core."""
    scenario = Scenario(duration_s=duration_s)
    factors, walls = [], []
    for _ in range(repeats):
        metrics = simulate(scenario, ControllerConfig("DAC").build(scenario.h_s)).metrics
        factors.append(metrics["real_time_factor"])
        walls.append(metrics["wall_time_s"])
    return {"duration_s": duration_s, "steps": scenario.steps,
            "real_time_factor": spread(factors), "wall_time_s": spread(walls)}


def switched_events(plant: PlantSimulator) -> tuple:
    """`plant`'s mass events in time order, each moved to the substep start t_n + k
    h/substeps at which the plant switches masses for it, found with its own rule
    (configuration_index, tolerance included)."""
    dt = plant.h_s / plant.params.substeps
    out = []
    for index, event in enumerate(sorted(plant.params.mass_events, key=lambda e: e.t_s)):
        n = max(int(event.t_s // plant.h_s) - 1, 0)
        while True:
            t_n = plant.t0_s + n * plant.h_s
            after = [t_n + k * dt for k in range(plant.params.substeps)
                     if plant.configuration_index(t_n + k * dt) > index]
            if after:
                out.append(replace(event, t_s=after[0]))
                break
            n += 1
    return tuple(out)


def integration_error(duration_s: float) -> dict:
    """Max over samples of |x_10 - x_100| after one sample from the same true state with
    the same tau_n, along the DAC paper mission: position (m), attitude (rad), nu.

    The reference switches masses at the instants the tested plant does (the first 5 ms
    substep start reaching each event time): with the events at their own times it would
    switch up to 5 ms earlier, a different model over that sample, not an integration
    error. The samples holding an event are also reported on their own."""
    scenario = Scenario(duration_s=duration_s)
    result = simulate(scenario, ControllerConfig("DAC").build(scenario.h_s))
    path = make_path(scenario.path)
    params = plant_params(scenario, path)
    tested = PlantSimulator(params, scenario.h_s, result.eta[0])
    switched = switched_events(tested)
    reference = replace(params, substeps=REFERENCE_SUBSTEPS, mass_events=switched)
    plants = {scenario.substeps: tested,
              REFERENCE_SUBSTEPS: PlantSimulator(reference, scenario.h_s, result.eta[0])}
    worst = {"position_m": 0.0, "attitude_rad": 0.0, "nu": 0.0}
    worst_at = dict.fromkeys(worst, 0.0)
    at_events = dict.fromkeys(worst, 0.0)
    for n in range(len(result.t_s)):
        t_n = n * scenario.h_s
        event = tested.configuration_index(t_n) != tested.configuration_index(t_n + scenario.h_s)
        after = {}
        for n_sub, plant in plants.items():
            plant.eta, plant.nu, plant.n = result.eta[n].copy(), result.nu[n].copy(), n
            plant.step(result.tau[n])
            after[n_sub] = np.concatenate([plant.eta, plant.nu])
        diff = after[scenario.substeps] - after[REFERENCE_SUBSTEPS]
        for key, part in (("position_m", diff[:3]), ("attitude_rad", diff[3:6]),
                          ("nu", diff[6:])):
            value = float(np.linalg.norm(part))
            if event:
                at_events[key] = max(at_events[key], value)
            if value > worst[key]:
                worst[key], worst_at[key] = value, float(result.t_s[n])
    return {"substeps": scenario.substeps, "reference_substeps": REFERENCE_SUBSTEPS,
            "samples": len(result.t_s), "mass_switch_s": [e.t_s for e in switched],
            "max_per_sample": worst, "at_t_s": worst_at,
            "max_on_samples_with_a_mass_event": at_events}


def pool_speedup(runs: int, duration_s: float, repeats: int) -> dict:
    """Monte Carlo batch (DAC and DAAC, noise on, `runs` seeds each): 1 process vs pool.

    Both arms run the same specs through run_all and are timed over the whole batch. The
    pool is started, and its workers' first run taken, by a first batch timed on its own
    (first_pool_batch_s, start-up included), as the warm-up run does for this process;
    run_all keeps the pool, so the repeats measure a started pool, as a report's later
    batches run.
    """
    scenario = Scenario(duration_s=duration_s, noise=True)
    specs = montecarlo.montecarlo_specs(
        scenario, {"DAC": ControllerConfig("DAC"), "DAAC": ControllerConfig("DAAC")},
        range(runs))
    workers = default_workers()
    shutdown_pool()
    start = time.perf_counter()
    run_all(specs, workers)
    first_batch = time.perf_counter() - start
    serial, pooled = [], []
    for _ in range(repeats):
        for workers_n, sink in ((1, serial), (workers, pooled)):
            start = time.perf_counter()
            run_all(specs, workers_n)
            sink.append(time.perf_counter() - start)
    return {"runs": len(specs), "run_duration_s": duration_s, "workers": workers,
            "first_pool_batch_s": first_batch,
            "wall_1_process_s": spread(serial), f"wall_{workers}_processes_s": spread(pooled),
            "speedup": spread(np.asarray(serial) / np.asarray(pooled)),
            "speedup_of_first_pool_batch": float(np.median(serial)) / first_batch}


def memory_growth(steps: int) -> dict:
    """RSS over one long offline run (DAC, noise on): before it, and at the progress calls
    (every 100 samples) after the first 10 % (the series are allocated up front)."""
    scenario = Scenario(duration_s=steps * 0.05, noise=True)
    law = ControllerConfig("DAC").build(scenario.h_s)
    marks = []

    def progress(done, total):
        if done >= total // 10:
            marks.append((done, rss_mb()))

    before = rss_mb()
    simulate(scenario, law, progress=progress)
    (n0, rss0), (n1, rss1) = marks[0], marks[-1]
    return {"samples": steps, "rss_before_run_mb": before, "rss_at_10_percent_mb": rss0,
            "rss_at_end_mb": rss1, "growth_during_run_mb": rss1 - rss0,
            "growth_per_1000_samples_kb": (rss1 - rss0) * 1024.0 / max(1, n1 - n0) * 1000.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="CI-sized runs")
    parser.add_argument("--repeats", type=int, help="repeats of every timed figure "
                        "(default 5, quick 2)")
    parser.add_argument("--steps", type=int, help="samples per step-timing loop "
                        "(default 3000, quick 400)")
    args = parser.parse_args()
    quick = args.quick
    repeats = args.repeats or (2 if quick else 5)
    steps = args.steps or (400 if quick else 3000)

    report = {"cpu_model": cpu_model(), "cpu_count": os.cpu_count(),
              "python": platform.python_version(), "numpy": np.__version__,
              "quick": quick, "repeats": repeats,
              # Other users share the cores: the pool speed-up and p99 depend on this.
              "load_average_1min_start": os.getloadavg()[0]}
    # The one-off cost of the compiled kernels (first call: load from numba's cache, or
    # compile), kept out of every figure below by these warm-ups. The laws' kernels first
    # (a law's construction would load them), then the plant's with a short run.
    start = time.perf_counter()
    for design in ("DAC", "DAAC"):
        ControllerConfig(design).build(0.05)  # a law's construction loads its step kernel
    report["compiled_law_kernel"] = {
        "enabled": compilation.ENABLED,
        "numba": compilation.numba.__version__ if compilation.ENABLED else None,
        "first_run_s": time.perf_counter() - start}
    start = time.perf_counter()
    warm = Scenario(duration_s=0.5)
    simulate(warm, ControllerConfig("DAC").build(warm.h_s))
    report["compiled_plant_kernel"] = {
        "enabled": compilation.ENABLED,
        "numba": compilation.numba.__version__ if compilation.ENABLED else None,
        "first_run_s": time.perf_counter() - start}
    report.update(step_figures(steps, repeats))
    report["offline_paper_mission"] = mission_figures(30.0 if quick else 300.0, repeats)
    report["integration_error"] = integration_error(30.0 if quick else 300.0)
    # With the compiled law a 60 s run takes some 35 ms: the full batch is the paper
    # mission's length, so that the ratio measures the runs and not the pool's messages.
    report["pool_speedup"] = pool_speedup(4 if quick else 8, 60.0 if quick else 300.0,
                                          repeats)
    report["memory"] = memory_growth(6000 if quick else 72000)
    report["load_average_1min_end"] = os.getloadavg()[0]
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
