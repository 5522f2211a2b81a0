"""The non-adaptive baselines behind the adaptive laws' interface (no ROS)."""
import numpy as np
import pytest

from rov_adaptive_control.control.baselines import BaselineConfig
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.sim.closed_loop import simulate

H_S = 0.05


@pytest.mark.parametrize("design", ["PID", "CT"])
def test_baseline_tracks_paper_mission_briefly(design):
    result = simulate(Scenario(duration_s=6.0, h_s=H_S), BaselineConfig(design=design).build(H_S))
    assert result.metrics["bounded"]
    assert result.metrics["max_pos_m"] < 0.5
    assert result.U_norms.shape == (result.t_s.size, 0)


@pytest.mark.parametrize("design", ["PID", "CT"])
def test_interface_and_reset(design):
    law = BaselineConfig(design=design).build(H_S)
    assert law.design == design and law.n_blocks == 0
    assert law.gains.K_p.shape == (6, 6)
    first = simulate(Scenario(duration_s=1.0, h_s=H_S), law)
    assert law.last is not None and law.last.tau.shape == (6,)
    again = simulate(Scenario(duration_s=1.0, h_s=H_S), law)  # simulate resets the law
    np.testing.assert_array_equal(first.tau, again.tau)


def test_computed_torque_with_exact_model_removes_an_initial_offset():
    scenario = Scenario(duration_s=4.0, h_s=H_S, mass_events=False,
                        initial_offset=(0.5, -0.5, 0.3, 0.0, 0.0, 0.1))
    result = simulate(scenario, BaselineConfig(design="CT").build(H_S))
    norms = np.linalg.norm(result.eta_err[:, :3], axis=1)
    assert norms[-1] < 1e-2 * norms[0]


def test_pid_integral_is_clamped():
    law = BaselineConfig(design="PID", integral_limit_N=(1.0,) * 6).build(H_S)
    scenario = Scenario(duration_s=3.0, h_s=H_S, initial_offset=(2.0, 0, 0, 0, 0, 0))
    simulate(scenario, law)
    assert np.all(np.abs(np.diag(law.gains.K_I) * law._z) <= 1.0 + 1e-12)


@pytest.mark.parametrize("field, value", [("design", "LQR"), ("zeta", -1.0),
                                          ("omega_n", (1.0,) * 5), ("kv_h", 0.0)])
def test_config_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        BaselineConfig(**{field: value}).build(H_S)


@pytest.mark.parametrize("design", ["PID", "CT"])
def test_baselines_fly_the_thrusters_and_ignore_the_applied_wrench(design):
    # The closed loop hands every law the wrench the thrusters applied; a baseline's tau_n
    # depends on the measurement and the references only, so runs with and without the
    # hand-over are the same, on a vehicle with thrusters and its own model.
    from rov_adaptive_control.model.vehicle_file import load_vehicle

    vehicle = load_vehicle("bluerov2_heavy").vehicle
    scenario = Scenario(vehicle="bluerov2_heavy", thrusters=True, duration_s=2.0, h_s=H_S,
                        path_scale=0.25, path_speed_mps=0.5)
    config = BaselineConfig(design=design, vehicle=vehicle)
    taken = simulate(scenario, config.build(H_S), applied_wrench=True)
    ignored = simulate(scenario, config.build(H_S), applied_wrench=False)
    assert taken.metrics["bounded"] and taken.metrics["thrusters"]
    np.testing.assert_array_equal(taken.tau, ignored.tau)
    law = config.build(H_S)
    law.set_applied_tau(np.ones(6))
    assert law.last is None
