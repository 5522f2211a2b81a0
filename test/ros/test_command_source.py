"""One source per command stream (issue #14), over DDS: plant_sim applies no wrench while
/rov/wrench has more than one writer (its stale-policy wrench instead) and names every writer
in an ERROR diagnostic; the controller refuses inputs with two writers, and two controllers
on one vehicle both say so, by name. The rule itself: test/unit/test_single_writer.py."""
import threading

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode
from rov_adaptive_control.ros.nodes.plant import PlantNode
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import CLOCK_QOS, STREAM_QOS

H = 0.05
OWN_X_N = 10.0
PROBE_X_N = 5e4


class Answerer:
    """A node answering each new odometry sample with a wrench of X = x_N stamped for it."""

    def __init__(self, spinner, name, x_N):
        self.node = spinner.add(Node(name, context=spinner.context))
        self.pub = self.node.create_publisher(WrenchStamped, "/rov/wrench", STREAM_QOS)
        self.tau = np.array([x_N, 0.0, 0.0, 0.0, 0.0, 0.0])
        self.answered = set()
        self.node.create_subscription(Odometry, "/rov/odometry", self._on_odometry, STREAM_QOS)

    def _on_odometry(self, msg):
        n = rc.sample_index(msg.header.stamp, H)
        if n not in self.answered:
            self.answered.add(n)
            self.pub.publish(rc.tau_to_wrench(rc.sample_stamp(n, H), self.tau))


def record_applied(plant_node):
    """Every wrench the plant integrates, in order (plant.step wrapped)."""
    applied, lock = [], threading.Lock()
    step = plant_node.plant.step

    def recording(tau):
        with lock:
            applied.append(np.array(tau))
        return step(tau)
    plant_node.plant.step = recording
    return applied


def statuses(inbox, name):
    return [s for m in inbox.get("diag") for s in m.status if s.name == name]


@pytest.mark.timeout(240)
def test_plant_applies_no_wrench_of_a_second_writer_and_names_both(spinner, inbox):
    """The probe: a second publisher on /rov/wrench at X = 5e4 N. Before: the plant applied
    it (1,801 accepted, surge 13 m/s, then a crash). Now: not one of its wrenches, nor the
    controller's, is applied while both write; the zero wrench is; the controller's come
    back when the intruder leaves."""
    plant = PlantNode(context=spinner.context, parameter_overrides=[
        Parameter("start_publishers", value=[""]), Parameter("duration_s", value=600.0)])
    applied = record_applied(plant)
    watcher = spinner.add(Node("diag_watch", context=spinner.context))
    watcher.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)
    watcher.create_subscription(Clock, "/clock", lambda _msg: None, CLOCK_QOS)
    Answerer(spinner, "stand_in_controller", OWN_X_N)
    spinner.add(plant)
    inbox.wait(lambda _: len(applied) >= 5, what="5 samples with one writer")
    assert all(tau[0] == OWN_X_N for tau in applied)

    intruder = Answerer(spinner, "intruder", PROBE_X_N)
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.ERROR and "/intruder" in s.message
                              for s in statuses(ib, "plant_sim")),
               what="plant_sim's ERROR naming the intruder")
    error = [s for s in statuses(inbox, "plant_sim") if s.level == DiagnosticStatus.ERROR][-1]
    assert "2 writers of wrench (/rov/wrench)" in error.message
    assert "/stand_in_controller (gid " in error.message and "/intruder (gid " in error.message
    assert "applying the zero wrench" in error.message
    conflict_at = len(applied)
    inbox.wait(lambda _: len(applied) >= conflict_at + 5, what="5 samples with two writers")
    values = rc.status_values(error)
    assert values["wrench_writers"] == "2" and int(values["writer_conflicts"]) == 1
    assert int(values["refused_writers"]) >= 1

    spinner.remove(intruder.node)
    back_at = len(applied)
    inbox.wait(lambda _: any(tau[0] == OWN_X_N for tau in applied[back_at:]),
               what="the controller's wrench applied again")
    assert not any(abs(tau[0]) > OWN_X_N for tau in applied), "an intruder's wrench applied"
    zeros = [n for n, tau in enumerate(applied) if not np.any(tau)]
    assert zeros and zeros[0] >= 5
    assert abs(plant.plant.nu[0]) < 1.0


