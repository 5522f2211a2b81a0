"""The experiments' machinery on tiny grids: specs, pool, bounded detection (the report:
test_report.py)."""
import os
import signal
import time
from dataclasses import replace

import numpy as np
import pytest

from rov_adaptive_control.experiments import montecarlo, runner, sweep
from rov_adaptive_control.experiments.runner import RunSpec, run_all, run_one
from rov_adaptive_control.experiments.studies import QUICK_PLAN, study_specs
from rov_adaptive_control.experiments.tables import aggregate, markdown_table
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig

TINY = replace(sweep.QUICK_GRID, h_values=(0.05, 0.5), kp_multiples=(1.0, 2.5),
               kv_multiples=(1.0,), grid_h_values=(0.05,), seeds=(0, 1), duration_s=2.0)


def test_sweep_specs_cover_the_grid():
    h_specs = sweep.h_sweep_specs(TINY)
    # 2 choices x 2 designs x 2 h x (noise off: 1 seed + noise on: 2 seeds)
    assert len(h_specs) == 2 * 2 * 2 * 3
    grid_specs = sweep.gain_grid_specs(TINY)
    assert len(grid_specs) == 2 * 1 * 2 * 1 * 3
    assert all(not s.controller.enforce_sampling_conditions for s in h_specs + grid_specs)


def test_fixed_gains_break_42_43_at_large_h_and_are_recorded():
    specs = [s for s in sweep.h_sweep_specs(replace(TINY, duration_s=0.5, noise=(False,)))
             if dict(s.labels)["choice"] == "fixed" and dict(s.labels)["design"] == "DAC"]
    rows = run_all(specs, workers=1)
    flags = {r["h_s"]: r["satisfies_42_43"] for r in rows}
    assert flags == {0.05: True, 0.5: False}  # K_p = 20 >= 2/0.5 = 4


def test_pool_gives_the_serial_rows():
    specs = sweep.gain_grid_specs(TINY)
    # assert_equal: NaN (empty steady-state window) equals NaN, the rest exactly.
    np.testing.assert_equal(run_all(specs, workers=2), run_all(specs, workers=1))


def test_pool_is_kept_between_batches_and_rows_keep_the_order_of_the_specs():
    # Lengths from 4 to 40 samples, shortest first: the pool runs them longest first.
    specs = [RunSpec(Scenario(duration_s=d, h_s=h, noise=True, seed=i), ControllerConfig(),
                     (("i", i),))
             for i, (d, h) in enumerate([(0.2, 0.05), (2.0, 0.5), (1.0, 0.05), (2.0, 0.05)])]
    runner.shutdown_pool()
    rows = run_all(specs, workers=2)
    pool = runner._pool
    assert [r["i"] for r in rows] == [0, 1, 2, 3]
    np.testing.assert_equal(rows, run_all(specs, workers=1))
    np.testing.assert_equal(run_all(specs, workers=2), rows)
    assert runner._pool is pool
    run_all(specs[:2], workers=3)
    assert runner._pool is not pool and runner._pool_workers == 3
    runner.shutdown_pool()
    assert runner._pool is None


def test_a_failing_spec_raises_and_the_kept_pool_still_runs():
    good = RunSpec(Scenario(duration_s=0.5), ControllerConfig())
    bad = RunSpec(Scenario(duration_s=0.5), ControllerConfig(design="LQR"))
    with pytest.raises(ValueError, match="design"):
        run_all([good, bad, good], workers=2)
    np.testing.assert_equal(run_all([good, good], workers=2), [run_one(good)] * 2)


def test_a_pool_whose_worker_died_is_replaced():
    spec = RunSpec(Scenario(duration_s=0.5), ControllerConfig())
    run_all([spec, spec], workers=2)
    worker = runner._pool.submit(os.getpid).result()
    os.kill(worker, signal.SIGKILL)
    time.sleep(0.2)
    np.testing.assert_equal(run_all([spec, spec], workers=2), [run_one(spec)] * 2)
    runner.shutdown_pool()


def test_seeded_runs_are_reproducible_and_seeds_differ():
    spec = RunSpec(Scenario(duration_s=1.0, noise=True, seed=4), ControllerConfig())
    np.testing.assert_equal(run_one(spec), run_one(spec))
    other = run_one(replace(spec, scenario=replace(spec.scenario, seed=5)))
    assert other["rms_pos_m"] != run_one(spec)["rms_pos_m"]


def test_known_divergent_config_is_detected_unbounded():
    h = 0.05
    config = ControllerConfig(K_p=np.full(6, 2.5 / h), enforce_sampling_conditions=False)
    row = run_one(RunSpec(Scenario(duration_s=10.0, h_s=h), config))
    assert row["bounded"] is False
    assert row["satisfies_42_43"] is False
    assert 0.0 < row["diverged_at_s"] < 10.0


def test_aggregate_counts_seeds_and_bounded_fraction():
    rows = [{"design": "DAC", "seed": s, "bounded": s != 1, "diverged_at_s": 3.0 if s == 1
             else None, "rms_pos_m": 0.1 * (s + 1), "max_pos_m": 1.0, "rms_att_rad": 0.0,
             "max_att_rad": 0.0, "ss_rms_pos_m": None, "U_norm_final": 0.0,
             "satisfies_42_43": True} for s in range(3)]
    (summary,) = aggregate(rows, ("design",))
    assert summary["runs"] == 3
    assert summary["bounded_fraction"] == pytest.approx(2 / 3)
    assert summary["rms_pos_m"] == pytest.approx(0.2)  # mean over seeds 0 and 2
    assert summary["first_divergence_s"] == 3.0
    assert np.isnan(summary["ss_rms_pos_m"])
    assert markdown_table([summary]).count("\n") == 3


def test_montecarlo_distributions_have_percentiles():
    specs = montecarlo.montecarlo_specs(Scenario(duration_s=1.0, noise=True),
                                        {"DAC": ControllerConfig()}, range(3))
    dist = montecarlo.distributions(run_all(specs, workers=1))
    stats = dist["DAC"]["rms_pos_m"]
    assert dist["DAC"]["runs"] == 3
    assert stats["p50"] <= stats["p95"] <= stats["max"]


def test_studies_cover_every_study():
    studies = {dict(s.labels)["study"] for s in study_specs(QUICK_PLAN)}
    assert studies == {"gamma", "tau2_rule", "m_lower", "noise_scale", "initial_offset",
                       "baselines"}
