"""The plant: Fossen's model of the case study's ROV, its integrator, mass steps and noise."""
import dataclasses

import numpy as np
import pytest

from rov_adaptive_control.model.regressor import phi, regressor_vectors, true_blocks
from rov_adaptive_control.model.kinematics import GimbalLockError
from rov_adaptive_control.model.fossen import coriolis
from rov_adaptive_control.sim.fast_dynamics import FastStateDerivative
from rov_adaptive_control.sim.integrators import rk4_step
from rov_adaptive_control.model.vehicle import (NoiseParams, PlantParams, VehicleParams,
                                      paper_mass_events)
from rov_adaptive_control.sim.plant import PlantSimulator

RNG = np.random.default_rng(11)
VEHICLE = VehicleParams()
EVENTS = paper_mass_events(45.0, 176.41592653589794)


def random_state():
    eta = RNG.uniform(-2.0, 2.0, 6)
    eta[4] = RNG.uniform(-1.2, 1.2)
    return eta, RNG.uniform(-1.5, 1.5, 6)


def configurations():
    plant = PlantSimulator(PlantParams(VEHICLE, EVENTS), 0.05, np.zeros(6))
    return [plant.rigid_body(t) for t in (0.0, 45.0, 200.0)]


def test_mass_configurations_follow_section_v():
    nominal, picked_up, deposited = configurations()
    np.testing.assert_allclose(nominal.M_diag, [155, 206, 388, 6.69, 13.27, 14.68])
    np.testing.assert_allclose(picked_up.M_diag - nominal.M_diag,
                               [16.3, 25.4, 10.115, 0.74, 4.486, 3.876])
    np.testing.assert_allclose(deposited.M_diag - picked_up.M_diag,
                               [-32.6, -50.8, -20.23, -1.48, -1.771, -0.551])


def test_M_is_symmetric_positive_definite_and_above_the_lower_bound():
    for body in configurations():
        assert np.all(np.linalg.eigvalsh(body.M) > 0.0)
        assert np.all(body.M_diag > np.array([60, 60, 60, 5, 10, 10]))


@pytest.mark.parametrize("trial", range(20))
def test_coriolis_does_no_work(trial):
    _, nu = random_state()
    for body in configurations():
        C = coriolis(body.M_diag, nu)
        assert nu @ C @ nu == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(C, -C.T, atol=1e-12)


@pytest.mark.parametrize("trial", range(20))
def test_regressor_with_true_blocks_is_minus_p_before_and_after_each_mass_step(trial):
    eta, nu = random_state()
    for body in configurations():
        U_star = true_blocks(body.M_diag, body.D_l, body.D_q, body.B1, body.B2)
        expected = -body.p(eta, nu)
        np.testing.assert_allclose(phi(U_star, regressor_vectors(eta, nu)), expected,
                                   rtol=1e-12, atol=1e-10)


def test_restoring_forces_couple_roll_and_pitch_only():
    body = configurations()[0]
    W = 80.0 * 9.81
    np.testing.assert_allclose(body.B1, 0.0)
    assert body.B2[3, 4] == pytest.approx(0.05 * W) and body.B2[4, 3] == pytest.approx(0.05 * W)
    g = body.restoring(np.array([0, 0, 0, 0.2, 0.1, 0.3]))
    np.testing.assert_allclose(g, [0, 0, 0, 0.05 * W * np.cos(0.1) * np.sin(0.2),
                                   0.05 * W * np.sin(0.1), 0], atol=1e-12)


def test_kinetic_energy_decays_without_thrust_or_restoring():
    vehicle = dataclasses.replace(VEHICLE, BG_z_m=0.0)
    plant = PlantSimulator(PlantParams(vehicle), 0.05, np.zeros(6), nu0=[1.0, -0.5, 0.3, 0.4, -0.2, 0.3])
    energies = [plant.rigid_body().kinetic_energy(plant.nu)]
    for _ in range(200):
        plant.step(np.zeros(6))
        energies.append(plant.rigid_body().kinetic_energy(plant.nu))
    assert np.all(np.diff(energies) < 0.0)
    assert energies[-1] < 0.05 * energies[0]


def test_damped_surge_follows_the_analytic_decay():
    """m u' = -d_l u - d_q |u| u has u(t) = a u0 e^-at / (a + b u0 (1 - e^-at)) for u0 > 0."""
    vehicle = dataclasses.replace(VEHICLE, D_l_couplings=(), D_q_couplings=(), BG_z_m=0.0)
    plant = PlantSimulator(PlantParams(vehicle), 0.05, np.zeros(6), nu0=[1.5, 0, 0, 0, 0, 0])
    m = 155.0
    a, b = 6.5 / m, 130.0 / m
    for _ in range(100):
        plant.step(np.zeros(6))
    t = plant.t_s
    expected = a * 1.5 * np.exp(-a * t) / (a + b * 1.5 * (1.0 - np.exp(-a * t)))
    assert plant.nu[0] == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(plant.nu[1:], 0.0, atol=1e-15)
    np.testing.assert_allclose(plant.eta[0], np.log(1 + b * 1.5 * (1 - np.exp(-a * t)) / a) / b,
                               rtol=1e-9)


