"""Recordings: rov-mission --record and the mcap_recorder node write rosbag2-compatible MCAP
files; they are read back here with readers this project did not write (mcap's reader with
mcap-ros2-support's decoder, and rosbags) and compared with the run."""
import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import DEADLINE_S

EXPECTED_TYPES = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/rov/controller/eta_error": "geometry_msgs/msg/TwistStamped",
    "/rov/controller/internals": "std_msgs/msg/Float64MultiArray",
    "/rov/controller/nu_error": "geometry_msgs/msg/TwistStamped",
    "/rov/controller/state": "diagnostic_msgs/msg/DiagnosticStatus",
    "/rov/controller/wrench_applied": "geometry_msgs/msg/WrenchStamped",
    "/rov/controller/wrench_law": "geometry_msgs/msg/WrenchStamped",
    "/rov/odometry": "nav_msgs/msg/Odometry",
    "/rov/odometry/ground_truth": "nav_msgs/msg/Odometry",
    "/rov/reference": "nav_msgs/msg/Odometry",
    "/rov/reference/path": "nav_msgs/msg/Path",
    "/rov/reference/window": "trajectory_msgs/msg/MultiDOFJointTrajectory",
    "/rov/wrench": "geometry_msgs/msg/WrenchStamped",
    "/rov/wrench/applied": "geometry_msgs/msg/WrenchStamped",
}
H_S = 0.05


