"""Each node alone (message types, stamps, frames, parameters with descriptors and ranges)
and the full loop in one process."""
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.topic_endpoint_info import TopicEndpointInfo
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from conftest import parameter_client, wait_future
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode
from rov_adaptive_control.ros.endpoints import incompatible_publishers, subscription
from rov_adaptive_control.sim.metrics import error_norms, summarize
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import (CLOCK_QOS, LATCHED_QOS, RUN_READER_QOS,
                                                 STREAM_QOS)
from rov_adaptive_control.sim.scenario import Scenario, plant_params
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.model.vehicle import NoiseParams
from rov_adaptive_control.sim.plant import PlantSimulator
from rov_adaptive_control.ros.nodes.plant import LATENCY_WINDOW_SAMPLES, PlantNode

H = 0.05


def stamps(msgs):
    return [rc.sample_index(m.header.stamp, H) for m in msgs]


def describe(client, names):
    return {d.name: d for d in wait_future(client.describe_parameters(names)).descriptors}


@pytest.mark.timeout(120)
def test_plant_node_alone_lockstep_republish_timeout_and_finish(spinner, inbox):
    overrides = [Parameter("noise", value=True), Parameter("seed", value=3),
                 Parameter("duration_s", value=0.25), Parameter("start_publishers", value=[""]),
                 Parameter("republish_period_s", value=0.2),
                 Parameter("wrench_timeout_s", value=1.5)]
    node = PlantNode(context=spinner.context, parameter_overrides=overrides)
    test = Node("plant_test", context=spinner.context)
    for topic, qos in (("/rov/odometry", STREAM_QOS),
                       ("/rov/odometry/ground_truth", RUN_READER_QOS)):
        test.create_subscription(Odometry, topic, inbox.callback(topic), qos)
    test.create_subscription(Clock, "/clock", inbox.callback("clock"), CLOCK_QOS)
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)
    wrench_pub = test.create_publisher(WrenchStamped, "/rov/wrench", STREAM_QOS)
    spinner.add(test)
    spinner.add(node)

    # sample 0, re-published unchanged while no wrench comes
    inbox.wait(lambda ib: stamps(ib.get("/rov/odometry")).count(0) >= 2, what="republish")
    odom = inbox.get("/rov/odometry")
    assert odom[0].header.frame_id == "world_ned" and odom[0].child_frame_id == "base_link_frd"
    assert odom[0] == odom[1]
    sigma = NoiseParams().sigma_eta
    assert np.allclose(np.diag(np.reshape(odom[0].pose.covariance, (6, 6))), np.square(sigma))
    truth0 = inbox.get("/rov/odometry/ground_truth")[0]
    eta0, nu0 = rc.odometry_to_state(truth0)
    np.testing.assert_allclose(eta0, make_path("paper_mission").sample(0.0).eta_r, atol=1e-12)
    assert np.all(nu0 == 0.0)
    assert rc.stamp_to_ns(inbox.get("clock")[0].clock) == 0

    # the same plant in the core, with the same wrench
    scenario = Scenario(noise=True, seed=3)
    core = PlantSimulator(plant_params(scenario, make_path("paper_mission")), H,
                          make_path("paper_mission").sample(0.0).eta_r, seed=3)
    eta_m, nu_m = core.measure()
    np.testing.assert_allclose(rc.odometry_to_state(odom[0])[0], eta_m, atol=1e-12)
    tau = np.array([10.0, -5.0, 2.0, 0.1, -0.2, 0.3])
    wrong = rc.tau_to_wrench(rc.sample_stamp(0, H), tau)
    wrong.header.frame_id = "base_link"          # refused: wrong frame
    wrench_pub.publish(wrong)
    wrench_pub.publish(rc.tau_to_wrench(rc.sample_stamp(0, H), tau))
    inbox.wait(lambda ib: 1 in stamps(ib.get("/rov/odometry/ground_truth")), what="sample 1")
    core.step(tau)
    truth1 = [m for m in inbox.get("/rov/odometry/ground_truth") if stamps([m]) == [1]][0]
    eta1, nu1 = rc.odometry_to_state(truth1)
    np.testing.assert_allclose(eta1, core.eta, atol=1e-12)
    np.testing.assert_array_equal(nu1, core.nu)
    assert H in [rc.stamp_to_seconds(c.clock) for c in inbox.get("clock")]

    # no wrench for sample 1: after wrench_timeout_s the previous wrench is held (counted)
    inbox.wait(lambda ib: 2 in stamps(ib.get("/rov/odometry")), what="timeout advance")
    for n in range(2, 5):
        inbox.wait(lambda ib: n in stamps(ib.get("/rov/odometry")), what=f"sample {n}")
        wrench_pub.publish(rc.tau_to_wrench(rc.sample_stamp(n, H), tau))

    def final(ib):
        return [rc.status_values(s) for m in ib.get("diag") for s in m.status
                if s.name == "plant_sim" and rc.status_values(s)["finished"] == "True"]

    inbox.wait(lambda ib: final(ib), what="final diagnostic")
    values = final(inbox)[-1]
    assert values["sample"] == "5" and values["steps"] == "5"
    assert int(values["wrench_timeouts"]) == 1 and int(values["republished"]) >= 1
    assert int(values["invalid_wrenches"]) == 1
    # wrench latency: samples 0, 2, 3, 4 timed (1 had none); 0's came after >= 2 publications
    # 0.2 s apart, and is the maximum
    assert values["wrench_latency_samples"] == "4"
    assert float(values["wrench_latency_max_ms"]) >= 200.0
    assert 0.0 < float(values["wrench_latency_p50_ms"]) <= float(values["wrench_latency_max_ms"])

    client = parameter_client(spinner, "plant_sim")
    d = describe(client, ["h_s", "mode", "substeps", "wrench_timeout_s"])
    assert d["h_s"].read_only and d["h_s"].floating_point_range[0].from_value > 0.0
    assert " s" in d["h_s"].description
    assert d["mode"].read_only and "lockstep" in d["mode"].additional_constraints
    assert d["substeps"].integer_range[0].from_value == 1
    assert not d["wrench_timeout_s"].read_only
    result = wait_future(client.set_parameters([Parameter("wrench_timeout_s", value=-1.0)]))
    assert not result.results[0].successful


