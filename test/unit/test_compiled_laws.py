"""The numba law kernels give the numbers of the numpy path (compiled_laws.py against
laws.py), sample by sample along closed loops, and refuse what it refuses. Nothing here
measures time."""
import numpy as np
import pytest

from rov_adaptive_control.control import compiled_laws
from rov_adaptive_control.control.gains import DAC_BLOCKS
from rov_adaptive_control.model.regressor import N_BLOCKS
from rov_adaptive_control.model.kinematics import GimbalLockError
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.control.robust import RobustAdaptation
from rov_adaptive_control.sim.scenario import Scenario, plant_params
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.model.vehicle import PAPER_M_LOWER
from rov_adaptive_control.sim.plant import PlantSimulator

needs_numba = pytest.mark.skipif(not compiled_laws.ENABLED,
                                 reason="numba not installed (the 'fast' extra) or ROV_NO_NUMBA=1")
pytestmark = needs_numba
RTOL = 1e-12
H = 0.05
M_LOWER = np.array(PAPER_M_LOWER)
FIELDS = ("t_s", "eta_err", "nu_err", "tau", "Q", "delta_Q_pred", "tau2_branch", "U_norms",
          "adapted")


def assert_close(got, expected, what):
    """rtol RTOL, and the same absolute slack on the array's scale (entries cross zero)."""
    got, expected = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    finite = expected[np.isfinite(expected)]
    scale = float(np.abs(finite).max()) if finite.size else 0.0
    np.testing.assert_allclose(got, expected, rtol=RTOL, atol=RTOL * scale, err_msg=what)


def assert_same_step(kernel_law, numpy_law, tau_k, tau_n, n):
    assert_close(tau_k, tau_n, f"tau at n = {n}")
    assert_close(kernel_law.U, numpy_law.U, f"U at n = {n}")
    got, expected = kernel_law.last, numpy_law.last
    for name in FIELDS:
        a, b = getattr(got, name), getattr(expected, name)
        if isinstance(b, (str, bool)):
            assert a == b, f"{name} at n = {n}: {a!r} != {b!r}"
        elif name == "delta_Q_pred":
            # A sum of terms that cancel: compared on the scale of the largest one.
            assert a == pytest.approx(b, rel=RTOL, abs=1e-10 * (1.0 + abs(got.Q))), n
        else:
            assert_close(a, b, f"{name} at n = {n}")
    assert type(got.Q) is float and type(got.delta_Q_pred) is float


def synchronise(numpy_law, kernel_law):
    """The numpy law continues from the kernel law's state, so that each sample compares one
    step from the same state (the closed loop would let rounding grow over a run)."""
    numpy_law.U = kernel_law.U.copy()
    previous = kernel_law._previous
    numpy_law._previous = None if previous is None else tuple(v.copy() for v in previous)


def lockstep(config, seed=0, steps=300, scenario_kwargs=None, every_step=None):
    """Drive the plant with the kernel law; step a twin on the numpy path on the same
    measurement and compare. every_step(n, kernel_law, numpy_law, tau) may act on both
    (history, applied wrench, gains). Returns the kernel law's tau2 branches."""
    scenario = Scenario(duration_s=steps * H, noise=True, seed=seed, **(scenario_kwargs or {}))
    path = make_path(scenario.path)
    plant = PlantSimulator(plant_params(scenario, path), H, path.sample(0.0).eta_r,
                           seed=seed)
    kernel_law, numpy_law = config.build(H), config.build(H)
    branches = []
    ref = path.sample(0.0)
    for n in range(steps):
        ref_next = path.sample((n + 1) * H)
        eta_m, nu_m = plant.measure()
        tau_n = numpy_law._step_numpy(n * H, eta_m, nu_m, ref, ref_next)
        tau_k = kernel_law.step(n * H, eta_m, nu_m, ref, ref_next)
        assert_same_step(kernel_law, numpy_law, tau_k, tau_n, n)
        branches.append(kernel_law.last.tau2_branch)
        if every_step is not None:
            every_step(n, kernel_law, numpy_law, tau_k)
        synchronise(numpy_law, kernel_law)
        plant.step(tau_k)
        ref = ref_next
    return branches


