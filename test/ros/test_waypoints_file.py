"""A path from a waypoints file in the nodes and rov-mission: the lock-step run equals
simulate() on the same file, and a bad file stops everything before it starts, in one line."""
import os
import subprocess
import sys

import numpy as np
import pytest
from rclpy.parameter import Parameter

from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import EXIT_REFUSED_AT_START
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim.scenario import Scenario

ROUTE = ("speed_max_mps: 0.4\naccel_max_mps2: 0.2\nwaypoints:\n  - [1.0, 0.0, 2.0, 0.0]\n"
         "  - [2.0, 0.5, 2.5, 0.3]\n")
DURATION_S = 6.0


@pytest.mark.timeout(240)
def test_lockstep_run_on_a_waypoints_file_equals_simulate(run_mission, tmp_path):
    route = tmp_path / "route.yaml"
    route.write_text(ROUTE)
    proc, out = run_mission("--design", "DAAC", "--path", "waypoints", "--waypoints",
                            str(route), "--duration", str(DURATION_S), "--mode", "lockstep",
                            "--quiet")
    _stdout, stderr = proc.communicate(timeout=220)
    assert proc.returncode == 0, stderr
    scenario = Scenario(path="waypoints", waypoints_file=str(route), duration_s=DURATION_S)
    result = simulate(scenario, ControllerConfig("DAAC").build(scenario.h_s))
    recorded = np.loadtxt(out / "wrench.csv", delimiter=",", skiprows=1)
    assert recorded.shape == (scenario.steps, 8)
    rel = np.linalg.norm(recorded[:, 2:] - result.tau, axis=1) / np.linalg.norm(result.tau,
                                                                              axis=1)
    assert np.all(rel <= 1e-9), f"max relative difference {rel.max():.3g} at n = {rel.argmax()}"
    # the reference left the first waypoint towards the second
    assert result.eta_r[0, 0] == 1.0 and result.eta_r[-1, 0] > 1.0


def test_the_reference_node_serves_the_file_and_refuses_a_bad_one(ros_context, tmp_path):
    route = tmp_path / "route.yaml"
    route.write_text(ROUTE)
    node = ReferenceNode(context=ros_context, parameter_overrides=[
        Parameter("path", value="waypoints"), Parameter("waypoints_file", value=str(route))])
    try:
        assert node.sample(0).eta_r.tolist() == [1.0, 0.0, 2.0, 0.0, 0.0, 0.0]
        assert node.get_parameter("waypoints_file").value == str(route)
    finally:
        node.destroy_node()
    for overrides, message in (
            ({"path": "waypoints"}, "path = 'waypoints' needs a waypoints file"),
            ({"path": "helix", "waypoints_file": str(route)}, "needs path = 'waypoints'"),
            ({"path": "waypoints", "waypoints_file": str(tmp_path / "nope.yaml")},
             "cannot read the waypoints file")):
        with pytest.raises(ValueError, match=message):
            ReferenceNode(context=ros_context, parameter_overrides=[
                Parameter(k, value=v) for k, v in overrides.items()])


@pytest.mark.timeout(120)
@pytest.mark.parametrize("module", ["reference", "plant"])
def test_a_node_on_a_bad_file_exits_with_one_line(ros_domain, tmp_path, module):
    bad = tmp_path / "bad.yaml"
    bad.write_text("waypoints:\n  - [0, 0, 0]\n")
    proc = subprocess.run(
        [sys.executable, "-m", f"rov_adaptive_control.ros.nodes.{module}", "--ros-args",
         "-p", "path:=waypoints", "-p", f"waypoints_file:={bad}"],
        capture_output=True, text=True, timeout=100, env=dict(os.environ))
    assert proc.returncode == EXIT_REFUSED_AT_START, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "refused at start: waypoints_file" in lines[0] and "waypoint 0 must be 4" in lines[0]


@pytest.mark.timeout(60)
def test_rov_mission_on_a_bad_file_starts_nothing(run_mission, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("speed_max_mps: -1\nwaypoints: [[0, 0, 0, 0]]\n")
    proc, out = run_mission("--path", "waypoints", "--waypoints", str(bad), "--duration", "1")
    stdout, stderr = proc.communicate(timeout=50)
    assert proc.returncode == 2
    assert stderr.strip().splitlines()[-1].endswith(
        "speed_max_mps must be finite and > 0, got -1"), stderr
    assert "ROS_DOMAIN_ID" not in stdout and not out.exists()
