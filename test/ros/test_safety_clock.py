"""Issue #14: a forged /clock. Any local process can publish /clock; a node with
use_sim_time takes it only from its one writer (single_writer.py, fed from the graph by
ros/writer_watch.py) and reports a second writer as ERROR in /diagnostics naming every
writer; the controller also refuses and counts a jump of its one writer's clock (back, or
forward beyond the bound) unless the messages after it confirm it (the supervisor's clock
rule, tested pure in test/unit/test_supervisor.py). No forged /clock moves the horizon,
resets the estimates or trips the failsafe."""
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from test_safety_stamps import arm, clocked, steps_equal_the_core_law  # noqa: F401
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import CLOCK_QOS, RUN_READER_QOS

H = 0.05
FAR = 1_000_000                                 # samples: a forged clock far ahead


def statuses(inbox, name):
    return [s for msg in inbox.get("diag") for s in msg.status if s.name == name]


def test_a_second_clock_writer_is_refused_named_and_changes_nothing(clocked, inbox):
    """A rogue node publishes /clock far ahead and far back. The controller refuses it whole
    (no reset, no failsafe, the horizon unmoved), says ERROR naming the rogue's writer, and
    once the rogue's writer is gone the loop goes on as the core law would."""
    driver, controller, rogue = clocked
    # the conflict lasts seconds of wall time with the clock refused: not the silence tested
    assert all(r.successful for r in controller.set_parameters(
        [Parameter("clock_timeout_s", value=120.0)]))
    driver.node.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"),
                                    50)
    law = ControllerConfig("DAC").build(H)
    steps_equal_the_core_law(driver, 3, law)
    forger = rogue.create_publisher(Clock, "/clock", CLOCK_QOS)
    inbox.wait(lambda _: forger.get_subscription_count() >= 1, what="controller matched")
    forger.publish(Clock(clock=rc.sample_stamp(FAR, H)))
    forger.publish(Clock(clock=rc.sample_stamp(0, H)))
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.ERROR and "writers of clock" in
                              s.message and "/rogue" in s.message
                              for s in statuses(ib, "adaptive_controller")),
               what="ERROR naming the rogue writer of /clock")
    assert controller.failsafe is None and controller.counters["clock_jumps"] == 0
    inbox.wait(lambda _: controller.writers["clock"].rule.counters["refused_writers"] >= 2,
               what="the forged clocks refused")
    rogue.destroy_publisher(forger)
    inbox.wait(lambda _: not controller.writers["clock"].rule.conflict,
               what="one writer of /clock again")
    steps_equal_the_core_law(driver, 3, law)
    assert controller.failsafe is None and controller.counters["clock_jumps"] == 0
    assert arm(rogue).success


def test_a_forged_clock_from_its_one_writer_is_refused_as_a_jump(clocked, inbox):
    """The clock's own writer (a faulty bridge) sends one /clock far ahead and one far back
    between real ones: both refused and counted, the estimates and the loop untouched."""
    driver, controller, _rogue = clocked
    law = ControllerConfig("DAC").build(H)
    steps_equal_the_core_law(driver, 3, law)
    driver.clock_pub.publish(Clock(clock=rc.sample_stamp(FAR, H)))
    driver.clock_pub.publish(Clock(clock=rc.sample_stamp(0, H)))
    steps_equal_the_core_law(driver, 5, law)     # one writer: its messages come in order
    assert controller.failsafe is None and controller.counters["clock_jumps"] == 0
    assert controller.counters["refused_clock"] == 2


def test_the_reference_node_refuses_a_second_clock_writer(spinner, inbox):
    """The reference node follows /clock: a rogue writer's /clock (far ahead) gives no
    window; /diagnostics ERROR names it; the one writer's clock is followed again once the
    rogue is gone."""
    reference = spinner.add(ReferenceNode(context=spinner.context, parameter_overrides=[
        Parameter("use_sim_time", value=True)]))
    test = spinner.add(Node("clock_test", context=spinner.context))
    clock = test.create_publisher(Clock, "/clock", CLOCK_QOS)
    test.create_subscription(MultiDOFJointTrajectory, "/rov/reference/window",
                             inbox.callback("window"), RUN_READER_QOS)
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)

    def windows_at(n):
        return [w for w in inbox.get("window") if rc.sample_index(w.header.stamp, H) == n]

    inbox.wait(lambda _: clock.get_subscription_count() >= 1, what="reference matched")
    clock.publish(Clock(clock=rc.sample_stamp(0, H)))
    inbox.wait(lambda _: windows_at(0), what="window 0")
    rogue = spinner.add(Node("rogue", context=spinner.context))
    forger = rogue.create_publisher(Clock, "/clock", CLOCK_QOS)
    inbox.wait(lambda _: forger.get_subscription_count() >= 1, what="reference matched")
    forger.publish(Clock(clock=rc.sample_stamp(FAR, H)))
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.ERROR and "/rogue" in s.message
                              for s in statuses(ib, "reference_path")),
               what="ERROR naming the rogue writer of /clock")
    assert windows_at(FAR) == []
    rogue.destroy_publisher(forger)
    inbox.wait(lambda _: not reference.clock_watch.rule.conflict, what="one writer again")
    clock.publish(Clock(clock=rc.sample_stamp(1, H)))
    inbox.wait(lambda _: windows_at(1), what="window 1")
    assert windows_at(FAR) == [] and reference.last_n == 1
