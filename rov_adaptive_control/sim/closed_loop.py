"""Offline closed-loop simulation: plant, measurement, reference and control law in lock-step.

The ROS nodes run the same objects in the same order, sample by sample:
  1. the plant's true state at t_n is measured (noise drawn, eta then nu),
  2. the law computes tau_n from the measurement and the references at t_n and t_(n+1),
     through the controller's safety supervisor (control/supervisor.py, Supervisor.control,
     the rules of the law's output: the input rules concern messages): tau_n is clamped to
     +-tau_max and the clamped wrench is p_bar's tau_(n-1) at the next step,
  3. the plant integrates to t_(n+1) with the applied tau_n held (ZOH); with thrusters
     (Scenario.thrusters), the controller's process allocates tau_n to the thrusters
     (control/allocation.py), the plant takes the forces through the thrusters' dynamics,
     and the wrench it applied over the sample is p_bar's tau_(n-1) at the next step
     (applied_wrench=True); a thruster found failed from the residual is left out.
A failsafe trip of the supervisor (the law failed, gave a non-finite wrench or estimates, or
an estimate block ran away) ends the run at that sample, counted as its divergence: the node
sends zero wrenches from there on.
"""
import time
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.control.allocation import AllocationLoop
from rov_adaptive_control.control.laws import AdaptiveLaw
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.control.supervisor import CONTROL, Supervisor
from rov_adaptive_control.model.kinematics import (
    GimbalLockError, body_velocities, gimbal_locked, matvec_many, wrap_angle)
from rov_adaptive_control.sim.metrics import bounded_rows, error_norms, summarize
from rov_adaptive_control.sim.plant import PlantSimulator
from rov_adaptive_control.sim.scenario import (Scenario, plant_simulator, scenario_path,
                                               steady_state_start_s)

PROGRESS_EVERY = 100
# Samples per bounded check: a divergent run steps at most this many samples too far
# (they are dropped). A divisor of PROGRESS_EVERY, so progress sees checked counts.
CHECK_EVERY = 50


@dataclass
class SimulationResult:
    """Time series (steps, ...) sampled at t_n, true states; tau is the applied (clamped)
    wrench; and the summary metrics."""
    t_s: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    eta_r: np.ndarray
    v_r: np.ndarray
    eta_err: np.ndarray
    nu_err: np.ndarray
    tau: np.ndarray
    U_norms: np.ndarray
    tau2_branch: list
    metrics: dict
    mass_event_times_s: tuple
    failsafe: str = None    # why the supervisor tripped (which ended the run), else None
    tau_applied: np.ndarray = None  # (steps, 6) the wrench the plant applied over each sample


def true_state_errors(eta: np.ndarray, nu: np.ndarray, eta_r: np.ndarray,
                      eta_r_dot: np.ndarray, K_p: np.ndarray) -> tuple:
    """eta~ (N, 6) (paper eq. (19), angles wrapped), nu~ = nu - v_ref (N, 6) with
    v_ref = J^-1(eta) (eta_r_dot - K_p eta~) (tracking.py), and (N,) bool where J^-1(eta) is
    gimbal-locked; from true poses eta (N, 6) NED, velocities nu (N, 6) FRD, references
    eta_r, eta_r_dot (N, 6) and K_p (6, 6) 1/s.

    Row n has the numbers of pose_error and J_inv at sample n (kinematics.J_inv_many).
    """
    eta_err = eta - eta_r
    eta_err[:, 3:] = wrap_angle(eta_err[:, 3:])
    v_ref = body_velocities(eta, eta_r_dot - matvec_many(K_p, eta_err))
    return eta_err, nu - v_ref, gimbal_locked(eta[:, 4])


def _first_unbounded(series: dict, references, K_p: np.ndarray, start: int, stop: int) -> int:
    """Fill eta_err and nu_err of samples [start, stop); the first of them that is unbounded
    (errors, tau, or J^-1 of the pose undefined), else stop."""
    rows = slice(start, stop)
    with np.errstate(all="ignore"):  # rows past a divergence are thrown away, NaN or not
        eta_err, nu_err, locked = true_state_errors(
            series["eta"][rows], series["nu"][rows], references.eta_r[rows],
            references.eta_r_dot[rows], K_p)
    series["eta_err"][rows], series["nu_err"][rows] = eta_err, nu_err
    ok = bounded_rows(eta_err, nu_err) & np.all(np.isfinite(series["tau"][rows]), axis=1) \
        & ~locked
    return start + int(np.argmin(ok)) if not np.all(ok) else stop


