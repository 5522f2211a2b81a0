"""Issue #4 items 1, 2, 3, 5, 6: bad input never reaches the law, never gives an unsafe
wrench, and is counted. Most tests drive the controller's callbacks in-process
(conftest.InProcessController); one checks the same over DDS."""
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import DEADLINE_S
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.control.config import ControllerConfig

H = 0.05
TAU_MAX = np.full(6, 1e4)


def assert_safe(taus, tau_max=TAU_MAX):
    for tau in taus:
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= tau_max), tau


def test_startup_publishes_nothing_but_zero(controller_in_process):
    c = controller_in_process()
    level, message, _ = c.node.health()
    assert level == DiagnosticStatus.WARN and "no odometry yet" in message
    c.node._on_odometry(c.odometry_msg(0))           # no reference yet: waits
    c.node._on_window(c.window_msg(0, samples=1))    # t_0 only, t_1 missing: still waits
    c.node._on_watchdog()                            # not a failsafe: nothing started yet
    assert c.wrenches == []
    c.node._on_window(c.window_msg(0))
    assert len(c.wrenches) == 1 and np.all(np.isfinite(c.taus()[0]))


@pytest.mark.parametrize("field", ["position.x", "orientation.w", "twist.linear.y",
                                   "twist.angular.z", "pose.covariance", "twist.covariance"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_odometry_is_refused_and_leaves_the_law_alone(controller_in_process,
                                                                 field, bad):
    c = controller_in_process()
    for n in range(3):
        c.sample(n)
    U, answered = c.node.law.U.copy(), c.node.supervisor.last_answered
    msg = c.odometry_msg(3)
    if field == "position.x":
        msg.pose.pose.position.x = bad
    elif field == "orientation.w":
        msg.pose.pose.orientation.w = bad
    elif field == "twist.linear.y":
        msg.twist.twist.linear.y = bad
    elif field == "twist.angular.z":
        msg.twist.twist.angular.z = bad
    else:
        cov = list(getattr(msg, field.split(".")[0]).covariance)
        cov[7] = bad
        getattr(msg, field.split(".")[0]).covariance = cov
    c.node._on_window(c.window_msg(3))
    c.node._on_odometry(msg)
    assert c.node.counters["refused_non_finite"] == 1
    np.testing.assert_array_equal(c.node.law.U, U)
    assert c.node.supervisor.last_answered == answered and len(c.wrenches) == 3
    level, message, _ = c.node.health()
    assert level == DiagnosticStatus.WARN and "1 inputs refused" in message
    assert_safe(c.taus(c.sample(3)))                 # the good sample 3 is still taken


def test_non_finite_reference_window_is_refused(controller_in_process):
    c = controller_in_process()
    msg = c.window_msg(0)
    msg.points[1].velocities[0].linear.x = math.nan
    c.node._on_window(msg)
    c.node._on_odometry(c.odometry_msg(0))
    assert c.node.counters["refused_non_finite"] == 1 and c.wrenches == []


@pytest.mark.parametrize("q, accepted", [
    ((0.0, 0.0, 0.0, 0.0), False),                   # zero
    ((1.02, 0.0, 0.0, 0.0), False),                  # | |q| - 1 | = 0.02
    ((0.5, 0.5, 0.5, 0.5 + 1e-9), True),             # unit up to rounding
    ((1.005, 0.0, 0.0, 0.0), True),                  # renormalised
])
def test_quaternion_rule(controller_in_process, q, accepted):
    c = controller_in_process()
    msg = c.odometry_msg(0)
    o = msg.pose.pose.orientation
    o.w, o.x, o.y, o.z = q
    c.node._on_window(c.window_msg(0))
    c.node._on_odometry(msg)
    assert (len(c.wrenches) == 1) == accepted
    assert c.node.counters["refused_quaternion"] == (0 if accepted else 1)
    if accepted:
        eta = rc.pose_to_eta(msg.pose.pose)
        assert np.all(np.isfinite(eta))


def test_unexpected_frames_are_refused_with_a_diagnostic(controller_in_process):
    c = controller_in_process()
    msg = c.odometry_msg(0)
    msg.header.frame_id = "map"
    c.node._on_odometry(msg)
    msg = c.odometry_msg(0)
    msg.child_frame_id = "base_link"                 # FLU, not FRD
    c.node._on_odometry(msg)
    window = c.window_msg(0)
    window.header.frame_id = "world_enu"
    c.node._on_window(window)
    assert c.node.counters["refused_frame"] == 3 and c.wrenches == []
    level, message, items = c.node.health()
    assert "3 inputs refused" in message and ("refused_frame", 3) in items


def test_stamps_zero_old_duplicate_and_gap(controller_in_process):
    c = controller_in_process()
    for n in range(3):
        c.sample(n)
    law_steps = c.node.counters["samples"]
    assert c.sample(0, window=False) == []                                 # zero stamp
    assert c.sample(1, window=False) == []                                 # older
    repeat = c.sample(2, window=False)                                     # duplicate
    assert c.node.counters["stale"] == 2 and c.node.counters["repeats"] == 1
    assert c.node.counters["samples"] == law_steps                         # never re-stepped
    assert len(repeat) == 1 and repeat[0] == c.wrenches[2]                 # cached answer
    off_grid = c.odometry_msg(3)
    off_grid.header.stamp = rc.seconds_to_stamp(3 * H + 0.01)
    c.node._on_odometry(off_grid)
    assert c.node.counters["refused_stamp"] == 1

    # a gap of 2 samples (within input_timeout_samples = 3): DAC skips one update, no jump
    U = c.node.law.U.copy()
    c.sample(5)
    assert c.node.counters["gaps"] == 1 and not c.node.law.last.adapted
    np.testing.assert_array_equal(c.node.law.U, U)
    c.sample(6)
    assert c.node.law.last.adapted and c.node.failsafe is None


def test_reference_step_of_1e6_m_gives_a_bounded_saturated_wrench(controller_in_process):
    tau_max = [500.0, 500.0, 500.0, 50.0, 50.0, 50.0]
    c = controller_in_process(overrides=[("tau_max", tau_max)])
    for n in range(3):
        c.sample(n)
    for n in range(3, 8):
        window = c.window_msg(n)
        for p in window.points:
            p.transforms[0].translation.x += 1e6
        c.node._on_window(window)
        c.node._on_odometry(c.odometry_msg(n))
    taus = c.taus()
    assert_safe(taus, np.array(tau_max))
    assert np.max(np.abs(taus[-1])) == 500.0
    assert c.node.counters["saturated"] >= 5
    level, message, _ = c.node.health()
    assert "saturated" in message and level == DiagnosticStatus.WARN


def test_applied_clamped_wrench_feeds_p_bar(controller_in_process):
    """With saturation the node's law sees the clamped wrench as tau_(n-1): the estimates
    equal those of a core law given the same applied wrenches."""
    tau_max = [5.0] * 6
    c = controller_in_process(overrides=[("tau_max", tau_max)])
    law = ControllerConfig("DAC").build(H)
    for n in range(5):
        eta = c.path.sample(n * H).eta_r + 0.1
        c.sample(n, eta=eta)
        tau = law.step(n * H, *rc.odometry_to_state(c.odometry_msg(n, eta=eta)),
                       c.path.sample(n * H), c.path.sample((n + 1) * H))
        law.set_applied_tau(np.clip(tau, -5.0, 5.0))
    np.testing.assert_allclose(c.node.law.U, law.U, rtol=1e-12, atol=1e-12)
    assert c.node.counters["saturated"] == 5


# --- property test: whole messages with NaN, Inf, huge and tiny values in every field -----

SPECIAL = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e300, 1e-308, 5e-324, 0.0, -0.0,
           1e6, -1e6, 1e3]
value = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True))
FIELDS = ([f"position.{a}" for a in "xyz"] + [f"orientation.{a}" for a in "wxyz"]
          + [f"linear.{a}" for a in "xyz"] + [f"angular.{a}" for a in "xyz"]
          + ["pose.covariance", "twist.covariance", "stamp", "frame", "window"])


