"""The plant: Fossen's model of the case study's ROV, its integrator, mass steps and noise."""
import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from rov_adaptive_control.model.fossen import (
    NO_CURRENT,
    WORK_SHAPE, RigidBody, coriolis, coriolis_added_mass, coriolis_rigid_body, damping,
    mass_matrix, restoring, state_derivative)
from rov_adaptive_control.model.kinematics import GimbalLockError, J
from rov_adaptive_control.model.regressor import phi, regressor_vectors, true_blocks
from rov_adaptive_control.model.vehicle import (NoiseParams, PlantParams, VehicleParams,
                                                paper_mass_events)
from rov_adaptive_control.sim.integrators import rk4_sample
from rov_adaptive_control.sim.plant import PlantSimulator, StateLost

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
        for C in (coriolis_rigid_body(body.M_RB_diag, nu),
                  coriolis_added_mass(body.M_A_diag, nu),
                  coriolis(body.M_RB_diag, body.M_A_diag, nu)):
            assert nu @ C @ nu == pytest.approx(0.0, abs=1e-12)
            np.testing.assert_array_equal(C, -C.T)


def test_coriolis_of_rigid_body_and_added_mass_by_hand():
    """C_RB (Fossen 3.57) and C_A (6.43) for diagonal inertia: [[0, -S(a)], [-S(a), -S(b)]]
    with a, b the linear and angular momenta of that inertia, each written out here."""
    nu = np.array([0.7, -0.4, 0.2, 0.3, -0.5, 0.6])
    for M_diag, C in ((VEHICLE.M_b, coriolis_rigid_body(VEHICLE.M_b, nu)),
                      (VEHICLE.M_a, coriolis_added_mass(VEHICLE.M_a, nu))):
        a = np.asarray(M_diag[:3]) * nu[:3]
        b = np.asarray(M_diag[3:]) * nu[3:]
        minus_S = lambda x: np.array([[0, x[2], -x[1]], [-x[2], 0, x[0]], [x[1], -x[0], 0]])
        expected = np.block([[np.zeros((3, 3)), minus_S(a)], [minus_S(a), minus_S(b)]])
        np.testing.assert_allclose(C, expected, rtol=1e-15)


def test_damping_and_restoring_matrices_by_hand():
    D = damping(VEHICLE.D_l(), VEHICLE.D_q(), np.array([-0.8, 0.5, 0, 0, 0, 0.2]))
    expected = np.diag([6.5 + 130 * 0.8, 9.75 + 195 * 0.5, 14.3, 0.1747, 0.3682,
                        0.3553 + 10.1787 * 0.2])
    expected[3, 1] = 2.4375 + 48.75 * 0.5   # D_l and D_q,1 couplings (|v| block)
    expected[4, 0] = 1.5625 + 32.5 * 0.8    # D_l and D_q,0 couplings (|u| block)
    np.testing.assert_allclose(D, expected, rtol=1e-15)
    B1, B2 = np.diag([1.0, 2, 3, 4, 5, 6]), np.arange(36.0).reshape(6, 6)
    eta = np.array([0, 0, 0, 0.3, -0.2, 0.5])
    g = [math.sin(-0.2), math.cos(-0.2) * math.sin(0.3), math.cos(-0.2) * math.cos(0.3)]
    np.testing.assert_allclose(restoring(B1, B2, eta),
                               B1 @ (g + [0, 0, 0]) + B2 @ ([0, 0, 0] + g), rtol=1e-14)
    np.testing.assert_array_equal(mass_matrix(VEHICLE.M_b, VEHICLE.M_a),
                                  np.diag(np.add(VEHICLE.M_b, VEHICLE.M_a)))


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
    """One plant sample (0.4 s, tau held) in 4, 8, 16, 32 RK4 steps against 4096 steps.

    Without quadratic damping: |nu_i| is not smooth where a velocity crosses zero, and
    there RK4 loses its order."""
    vehicle = dataclasses.replace(VEHICLE, D_q_diag=(0.0,) * 6, D_q_couplings=())
    body = RigidBody.from_params(vehicle)
    x0 = np.array([1.0, -2.0, 5.0, 0.3, -0.4, 0.5, 1.2, -0.8, 0.5, 0.6, -0.4, 0.7])
    tau = np.array([300.0, -200.0, 150.0, 20.0, -10.0, 15.0])

    def integrate(substeps):
        out = np.empty(12)
        assert rk4_sample(x0, tau, NO_CURRENT, NO_CURRENT, *body.terms, 0.4 / substeps, substeps, out)
        return out

    reference = integrate(4096)
    errors = [np.linalg.norm(integrate(n) - reference) for n in (4, 8, 16, 32)]
    np.testing.assert_allclose(np.array(errors[:-1]) / np.array(errors[1:]), 16.0, rtol=0.15)


def test_rk4_sample_is_classical_rk4_of_the_state_derivative():
    """Two substeps written out with the right-hand side; tau held through all stages."""
    body = configurations()[1]
    x = np.array([1.0, -2.0, 5.0, 0.1, -0.2, 0.3, 0.5, -0.3, 0.2, 0.1, -0.05, 0.2])
    tau = np.array([100.0, 50.0, -80.0, 2.0, -3.0, 4.0])

    def f(state):
        eta_dot, nu_dot = body.state_derivative(state[:6], state[6:], tau)
        return np.concatenate([eta_dot, nu_dot])

    expected, dt = x, 0.01
    for _ in range(2):
        k1 = f(expected)
        k2 = f(expected + dt / 2 * k1)
        k3 = f(expected + dt / 2 * k2)
        k4 = f(expected + dt * k3)
        expected = expected + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    out = np.empty(12)
    assert rk4_sample(x, tau, NO_CURRENT, NO_CURRENT, *body.terms, dt, 2, out)
    np.testing.assert_allclose(out, expected, rtol=1e-14, atol=1e-15)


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