# ---- DAC: every tau2 branch, gains, Gamma and M_lower forms ----

@pytest.mark.parametrize("seed", [0, 7])
@pytest.mark.parametrize("rule", ["paper", "vertex"])
def test_dac_kernel_equals_numpy_path_with_the_papers_gains(seed, rule):
    branches = lockstep(ControllerConfig("DAC", tau2_rule=rule), seed=seed)
    assert set(branches) == ({"real_part"} if rule == "paper" else {"vertex"})


@pytest.mark.parametrize("seed", [1, 4])
def test_dac_kernel_equals_numpy_path_on_the_root_branch(seed):
    """K_v below M_lower/h makes b_bar nonzero, and (32) then has real roots."""
    config = ControllerConfig("DAC", K_p=np.full(6, 0.6 / H), K_v=0.7 * M_LOWER / H)
    assert "root" in lockstep(config, seed=seed)


def test_dac_kernel_equals_numpy_path_with_matrix_gamma_and_non_diagonal_M_lower():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(DAC_BLOCKS, 6, 6))
    Gamma = np.eye(6) + 0.05 * (A + A.transpose(0, 2, 1))  # symmetric, positive definite
    M_lower = np.diag(M_LOWER) + 0.5 * (np.ones((6, 6)) - np.eye(6))
    config = ControllerConfig("DAC", K_v=0.7 * M_lower / H, M_lower=M_lower, gamma=Gamma)
    law = config.build(H)
    assert law._gamma_scalars is None  # the batched matrix product, not the scalar path
    lockstep(config, seed=3)


# ---- DAAC ----

@pytest.mark.parametrize("seed", [0, 5])
def test_daac_kernel_equals_numpy_path(seed):
    branches = lockstep(ControllerConfig("DAAC"), seed=seed)
    assert set(branches) == {"none"}


def test_daac_kernel_equals_numpy_path_with_matrix_gamma():
    rng = np.random.default_rng(8)
    A = rng.normal(size=(N_BLOCKS + 1, 6, 6))
    Gamma = np.eye(6) + 0.05 * (A + A.transpose(0, 2, 1))
    lockstep(ControllerConfig("DAAC", gamma=Gamma), seed=2)


# ---- robust modifications, history and applied wrench, gains changes ----

# The bounds clip and the dead zones freeze at some samples of these runs (|nu~| is below
# 0.2 at about a third of them).
ROBUST_CASES = [RobustAdaptation(projection_bound=0.05), RobustAdaptation(sigma=0.5),
                RobustAdaptation(dead_zone=0.2),
                RobustAdaptation(projection_bound=0.1, sigma=0.2, dead_zone=0.15)]


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
@pytest.mark.parametrize("robust", ROBUST_CASES, ids=lambda r: r.label)
def test_kernel_with_robust_modifications_equals_numpy_path(design, robust):
    lockstep(ControllerConfig(design, robust=robust), seed=6, steps=200)


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_the_projection_case_clips(design):
    """The projection case above meets its bound (else it would test nothing there)."""
    scenario = Scenario(duration_s=10.0, noise=True, seed=6)
    bound = ROBUST_CASES[0].projection_bound
    free = simulate(scenario, ControllerConfig(design).build(H))
    assert np.max(free.U_norms[:, :N_BLOCKS]) > bound
    clipped = simulate(scenario, ControllerConfig(design, robust=ROBUST_CASES[0]).build(H))
    assert np.max(clipped.U_norms[:, :N_BLOCKS]) <= bound * (1 + 1e-12)


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_kernel_equals_numpy_path_through_gaps_applied_wrenches_and_new_gains(design):
    tau_max = 150.0
    faster = ControllerConfig(design, gamma=2.0, tau2_rule="vertex").build(H).gains

    def every_step(n, kernel_law, numpy_law, tau):
        for law in (kernel_law, numpy_law):
            if n % 37 == 5:
                law.forget_history()
            if n % 3 == 0:
                law.set_applied_tau(np.clip(tau, -tau_max, tau_max))
            if n == 120:
                law.set_gains(faster)
            if n == 200:
                law.robust = RobustAdaptation(sigma=0.3)

    branches = lockstep(ControllerConfig(design), seed=9, steps=260, every_step=every_step)
    if design == "DAC":
        assert "vertex" in branches and "real_part" in branches


