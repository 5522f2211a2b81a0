"""`rov-sim trials` (experiments/trials.py): the table is computed from the runs, its metrics
are right on crafted rows and on runs whose outcome is known, and the command writes it."""
import csv
import math
from dataclasses import replace

import numpy as np
import pytest

from rov_adaptive_control.cli.sim import main
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.experiments import trials
from rov_adaptive_control.experiments.runner import RunSpec, run_all
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.regressor import true_blocks
from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.sim.closed_loop import simulate

pytestmark = pytest.mark.timeout(600)
PLAN = trials.QUICK_PLAN


def _row(bounded, rms, mx, sat, thrusters=True, diverged=None):
    return {"configuration": "c", "design": "D", "bounded": bounded, "rms_pos_m": rms,
            "max_pos_m": mx, "rms_att_rad": rms / 10, "max_att_rad": mx / 10, "h_s": 0.05,
            "thrusters": thrusters, "thruster_saturated_samples": sat if thrusters else None,
            "saturated_samples": 0 if thrusters else sat, "diverged_at_s": diverged}


def test_summary_of_known_rows():
    rows = [_row(True, 0.1, 0.3, 20), _row(True, 0.3, 0.5, 40),
            _row(False, 9.0, 99.0, 400, diverged=4.5)]
    (s,) = trials.summarize(rows, ("configuration", "design"))
    assert s["runs"] == 3 and s["bounded_fraction"] == pytest.approx(2 / 3)
    assert s["rms_pos_m"] == pytest.approx(0.2)       # mean over the bounded runs only
    assert s["max_pos_m"] == pytest.approx(0.5)       # the largest of their maxima
    assert s["rms_att_rad"] == pytest.approx(0.02) and s["max_att_rad"] == pytest.approx(0.05)
    assert s["saturation_s"] == pytest.approx(0.05 * 30)  # mean of 20 and 40 samples
    assert s["first_divergence_s"] == 4.5
    # Without thrusters the saturated time is the supervisor's clamp count.
    (w,) = trials.summarize([_row(True, 0.1, 0.2, 7, thrusters=False)], ("design",))
    assert w["saturation_s"] == pytest.approx(0.35) and w["first_divergence_s"] is None
    (none,) = trials.summarize([_row(False, 1.0, 1.0, 1, diverged=2.0)], ("design",))
    assert none["bounded_fraction"] == 0.0 and math.isnan(none["rms_pos_m"])


class _ExactDAC:
    """DAC started at U = U*, Gamma = 0, M_lower = diag(M): the model known exactly."""

    def __init__(self, vehicle):
        self.body = RigidBody.from_params(load_vehicle(vehicle).vehicle)

    def build(self, h_s):
        b = self.body
        return ControllerConfig("DAC", M_lower=tuple(b.M_diag), gamma=0.0).build(
            h_s, U0=true_blocks(b.M_diag, b.D_l, b.D_q, b.B1, b.B2))


def test_known_outcomes_give_their_table_cells():
    plan = replace(PLAN, duration_s=10.0)
    still = replace(trials.scenario_of(plan, "wrench", 0), noise=False)
    # K_v h / M_lower = 5: the sampled velocity loop's pole is 1 - 5 = -4, outside the unit
    # circle, so DAAC (which does not refuse gains beyond (42)-(43)) diverges at once.
    too_high = trials.adaptive_config(plan, "DAAC", 5.0, 5.0, 0.0)
    specs = [RunSpec(still, _ExactDAC(plan.vehicle), (("configuration", "exact"),
                                                      ("design", "DAC"))),
             RunSpec(still, too_high, (("configuration", "unstable"), ("design", "DAAC")))]
    exact, unstable = trials.summarize(run_all(specs, workers=1), ("configuration", "design"))
    assert exact["bounded_fraction"] == 1.0 and exact["max_pos_m"] <= 1e-3
    assert exact["saturation_s"] == 0.0
    assert unstable["bounded_fraction"] == 0.0 and unstable["first_divergence_s"] < 2.0
    assert math.isnan(unstable["rms_pos_m"])


def test_saturated_time_counts_what_the_thrusters_could_not_give():
    # The thrusters' bound is far below what a 5 m initial offset asks at the default gains.
    scenario = replace(trials.scenario_of(PLAN, "thrusters", 0),
                       initial_offset=(5.0, 0.0, 0.0, 0.0, 0.0, 0.0), duration_s=3.0)
    config = trials.controllers(PLAN)["CT"]
    (row,) = run_all([RunSpec(scenario, config, (), trials.limits_of(scenario))], workers=1)
    result = simulate(scenario, config.build(scenario.h_s), limits=trials.limits_of(scenario))
    shortfall = np.linalg.norm(result.tau - result.tau_applied, axis=1)
    assert trials.saturation_s(row) > 0.5        # the first second or more
    assert trials.saturation_s(row) <= scenario.duration_s
    assert shortfall[:5].min() > 10.0            # what was asked was not given