@pytest.mark.timeout(300)
def test_two_controllers_on_one_vehicle_both_say_so_and_the_plant_applies_neither(spinner,
                                                                                 inbox):
    """The probe: a second adaptive_controller with tau_max = 0. Before: the plant took about
    two wrenches per tick, the last one won in 78 of 200 samples, nothing in any diagnostic.
    Now: plant_sim and both controllers are at ERROR naming two writers of the wrench, and
    the plant applies the zero wrench instead of either."""
    plant = PlantNode(context=spinner.context, parameter_overrides=[
        Parameter("duration_s", value=600.0)])
    applied = record_applied(plant)
    watcher = spinner.add(Node("diag_watch", context=spinner.context))
    watcher.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 100)
    spinner.add(ReferenceNode(context=spinner.context,
                              parameter_overrides=[Parameter("use_sim_time", value=True)]))
    first = spinner.add(ControllerNode(context=spinner.context))
    spinner.add(plant)
    inbox.wait(lambda _: len(applied) >= 20, what="20 samples with one controller")
    assert any(np.any(tau) for tau in applied)

    second = spinner.add(ControllerNode(context=spinner.context, parameter_overrides=[
        Parameter("tau_max", value=[0.0] * 6)]))

    def errors(ib):
        return [s for s in statuses(ib, "adaptive_controller")
                if s.level == DiagnosticStatus.ERROR and "two controllers" in s.message]
    inbox.wait(lambda ib: len(errors(ib)) >= 2 and any(
        s.level == DiagnosticStatus.ERROR and "2 writers of wrench" in s.message
        for s in statuses(ib, "plant_sim")), what="ERROR of plant_sim and both controllers")
    for node in (first, second):
        level, message, _ = node.health()
        assert level == DiagnosticStatus.ERROR
        assert message.count("/adaptive_controller (gid ") == 2, message
        assert "2 writers of wrench (/rov/wrench), one allowed" in message
    conflict_at = len(applied)
    inbox.wait(lambda _: len(applied) >= conflict_at + 10, what="10 samples with two")
    assert all(not np.any(tau) for tau in applied[conflict_at:conflict_at + 10])


@pytest.mark.timeout(240)
def test_controller_refuses_odometry_with_two_writers_and_names_both(spinner, inbox,
                                                                     controller_driver):
    """A second publisher of /rov/odometry (a forger): no odometry is taken into the law while
    both write, each refusal is counted, and the health is ERROR naming both writers."""
    driver, controller = controller_driver, controller_driver.controller
    for _ in range(3):
        driver.step()
    forger = spinner.add(Node("odometry_forger", context=spinner.context))
    forged = forger.create_publisher(Odometry, "/rov/odometry", STREAM_QOS)
    inbox.wait(lambda _: controller.odom_sub.get_publisher_count() >= 2, what="forger matched")
    last = controller.supervisor.last_answered
    msg = driver.odometry_msg()
    forged.publish(msg)
    driver.odom_pub.publish(msg)
    watch = controller.writers["odometry"]
    inbox.wait(lambda _: watch.rule.counters["refused_writers"] >= 2, what="two refusals")
    assert controller.supervisor.last_answered == last
    level, message, items = controller.health()
    assert level == DiagnosticStatus.ERROR
    assert "2 writers of odometry (/rov/odometry), one allowed" in message
    assert "/odometry_forger (gid " in message and "/controller_driver (gid " in message
    assert dict(items)["odometry_refused_writers"] >= 2


