"""Paths scaled to a vehicle: make_path's scale (every length and depth) and speed_mps, the
node parameters path_scale and path_speed_mps, and the small-vehicle defaults."""
import math

import numpy as np
import pytest

from rov_adaptive_control.parameters.plant import PLANT_SIM, scenario as plant_scenario
from rov_adaptive_control.parameters.reference import REFERENCE_PATH
from rov_adaptive_control.sim.reference import (BUILT_IN_PATHS, SMALL_VEHICLE_SCALE,
                                                SMALL_VEHICLE_SPEED_MPS, make_path)
from rov_adaptive_control.sim.scenario import Scenario, scenario_path

TIMES_S = np.linspace(0.0, 400.0, 801)


@pytest.mark.parametrize("name", BUILT_IN_PATHS)
def test_unscaled_path_is_the_path_itself(name):
    assert make_path(name, 1.0, None).params is not None
    assert make_path(name, 1.0, None).params == make_path(name).params
    a, b = make_path(name).sample_many(TIMES_S), make_path(name, 1.0).sample_many(TIMES_S)
    np.testing.assert_array_equal(a.eta_r, b.eta_r)


@pytest.mark.parametrize("name", BUILT_IN_PATHS)
def test_scaling_size_and_speed_together_is_a_similarity(name):
    """Lengths and speed both times k: the same motion, k times smaller: position k times
    the original's at every t, the same attitude, the same event times."""
    k = 0.25
    big = make_path(name)
    small = make_path(name, k, k * big.params.U_mps)
    a, b = big.sample_many(TIMES_S), small.sample_many(TIMES_S)
    np.testing.assert_allclose(b.eta_r[:, :3], k * a.eta_r[:, :3], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.eta_r[:, 3:], a.eta_r[:, 3:], atol=1e-9)
    np.testing.assert_allclose(b.eta_r_dot[:, :3], k * a.eta_r_dot[:, :3], atol=1e-9)
    np.testing.assert_allclose(small.mass_event_times_s, big.mass_event_times_s, rtol=1e-12)


def test_small_vehicle_mission_is_a_quarter_rectangle_at_half_a_metre_per_second():
    assert (SMALL_VEHICLE_SCALE, SMALL_VEHICLE_SPEED_MPS) == (0.25, 0.5)
    path = make_path("paper_mission", SMALL_VEHICLE_SCALE, SMALL_VEHICLE_SPEED_MPS)
    p = path.params
    assert (p.L1_m, p.L2_m, p.R_m, p.z0_m, p.z_floor_m) == (20.0, 5.0, 2.5, 1.25, 3.75)
    assert path.lap_length_m == pytest.approx(0.25 * make_path("paper_mission").lap_length_m)
    # after the ramp, on side 1 (before its dive), the planar speed is 0.5 m/s, heading north
    t = 10.0 + 1.0
    sample = path.sample(t)
    assert math.hypot(*sample.eta_r_dot[:2]) == pytest.approx(0.5, rel=1e-12)
    assert sample.eta_r_dot[1] == pytest.approx(0.0, abs=1e-12)
    heights = path.sample_many(TIMES_S).eta_r[:, 2]
    assert heights.min() == pytest.approx(1.25) and heights.max() == pytest.approx(3.75)


def test_small_helix_and_lawnmower_keep_their_shape_at_a_quarter_size():
    helix = make_path("helix", 0.25, 0.5)
    eta = helix.sample_many(TIMES_S).eta_r
    radius = np.hypot(eta[:, 0] - helix.params.centre_x_m, eta[:, 1] - helix.params.centre_y_m)
    np.testing.assert_allclose(radius, 2.5, rtol=1e-12)
    mower = make_path("lawnmower", 0.25, 0.25)
    np.testing.assert_allclose(mower.params.waypoints_m,
                               0.25 * np.asarray(make_path("lawnmower").params.waypoints_m))
    assert mower.params.U_mps == 0.25


@pytest.mark.parametrize("scale, speed, named", [(0.0, None, "scale"), (-1.0, None, "scale"),
                                                 (math.nan, None, "scale"),
                                                 (1.0, 0.0, "speed_mps")])
def test_a_bad_scale_or_speed_is_refused_naming_it(scale, speed, named):
    with pytest.raises(ValueError, match=named):
        make_path("helix", scale, speed)


def test_nodes_declare_the_same_path_scale_and_speed_and_the_scenario_uses_them():
    assert PLANT_SIM["path_scale"] is REFERENCE_PATH["path_scale"]
    assert PLANT_SIM["path_speed_mps"] is REFERENCE_PATH["path_speed_mps"]
    values = {d.name: d.default for d in PLANT_SIM}
    assert values["path_scale"] == 1.0 and values["path_speed_mps"] is None
    values.update(path_scale=0.25, path_speed_mps=0.5)
    scenario = plant_scenario(values)
    assert scenario_path(scenario).params == \
        make_path("paper_mission", 0.25, 0.5).params
    assert scenario_path(Scenario()).params == make_path("paper_mission").params
    with pytest.raises(ValueError, match="path_scale"):
        PLANT_SIM["path_scale"].validate(0.0)


def test_rov_mission_hands_path_scale_and_speed_to_the_plant_and_the_reference_only():
    from pathlib import Path

    from rov_adaptive_control.ros.mission import node_commands, parse_args

    def handed(argv_list):
        commands = node_commands(parse_args(argv_list), Path("cfg"))
        return {node: [argv[i + 1] for i, a in enumerate(argv)
                       if a == "-p" and argv[i + 1].startswith("path_")]
                for node, argv in commands.items()}

    scaled = handed(["--path-scale", "0.25", "--path-speed", "0.5"])
    for node in ("plant_sim", "reference_path"):
        assert scaled[node] == ["path_scale:=0.25", "path_speed_mps:=0.5"], node
    assert scaled["adaptive_controller"] == []
    # left out, the speed is not handed at all (unset: the path's own)
    assert handed([])["reference_path"] == ["path_scale:=1.0"]