def simulate(scenario: Scenario, law: AdaptiveLaw, progress=None,
             limits: SafetyLimits = SafetyLimits(), applied_wrench: bool = True
             ) -> SimulationResult:
    """Run the closed loop for scenario.steps samples; stop early once it is unbounded or
    the supervisor's failsafe trips.

    limits : the supervisor's SafetyLimits; offline only tau_max (saturation) and
    max_estimate_deviation act (the input and timeout rules concern messages).
    progress : optional callable(n_done, n_total), called every PROGRESS_EVERY samples.
    applied_wrench : with thrusters, p_bar's tau_(n-1) is the wrench the plant applied over
    sample n-1 (else the commanded, clamped one).
    The true-state errors are checked every CHECK_EVERY samples in one array pass; the
    samples a divergent run takes past its first unbounded one are dropped, so the result
    is that of a check at every sample.
    """
    scenario.validate()
    path = scenario_path(scenario)
    h = scenario.h_s
    n_total = scenario.steps
    wall_start = time.perf_counter()
    references = path.sample_many(np.arange(n_total + 1) * h)
    ref = references.sample(0)
    plant = plant_simulator(scenario, path)
    law.reset()
    supervisor = Supervisor(law, h, limits)
    thruster_loop = AllocationLoop(plant.params.thrusters, h) if scenario.thrusters else None
    thruster_saturated = []
    series = {k: np.full((n_total, w), np.nan) for k, w in
              (("eta", 6), ("nu", 6), ("eta_err", 6), ("nu_err", 6), ("tau", 6),
               ("tau_applied", 6),
               ("U_norms", law.n_blocks))}
    saturated = []                      # samples whose wrench was clamped
    branches = []
    diverged_at = None
    n_done = 0
    # A block's rows, written into series after it: each a new array per sample, never
    # written to afterwards (the plant's state, the law's outputs).
    kept_names = ("eta", "nu", "tau", "U_norms", "tau_applied")
    while n_done < n_total and diverged_at is None:
        block_end = min(n_done + CHECK_EVERY, n_total)
        n = n_done
        block = tuple([] for _ in kept_names)
        eta_rows, nu_rows, tau_rows, U_norm_rows, tau_applied_rows = block
        try:
            while n < block_end:
                ref_next = references.sample(n + 1)
                eta_m, nu_m = plant.measure()
                answer = supervisor.control(n, eta_m, nu_m, ref, ref_next)
                if answer.kind != CONTROL:
                    break               # the failsafe tripped: sample n is not controlled
                eta_rows.append(plant.eta)
                nu_rows.append(plant.nu)
                tau_rows.append(answer.tau)
                U_norm_rows.append(answer.step.U_norms)
                if answer.saturated:
                    saturated.append(n)
                branches.append(answer.step.tau2_branch)
                if thruster_loop is None:
                    plant.step(answer.tau)
                else:           # allocated in the controller's process
                    allocation = thruster_loop.command(n, answer.tau)
                    if allocation.scale < 1.0:
                        thruster_saturated.append(n)
                    plant.step_forces(allocation.f)
                    if applied_wrench:
                        law.set_applied_tau(plant.applied_wrench)
                    thruster_loop.applied(n, plant.applied_wrench)
                tau_applied_rows.append(plant.applied_wrench)
                ref = ref_next
                n += 1
        except (GimbalLockError, FloatingPointError, ValueError):
            pass  # sample n failed; the check below may find an earlier one unbounded
        for name, rows in zip(kept_names, block):
            if rows:    # samples n_done .. n_done + len(rows) - 1 (tau_applied: the stepped)
                series[name][n_done:n_done + len(rows)] = rows
        n_bounded = _first_unbounded(series, references, law.gains.K_p, n_done, n)
        if n_bounded < block_end:
            diverged_at = n_bounded * h
        if progress is not None and n_bounded > n_done and n_bounded % PROGRESS_EVERY == 0:
            progress(n_bounded, n_total)
        n_done = n_bounded
    wall = time.perf_counter() - wall_start
    if progress is not None:
        progress(n_done, n_total)

    t = np.arange(n_done) * h
    kept = {k: v[:n_done] for k, v in series.items()}
    kept["eta_r"], kept["v_r"] = (np.array(a[:n_done]) for a in (references.eta_r,
                                                                  references.v_r))
    branches = branches[:n_done]
    norms = error_norms(kept["eta_err"], kept["nu_err"], kept["nu"] - kept["v_r"])
    metrics = {
        "design": law.design,
        "path": scenario.path,
        "h_s": h,
        "duration_s": scenario.duration_s,
        "seed": scenario.seed,
        "noise": "on" if scenario.noise else "off",
        "noise_scale": scenario.noise_scale,
        "mass_events": scenario.mass_events,
        "bounded": diverged_at is None,
        "diverged_at_s": diverged_at,
        "ss_start_s": steady_state_start_s(scenario, path),
        **summarize(t, norms, steady_state_start_s(scenario, path)),
        "steps": n_done,
        "wall_time_s": wall,
        "real_time_factor": (n_done * h / wall) if wall > 0 else float("inf"),
        "tau2_branch_counts": {b: branches.count(b) for b in sorted(set(branches))},
        "saturated_samples": sum(1 for n in saturated if n < n_done),
    }
    if thruster_loop is not None:
        metrics["thrusters"] = True
        metrics["thruster_saturated_samples"] = sum(1 for n in thruster_saturated if n < n_done)
        metrics["thruster_failures_found"] = [list(f) for f in thruster_loop.found]
    return SimulationResult(t, kept["eta"], kept["nu"], kept["eta_r"], kept["v_r"],
                            kept["eta_err"], kept["nu_err"], kept["tau"], kept["U_norms"],
                            branches, metrics, tuple(path.mass_event_times_s),
                            supervisor.failsafe, kept["tau_applied"])
