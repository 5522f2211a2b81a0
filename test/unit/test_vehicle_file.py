"""Vehicle description files: the presets, every rule of the check, lookup, the plant built
from a file, and a free decay against its closed form."""
import copy
import itertools
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.thrusters import Thruster, ThrusterSet
from rov_adaptive_control.model.vehicle import (PAPER_M_LOWER, PlantParams, VehicleParams,
                                                paper_mass_events)
from rov_adaptive_control.model.vehicle_file import (VehicleFileError, load_vehicle,
                                                     parse_vehicle, vehicle_names, vehicle_path)
from rov_adaptive_control.sim.plant import PlantSimulator
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.sim.scenario import Scenario, plant_params

ROOT = Path(__file__).resolve().parents[2]
VEHICLES = ROOT / "config" / "vehicles"


def document(name: str) -> dict:
    return yaml.safe_load((VEHICLES / f"{name}.yaml").read_text())


def errors_of(doc) -> list:
    with pytest.raises(VehicleFileError) as info:
        parse_vehicle(doc, "test.yaml")
    return info.value.errors


# --- the presets ------------------------------------------------------------------------

def test_the_paper_file_is_model_vehicle_exactly():
    paper = load_vehicle("paper_rov")
    assert paper.vehicle == VehicleParams()
    assert paper.M_lower == PAPER_M_LOWER
    assert paper.thrusters is None and paper.wrench_bound() is None
    times = make_path("paper_mission").mass_event_times_s
    assert paper.mass_events(times) == paper_mass_events(*times)
    assert paper.mass_events(()) == ()          # paths without payload times: no events
    a, b = RigidBody.from_params(paper.vehicle).terms, RigidBody.from_params(VehicleParams()).terms
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_the_default_scenario_plant_is_the_case_study():
    path = make_path("paper_mission")
    params = plant_params(Scenario(), path)
    assert params == PlantParams(VehicleParams(), paper_mass_events(*path.mass_event_times_s))


def test_bluerov2_heavy_numbers_are_the_cited_ones():
    rov = load_vehicle("bluerov2_heavy")
    body = RigidBody.from_params(rov.vehicle)
    # von Benzon et al. 2022, Table A1: m + X_udot ..., I + K_pdot ...
    np.testing.assert_allclose(body.M_diag, [13.5 + 6.36, 13.5 + 7.12, 13.5 + 18.68,
                                             0.26 + 0.189, 0.23 + 0.135, 0.37 + 0.222])
    np.testing.assert_array_equal(rov.vehicle.D_l(), np.diag([13.7, 0, 33.0, 0, 0.8, 0]))
    np.testing.assert_array_equal(np.einsum("kkk->k", rov.vehicle.D_q()),
                                  [141.0, 217.0, 190.0, 1.19, 0.47, 1.5])
    W, B = 13.5 * 9.82, 1000.0 * 9.82 * 0.0134
    g_F = body.restoring(np.zeros(6))
    np.testing.assert_allclose(g_F, [0, 0, -(W - B), 0, 0, 0], atol=1e-12)
    # pitched 0.3 rad: the CB 0.01 m above the CG rights it with B BG sin(theta)
    np.testing.assert_allclose(body.restoring(np.array([0, 0, 0, 0, 0.3, 0]))[4],
                               B * 0.01 * math.sin(0.3), rtol=1e-12)
    assert rov.thrusters.count == 8
    T = rov.thrusters.configuration_matrix()
    assert np.linalg.matrix_rank(T) == 6         # the Heavy is fully actuated
    np.testing.assert_allclose(np.abs(T[5, :4]), 0.156 * math.sqrt(0.5) + 0.111 * math.sqrt(0.5))
    assert all(t.time_constant_s == 0.076 for t in rov.thrusters.thrusters)


def test_every_file_in_config_vehicles_loads():
    names = vehicle_names()
    assert {"paper_rov", "bluerov2_heavy"} <= set(names)
    for name in names:
        assert load_vehicle(name).name == name


# --- lookup -----------------------------------------------------------------------------

