"""Reference paths: analytic derivatives, v_r, the paper mission's geometry (note,
'The "paper mission" scenario'), the helix and the lawnmower survey, parameter checks."""
import dataclasses
import math

import numpy as np
import pytest

from rov_adaptive_control.model.kinematics import GimbalLockError, J
from rov_adaptive_control.sim.reference import (
    Helix, HelixParams, LawnmowerParams, LawnmowerSurvey, PaperMission, PaperMissionParams,
    ReferencePath, make_path)
from rov_adaptive_control.sim.reference.base import ReferenceSample
from rov_adaptive_control.sim.reference.timing import (
    ramp_distance, ramp_distance_many, ramp_speed, ramp_speed_many, ramp_time_at_distance,
    smoothstep, smoothstep_derivative, smoothstep_derivative_many, smoothstep_many)

FD_STEP_S = 1e-5
# Central differences with a 1e-5 s step: truncation ~ h^2 |eta'''| and rounding
# ~ 1e-16 |eta| / h, both far below this.
FD_TOL = 1e-6
JOINT_MARGIN_S = 1e-3
MISSION_T_END_S = 600.0  # more than two laps


def central_difference(path: ReferencePath, t_s: float) -> np.ndarray:
    return (path.sample(t_s + FD_STEP_S).eta_r - path.sample(t_s - FD_STEP_S).eta_r) / (
        2.0 * FD_STEP_S)


def random_times_away_from(joints_s, t_end_s: float, n: int, seed: int) -> np.ndarray:
    times = np.random.default_rng(seed).uniform(0.0, t_end_s, 4 * n)
    gap = np.min(np.abs(times[:, None] - np.asarray(joints_s)[None, :]), axis=1)
    return times[gap > JOINT_MARGIN_S][:n]


def mission_joint_times_s(mission: PaperMission, t_end_s: float) -> list:
    p = mission.params
    laps = math.ceil(p.U_mps * t_end_s / mission.lap_length_m) + 1
    return [ramp_time_at_distance(k * mission.lap_length_m + sigma, p.U_mps, p.T_r_s)
            for k in range(laps) for sigma in mission.segment_start_distances_m]


def fd_cases():
    mission = PaperMission()
    # Where an arc meets a straight psi_r_dot jumps between 0 and U/R, so the finite
    # difference is meaningless there (note): sample at least 1e-3 s away from those joints.
    # Extra times on the start-up ramp t < T_r, where s(t) is a quartic.
    yield "paper_mission", mission, np.concatenate([
        random_times_away_from(mission_joint_times_s(mission, MISSION_T_END_S),
                               MISSION_T_END_S, 300, seed=1),
        np.random.default_rng(11).uniform(0.0, mission.params.T_r_s, 30)])
    helix = Helix()
    yield "helix", helix, np.concatenate([
        np.random.default_rng(2).uniform(0.0, 400.0, 300),
        np.random.default_rng(12).uniform(0.0, helix.params.T_r_s, 30)])
    survey = LawnmowerSurvey()
    # The survey switches formula at its leg/turn joints; see test_lawnmower_rate_is_continuous
    # for the joints themselves.
    t_end = survey.phase_boundaries_s[-1] + 20.0
    yield "lawnmower", survey, random_times_away_from(
        survey.phase_boundaries_s, t_end, 300, seed=3)


FD_CASES = list(fd_cases())


@pytest.mark.parametrize("name, path, times", FD_CASES, ids=[c[0] for c in FD_CASES])
def test_eta_r_dot_matches_finite_difference(name, path, times):
    assert len(times) >= 250
    for t_s in times:
        np.testing.assert_allclose(path.sample(t_s).eta_r_dot, central_difference(path, t_s),
                                   rtol=FD_TOL, atol=FD_TOL, err_msg=f"{name} at t = {t_s} s")


@pytest.mark.parametrize("name, path, times", FD_CASES, ids=[c[0] for c in FD_CASES])
def test_v_r_is_body_velocity_of_eta_r_dot(name, path, times):
    for t_s in times[:100]:
        sample = path.sample(t_s)
        assert sample.t_s == t_s
        assert sample.eta_r.shape == sample.eta_r_dot.shape == sample.v_r.shape == (6,)
        np.testing.assert_allclose(J(sample.eta_r) @ sample.v_r, sample.eta_r_dot,
                                   rtol=0.0, atol=1e-12, err_msg=f"{name} at t = {t_s} s")