def test_a_step_starts_from_the_state_as_it_is_now_set_or_edited():
    """The plant keeps its last integrated state for the next step (eta and nu are views of
    it): a state assigned, or edited in place, in between is still the one integrated."""
    tau = np.array([40.0, -20.0, 10.0, 1.0, -2.0, 3.0])
    eta, nu = random_state()
    for edit in ("assign", "in_place"):
        plant = PlantSimulator(PlantParams(), 0.05, np.zeros(6))
        plant.step(tau)
        if edit == "assign":
            plant.eta, plant.nu = eta.copy(), nu.copy()
        else:
            plant.eta[:], plant.nu[:] = eta, nu
        fresh = PlantSimulator(PlantParams(), 0.05, eta, nu, t0_s=0.05)
        plant.step(tau)
        fresh.step(tau)
        np.testing.assert_array_equal(plant.eta, fresh.eta, err_msg=edit)
        np.testing.assert_array_equal(plant.nu, fresh.nu, err_msg=edit)


@pytest.mark.parametrize("trial", range(10))
def test_state_derivative_is_fossens_model_from_its_terms(trial):
    """x_dot = [J nu, M^-1 (tau - C_RB nu - C_A nu - D nu - g_F)], assembled here from the
    term functions and kinematics.J: the kernel's signs, sum and M^-1."""
    eta, nu = random_state()
    tau = RNG.normal(size=6) * 100
    for body in configurations():
        force = (tau - coriolis_rigid_body(body.M_RB_diag, nu) @ nu
                 - coriolis_added_mass(body.M_A_diag, nu) @ nu
                 - damping(body.D_l, body.D_q, nu) @ nu - restoring(body.B1, body.B2, eta))
        eta_dot, nu_dot = body.state_derivative(eta, nu, tau)
        np.testing.assert_allclose(eta_dot, J(eta) @ nu, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(nu_dot, np.linalg.solve(body.M, force), rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(body.p(eta, nu), force - tau, rtol=1e-12, atol=1e-10)


def test_state_derivative_refuses_gimbal_lock_and_p_is_defined_there():
    body = configurations()[0]
    x = np.array([0, 0, 0, 0.2, np.pi / 2, 0, 0.5, 0, 0, 0, 0.1, 0.0])
    work, p, x_dot = np.empty(WORK_SHAPE), np.empty(6), np.empty(12)
    assert not state_derivative(x, np.zeros(6), NO_CURRENT, NO_CURRENT, *body.terms, work, p, x_dot)
    with pytest.raises(GimbalLockError, match="theta"):
        body.state_derivative(x[:6], x[6:], np.zeros(6))
    locked_p = body.p(x[:6], x[6:])
    assert np.all(np.isfinite(locked_p))
    np.testing.assert_allclose(locked_p, body.p(x[:6] + [0, 0, 0, 0, -1e-9, 0], x[6:]),
                               rtol=1e-6, atol=1e-6)
    x[4] = np.pi / 2 - 2e-3
    assert state_derivative(x, np.zeros(6), NO_CURRENT, NO_CURRENT, *body.terms, work, p, x_dot)
    assert np.all(np.isfinite(x_dot))


def test_plant_refuses_gimbal_lock_with_the_theta_and_keeps_its_state():
    plant = PlantSimulator(PlantParams(), 0.05, [0, 0, 0, 0, np.pi / 2 - 0.01, 0],
                           nu0=[0, 0, 0, 0, 1.0, 0])
    eta, nu = plant.eta.copy(), plant.nu.copy()
    with pytest.raises(StateLost, match=r"theta = 1\.57"):
        plant.step(np.zeros(6))
    assert plant.n == 0
    np.testing.assert_array_equal(plant.eta, eta)
    np.testing.assert_array_equal(plant.nu, nu)


def test_the_plant_and_the_model_import_no_control_and_no_ros():
    script = ("import sys; import rov_adaptive_control.sim.plant, rov_adaptive_control.model.fossen,"
              " rov_adaptive_control.model.kinematics, rov_adaptive_control.model.vehicle;"
              " bad = [m for m in sys.modules if m.startswith(('rov_adaptive_control.control',"
              " 'rov_adaptive_control.ros', 'rclpy'))]; print(bad); assert not bad")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr


def test_rigid_body_arrays_and_terms_are_read_only():
    body = configurations()[0]
    for arr in (body.M_RB_diag, body.M_A_diag, body.D_l, body.D_q, body.B1, body.B2,
                body.M_diag, *body.terms):
        assert not arr.flags.writeable
    # The kernels' entries hold every nonzero of D_l, D_q and [B1, B2], nothing else.
    D_index, D_value = body.terms.D_index, body.terms.D_value
    assert len(D_value) == np.count_nonzero(body.D_l) + np.count_nonzero(body.D_q)
    assert sorted(D_index[:, 0].tolist()).count(-1) == np.count_nonzero(body.D_l)