def test_dac_kernel_does_not_adapt_at_the_first_sample_nor_after_a_gap():
    law = ControllerConfig("DAC").build(H)
    path = make_path("paper_mission")
    refs = [path.sample(n * H) for n in range(4)]
    eta, nu = refs[0].eta_r + 0.05, np.full(6, 0.2)
    law.step(0.0, eta, nu, refs[0], refs[1])
    assert not law.last.adapted and np.all(law.U == 0.0)
    law.step(H, eta, nu, refs[1], refs[2])
    assert law.last.adapted and np.any(law.U != 0.0)
    U = law.U.copy()
    law.forget_history()
    law.step(2 * H, eta, nu, refs[2], refs[3])
    assert not law.last.adapted
    np.testing.assert_array_equal(law.U, U)


# ---- whole closed loops, refusals and non-finite inputs ----

@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_simulate_gives_the_same_run_on_both_law_paths(design, monkeypatch):
    """A whole noisy run in closed loop: the kernel and the numpy path stay within rounding
    (accumulated over 1200 samples, so a looser tolerance than one step's)."""
    scenario = Scenario(duration_s=60.0, noise=True, seed=3)
    runs = {}
    for enabled in (True, False):
        monkeypatch.setattr(compiled_laws, "ENABLED", enabled)
        runs[enabled] = simulate(scenario, ControllerConfig(design).build(H))
    fast, plain = runs[True], runs[False]
    assert fast.metrics["steps"] == plain.metrics["steps"] == scenario.steps
    assert fast.tau2_branch == plain.tau2_branch
    for name in ("tau", "U_norms", "eta_err", "nu_err", "eta", "nu"):
        a, b = getattr(fast, name), getattr(plain, name)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max(), err_msg=name)


def refused_step(law, eta_m, nu_m, ref_n, ref_n1):
    """The GimbalLockError message of one step, with U, history and last left untouched."""
    U, previous, last = law.U.copy(), law._previous, law.last
    with pytest.raises(GimbalLockError) as info:
        law.step(0.0, eta_m, nu_m, ref_n, ref_n1)
    np.testing.assert_array_equal(law.U, U)
    assert law._previous is previous and law.last is last
    return str(info.value)


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_kernel_refuses_gimbal_lock_at_the_measured_and_at_the_predicted_pose(design,
                                                                              monkeypatch):
    path = make_path("paper_mission")
    ref_n, ref_n1 = path.sample(0.0), path.sample(H)
    nu = np.full(6, 0.1)
    at_measurement = ref_n.eta_r.copy()
    at_measurement[4] = np.pi / 2
    near = ref_n.eta_r.copy()
    near[4] = np.pi / 2 - 0.01   # allowed, but q = 0.2 rad/s predicts theta past the margin
    at_prediction = (near, np.array([0, 0, 0, 0, 0.2, 0.0]))
    messages = {}
    for enabled in (True, False):
        monkeypatch.setattr(compiled_laws, "ENABLED", enabled)
        law = ControllerConfig(design).build(H)
        law.step(0.0, ref_n.eta_r, nu, ref_n, ref_n1)  # some history and estimates
        messages[enabled] = (refused_step(law, at_measurement, nu, ref_n, ref_n1),
                             refused_step(law, *at_prediction, ref_n, ref_n1))
        for theta in (np.nan, np.inf):
            eta = ref_n.eta_r.copy()
            eta[4] = theta
            refused_step(law, eta, nu, ref_n, ref_n1)
    assert messages[True][0] == messages[False][0]
    assert "1.5707963" in messages[True][0] and "+-pi/2" in messages[True][0]
    assert messages[True][1].split(" rad")[1:] == messages[False][1].split(" rad")[1:]


