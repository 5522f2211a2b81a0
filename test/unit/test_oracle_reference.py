"""The paper mission's reference against closed forms written here.

Geometry (NED, m): start at the origin heading north (+x, psi = 0) at depth 5 m; sides of
80 and 20 m joined by right-hand quarter circles of R = 10 m (psi increasing), so the lap
visits (80, 0) -> (90, 10) -> (90, 30) -> (80, 40) -> (0, 40) -> (-10, 30) -> (-10, 10) ->
(0, 0). s(t) = U T_r (x^3 - x^4/2), x = t/T_r, then U T_r/2 + U (t - T_r), with U = 1 m/s,
T_r = 10 s. Sides 1 and 3 dive to 15 m with the quintic smoothstep, starting 10 m into the
side, 25 m down, 10 m level, 25 m up. Mass events at t_A' = 45 s, t_B' = 145 + 10 pi s.
"""
import math

import numpy as np
import pytest

from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.model.kinematics import J_inv

PI = math.pi
R = 10.0
LAP = 200.0 + 20.0 * PI
U, T_R = 1.0, 10.0
Z0, Z_FLOOR = 5.0, 15.0

# (start distance, kind, start point or centre, start heading, length)
SEGMENTS = [
    (0.0, "line", (0.0, 0.0), 0.0, 80.0),
    (80.0, "arc", (80.0, 10.0), 0.0, 5 * PI),
    (80.0 + 5 * PI, "line", (90.0, 10.0), PI / 2, 20.0),
    (100.0 + 5 * PI, "arc", (80.0, 30.0), PI / 2, 5 * PI),
    (100.0 + 10 * PI, "line", (80.0, 40.0), PI, 80.0),
    (180.0 + 10 * PI, "arc", (0.0, 30.0), PI, 5 * PI),
    (180.0 + 15 * PI, "line", (-10.0, 30.0), 3 * PI / 2, 20.0),
    (200.0 + 15 * PI, "arc", (0.0, 10.0), 3 * PI / 2, 5 * PI),
]
JOINTS = [seg[0] for seg in SEGMENTS]
DIVE_STARTS = (10.0, 110.0 + 10 * PI)


def S(x):
    x = min(max(x, 0.0), 1.0)
    return 10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5


def dS(x):
    if x <= 0.0 or x >= 1.0:
        return 0.0
    return 30 * x ** 2 - 60 * x ** 3 + 30 * x ** 4


def s_of_t(t):
    if t <= 0.0:
        return 0.0, 0.0
    if t < T_R:
        x = t / T_R
        return U * T_R * (x ** 3 - x ** 4 / 2), U * (3 * x ** 2 - 2 * x ** 3)
    return U * T_R / 2 + U * (t - T_R), U


def oracle(t):
    """eta_r (6,) and eta_r_dot (6,) at t, closed form."""
    s, s_dot = s_of_t(t)
    lap, sigma = divmod(s, LAP)
    for start, kind, p, psi0, length in reversed(SEGMENTS):
        if sigma >= start:
            break
    along = sigma - start
    if kind == "line":
        psi = psi0
        x, y = p[0] + along * math.cos(psi), p[1] + along * math.sin(psi)
        psi_rate = 0.0
    else:
        psi = psi0 + along / R
        x, y = p[0] + R * math.sin(psi), p[1] - R * math.cos(psi)
        psi_rate = 1.0 / R
    z, z_rate = Z0, 0.0
    for d in DIVE_STARTS:
        z += (Z_FLOOR - Z0) * (S((sigma - d) / 25.0) - S((sigma - d - 35.0) / 25.0))
        z_rate += (Z_FLOOR - Z0) / 25.0 * (dS((sigma - d) / 25.0) - dS((sigma - d - 35.0) / 25.0))
    eta = np.array([x, y, z, 0.0, 0.0, psi + 2 * PI * lap])
    rate = np.array([math.cos(psi), math.sin(psi), z_rate, 0.0, 0.0, psi_rate]) * s_dot
    return eta, rate


def t_of_s(s):
    """t at distance s >= U T_r / 2 (after the ramp)."""
    return T_R + (s - U * T_R / 2) / U


@pytest.fixture(scope="module")
def path():
    return make_path("paper_mission")


@pytest.mark.parametrize("t, eta, eta_dot", [
    (0.0, [0, 0, 5, 0, 0, 0], [0, 0, 0, 0, 0, 0]),
    (5.0, [0.9375, 0, 5, 0, 0, 0], [0.5, 0, 0, 0, 0, 0]),
    (10.0, [5.0, 0, 5, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]),
    (20.0, [15.0, 0, 5.5792, 0, 0, 0], [1.0, 0, 0.3072, 0, 0, 0]),
    (45.0, [40.0, 0, 15.0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]),
    (80.0, [75.0, 0, 5.0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]),
    (85.0 + 2.5 * PI, [80 + 5 * math.sqrt(2), 10 - 5 * math.sqrt(2), 5, 0, 0, PI / 4],
     [math.sqrt(0.5), math.sqrt(0.5), 0, 0, 0, 0.1]),
    (95.0 + 5 * PI, [90.0, 20.0, 5.0, 0, 0, PI / 2], [0, 1.0, 0, 0, 0, 0]),
    (145.0 + 10 * PI, [40.0, 40.0, 15.0, 0, 0, PI], [-1.0, 0, 0, 0, 0, 0]),
    (195.0 + 15 * PI, [-10.0, 20.0, 5.0, 0, 0, 3 * PI / 2], [0, -1.0, 0, 0, 0, 0]),
    (5.0 + LAP, [0.0, 0.0, 5.0, 0, 0, 2 * PI], [1.0, 0, 0, 0, 0, 0]),
    (45.0 + LAP, [40.0, 0.0, 15.0, 0, 0, 2 * PI], [1.0, 0, 0, 0, 0, 0]),
])
def test_mission_at_chosen_times(path, t, eta, eta_dot):
    sample = path.sample(t)
    np.testing.assert_allclose(sample.eta_r, eta, atol=1e-9)
    np.testing.assert_allclose(sample.eta_r_dot, eta_dot, atol=1e-9)
    assert sample.t_s == t


