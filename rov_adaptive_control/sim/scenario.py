"""A scenario: what the vehicle is asked to do, and the plant it is done with.

ROS-free and control-free: the plant node builds its plant from it as the offline simulator
does.
"""
from dataclasses import dataclass, field

import numpy as np

from rov_adaptive_control.model.vehicle import NoiseParams, PlantParams
from rov_adaptive_control.model.vehicle_file import DEFAULT_VEHICLE, load_vehicle
from rov_adaptive_control.sim.current import CurrentParams
from rov_adaptive_control.sim.plant import PlantSimulator
from rov_adaptive_control.sim.reference import ReferencePath, check_path_source, make_path

# Steady-state window: from this long after the last mass event (docs/equations.md, Metrics).
STEADY_STATE_DELAY_S = 50.0


@dataclass(frozen=True)
class Scenario:
    """What the vehicle is asked to do and under which conditions.

    initial_offset : (6,) eta(0) - eta_r(0), m and rad. noise_scale multiplies the case
    study's sigmas (NoiseParams). vehicle : the vehicle file's name (config/vehicles/) or
    path (model/vehicle_file.py). mass_events : whether the vehicle's payload events happen
    (the paper ROV's at the path's event times). substeps and noise default to PlantParams'
    and NoiseParams'. thrusters : the plant takes the vehicle's thruster forces through their
    first-order dynamics and the controller allocates its wrench to them (needs a vehicle
    file with thrusters); thruster_failures : ((name, t_s), ...) a thruster's force is zero
    from t_s on (with thrusters).
    path_scale, path_speed_mps : the path's size factor and speed (m/s; None: the path's
    own), sim.reference.make_path; scenario_path makes the path. waypoints_file : the YAML
    waypoints file of path "waypoints" (sim/reference/waypoints.py), "" for the others.
    current : the ocean current (sim.current; default none); the controller is not told.
    attitude : "euler", "quaternion" or None (the vehicle's default_attitude), as
    PlantSimulator takes it.
    These defaults are also the plant_sim node's (rov_adaptive_control.parameters.plant).
    """
    path: str = "paper_mission"
    duration_s: float = 300.0
    h_s: float = 0.05
    substeps: int = PlantParams.substeps
    noise: bool = NoiseParams.enabled
    noise_scale: float = 1.0
    seed: int = 0
    mass_events: bool = True
    initial_offset: tuple = (0.0,) * 6
    vehicle: str = DEFAULT_VEHICLE
    thrusters: bool = False
    thruster_failures: tuple = ()
    current: CurrentParams = field(default_factory=CurrentParams)
    attitude: str = None
    path_scale: float = 1.0
    path_speed_mps: float = None
    waypoints_file: str = ""

    def validate(self) -> None:
        check_path_source(self.path, self.waypoints_file)
        description = load_vehicle(self.vehicle)  # a bad or unknown file: ValueError
        if self.thrusters and description.thrusters is None:
            raise ValueError(f"Scenario.thrusters needs a vehicle with thrusters; "
                             f"{self.vehicle!r} has none")
        if self.thruster_failures and not self.thrusters:
            raise ValueError("Scenario.thruster_failures needs thrusters = True")
        self.current.validate()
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


def plant_params(scenario: Scenario, path) -> PlantParams:
    """The plant of a scenario: the vehicle file's vehicle and payload events (at the path's
    mass-event times where the file ties them to the path), and the noise."""
    description = load_vehicle(scenario.vehicle)
    events = description.mass_events(path.mass_event_times_s) if scenario.mass_events else ()
    noise = NoiseParams(enabled=scenario.noise).scaled(scenario.noise_scale)
    if not scenario.thrusters:
        return PlantParams(description.vehicle, events, noise, scenario.substeps)
    return PlantParams(description.vehicle, events, noise, scenario.substeps,
                       description.thrusters, tuple(scenario.thruster_failures))


def scenario_path(scenario: Scenario) -> ReferencePath:
    """The scenario's reference path, scaled and timed (make_path's scale and speed_mps)."""
    return make_path(scenario.path, scenario.path_scale, scenario.path_speed_mps,
                     scenario.waypoints_file)


def plant_simulator(scenario: Scenario, path) -> PlantSimulator:
    """The scenario's plant, at eta_r(0) + initial_offset of path (a ReferencePath), at rest:
    what rov-sim and the plant_sim node both fly."""
    return PlantSimulator(plant_params(scenario, path), scenario.h_s,
                          path.sample(0.0).eta_r + np.asarray(scenario.initial_offset),
                          seed=scenario.seed, current=scenario.current,
                          attitude=scenario.attitude)


def steady_state_start_s(scenario: Scenario, path) -> float:
    """Start of the steady-state window: 50 s after the last mass event, else mid-run."""
    if path.mass_event_times_s:
        return max(path.mass_event_times_s) + STEADY_STATE_DELAY_S
    return 0.5 * scenario.duration_s