def test_a_vehicle_is_found_by_name_or_by_path(tmp_path):
    assert vehicle_path("bluerov2_heavy") == (VEHICLES / "bluerov2_heavy.yaml").resolve()
    copy_path = tmp_path / "mine.yaml"
    copy_path.write_text((VEHICLES / "bluerov2_heavy.yaml").read_text())
    assert load_vehicle(str(copy_path)).vehicle == load_vehicle("bluerov2_heavy").vehicle
    with pytest.raises(ValueError, match="unknown vehicle 'nautilus'.*bluerov2_heavy"):
        load_vehicle("nautilus")
    with pytest.raises(ValueError, match="does not exist"):
        load_vehicle(str(tmp_path / "missing.yaml"))


def test_an_edited_file_is_read_again(tmp_path):
    path = tmp_path / "v.yaml"
    doc = document("bluerov2_heavy")
    path.write_text(yaml.safe_dump(doc))
    assert load_vehicle(str(path)).vehicle.M_b[0] == 13.5
    doc["rigid_body"]["mass_kg"] = 14.0
    path.write_text(yaml.safe_dump(doc) + "\n# edited\n")
    assert load_vehicle(str(path)).vehicle.M_b[0] == 14.0


def test_bad_yaml_is_one_error(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(VehicleFileError, match="not valid YAML"):
        load_vehicle(str(path))


# --- the rules: each bad field is one error that names it and its rule ------------------

def _set(doc, keys, value):
    node = doc
    for key in keys[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value


_DELETE = object()
COUPLING = {"row": "K", "col": "v", "value": 1.0}
BAD_FIELDS = [
    # (change, field named, words of the rule)
    ((("mass_kg_typo",), 1.0), "mass_kg_typo", "unknown key"),
    ((("rigid_body", "mass_kg"), "80 kg"), "rigid_body.mass_kg", "must be a number"),
    ((("rigid_body", "mass_kg"), -1.0), "rigid_body.mass_kg", "> 0"),
    ((("rigid_body", "mass_kg"), float("nan")), "rigid_body.mass_kg", "finite"),
    ((("rigid_body", "mass_kg"), _DELETE), "rigid_body.mass_kg", "is required"),
    ((("rigid_body", "inertia_kgm2"), [1.0, -1.0, 1.0]), "rigid_body.inertia_kgm2",
     "positive definite"),
    ((("rigid_body", "inertia_kgm2"), [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]),
     "rigid_body.inertia_kgm2", "symmetric"),
    ((("rigid_body", "inertia_kgm2"), [[1, 0.1, 0], [0.1, 1, 0], [0, 0, 1]]),
     "rigid_body.inertia_kgm2", "diagonal"),
    ((("rigid_body", "centre_of_gravity_m"), [0.0, 0.0, 0.02]),
     "rigid_body.centre_of_gravity_m", "body origin is the CG"),
    ((("rigid_body", "spin"), 1.0), "rigid_body.spin", "unknown key"),
    ((("added_mass",), [1.0] * 5), "added_mass", "list of 6"),
    ((("added_mass",), [-30.0, 1, 1, 1, 1, 1]), "added_mass", ">= 0"),
    ((("added_mass",), np.diag([1.0] * 6).tolist()[:5] + [[0, 1, 0, 0, 0, 1]]),
     "added_mass", "symmetric"),
    ((("hydrostatics", "buoyancy_N"), 100.0), "hydrostatics", "exactly one of"),
    ((("hydrostatics", "water_density_kgpm3"), _DELETE), "hydrostatics.water_density_kgpm3",
     "is required with displaced_volume_m3"),
    ((("linear_damping", "diagonal"), [1.0, -1.0, 1, 1, 1, 1]), "linear_damping.diagonal",
     ">= 0"),
    ((("linear_damping", "couplings"), [dict(COUPLING, value=100.0)]), "linear_damping",
     "positive semidefinite"),
    ((("linear_damping", "couplings"), [dict(COUPLING, row="W")]),
     "linear_damping.couplings[0]", "row must be one of"),
    ((("linear_damping", "couplings"), [dict(COUPLING, row="Y")]),
     "linear_damping.couplings[0]", "off the diagonal"),
    ((("quadratic_damping", "couplings"), [dict(COUPLING, speed="v", value=5000.0)]),
     "quadratic_damping", "dissipative"),
    ((("payload_events",), [{"name": "drop", "t_s": 1.0, "delta_mass_kg": -13.5,
                             "delta_inertia_kgm2": [0, 0, 0], "delta_added_mass": [0] * 6}]),
     "payload_events[0]", "M_b > 0"),
    ((("payload_events",), [{"name": "drop", "delta_mass_kg": 1.0,
                             "delta_inertia_kgm2": [0, 0, 0], "delta_added_mass": [0] * 6}]),
     "payload_events[0]", "exactly one of t_s, at_path_event"),
    ((("thrusters", 0, "direction"), [1.0, 1.0, 0.0]), "thrusters[0].direction", "unit vector"),
    ((("thrusters", 0, "f_min_N"), 1.0), "thrusters[0].f_min_N", "<= 0"),
    ((("thrusters", 0, "f_max_N"), -1.0), "thrusters[0].f_max_N", ">= 0"),
    ((("thrusters", 0, "time_constant_s"), -0.1), "thrusters[0].time_constant_s", ">= 0"),
    ((("thrusters", 1, "name"), "T1"), "thrusters[1].name", "unique"),
    ((("thrusters", 0, "thrust"), 3.0), "thrusters[0].thrust", "unknown key"),
    ((("controller", "M_lower"), [1.0, 1, 1, 1, 1, 0]), "controller.M_lower", "> 0"),
    ((("controller", "K_p"), [1.0, 1, 1, 1, 1, -1]), "controller.K_p", ">= 0"),
    ((("controller", "K_p"), [1.0] * 5), "controller.K_p", "list of 6"),
    ((("attitude",), "rodrigues"), "attitude", "must be one of euler, quaternion"),
]


@pytest.mark.parametrize("change,field,rule", BAD_FIELDS, ids=[c[1] + ":" + c[2]
                                                              for c in BAD_FIELDS])
def test_a_bad_field_is_refused_naming_it_and_the_rule(change, field, rule):
    doc = document("bluerov2_heavy")
    _set(doc, *change)
    errors = errors_of(doc)
    assert len(errors) == 1, errors
    name, what = errors[0]
    assert name == field and rule in what, errors[0]


def test_every_bad_field_is_reported_at_once():
    doc = document("bluerov2_heavy")
    doc["rigid_body"]["mass_kg"] = 0.0
    doc["thrusters"][2]["f_min_N"] = 3.0
    doc["colour"] = "blue"
    message = str(VehicleFileError("x", errors_of(doc)))
    names = [name for name, _ in errors_of(doc)]
    assert sorted(names) == ["colour", "rigid_body.mass_kg", "thrusters[2].f_min_N"]
    assert "3 error(s)" in message


def test_the_paper_couplings_pass_and_a_reversed_one_of_the_same_size_too():
    # D_q,v[K, v] = 48.75 leans on d_v = 195 and d_p = 5.0052: dissipative either sign
    doc = document("paper_rov")
    doc["quadratic_damping"]["couplings"][0]["value"] = -48.75
    assert parse_vehicle(doc).vehicle.D_q()[1, 3, 1] == -48.75


def test_a_scenario_or_a_node_parameter_with_a_bad_vehicle_does_not_start(tmp_path):
    from rov_adaptive_control.parameters.plant import PLANT_SIM
    bad = tmp_path / "bad.yaml"
    doc = document("bluerov2_heavy")
    doc["rigid_body"]["mass_kg"] = -2.0
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(ValueError, match="rigid_body.mass_kg"):
        Scenario(vehicle=str(bad)).validate()
    with pytest.raises(ValueError, match="(?s)vehicle = .*rigid_body.mass_kg: must be > 0"):
        PLANT_SIM.validate({"vehicle": str(bad)})
    out = subprocess.run([sys.executable, "-m", "rov_adaptive_control.cli.sim", "run",
                          "--vehicle", str(bad), "--duration", "0.1", "--out",
                          str(tmp_path / "run")], capture_output=True, text=True)
    assert out.returncode == 2 and "rigid_body.mass_kg: must be > 0" in out.stderr
    assert not (tmp_path / "run").exists()


# --- thrusters: the wrench bound ---------------------------------------------------------

def _vertex_bound(thrusters: ThrusterSet) -> np.ndarray:
    """max |(T f)_i| over the 2^n vertices of the box (a linear function's maximum over a box
    is at a vertex): the oracle of wrench_bound."""
    T = thrusters.configuration_matrix()
    box = list(zip(thrusters.f_min_N, thrusters.f_max_N))
    best = np.zeros(6)
    for f in itertools.product(*box):
        best = np.maximum(best, np.abs(T @ np.array(f)))
    return best


def test_wrench_bound_is_the_box_maximum_for_the_heavy():
    heavy = load_vehicle("bluerov2_heavy")
    np.testing.assert_allclose(heavy.wrench_bound(), _vertex_bound(heavy.thrusters),
                               rtol=1e-12)
    T = heavy.thrusters.configuration_matrix()  # symmetric limits: sum_j |T_ij| F_j
    np.testing.assert_allclose(heavy.wrench_bound(), np.abs(T).sum(axis=1) * 30.4, rtol=1e-12)


def test_wrench_bound_with_asymmetric_limits_is_the_box_maximum():
    rng = np.random.default_rng(4)
    for _ in range(20):
        thrusters = []
        for j in range(6):
            d = rng.standard_normal(3)
            thrusters.append(Thruster(f"t{j}", tuple(rng.uniform(-0.3, 0.3, 3)),
                                      tuple(d / np.linalg.norm(d)), -rng.uniform(0, 40),
                                      rng.uniform(0, 50)))
        s = ThrusterSet(tuple(thrusters))
        np.testing.assert_allclose(s.wrench_bound(), _vertex_bound(s), rtol=1e-12)


def test_tau_max_is_capped_by_the_thrusters_offline(tmp_path):
    from rov_adaptive_control.cli.sim import build_parser, limits_from
    args = build_parser().parse_args(["run", "--vehicle", "bluerov2_heavy", "--out", "x",
                                      "--tau-max", "50", "50", "50", "5", "50", "5"])
    bound = load_vehicle("bluerov2_heavy").wrench_bound()
    np.testing.assert_array_equal(limits_from(args).tau_max,
                                  np.minimum([50, 50, 50, 5, 50, 5], bound))
    args = build_parser().parse_args(["run", "--out", "x"])          # the paper: no thrusters
    assert limits_from(args).tau_max == (1e4,) * 6


# --- the plant of a file: free decay ----------------------------------------------------

def test_free_surge_decay_with_linear_damping_matches_the_exponential():
    """Neutral buoyancy, no quadratic damping: u(t) = u0 exp(-d t / m) and
    x(t) = u0 (m / d) (1 - exp(-d t / m)), m = m_b + X_udot magnitude, d = X_u magnitude."""
    doc = document("bluerov2_heavy")
    doc["hydrostatics"] = {"centre_of_buoyancy_m": [0.0, 0.0, -0.01], "buoyancy_ratio": 1.0}
    doc["quadratic_damping"] = {"diagonal": [0.0] * 6}
    rov = parse_vehicle(doc)
    h, u0 = 0.05, 0.8
    plant = PlantSimulator(PlantParams(rov.vehicle), h, np.zeros(6), nu0=[u0, 0, 0, 0, 0, 0])
    m, d = 13.5 + 6.36, 13.7
    worst = 0.0
    for n in range(1, 401):
        plant.step(np.zeros(6))
        t = n * h
        u, x = u0 * math.exp(-d * t / m), u0 * m / d * (1.0 - math.exp(-d * t / m))
        worst = max(worst, abs(plant.nu[0] - u) / u, abs(plant.eta[0] - x) / x)
        assert np.all(plant.nu[1:] == 0.0) and np.all(plant.eta[1:] == 0.0)
    assert worst < 1e-6, worst
