"""The fast paths give the numbers of the plain ones: the numba plant kernel against the
numpy path, Dask distributed against the process pool. Nothing here measures time."""
import os
import subprocess
import sys

import numpy as np
import pytest

from rov_adaptive_control.experiments import montecarlo
from rov_adaptive_control.experiments.runner import RunSpec, dask_scheduler, run_all
from rov_adaptive_control.model.kinematics import GimbalLockError
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim import compiled_plant as compiled
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.sim.fast_dynamics import FastStateDerivative
from rov_adaptive_control.model.vehicle import VehicleParams

needs_numba = pytest.mark.skipif(not compiled.ENABLED,
                                 reason="numba not installed (the 'fast' extra) or ROV_NO_NUMBA=1")
RTOL = 1e-12


def random_states(rng, n):
    scale = np.array([5, 5, 5, 0.3, 0.3, 3, 1, 1, 1, 0.3, 0.3, 0.3])
    return rng.uniform(-1, 1, (n, 12)) * scale, rng.normal(size=(n, 6)) * 200.0


@needs_numba
def test_compiled_rk4_sample_equals_the_numpy_path():
    rng = np.random.default_rng(11)
    body = RigidBody.from_params(VehicleParams(), M_b=np.array([90, 90, 90, 5, 12, 12.8]))
    f = FastStateDerivative(body)
    for x, tau in zip(*random_states(rng, 50)):
        expected = f.integrate(x, tau, 0.005, 10, use_compiled=False)
        got = f.integrate(x, tau, 0.005, 10, use_compiled=True)
        np.testing.assert_allclose(got, expected, rtol=RTOL, atol=1e-300)


@needs_numba
def test_compiled_kernel_refuses_gimbal_lock_like_the_numpy_path():
    f = FastStateDerivative(RigidBody.from_params(VehicleParams()))
    x = np.zeros(12)
    x[4] = np.pi / 2
    for use_compiled in (False, True):
        with pytest.raises(GimbalLockError, match="1.5707963"):
            f.integrate(x, np.zeros(6), 0.005, 10, use_compiled=use_compiled)


@needs_numba
@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_closed_loop_through_both_mass_events_is_the_same_on_both_plant_paths(
        design, monkeypatch):
    """50 s with noise covers t_A' = 45 s exactly at a sample; a window around t_B' covers
    an event inside a sample (substep runs with two mass configurations)."""
    scenario = Scenario(duration_s=50.0, noise=True, seed=5)
    runs = {}
    for enabled in (True, False):
        monkeypatch.setattr(compiled, "ENABLED", enabled)
        runs[enabled] = simulate(scenario, ControllerConfig(design).build(scenario.h_s))
    for key in ("eta", "nu", "tau", "U_norms"):
        np.testing.assert_allclose(getattr(runs[True], key), getattr(runs[False], key),
                                   rtol=RTOL, atol=1e-12)


@needs_numba
def test_event_inside_a_sample_is_the_same_on_both_plant_paths(monkeypatch):
    from rov_adaptive_control.sim.reference import make_path
    from rov_adaptive_control.sim.scenario import plant_params
    from rov_adaptive_control.sim.plant import PlantSimulator

    scenario = Scenario()
    path = make_path(scenario.path)
    t_B = path.mass_event_times_s[1]
    n0 = int(t_B / scenario.h_s) - 2
    states = {}
    for enabled in (True, False):
        monkeypatch.setattr(compiled, "ENABLED", enabled)
        plant = PlantSimulator(plant_params(scenario, path), scenario.h_s,
                               path.sample(n0 * scenario.h_s).eta_r, np.full(6, 0.1),
                               t0_s=n0 * scenario.h_s)
        names = [plant.step(np.full(6, 30.0)) for _ in range(5)]
        assert names[2] == ["deposit_B"], names  # t_B' lies inside sample n0 + 2
        states[enabled] = np.concatenate([plant.eta, plant.nu])
    np.testing.assert_allclose(states[True], states[False], rtol=RTOL, atol=1e-12)


def test_core_runs_with_numba_disabled_by_ROV_NO_NUMBA():
    script = ("from rov_adaptive_control.sim import compiled_plant as compiled; assert not compiled.ENABLED;"
              "from rov_adaptive_control.control.config import ControllerConfig; from rov_adaptive_control.sim.scenario import Scenario; from rov_adaptive_control.sim.closed_loop import simulate;"
              "s = Scenario(duration_s=1.0);"
              "m = simulate(s, ControllerConfig('DAC').build(s.h_s)).metrics;"
              "assert m['bounded'] and m['steps'] == 20; print('numpy path ok')")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=300, env={**os.environ, "ROV_NO_NUMBA": "1"})
    assert result.returncode == 0, result.stderr
    assert "numpy path ok" in result.stdout


@pytest.fixture(scope="module")
def local_cluster():
    """Two worker processes on loopback only, no dashboard."""
    from distributed import LocalCluster

    with LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        yield cluster


def mixed_specs():
    scenario = Scenario(duration_s=3.0, noise=True)
    specs = montecarlo.montecarlo_specs(
        scenario, {"DAC": ControllerConfig("DAC"), "DAAC": ControllerConfig("DAAC")}, range(3))
    # A divergent run (DAAC with K_p = 2.5/h at h = 0.5 s) stops early: rows still agree.
    specs.append(RunSpec(Scenario(duration_s=20.0, h_s=0.5),
                         ControllerConfig("DAAC", K_p=np.full(6, 5.0)), (("label", "fast"),)))
    return specs


def test_dask_cluster_gives_the_rows_of_the_process_pool(local_cluster):
    specs = mixed_specs()
    expected = run_all(specs, workers=2)
    np.testing.assert_equal(run_all(specs, scheduler=local_cluster.scheduler_address),
                            expected)
    with dask_scheduler(local_cluster.scheduler_address):
        np.testing.assert_equal(run_all(specs, workers=1), expected)


def test_montecarlo_cli_runs_on_a_dask_scheduler(local_cluster, tmp_path):
    from rov_adaptive_control.cli.sim import main

    out = tmp_path / "mc"
    assert main(["montecarlo", "--design", "DAC", "--runs", "2", "--duration", "2",
                 "--scheduler", local_cluster.scheduler_address, "--out", str(out)]) == 0
    assert (out / "montecarlo_runs.csv").read_text().count("\n") == 3
