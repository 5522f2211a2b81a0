"""/diagnostics levels follow the last RECENT_WINDOW_S (a WARN clears after a quiet period,
the counters stay lifetime totals), and every loop node publishes its status."""
import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from rov_adaptive_control.health import RECENT_WINDOW_S
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.fault_relay import FaultRelay
from rov_adaptive_control.ros.nodes.plant import PlantNode
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import CLOCK_QOS

H = 0.05
LATER_S = RECENT_WINDOW_S + 1.0


def statuses(inbox, name):
    return [s for m in inbox.get("diag") for s in m.status if s.name == name]


@pytest.mark.timeout(120)
def test_reference_path_publishes_diagnostics_whose_warn_clears(spinner, inbox):
    node = spinner.add(ReferenceNode(context=spinner.context, parameter_overrides=[
        Parameter("use_sim_time", value=True)]))
    test = spinner.add(Node("diag_test", context=spinner.context))
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)
    clock = test.create_publisher(Clock, "/clock", CLOCK_QOS)
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.WARN and "waiting for /clock"
                              in s.message for s in statuses(ib, "reference_path")),
               what="reference_path WARN waiting for /clock")
    inbox.wait(lambda _: clock.get_subscription_count() >= 1, what="/clock matched")
    clock.publish(Clock(clock=rc.sample_stamp(0, H)))
    clock.publish(Clock(clock=rc.seconds_to_stamp(0.5 * H)))     # off the grid: refused
    inbox.wait(lambda _: node.clock_refused == 1 and node.last_n == 0, what="clocks taken")
    clock.publish(Clock(clock=rc.sample_stamp(1, H)))
    inbox.wait(lambda ib: any(rc.status_values(s)["last_sample"] == "1"
                              and s.level == DiagnosticStatus.WARN
                              and "1 clock messages refused" in s.message
                              for s in statuses(ib, "reference_path")),
               what="reference_path WARN after a refused /clock")
    # a quiet period later (the node's steady clock moved on): OK, the count kept
    now = node._wall_s()
    node._wall_s = lambda: now + LATER_S
    status = node.diagnostic_status()
    assert status.level == DiagnosticStatus.OK and status.message == "ok"
    assert rc.status_values(status)["clock_refused"] == "1"


def test_plant_warn_on_wrench_timeouts_clears_after_the_window(ros_context):
    node = PlantNode(context=ros_context)
    assert node.diagnostic_status().level == DiagnosticStatus.OK
    node.counters["wrench_timeouts"] += 1       # as the lock-step watchdog counts one
    status = node.diagnostic_status()
    assert status.level == DiagnosticStatus.WARN and "1 wrench_timeouts" in status.message
    now = node._wall_s()
    node._wall_s = lambda: now + LATER_S
    status = node.diagnostic_status()
    assert status.level == DiagnosticStatus.OK
    assert rc.status_values(status)["wrench_timeouts"] == "1"
    node.destroy_node()


def test_controller_warn_on_refused_inputs_clears_after_the_window(controller_in_process):
    c = controller_in_process()
    for n in range(2):
        c.sample(n)
    bad = c.odometry_msg(2)
    bad.header.frame_id = "map"                 # refused: frame
    c.node._on_odometry(bad)
    level, message, _ = c.node.health()
    assert level == DiagnosticStatus.WARN and "1 inputs refused" in message
    now = c.node._wall_s()
    c.node._wall_s = lambda: now + LATER_S
    c.node.supervisor._last_input_wall_s = now + LATER_S     # the odometry still fresh
    c.node.supervisor._window_wall_s = now + LATER_S
    level, message, items = c.node.health()
    assert level == DiagnosticStatus.OK, message
    assert ("refused_frame", 1) in items


def test_fault_relay_warns_only_after_recent_drops(ros_context):
    node = FaultRelay(context=ros_context)
    assert node.diagnostic_status().level == DiagnosticStatus.OK
    node.counters["dropped"] += 1
    assert node.diagnostic_status().level == DiagnosticStatus.WARN
    now = node._wall_s()
    node._wall_s = lambda: now + LATER_S
    assert node.diagnostic_status().level == DiagnosticStatus.OK
    node.destroy_node()


