"""Lock-step equivalence: the three nodes as separate processes give, sample by sample, the
wrench series of simulate() in-process with the same Scenario and seed."""
import json

import numpy as np
import pytest

from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate

DURATION_S = 60.0
RTOL = 1e-9


@pytest.mark.timeout(240)
def test_lockstep_wrench_series_equals_simulate(run_mission, capsys):
    proc, out = run_mission("--design", "DAC", "--noise", "on", "--seed", "3", "--duration",
                            str(DURATION_S), "--mode", "lockstep", "--quiet")
    stdout, stderr = proc.communicate(timeout=220)
    assert proc.returncode == 0, stderr

    scenario = Scenario(path="paper_mission", duration_s=DURATION_S, h_s=0.05, noise=True,
                        seed=3)
    result = simulate(scenario, ControllerConfig("DAC").build(scenario.h_s))
    recorded = np.loadtxt(out / "wrench.csv", delimiter=",", skiprows=1)
    assert recorded.shape == (scenario.steps, 8)
    np.testing.assert_array_equal(recorded[:, 0], np.arange(scenario.steps))
    tau_ros, tau_sim = recorded[:, 2:], result.tau
    # Relative to the sample's wrench norm (components can pass through zero).
    rel = np.linalg.norm(tau_ros - tau_sim, axis=1) / np.linalg.norm(tau_sim, axis=1)
    assert np.all(rel <= RTOL), f"max relative difference {rel.max():.3g} at n = {rel.argmax()}"

    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == set(result.metrics)
    assert metrics["steps"] == result.metrics["steps"] == scenario.steps
    for key in ("rms_pos_m", "max_pos_m", "rms_att_rad", "rms_nu_err", "rms_nu_vr_err"):
        assert metrics[key] == pytest.approx(result.metrics[key], rel=1e-9), key
    assert metrics["tau2_branch_counts"] == result.metrics["tau2_branch_counts"]
    with capsys.disabled():
        print(f"\n[equivalence] {scenario.steps} samples, max relative wrench difference "
              f"{rel.max():.3g}, lock-step {metrics['steps'] / metrics['wall_time_s']:.0f} "
              f"samples/s (real-time factor {metrics['real_time_factor']:.2f})")