@pytest.mark.timeout(120)
def test_realtime_plant_takes_no_wrench_while_two_writers_are_matched(ros_context):
    """Real time: a wrench kept for sample n before a second writer appears is dropped, and
    the tick applies the stale-policy wrench while two are matched."""
    import time as _time

    from conftest import DEADLINE_S

    # the second writer is of the same node and numbers from 1: only the conflict rule here,
    # no succession (test/ros/test_writer_succession.py), however long the matching takes
    plant = PlantNode(context=ros_context, parameter_overrides=[
        Parameter("mode", value="realtime"), Parameter("start_publishers", value=[""]),
        Parameter("succession_silence_s", value=3600.0)])
    writers = Node("two_writers", context=ros_context)
    try:
        applied = record_applied(plant)
        plant.started = True
        plant._make_sample()
        first = writers.create_publisher(WrenchStamped, "/rov/wrench", STREAM_QOS)
        end = _time.monotonic() + DEADLINE_S
        while plant.wrench_sub.get_publisher_count() < 1 and _time.monotonic() < end:
            _time.sleep(0.05)
        plant.wrench_writers.poll()
        plant._on_wrench(rc.tau_to_wrench(rc.sample_stamp(0, H), [OWN_X_N] + [0.0] * 5),
                         {"received_timestamp": 0, "publication_sequence_number": 1})
        assert 0 in plant.tau_by_sample
        second = writers.create_publisher(WrenchStamped, "/rov/wrench", STREAM_QOS)
        while plant.wrench_sub.get_publisher_count() < 2 and _time.monotonic() < end:
            _time.sleep(0.05)
        plant._on_wrench(rc.tau_to_wrench(rc.sample_stamp(1, H), [PROBE_X_N] + [0.0] * 5),
                         {"received_timestamp": 0, "publication_sequence_number": 1})
        assert plant.wrench_writers.rule.conflict and 1 not in plant.tau_by_sample
        plant._realtime_tick()
        plant._realtime_tick()
        assert [tau.tolist() for tau in applied] == [[0.0] * 6, [0.0] * 6]
        assert plant.counters["late_wrenches"] == 2
        status = plant.diagnostic_status()
        assert status.level == DiagnosticStatus.ERROR
        assert status.message.count("/two_writers (gid ") == 2
        writers.destroy_publisher(second)
        while plant.wrench_sub.get_publisher_count() > 1 and _time.monotonic() < end:
            _time.sleep(0.05)
        plant._on_wrench(rc.tau_to_wrench(rc.sample_stamp(2, H), [OWN_X_N] + [0.0] * 5),
                         {"received_timestamp": 0, "publication_sequence_number": 2})
        plant._realtime_tick()
        assert applied[-1][0] == OWN_X_N and first is not None
    finally:
        writers.destroy_node()
        plant.destroy_node()


@pytest.mark.timeout(120)
def test_controller_takes_no_applied_wrench_from_two_writers(ros_context):
    """The plant's applied wrench (p_bar's tau_n with use_applied_wrench) with two writers:
    refused and counted, the law untouched."""
    import time as _time

    from conftest import DEADLINE_S

    controller = ControllerNode(context=ros_context)
    writers = Node("applied_writers", context=ros_context)
    try:
        topic = controller.applied_sub.topic_name
        pubs = [writers.create_publisher(WrenchStamped, topic, STREAM_QOS) for _ in range(2)]
        end = _time.monotonic() + DEADLINE_S
        while controller.applied_sub.get_publisher_count() < 2 and _time.monotonic() < end:
            _time.sleep(0.05)
        before = controller.counters["applied_wrenches"]
        controller._on_applied_wrench_message(
            rc.tau_to_wrench(rc.sample_stamp(0, H), [PROBE_X_N] + [0.0] * 5),
            {"publication_sequence_number": 1})
        watch = controller.writers["applied wrench"]
        assert watch.rule.counters["refused_writers"] == 1
        assert controller.counters["applied_wrenches"] == before
        level, message, items = controller.health()
        assert level == DiagnosticStatus.ERROR and message.count("/applied_writers (gid ") == 2
        assert dict(items)["applied_wrench_refused_writers"] == 1 and len(pubs) == 2
    finally:
        writers.destroy_node()
        controller.destroy_node()
