"""Run many closed-loop simulations, serially or in a process pool, with identical results.

A RunSpec is a scenario, a controller configuration (simulation.ControllerConfig or
baselines.BaselineConfig: anything with build(h_s) -> law) and labels copied into its row.
Every run is seeded by its scenario, so the rows depend only on the specs, never on the
number of workers or on the order in which the pool finishes them.
"""
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.simulation import Scenario, simulate

# Metrics that depend on the machine, not on the run: left out of the rows so that rows of
# the same specs are identical.
MACHINE_METRICS = ("wall_time_s", "real_time_factor", "tau2_branch_counts")


@dataclass(frozen=True)
class RunSpec:
    """One run: scenario, controller config and labels ((name, value), ...) for its row."""
    scenario: Scenario
    controller: object
    labels: tuple = ()

    def validate(self) -> None:
        self.scenario.validate()
        if not callable(getattr(self.controller, "build", None)):
            raise ValueError(f"RunSpec.controller must have build(h_s), got {self.controller!r}")


def conditions_42_43(law) -> object:
    """Whether the law's gains satisfy DAC's sampling conditions (42)-(43); None for laws
    without adaptive gains (the baselines)."""
    check = getattr(law.gains, "sampling_condition_violations", None)
    return None if check is None else not check()


def run_one(spec: RunSpec) -> dict:
    """Simulate spec; its row: labels, then metrics (without MACHINE_METRICS), then
    satisfies_42_43 and U_norm_final (Frobenius norm of all masked U_i at the last sample,
    0 for the baselines)."""
    spec.validate()
    law = spec.controller.build(spec.scenario.h_s)
    result = simulate(spec.scenario, law)
    row = dict(spec.labels)
    row.update({k: v for k, v in result.metrics.items() if k not in MACHINE_METRICS})
    row["satisfies_42_43"] = conditions_42_43(law)
    U_last = result.U_norms[-1] if len(result.U_norms) else np.zeros(0)
    row["U_norm_final"] = float(np.linalg.norm(U_last))
    return row


def default_workers() -> int:
    return os.cpu_count() or 1


def run_all(specs, workers: int = None) -> list:
    """Rows of run_one for every spec, in the order of specs.

    workers : processes (default os.cpu_count()); 1 runs in this process.
    """
    specs = list(specs)
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    if workers == 1 or len(specs) <= 1:
        return [run_one(spec) for spec in specs]
    # Small chunks: run lengths differ by orders of magnitude (divergent runs stop early).
    chunk = max(1, len(specs) // (8 * workers))
    with ProcessPoolExecutor(max_workers=min(workers, len(specs))) as pool:
        return list(pool.map(run_one, specs, chunksize=chunk))
