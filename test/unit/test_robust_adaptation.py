"""Robust-adaptation options (rov_adaptive_control.control.robust): validation, off by
default (exactly the paper's law), each option's defining property, and the applied-wrench /
history hooks of the laws (control/adaptation.py)."""
import math

import numpy as np
import pytest

from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.control.robust import RobustAdaptation
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate

H = 0.05


@pytest.mark.parametrize("kwargs, field", [
    (dict(projection_bound=0.0), "projection_bound"),
    (dict(projection_bound=math.nan), "projection_bound"),
    (dict(projection_bound=math.inf), "projection_bound"),
    (dict(sigma=-1.0), "sigma"),
    (dict(sigma=math.nan), "sigma"),
    (dict(dead_zone=-0.1), "dead_zone"),
    (dict(dead_zone=math.inf), "dead_zone"),
])
def test_validate_names_field_and_value(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RobustAdaptation(**kwargs).validate()


def test_leakage_must_not_overshoot_at_h():
    with pytest.raises(ValueError, match="h sigma < 1"):
        ControllerConfig("DAAC", robust=RobustAdaptation(sigma=1.0 / H)).build(H)


def test_labels_and_default_off():
    assert not RobustAdaptation().active and RobustAdaptation().label == "none"
    assert RobustAdaptation(projection_bound=1.0, dead_zone=0.1).label == "projection+dead_zone"


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_default_is_exactly_the_papers_law(design):
    scenario = Scenario(duration_s=5.0, noise=True, seed=1)
    paper = simulate(scenario, ControllerConfig(design).build(H))
    off = simulate(scenario, ControllerConfig(design, robust=RobustAdaptation()).build(H))
    np.testing.assert_array_equal(paper.tau, off.tau)


def _inputs(n):
    path = make_path("paper_mission")
    rng = np.random.default_rng(n)
    ref, ref1 = path.sample(n * H), path.sample((n + 1) * H)
    return n * H, ref.eta_r + 0.05 * rng.standard_normal(6), 0.2 * rng.standard_normal(6), \
        ref, ref1


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_projection_keeps_every_block_in_its_ball(design):
    bound = 0.5
    law = ControllerConfig(design, gamma=1e3,
                           robust=RobustAdaptation(projection_bound=bound)).build(H)
    U0 = law.U.copy()
    for n in range(30):
        law.step(*_inputs(n))
        deviation = np.linalg.norm((law.U - U0).reshape(law.n_blocks, -1), axis=1)
        assert np.all(deviation <= bound * (1 + 1e-12))
    assert deviation.max() == pytest.approx(bound)   # the gain is high: the ball is reached


def test_dead_zone_freezes_the_estimates_on_small_errors():
    law = ControllerConfig("DAAC", robust=RobustAdaptation(dead_zone=1e6)).build(H)
    U0 = law.U.copy()
    for n in range(5):
        law.step(*_inputs(n))
    np.testing.assert_array_equal(law.U, U0)


def test_leakage_pulls_back_towards_the_initial_estimates():
    gamma0 = ControllerConfig("DAAC", gamma=0.0, robust=RobustAdaptation(sigma=2.0)).build(H)
    gamma0.U = gamma0.U + 1.0 * gamma0._masks          # displaced estimates, no gradient
    before = np.linalg.norm(gamma0.U - gamma0._U_initial)
    gamma0.step(*_inputs(0))
    after = np.linalg.norm(gamma0.U - gamma0._U_initial)
    assert after == pytest.approx((1 - 2.0 * H) * before)


def test_applied_tau_replaces_tau_n_minus_1_in_p_bar():
    a = ControllerConfig("DAC").build(H)
    b = ControllerConfig("DAC").build(H)
    tau0 = a.step(*_inputs(0))
    b.step(*_inputs(0))
    b.set_applied_tau(tau0)                             # the same wrench: nothing changes
    np.testing.assert_array_equal(a.step(*_inputs(1)), b.step(*_inputs(1)))
    np.testing.assert_array_equal(a.U, b.U)
    a.set_applied_tau(np.zeros(6))                      # saturated to zero: another p_bar
    a.step(*_inputs(2))
    b.step(*_inputs(2))
    assert not np.array_equal(a.U, b.U)


def test_forget_history_skips_one_dac_update():
    law = ControllerConfig("DAC").build(H)
    law.step(*_inputs(0))
    law.step(*_inputs(1))
    assert law.last.adapted
    U = law.U.copy()
    law.forget_history()
    law.step(*_inputs(5))
    assert not law.last.adapted
    np.testing.assert_array_equal(law.U, U)
