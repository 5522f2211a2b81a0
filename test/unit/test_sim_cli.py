"""`rov-sim run` and `rov-sim compare` write what they promise."""
import json
import subprocess
import sys

import numpy as np
import pytest

from rov_adaptive_control.io.run_files import read_timeseries
from rov_adaptive_control.cli.sim import main

REQUIRED_KEYS = ["design", "h_s", "duration_s", "seed", "noise", "bounded", "rms_pos_m",
                 "max_pos_m", "rms_att_rad", "max_att_rad", "rms_nu_err", "max_nu_err",
                 "steps", "wall_time_s"]
REQUIRED_KEYS += ["ss_" + k for k in REQUIRED_KEYS[6:12]]


def test_run_writes_metrics_timeseries_and_figures(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--design", "DAAC", "--duration", "3", "--noise", "on", "--seed", "4",
                 "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(REQUIRED_KEYS) <= set(metrics)
    assert metrics["design"] == "DAAC" and metrics["seed"] == 4 and metrics["noise"] == "on"
    assert metrics["steps"] == 60 and metrics["bounded"] is True
    assert metrics["ss_rms_pos_m"] is None  # the window starts after the run ends
    series = read_timeseries(out / "timeseries.csv")
    assert len(series["t_s"]) == 60 and "U_16_norm" in series and "tau_X_N" in series
    np.testing.assert_allclose(series["t_s"][:3], [0.0, 0.05, 0.1])
    pos = np.sqrt(series["err_x_m"] ** 2 + series["err_y_m"] ** 2 + series["err_z_m"] ** 2)
    assert np.sqrt(np.mean(pos ** 2)) == pytest.approx(metrics["rms_pos_m"], rel=1e-6)
    for name in ("path_errors.png", "rate_errors.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_same_seed_gives_the_same_run_and_another_seed_does_not(tmp_path):
    def rms(seed, name):
        out = tmp_path / name
        main(["run", "--duration", "2", "--noise", "on", "--seed", str(seed), "--out", str(out),
              "--quiet"])
        return json.loads((out / "metrics.json").read_text())["rms_pos_m"]
    assert rms(1, "a") == rms(1, "b") != rms(2, "c")


def test_compare_writes_both_designs_overlaid_figures_and_a_table(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "--duration", "2", "--out", str(out), "--quiet"]) == 0
    table = (out / "comparison.md").read_text()
    assert "| metric | DAC | DAAC |" in table and "RMS position error [m]" in table
    for design in ("DAC", "DAAC"):
        assert json.loads((out / design / "metrics.json").read_text())["design"] == design
    assert (out / "compare_path_errors.png").exists() and (out / "compare_rate_errors.png").exists()


def test_gains_breaking_42_are_refused_with_the_reason(tmp_path, capsys):
    assert main(["run", "--Kp", "50", "--duration", "1", "--out", str(tmp_path), "--quiet"]) == 2
    assert "(42)" in capsys.readouterr().err


def test_console_script_is_installed_and_shows_help():
    result = subprocess.run([sys.executable, "-m", "rov_adaptive_control.cli.sim", "run", "--help"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and "--design" in result.stdout


@pytest.mark.parametrize("design", ["PID", "CT"])
def test_run_takes_the_non_adaptive_baselines(tmp_path, design):
    assert main(["run", "--design", design, "--duration", "3", "--out", str(tmp_path),
                 "--quiet"]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["design"] == design and metrics["bounded"] is True
    assert metrics["rms_pos_m"] < 0.1


@pytest.mark.parametrize("present", [(), ("metrics.json",), ("timeseries.csv",)])
def test_plot_of_a_folder_without_data_says_what_is_missing_in_one_line(tmp_path, present):
    from rov_adaptive_control.cli.plot import EXIT_NO_DATA

    for name in present:
        (tmp_path / name).write_text("{}\n" if name.endswith(".json") else "t_s\n")
    result = subprocess.run([sys.executable, "-m", "rov_adaptive_control.cli.sim", "plot",
                             str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert result.returncode == EXIT_NO_DATA == 3
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    missing = [n for n in ("timeseries.csv", "metrics.json") if n not in present]
    assert all(f"no {n}" in lines[0] for n in missing)
    if not missing:
        assert "no samples" in lines[0]


def test_plot_of_a_killed_recording_says_to_recover_it(tmp_path):
    from rov_adaptive_control.io.recording import McapBag, TappedTopic

    bag = McapBag(tmp_path / "run.mcap")
    bag.add_topic(TappedTopic("/rov/wrench", "std_msgs/msg/Float64", "float64 data\n", "", ""))
    bag.write("/rov/wrench", b"\0" * 8, 1, 1)
    bag.flush()                         # left without its summary, as a kill leaves it
    result = subprocess.run([sys.executable, "-m", "rov_adaptive_control.cli.sim", "plot",
                             str(bag.path)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 3 and "Traceback" not in result.stderr, result.stderr
    assert f"rov-sim recover {bag.path}" in result.stderr
    recovered = subprocess.run([sys.executable, "-m", "rov_adaptive_control.cli.sim",
                                "recover", str(bag.path)], capture_output=True, text=True,
                               timeout=120)
    assert recovered.returncode == 0 and "1 messages on 1 topics" in recovered.stdout
    bag.close()


WAYPOINTS_YAML = ("speed_max_mps: 0.5\naccel_max_mps2: 0.2\nwaypoints:\n  - [0.0, 0.0, 2.0, 0.0]\n"
                  "  - [2.0, 0.0, 2.0, 0.0]\n  - [2.0, 1.0, 2.5, 0.5]\n")


def test_run_and_compare_follow_a_waypoints_file_to_its_last_waypoint(tmp_path):
    waypoints = tmp_path / "route.yaml"
    waypoints.write_text(WAYPOINTS_YAML)
    out = tmp_path / "run"
    assert main(["run", "--path", "waypoints", "--waypoints", str(waypoints), "--duration",
                 "30", "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["path"] == "waypoints" and metrics["bounded"] is True
    series = read_timeseries(out / "timeseries.csv")
    # the reference starts at the first waypoint and holds the last one at the end
    assert [series[f"{n}_ref"][0] for n in ("x_m", "y_m", "z_m")] == [0.0, 0.0, 2.0]
    assert [series[f"{n}_ref"][-1] for n in ("x_m", "y_m", "z_m", "psi_rad")] == \
        [2.0, 1.0, 2.5, 0.5]
    assert metrics["max_pos_m"] < 0.05
    cmp_out = tmp_path / "cmp"
    assert main(["compare", "--path", "waypoints", "--waypoints", str(waypoints),
                 "--duration", "2", "--out", str(cmp_out), "--quiet"]) == 0
    assert "on waypoints" in (cmp_out / "comparison.md").read_text()


@pytest.mark.parametrize("text, path, message", [
    ("waypoints:\n  - [0, 0, 0]\n", "waypoints",
     "--waypoints: waypoints_file = '{f}': waypoint 0 must be 4"),
    ("waypoints: [\n", "waypoints", "--waypoints: waypoints_file = '{f}': not YAML at line 2"),
    (None, "waypoints", "--waypoints: waypoints_file = '{f}': cannot read the waypoints file"),
    (WAYPOINTS_YAML, "helix", "waypoints_file = '{f}' needs path = 'waypoints'"),
    ("", "waypoints", "path = 'waypoints' needs a waypoints file"),
])
def test_a_bad_waypoints_choice_is_refused_in_one_line_and_nothing_runs(
        tmp_path, capsys, text, path, message):
    f = tmp_path / "route.yaml"
    if text:
        f.write_text(text)
    out = tmp_path / "run"
    argv = ["run", "--path", path, "--duration", "1", "--out", str(out), "--quiet"]
    argv += ["--waypoints", str(f)] if text != "" else []
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("rov-sim: " + message.format(f=f)) and err.count("\n") == 1, err
    assert not out.exists()


def test_plot_chooses_the_recorded_vehicle_and_refuses_to_guess_between_several():
    from rov_adaptive_control.cli.plot import NoData, chosen_namespace

    one = ["/clock", "/v2/diagnostics", "/v2/rov/odometry/ground_truth", "/v2/rov/wrench"]
    assert chosen_namespace("r.mcap", one) == "/v2"
    assert chosen_namespace("r.mcap", one, "v2") == chosen_namespace("r.mcap", one, "/v2/")
    root = ["/rov/odometry/ground_truth", "/rov/wrench", "/diagnostics"]
    assert chosen_namespace("r.mcap", root) == "" == chosen_namespace("r.mcap", root, "/")
    two = one + ["/a/b/rov/odometry/ground_truth"] + root
    with pytest.raises(NoData, match=r"^r.mcap: holds the vehicles of namespaces / \(root\), "
                       r"/a/b, /v2; choose one with --namespace NS$"):
        chosen_namespace("r.mcap", two)
    assert chosen_namespace("r.mcap", two, "a/b") == "/a/b"
    with pytest.raises(NoData, match="no vehicle in namespace /v3"):
        chosen_namespace("r.mcap", two, "v3")
