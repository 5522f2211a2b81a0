"""Run many closed-loop simulations, serially, in a process pool or on a Dask cluster, with
identical results.

A RunSpec is a scenario, a controller configuration (control.config.ControllerConfig or
baselines.BaselineConfig: anything with build(h_s) -> law), labels copied into its row and,
optionally, the supervisor's SafetyLimits (e.g. tau_max capped at the thrusters' bound).
Every run is seeded by its scenario, so the rows depend only on the specs, never on the
number of workers, on where they run or on the order in which they finish.

Dask (the optional extra 'dask': dask and distributed) is imported only when a scheduler
address is given, to run_all or through the dask_scheduler context.

The process pool is started at the first pooled run_all and kept for the next ones (a
report runs several batches): its workers are forked from this process as it was then.
"""
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.sim.closed_loop import simulate

# Metrics that depend on the machine, not on the run: left out of the rows so that rows of
# the same specs are identical.
MACHINE_METRICS = ("wall_time_s", "real_time_factor", "tau2_branch_counts")


@dataclass(frozen=True)
class RunSpec:
    """One run: scenario, controller config, labels ((name, value), ...) for its row and
    the supervisor's limits (simulate's default SafetyLimits() when None)."""
    scenario: Scenario
    controller: object
    labels: tuple = ()
    limits: SafetyLimits = None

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
    result = simulate(spec.scenario, law,
                      limits=SafetyLimits() if spec.limits is None else spec.limits)
    row = dict(spec.labels)
    row.update({k: v for k, v in result.metrics.items() if k not in MACHINE_METRICS})
    row["satisfies_42_43"] = conditions_42_43(law)
    U_last = result.U_norms[-1] if len(result.U_norms) else np.zeros(0)
    row["U_norm_final"] = float(np.linalg.norm(U_last))
    return row


# The scheduler run_all uses when none is passed; set by dask_scheduler.
_default_scheduler = None


@contextmanager
def dask_scheduler(address):
    """Within the block, run_all runs on the Dask scheduler at address ('tcp://host:port');
    None keeps the process pool. For callers that reach run_all through other modules
    (report.write_sweep, build_report)."""
    global _default_scheduler
    previous, _default_scheduler = _default_scheduler, address
    try:
        yield
    finally:
        _default_scheduler = previous


def run_on_dask(specs: list, address: str) -> list:
    """Rows of run_one for every spec, computed by the workers of a distributed cluster."""
    from distributed import Client

    with Client(address) as client:
        # pure=False: two equal specs are still two runs, as in the pool.
        futures = client.map(run_one, specs, pure=False)
        return client.gather(futures)


def default_workers() -> int:
    return os.cpu_count() or 1


# How worker processes start: from a fork server (a clean process without threads), not
# by forking the caller, whose threads (a Dask client's, an executor's) may hold a lock at
# the fork that the child then waits for forever (a pooled run that never returns).
_WORKER_START = multiprocessing.get_context(
    "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn")

# The pool of the last pooled run_all, and its number of workers.
_pool, _pool_workers = None, 0


def shutdown_pool() -> None:
    """Stop the kept worker processes; the next pooled run_all starts new ones. (At exit
    concurrent.futures stops them itself.)"""
    global _pool, _pool_workers
    if _pool is not None:
        _pool.shutdown(wait=True, cancel_futures=True)
    _pool, _pool_workers = None, 0


def _executor(workers: int) -> ProcessPoolExecutor:
    global _pool, _pool_workers
    if _pool is None or _pool_workers != workers:
        shutdown_pool()
        _pool, _pool_workers = ProcessPoolExecutor(max_workers=workers,
                                                   mp_context=_WORKER_START), workers
    return _pool


def _run_on_pool(specs: list, workers: int) -> list:
    # One spec per task, longest first: run lengths differ by orders of magnitude (h from
    # 0.02 to 0.5 s, divergent runs stop early), so the batch ends when the last long run
    # does, and chunks or a short-first order would leave a worker idle meanwhile. A row
    # is a small dict: the series stay in the worker.
    order = sorted(range(len(specs)), key=lambda i: -specs[i].scenario.steps)
    pool = _executor(workers)
    futures = {i: pool.submit(run_one, specs[i]) for i in order}
    try:
        return [futures[i].result() for i in range(len(specs))]
    except BaseException:
        # Leave the kept pool idle for the next batch, as a pool closed here would be.
        for future in futures.values():
            future.cancel()
        raise


def run_all(specs, workers: int = None, scheduler: str = None) -> list:
    """Rows of run_one for every spec, in the order of specs.

    workers : processes (default os.cpu_count()); 1 runs in this process.
    scheduler : address of a Dask distributed scheduler (default: the one of an enclosing
    dask_scheduler block, else none); when set, the cluster's workers run the specs and
    `workers` is not used.
    """
    specs = list(specs)
    scheduler = _default_scheduler if scheduler is None else scheduler
    if scheduler is not None:
        return run_on_dask(specs, scheduler)
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    if workers == 1 or len(specs) <= 1:
        return [run_one(spec) for spec in specs]
    try:
        return _run_on_pool(specs, workers)
    except BrokenProcessPool:
        # A worker died (killed, out of memory): once more on a new pool.
        shutdown_pool()
        return _run_on_pool(specs, workers)