def outcome(step):
    """(tau, U) of a step, or the exception it raised, by type and message."""
    try:
        with np.errstate(all="ignore"):
            return step()
    except (GimbalLockError, ValueError) as exc:
        return type(exc), str(exc)


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
@pytest.mark.parametrize("where, value", [("nu", np.nan), ("nu", np.inf), ("eta", np.nan),
                                          ("eta", -np.inf), ("nu_angular", np.inf),
                                          ("ref", np.nan)])
def test_non_finite_inputs_fail_as_on_the_numpy_path(design, where, value):
    """The same refusal (a NaN predicted theta is a GimbalLockError), or no exception and
    the same non-finite entries of tau and U."""
    path = make_path("paper_mission")
    ref_n, ref_n1 = path.sample(0.0), path.sample(H)
    eta, nu = ref_n.eta_r + 0.05, np.full(6, 0.2)
    kernel_law, numpy_law = (ControllerConfig(design).build(H) for _ in range(2))
    for law in (kernel_law, numpy_law):
        law.step(0.0, eta, nu, ref_n, ref_n1)  # the bad sample is then a DAC update too
    eta_bad, nu_bad = eta.copy(), nu.copy()
    if where == "nu":
        nu_bad[1] = value
    elif where == "nu_angular":
        nu_bad[5] = value  # r enters theta_dot only through -sin(phi) r
    elif where == "eta":
        eta_bad[0] = value
    else:
        ref_n1 = type(ref_n1)(ref_n1.t_s, np.full(6, value), ref_n1.eta_r_dot, ref_n1.v_r)
    expected = outcome(lambda: (numpy_law._step_numpy(H, eta_bad, nu_bad, ref_n, ref_n1),
                                numpy_law.U))
    got = outcome(lambda: (kernel_law.step(H, eta_bad, nu_bad, ref_n, ref_n1), kernel_law.U))
    if isinstance(expected[0], type):
        assert got[0] is expected[0] and got[1].split(" rad")[1:] == \
            expected[1].split(" rad")[1:]
        return
    for a, b in zip(got, expected):
        np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b))
    assert not np.all(np.isfinite(got[0]))
    assert kernel_law.last.tau2_branch == numpy_law.last.tau2_branch


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_inputs_the_kernel_does_not_take_go_to_the_numpy_path(design, monkeypatch):
    """A measurement of 5 numbers is refused by the numpy path's own error on both settings."""
    path = make_path("paper_mission")
    ref_n, ref_n1 = path.sample(0.0), path.sample(H)
    errors = {}
    for enabled in (True, False):
        monkeypatch.setattr(compiled_laws, "ENABLED", enabled)
        law = ControllerConfig(design).build(H)
        with pytest.raises(ValueError) as info:
            law.step(0.0, np.zeros(5), np.zeros(6), ref_n, ref_n1)
        errors[enabled] = str(info.value)
    assert errors[True] == errors[False]


@pytest.mark.parametrize("design", ["DAC", "DAAC"])
def test_read_only_estimates_go_to_the_numpy_path(design, monkeypatch):
    """A read-only U (assigned from outside) fails where the numpy path fails: at the first
    update, with its ValueError, not with an error of numba's."""
    path = make_path("paper_mission")
    refs = [path.sample(n * H) for n in range(3)]
    eta, nu = refs[0].eta_r + 0.05, np.full(6, 0.2)
    outcomes = {}
    for enabled in (True, False):
        monkeypatch.setattr(compiled_laws, "ENABLED", enabled)
        law = ControllerConfig(design).build(H)
        law.U = law.U.copy()
        law.U.setflags(write=False)
        results = [outcome(lambda n=n: law.step(n * H, eta, nu, refs[n], refs[n + 1]))
                   for n in range(2)]
        outcomes[enabled] = [r if isinstance(r, tuple) else "stepped" for r in results]
    assert outcomes[True] == outcomes[False]
    assert outcomes[True][-1][0] is ValueError


def test_building_a_law_loads_both_kernels():
    ControllerConfig("DAC").build(H)
    assert compiled_laws.dac_step.signatures and compiled_laws.daac_step.signatures
