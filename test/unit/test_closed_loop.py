"""Closed-loop guarantees of the theory on the paper mission (not the paper's claims)."""
import numpy as np
import pytest

from rov_adaptive_control.model.kinematics import GimbalLockError, J_inv, pose_error
from rov_adaptive_control.sim.metrics import is_bounded
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.model.regressor import true_blocks
from rov_adaptive_control.sim.scenario import Scenario, plant_params
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.vehicle import VehicleParams
from rov_adaptive_control.sim.plant import PlantSimulator

PAPER_MISSION = Scenario()
# The controller's saturation, |tau_i| <= 1e4 N or N m (the node's default tau_max).
TAU_MAX = 1e4
pytestmark = pytest.mark.timeout(600)


def exact_model_U0(design):
    body = RigidBody.from_params(VehicleParams())
    U_star = true_blocks(body.M_diag, body.D_l, body.D_q, body.B1, body.B2)
    if design == "DAAC":
        U_star = np.concatenate([U_star, body.M[None]])
    return U_star, body.M_diag


@pytest.fixture(scope="module")
def dac_paper_runs():
    """DAC with the paper's gains at h = 0.05 s, without and with noise (seed 0)."""
    runs = {}
    for noise in (False, True):
        scenario = Scenario(noise=noise)
        runs[noise] = simulate(scenario, ControllerConfig("DAC").build(scenario.h_s))
    return runs


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_exact_model_knowledge_tracks_to_a_millimetre(design):
    """U = U*, M_lower = M, no mass steps, no noise, Gamma = 0: only the O(h) model error."""
    U0, M_diag = exact_model_U0(design)
    scenario = Scenario(mass_events=False)
    law = ControllerConfig(design, M_lower=tuple(M_diag), gamma=0.0).build(scenario.h_s, U0=U0)
    metrics = simulate(scenario, law).metrics
    assert metrics["bounded"] and metrics["steps"] == 6000
    assert metrics["max_pos_m"] < 1e-3


@pytest.mark.parametrize("noise", [False, True])
def test_dac_with_the_papers_gains_tracks_in_steady_state(dac_paper_runs, noise):
    metrics = dac_paper_runs[noise].metrics
    assert metrics["bounded"] and metrics["noise"] == ("on" if noise else "off")
    assert metrics["ss_rms_pos_m"] < 0.02


def test_dac_takes_the_real_part_at_every_sample_with_the_papers_gains(dac_paper_runs):
    """b_bar = 0 and c_bar = |a|^2 >= 0 with K_p = I/h, K_v = M_lower/h (docs/equations.md §5)."""
    assert dac_paper_runs[False].metrics["tau2_branch_counts"] == {"real_part": 6000}


def test_mass_steps_happen_at_the_events_of_the_mission(dac_paper_runs):
    assert dac_paper_runs[False].mass_event_times_s == pytest.approx((45.0, 176.4159), abs=1e-4)


def test_dac_with_K_p_beyond_condition_42_diverges_when_validation_is_bypassed():
    scenario = Scenario(duration_s=60.0)
    config = ControllerConfig("DAC", K_p=np.full(6, 2.5 / scenario.h_s))
    with pytest.raises(ValueError, match=r"\(42\)"):
        config.build(scenario.h_s)
    law = ControllerConfig("DAC", K_p=np.full(6, 2.5 / scenario.h_s),
                           enforce_sampling_conditions=False).build(scenario.h_s)
    metrics = simulate(scenario, law).metrics
    assert not metrics["bounded"]
    assert metrics["diverged_at_s"] < 30.0


def test_dac_errors_shrink_as_h_shrinks(dac_paper_runs):
    rms = {}
    for h in (0.2, 0.1):
        scenario = Scenario(h_s=h)
        rms[h] = simulate(scenario, ControllerConfig("DAC").build(h)).metrics["rms_pos_m"]
    rms[0.05] = dac_paper_runs[False].metrics["rms_pos_m"]
    assert rms[0.2] > rms[0.1] > rms[0.05]