def test_rk4_global_error_falls_sixteenfold_when_the_step_halves():
    a, b, u0, T = 0.3, 0.8, 1.5, 4.0

    def f(_t, u):
        return -a * u - b * np.abs(u) * u

    exact = a * u0 * np.exp(-a * T) / (a + b * u0 * (1.0 - np.exp(-a * T)))
    errors = []
    for n in (40, 80, 160, 320):
        u = np.array([u0])
        for k in range(n):
            u = rk4_step(f, k * T / n, u, T / n)
        errors.append(abs(u[0] - exact))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 16.0, rtol=0.1)


def test_mass_steps_take_effect_at_the_substep_reaching_the_event_time():
    plant = PlantSimulator(PlantParams(VEHICLE, EVENTS), 0.05, np.zeros(6))
    happened = {}
    for _ in range(3600):
        for name in plant.step(np.zeros(6)):
            happened[name] = plant.t_s
    assert happened == {"pickup_A": pytest.approx(45.05), "deposit_B": pytest.approx(176.45)}
    assert plant.configuration_index(44.999) == 0 and plant.configuration_index(45.0) == 1
    assert plant.configuration_index(176.41) == 1 and plant.configuration_index(176.42) == 2


def test_velocity_is_continuous_across_a_mass_step():
    """A mass step changes nu_dot, not nu: no momentum-conserving jump M0/M1 nu."""
    nu0 = [1.0, 0.5, 0.2, 0.1, 0.1, 0.1]
    with_event = PlantSimulator(PlantParams(VEHICLE, paper_mass_events(0.02, 100.0)), 0.05,
                                np.zeros(6), nu0=nu0)
    without = PlantSimulator(PlantParams(VEHICLE), 0.05, np.zeros(6), nu0=nu0)
    assert with_event.step(np.zeros(6)) == ["pickup_A"]
    without.step(np.zeros(6))
    # Only the last 0.03 s of the sample feel the heavier vehicle (up to +34% in M).
    change = np.abs(np.asarray(nu0) - without.nu)
    assert np.all(np.abs(with_event.nu - without.nu) <= 0.5 * change + 1e-12)
    assert with_event.nu[0] > 0.95 * without.nu[0]


def test_noise_is_seeded_ordered_and_never_touches_the_true_state():
    sigma = NoiseParams(enabled=True)
    plant = PlantSimulator(PlantParams(VEHICLE, noise=sigma), 0.05, np.ones(6) * 0.1, seed=5)
    eta_true, nu_true = plant.eta.copy(), plant.nu.copy()
    eta_m, nu_m = plant.measure()
    np.testing.assert_array_equal(plant.eta, eta_true)
    np.testing.assert_array_equal(plant.nu, nu_true)
    draws = np.random.default_rng(5).standard_normal(12)
    np.testing.assert_allclose(eta_m - eta_true, np.array(sigma.sigma_eta) * draws[:6])
    np.testing.assert_allclose(nu_m - nu_true, np.array(sigma.sigma_nu) * draws[6:])


def test_noise_statistics_match_the_sigmas():
    plant = PlantSimulator(PlantParams(VEHICLE, noise=NoiseParams(enabled=True)), 0.05,
                           np.zeros(6), seed=1)
    samples = np.array([np.concatenate(plant.measure()) for _ in range(4000)])
    expected = np.array(NoiseParams().sigma_eta + NoiseParams().sigma_nu)
    np.testing.assert_allclose(samples.std(axis=0), expected, rtol=0.06)


@pytest.mark.parametrize("field, value", [("M_b", (1.0, 2.0)), ("D_l_diag", (-1.0,) * 6),
                                          ("BG_z_m", float("nan"))])
def test_vehicle_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(VEHICLE, **{field: value}).validate()


def test_plant_refuses_a_non_finite_wrench_and_keeps_its_state():
    plant = PlantSimulator(PlantParams(), 0.05, np.zeros(6))
    with pytest.raises(ValueError, match="tau"):
        plant.step(np.array([np.nan, 0, 0, 0, 0, 0]))
    assert plant.n == 0
    np.testing.assert_array_equal(plant.nu, np.zeros(6))


@pytest.mark.parametrize("trial", range(10))
def test_fast_right_hand_side_equals_the_matrix_form(trial):
    eta, nu = random_state()
    tau = RNG.normal(size=6) * 100
    for body in configurations():
        eta_dot, nu_dot = body.state_derivative(eta, nu, tau)
        fast = FastStateDerivative(body)(np.concatenate([eta, nu]), tau.tolist())
        np.testing.assert_allclose(fast, np.concatenate([eta_dot, nu_dot]), rtol=1e-12,
                                   atol=1e-12)


def test_fast_right_hand_side_fails_loudly_at_gimbal_lock():
    body = configurations()[0]
    with pytest.raises(GimbalLockError):
        FastStateDerivative(body)(np.array([0, 0, 0, 0, np.pi / 2, 0, 0, 0, 0, 0, 0, 0.0]),
                                  [0.0] * 6)
