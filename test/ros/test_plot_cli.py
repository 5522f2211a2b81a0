"""`rov-sim plot`: figures of an offline run's folder and of a recording; the recording's
arrays equal the offline simulation of the same scenario."""
import subprocess
import sys

import numpy as np
import pytest

from rov_adaptive_control.cli.plot import load_recording, load_run_folder
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate

FIGURES = ("path_errors.png", "rate_errors.png", "wrench.png", "estimate_norms.png",
           "path_3d.png")


def rov_sim(*args):
    return subprocess.run([sys.executable, "-m", "rov_adaptive_control.cli.sim", *args],
                          capture_output=True, text=True, timeout=300)


def assert_pngs(folder):
    import matplotlib.image as mpimg

    for name in FIGURES:
        image = mpimg.imread(folder / name)
        assert image.shape[0] > 100 and image.shape[1] > 100, name


def test_plot_of_a_run_folder_writes_every_figure(tmp_path):
    folder = tmp_path / "run"
    # 50 s: past the first mass change of the paper mission (45 s)
    assert rov_sim("run", "--design", "DAAC", "--duration", "50", "--out", str(folder),
                   "--quiet").returncode == 0
    for name in FIGURES:
        (folder / name).unlink(missing_ok=True)
    result = rov_sim("plot", str(folder))
    assert result.returncode == 0, result.stderr
    assert_pngs(folder)
    run, events, label = load_run_folder(folder)
    assert label == "DAAC" and run["U_norms"].shape == (1000, 16)
    assert events and events[0] == pytest.approx(45.0)


@pytest.mark.timeout(240)
def test_plot_of_a_recording_matches_the_offline_run(run_mission, tmp_path):
    bag = tmp_path / "run.mcap"
    proc, _out = run_mission("--duration", "2", "--quiet", "--record", str(bag))
    _stdout, stderr = proc.communicate(timeout=200)
    assert proc.returncode == 0, stderr

    result = rov_sim("plot", str(bag), "--out", str(tmp_path / "figs"))
    assert result.returncode == 0, result.stderr
    assert_pngs(tmp_path / "figs")

    run, _events, label = load_recording(bag)
    offline = simulate(Scenario(duration_s=2.0), ControllerConfig("DAC").build(0.05))
    assert label == "DAC"
    np.testing.assert_array_equal(run["t_s"], offline.t_s)
    for key, expected in (("eta", offline.eta), ("eta_r", offline.eta_r),
                          ("eta_err", offline.eta_err), ("nu_minus_v_r", offline.nu - offline.v_r),
                          ("tau", offline.tau), ("U_norms", offline.U_norms)):
        # the pose travels as a quaternion: equal up to rounding
        np.testing.assert_allclose(run[key], expected, rtol=1e-12, atol=1e-12, err_msg=key)


def test_plot_refuses_a_source_that_is_neither(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    result = rov_sim("plot", str(tmp_path / "notes.txt"))
    assert result.returncode == 2 and "expected a .mcap recording" in result.stderr


@pytest.mark.timeout(240)
def test_plot_of_a_namespaced_recording_finds_the_vehicle(run_mission, tmp_path):
    bag = tmp_path / "ns.mcap"
    proc, _out = run_mission("--duration", "2", "--quiet", "--namespace", "vehicle2",
                             "--record", str(bag))
    _stdout, stderr = proc.communicate(timeout=200)
    assert proc.returncode == 0, stderr

    for extra in ((), ("--namespace", "vehicle2"), ("--namespace", "/vehicle2")):
        out = tmp_path / ("figs" + "_".join(extra).replace("/", ""))
        result = rov_sim("plot", str(bag), "--out", str(out), *extra)
        assert result.returncode == 0, result.stderr
        assert_pngs(out)
    run, _events, label = load_recording(bag)
    offline = simulate(Scenario(duration_s=2.0), ControllerConfig("DAC").build(0.05))
    assert label == "DAC"
    np.testing.assert_array_equal(run["t_s"], offline.t_s)
    np.testing.assert_allclose(run["tau"], offline.tau, rtol=1e-12, atol=1e-12)

    result = rov_sim("plot", str(bag), "--namespace", "vehicle3")
    assert result.returncode == 3
    assert result.stderr == (f"rov-sim plot: {bag}: no vehicle in namespace /vehicle3 (its "
                             "rov/odometry/ground_truth); recorded: /vehicle2\n")
