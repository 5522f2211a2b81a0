"""Issue #14: in lock-step (use_sim_time) the odometry silence rule counts mission time of
/clock, not wall seconds, and a clock that stops (a dead plant) ends the control after
clock_timeout_s of wall time. Over DDS: the controller is driven by the test
(ClockedDriver: /clock t_n before the window and odometry of n); the rules are tested pure in
test/unit/test_supervisor.py, these check the wiring (the /clock subscription, the steady
watchdog, the diagnostics)."""
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from test_safety_stamps import ClockedDriver
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode

H = 0.05


def start(spinner, inbox, **limits):
    controller = spinner.add(ControllerNode(context=spinner.context, parameter_overrides=[
        Parameter("use_sim_time", value=True)] + [
        Parameter(name, value=value) for name, value in limits.items()]))
    driver = ClockedDriver(spinner, inbox)
    driver.controller = controller
    driver.node.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"),
                                    50)
    driver.wait_matched()
    return driver, controller


def controller_status(inbox):
    return [rc.status_values(s) | {"level": s.level, "message": s.message}
            for msg in inbox.get("diag") for s in msg.status
            if s.name == "adaptive_controller"]


def test_a_sample_late_by_wall_seconds_with_the_clock_still_is_no_silence(spinner, inbox):
    """A loaded machine in lock-step: the plant's next sample comes seconds late and /clock
    with it. The controller keeps control (wall silence 3x odometry_timeout_s); mission time
    passing without odometry trips the failsafe."""
    driver, controller = start(spinner, inbox, odometry_timeout_s=0.3,
                               clock_timeout_s=600.0)
    for _ in range(3):
        tau, _ = driver.step()
    assert np.any(tau != 0.0)
    # The controller's own diagnostics (1 Hz, steady clock) show the wall silence.
    inbox.wait(lambda ib: any(s["odometry_age_s"] and float(s["odometry_age_s"]) > 1.0
                              for s in controller_status(ib)),
               what="a diagnostic with more than 1 s of wall silence")
    assert controller.failsafe is None
    tau, state = driver.step()                  # the late sample 3 is controlled
    assert state["sample"] == "3" and np.any(tau != 0.0)
    # Mission time without odometry: 0.3 s + 2 samples of /clock, no odometry.
    n = driver.plant.n
    driver.clock_pub.publish(Clock(clock=rc.sample_stamp(n + round(0.3 / H) + 2, H)))
    inbox.wait(lambda ib: any(s["level"] == DiagnosticStatus.ERROR and
                              "mission time" in s["message"] for s in controller_status(ib)),
               what="ERROR: odometry stale in mission time")
    assert "odometry stale" in controller.failsafe


def test_a_clock_that_stops_ends_the_control_after_clock_timeout_s(spinner, inbox):
    """The plant dies in lock-step: no odometry and no /clock. No mission time passes, and
    clock_timeout_s of wall time trips the failsafe: the zero stop wrench for the next sample,
    ERROR naming the stopped clock."""
    driver, controller = start(spinner, inbox, odometry_timeout_s=0.3, clock_timeout_s=1.0)
    for _ in range(3):
        driver.step()

    def zero_stop(ib):
        return [w for w in ib.get("wrench") if rc.sample_index(w.header.stamp, H) == 3
                and np.all(rc.wrench_to_tau(w) == 0.0)]

    inbox.wait(zero_stop, what="zero stop wrench stamped t_3")
    assert "/clock still" in controller.failsafe and "clock_timeout_s" in controller.failsafe
    inbox.wait(lambda ib: any(s["level"] == DiagnosticStatus.ERROR and
                              "/clock still" in s["message"] for s in controller_status(ib)),
               what="ERROR naming the stopped clock")
    assert controller.counters["failsafe_trips"] == 1
