"""The real-time loop at h = 0.01 s with a burst of late wrenches, pure: the plant, the
supervisor's message interface and the order in which a controller's executor takes its
readers' messages, as plant_sim and adaptive_controller exchange them (no ROS).

What plant_sim does in real time, each tick n: /clock t_(n-1) is released if wrench n-1 did
not come (it is held back until then), the plant advances with wrench n-1 or, late, zero
(stale_wrench_policy "zero"), and odometry n goes out; /clock t_n follows when wrench n comes.
What an executor does: each wake it takes one message from every reader that holds one, in
a fixed order, odometry before /clock, until none is left. After a late wrench the plant
sends /clock t_n and odometry n+1 together, and the controller takes the odometry first.

On main before the early-odometry rule (control/supervisor.py, EARLY_SAMPLES) that odometry
was beyond the horizon (the latest clock plus one), refused and lost; its wrench was then
missing too, so the next /clock again came with the next odometry: four lost samples in a
row tripped the failsafe, the vehicle got zero thrust for the rest of the run and left the
path (bench/dds_bench.py --load 2: 5 of 5 runs "diverged" at 5.1-13.4 s).
"""
from collections import deque

import numpy as np

from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.control.supervisor import CONTROL, FAILSAFE, Supervisor
from rov_adaptive_control.sim.scenario import Scenario, plant_simulator, scenario_path

H = 0.01
WINDOW_SAMPLES = 20


def run_realtime(late: set, duration_s: float = 8.0) -> dict:
    """The paper mission's DAC at h for duration_s; the wrenches answered in the wakes of the
    samples in `late` reach the plant only after its next tick (a slow controller or a slow
    transport): the plant applies zero over those samples. Returns the supervisor, the
    largest true position error (m), the samples whose wrench the plant applied, and the
    samples controlled."""
    scenario = Scenario(h_s=H, duration_s=duration_s)
    path = scenario_path(scenario)
    steps = scenario.steps
    references = path.sample_many(np.arange(steps + WINDOW_SAMPLES + 1) * H)
    plant = plant_simulator(scenario, path)
    supervisor = Supervisor(ControllerConfig().build(H), H, SafetyLimits(), wait_for_clock=True)
    odometry, clock = deque(), deque()          # the controller's readers
    wrench = {}                                 # the plant's: n -> tau, on time
    applied, controlled = [], []
    max_error = 0.0
    held_clock = None                           # /clock t_n held back until wrench n

    def window(n0):
        return {k: references.sample(k) for k in range(n0, n0 + WINDOW_SAMPLES)}

    def wake(wall_s):
        """The executor: one message per reader per round, odometry first; the answers."""
        answers = []
        while odometry or clock:
            if odometry:
                n, eta_m, nu_m = odometry.popleft()
                answers += supervisor.offer_odometry(n, eta_m, nu_m, wall_s)
            if clock:
                k = clock.popleft()
                answers += supervisor.clock(int(round(k * H * 1e9)), wall_s)
                # the reference node follows the clock: its window from t_k
                answers += supervisor.offer_references(window(k), k, wall_s)
        return answers

    clock.append(0)                             # the plant's first /clock, with sample 0
    for n in range(steps):
        wall_s = n * H
        if n > 0:
            if held_clock is not None:          # wrench n-1 did not come: /clock goes now
                clock.append(held_clock)
                held_clock = None
            tau = wrench.pop(n - 1, None)
            if tau is None:
                tau = np.zeros(6)
            else:
                applied.append(n - 1)
            plant.step(tau)
            max_error = max(max_error, float(np.linalg.norm(
                plant.eta[:3] - references.sample(n).eta_r[:3])))
        supervisor.tick(wall_s)                 # the node's watchdog, every h
        eta_m, nu_m = plant.measure()
        odometry.append((n, eta_m, nu_m))
        held_clock = n if n > 0 else None
        answers = wake(wall_s)
        controlled += [a.n for a in answers if a.kind == CONTROL]
        if n in late:
            continue                            # they arrive after the next tick: ignored
        for answer in answers:
            if answer.n == n and answer.kind in (CONTROL, FAILSAFE):
                wrench[n] = answer.tau
                if held_clock == n:             # wrench n came: /clock t_n goes out
                    clock.append(n)
                    held_clock = None
        wake(wall_s + 0.5 * H)                  # takes /clock t_n
    return dict(supervisor=supervisor, max_error_m=max_error, applied=applied,
                controlled=controlled, steps=steps)


def test_without_late_wrenches_every_sample_is_controlled_on_time():
    run = run_realtime(late=set())
    assert run["supervisor"].failsafe is None
    assert run["applied"] == list(range(run["steps"] - 1))
    assert run["supervisor"].counters["refused_future"] == 0
    assert run["max_error_m"] < 0.05


def test_a_burst_of_forty_late_wrenches_does_not_trip_the_failsafe_or_leave_the_path():
    """40 samples (0.4 s) whose wrenches come late, from t = 3 s: zero thrust over each.
    Before the early-odometry rule: every odometry from the first late wrench on refused as
    future (499), failsafe "odometry stale: none for 2.01 s", zero thrust to the end, 2.1 m
    off the path at 8 s (here 0.014 m)."""
    burst = set(range(300, 340))
    run = run_realtime(late=burst)
    supervisor = run["supervisor"]
    assert supervisor.failsafe is None, supervisor.failsafe
    assert supervisor.counters["failsafe_trips"] == 0
    assert supervisor.counters["refused_future"] == 0
    assert supervisor.counters["early"] >= len(burst)   # each odometry after a late wrench
    # every sample is controlled once; outside the burst every wrench is applied
    assert run["controlled"] == list(range(run["steps"]))
    assert [n for n in range(run["steps"] - 1) if n not in run["applied"]] == sorted(burst)
    assert run["max_error_m"] < 0.1


def test_scattered_late_wrenches_are_each_one_zero_sample_only():
    """67 late of 600 spread over the run (the rate of the run that diverged at 6.37 s)."""
    rng = np.random.default_rng(7)
    late = set(int(k) for k in rng.choice(np.arange(50, 600), 67, replace=False))
    run = run_realtime(late=late, duration_s=6.0)
    supervisor = run["supervisor"]
    assert supervisor.failsafe is None, supervisor.failsafe
    assert [n for n in range(run["steps"] - 1) if n not in run["applied"]] == sorted(late)
    assert run["max_error_m"] < 0.1
