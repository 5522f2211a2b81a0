"""Beyond the paper's settings, at h = 0.05 s on the paper mission, noise on.

gamma : Gamma_i = gamma I for gamma in {0, 1, 1e2, 1e3, 1e4} (the paper's is 1).
tau2_rule : DAC with eq. (32) ("paper") vs always (46) ("vertex"), at the paper's gains (where
    b_bar = 0, so both take (46)) and at half of them.
m_lower : M_lower = s diag(M_n) for s in {0.5, 0.75, 1} and the paper's (60); K_v = M_lower/h
    follows it (the case study's choice, docs/equations.md §3), so this changes K_v too.
noise_scale : the measurement-noise sigmas of docs/equations.md §3 times {0.5, 1, 2}.
initial_offset : eta(0) - eta_r(0) of 0, 1 m and 3 m in x, y, z with 0.3 rad of yaw for 3 m.
baselines : PID and computed torque next to DAC and DAAC at h in {0.05, 0.2, 0.5} s.
"""
from dataclasses import dataclass, replace

import numpy as np

from rov_adaptive_control.control.baselines import BaselineConfig
from rov_adaptive_control.experiments.runner import RunSpec
from rov_adaptive_control.experiments.tables import aggregate
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.vehicle import PAPER_M_LOWER, VehicleParams

STUDY_KEYS = ("study", "value", "design")
OFFSETS = {"0": (0.0,) * 6, "1 m": (1.0, 1.0, 1.0, 0.0, 0.0, 0.0),
           "3 m, 0.3 rad": (3.0, 3.0, 3.0, 0.0, 0.0, 0.3)}


@dataclass(frozen=True)
class StudyPlan:
    """Seeds and lengths of the studies; h_s, duration_s in s."""
    seeds: tuple = (0, 1, 2)
    duration_s: float = 300.0
    h_s: float = 0.05
    gammas: tuple = (0.0, 1.0, 1e2, 1e3, 1e4)
    m_lower_scales: tuple = (0.5, 0.75, 1.0)
    noise_scales: tuple = (0.5, 1.0, 2.0)
    baseline_h_values: tuple = (0.05, 0.2, 0.5)

    def validate(self) -> None:
        if not self.seeds:
            raise ValueError(f"StudyPlan.seeds must be non-empty, got {self.seeds!r}")
        for name in ("duration_s", "h_s"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"StudyPlan.{name} must be > 0, got {value!r}")


QUICK_PLAN = StudyPlan(seeds=(0,), duration_s=8.0, gammas=(1.0, 1e3), m_lower_scales=(1.0,),
                       noise_scales=(1.0,), baseline_h_values=(0.05,))


def _specs(plan, study, value, design, config, **scenario_changes):
    base = Scenario(duration_s=plan.duration_s, h_s=plan.h_s, noise=True)
    return [RunSpec(replace(base, seed=seed, **scenario_changes), config,
                    (("study", study), ("value", value), ("design", design)))
            for seed in plan.seeds]


def study_specs(plan: StudyPlan) -> list:
    """RunSpecs of every study of the module docstring."""
    plan.validate()
    M_n = RigidBody.from_params(VehicleParams()).M_diag
    specs = []
    for design in ("DAC", "DAAC"):
        for gamma in plan.gammas:
            specs += _specs(plan, "gamma", f"{gamma:g}", design,
                            ControllerConfig(design=design, gamma=gamma))
        for scale in plan.m_lower_scales:
            specs += _specs(plan, "m_lower", f"{scale:g} M_n", design,
                            ControllerConfig(design=design, M_lower=tuple(scale * M_n)))
        specs += _specs(plan, "m_lower", "paper (60)", design, ControllerConfig(design=design))
        for scale in plan.noise_scales:
            specs += _specs(plan, "noise_scale", f"{scale:g}", design,
                            ControllerConfig(design=design), noise_scale=scale)
        for name, offset in OFFSETS.items():
            specs += _specs(plan, "initial_offset", name, design,
                            ControllerConfig(design=design), initial_offset=offset)
    # With the paper's gains b_bar = 0 and both rules give (46); half gains make them differ.
    M_lower = np.asarray(PAPER_M_LOWER)
    for gains_name, K_p, K_v in (("paper gains", None, None),
                                 ("half gains", np.full(6, 0.5 / plan.h_s), 0.5 * M_lower / plan.h_s)):
        for rule in ("paper", "vertex"):
            specs += _specs(plan, "tau2_rule", f"{rule}, {gains_name}", "DAC",
                            ControllerConfig(tau2_rule=rule, K_p=K_p, K_v=K_v))
    for h in plan.baseline_h_values:
        controllers = {"DAC": ControllerConfig(design="DAC", enforce_sampling_conditions=False),
                       "DAAC": ControllerConfig(design="DAAC"),
                       "PID": BaselineConfig(design="PID"), "CT": BaselineConfig(design="CT")}
        for design, config in controllers.items():
            specs += _specs(replace(plan, h_s=h), "baselines", f"h = {h:g} s", design, config)
    return specs


def summarize_studies(rows: list) -> list:
    return aggregate(rows, STUDY_KEYS)