def test_plant_latency_table_stays_bounded_without_a_controller(ros_context):
    """Samples whose wrench never comes are dropped from the send-time table as new ones are
    published: a plant left without a controller does not grow it (not spun: direct calls)."""
    node = PlantNode(context=ros_context,
                     parameter_overrides=[Parameter("duration_s", value=30.0)])
    node._make_sample()
    for _ in range(3 * LATENCY_WINDOW_SAMPLES):
        node._advance(np.zeros(6))
    assert len(node._odometry_sent_ns) == LATENCY_WINDOW_SAMPLES + 1
    assert min(node._odometry_sent_ns) == node.plant.n - LATENCY_WINDOW_SAMPLES
    node.destroy_node()


def test_realtime_plant_holds_clock_and_truth_back_until_the_wrench(ros_context):
    """Real time, once the controller answers: the tick publishes odometry n alone; /clock
    t_n and the ground truth follow wrench n, or the next tick when it does not come (not
    spun: direct calls, every publication logged in order)."""
    node = PlantNode(context=ros_context,
                     parameter_overrides=[Parameter("mode", value="realtime"),
                                          Parameter("h_s", value=H)])
    log = []
    for name in ("clock_pub", "truth_pub", "odom_pub", "diag_pub"):
        def record(msg, name=name):     # the sample's messages go out serialized
            n = rc.sample_index_ns(rc.header_stamp_ns(msg), H) if isinstance(msg, bytes) \
                else rc.sample_index(msg.header.stamp, H)
            log.append((name[:-4], n))
        setattr(getattr(node, name), "publish", record)

    def wrench(n, tau=np.zeros(6)):
        node._on_wrench(rc.tau_to_wrench(rc.sample_stamp(n, H), tau),
                        {"received_timestamp": time.time_ns()})

    def published():
        out = [entry for entry in log if entry[0] != "diag"]
        log.clear()
        return out

    node.started = True
    node._last_diag_wall_s = np.inf                 # no diagnostics until asked for below
    node._make_sample()
    node._publish_sample()                          # before any wrench: all at once
    assert published() == [("clock", 0), ("truth", 0), ("odom", 0)]
    wrench(0)
    node._realtime_tick()
    assert published() == [("odom", 1)]
    node._last_diag_wall_s = -np.inf                # due: it goes out with the bookkeeping
    wrench(1)
    assert log == [("clock", 1), ("truth", 1), ("diag", 1)]
    published()
    node._realtime_tick()
    assert published() == [("odom", 2)]
    node._realtime_tick()                           # wrench 2 never came
    assert published() == [("clock", 2), ("truth", 2), ("odom", 3)]
    assert node.counters["late_wrenches"] == 1
    # wrench 3, then a failsafe's stop stamped t_4 and a stale wrench 1: 3's is applied
    tau3 = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    wrench(3, tau3)
    wrench(4)
    wrench(1, -tau3)
    assert node.counters["wrenches_ignored"] == 1
    node._realtime_tick()
    np.testing.assert_array_equal(node.tau_held, tau3)
    node._realtime_tick()                           # the stop stamped t_4 is sample 4's
    assert node.counters["late_wrenches"] == 1 and not node.tau_by_sample
    node.destroy_node()


