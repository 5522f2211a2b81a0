"""config/sros2/rov_policy.xml (issue #14): generated from the graph of a running mission
(python -m rov_adaptive_control.ros.sros2_policy), it allows exactly what such a mission
uses; and Enforce without security artifacts never runs a node open."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import DEADLINE_S
from rov_adaptive_control.ros.sros2_policy import (DEFAULT_OUT, MISSIONS, TUNING,
                                                   TUNING_NODE, allowed, mission_args,
                                                   policy_xml, union, wait_for_graph)

# The settled graph of each mission run here, for the union's test after them.
GRAPHS = {}


def test_policy_xml_reads_back_as_the_graph_plus_the_tuning_console():
    graph = {"/plant_sim": {"publish": {"/rov/odometry", "/rosout"}, "subscribe": {"/rov/wrench"},
                            "reply": {"/plant_sim/get_parameters"}, "request": set()},
             "/vehicle/adaptive_controller": {"publish": {"/vehicle/rov/wrench"},
                                              "subscribe": set(), "reply": set(),
                                              "request": {"/x/y"}}}
    text = policy_xml(graph)
    assert allowed(text) == dict(graph, **{TUNING_NODE: TUNING})
    assert '<enclave path="/rov/plant">' in text and '<enclave path="/rov/controller">' in text
    assert '<profile ns="/vehicle" node="adaptive_controller">' in text


@pytest.mark.timeout(600)
@pytest.mark.parametrize("mission", list(MISSIONS))
def test_the_policy_covers_a_running_mission(mission, run_mission, ros_context, tmp_path):
    from rclpy.node import Node

    proc, _out = run_mission(*mission_args(tmp_path, mission))
    probe = Node("_policy_check", context=ros_context, start_parameter_services=False,
                 enable_rosout=False)
    policy = allowed(DEFAULT_OUT.read_text())
    # A graph that settled while a node was still creating an endpoint (the monitor's
    # ground-truth reader follows a parameter reply, slow on a loaded machine) is a part of
    # the mission's: look again until two settled graphs agree or something outside the
    # policy shows.
    end = time.monotonic() + DEADLINE_S * 5
    previous = None
    try:
        while True:
            graph = wait_for_graph(probe, MISSIONS[mission][1],
                                   max(end - time.monotonic(), 1.0),
                                   alive=lambda: proc.poll() is None)
            missing = {(node, kind, name) for node, kinds in graph.items()
                       for kind, names in kinds.items() for name in names
                       if name not in policy.get(node, {}).get(kind, set())}
            if missing or graph == previous or time.monotonic() > end:
                break
            previous = graph
    finally:
        probe.destroy_node()
    assert not missing, ("the policy denies what the mission uses; run python -m "
                         f"rov_adaptive_control.ros.sros2_policy: {sorted(missing)}")
    GRAPHS[mission] = graph
    assert {"/adaptive_controller/get_type_description", "/plant_sim/set_parameters"} <= \
        set().union(*(kinds["reply"] for kinds in graph.values()))
    assert "/parameter_events" in graph["/plant_sim"]["publish"]
    if mission != "paper_rov":
        assert "/rov/wrench/applied" in graph["/plant_sim"]["publish"]
        assert "/rov/thrusters/command" in graph["/plant_sim"]["subscribe"]
    if mission == "thruster_allocator":
        assert {"/rov/wrench", "/rov/wrench/applied"} <= \
            graph["/thruster_allocator"]["subscribe"]
        assert "/rov/thrusters/command" in graph["/thruster_allocator"]["publish"]


def test_the_policy_allows_nothing_beyond_the_missions():
    """Exactly the union of the missions' endpoints, plus the tuning console (after the
    missions' tests above, in this process)."""
    if set(GRAPHS) != set(MISSIONS):
        pytest.skip(f"needs the graphs of every mission's test in this run, has {sorted(GRAPHS)}")
    assert allowed(DEFAULT_OUT.read_text()) == dict(union(GRAPHS.values()),
                                                    **{TUNING_NODE: TUNING})


def test_enforce_without_artifacts_fails_closed(ros_domain, tmp_path):
    """Enforce with an empty keystore: the node never starts (here: the PyPI Fast DDS has no
    security libraries; on an install with them: no artifacts for the enclave)."""
    (tmp_path / "keys" / "enclaves" / "rov" / "plant").mkdir(parents=True)
    env = dict(os.environ, ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce",
               ROS_SECURITY_KEYSTORE=str(tmp_path / "keys"))
    script = ("import rclpy; from rclpy.node import Node\n"
              "rclpy.init(args=['--ros-args', '--enclave', '/rov/plant'])\n"
              "Node('plant_sim'); print('NODE STARTED')\n")
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                            text=True, timeout=DEADLINE_S)
    assert result.returncode != 0 and "NODE STARTED" not in result.stdout
    assert "security" in result.stderr.lower()
