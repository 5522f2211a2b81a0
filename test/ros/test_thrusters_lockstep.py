"""Thrusters through DDS in lock-step: the controller allocates in its process and publishes
the thruster commands (sensor_msgs/JointState), plant_sim takes them through the thrusters'
dynamics with one thruster failing mid-run and publishes the wrench it applied; the wrench
series equals simulate()'s with the same Scenario (allocation, lag, applied wrench in p_bar,
the failure found from the residual at the same sample)."""
import numpy as np
import pytest

from rov_adaptive_control.cli.sim import vehicle_limits
from rov_adaptive_control.parameters.controller import ADAPTIVE_CONTROLLER, controller_config
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim.scenario import Scenario

# 4 s: from ~4.5 s on the paper-sized helix saturates the Heavy's thrusters, where the
# rounding-level differences of the two runs (1e-16 relative, as in test_ros_equivalence)
# can pick another of two equally good allocations and the runs part.
DURATION_S = 4.0
RTOL = 1e-9


@pytest.mark.timeout(240)
def test_lockstep_with_thrusters_and_a_failure_equals_simulate(run_mission):
    proc, out = run_mission("--vehicle", "bluerov2_heavy", "--path", "helix", "--duration",
                            str(DURATION_S), "--mode", "lockstep", "--quiet",
                            "--param", "plant_sim:thrusters:=true",
                            "--param", "plant_sim:thruster_failures:=[T3@2.0]")
    stdout, stderr = proc.communicate(timeout=220)
    assert proc.returncode == 0, stderr

    scenario = Scenario(vehicle="bluerov2_heavy", path="helix", duration_s=DURATION_S,
                        thrusters=True, thruster_failures=(("T3", 2.0),))
    # the node's law: its defaults for the vehicle (the file's K_p and M_lower, tau_max capped)
    config = controller_config(dict(ADAPTIVE_CONTROLLER.defaults(), design="DAC",
                                    vehicle="bluerov2_heavy"))
    result = simulate(scenario, config.build(0.05), limits=vehicle_limits("bluerov2_heavy", {}))
    assert result.metrics["thruster_failures_found"][0][0] == "T3"
    recorded = np.loadtxt(out / "wrench.csv", delimiter=",", skiprows=1)
    assert recorded.shape == (scenario.steps, 8)
    tau_ros, tau_sim = recorded[:, 2:], result.tau
    rel = np.linalg.norm(tau_ros - tau_sim, axis=1) / np.maximum(
        np.linalg.norm(tau_sim, axis=1), 1e-12)
    assert np.all(rel <= RTOL), f"max relative difference {rel.max():.3g} at n = {rel.argmax()}"
    logs = "".join(p.read_text() for p in out.glob("*.log"))
    assert "thruster T3 gives no force" in logs
