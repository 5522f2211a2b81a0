"""Issue #14: stamps checked against time, and no status message switching a rule off, over
DDS. A controller with use_sim_time is driven in lock-step by the test (ControllerDriver plus
/clock t_n before every sample). The forged odometry and windows of the issue's probes come
from the driver's own publishers, the one writer of each stream (a faulty source: a second
writer is refused whole by the one-writer rule, test_command_source.py); the forged status
comes from a second node, "rogue". The rules themselves are tested pure in
test/unit/test_supervisor.py; these check the wiring (the node's clock, its callbacks)."""
import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from conftest import DEADLINE_S, ControllerDriver, wait_future
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode
from rov_adaptive_control.ros.parameters import CLOCK_QOS

H = 0.05


class ClockedDriver(ControllerDriver):
    """ControllerDriver that publishes /clock t_n before the window and odometry of n."""

    def __init__(self, spinner, inbox):
        super().__init__(spinner, inbox)
        self.clock_pub = self.node.create_publisher(Clock, "/clock", CLOCK_QOS)

    def wait_matched(self):
        super().wait_matched()
        self.inbox.wait(lambda _: self.clock_pub.get_subscription_count() >= 1,
                        what="/clock matched")

    def tick_clock(self):
        self.clock_pub.publish(Clock(clock=rc.sample_stamp(self.plant.n, self.h_s)))

    def step(self):
        self.tick_clock()
        return super().step()


@pytest.fixture
def clocked(spinner, inbox):
    """(driver, controller node, rogue node with a matched diag_pub): the controller follows
    /clock; rogue.odom_pub and rogue.window_pub are the driver's publishers."""
    controller = spinner.add(ControllerNode(context=spinner.context, parameter_overrides=[
        Parameter("use_sim_time", value=True), Parameter("odometry_timeout_s", value=0.5),
        Parameter("clock_timeout_s", value=0.5)]))
    event = controller.supervisor._event       # waits on counters wake at each event

    def on_event(kind, message):
        event(kind, message)
        inbox.notify()
    controller.supervisor._event = on_event
    driver = ClockedDriver(spinner, inbox)
    driver.controller = controller
    driver.wait_matched()
    rogue = spinner.add(Node("rogue", context=spinner.context))
    # The forged odometry and windows come through the driver's own writers (a faulty plant
    # or reference): a second writer of either stream is refused whatever its stamps
    # (single_writer.py, test_command_source.py), which would hide the stamp rules.
    rogue.odom_pub = driver.odom_pub
    rogue.window_pub = driver.window_pub
    rogue.diag_pub = rogue.create_publisher(DiagnosticArray, "/diagnostics", 10)
    inbox.wait(lambda _: controller.count_publishers("/diagnostics") >= 2, what="rogue matched")
    return driver, controller, rogue


def arm(node):
    client = node.create_client(Trigger, "/adaptive_controller/arm")
    assert client.wait_for_service(timeout_sec=DEADLINE_S)
    return wait_future(client.call_async(Trigger.Request()), what="~/arm")


def wait_counter(inbox, controller, name, value):
    inbox.wait(lambda _: controller.counters[name] >= value,
               what=f"{name} >= {value} (now {controller.counters[name]})")


def steps_equal_the_core_law(driver, count, law):
    """`count` samples more; each wrench equals a core law's given the same inputs."""
    for _ in range(count):
        tau, _state = driver.step()
        np.testing.assert_array_equal(tau, law.step(*driver.inputs[-1]))


def test_a_forged_odometry_ahead_of_the_clock_or_jumping_is_refused(clocked, inbox):
    """Probe: one odometry stamped n+1..n+3 with +5 m was taken into the law and a saturated
    wrench went out stamped for the real sample."""
    driver, controller, rogue = clocked
    law = ControllerConfig("DAC").build(H)
    steps_equal_the_core_law(driver, 5, law)
    pub = rogue.odom_pub
    n = driver.plant.n                         # the next sample; the clock reads t_(n-1)
    eta_m, nu_m = driver.plant.measure()
    for k in range(3):
        forged = eta_m + np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        pub.publish(rc.state_to_odometry(rc.sample_stamp(n + k, H), forged, nu_m))
    # n jumps; n+1, one beyond the horizon, is held for the clock; n+2 is beyond that
    wait_counter(inbox, controller, "refused_jump", 1)
    wait_counter(inbox, controller, "refused_future", 1)
    wait_counter(inbox, controller, "early", 1)
    steps_equal_the_core_law(driver, 5, law)   # the law never saw it
    # the held one met the motion rule when the clock reached it
    assert controller.counters["refused_jump"] == 2
    assert controller.counters["refused_future"] == 1
    assert controller.failsafe is None and controller.counters["saturated"] == 0


