"""rov-mission: exit codes and messages, a killed node, Ctrl-C, no process left behind; h
handed to every node, the monitor's K_p read from the controller's parameters."""
import contextlib
import json
import os
import queue
import signal
import subprocess
import sys
import threading

import pytest

import numpy as np

from rov_adaptive_control.sim.scenario import Scenario, steady_state_start_s
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate, true_state_errors
from rov_adaptive_control.sim.metrics import error_norms, summarize
from rov_adaptive_control.sim.reference import make_path

CHILDREN = ("plant_sim", "reference_path", "adaptive_controller")


def lines_of(stream):
    q = queue.Queue()
    threading.Thread(target=lambda: [q.put(line) for line in stream], daemon=True).start()
    return q


def wait_for_progress(proc, q, timeout=90.0):
    """Block until the mission prints a progress line with sim time > 0."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            line = q.get(timeout=max(0.1, end - time.monotonic()))
        except queue.Empty:
            break
        if line.startswith("t =") and float(line.split()[2]) > 0.0:
            return line
    pytest.fail(f"no progress from rov-mission (exit code {proc.poll()})")


def assert_gone(pids):
    for name, pid in pids.items():
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


@pytest.mark.timeout(150)
def test_killed_node_stops_the_others_and_exits_nonzero_naming_it(run_mission):
    proc, out = run_mission("--duration", "3600")   # still running when the test acts
    wait_for_progress(proc, lines_of(proc.stdout))
    pids = json.loads((out / "pids.json").read_text())
    assert set(CHILDREN) <= set(pids)
    os.kill(pids["adaptive_controller"], signal.SIGKILL)
    stderr = proc.stderr.read()
    assert proc.wait(timeout=120) == 3
    assert "node adaptive_controller died" in stderr
    assert_gone({n: pids[n] for n in CHILDREN})


@pytest.mark.timeout(150)
def test_sigint_stops_everything_cleanly(run_mission):
    proc, out = run_mission("--duration", "3600")   # still running when the test acts
    wait_for_progress(proc, lines_of(proc.stdout))
    pids = json.loads((out / "pids.json").read_text())
    proc.send_signal(signal.SIGINT)
    stderr = proc.stderr.read()
    assert proc.wait(timeout=120) == 130
    assert "interrupted" in stderr
    assert "Traceback" not in stderr
    assert_gone({n: pids[n] for n in CHILDREN})
    assert not (out / "metrics.json").exists()


@pytest.mark.timeout(150)
def test_deadline_exits_4_saying_what_the_monitor_holds(run_mission):
    proc, out = run_mission("--duration", "3600", "--timeout", "5", "--quiet")
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 4, stderr
    line = next(s for s in stderr.splitlines() if "deadline of 5.0 s passed" in s)
    assert "waits; held: ground truth " in line and ", wrench " in line
    assert "no final plant status" in line
    assert not (out / "metrics.json").exists()


@pytest.mark.timeout(150)
def test_realtime_run_writes_metrics_with_the_keys_of_simulate(run_mission):
    proc, out = run_mission("--mode", "realtime", "--duration", "3", "--design", "DAAC",
                            "--quiet")
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert stdout == ""
    metrics = json.loads((out / "metrics.json").read_text())
    reference = simulate(Scenario(duration_s=1.0), ControllerConfig("DAAC").build(0.05)).metrics
    assert set(metrics) == set(reference) | {"realtime"}
    assert metrics["design"] == "DAAC" and metrics["steps"] == 60 and metrics["bounded"]
    # the plant's late count, its causes and the latency figures (no value is asserted:
    # timing is the benchmark's)
    rt = metrics["realtime"]
    causes = ("late_controller", "late_transport", "late_plant", "late_missing")
    assert rt["from_final_status"] and rt["plant_steps"] == 60
    assert 0 <= rt["late_wrenches"] <= 60
    assert sum(rt[c] for c in causes) == rt["late_wrenches"]
    assert rt["late_fraction"] == rt["late_wrenches"] / 60
    assert 0 < rt["wrench_latency_samples"] <= 60
    assert 0 < rt["wrench_latency_p50_ms"] <= rt["wrench_latency_p99_ms"] \
        <= rt["wrench_latency_max_ms"]
    for name in CHILDREN:
        assert (out / f"{name}.log").is_file()


def test_bad_arguments_exit_2(tmp_path):
    result = subprocess.run([sys.executable, "-m", "rov_adaptive_control.ros.mission",
                             "--isolated", "--h", "-1", "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "--h" in result.stderr


@pytest.mark.timeout(200)
def test_h_reaches_every_node_and_the_monitor_reads_K_p_from_the_controller(run_mission):
    """--h 0.1 and a K_p override: the nodes' run is simulate() with that h and K_p, and the
    monitor's nu~ uses the K_p the controller holds (with the default I/h instead, the
    metric would differ)."""
    K_p = [5.0] * 6
    proc, out = run_mission("--h", "0.1", "--duration", "10", "--quiet", "--param",
                            "adaptive_controller:K_p:=[" + ",".join(map(str, K_p)) + "]")
    _, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 0, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    scenario = Scenario(duration_s=10.0, h_s=0.1)
    result = simulate(scenario, ControllerConfig("DAC", K_p=K_p).build(scenario.h_s))
    assert metrics["h_s"] == 0.1 and metrics["steps"] == result.metrics["steps"] == 100
    for key in ("rms_pos_m", "rms_nu_err", "max_nu_err", "rms_nu_vr_err"):
        assert metrics[key] == pytest.approx(result.metrics[key], rel=1e-9), key
    # the same run judged with K_p = I/h
    refs = make_path(scenario.path).sample_many(result.t_s)
    _, nu_err, _ = true_state_errors(result.eta, result.nu, refs.eta_r, refs.eta_r_dot,
                                     np.eye(6) / scenario.h_s)
    wrong = summarize(result.t_s, error_norms(result.eta_err, nu_err, result.nu - result.v_r),
                      steady_state_start_s(scenario, make_path(scenario.path)))
    assert metrics["rms_nu_err"] != pytest.approx(wrong["rms_nu_err"], rel=1e-6)


def wait_gone(pids, deadline_s=60.0):
    """Wait (polling with a deadline, no timing asserted) until none of pids is alive; the
    ones still alive at the deadline."""
    import time

    end = time.monotonic() + deadline_s
    alive = dict(pids)
    while alive and time.monotonic() < end:
        for name, pid in list(alive.items()):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                del alive[name]
        if alive:
            threading.Event().wait(0.1)
    return alive


@pytest.mark.timeout(200)
def test_lockstep_mission_writes_the_timeseries_of_rov_sim_run_and_plot_draws_it(
        run_mission, tmp_path):
    from rov_adaptive_control.cli.sim import main as rov_sim
    from rov_adaptive_control.io.run_files import read_timeseries

    proc, out = run_mission("--duration", "5", "--design", "DAAC", "--quiet")
    _, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 0, stderr
    mission = read_timeseries(out / "timeseries.csv")
    offline_dir = tmp_path / "offline"
    assert rov_sim(["run", "--design", "DAAC", "--duration", "5", "--out", str(offline_dir),
                    "--quiet"]) == 0
    offline = read_timeseries(offline_dir / "timeseries.csv")
    assert list(mission)[:len(offline)] == list(offline)      # rov-sim run's layout first
    assert {"Q", "delta_Q_pred", "tau_law_X_N"} <= set(mission)  # then the internals
    assert len(mission["t_s"]) == len(offline["t_s"]) == 100
    for name, values in offline.items():
        # both written with 9 significant digits; the pose travels as a quaternion
        np.testing.assert_allclose(mission[name], values, rtol=1e-6, atol=1e-9, err_msg=name)
    assert rov_sim(["plot", str(out)]) == 0
    for name in ("path_errors.png", "rate_errors.png", "wrench.png", "estimate_norms.png"):
        assert (out / name).stat().st_size > 0


@pytest.mark.timeout(200)
def test_kill_9_of_rov_mission_takes_every_node_along(run_mission):
    proc, out = run_mission("--duration", "3600")   # still running when the test acts
    wait_for_progress(proc, lines_of(proc.stdout))
    pids = json.loads((out / "pids.json").read_text())
    children = {n: pids[n] for n in CHILDREN}
    proc.kill()                                     # SIGKILL: rov-mission cleans up nothing
    proc.wait(timeout=30)
    assert wait_gone(children) == {}, "nodes outlived rov-mission"


@pytest.mark.timeout(200)
def test_no_new_sample_for_the_stall_timeout_exits_4_saying_what_is_missing(run_mission):
    """A plant frozen mid-run (SIGSTOP: a hung process) makes no progress: the no-progress
    watchdog ends the run instead of the hour-long cap."""
    proc, out = run_mission("--duration", "3600", "--stall-timeout", "5")
    wait_for_progress(proc, lines_of(proc.stdout))
    pids = json.loads((out / "pids.json").read_text())
    os.kill(pids["plant_sim"], signal.SIGSTOP)
    try:
        _, stderr = proc.communicate(timeout=150)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pids["plant_sim"], signal.SIGCONT)
    assert proc.returncode == 4, stderr
    line = next(s for s in stderr.splitlines() if "no new sample for 5 s" in s)
    assert " waits; held: ground truth " in line
    assert "Traceback" not in stderr and not (out / "metrics.json").exists()
    assert wait_gone({n: pids[n] for n in CHILDREN}) == {}


def test_default_deadline_follows_duration_and_mode():
    from rov_adaptive_control.ros.mission import (LOCKSTEP_S_PER_SAMPLE, REALTIME_CAP_FACTOR,
                                                  STARTUP_ALLOWANCE_S, build_parser,
                                                  default_timeout_s)

    assert default_timeout_s(300.0, 0.05, "lockstep") == pytest.approx(
        STARTUP_ALLOWANCE_S + 6000 * LOCKSTEP_S_PER_SAMPLE)
    assert default_timeout_s(300.0, 0.05, "realtime") == pytest.approx(
        STARTUP_ALLOWANCE_S + REALTIME_CAP_FACTOR * 300.0)
    help_text = " ".join(build_parser().format_help().split())
    assert "--stall-timeout" in help_text and "the default cap" in help_text


@pytest.mark.parametrize("option", ["--timeout", "--stall-timeout"])
def test_a_deadline_that_is_not_a_positive_number_exits_2(tmp_path, option):
    result = subprocess.run([sys.executable, "-m", "rov_adaptive_control.ros.mission", option,
                             "-1", "--out", str(tmp_path)], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2 and option in result.stderr


@pytest.mark.timeout(200)
def test_a_nan_wrench_seen_by_the_monitor_exits_5_with_one_line_and_the_results(
        run_mission, ros_context):
    """A stray publisher's NaN wrench, published once the monitor and the plant read
    /rov/wrench (commands are volatile: nothing is kept for late joiners), reaches the
    monitor: refused and counted, the run goes on to its end, exit 5."""
    import time

    from geometry_msgs.msg import WrenchStamped
    from rclpy.node import Node

    from rov_adaptive_control.ros.parameters import STATE_QOS

    node = Node("stray_wrench", context=ros_context)
    pub = node.create_publisher(WrenchStamped, "/rov/wrench", STATE_QOS)
    msg = WrenchStamped()
    msg.header.frame_id = "base_link_frd"
    msg.wrench.force.x = float("nan")
    proc, out = run_mission("--duration", "30", "--quiet")
    end = time.monotonic() + 150
    while pub.get_subscription_count() < 2:         # the monitor and the plant
        assert time.monotonic() < end and proc.poll() is None, "no readers of /rov/wrench"
        time.sleep(0.05)
    pub.publish(msg)
    errors = lines_of(proc.stderr)
    seen = [errors.get(timeout=150)]
    while "refused" not in seen[-1]:
        seen.append(errors.get(timeout=150))
    node.destroy_publisher(pub)                     # one message, then gone
    node.destroy_node()
    assert proc.wait(timeout=150) == 5
    while not errors.empty():
        seen.append(errors.get())
    stderr = "".join(seen)
    refusals = [s for s in seen if "refused" in s]
    # one line when it happens, one at the end: "refused 1 message(s) (/rov/wrench 1); first:"
    assert len(refusals) == 2, stderr
    assert all("1 message(s) (/rov/wrench 1)" in s and "non-finite" in s for s in refusals)
    assert "Traceback" not in stderr
    assert (out / "metrics.json").is_file() and (out / "timeseries.csv").is_file()


def test_the_monitor_refuses_what_it_cannot_read_and_counts_it(ros_context):
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry

    from rov_adaptive_control.ros import conversions as rc
    from rov_adaptive_control.ros.monitor import MissionMonitor

    monitor = MissionMonitor(Scenario(duration_s=1.0), "DAC", "lockstep", context=ros_context)
    try:
        nan = rc.tau_to_wrench(rc.sample_stamp(3, 0.05), [0.0] * 6)
        nan.wrench.torque.z = float("nan")
        off_grid = rc.tau_to_wrench(rc.sample_stamp(3, 0.05), [1.0] * 6)
        off_grid.header.stamp.nanosec += 10_000     # 10 us off t_3
        for msg in (nan, off_grid, WrenchStamped()):   # the last: no frame
            monitor._on_wrench(msg)
        monitor._on_state(DiagnosticStatus(values=[KeyValue(key="sample", value="2")]))
        monitor._on_truth(Odometry())                # no frames
        assert monitor.refused == {"/rov/wrench": 3, "/rov/controller/state": 1,
                                   "/rov/odometry/ground_truth": 1}
        assert monitor.first_refusal.startswith("/rov/wrench: wrench holds non-finite")
        assert monitor.wrench == {} and monitor.state == {} and monitor.truth == {}
        assert "5 message(s)" in monitor.refusal_line()
    finally:
        monitor.destroy_node()


def test_the_monitor_skips_a_sample_whose_ground_truth_was_lost(ros_context):
    """A writer's history can overflow while a loaded monitor lags: truth 3 never comes,
    later ones do. The monitor counts it lost and goes on (it waited for it for ever)."""
    from rov_adaptive_control.ros import conversions as rc
    from rov_adaptive_control.ros.monitor import UNANSWERED_LEAD_SAMPLES, MissionMonitor

    scenario = Scenario(duration_s=5.0)
    path = make_path(scenario.path)
    monitor = MissionMonitor(scenario, "DAC", "lockstep", context=ros_context)
    try:
        monitor.K_p = np.eye(6) / scenario.h_s
        last = 3 + UNANSWERED_LEAD_SAMPLES + 2
        for n in range(last):
            ref = path.sample(n * scenario.h_s)
            monitor._on_reference(rc.reference_to_odometry(rc.sample_stamp(n, 0.05), ref))
            monitor._on_wrench(rc.tau_to_wrench(rc.sample_stamp(n, 0.05), [0.0] * 6))
            if n != 3:
                monitor._on_truth(rc.state_to_odometry(rc.sample_stamp(n, 0.05), ref.eta_r,
                                                       np.zeros(6)))
        # samples 0..2 taken (answered with zeros, no state), 3 lost, 4 waits for its answer
        assert monitor.lost_samples == 1 and monitor.k == 4
        assert monitor.rows["n"] == [0, 1, 2] and monitor.refused == {}
    finally:
        monitor.destroy_node()


def test_the_monitor_writes_a_timeseries_for_samples_without_any_controller_state(
        ros_context, tmp_path):
    """A run whose controller never published a state (a failsafe before its first answer,
    a reader that matched late) still gets its timeseries.csv: internals and |U_i| NaN or
    absent, no exception."""
    import csv

    from rov_adaptive_control.ros.monitor import MissionMonitor

    monitor = MissionMonitor(Scenario(duration_s=1.0), "DAC", "lockstep", context=ros_context)
    try:
        rows = monitor.rows
        for n in range(3):
            for key in ("eta_err", "nu_err", "nu_vr", "eta", "nu", "eta_r"):
                rows[key].append(np.zeros(6))
            rows["n"].append(n)
            rows["U_norms"].append(None)
            rows["internals"].append(None)
        assert monitor.write_timeseries(tmp_path / "timeseries.csv")
        with open(tmp_path / "timeseries.csv") as handle:
            table = list(csv.DictReader(handle))
        assert [float(r["t_s"]) for r in table] == [0.0, 0.05, 0.1]
        assert all(np.isnan(float(r["Q"])) for r in table)
    finally:
        monitor.destroy_node()


@pytest.mark.timeout(200)
def test_thruster_allocator_mission_is_the_offline_thruster_run(run_mission, tmp_path):
    """--thruster-allocator: the wrench goes through the thruster_allocator node to the
    plant's thrusters (lag, limits) and the run equals rov-sim's with thrusters."""
    from rov_adaptive_control.cli.sim import main as rov_sim
    from rov_adaptive_control.io.run_files import read_timeseries

    small = ("--vehicle", "bluerov2_heavy", "--path-scale", "0.25", "--path-speed", "0.5",
             "--duration", "4")
    proc, out = run_mission(*small, "--thruster-allocator", "--quiet")
    _, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 0, stderr
    assert (out / "thruster_allocator.log").exists()
    mission = read_timeseries(out / "timeseries.csv")
    offline_dir = tmp_path / "offline"
    assert rov_sim(["run", *small, "--thrusters", "on", "--out", str(offline_dir),
                    "--quiet"]) == 0
    offline = read_timeseries(offline_dir / "timeseries.csv")
    assert len(mission["t_s"]) == len(offline["t_s"]) == 80
    for name, values in offline.items():
        np.testing.assert_allclose(mission[name], values, rtol=1e-6, atol=1e-9, err_msg=name)


def test_the_monitor_reads_ground_truth_and_reference_from_their_bytes(ros_context):
    """The monitor's odometry readers are raw: the same samples from the bytes as from the
    messages, and bytes it cannot read are refused and counted."""
    from rclpy.serialization import serialize_message

    from rov_adaptive_control.ros import conversions as rc
    from rov_adaptive_control.ros.monitor import MissionMonitor

    scenario = Scenario(duration_s=1.0)
    path = make_path(scenario.path)
    monitor = MissionMonitor(scenario, "DAC", "lockstep", context=ros_context)
    try:
        assert monitor.streams[0].raw
        ref = path.sample(2 * 0.05)
        eta, nu = ref.eta_r + 0.01, np.full(6, 0.1)
        monitor._on_truth(serialize_message(rc.state_to_odometry(rc.sample_stamp(2, 0.05),
                                                                 eta, nu)))
        monitor._on_reference(serialize_message(rc.reference_to_odometry(
            rc.sample_stamp(2, 0.05), ref)))
        expected = rc.odometry_to_state(rc.state_to_odometry(rc.sample_stamp(2, 0.05), eta, nu))
        assert [a.tobytes() for a in monitor.truth[2]] == [a.tobytes() for a in expected]
        _, from_message = rc.odometry_to_reference(rc.reference_to_odometry(
            rc.sample_stamp(2, 0.05), ref), 0.05)
        assert monitor.refs[2].eta_r_dot.tobytes() == from_message.eta_r_dot.tobytes()
        monitor._on_truth(b"\x00\x01\x00\x00" + bytes(20))
        monitor._on_reference(b"not cdr")
        assert monitor.refused == {"/rov/odometry/ground_truth": 1, "/rov/reference": 1}
    finally:
        monitor.destroy_node()