def per_sample_run(scenario: Scenario, law) -> dict:
    """The closed loop with every quantity computed sample by sample from path.sample,
    pose_error and J_inv, the wrench clamped to +-TAU_MAX (and the clamped one fed back as
    tau_(n-1)), and the bounded check at every sample: simulate()'s oracle."""
    path = make_path(scenario.path)
    h = scenario.h_s
    ref = path.sample(0.0)
    plant = PlantSimulator(plant_params(scenario, path), h,
                           ref.eta_r + np.asarray(scenario.initial_offset), seed=scenario.seed)
    law.reset()
    rows, diverged_at = [], None
    for n in range(scenario.steps):
        ref_next = path.sample((n + 1) * h)
        eta_err = pose_error(plant.eta, ref.eta_r)
        try:
            v_ref = J_inv(plant.eta) @ (ref.eta_r_dot - law.gains.K_p @ eta_err)
            tau = law.step(n * h, *plant.measure(), ref, ref_next)
            if np.all(np.isfinite(tau)):
                tau = np.clip(tau, -TAU_MAX, TAU_MAX)
                law.set_applied_tau(tau)
            row = (plant.eta, plant.nu, ref.eta_r, ref.v_r, eta_err, plant.nu - v_ref, tau,
                   law.last.U_norms, law.last.tau2_branch)
            if not (is_bounded(eta_err, row[5]) and np.all(np.isfinite(tau))):
                raise FloatingPointError
            plant.step(tau)
        except (GimbalLockError, FloatingPointError, ValueError):
            diverged_at = n * h
            break
        rows.append(row)
        ref = ref_next
    names = ("eta", "nu", "eta_r", "v_r", "eta_err", "nu_err", "tau", "U_norms")
    out = {k: np.array([r[i] for r in rows]).reshape(len(rows), -1)
           for i, k in enumerate(names)}
    out.update(tau2_branch=[r[-1] for r in rows], diverged_at_s=diverged_at)
    return out


ORACLE_CASES = {
    "DAC noise": (Scenario(duration_s=60.0, noise=True, seed=2), ControllerConfig("DAC")),
    "DAAC offset helix": (Scenario(path="helix", duration_s=30.0, noise=True,
                                   initial_offset=(1.0, -1.0, 0.5, 0.1, -0.1, 3.0)),
                          ControllerConfig("DAAC")),
    "lawnmower": (Scenario(path="lawnmower", duration_s=30.0), ControllerConfig("DAC")),
    # Unbounded errors at h = 0.05 s, a failing step at h = 0.5 s (the sweep's worst).
    "divergent K_p": (Scenario(duration_s=60.0),
                      ControllerConfig("DAC", K_p=np.full(6, 2.5 / 0.05),
                                       enforce_sampling_conditions=False)),
    "divergent h": (Scenario(duration_s=60.0, h_s=0.5, noise=True),
                    ControllerConfig("DAC", K_p=np.full(6, 2.5 / 0.5),
                                     enforce_sampling_conditions=False)),
}


@pytest.mark.parametrize("case", list(ORACLE_CASES))
def test_simulate_equals_the_per_sample_computation(case):
    scenario, config = ORACLE_CASES[case]
    calls = []
    result = simulate(scenario, config.build(scenario.h_s),
                      progress=lambda done, total: calls.append(done))
    expected = per_sample_run(scenario, config.build(scenario.h_s))
    for key in ("eta", "nu", "eta_r", "v_r", "eta_err", "nu_err", "tau", "U_norms"):
        np.testing.assert_array_equal(getattr(result, key), expected[key], err_msg=key)
    assert result.tau2_branch == expected["tau2_branch"]
    assert result.metrics["diverged_at_s"] == expected["diverged_at_s"]
    assert result.metrics["steps"] == len(result.t_s) == len(expected["eta"])
    assert calls == list(range(100, len(result.t_s) + 1, 100)) + [len(result.t_s)]
    if case.startswith("divergent"):
        assert not result.metrics["bounded"]