def test_a_flood_of_future_odometry_evicts_nothing_and_arm_works(clocked, inbox):
    """Probe: 110 odometry stamped far in the future evicted the pending queue (failsafe
    after 2 s), `arm` was refused for good and the stop wrench carried the future stamp."""
    driver, controller, rogue = clocked
    law = ControllerConfig("DAC").build(H)
    steps_equal_the_core_law(driver, 3, law)
    pub = rogue.odom_pub
    eta_m, nu_m = driver.plant.measure()
    sent = 0
    for batch in range(11):                    # in batches within the reader's depth,
        for k in range(10):                    # the real loop going on between them
            pub.publish(rc.state_to_odometry(rc.sample_stamp(10_000 + sent, H), eta_m, nu_m))
            sent += 1
        wait_counter(inbox, controller, "refused_future", sent)
        steps_equal_the_core_law(driver, 1, law)
    assert controller.counters["stale"] == 0
    assert controller.failsafe is None
    # The real odometry stops: failsafe; the stop wrenches carry the next real sample.
    last = driver.plant.n - 1
    inbox.wait(lambda _: controller.failsafe is not None, what="failsafe on silence")
    inbox.wait(lambda ib: any(rc.sample_index(w.header.stamp, H) == last + 1
                              for w in ib.get("wrench")), what="stop wrench")
    assert max(rc.sample_index(w.header.stamp, H) for w in inbox.get("wrench")) == last + 1
    # Real data flows again: arm works and the next sample is controlled.
    driver.tick_clock()
    driver.publish_window(driver.plant.n)
    driver.odom_pub.publish(driver.odometry_msg())
    assert np.all(driver.wait_wrench(driver.plant.n) == 0.0)   # latched: zero
    driver.plant.step(np.zeros(6))
    response = arm(rogue)
    assert response.success, response.message
    _tau, state = driver.step()     # (the last wrench stamped n may be a stop sent before)
    assert np.any(rc.status_vector(state, "tau_out", 6) != 0.0)
    assert controller.failsafe is None


def test_a_future_reference_window_is_refused_and_real_windows_stay_fresh(clocked, inbox):
    """Probe: one reference window stamped far in the future made every real window stale
    (failsafe; `arm` refused for good)."""
    driver, controller, rogue = clocked
    law = ControllerConfig("DAC").build(H)
    steps_equal_the_core_law(driver, 3, law)
    pub = rogue.window_pub
    far = 5_000
    samples = [driver.path.sample((far + k) * H) for k in range(10)]
    pub.publish(rc.references_to_window(rc.sample_stamp(far, H), samples, H, far))
    wait_counter(inbox, controller, "refused_future", 1)
    steps_equal_the_core_law(driver, 12, law)  # beyond reference_timeout_samples = 8
    assert controller.failsafe is None and controller.counters["stale_windows"] == 0
    assert arm(rogue).success


def test_a_plant_finished_status_from_any_node_leaves_the_watchdog_on(clocked, inbox):
    """Probe: one /diagnostics status "plant_sim finished=True" switched the odometry
    watchdog off (plant stopped 5 s, no failsafe, level OK)."""
    driver, controller, rogue = clocked
    for _ in range(3):
        driver.step()
    pub = rogue.diag_pub
    pub.publish(DiagnosticArray(status=[rc.status(
        "plant_sim", DiagnosticStatus.OK, "finished", [("finished", True)])]))
    inbox.wait(lambda _: controller.failsafe is not None, what="failsafe on silence")
    assert "odometry stale" in controller.failsafe
    level, message, _ = controller.health()
    assert level == DiagnosticStatus.ERROR and "plant finished" not in message


def test_a_flood_that_evicts_a_real_sample_inside_dds_fails_safe(clocked, inbox, spinner):
    """KEEP_LAST history is shared by all the messages of a topic: a flood can push a real
    sample out of the reader's (and the writer's) 50-deep history before any callback sees
    it. Held out of the executor, the controller gets sample n + 1 and then 100 duplicates
    of sample n: DDS keeps at most 50 of the 101. What does come is a repeat (answered at
    most once per h) or the real sample (answered as the core law would); a lost real
    sample is answered when it is published again (the lock-step plant re-publishes a
    sample until its wrench comes; in real time it is a gap, then the failsafe)."""
    import time

    driver, controller, rogue = clocked
    law = ControllerConfig("DAC").build(H)
    steps_equal_the_core_law(driver, 3, law)
    n = driver.plant.n - 1                       # the last answered sample
    duplicate = rc.state_to_odometry(rc.sample_stamp(n, H), *driver.plant.measure())
    repeats, samples = controller.counters["repeats"], controller.counters["samples"]
    spinner.executor.remove_node(controller)
    try:
        driver.tick_clock()
        refs = driver.publish_window(n + 1)
        real = driver.odometry_msg()
        driver.odom_pub.publish(real)
        for _ in range(100):
            driver.odom_pub.publish(duplicate)
        # last, so never evicted: once it is refused, all that DDS kept has been taken
        marker = rc.state_to_odometry(rc.sample_stamp(n + 1000, H), *driver.plant.measure())
        driver.odom_pub.publish(marker)
        future = controller.counters["refused_future"]
    finally:
        started = time.monotonic()
        spinner.executor.add_node(controller)
    wait_counter(inbox, controller, "refused_future", future + 1)
    taken = controller.counters["repeats"] - repeats + controller.counters["samples"] - samples
    assert taken <= 52                           # DDS dropped at least 49 of the 101
    elapsed = time.monotonic() - started
    answered = [w for w in inbox.get("wrench") if rc.sample_index(w.header.stamp, H) == n]
    assert len(answered) <= 1 + 1 + elapsed / H  # the step's own, then one per h at most
    # The real sample, whether DDS kept it or it is published again, gets the law's wrench.
    inputs = (driver.plant.n * H, *rc.odometry_to_state(real), refs[n + 1], refs[n + 2])
    expected = law.step(*inputs)
    if controller.counters["samples"] == samples:
        driver.odom_pub.publish(real)            # the re-publication
    tau = driver.wait_wrench(n + 1)
    np.testing.assert_array_equal(tau, expected)
    assert controller.failsafe is None
