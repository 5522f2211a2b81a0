"""rov-mission's start-gate counts (ros/start_gate.py): in lock-step the controller's and the
reference's first outputs wait for every reader of the whole run their writers must match."""
from pathlib import Path

import pytest

from rov_adaptive_control.ros.mission import node_commands, parse_args


def gate(commands, node):
    return {a.partition(":=")[0]: int(a.partition(":=")[2]) for a in commands[node]
            if a.startswith("min_") and a.partition(":=")[0].endswith("_subscribers")
            and a.partition(":=")[0] not in ("min_odometry_subscribers",
                                             "min_ground_truth_subscribers")}


@pytest.mark.parametrize("argv, wrench, state, reference, window", [
    ([], 2, 1, 1, 1),                                    # plant + monitor; controller
    (["--record", "r.mcap"], 3, 2, 2, 2),                # + the recorder
    (["--vehicle", "bluerov2_heavy", "--thruster-allocator"], 2, 1, 1, 1),   # the allocator
    (["--vehicle", "bluerov2_heavy", "--param", "plant_sim:thrusters:=true"], 1, 1, 1, 1),
])
def test_lockstep_gates_count_the_runs_readers(argv, wrench, state, reference, window):
    commands = node_commands(parse_args(argv), Path("/config"))
    assert gate(commands, "adaptive_controller") == {"min_wrench_subscribers": wrench,
                                                     "min_state_subscribers": state}
    assert gate(commands, "reference_path") == {"min_reference_subscribers": reference,
                                                "min_window_subscribers": window}


def test_real_time_and_overrides():
    commands = node_commands(parse_args(["--mode", "realtime"]), Path("/config"))
    assert gate(commands, "adaptive_controller") == gate(commands, "reference_path") == {}
    commands = node_commands(parse_args(
        ["--param", "adaptive_controller:min_state_subscribers:=0"]), Path("/config"))
    assert commands["adaptive_controller"][-1] == "min_state_subscribers:=0"   # the user's last


def timeout_samples(commands):
    return [int(a.partition(":=")[2]) for a in commands["adaptive_controller"]
            if a.startswith("input_timeout_samples:=")]


@pytest.mark.parametrize("h, samples", [(0.05, 3), (0.1, 3), (0.01, 15), (0.004, 38),
                                        (0.0075, 20)])
def test_real_time_gap_limit_keeps_its_span_in_time(h, samples):
    """input_timeout_samples in real time: the samples in 0.15 s, at least the default 3;
    lock-step keeps the declaration's value (the parameters file's)."""
    argv = ["--mode", "realtime", "--h", str(h)]
    assert timeout_samples(node_commands(parse_args(argv), Path("/config"))) == [samples]
    assert timeout_samples(node_commands(parse_args(["--h", str(h)]), Path("/config"))) == []
    user = node_commands(parse_args(argv + ["--param",
                                            "adaptive_controller:input_timeout_samples:=5"]),
                         Path("/config"))
    assert timeout_samples(user)[-1] == 5                              # the user's wins
