"""The BlueROV2 Heavy with its thrusters (limits, the T200s' 0.076 s lag) and a current, flown
with the controller's defaults for the vehicle (the vehicle file's K_p and M_lower, tau_max
capped at the thrusters' wrench bound): it holds the small-vehicle mission where the thrust
suffices and stays bounded where it does not (docs/vehicles.md, 'Gains for a new vehicle').

With the law's own K_p = I/h (a pose loop of one sample) the thruster lag of 1.5 h made these
runs oscillate into the thrust limits and diverge within 7-21 s."""
import numpy as np
import pytest

from rov_adaptive_control.cli.sim import vehicle_limits
from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.parameters.controller import ADAPTIVE_CONTROLLER, controller_config
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim.current import CurrentParams
from rov_adaptive_control.sim.reference import SMALL_VEHICLE_SCALE, SMALL_VEHICLE_SPEED_MPS
from rov_adaptive_control.sim.scenario import Scenario

pytestmark = pytest.mark.timeout(600)
VEHICLE = "bluerov2_heavy"


def fly(design, current, duration_s=120.0, speed_mps=SMALL_VEHICLE_SPEED_MPS):
    scenario = Scenario(vehicle=VEHICLE, path_scale=SMALL_VEHICLE_SCALE,
                        path_speed_mps=speed_mps, duration_s=duration_s, thrusters=True,
                        current=current)
    config = controller_config(dict(ADAPTIVE_CONTROLLER.defaults(), design=design,
                                    vehicle=VEHICLE))
    return simulate(scenario, config.build(scenario.h_s), limits=vehicle_limits(VEHICLE, {}))


def test_the_controller_takes_the_vehicle_files_K_p():
    config = controller_config(dict(ADAPTIVE_CONTROLLER.defaults(), design="DAC",
                                    vehicle=VEHICLE))
    np.testing.assert_array_equal(np.diag(config.build(0.05).gains.K_p),
                                  load_vehicle(VEHICLE).K_p)
    paper = controller_config(dict(ADAPTIVE_CONTROLLER.defaults(), design="DAC"))
    np.testing.assert_array_equal(np.diag(paper.build(0.05).gains.K_p), np.full(6, 20.0))


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_a_current_of_0_2_mps_is_held_on_the_small_vehicle_mission(design):
    # 0.2 m/s north: the south leg at 0.5 m/s over ground is 0.7 m/s through the water,
    # 13.7 * 0.7 + 141 * 0.7^2 = 79 N of the 86 N the four horizontal thrusters give in surge
    metrics = fly(design, CurrentParams(mean_mps=(0.2, 0.0, 0.0))).metrics
    assert metrics["bounded"] and metrics["steps"] == 2400, metrics["diverged_at_s"]
    assert metrics["max_pos_m"] < 0.2, metrics["max_pos_m"]
    assert metrics["thruster_saturated_samples"] < 0.05 * 2400


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_beyond_the_thrust_the_vehicle_falls_behind_and_stays_bounded(design):
    # (0.2, 0.1) m/s and a Gauss-Markov part: on the south leg the surge thrust the path asks
    # for is at or beyond the 86 N bound; the vehicle lags the path there and catches up
    current = CurrentParams(mean_mps=(0.2, 0.1, 0.0), sigma_mps=(0.05, 0.05, 0.01),
                            time_constant_s=60.0)
    result = fly(design, current, duration_s=300.0)
    metrics = result.metrics
    assert metrics["bounded"] and metrics["steps"] == 6000, metrics["diverged_at_s"]
    assert metrics["thruster_saturated_samples"] > 0.1 * 6000      # the thrust does not suffice
    assert metrics["max_pos_m"] < 3.0, metrics["max_pos_m"]
    error = np.linalg.norm(result.eta_err[-200:, :3], axis=1)       # caught up by the end
    assert error.max() < min(0.5, 0.5 * metrics["max_pos_m"]), error.max()


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_the_same_current_at_0_3_mps_is_held_without_saturating(design):
    current = CurrentParams(mean_mps=(0.2, 0.1, 0.0), sigma_mps=(0.05, 0.05, 0.01),
                            time_constant_s=60.0)
    metrics = fly(design, current, duration_s=300.0, speed_mps=0.3).metrics
    assert metrics["bounded"] and metrics["steps"] == 6000, metrics["diverged_at_s"]
    assert metrics["thruster_saturated_samples"] == 0
    assert metrics["max_pos_m"] < 0.15, metrics["max_pos_m"]