@pytest.mark.timeout(120)
def test_the_recorder_publishes_its_counters_and_warns_after_a_dropped_message(
        spinner, inbox, tmp_path):
    from geometry_msgs.msg import WrenchStamped

    from rov_adaptive_control.ros.nodes.recorder import RecorderNode
    from rov_adaptive_control.ros.parameters import STATE_QOS

    recorder = spinner.add(RecorderNode(context=spinner.context, parameter_overrides=[
        Parameter("output", value=str(tmp_path / "run.mcap")),
        Parameter("discovery_period_s", value=0.05)]))
    test = spinner.add(Node("diag_test", context=spinner.context))
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)
    wrench = test.create_publisher(WrenchStamped, "/rov/wrench", STATE_QOS)
    inbox.wait(lambda _: wrench.get_subscription_count() >= 1, what="the recorder's reader")
    for n in range(3):
        wrench.publish(rc.tau_to_wrench(rc.sample_stamp(n, H), np.zeros(6)))
    inbox.wait(lambda ib: any(int(rc.status_values(s)["messages_written"]) >= 3
                              and s.level == DiagnosticStatus.OK
                              for s in statuses(ib, "mcap_recorder")),
               what="mcap_recorder OK with 3 messages written")
    values = rc.status_values(statuses(inbox, "mcap_recorder")[-1])
    assert set(values) >= {"topics", "topics_not_recordable", "messages_written",
                           "messages_dropped", "chunks_flushed", "output"}
    assert values["messages_dropped"] == "0"

    def full_disk(*_args, **_kwargs):
        raise OSError(28, "No space left on device")
    recorder.bag.write = full_disk
    wrench.publish(rc.tau_to_wrench(rc.sample_stamp(3, H), np.zeros(6)))
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.WARN
                              and "1 messages dropped" in s.message
                              for s in statuses(ib, "mcap_recorder")),
               what="mcap_recorder WARN after a dropped message")
    del recorder.bag.write                      # the disk has room again
    # a quiet period after the last drop (the recorder's own statuses were dropped too
    # until now): OK, the count kept
    now = recorder.tap_status.wall_s()
    recorder.tap_status.wall_s = lambda: now + LATER_S
    dropped = int(rc.status_values(recorder.tap_status.status())["messages_dropped"])
    recorder.tap_status.wall_s = lambda: now + 2 * LATER_S
    status = recorder.tap_status.status()
    assert status.level == DiagnosticStatus.OK, status.message
    assert int(rc.status_values(status)["messages_dropped"]) == dropped >= 1


@pytest.mark.timeout(120)
def test_the_bridge_publishes_its_counters_and_warns_after_a_refused_origin(spinner, inbox):
    import asyncio

    import websockets

    from rov_adaptive_control.ros.nodes.foxglove_bridge import FoxgloveBridgeNode

    bridge = spinner.add(FoxgloveBridgeNode(context=spinner.context, parameter_overrides=[
        Parameter("port", value=0)]))
    test = spinner.add(Node("diag_test", context=spinner.context))
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.OK
                              for s in statuses(ib, "rov_foxglove_bridge")),
               what="rov_foxglove_bridge OK")

    async def visit(origin):
        async with websockets.connect(f"ws://127.0.0.1:{bridge.port}", origin=origin,
                                      subprotocols=["foxglove.sdk.v1"], open_timeout=30):
            pass
    with pytest.raises(websockets.InvalidStatus):
        asyncio.run(visit("http://evil.example"))
    inbox.wait(lambda ib: any(s.level == DiagnosticStatus.WARN
                              and "1 refused origins" in s.message
                              for s in statuses(ib, "rov_foxglove_bridge")),
               what="rov_foxglove_bridge WARN after a refused Origin")
    values = rc.status_values(statuses(inbox, "rov_foxglove_bridge")[-1])
    assert values["refused_origins"] == "1" and values["port"] == str(bridge.port)
    assert set(values) >= {"clients_connected", "clients_total", "dropped_requests",
                           "channels", "messages_served"}
    now = bridge.tap_status.wall_s()
    bridge.tap_status.wall_s = lambda: now + LATER_S
    assert bridge.tap_status.status().level == DiagnosticStatus.OK
