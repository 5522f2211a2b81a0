"""The sweep over h and gain choices (issue #7, claims 2 and 3).

Gain choices, at each h (all with DAC's (42)-(43) check bypassed, and recorded per row):
  scaled : K_p = I/h, K_v = M_lower/h (the case study's gains, docs/equations.md §3);
  fixed  : the h = 0.05 s values K_p = 20 I 1/s, K_v = M_lower/0.05 held at every h;
  grid   : K_p = a I/h, K_v = b M_lower/h for a in kp_multiples, b in kv_multiples.
(42)-(43) read 2/h I > K_p and (2/h) M_lower > K_v, i.e. a < 2 and b < 2 on the grid.
"""
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.experiments.runner import RunSpec
from rov_adaptive_control.experiments.tables import aggregate
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.model.vehicle import PAPER_M_LOWER

ADAPTIVE_DESIGNS = ("DAC", "DAAC")
FIXED_GAINS_H_S = 0.05
H_KEYS = ("choice", "design", "h_s", "noise")
GRID_KEYS = ("design", "h_s", "noise", "kp_mult", "kv_mult")


@dataclass(frozen=True)
class SweepGrid:
    """What the sweep runs. h_values, grid_h_values in s; seeds used with noise on (noise
    off is deterministic: seed 0 only); duration_s per run, s."""
    h_values: tuple = (0.02, 0.05, 0.1, 0.2, 0.3, 0.5)
    kp_multiples: tuple = (0.25, 0.5, 1.0, 1.5, 1.9, 2.1, 2.5)
    kv_multiples: tuple = (0.25, 0.5, 1.0, 1.5, 1.9, 2.1, 2.5)
    grid_h_values: tuple = (0.05, 0.5)
    seeds: tuple = (0, 1)
    noise: tuple = (False, True)
    duration_s: float = 300.0
    path: str = "paper_mission"
    M_lower: tuple = PAPER_M_LOWER

    def validate(self) -> None:
        for name in ("h_values", "kp_multiples", "kv_multiples", "grid_h_values"):
            values = getattr(self, name)
            if not values or any(not np.isfinite(v) or v <= 0.0 for v in values):
                raise ValueError(f"SweepGrid.{name} must be non-empty and > 0, got {values!r}")
        if not self.seeds or not self.noise:
            raise ValueError(f"SweepGrid.seeds and noise must be non-empty, "
                             f"got {self.seeds!r}, {self.noise!r}")
        if not np.isfinite(self.duration_s) or self.duration_s <= 0.0:
            raise ValueError(f"SweepGrid.duration_s must be > 0, got {self.duration_s!r}")


QUICK_GRID = SweepGrid(h_values=(0.05, 0.5), kp_multiples=(1.0, 2.5), kv_multiples=(1.0,),
                       grid_h_values=(0.05,), seeds=(0,), noise=(False, True), duration_s=8.0)


def _scenarios(grid: SweepGrid, h_s: float):
    for noise in grid.noise:
        for seed in (grid.seeds if noise else (0,)):
            yield Scenario(path=grid.path, duration_s=grid.duration_s, h_s=h_s, noise=noise,
                           seed=seed)


def _config(grid: SweepGrid, design: str, K_p, K_v) -> ControllerConfig:
    return ControllerConfig(design=design, K_p=K_p, K_v=K_v, M_lower=tuple(grid.M_lower),
                            enforce_sampling_conditions=False)


def h_sweep_specs(grid: SweepGrid) -> list:
    """RunSpecs of the scaled and fixed choices at every h, both designs."""
    grid.validate()
    M_lower = np.asarray(grid.M_lower, dtype=float)
    fixed = (np.full(6, 1.0 / FIXED_GAINS_H_S), M_lower / FIXED_GAINS_H_S)
    specs = []
    for choice in ("scaled", "fixed"):
        for design in ADAPTIVE_DESIGNS:
            for h in grid.h_values:
                K_p, K_v = fixed if choice == "fixed" else (np.full(6, 1.0 / h), M_lower / h)
                for scenario in _scenarios(grid, h):
                    labels = (("choice", choice), ("design", design))
                    specs.append(RunSpec(scenario, _config(grid, design, K_p, K_v), labels))
    return specs


def gain_grid_specs(grid: SweepGrid) -> list:
    """RunSpecs of the K_p x K_v grid (multiples of I/h and M_lower/h) at grid_h_values."""
    grid.validate()
    M_lower = np.asarray(grid.M_lower, dtype=float)
    specs = []
    for design in ADAPTIVE_DESIGNS:
        for h in grid.grid_h_values:
            for a in grid.kp_multiples:
                for b in grid.kv_multiples:
                    config = _config(grid, design, np.full(6, a / h), b * M_lower / h)
                    for scenario in _scenarios(grid, h):
                        labels = (("design", design), ("kp_mult", a), ("kv_mult", b))
                        specs.append(RunSpec(scenario, config, labels))
    return specs


def summarize_h_sweep(rows: list) -> list:
    return aggregate(rows, H_KEYS)


def summarize_grid(rows: list) -> list:
    return aggregate(rows, GRID_KEYS)


def bounded_map(summary: list, design: str, h_s: float, noise: str, kp_multiples,
                kv_multiples) -> np.ndarray:
    """Bounded fraction (len(kv), len(kp)) of one design, h and noise ('on'/'off')."""
    out = np.full((len(kv_multiples), len(kp_multiples)), np.nan)
    for s in summary:
        if s["design"] == design and s["h_s"] == h_s and s["noise"] == noise:
            out[list(kv_multiples).index(s["kv_mult"]),
                list(kp_multiples).index(s["kp_mult"])] = s["bounded_fraction"]
    return out
