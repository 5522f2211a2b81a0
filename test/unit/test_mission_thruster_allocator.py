"""rov-mission --thruster-allocator: the processes it starts and what it refuses."""
from pathlib import Path

import pytest

from rov_adaptive_control.ros.mission import LOOP_NODES, node_commands, parse_args


def test_the_allocator_node_goes_between_the_controller_and_the_plants_thrusters():
    args = parse_args(["--vehicle", "bluerov2_heavy", "--thruster-allocator", "--param",
                       "thruster_allocator:failed_thrusters:=[T3]"])
    commands = node_commands(args, Path("/config"))
    assert set(commands) == {"plant_sim", "reference_path", "adaptive_controller",
                             "thruster_allocator"}
    allocator = commands["thruster_allocator"]
    assert "rov_adaptive_control.ros.nodes.allocator" in allocator
    assert "--params-file" not in allocator          # its declarations' defaults
    assert {"vehicle:=bluerov2_heavy", "h_s:=0.05", "failed_thrusters:=[T3]"} <= set(allocator)
    assert "allocate:=false" in commands["adaptive_controller"]
    assert "thrusters:=true" in commands["plant_sim"]
    assert "thruster_allocator" in LOOP_NODES


def test_without_the_option_no_allocator_node_and_its_parameters_are_refused(capsys):
    commands = node_commands(parse_args(["--vehicle", "bluerov2_heavy"]), Path("/config"))
    assert "thruster_allocator" not in commands
    assert not any("allocate:=false" in a for a in commands["adaptive_controller"])
    with pytest.raises(SystemExit):
        parse_args(["--param", "thruster_allocator:failed_thrusters:=[T3]"])
    assert "NODE one of" in capsys.readouterr().err


def test_a_vehicle_without_thrusters_is_refused_in_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        parse_args(["--thruster-allocator"])
    assert info.value.code == 2
    assert "--thruster-allocator: the vehicle 'paper_rov' has no thrusters" in \
        capsys.readouterr().err