def _recomputed(rows_csv):
    """The table from trial_rows.csv, by a second reading of the definitions."""
    with open(rows_csv, newline="") as handle:
        rows = list(csv.DictReader(handle))
    out = {}
    for r in rows:
        out.setdefault((r["configuration"], r["design"]), []).append(r)
    table = {}
    for key, members in out.items():
        bounded = [r for r in members if r["bounded"] == "True"]
        sat_column = "thruster_saturated_samples" if members[0]["thrusters"] == "True" \
            else "saturated_samples"
        table[key] = {
            "runs": len(members), "bounded_fraction": len(bounded) / len(members),
            "rms_pos_m": sum(float(r["rms_pos_m"]) for r in bounded) / len(bounded),
            "max_pos_m": max(float(r["max_pos_m"]) for r in bounded),
            "max_att_rad": max(float(r["max_att_rad"]) for r in bounded),
            "saturation_s": sum(int(r[sat_column]) * float(r["h_s"]) for r in bounded)
            / len(bounded)}
    return table


def test_command_writes_the_table_of_its_runs(tmp_path):
    assert main(["trials", "--out", str(tmp_path), "--quick", "--workers", "1"]) == 0
    for name in ("trials.md", "trials.csv", "trial_rows.csv", "gains.csv", "gains_rows.csv",
                 "trials_rms_pos.png", "trials_failure_timeline.png", "trials_gains.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    with open(tmp_path / "trials.csv", newline="") as handle:
        table = list(csv.DictReader(handle))
    assert [(r["configuration"], r["design"]) for r in table] == [
        (c, d) for c in trials.CONFIGURATIONS for d in trials.TRIAL_DESIGNS]
    expected = _recomputed(tmp_path / "trial_rows.csv")
    for r in table:
        want = expected[(r["configuration"], r["design"])]
        assert int(r["runs"]) == want["runs"] == len(PLAN.seeds)
        for key in ("bounded_fraction", "rms_pos_m", "max_pos_m", "max_att_rad",
                    "saturation_s"):
            assert float(r[key]) == pytest.approx(want[key], rel=1e-12), (r, key)
    # The thrusters saturate somewhere in the quick runs, and the failure is found.
    assert any(float(r["saturation_s"]) > 0 for r in table if r["configuration"] != "wrench")
    with open(tmp_path / "trial_rows.csv", newline="") as handle:
        failed = [r for r in csv.DictReader(handle) if r["configuration"] == "thruster failure"]
    assert all(PLAN.failed_thruster in r["thruster_failures_found"] for r in failed)
    text = (tmp_path / "trials.md").read_text()
    assert "rov-sim trials --out" in text and "--quick" in text
    assert text.count("| thruster failure |") == len(trials.TRIAL_DESIGNS)


def test_a_run_row_holds_the_rms_of_its_series():
    scenario = trials.scenario_of(PLAN, "thrusters+current", 1)
    config = trials.controllers(PLAN)["DAC"]
    (row,) = run_all([RunSpec(scenario, config, (), trials.limits_of(scenario))], workers=1)
    result = simulate(scenario, config.build(scenario.h_s), limits=trials.limits_of(scenario))
    position = np.linalg.norm(result.eta[:, :3] - result.eta_r[:, :3], axis=1)
    assert row["rms_pos_m"] == pytest.approx(np.sqrt(np.mean(position ** 2)), rel=1e-12)
    assert row["max_pos_m"] == pytest.approx(position.max(), rel=1e-12)


def test_plan_refuses_what_it_cannot_run():
    with pytest.raises(ValueError, match="failed_thruster"):
        trials.trial_specs(replace(PLAN, failed_thruster="T9"))
    with pytest.raises(ValueError, match="thrusters"):
        trials.trial_specs(replace(PLAN, vehicle="paper_rov"))
    with pytest.raises(ValueError, match="failure_fraction"):
        trials.trial_specs(replace(PLAN, failure_fraction=1.0))


def test_main_table_flies_the_vehicle_files_defaults():
    description = load_vehicle(PLAN.vehicle)
    law = trials.controllers(PLAN)["DAC"].build(PLAN.h_s)
    K_p = (np.full(6, 1.0 / PLAN.h_s) if description.K_p is None
           else np.asarray(description.K_p))
    np.testing.assert_allclose(np.diag(law.gains.K_p), K_p)
    np.testing.assert_allclose(np.diag(law.gains.K_v),
                               np.asarray(description.M_lower) / PLAN.h_s)