def test_mass_event_times_and_points(path):
    t_a, t_b = path.mass_event_times_s
    assert t_a == pytest.approx(45.0, abs=1e-9)
    assert t_b == pytest.approx(145.0 + 10 * PI, abs=1e-9)
    assert t_b == pytest.approx(176.4159, abs=1e-4)
    np.testing.assert_allclose(path.mass_event_points(), [[40, 0, 15], [40, 40, 15]], atol=1e-9)
    assert path.lap_length_m == pytest.approx(262.83, abs=5e-3)


def test_mission_matches_the_closed_form_over_three_laps(path):
    times = np.concatenate([np.linspace(0.0, 12.0, 61),
                            np.random.default_rng(5).uniform(0.0, 3 * LAP + 10, 400)])
    for t in times:
        eta, rate = oracle(float(t))
        sample = path.sample(float(t))
        np.testing.assert_allclose(sample.eta_r, eta, atol=1e-9, err_msg=f"t = {t}")
        np.testing.assert_allclose(sample.eta_r_dot, rate, atol=1e-9, err_msg=f"t = {t}")
    table = path.sample_many(times)
    for n, t in enumerate(times):
        eta, rate = oracle(float(t))
        np.testing.assert_allclose(table.eta_r[n], eta, atol=1e-9)
        np.testing.assert_allclose(table.eta_r_dot[n], rate, atol=1e-9)


def _near_joint(t, margin_m=0.05):
    s, _ = s_of_t(t)
    sigma = s % LAP
    return any(abs(sigma - j) < margin_m for j in JOINTS + [LAP])


def test_eta_r_dot_is_the_time_derivative_of_eta_r(path):
    times = [t for t in np.random.default_rng(6).uniform(0.0, 2 * LAP + 10, 300)
             if not _near_joint(t)]
    times += [2.0, 7.5, 9.999, 10.001, 15.0, 22.0, 35.0, 50.0, 65.0]
    h = 1e-5
    for t in times:
        fd = (path.sample(t + h).eta_r - path.sample(t - h).eta_r) / (2 * h)
        np.testing.assert_allclose(path.sample(t).eta_r_dot, fd, atol=2e-6, err_msg=f"t = {t}")


def test_psi_rate_jumps_only_at_the_joints(path):
    s_first_arc = 80.0
    t = t_of_s(s_first_arc)
    assert path.sample(t - 1e-3).eta_r_dot[5] == 0.0
    assert path.sample(t + 1e-3).eta_r_dot[5] == pytest.approx(U / R)


def test_v_r_is_J_inverse_of_eta_r_dot(path):
    times = np.random.default_rng(7).uniform(0.0, 2 * LAP, 100)
    for t in times:
        sample = path.sample(float(t))
        psi = sample.eta_r[5]
        c, s = math.cos(psi), math.sin(psi)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        expected = np.concatenate([Rz.T @ sample.eta_r_dot[:3], sample.eta_r_dot[3:]])
        np.testing.assert_allclose(sample.v_r, expected, atol=1e-12)
        np.testing.assert_allclose(sample.v_r, J_inv(sample.eta_r) @ sample.eta_r_dot,
                                   atol=1e-12)
        # Along the path the body moves forward: no sway, surge = planar speed.
        _, s_dot = s_of_t(float(t))
        assert sample.v_r[0] == pytest.approx(s_dot, abs=1e-12)
        assert sample.v_r[1] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("h", [0.05, 0.1])
def test_sample_many_at_index_n_is_sample_at_n_h(path, h):
    N = int(200.0 / h)
    table = path.sample_many(np.arange(N + 1) * h)
    assert len(table) == N + 1
    for n in list(range(0, 40)) + list(range(N - 40, N + 1)) + list(range(0, N, 97)):
        ref = path.sample(n * h)
        row = table.sample(n)
        assert row.t_s == n * h
        np.testing.assert_array_equal(row.eta_r, ref.eta_r)
        np.testing.assert_array_equal(row.eta_r_dot, ref.eta_r_dot)
        np.testing.assert_allclose(row.v_r, ref.v_r, atol=1e-15)
        np.testing.assert_array_equal(table.eta_r[n], ref.eta_r)
        eta, _ = oracle(n * h)
        np.testing.assert_allclose(row.eta_r, eta, atol=1e-9)
