"""The waypoint path: rest to rest on straight segments, within its speed and acceleration
limits, the shorter turn, held at the end; its file format and its refusals."""
import math

import numpy as np
import pytest

from rov_adaptive_control.sim.reference.waypoints import (WaypointParams, WaypointPath,
                                                          load_waypoints, trapezoid)

H = 0.05


def finite_differences(path, t_end, h=H):
    t = np.arange(0.0, t_end, h)
    table = path.sample_many(t)
    return t, table


def test_segments_stay_within_the_limits_and_pass_every_waypoint_at_rest():
    params = WaypointParams(waypoints=((0.0, 0.0, 5.0, 0.0), (10.0, 0.0, 5.0, 0.0),
                                       (10.0, 4.0, 6.0, math.pi / 2), (10.0, 4.0, 6.0, 0.0)),
                            speed_max_mps=0.5, accel_max_mps2=0.1)
    path = WaypointPath(params)
    t, table = finite_differences(path, path.duration_s + 5.0)
    speed = np.linalg.norm(table.eta_r_dot[:, :3], axis=1)
    assert speed.max() <= 0.5 + 1e-12 and speed.max() > 0.49      # reaches the cruise
    assert np.abs(table.eta_r_dot[:, 3:]).max() <= 0.2 + 1e-12
    accel = np.diff(table.eta_r_dot, axis=0) / H
    assert np.linalg.norm(accel[:, :3], axis=1).max() <= 0.1 + 1e-9
    assert np.abs(accel[:, 3:]).max() <= 0.1 + 1e-9
    # position is the integral of the rate (trapezoid rule, the profile is piecewise linear)
    integral = table.eta_r[0] + np.concatenate([np.zeros((1, 6)), np.cumsum(
        0.5 * (table.eta_r_dot[1:] + table.eta_r_dot[:-1]) * H, axis=0)])
    np.testing.assert_allclose(table.eta_r, integral, atol=2e-3)
    # every waypoint is reached at rest, at the segments' ends
    ends = np.cumsum([seg[1] for seg in path._segments])
    for end, point in zip(ends, path.points[1:]):
        s = path.sample(end)
        np.testing.assert_allclose(s.eta_r, point, atol=1e-12)
        assert np.all(s.eta_r_dot == 0.0)
    # held at the last one
    last = path.sample(path.duration_s + 100.0)
    np.testing.assert_array_equal(last.eta_r, path.points[-1])
    assert np.all(last.eta_r_dot == 0.0) and np.all(last.v_r == 0.0)
    # the first segment (10 m at 0.5 m/s, 0.1 m/s^2): 5 s up, 15 s cruise, 5 s down
    assert path._segments[0][1] == pytest.approx(25.0)


def test_a_short_segment_is_a_triangle_and_a_turn_takes_the_shorter_way():
    path = WaypointPath(WaypointParams(waypoints=((0.0, 0.0, 0.0, 3.0), (0.4, 0.0, 0.0, -3.0)),
                                       speed_max_mps=1.0, accel_max_mps2=1.0,
                                       angular_speed_max_radps=10.0,
                                       angular_accel_max_radps2=10.0))
    # psi from 3 to -3 rad: the shorter turn is +0.283 rad, not -6 rad
    assert path.points[1][5] == pytest.approx(3.0 + (2 * math.pi - 6.0))
    duration = path._segments[0][1]
    assert duration == pytest.approx(2.0 * math.sqrt(0.4 / 1.0))    # triangle, a = 1 m/s^2
    peak = path.sample(duration / 2).eta_r_dot[0]
    assert peak == pytest.approx(math.sqrt(0.4)) and peak < 1.0


