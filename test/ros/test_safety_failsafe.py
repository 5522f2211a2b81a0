"""Issue #4 items 4, 9, 10, 12: stale inputs, the latched failsafe and ~/arm, /clock, process
faults (a killed and restarted plant), overruns."""
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from conftest import DEADLINE_S, wait_future
from rov_adaptive_control.control.supervisor import CLOCK_CONFIRMATIONS
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import RUN_READER_QOS
from rov_adaptive_control.ros.nodes.plant import PlantNode

H = 0.05


def controller_status(inbox):
    """The adaptive_controller statuses received on /diagnostics, oldest first."""
    return [s for m in inbox.get("diag") for s in m.status if s.name == "adaptive_controller"]


def arm(spinner, helper):
    client = helper.create_client(Trigger, "/adaptive_controller/arm")
    assert client.wait_for_service(timeout_sec=DEADLINE_S)
    return wait_future(client.call_async(Trigger.Request()), what="~/arm")


@pytest.mark.timeout(180)
def test_stale_odometry_gives_zero_wrench_error_and_latches_until_rearmed(
        spinner, inbox, controller_driver, capsys):
    driver = controller_driver
    node = driver.controller
    node.set_parameters([Parameter("odometry_timeout_s", value=0.3)])
    driver.node.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"),
                                    50)
    for _ in range(3):
        tau, _ = driver.step()
    assert np.any(tau != 0.0)
    stopped = time.monotonic()

    # No more odometry: a zero wrench stamped t_3 comes, /diagnostics goes to ERROR.
    def zero_after(ib):
        return [w for w in ib.get("wrench") if rc.sample_index(w.header.stamp, H) == 3
                and np.all(rc.wrench_to_tau(w) == 0.0)]

    inbox.wait(zero_after, what="zero wrench after the odometry stopped")
    latency = time.monotonic() - stopped
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.ERROR
                              and "odometry stale" in s.message
                              for s in controller_status(ib)), what="ERROR diagnostic")
    assert node.counters["failsafe_trips"] == 1

    # Re-arming while the odometry is still stale is refused.
    response = arm(spinner, driver.node)
    assert not response.success and "no recent odometry" in response.message

    # Fresh data alone does not resume control: sample 3 is answered with zero.
    driver.publish_window(3)
    driver.odom_pub.publish(driver.odometry_msg())
    assert np.all(driver.wait_wrench(3) == 0.0)
    driver.plant.step(np.zeros(6))
    assert node.failsafe is not None

    # ~/arm does; the next sample is controlled again (state published, wrench non-zero).
    response = arm(spinner, driver.node)
    assert response.success, response.message
    _tau, state = driver.step()
    # From the state: the stop wrenches sent while latched (every h) carry t_4 as well, and
    # one of them may be the last wrench stamped t_4 when the driver looks.
    tau = rc.status_vector(state, "tau_out", 6)
    assert np.any(tau != 0.0) and np.all(np.isfinite(tau)) and state["sample"] == "4"
    assert node.counters["arms"] == 1 and node.counters["arm_refusals"] == 1
    with capsys.disabled():
        print(f"\n[stale odometry] zero wrench {latency:.2f} s (wall) after the last "
              f"odometry, odometry_timeout_s = 0.3, h = {H}; counters: trips "
              f"{node.counters['failsafe_trips']}, zero answers "
              f"{node.counters['failsafe_answers']}, arm refusals "
              f"{node.counters['arm_refusals']}, arms {node.counters['arms']}")


def test_odometry_gap_beyond_the_timeout_trips_the_failsafe(controller_in_process):
    c = controller_in_process(overrides=[("input_timeout_samples", 3)])
    for n in range(3):
        c.sample(n)
    c.sample(6)                       # 3 samples missing: still within the timeout
    assert c.node.failsafe is None and c.node.counters["gaps"] == 1
    out = c.sample(11)                # 4 missing: stale
    assert "odometry stale" in c.node.failsafe
    assert len(out) == 1 and np.all(c.taus(out)[0] == 0.0)
    assert np.all(c.taus(c.sample(12))[0] == 0.0)      # latched: fresh data is not enough
    level, message, items = c.node.health()
    assert level == DiagnosticStatus.ERROR and "FAILSAFE" in message and \
        ("armed", False) in items
    assert c.arm().success
    assert np.any(c.taus(c.sample(13))[0] != 0.0)


def test_stale_reference_trips_the_failsafe(controller_in_process):
    c = controller_in_process(overrides=[("reference_timeout_samples", 4)])
    c.sample(0)
    for n in range(1, 5):             # the window of sample 0 still covers t_1 .. t_9
        assert np.any(c.taus(c.sample(n, window=False))[0] != 0.0)
    out = c.sample(5, window=False)   # newest window 5 samples old
    assert np.all(c.taus(out)[0] == 0.0) and "reference stale" in c.node.failsafe


