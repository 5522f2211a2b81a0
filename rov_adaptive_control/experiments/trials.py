"""`rov-sim trials`: DAC, DAAC, PID and computed torque on a vehicle with thrusters (the
BlueROV2 Heavy by default), over N noise seeds, in five configurations:

  wrench            the wrench applied as is (no thruster model, tau_max not capped), no current
  current           the same, in the ocean current CURRENT
  thrusters         allocation in the controller's process, the thrusters' limits and
                    first-order dynamics in the plant, tau_max capped at their wrench bound
  thrusters+current both
  thruster failure  thrusters, no current, one thruster's force zero from mid-run on (found
                    from the allocation's residual, the rest take its share)

on the paper mission scaled to the vehicle (make_path's scale and speed), noise on; DAC and
DAAC with the vehicle file's defaults (its controller.K_p, else I/h; K_v = M_lower/h) and
Gamma = gamma I. And a gains study: DAC and DAAC over Gamma = gamma I and gain pairs
(a_p, a_v) (K_p = a_p I/h, K_v = a_v M_lower/h) in the thrusters+current configuration,
fewer seeds.

Per configuration and design the table gives the bounded fraction and, over the bounded
runs, the mean RMS and the largest max position and attitude error and the mean saturation
time (samples whose wrench the actuators could not give, times h: with thrusters, the
allocation had to scale the wrench down; without, the supervisor clamped it at tau_max).
Everything is computed from the rows of runner.run_all (trial_rows.csv), written next to it.
"""
import math
import subprocess
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from rov_adaptive_control.control.baselines import BaselineConfig
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.experiments.runner import RunSpec, run_all
from rov_adaptive_control.experiments.tables import (finite, group_rows, markdown_table,
                                                     write_csv)
from rov_adaptive_control.model.thrusters import capped
from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.sim.current import CurrentParams
from rov_adaptive_control.sim.reference import SMALL_VEHICLE_SCALE, SMALL_VEHICLE_SPEED_MPS
from rov_adaptive_control.sim.scenario import Scenario

TRIAL_DESIGNS = ("DAC", "DAAC", "PID", "CT")
CONFIGURATIONS = ("wrench", "current", "thrusters", "thrusters+current", "thruster failure")
# 0.2 m/s north, 0.1 m/s east, with a Gauss-Markov part (bench/bluerov2_bench.py's current).
CURRENT = CurrentParams(mean_mps=(0.2, 0.1, 0.0), sigma_mps=(0.05, 0.05, 0.01),
                        time_constant_s=60.0)
TABLE_COLUMNS = ("configuration", "design", "runs", "bounded_fraction", "rms_pos_m",
                 "max_pos_m", "rms_att_rad", "max_att_rad", "saturation_s",
                 "first_divergence_s")
TABLE_HEADERS = ("configuration", "design", "runs", "bounded", "RMS pos [m]", "max pos [m]",
                 "RMS att [rad]", "max att [rad]", "saturated [s]", "first divergence [s]")
GAINS_COLUMNS = ("design", "a_p", "a_v", "gamma", "runs", "bounded_fraction", "rms_pos_m",
                 "max_pos_m", "rms_att_rad", "saturation_s", "first_divergence_s")
GAINS_HEADERS = ("design", "a_p", "a_v", "gamma", "runs", "bounded", "RMS pos [m]", "max pos [m]",
                 "RMS att [rad]", "saturated [s]", "first divergence [s]")