@st.composite
def odometry_fields(draw):
    """Pokes into one otherwise good sample: 0-3 (field, value) pairs over every field of
    the odometry and of its reference window, and a small noise on the good state."""
    k = draw(st.sampled_from([0, 0, 0, 1, 1, 2, 3]))
    pokes = draw(st.lists(st.tuples(st.sampled_from(FIELDS), value), min_size=k, max_size=k))
    return dict(
        pokes=pokes,
        stamp=draw(st.sampled_from(["same", "old", "zero", "raw", "off_grid"])),
        raw_stamp=(draw(st.integers(0, 2**31 - 1)), draw(st.integers(0, 999_999_999))),
        index=draw(st.integers(0, 35)),
        window_skip=draw(st.integers(0, 12)) == 0,
        noise=draw(st.lists(st.floats(-0.02, 0.02), min_size=6, max_size=6)),
    )


@pytest.mark.timeout(600)
def test_property_any_message_gives_a_finite_bounded_wrench(controller_in_process, capsys):
    tau_max = np.array([800.0] * 3 + [80.0] * 3)
    c = controller_in_process(overrides=[("tau_max", tau_max.tolist())])
    state = {"n": 0, "examples": 0}

    # derandomize: the same 2000 messages on every machine, so that CI runs what was run here.
    @settings(max_examples=2000, deadline=None, database=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow])
    @given(fields=odometry_fields())
    def one_message(fields):
        if c.node.failsafe is not None:
            assert c.arm().success       # data just accepted in-process is fresh
        state["examples"] += 1
        n = state["n"] + 1
        msg = c.odometry_msg(n, nu=fields["noise"])
        window = None if fields["window_skip"] else c.window_msg(n)
        fresh = True
        for field, v in fields["pokes"]:
            group, _, attr = field.partition(".")
            if group == "position":
                setattr(msg.pose.pose.position, attr, v)
            elif group == "orientation":
                setattr(msg.pose.pose.orientation, attr, v)
            elif group in ("linear", "angular"):
                setattr(getattr(msg.twist.twist, group), attr, v)
            elif group in ("pose", "twist"):
                cov = list(getattr(msg, group).covariance)
                cov[fields["index"]] = v
                getattr(msg, group).covariance = cov
            elif group == "stamp":
                fresh = False
                if fields["stamp"] == "raw":
                    msg.header.stamp.sec, msg.header.stamp.nanosec = fields["raw_stamp"]
                elif fields["stamp"] == "off_grid":
                    msg.header.stamp = rc.seconds_to_stamp(n * H + 0.0123)
                else:
                    msg.header.stamp = rc.sample_stamp(
                        {"same": n - 1, "old": max(0, n - 3), "zero": 0}[fields["stamp"]], H)
            elif group == "frame":
                msg.child_frame_id = "base_link"
            elif window is not None:
                window.points[fields["index"] % 10].transforms[0].translation.y = v
                window.points[1].velocities[0].angular.z = v
        if fresh:
            state["n"] = n
        if window is not None:
            c.node._on_window(window)
        before = len(c.wrenches)
        c.node._on_odometry(msg)
        assert_safe(c.taus(c.wrenches[before:]), tau_max)
        assert np.all(np.isfinite(c.node.law.U))

    one_message()
    counters = c.node.counters
    refused = {k: v for k, v in counters.items() if k.startswith("refused_")}
    with capsys.disabled():
        print(f"\n[property] {state['examples']} messages: {counters['samples']} law steps, "
              f"{len(c.wrenches)} wrenches, refused {refused}, stale {counters['stale']}, "
              f"repeats {counters['repeats']}, gaps {counters['gaps']}, failsafe trips "
              f"{counters['failsafe_trips']}, saturated {counters['saturated']}")
    assert state["examples"] >= 2000
    assert counters["samples"] > 100
    for kind in ("non_finite", "quaternion", "frame", "range", "stamp"):
        assert refused[f"refused_{kind}"] > 0, kind
    assert_safe(c.taus(), tau_max)