def test_incompatible_publishers_names_type_and_qos_mismatches_only(ros_context):
    """The graph check that stands in for rclpy's event handlers, on a graph of three
    publishers: one that matches, one of another type, one best-effort to a reliable reader."""
    node = Node("endpoint_check", context=ros_context)
    sub = subscription(node, Odometry, "/rov/odometry", lambda _msg: None, STREAM_QOS)
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    graph = [TopicEndpointInfo(node_name=name, node_namespace="/", topic_type=kind,
                               qos_profile=qos)
             for name, kind, qos in (("good", "nav_msgs/msg/Odometry", STREAM_QOS),
                                     ("typo", "nav_msgs/msg/Path", STREAM_QOS),
                                     ("lossy", "nav_msgs/msg/Odometry", best_effort))]
    node.get_publishers_info_by_topic = lambda topic: graph if topic == "/rov/odometry" else []
    found = incompatible_publishers(node, sub)
    assert len(found) == 2
    assert found[0] == "/typo: type nav_msgs/msg/Path, not nav_msgs/msg/Odometry"
    assert found[1].startswith("/lossy: ") and "reliab" in found[1].lower()
    assert sub.event_handlers == []
    node.destroy_node()


@pytest.mark.timeout(60)
def test_controller_health_names_an_odometry_publisher_it_cannot_hear(spinner, inbox):
    node = ControllerNode(context=spinner.context)
    assert all(e.event_handlers == [] for e in (node.odom_sub, node.window_sub, node.wrench_pub,
                                                node.state_pub))
    test = Node("lossy_odometry", context=spinner.context)
    test.create_publisher(Odometry, "/rov/odometry",
                          QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)
    spinner.add(test)
    spinner.add(node)

    def controller_notes(ib):
        return [s.message for m in ib.get("diag") for s in m.status
                if s.name == "adaptive_controller" and "never heard" in s.message]
    inbox.wait(controller_notes, what="the controller's note on the lossy publisher")
    note = controller_notes(inbox)[0]
    assert "odometry publisher(s) never heard (/rov/odometry): /lossy_odometry: " in note