@dataclass(frozen=True)
class TrialPlan:
    """What `rov-sim trials` runs.

    vehicle : a vehicle file with thrusters. seeds : the noise seeds of the main table.
    duration_s, h_s : run length and sampling period, s. path, path_scale, path_speed_mps :
    the reference path (sim.reference.make_path). failed_thruster : the thruster whose force
    is zero from failure_fraction * duration_s on. gamma : Gamma = gamma I of DAC and DAAC
    in the main table (their K_p, K_v, M_lower: the vehicle file's defaults).
    gains_seeds, gains_pairs ((a_p, a_v), ...: K_p = a_p I/h, K_v = a_v M_lower/h),
    gains_gammas : the gains study's seeds and grid.
    timeline_seed : the seed of the time-series figure (thruster failure).
    """
    vehicle: str = "bluerov2_heavy"
    seeds: tuple = tuple(range(20))
    duration_s: float = 90.0
    h_s: float = 0.05
    path: str = "paper_mission"
    path_scale: float = SMALL_VEHICLE_SCALE
    path_speed_mps: float = SMALL_VEHICLE_SPEED_MPS
    failed_thruster: str = "T3"
    failure_fraction: float = 0.5
    gamma: float = 0.1
    gains_seeds: tuple = tuple(range(3))
    gains_pairs: tuple = ((1.0, 1.0), (0.2, 1.0), (0.5, 0.5), (0.25, 0.25))
    gains_gammas: tuple = (0.0, 0.01, 0.1, 1.0)
    timeline_seed: int = 0

    def validate(self) -> None:
        description = load_vehicle(self.vehicle)
        if description.thrusters is None:
            raise ValueError(f"TrialPlan.vehicle must have thrusters, {self.vehicle!r} has none")
        names = description.thrusters.names
        if self.failed_thruster not in names:
            raise ValueError(f"TrialPlan.failed_thruster must be one of {list(names)}, "
                             f"got {self.failed_thruster!r}")
        if not self.seeds:
            raise ValueError(f"TrialPlan.seeds must be non-empty, got {self.seeds!r}")
        for name in ("duration_s", "h_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"TrialPlan.{name} must be finite and > 0, got {value!r}")
        if not 0.0 < self.failure_fraction < 1.0:
            raise ValueError(f"TrialPlan.failure_fraction must be in (0, 1), "
                             f"got {self.failure_fraction!r}")


QUICK_PLAN = TrialPlan(seeds=(0, 1), duration_s=6.0, gains_seeds=(0,),
                       gains_pairs=((0.2, 1.0),), gains_gammas=(0.1, 1.0))


def scenario_of(plan: TrialPlan, configuration: str, seed: int) -> Scenario:
    """The plan's Scenario for one configuration (CONFIGURATIONS) and seed, noise on."""
    base = Scenario(vehicle=plan.vehicle, path=plan.path, path_scale=plan.path_scale,
                    path_speed_mps=plan.path_speed_mps, duration_s=plan.duration_s,
                    h_s=plan.h_s, noise=True, seed=int(seed))
    failure = ((plan.failed_thruster, plan.failure_fraction * plan.duration_s),)
    changes = {"wrench": {}, "current": dict(current=CURRENT),
               "thrusters": dict(thrusters=True),
               "thrusters+current": dict(thrusters=True, current=CURRENT),
               "thruster failure": dict(thrusters=True, thruster_failures=failure)}
    if configuration not in changes:
        raise ValueError(f"configuration must be one of {CONFIGURATIONS}, got {configuration!r}")
    return replace(base, **changes[configuration])


def limits_of(scenario: Scenario) -> SafetyLimits:
    """The supervisor's limits: with thrusters tau_max is capped at the wrench they can give
    (as the adaptive_controller node caps it); without, the node's default."""
    if not scenario.thrusters:
        return SafetyLimits()
    bound = load_vehicle(scenario.vehicle).wrench_bound()
    return SafetyLimits(tau_max=capped(SafetyLimits().tau_max, bound))


def adaptive_config(plan: TrialPlan, design: str, a_p, a_v: float, gamma: float):
    """DAC or DAAC with K_p = a_p I/h (a_p None: the vehicle file's controller.K_p, else
    I/h), K_v = a_v M_lower/h, Gamma = gamma I, the file's M_lower."""
    description = load_vehicle(plan.vehicle)
    M_lower = np.asarray(description.M_lower, dtype=float)
    if a_p is not None:
        K_p = np.full(6, a_p / plan.h_s)
    else:
        K_p = None if description.K_p is None else np.asarray(description.K_p, dtype=float)
    return ControllerConfig(design, K_p=K_p, K_v=np.diag(a_v * M_lower / plan.h_s),
                            M_lower=tuple(M_lower), gamma=gamma)


def controllers(plan: TrialPlan) -> dict:
    """design -> config of the main table. The baselines on the vehicle's own model: PID
    with BaselineConfig's loop frequencies and an integral bounded by half the thrusters'
    wrench bound; CT with its default K_p = 0.5 I/h, K_v = 0.5 M_n/h."""
    description = load_vehicle(plan.vehicle)
    half_bound = tuple(0.5 * float(b) for b in description.wrench_bound())
    return {"DAC": adaptive_config(plan, "DAC", None, 1.0, plan.gamma),
            "DAAC": adaptive_config(plan, "DAAC", None, 1.0, plan.gamma),
            "PID": BaselineConfig("PID", vehicle=description.vehicle,
                                  integral_limit_N=half_bound),
            "CT": BaselineConfig("CT", vehicle=description.vehicle)}


def trial_specs(plan: TrialPlan) -> list:
    """RunSpecs of the main table: every configuration x design x seed."""
    plan.validate()
    specs = []
    for configuration in CONFIGURATIONS:
        for design, config in controllers(plan).items():
            for seed in plan.seeds:
                scenario = scenario_of(plan, configuration, seed)
                specs.append(RunSpec(scenario, config, (("configuration", configuration),
                                                        ("design", design)),
                                     limits_of(scenario)))
    return specs


def gains_specs(plan: TrialPlan) -> list:
    """RunSpecs of the gains study: DAC and DAAC x (a_p, a_v) x gamma x gains seed, in the
    thrusters+current configuration."""
    plan.validate()
    specs = []
    for design in ("DAC", "DAAC"):
        for a_p, a_v in plan.gains_pairs:
            for gamma in plan.gains_gammas:
                config = adaptive_config(plan, design, a_p, a_v, gamma)
                for seed in plan.gains_seeds:
                    scenario = scenario_of(plan, "thrusters+current", seed)
                    specs.append(RunSpec(scenario, config, (("design", design),
                                                            ("a_p", a_p), ("a_v", a_v),
                                                            ("gamma", gamma)),
                                         limits_of(scenario)))
    return specs


def saturation_s(row: dict) -> float:
    """The run's saturated time, s: samples the allocation scaled down (with thrusters),
    else samples the supervisor clamped at tau_max, times h."""
    samples = row["thruster_saturated_samples"] if row.get("thrusters") \
        else row["saturated_samples"]
    return samples * row["h_s"]


def summarize(rows: list, keys: tuple) -> list:
    """One summary per distinct value of keys (first-seen order): the keys, runs,
    bounded_fraction; over the bounded runs the mean of rms_pos_m, rms_att_rad and
    saturation_s and the largest max_pos_m, max_att_rad (NaN without a bounded run);
    first_divergence_s, the earliest diverged_at_s (None when every run is bounded)."""
    out = []
    for key, members in group_rows(rows, keys).items():
        bounded = [r for r in members if r["bounded"]]
        summary = dict(zip(keys, key), runs=len(members),
                       bounded_fraction=len(bounded) / len(members))
        for name, reduce in (("rms_pos_m", np.mean), ("rms_att_rad", np.mean),
                             ("max_pos_m", np.max), ("max_att_rad", np.max)):
            values = finite(r[name] for r in bounded)
            summary[name] = float(reduce(values)) if values else float("nan")
        summary["saturation_s"] = (float(np.mean([saturation_s(r) for r in bounded]))
                                   if bounded else float("nan"))
        divergences = finite(r["diverged_at_s"] for r in members)
        summary["first_divergence_s"] = min(divergences) if divergences else None
        out.append(summary)
    return out


def _commit() -> str:
    """The checkout's commit (and '+changes' when its tree differs), or 'unknown'."""
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no", "--", "rov_adaptive_control"],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("+changes" if dirty else "")


def timeline_runs(plan: TrialPlan) -> dict:
    """design -> SimulationResult of the thruster-failure configuration at timeline_seed,
    for the time-series figure."""
    from rov_adaptive_control.sim.closed_loop import simulate

    scenario = scenario_of(plan, "thruster failure", plan.timeline_seed)
    return {design: simulate(scenario, config.build(plan.h_s), limits=limits_of(scenario))
            for design, config in controllers(plan).items()}


def _gains_text(plan: TrialPlan) -> str:
    description = load_vehicle(plan.vehicle)
    K_p = "I/h" if description.K_p is None else f"diag{tuple(description.K_p)} 1/s"
    return (f"DAC and DAAC, the vehicle file's defaults: K_p = {K_p} (controller.K_p), "
            f"K_v = M_lower/h, M_lower = {tuple(description.M_lower)}; Gamma = "
            f"{plan.gamma:g} I, U(0) = 0. PID: per DOF a critically damped loop on "
            f"the file's M (omega_n 2 rad/s translation, 4 rad/s rotation, capped at 0.2/h), "
            f"integral bounded by half the thrusters' wrench bound. CT: the file's model, "
            f"K_p = 0.5 I/h, K_v = 0.5 M/h.")


def trials_markdown(plan: TrialPlan, table: list, gains: list, command: str,
                    elapsed_s: float, commit: str) -> str:
    """trials.md: the setting, the table, the gains study, how it was made."""
    failure_t = plan.failure_fraction * plan.duration_s
    lines = [
        f"# Trials on {plan.vehicle}", "",
        f"Made by `{command}` at commit {commit} in {elapsed_s:.0f} s; every number below "
        f"comes from the runs of that call (one row per run: trial_rows.csv, gains_rows.csv).",
        "",
        f"Path: {plan.path} scaled by {plan.path_scale:g} at {plan.path_speed_mps:g} m/s, "
        f"{plan.duration_s:g} s at h = {plan.h_s:g} s, measurement noise on (docs/equations.md "
        f"§3 sigmas), seeds {plan.seeds[0]}..{plan.seeds[-1]} ({len(plan.seeds)}). Current: "
        f"{CURRENT.mean_mps} m/s NED plus Gauss-Markov sigma {CURRENT.sigma_mps} m/s, "
        f"T_c = {CURRENT.time_constant_s:g} s. Thrusters: allocation in the controller's "
        f"process, limits and first-order dynamics in the plant, tau_max capped at their "
        f"wrench bound; without them the wrench is applied as is. Thruster failure: "
        f"{plan.failed_thruster}'s force is zero from {failure_t:g} s on (no current).", "",
        f"Gains: {_gains_text(plan)}", "",
        "bounded: fraction of runs whose errors stayed finite and below 100 (sim/metrics.py) "
        "and whose supervisor did not trip its failsafe; the errors and the saturated time "
        "are over the bounded runs: RMS the mean of the runs' RMS, max the largest of their "
        "maxima, saturated the mean time during which the actuators could not give the "
        "commanded wrench (with thrusters the allocation scaled it down; without, it was "
        "clamped at tau_max). first divergence: the earliest time a run became unbounded.",
        "", markdown_table(table, TABLE_COLUMNS, TABLE_HEADERS),
        "![RMS position error per configuration](trials_rms_pos.png)", "",
        f"![Position error and wrench shortfall, thruster failure, seed {plan.timeline_seed}]"
        "(trials_failure_timeline.png)", "",
        "## Gains study", "",
        f"DAC and DAAC in the thrusters+current configuration, K_p = a_p I/h, "
        f"K_v = a_v M_lower/h, "
        f"Gamma = gamma I, seeds {plan.gains_seeds[0]}..{plan.gains_seeds[-1]} "
        f"({len(plan.gains_seeds)}), the rest as above.", "",
        markdown_table(gains, GAINS_COLUMNS, GAINS_HEADERS),
        "![Bounded fraction and RMS position error over the gains](trials_gains.png)", ""]
    return "\n".join(lines)


def write_trials(out_dir: Path, plan: TrialPlan, workers: int, command: str) -> Path:
    """Run the trials and the gains study; write trial_rows.csv, trials.csv, gains_rows.csv,
    gains.csv, trials.md and the figures into out_dir. Returns trials.md's path."""
    from rov_adaptive_control.experiments import figures

    started = time.perf_counter()
    commit = _commit()  # the code the runs are made with
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = run_all(trial_specs(plan), workers)
    gains_rows = run_all(gains_specs(plan), workers)
    table = summarize(rows, ("configuration", "design"))
    gains = summarize(gains_rows, ("design", "a_p", "a_v", "gamma"))
    for name, data in (("trial_rows.csv", rows), ("trials.csv", table),
                       ("gains_rows.csv", gains_rows), ("gains.csv", gains)):
        write_csv(out_dir / name, data)
    figures.trials_figure(out_dir / "trials_rms_pos.png", table, CONFIGURATIONS, TRIAL_DESIGNS)
    figures.failure_timeline_figure(
        out_dir / "trials_failure_timeline.png", timeline_runs(plan),
        plan.failure_fraction * plan.duration_s, plan.failed_thruster)
    figures.gains_figure(out_dir / "trials_gains.png", gains)
    path = out_dir / "trials.md"
    path.write_text(trials_markdown(plan, table, gains, command,
                                    time.perf_counter() - started, commit))
    return path