def test_sample_arrays_are_read_only():
    sample = PaperMission().sample(20.0)
    with pytest.raises(ValueError):
        sample.eta_r[0] = 1.0


@pytest.mark.parametrize("path", [PaperMission(), Helix(), LawnmowerSurvey()],
                         ids=["paper_mission", "helix", "lawnmower"])
def test_polyline_rows_are_poses_on_the_path(path):
    rows = path.polyline(1.0)
    assert rows.ndim == 2 and rows.shape[1] == 6 and len(rows) > 50
    # Steps are planar arc length (s of docs/equations.md §3) or, on survey legs, 3-D:
    # chords <= ds_m.
    np.testing.assert_array_less(np.linalg.norm(np.diff(rows[:, :2], axis=0), axis=1),
                                 1.0 + 1e-9)
    np.testing.assert_allclose(rows[0], path.sample(0.0).eta_r, atol=1e-12)
    with pytest.raises(ValueError, match="ds_m"):
        path.polyline(0.0)


# --- paper mission -------------------------------------------------------------------------

def test_mission_starts_at_rest_at_origin():
    sample = PaperMission().sample(0.0)
    np.testing.assert_array_equal(sample.eta_r, [0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(sample.eta_r_dot, np.zeros(6))


def test_mission_lap_length():
    assert PaperMission().lap_length_m == pytest.approx(262.83, abs=0.01)


def test_mission_closes_each_lap_with_psi_plus_two_pi():
    mission = PaperMission()
    p = mission.params
    start = mission.sample(0.0).eta_r
    for lap in (1, 2):
        t_lap = ramp_time_at_distance(lap * mission.lap_length_m, p.U_mps, p.T_r_s)
        np.testing.assert_allclose(mission.sample(t_lap).eta_r,
                                   start + [0, 0, 0, 0, 0, 2 * math.pi * lap], atol=1e-9)


def test_mission_bounding_box_and_right_turns():
    rows = PaperMission().polyline(0.05)
    extent = rows[:, :3].max(axis=0) - rows[:, :3].min(axis=0)
    np.testing.assert_allclose(extent[:2], [100.0, 40.0], atol=1e-6)
    # Right turns: the first corner heads from north (+x) to east (+y).
    assert rows[:, 1].min() == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(rows[:, 5]) >= 0.0)
    np.testing.assert_array_equal(rows[:, 3:5], 0.0)


def test_mission_depth_profile():
    mission = PaperMission()
    p = mission.params
    starts = mission.segment_start_distances_m  # side 1, corner, side 2, corner, side 3, ...
    for lap in (0, 1):
        offset = lap * mission.lap_length_m

        def depth(sigma):
            t_s = ramp_time_at_distance(offset + sigma, p.U_mps, p.T_r_s)
            return mission.sample(t_s).eta_r[2]

        for side in (0, 4):
            level = starts[side] + p.dive_offset_m + p.dive_ramp_m
            for sigma in np.linspace(level, level + p.dive_level_m, 11):
                assert depth(sigma) == pytest.approx(15.0, abs=1e-12)
            assert depth(starts[side] + 0.5 * p.dive_offset_m) == pytest.approx(5.0, abs=1e-12)
        for side in (2, 6):
            for sigma in np.linspace(starts[side], starts[side] + p.L2_m, 11):
                assert depth(sigma) == pytest.approx(5.0, abs=1e-12)


def test_mission_event_times_and_points():
    mission = PaperMission()
    t_a, t_b = mission.mass_event_times_s
    assert t_a == pytest.approx(45.0, abs=1e-4)
    assert t_b == pytest.approx(176.4159, abs=1e-4)
    np.testing.assert_allclose(mission.mass_event_points(), [[40.0, 0.0, 15.0], [40.0, 40.0, 15.0]],
                               atol=1e-9)
    for t_s, point in zip(mission.mass_event_times_s, mission.mass_event_points()):
        np.testing.assert_allclose(mission.sample(t_s).eta_r[:3], point, atol=1e-9)


def test_mission_planar_speed_is_U_after_ramp():
    mission = PaperMission()
    for t_s in np.random.default_rng(4).uniform(mission.params.T_r_s, 600.0, 200):
        assert np.hypot(*mission.sample(t_s).eta_r_dot[:2]) == pytest.approx(1.0, abs=1e-12)
    assert np.hypot(*mission.sample(5.0).eta_r_dot[:2]) < 1.0


def test_mission_scales_with_its_parameters():
    mission = PaperMission(PaperMissionParams(U_mps=0.5, T_r_s=4.0))
    # t = T_r/2 + (distance - ...) / U with s(T_r) = U T_r / 2.
    assert mission.mass_event_times_s[0] == pytest.approx(4.0 + (40.0 - 1.0) / 0.5, abs=1e-9)


# --- helix ---------------------------------------------------------------------------------

def test_helix_radius_heading_and_descent():
    params = HelixParams(centre_x_m=3.0, centre_y_m=-2.0, radius_m=7.0, descent_per_turn_m=1.5,
                         psi0_rad=0.4)
    helix = Helix(params)
    for t_s in np.random.default_rng(5).uniform(0.0, 300.0, 200):
        sample = helix.sample(t_s)
        radius = np.hypot(sample.eta_r[0] - 3.0, sample.eta_r[1] + 2.0)
        assert radius == pytest.approx(7.0, abs=1e-12)
        # Heading tangent to the circle: the body velocity has no sway.
        assert sample.v_r[1] == pytest.approx(0.0, abs=1e-12)
    turn = helix.polyline(0.1)
    assert turn[-1, 2] - turn[0, 2] == pytest.approx(1.5, abs=1e-12)
    assert turn[-1, 5] - turn[0, 5] == pytest.approx(2.0 * math.pi, abs=1e-12)


def test_helix_starts_at_rest_at_origin():
    sample = Helix().sample(0.0)
    np.testing.assert_allclose(sample.eta_r, [0.0, 0.0, 5.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(sample.eta_r_dot, np.zeros(6))


# --- lawnmower -----------------------------------------------------------------------------

def test_lawnmower_passes_every_waypoint_at_rest():
    survey = LawnmowerSurvey()
    waypoints = survey.params.waypoints_m
    assert len(survey.waypoint_arrival_times_s) == len(waypoints)
    for t_s, point in zip(survey.waypoint_arrival_times_s, waypoints):
        sample = survey.sample(t_s)
        np.testing.assert_allclose(sample.eta_r[:3], point, atol=1e-9)
        np.testing.assert_allclose(sample.eta_r_dot, np.zeros(6), atol=1e-12)


def test_lawnmower_holds_at_the_end():
    survey = LawnmowerSurvey()
    end = survey.sample(survey.phase_boundaries_s[-1])
    for t_s in (1.0, 100.0, 1e4):
        later = survey.sample(survey.phase_boundaries_s[-1] + t_s)
        np.testing.assert_allclose(later.eta_r, end.eta_r, atol=1e-12)
        np.testing.assert_array_equal(later.eta_r_dot, np.zeros(6))
    np.testing.assert_allclose(end.eta_r[:3], survey.params.waypoints_m[-1], atol=1e-9)


def test_lawnmower_leg_timing_heading_and_turns():
    survey = LawnmowerSurvey()
    arrivals = survey.waypoint_arrival_times_s
    # Leg 1: 40 m at mean U = 0.5 m/s, peak speed 1.875 U at mid-leg, heading along the leg.
    assert arrivals[1] == pytest.approx(80.0, abs=1e-12)
    mid = survey.sample(40.0)
    np.testing.assert_allclose(mid.eta_r, [20.0, 0.0, 8.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(mid.eta_r_dot, [1.875 * 0.5, 0, 0, 0, 0, 0], atol=1e-12)
    # Turn in place at (40, 0): right by pi/2 at mean rate 0.2 rad/s, before leg 2.
    turn_end_s = 80.0 + 0.5 * math.pi / 0.2
    assert survey.phase_boundaries_s[2] == pytest.approx(turn_end_s, abs=1e-12)
    during = survey.sample(80.0 + 0.25 * math.pi / 0.2)
    np.testing.assert_allclose(during.eta_r, [40.0, 0.0, 8.0, 0.0, 0.0, 0.25 * math.pi],
                               atol=1e-12)
    assert during.eta_r_dot[5] == pytest.approx(1.875 * 0.2, abs=1e-12)
    # psi stays continuous: right, right, left, left, right, right.
    psi_after = [survey.sample(t).eta_r[5] for t in arrivals[1:]]
    np.testing.assert_allclose(psi_after, np.array([0, 1, 2, 1, 0, 1, 2]) * 0.5 * math.pi,
                               atol=1e-12)


def test_lawnmower_shortest_turn_and_vertical_leg():
    params = LawnmowerParams(waypoints_m=((0, 0, 2), (10, 0, 2), (10, 0, 6), (20, 1, 6)),
                             U_mps=1.0, turn_rate_rps=0.5)
    survey = LawnmowerSurvey(params)
    # The dive keeps heading 0; the last leg needs a small left-or-right turn, not 2 pi minus it.
    headings = [survey.sample(t).eta_r[5] for t in survey.waypoint_arrival_times_s]
    np.testing.assert_allclose(headings, [0.0, 0.0, 0.0, math.atan2(1, 10)], atol=1e-12)
    left = LawnmowerSurvey(LawnmowerParams(waypoints_m=((0, 0, 0), (1, 0, 0), (1, -1, 0))))
    assert left.sample(1e3).eta_r[5] == pytest.approx(-0.5 * math.pi, abs=1e-12)


def test_lawnmower_rate_is_continuous_at_joints():
    # S' and S'' vanish at 0 and 1, so eta_r is C^2 across leg/turn joints: the finite
    # difference matches even straddling one.
    survey = LawnmowerSurvey()
    for t_s in survey.phase_boundaries_s[1:]:
        np.testing.assert_allclose(survey.sample(t_s).eta_r_dot,
                                   central_difference(survey, t_s), atol=FD_TOL)


# --- factory and validation ----------------------------------------------------------------

def test_make_path():
    assert isinstance(make_path("paper_mission"), PaperMission)
    assert make_path("helix", radius_m=5.0).params.radius_m == 5.0
    assert isinstance(make_path("lawnmower", U_mps=0.3), LawnmowerSurvey)
    with pytest.raises(ValueError, match=r"'circle'.*paper_mission, helix, lawnmower"):
        make_path("circle")


@pytest.mark.parametrize("params_class, field, value", [
    (PaperMissionParams, "L1_m", -80.0),
    (PaperMissionParams, "L2_m", 0.0),
    (PaperMissionParams, "R_m", float("nan")),
    (PaperMissionParams, "U_mps", 0.0),
    (PaperMissionParams, "T_r_s", -1.0),
    (PaperMissionParams, "z0_m", -5.0),
    (PaperMissionParams, "z_floor_m", 4.0),
    (PaperMissionParams, "dive_ramp_m", 0.0),
    (PaperMissionParams, "dive_level_m", -1.0),
    (PaperMissionParams, "dive_offset_m", float("inf")),
    (PaperMissionParams, "L1_m", 69.0),  # dive of 10 + 25 + 10 + 25 m no longer fits
    (HelixParams, "radius_m", 0.0),
    (HelixParams, "U_mps", -1.0),
    (HelixParams, "descent_per_turn_m", float("nan")),
    (HelixParams, "psi0_rad", "north"),
    (LawnmowerParams, "U_mps", 0.0),
    (LawnmowerParams, "turn_rate_rps", -0.1),
    (LawnmowerParams, "waypoints_m", ((0.0, 0.0, 1.0),)),
    (LawnmowerParams, "waypoints_m", ((0.0, 0.0), (1.0, 0.0))),
    (LawnmowerParams, "waypoints_m", ((0.0, 0.0, 1.0), (0.0, 0.0, 1.0))),
    (LawnmowerParams, "waypoints_m", ((0.0, 0.0, 1.0), (1.0, float("nan"), 1.0))),
    (LawnmowerParams, "waypoints_m", ((0.0, 0.0, 1.0), (1.0, 2.0))),
])
def test_validation_names_field_and_value(params_class, field, value):
    params = params_class(**{field: value})
    with pytest.raises(ValueError, match=rf"{params_class.__name__}\.{field} must") as info:
        params.validate()
    assert repr(value) in str(info.value)
    path_class = {PaperMissionParams: PaperMission, HelixParams: Helix,
                  LawnmowerParams: LawnmowerSurvey}[params_class]
    with pytest.raises(ValueError, match=field):
        path_class(params)


def test_default_parameters_are_valid():
    for params in (PaperMissionParams(), HelixParams(), LawnmowerParams()):
        params.validate()


def boundary_times(path: ReferencePath, t_end_s: float) -> np.ndarray:
    """Where the path switches formula: segment and dive joints, mass events, the end of the
    ramp, phase boundaries; each with its floating-point neighbours."""
    if isinstance(path, PaperMission):
        p = path.params
        dives = [d + offset for d in path._dive_starts_m()
                 for offset in (0.0, p.dive_ramp_m, p.dive_ramp_m + p.dive_level_m,
                                2.0 * p.dive_ramp_m + p.dive_level_m)]
        laps = math.ceil(p.U_mps * t_end_s / path.lap_length_m) + 1
        joints = mission_joint_times_s(path, t_end_s) + [
            ramp_time_at_distance(k * path.lap_length_m + d, p.U_mps, p.T_r_s)
            for k in range(laps) for d in dives] + list(path.mass_event_times_s)
    elif isinstance(path, LawnmowerSurvey):
        joints = list(path.phase_boundaries_s)
    else:
        joints = []
    joints = np.array(joints + [0.0, path.params.T_r_s if hasattr(path.params, "T_r_s")
                                else 0.0])
    return np.concatenate([joints, np.nextafter(joints, -np.inf), np.nextafter(joints, np.inf)])


@pytest.mark.parametrize("name", ["paper_mission", "helix", "lawnmower"])
def test_sample_many_is_sample_at_every_time(name):
    path = make_path(name)
    t_end = 700.0
    times = np.concatenate([np.arange(int(t_end / 0.05) + 1) * 0.05,
                            np.random.default_rng(4).uniform(-5.0, t_end, 2000),
                            boundary_times(path, t_end), [-1.0]])
    table = path.sample_many(times)
    assert len(table) == len(times)
    for n, t_s in enumerate(times.tolist()):
        expected, row = path.sample(t_s), table.sample(n)
        assert row.t_s == expected.t_s == t_s
        for field in ("eta_r", "eta_r_dot", "v_r"):
            # Bit for bit: simulate() runs on the table, the ROS reference node on sample.
            np.testing.assert_array_equal(getattr(row, field), getattr(expected, field),
                                          err_msg=f"{name} {field} at t = {t_s!r} s")


def test_reference_table_is_read_only():
    table = Helix().sample_many([0.0, 1.0])
    row = table.sample(1)
    assert isinstance(row, ReferenceSample) and row.t_s == 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        row.t_s = 2.0
    for array in (table.t_s, table.eta_r, table.eta_r_dot, table.v_r, row.eta_r,
                  row.eta_r_dot, row.v_r):
        with pytest.raises(ValueError):
            array[0] = 1.0


class _Vertical(ReferencePath):
    """Pitch up to +pi/2 at t = 1 s: J^-1 is undefined there."""

    def _pose_and_rate(self, t_s):
        return np.array([0.0, 0.0, 0.0, 0.0, 0.5 * math.pi * t_s, 0.0]), np.zeros(6)

    def _poses_and_rates(self, t_s):
        eta = np.zeros((len(t_s), 6))
        eta[:, 4] = 0.5 * math.pi * t_s
        return eta, np.zeros((len(t_s), 6))

    def polyline(self, ds_m):
        return np.zeros((1, 6))


def test_sample_many_refuses_gimbal_lock_like_sample():
    path = _Vertical()
    path.sample_many([0.0, 0.5])
    with pytest.raises(GimbalLockError):
        path.sample(1.0)
    with pytest.raises(GimbalLockError, match="t = 1.0 s"):
        path.sample_many([0.0, 0.5, 1.0])


def test_timing_laws_many_are_the_scalar_laws():
    rng = np.random.default_rng(5)
    t = np.concatenate([rng.uniform(-2.0, 30.0, 3000), [0.0, 10.0, np.nextafter(10.0, 0.0),
                                                        np.nan]])
    x = np.concatenate([rng.uniform(-0.5, 1.5, 3000), [0.0, 1.0, -0.0, 5e-324, np.nan]])
    for many, scalar, args in ((ramp_distance_many, ramp_distance, (t, 1.3, 10.0)),
                               (ramp_speed_many, ramp_speed, (t, 1.3, 10.0)),
                               (smoothstep_many, smoothstep, (x,)),
                               (smoothstep_derivative_many, smoothstep_derivative, (x,))):
        expected = [scalar(v, *args[1:]) for v in args[0].tolist()]
        np.testing.assert_array_equal(many(*args), expected, err_msg=many.__name__)