# --- the same over DDS ---------------------------------------------------------------------

@pytest.mark.timeout(180)
def test_bad_messages_over_dds_are_counted_and_change_nothing(spinner, inbox,
                                                              controller_driver):
    driver = controller_driver
    driver.node.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"),
                                    50)
    law = ControllerConfig("DAC").build(H)
    for _ in range(3):
        tau, _state = driver.step()
        np.testing.assert_array_equal(tau, law.step(*driver.inputs[-1]))
    bad = []
    for poke in ("nan", "inf", "quaternion", "frame", "huge"):
        msg = driver.odometry_msg()
        if poke == "nan":
            msg.twist.twist.linear.x = math.nan
        elif poke == "inf":
            msg.pose.pose.position.z = -math.inf
        elif poke == "quaternion":
            msg.pose.pose.orientation.w = 3.0
        elif poke == "frame":
            msg.header.frame_id = "odom"
        else:
            msg.twist.twist.angular.x = 1e200
        bad.append(msg)
    for msg in bad:
        driver.odom_pub.publish(msg)

    def counted(ib):
        for m in ib.get("diag"):
            for s in m.status:
                if s.name == "adaptive_controller":
                    v = rc.status_values(s)
                    total = sum(int(v[f"refused_{k}"]) for k in
                                ("non_finite", "quaternion", "frame", "range"))
                    if total == 5:
                        return v
        return None

    inbox.wait(counted, timeout=DEADLINE_S, what="5 refusals in /diagnostics")
    values = counted(inbox)
    assert values["refused_non_finite"] == "2" and values["refused_range"] == "1"
    # the law was not touched: the next sample equals the core law's
    for _ in range(2):
        tau, _state = driver.step()
        np.testing.assert_array_equal(tau, law.step(*driver.inputs[-1]))
    assert all(np.all(np.isfinite(rc.wrench_to_tau(w))) for w in inbox.get("wrench"))