def decoded(path):
    """{topic: [decoded message]} by mcap + mcap-ros2-support, and the reader's summary."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, msg in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append(msg)
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        header, summary, metadata = reader.get_header(), reader.get_summary(), \
            list(reader.iter_metadata())
    return out, header, summary, metadata


def sample_of(stamp) -> int:
    return int(round((stamp.sec + stamp.nanosec * 1e-9) / H_S))


@pytest.mark.timeout(240)
def test_mission_recording_holds_every_topic_and_the_wrenches_of_the_run(run_mission, tmp_path):
    bag = tmp_path / "run.mcap"
    proc, out = run_mission("--duration", "2", "--quiet", "--record", str(bag))
    _stdout, stderr = proc.communicate(timeout=200)
    assert proc.returncode == 0, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    steps = metrics["steps"]
    assert steps == 40

    msgs, header, summary, metadata = decoded(bag)
    counts = {t: len(v) for t, v in msgs.items()}
    # rosbag2 conventions
    assert header.profile == "ros2"
    channels = {c.topic: c for c in summary.channels.values()}
    assert {t: summary.schemas[c.schema_id].name for t, c in channels.items()} == EXPECTED_TYPES
    for c in channels.values():
        assert c.message_encoding == "cdr"
        assert summary.schemas[c.schema_id].encoding == "ros2msg"
        qos = yaml.safe_load(c.metadata["offered_qos_profiles"])
        assert qos and qos[0]["reliability"] in ("reliable", "best_effort")
    info = yaml.safe_load(next(m for m in metadata if m.name == "rosbag2")
                          .metadata["serialized_metadata"])
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == summary.statistics.message_count == \
        sum(len(v) for v in msgs.values())
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in info["topics_with_message_count"]} == {t: len(v) for t, v in msgs.items()}

    # A controller that hears nothing after the run may trip its failsafe and send a zero
    # wrench stamped with the next sample: legitimate, and kept apart from the run's wrenches.
    after_run = [m for m in msgs["/rov/wrench"] if sample_of(m.header.stamp) >= steps]
    for m in after_run:
        f, t = m.wrench.force, m.wrench.torque
        assert [f.x, f.y, f.z, t.x, t.y, t.z] == [0.0] * 6
    msgs["/rov/wrench"] = [m for m in msgs["/rov/wrench"] if m not in after_run]

    # every sample of the run on the sampled topics
    for topic in ("/rov/wrench", "/rov/odometry", "/rov/odometry/ground_truth",
                  "/rov/reference", "/rov/reference/window"):
        assert {sample_of(m.header.stamp) for m in msgs[topic]} == set(range(steps)), topic
    assert {sample_of(m.clock) for m in msgs["/clock"]} == set(range(steps))
    assert {int(dict((kv.key, kv.value) for kv in m.values)["sample"])
            for m in msgs["/rov/controller/state"]} == set(range(steps))

    # the recorded wrenches are the ones the monitor wrote (bit for bit: %.17g both ways)
    with (out / "wrench.csv").open() as handle:
        rows = list(csv.reader(handle))[1:]
    expected = {int(float(r[0])): [float(v) for v in r[2:]] for r in rows}
    recorded = {}
    for m in msgs["/rov/wrench"]:
        f, t = m.wrench.force, m.wrench.torque
        recorded[sample_of(m.header.stamp)] = [f.x, f.y, f.z, t.x, t.y, t.z]
    assert recorded == expected
    assert msgs["/rov/wrench"][0].header.frame_id == "base_link_frd"

    # the plant's final diagnostics were recorded too
    finals = [s for m in msgs["/diagnostics"] for s in m.status if s.name == "plant_sim"
              and dict((kv.key, kv.value) for kv in s.values).get("finished") == "True"]
    assert finals

    # a second, independent reader: rosbags (typestore built from the file's schemas)
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == EXPECTED_TYPES
        assert {c.topic: c.msgcount for c in reader.connections} == counts
        truth = [reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages(
            [c for c in reader.connections if c.topic == "/rov/odometry/ground_truth"])]
    assert np.isfinite([m.pose.pose.position.x for m in truth]).all()
    assert truth[0].header.frame_id == "world_ned" and truth[0].child_frame_id == "base_link_frd"


def test_recorder_node_takes_the_selected_topics_only(spinner, inbox, tmp_path):
    """A standalone recorder: topics found in the graph, selection by prefix / exact name,
    the file complete once the node is destroyed."""
    from geometry_msgs.msg import WrenchStamped
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from std_msgs.msg import String

    from rov_adaptive_control.ros import conversions as rc
    from rov_adaptive_control.ros.nodes.recorder import RecorderNode
    from rov_adaptive_control.ros.parameters import STATE_QOS

    bag = tmp_path / "alone.mcap"
    recorder = spinner.add(RecorderNode(context=spinner.context, parameter_overrides=[
        Parameter("output", value=str(bag)), Parameter("discovery_period_s", value=0.05)]))
    talker = spinner.add(Node("talker", context=spinner.context))
    wrench_pub = talker.create_publisher(WrenchStamped, "/rov/wrench", STATE_QOS)
    other_pub = talker.create_publisher(String, "/elsewhere", 10)
    inbox.wait(lambda _: wrench_pub.get_subscription_count() >= 1, what="recorder matched")
    for n in range(5):
        wrench_pub.publish(rc.tau_to_wrench(rc.sample_stamp(n, H_S), np.arange(6.0) + n))
        other_pub.publish(String(data="not recorded"))
    inbox.wait(lambda _: recorder.bag.counts().get("/rov/wrench", 0) >= 5,
               timeout=DEADLINE_S, what="5 wrenches recorded")
    spinner.close()   # destroys the recorder: summary and metadata written

    msgs, header, _summary, _metadata = decoded(bag)
    assert header.profile == "ros2"
    # the recorder's own status on /diagnostics (selected by default) may be in it too
    assert set(msgs) - {"/diagnostics"} == {"/rov/wrench"}
    assert {s.name for m in msgs.get("/diagnostics", ()) for s in m.status} <= {"mcap_recorder"}
    assert [m.wrench.torque.z for m in msgs["/rov/wrench"]] == [5.0, 6.0, 7.0, 8.0, 9.0]


def test_record_option_refuses_a_file_that_is_not_mcap(tmp_path):
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-m", "rov_adaptive_control.ros.mission",
                             "--isolated", "--record", str(tmp_path / "run.bag"), "--out",
                             str(tmp_path)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and ".mcap" in result.stderr
    assert not Path(tmp_path / "run.bag").exists()


def standard_reader_messages(path):
    """Messages read by the mcap library's standard reader (make_reader: seeking, summary)."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_summary() is not None
        return [(channel.topic, message) for _s, channel, message in reader.iter_messages()]