def test_sample_many_is_sample_bit_for_bit_and_the_polyline_holds_every_waypoint():
    path = WaypointPath(WaypointParams(waypoints=((0, 0, 0, 0), (3, 4, 0, 0), (3, 4, 2, 1.0))))
    t = np.arange(0.0, path.duration_s + 1.0, 0.37)
    table = path.sample_many(t)
    for k in (0, 5, len(t) // 2, len(t) - 1):
        s = path.sample(float(t[k]))
        np.testing.assert_array_equal(table.eta_r[k], s.eta_r)
        np.testing.assert_array_equal(table.eta_r_dot[k], s.eta_r_dot)
    poly = path.polyline(0.5)
    steps = np.linalg.norm(np.diff(poly[:, :3], axis=0), axis=1)
    assert steps.max() <= 0.5 + 1e-12
    for point in path.points:
        assert np.any(np.all(np.isclose(poly, point), axis=1))


def test_trapezoid_ends():
    assert trapezoid(10.0, 2.0, 0.125, -1.0) == (0.0, 0.0)
    assert trapezoid(10.0, 2.0, 0.125, 10.0) == (1.0, 0.0)
    sigma, rate = trapezoid(10.0, 2.0, 0.125, 5.0)
    assert rate == 0.125 and sigma == pytest.approx(0.5)


@pytest.mark.parametrize("field, value, message", [
    ("speed_max_mps", 0.0, "speed_max_mps must be finite and > 0"),
    ("accel_max_mps2", math.nan, "accel_max_mps2 must be finite and > 0"),
    ("waypoints", (), "hold at least one waypoint"),
    ("waypoints", ((0, 0, 0),), "waypoint 0 must be 4"),
    ("waypoints", ((0, 0, 0, 0), (1, 2, 3, math.inf)), "waypoint 1 must be 4"),
    ("waypoints", ((0, 0, 0, 0, math.pi / 2, 0),), "gimbal lock"),
])
def test_invalid_params_are_refused_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        WaypointPath(WaypointParams(**{field: value}))


def test_the_waypoints_file(tmp_path):
    good = tmp_path / "mission.yaml"
    good.write_text("speed_max_mps: 0.3\nwaypoints:\n  - [0, 0, 5, 0]\n  - [5, 0, 5, 0]\n")
    params = load_waypoints(good)
    assert params.speed_max_mps == 0.3 and len(params.waypoints) == 2
    assert WaypointPath(params).sample(1e6).eta_r[0] == 5.0
    for text, message in (("waypoints: []\n", "at least one"),
                          ("speed: 1\nwaypoints: [[0, 0, 0, 0]]\n", "unknown keys"),
                          ("[1, 2]\n", "a mapping with 'waypoints'"),
                          ("waypoints: [[0, 0, 0, x]]\n", "waypoint 0")):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(ValueError, match=message):
            load_waypoints(bad)


def test_a_file_that_is_not_yaml_or_whose_waypoints_are_no_list_is_refused_in_one_line(
        tmp_path):
    for text, message in (("waypoints: [\n", r"not YAML at line 2, column 1: "),
                          ("waypoints: 5\n", "waypoints must be a list"),
                          ("speed_max_mps: fast\nwaypoints: [[0, 0, 0, 0]]\n",
                           "speed_max_mps must be finite and > 0, got 'fast'")):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(ValueError, match=message) as error:
            load_waypoints(bad)
        assert "\n" not in str(error.value) and str(error.value).startswith(f"{bad}: ")


def test_make_path_of_a_file_scales_positions_and_sets_the_speed_limit(tmp_path):
    from rov_adaptive_control.sim.reference import make_path

    f = tmp_path / "w.yaml"
    f.write_text("waypoints:\n  - [0, 0, 2, 0]\n  - [8, 0, 2, 1.0]\n")
    plain = make_path("waypoints", waypoints_file=str(f))
    assert plain.sample(1e6).eta_r.tolist() == [8.0, 0.0, 2.0, 0.0, 0.0, 1.0]
    scaled = make_path("waypoints", 0.5, 0.2, waypoints_file=str(f))
    assert scaled.sample(1e6).eta_r.tolist() == [4.0, 0.0, 1.0, 0.0, 0.0, 1.0]
    assert scaled.params.speed_max_mps == 0.2
    t = np.linspace(0.0, scaled.duration_s, 2001)
    speed = np.linalg.norm(scaled.sample_many(t).eta_r_dot[:, :3], axis=1)
    assert speed.max() <= 0.2 + 1e-12
    for name, file, message in (("waypoints", "", "needs a waypoints file"),
                                ("helix", str(f), "needs path = 'waypoints'")):
        with pytest.raises(ValueError, match=message):
            make_path(name, waypoints_file=file)
