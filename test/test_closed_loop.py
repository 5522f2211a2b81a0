"""Closed-loop guarantees of the theory on the paper mission (not the paper's claims)."""
import numpy as np
import pytest

from rov_adaptive_control.regressor import true_blocks
from rov_adaptive_control.simulation import ControllerConfig, Scenario, simulate
from rov_plant_sim.dynamics import RigidBody
from rov_plant_sim.parameters import VehicleParams

PAPER_MISSION = Scenario()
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
    """b_bar = 0 and c_bar = |a|^2 >= 0 with K_p = I/h, K_v = M_lower/h (the note)."""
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