def test_sim_time_waits_for_clock_and_a_backward_jump_resets_safely(controller_in_process):
    c = controller_in_process(overrides=[("use_sim_time", True)])
    assert c.sample(0) == []                          # no /clock: waits, says so
    level, message, _ = c.node.health()
    assert level == DiagnosticStatus.WARN and "waiting for /clock" in message
    c.node._on_clock(Clock(clock=rc.sample_stamp(0, H)))
    assert len(c.wrenches) == 1                        # answered once the clock runs
    for n in range(1, 6):
        c.node._on_clock(Clock(clock=rc.sample_stamp(n, H)))
        c.sample(n)
    initial = c.node.law.initial_estimates()
    assert not np.array_equal(c.node.law.U, initial)

    # The plant restarted: its sample 0 (re-published every republish period) confirms the
    # jump at the CLOCK_CONFIRMATIONS-th /clock t_0; the ones before are refused.
    for k in range(CLOCK_CONFIRMATIONS - 1):
        c.node._on_clock(Clock(clock=rc.sample_stamp(0, H)))
        assert c.node.failsafe is None and c.node.counters["refused_clock"] == k + 1
    c.node._on_clock(Clock(clock=rc.sample_stamp(0, H)))
    assert "jumped back" in c.node.failsafe and c.node.counters["clock_jumps"] == 1
    np.testing.assert_array_equal(c.node.law.U, initial)    # estimates reset
    out = c.sample(0)                                  # the new run is accepted, at zero
    assert len(out) == 1 and np.all(c.taus(out)[0] == 0.0)
    assert c.arm().success
    c.node._on_clock(Clock(clock=rc.sample_stamp(1, H)))
    assert np.any(c.taus(c.sample(1))[0] != 0.0)


def test_overrun_is_counted_and_warned(controller_in_process):
    c = controller_in_process()
    c.sample(0)
    step = c.node.law.step

    def slow_step(*args):
        time.sleep(1.5 * H)            # the fault injected: a step longer than h
        return step(*args)

    c.node.law.step = slow_step
    c.sample(1)
    c.node.law.step = step
    c.sample(2)
    assert c.node.counters["overruns"] == 1
    level, message, _ = c.node.health()
    assert level == DiagnosticStatus.WARN and "1 overruns" in message


@pytest.mark.timeout(240)
def test_killed_plant_failsafe_others_alive_restarted_plant_picked_up_after_rearm(
        spinner, inbox, capsys):
    sim = [Parameter("use_sim_time", value=True)]
    spinner.add(ReferenceNode(context=spinner.context, parameter_overrides=sim))
    controller = spinner.add(ControllerNode(context=spinner.context, parameter_overrides=sim + [
        Parameter("odometry_timeout_s", value=0.5), Parameter("clock_timeout_s", value=0.5)]))
    test = spinner.add(Node("restart_test", context=spinner.context))
    test.create_subscription(Odometry, "/rov/odometry/ground_truth", inbox.callback("truth"),
                             RUN_READER_QOS)
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)

    def plant():
        return spinner.add(PlantNode(context=spinner.context, parameter_overrides=[
            Parameter("duration_s", value=60.0), Parameter("min_ground_truth_subscribers",
                                                           value=1)]))

    first = plant()
    inbox.wait(lambda ib: len(ib.get("truth")) >= 40, what="40 samples")
    spinner.remove(first)
    inbox.wait(lambda _: controller.failsafe is not None, what="failsafe after the kill")
    reason = controller.failsafe
    # The others are alive: the controller keeps reporting (ERROR), the reference serves.
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.ERROR for s in controller_status(ib)),
               what="controller ERROR")
    assert test.count_publishers("/rov/reference/window") == 1

    n_truth = len(inbox.get("truth"))
    plant()
    inbox.wait(lambda _: controller.counters["clock_jumps"] == 1, what="/clock jump back")
    inbox.wait(lambda ib: len(ib.get("truth")) >= n_truth + 5, what="restarted plant runs")
    assert controller.failsafe is not None            # still latched
    response = arm(spinner, test)
    assert response.success, response.message
    armed_at = controller.supervisor.last_answered
    inbox.wait(lambda _: controller.counters["samples"] >= 40 + 100, timeout=120,
               what="100 controlled samples after the re-arm")
    truth = [m for m in inbox.get("truth")[n_truth:]]
    last = max(truth, key=lambda m: rc.sample_index(m.header.stamp, H))
    n_last = rc.sample_index(last.header.stamp, H)
    from rov_adaptive_control.sim.reference import make_path
    error = np.linalg.norm(rc.pose_to_eta(last.pose.pose)[:3]
                           - make_path("paper_mission").sample(n_last * H).eta_r[:3])
    assert error < 0.5
    with capsys.disabled():
        print(f"\n[restart] failsafe: {reason!r}; re-armed at sample {armed_at} of the new "
              f"run; position error {error:.3g} m at sample {n_last}; counters "
              f"{ {k: controller.counters[k] for k in ('failsafe_trips', 'failsafe_answers', 'clock_jumps', 'arms', 'gaps')} }")


def test_runaway_estimates_trip_the_failsafe_and_keep_the_last_good_ones(
        controller_in_process):
    c = controller_in_process(overrides=[("max_estimate_deviation", 1.0)])
    for n in range(40):
        c.sample(n, eta=c.path.sample(n * H).eta_r + 0.2)
        if c.node.failsafe is not None:
            break
    assert "estimates diverged" in c.node.failsafe and c.node.counters["law_errors"] == 1
    assert c.node.supervisor.estimate_deviation() <= 1.0   # the step that crossed was undone
    assert np.all(c.taus()[-1] == 0.0)
