"""Offline closed-loop simulation: plant, measurement, reference and control law in lock-step.

The ROS nodes run the same objects in the same order, sample by sample:
  1. the plant's true state at t_n is measured (noise drawn, eta then nu),
  2. the law computes tau_n from the measurement and the references at t_n and t_(n+1),
  3. the plant integrates to t_(n+1) with tau_n held (ZOH).
"""
import time
from dataclasses import dataclass, field

import numpy as np

from rov_adaptive_control.gains import DAAC_BLOCKS, DAC_BLOCKS, make_gains
from rov_adaptive_control.kinematics import GimbalLockError, J_inv, pose_error
from rov_adaptive_control.laws import DESIGNS, AdaptiveLaw, make_law
from rov_adaptive_control.metrics import error_norms, is_bounded, summarize
from rov_adaptive_control.reference import make_path
from rov_adaptive_control.robust_adaptation import NO_ROBUST, RobustAdaptation
from rov_plant_sim.parameters import (PAPER_M_LOWER, NoiseParams, PlantParams, VehicleParams,
                                      paper_mass_events)
from rov_plant_sim.plant import PlantSimulator

# Steady-state window: from this long after the last mass event (the note, 'Metrics').
STEADY_STATE_DELAY_S = 50.0


@dataclass(frozen=True)
class Scenario:
    """What the vehicle is asked to do and under which conditions.

    initial_offset : (6,) eta(0) - eta_r(0), m and rad. noise_scale multiplies the note's
    sigmas. mass_events : whether the payload steps of Section V happen (at the path's
    event times).
    """
    path: str = "paper_mission"
    duration_s: float = 300.0
    h_s: float = 0.05
    substeps: int = 10
    noise: bool = False
    noise_scale: float = 1.0
    seed: int = 0
    mass_events: bool = True
    initial_offset: tuple = (0.0,) * 6
    vehicle: VehicleParams = field(default_factory=VehicleParams)

    def validate(self) -> None:
        for name in ("duration_s", "h_s"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"Scenario.{name} must be finite and > 0, got {value!r}")
        if len(self.initial_offset) != 6 or not np.all(np.isfinite(self.initial_offset)):
            raise ValueError(f"Scenario.initial_offset must be 6 finite numbers, "
                             f"got {self.initial_offset!r}")

    @property
    def steps(self) -> int:
        return int(round(self.duration_s / self.h_s))


@dataclass(frozen=True)
class ControllerConfig:
    """Which law, with which gains. None means the note's choice scaled to h:
    K_p = I/h, K_v = M_lower/h (6-vectors or 6x6); gamma is a scalar, 15/16 scalars or
    a (n_blocks, 6, 6) array. robust : projection / leakage / dead zone of the estimate
    update (robust_adaptation.py); the default is off, the paper's law."""
    design: str = "DAC"
    K_p: object = None
    K_v: object = None
    M_lower: tuple = PAPER_M_LOWER
    gamma: object = 1.0
    tau2_rule: str = "paper"
    enforce_sampling_conditions: bool = True
    robust: RobustAdaptation = NO_ROBUST

    def build(self, h_s: float, U0=None) -> AdaptiveLaw:
        """The law for sampling period h_s; raises ValueError on invalid gains."""
        if self.design not in DESIGNS:
            raise ValueError(f"design must be one of {DESIGNS}, got {self.design!r}")
        M_lower = np.asarray(self.M_lower, dtype=float)
        K_p = np.full(6, 1.0 / h_s) if self.K_p is None else self.K_p
        K_v = (M_lower if M_lower.ndim == 2 else np.diag(M_lower)) / h_s \
            if self.K_v is None else self.K_v
        n_blocks = DAC_BLOCKS if self.design == "DAC" else DAAC_BLOCKS
        gains = make_gains(h_s, K_p, K_v, M_lower, self.gamma, n_blocks, self.tau2_rule)
        if self.design == "DAC":
            return make_law("DAC", gains, U0=U0,
                            enforce_sampling_conditions=self.enforce_sampling_conditions,
                            robust=self.robust)
        return make_law("DAAC", gains, U0=U0, robust=self.robust)


def plant_params(scenario: Scenario, path) -> PlantParams:
    """The plant of a scenario: the vehicle, its mass events and noise."""
    events = paper_mass_events(*path.mass_event_times_s) \
        if scenario.mass_events and len(path.mass_event_times_s) == 2 else ()
    noise = NoiseParams(enabled=scenario.noise).scaled(scenario.noise_scale)
    return PlantParams(scenario.vehicle, events, noise, scenario.substeps)


def steady_state_start_s(scenario: Scenario, path) -> float:
    """Start of the steady-state window: 50 s after the last mass event, else mid-run."""
    if path.mass_event_times_s:
        return max(path.mass_event_times_s) + STEADY_STATE_DELAY_S
    return 0.5 * scenario.duration_s


@dataclass
class SimulationResult:
    """Time series (steps, ...) sampled at t_n, true states; and the summary metrics."""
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


def simulate(scenario: Scenario, law: AdaptiveLaw, progress=None) -> SimulationResult:
    """Run the closed loop for scenario.steps samples; stop early once it is unbounded.

    progress : optional callable(n_done, n_total), called every 100 samples.
    """
    scenario.validate()
    path = make_path(scenario.path)
    h = scenario.h_s
    ref = path.sample(0.0)
    plant = PlantSimulator(plant_params(scenario, path), h,
                           ref.eta_r + np.asarray(scenario.initial_offset), seed=scenario.seed)
    law.reset()
    n_total = scenario.steps
    series = {k: np.full((n_total, w), np.nan) for k, w in
              (("eta", 6), ("nu", 6), ("eta_r", 6), ("v_r", 6), ("eta_err", 6),
               ("nu_err", 6), ("tau", 6), ("U_norms", law.n_blocks))}
    branches = []
    diverged_at = None
    wall_start = time.perf_counter()
    n_done = 0
    for n in range(n_total):
        t_n = n * h
        ref_next = path.sample((n + 1) * h)
        eta_err = pose_error(plant.eta, ref.eta_r)
        try:
            v_ref_true = J_inv(plant.eta) @ (ref.eta_r_dot - law.gains.K_p @ eta_err)
            eta_m, nu_m = plant.measure()
            tau = law.step(t_n, eta_m, nu_m, ref, ref_next)
            row = (plant.eta, plant.nu, ref.eta_r, ref.v_r, eta_err, plant.nu - v_ref_true, tau,
                   law.last.U_norms)
            if not (is_bounded(eta_err, row[5]) and np.all(np.isfinite(tau))):
                raise FloatingPointError(f"unbounded at t = {t_n:g} s")
            for key, value in zip(series, row):
                series[key][n] = value
            branches.append(law.last.tau2_branch)
            plant.step(tau)
        except (GimbalLockError, FloatingPointError, ValueError):
            diverged_at = t_n
            break
        n_done = n + 1
        ref = ref_next
        if progress is not None and n_done % 100 == 0:
            progress(n_done, n_total)
    wall = time.perf_counter() - wall_start
    if progress is not None:
        progress(n_done, n_total)

    t = np.arange(n_done) * h
    kept = {k: v[:n_done] for k, v in series.items()}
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
    }
    return SimulationResult(t, kept["eta"], kept["nu"], kept["eta_r"], kept["v_r"],
                            kept["eta_err"], kept["nu_err"], kept["tau"], kept["U_norms"],
                            branches, metrics, tuple(path.mass_event_times_s))