def recovered_after_kill(bag):
    """`rov-sim recover` of a killed recorder's file, then what the standard reader sees."""
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-m", "rov_adaptive_control.cli.sim", "recover",
                             str(bag)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    return standard_reader_messages(bag)


@pytest.mark.timeout(240)
def test_kill_9_of_rov_mission_while_recording_leaves_a_recoverable_file(
        run_mission, tmp_path, capsys):
    """The file after kill -9 of rov-mission (which holds the recorder) lacks its summary;
    after `rov-sim recover` the standard reader reads it, and it ends at most a flush period
    (plus the recorder's lag behind the loop, printed) before the last sample the mission
    had reached."""
    import time

    from rov_adaptive_control.io.recording import FLUSH_PERIOD_S

    bag = tmp_path / "run.mcap"
    proc, out = run_mission("--duration", "3600", "--mode", "realtime", "--record", str(bag))
    lines = []
    end = time.monotonic() + 200
    for line in proc.stdout:             # progress lines: wait for 3 s of mission time
        lines.append(line)
        if line.startswith("t =") and float(line.split()[2]) >= 3.0:
            break
        assert time.monotonic() < end, "".join(lines)
    proc.kill()
    proc.wait(timeout=30)
    killed_at_ns = time.time_ns()
    messages = recovered_after_kill(bag)
    topics = {t for t, _ in messages}
    assert {"/rov/wrench", "/rov/odometry/ground_truth", "/clock"} <= topics
    truth = [m for t, m in messages if t == "/rov/odometry/ground_truth"]
    assert len(truth) >= 2.0 / H_S                     # at least the 2 s before the kill
    lost_s = (killed_at_ns - max(m.log_time for _t, m in messages)) * 1e-9
    with capsys.disabled():
        print(f"\n[kill -9 while recording] {len(messages)} messages kept; the last one "
              f"{lost_s:.3f} s before the kill (flush period {FLUSH_PERIOD_S} s)")


@pytest.mark.timeout(240)
def test_kill_9_of_the_recorder_node_leaves_a_recoverable_file(spinner, tmp_path):
    """A stand-alone mcap_recorder, killed with SIGKILL while a publisher counts up at 100 Hz:
    recovered, the standard reader reads the samples it wrote, in order."""
    import itertools
    import os
    import signal
    import subprocess
    import sys

    from rclpy.node import Node
    from std_msgs.msg import Float64

    from conftest import Inbox
    from rov_adaptive_control.io.recording import read_messages

    bag = tmp_path / "killed.mcap"
    node = spinner.add(Node("sample_source", context=spinner.context))
    pub = node.create_publisher(Float64, "/rov/test_samples", 10)
    count = itertools.count()
    recorder = subprocess.Popen(
        [sys.executable, "-m", "rov_adaptive_control.ros.nodes.recorder", "--ros-args", "-p",
         f"output:={bag}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env=dict(os.environ))
    try:
        inbox = Inbox()
        inbox.wait(lambda _: pub.get_subscription_count() >= 1, what="the recorder matched")
        tick = node.create_timer(0.01, lambda: pub.publish(Float64(data=float(next(count)))))
        start = bag.stat().st_size
        # a few flush periods of chunks on disk
        inbox.wait(lambda _: bag.stat().st_size > start + 2000, what="chunks on disk")
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=30)
        node.destroy_timer(tick)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait(timeout=30)
    sent = next(count)
    assert [t for t, _ in recovered_after_kill(bag)]
    values = [msg.data for topic, _type, msg, _ns in read_messages(bag, ["/rov/test_samples"])]
    assert values and values == sorted(values) and values[-1] < sent