@pytest.mark.timeout(120)
def test_reference_node_follows_clock_and_serves_window_reference_and_path(spinner, inbox):
    node = ReferenceNode(context=spinner.context,
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
    test = Node("reference_test", context=spinner.context)
    test.create_subscription(MultiDOFJointTrajectory, "/rov/reference/window",
                             inbox.callback("window"), RUN_READER_QOS)
    test.create_subscription(Odometry, "/rov/reference", inbox.callback("ref"), RUN_READER_QOS)
    clock_pub = test.create_publisher(Clock, "/clock", CLOCK_QOS)
    spinner.add(test)
    spinner.add(node)
    inbox.wait(lambda _: clock_pub.get_subscription_count() >= 1, what="clock subscriber")
    clock_pub.publish(Clock(clock=rc.seconds_to_stamp(0.123)))   # off the grid: ignored
    clock_pub.publish(Clock(clock=rc.sample_stamp(3, H)))
    inbox.wait(lambda ib: ib.get("window") and ib.get("ref"), what="window")
    window = inbox.get("window")[0]
    assert rc.sample_index(window.header.stamp, H) == 3 and len(inbox.get("window")) == 1
    assert window.header.frame_id == "world_ned" and len(window.points) == 10
    path = make_path("paper_mission")
    refs = rc.window_to_references(window, H)
    assert sorted(refs) == list(range(3, 13))
    for n, sample in refs.items():
        expected = path.sample(n * H)
        np.testing.assert_array_equal(sample.eta_r[:3], expected.eta_r[:3])
        np.testing.assert_array_equal(sample.eta_r_dot, expected.eta_r_dot)
        np.testing.assert_allclose(sample.eta_r[3:], expected.eta_r[3:], atol=1e-12)
    ref = inbox.get("ref")[0]
    assert ref.child_frame_id == "base_link_frd"
    np.testing.assert_allclose(rc.odometry_to_state(ref)[1], path.sample(3 * H).v_r,
                               atol=1e-12)
    # /clock 4-6 lost on the way: their references are caught up, the window is 7's only
    clock_pub.publish(Clock(clock=rc.sample_stamp(7, H)))
    inbox.wait(lambda ib: len(ib.get("ref")) >= 5 and len(ib.get("window")) >= 2,
               what="caught-up references")
    assert stamps(inbox.get("ref")) == [3, 4, 5, 6, 7]
    assert stamps(inbox.get("window")) == [3, 7]
    assert node.skipped == 3
    # the path is transient-local: a late subscriber gets it
    test.create_subscription(Path, "/rov/reference/path", inbox.callback("path"), LATCHED_QOS)
    inbox.wait(lambda ib: ib.get("path"), what="path")
    assert inbox.get("path")[0].header.frame_id == "world_ned"
    assert len(inbox.get("path")[0].poses) > 100

    client = parameter_client(spinner, "reference_path")
    d = describe(client, ["window_samples", "h_s", "path"])
    assert d["window_samples"].read_only and d["window_samples"].integer_range[0].from_value == 3
    assert d["h_s"].read_only


@pytest.mark.timeout(60)
def test_reference_node_wall_timer_mode(spinner, inbox):
    node = ReferenceNode(context=spinner.context,
                         parameter_overrides=[Parameter("window_samples", value=3)])
    test = Node("reference_wall_test", context=spinner.context)
    test.create_subscription(MultiDOFJointTrajectory, "/rov/reference/window",
                             inbox.callback("window"), RUN_READER_QOS)
    spinner.add(test)
    spinner.add(node)
    inbox.wait(lambda ib: len(ib.get("window")) >= 5, what="5 windows")
    n = stamps(inbox.get("window"))
    assert n[:5] == list(range(n[0], n[0] + 5))


@pytest.mark.timeout(120)
def test_controller_node_alone(spinner, inbox, controller_driver):
    driver = controller_driver
    law = ControllerConfig("DAC").build(H)
    for _ in range(3):
        tau, state = driver.step()
        np.testing.assert_array_equal(tau, law.step(*driver.inputs[-1]))
    wrench = inbox.get("wrench")[-1]
    assert wrench.header.frame_id == "base_link_frd" and stamps([wrench]) == [2]
    for key in ("sample", "t_s", "design", "tau2_branch", "Q", "delta_Q_pred", "adapted",
                "eta_err[psi]", "nu_err[r]", "tau[N]", "U_norm[1]", "U_norm[15]", "K_v[r]"):
        assert key in state, key
    np.testing.assert_array_equal(rc.status_vector(state, "eta_err", 6), law.last.eta_err)
    assert state["tau2_branch"] == law.last.tau2_branch and float(state["Q"]) == law.last.Q

    # a repeated odometry is answered with the same wrench, the law is not stepped again
    n_state = len(inbox.get("state"))
    msg = driver.odometry_msg()          # sample 3, odometry before its reference
    driver.odom_pub.publish(msg)
    refs = driver.publish_window(3)
    tau3 = driver.wait_wrench(3)
    np.testing.assert_array_equal(
        tau3, law.step(3 * H, *rc.odometry_to_state(msg), refs[3], refs[4]))
    driver.odom_pub.publish(msg)
    inbox.wait(lambda ib: len([w for w in ib.get("wrench") if stamps([w]) == [3]]) >= 2,
               what="repeat answered")
    assert len(inbox.get("state")) == n_state + 1

    client = parameter_client(spinner, "adaptive_controller")
    d = describe(client, ["K_p", "K_v", "M_lower", "gamma", "tau_max", "h_s", "design",
                          "odometry_topic", "reference_timeout_s"])
    assert "1/s" in d["K_p"].description and "N s/m" in d["K_v"].description
    assert d["K_p"].floating_point_range[0].from_value == 0.0
    assert d["tau_max"].floating_point_range[0].to_value >= 1e4
    assert "N m" in d["tau_max"].description
    assert d["h_s"].read_only and d["odometry_topic"].read_only and not d["K_p"].read_only
    assert d["reference_timeout_s"].floating_point_range


@pytest.mark.timeout(180)
def test_full_loop_tracks_the_paper_mission(spinner, inbox):
    duration = 20.0
    spinner.add(ReferenceNode(context=spinner.context,
                              parameter_overrides=[Parameter("use_sim_time", value=True)]))
    spinner.add(ControllerNode(context=spinner.context))
    test = Node("loop_test", context=spinner.context)
    test.create_subscription(Odometry, "/rov/odometry/ground_truth", inbox.callback("truth"),
                             RUN_READER_QOS)
    test.create_subscription(DiagnosticArray, "/diagnostics", inbox.callback("diag"), 50)
    spinner.add(test)
    spinner.add(PlantNode(context=spinner.context, parameter_overrides=[
        Parameter("duration_s", value=duration),
        Parameter("min_ground_truth_subscribers", value=1)]))
    steps = int(round(duration / H))
    inbox.wait(lambda ib: len(ib.get("truth")) >= steps, timeout=150, what="20 s of samples")
    path = make_path("paper_mission")
    truth = sorted(inbox.get("truth"), key=lambda m: stamps([m])[0])[:steps]
    assert stamps(truth) == list(range(steps))
    eta_err = np.array([rc.pose_to_eta(m.pose.pose) - path.sample(n * H).eta_r
                        for n, m in enumerate(truth)])
    eta_err[:, 3:] = (eta_err[:, 3:] + np.pi) % (2 * np.pi) - np.pi
    zeros = np.zeros_like(eta_err)
    summary = summarize(np.arange(steps) * H, error_norms(eta_err, zeros, zeros), 1e9)
    reference = simulate(Scenario(duration_s=duration), ControllerConfig().build(H)).metrics
    assert summary["max_pos_m"] < 0.05 and summary["max_att_rad"] < 0.05
    assert summary["rms_pos_m"] == pytest.approx(reference["rms_pos_m"], rel=1e-6)
