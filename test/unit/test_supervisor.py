"""The safety supervisor's rules, pure: no ROS, time driven by the test.

Each rule has a test that fails when the rule is removed or its comparison is flipped (the
boundary value is tested on both sides). Most drive a ScriptedLaw, whose wrench and estimate
change the test sets; the p_bar feedback and the gap rule use the real DAC.
"""
from dataclasses import fields, replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.control.supervisor import (
    CLOCK_CONFIRMATIONS, CONTROL, DISARMED, EARLY_SAMPLES, ERROR, ESTIMATE_WARN_NORM,
    FAILSAFE, MAX_PENDING, OK, REPEAT, STOP, WARN, Supervisor)
from rov_adaptive_control.model.kinematics import GimbalLockError, pose_error
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.sim.scenario import Scenario

H = 0.05
ETA = np.array([1.0, 2.0, 3.0, 0.01, -0.02, 0.5])
NU = np.array([0.3, 0.0, 0.1, 0.0, 0.0, 0.01])
CONFIG = Path(__file__).parents[2] / "config" / "adaptive_controller.yaml"


class ScriptedLaw:
    """A law whose next wrench (tau_next) and estimate change (dU) the test sets; it records
    its steps, the applied wrenches it is told of, history drops and resets."""

    design = "SCRIPTED"
    n_blocks = 2

    def __init__(self, U0=None):
        self.gains = SimpleNamespace()
        self._U0 = np.zeros((2, 6, 6)) if U0 is None else np.array(U0, dtype=float)
        self.tau_next = np.full(6, 1.0)
        self.dU = None
        self.error = None
        self.steps, self.applied, self.refs = [], [], []
        self.forgotten = self.resets = 0
        self.reset()

    def initial_estimates(self):
        return self._U0.copy()

    def reset(self):
        self.U = self.initial_estimates()
        self.last = None
        self.resets += 1

    def forget_history(self):
        self.forgotten += 1

    def set_applied_tau(self, tau):
        self.applied.append(np.array(tau))

    @property
    def U_norms(self):
        return np.linalg.norm(self.U.reshape(2, -1), axis=1)

    def step(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        if self.dU is not None:
            self.U = self.U + self.dU
        if self.error is not None:
            raise self.error
        self.steps.append(round(t_s / H))
        self.refs.append((ref_n, ref_n1))
        self.last = SimpleNamespace(tau2_branch="none", U_norms=self.U_norms)
        return np.array(self.tau_next, dtype=float)


def reference(n):
    return SimpleNamespace(eta_r=ETA + 0.01 * n, eta_r_dot=np.full(6, 0.01))


def window(n0, count=10):
    return {n0 + k: reference(n0 + k) for k in range(count)}


def make(law=None, **limits):
    events = []
    sup = Supervisor(law or ScriptedLaw(), H, SafetyLimits(**limits),
                     on_event=lambda kind, message: events.append((kind, message)))
    return sup, events


def feed(sup, n, wall_s=0.0, with_window=True, eta=ETA, nu=NU):
    """Window n (optional), then odometry n; the answers."""
    answers = sup.offer_references(window(n), n, wall_s) if with_window else []
    return answers + sup.offer_odometry(n, eta, nu, wall_s)


# --- limits ---------------------------------------------------------------------------------

def test_safety_limits_defaults_are_the_nodes_parameter_defaults():
    params = yaml.safe_load(CONFIG.read_text())["/**"]["ros__parameters"]
    defaults = SafetyLimits()
    for f in fields(SafetyLimits):
        expected = params[f.name]
        assert getattr(defaults, f.name) == (tuple(expected) if f.name == "tau_max"
                                             else expected), f.name
    defaults.validate()


@pytest.mark.parametrize("name, bad, good", [
    ("tau_max", (1e4,) * 5, (0.0,) * 6),
    ("tau_max", (1e4,) * 5 + (-1.0,), (1e9,) * 6),
    ("tau_max", (1e4,) * 5 + (float("nan"),), (1e4,) * 6),
    ("tau_max", "big", (1e4,) * 6),
    ("input_timeout_samples", 0, 1),
    ("input_timeout_samples", 2.5, 1_000_000),
    ("input_timeout_samples", True, 3),
    ("reference_timeout_samples", 1_000_001, 1),
    ("odometry_timeout_s", 0.0, 1e-3),
    ("odometry_timeout_s", float("nan"), 3600.0),
    ("reference_timeout_s", 3600.5, 3600.0),
    ("max_abs_position_m", 0.5, 1.0),
    ("max_abs_velocity", 1e10, 1e9),
    ("max_estimate_deviation", float("inf"), 1e9),
])
def test_safety_limits_validate_names_the_field_and_takes_its_range_ends(name, bad, good):
    with pytest.raises(ValueError, match=name):
        SafetyLimits(**{name: bad}).validate()
    SafetyLimits(**{name: good}).validate()


def test_supervisor_refuses_invalid_limits_and_keeps_the_old_ones():
    sup, _ = make()
    with pytest.raises(ValueError, match="odometry_timeout_s"):
        sup.limits = replace(sup.limits, odometry_timeout_s=-1.0)
    assert sup.limits == SafetyLimits()


# --- the sample rule --------------------------------------------------------------------------

def test_odometry_waits_for_the_references_at_t_n_and_t_n1_and_is_answered_in_order():
    sup, _ = make()
    assert sup.offer_odometry(1, ETA, NU, 0.0) == []
    assert sup.offer_odometry(0, ETA, NU, 0.0) == []
    assert sup.offer_references({0: reference(0)}, 0, 0.0) == []     # t_1 missing
    answers = sup.offer_references(window(0, 3), 0, 0.0)
    assert [(a.n, a.kind) for a in answers] == [(0, CONTROL), (1, CONTROL)]
    assert sup.law.steps == [0, 1]


def test_a_repeat_gets_the_cached_answer_and_older_samples_are_stale():
    sup, _ = make()
    for n in range(3):
        sup.law.tau_next = np.full(6, float(n))
        answered = feed(sup, n)
    assert sup.offer_odometry(2, ETA, NU, 0.0) == [(2, answered[0].tau, REPEAT, False, None)]
    assert sup.offer_odometry(1, ETA, NU, 0.0) == []
    assert sup.offer_odometry(0, ETA, NU, 0.0) == []
    assert sup.counters["repeats"] == 1 and sup.counters["stale"] == 2
    assert sup.law.steps == [0, 1, 2] and sup.counters["samples"] == 3


def test_a_repeat_of_a_waiting_sample_is_counted_and_answered_once():
    sup, _ = make()
    assert sup.offer_odometry(5, ETA, NU, 0.0) == []
    assert sup.offer_odometry(5, ETA, NU, 0.0) == []
    assert sup.counters["repeats"] == 1
    assert [a.n for a in sup.offer_references(window(5), 5, 0.0)] == [5]


def test_the_pending_queue_drops_its_oldest_sample():
    sup, _ = make()
    for n in range(1, MAX_PENDING + 2):
        assert sup.offer_odometry(n, ETA, NU, 0.0) == []
    assert sup.counters["stale"] == 1
    answers = sup.offer_references(window(1, MAX_PENDING + 2), 1, 0.0)
    assert [a.n for a in answers] == list(range(2, MAX_PENDING + 2))


def test_a_sample_whose_reference_can_no_longer_come_is_dropped():
    sup, _ = make()
    assert sup.offer_odometry(1, ETA, NU, 0.0) == []     # window 1 never comes
    assert sup.offer_odometry(2, ETA, NU, 0.0) == []
    assert [a.n for a in sup.offer_references(window(2), 2, 0.0)] == [2]
    assert sup.counters["stale"] == 1
    sup2, _ = make()
    sup2.offer_odometry(3, ETA, NU, 0.0)
    assert sup2.offer_references(window(3, 1), 3, 0.0) == []   # t_4 may still come
    assert sup2.counters["stale"] == 0


# --- stamps against time (issue #14) --------------------------------------------------------

def clocked(n_clock, **limits):
    """A supervisor whose clock reads t_(n_clock) after samples 0 .. n_clock were answered."""
    sup, events = make(**limits)
    for n in range(n_clock + 1):
        sup.clock(int(round(n * H * 1e9)), 0.0)
        feed(sup, n)
    return sup, events


def test_odometry_beyond_the_clock_plus_one_sample_is_refused_and_counted():
    sup, _ = clocked(10)
    assert sup.horizon() == 11
    assert sup.offer_odometry(11 + EARLY_SAMPLES + 1, ETA, NU, 0.0) == []
    assert sup.counters["refused_future"] == 1 and sup.law.steps[-1] == 10
    assert sup.counters["early"] == 0
    # the caller's own clock, when given, bounds it instead (system time, no /clock)
    assert sup.horizon(int(20 * H * 1e9)) == 21
    assert sup.offer_references(window(11), 11, 0.0) == []
    assert [a.n for a in sup.offer_odometry(11, ETA, NU, 0.0)] == [11]      # at the horizon


def test_odometry_taken_before_its_clock_is_held_until_the_clock_reaches_it():
    """A loaded controller's executor takes odometry n+1 before /clock t_n, which the plant
    sent first: bench/dds_bench.py --load 2 lost it as "future", then each next sample the
    same way (its wrench missing, the next /clock came with the next odometry), and four in
    a row tripped the failsafe (5 of 5 runs)."""
    sup, events = clocked(10)
    sup.offer_references(window(11), 11, 0.0)
    assert sup.odometry_wanted(12, 0.0)
    assert sup.offer_odometry(12, ETA, NU, 0.01) == []                  # horizon 11 + 1
    assert sup.counters["early"] == 1 and sup.counters["refused_future"] == 0
    assert not sup.odometry_wanted(12, 0.0)                            # held already
    assert sup.offer_odometry(12, ETA + 1.0, NU, 0.0) == []             # the first one stays
    assert sup.counters["repeats"] == 2
    assert [a.n for a in sup.offer_odometry(11, ETA, NU, 0.0)] == [11]
    answer, = sup.clock(int(round(11 * H * 1e9)), 0.02)               # the clock reaches 12
    assert (answer.n, answer.kind) == (12, CONTROL) and sup.law.steps[-2:] == [11, 12]
    assert sup.counters["gaps"] == 0 and sup.failsafe is None and not events
    # held against the supervisor's clock only: a caller's clock refuses beyond its horizon
    assert sup.offer_odometry(14, ETA, NU, 0.0, now_ns=int(round(12 * H * 1e9))) == []
    assert sup.counters["refused_future"] == 1 and sup.counters["early"] == 1


def test_held_odometry_is_forgotten_when_the_clock_jumps_back():
    sup, _ = clocked(10)
    sup.offer_odometry(12, ETA, NU, 0.0)
    for _ in range(CLOCK_CONFIRMATIONS):                # a restarted plant: a new time line
        sup.clock(0, 0.0)
    assert "/clock jumped back" in sup.failsafe
    sup.clock(int(round(12 * H * 1e9)), 0.0)
    assert sup.last_answered is None and sup.law.steps[-1] == 10


def test_a_forged_next_sample_that_jumps_is_refused_and_the_real_one_is_taken():
    """Probe: one odometry stamped n+1..n+3 with the position 5 m off was taken into the law
    (a saturated wrench went out stamped for the real sample)."""
    sup, _ = clocked(10)
    sup.offer_references(window(11), 11, 0.0)
    forged = ETA + np.array([5.0, 0, 0, 0, 0, 0])
    for n in (11, 12, 13):
        assert sup.offer_odometry(n, forged, NU, 0.0) == []
    # 11 jumps, 12 is held for the clock, 13 is beyond it
    assert sup.counters["refused_jump"] == 1 and sup.counters["refused_future"] == 1
    assert sup.counters["early"] == 1 and sup.law.steps[-1] == 10
    answer, = sup.offer_odometry(11, ETA, NU, 0.0)
    assert answer.kind == CONTROL and sup.law.steps[-1] == 11 and sup.failsafe is None
    # the held forgery meets the motion rule when the clock reaches it; the real one follows
    assert sup.clock(int(round(11 * H * 1e9)), 0.0) == []
    assert sup.counters["refused_jump"] == 2
    answer, = sup.offer_odometry(12, ETA, NU, 0.0)
    assert answer.kind == CONTROL and sup.law.steps[-1] == 12


def test_the_motion_rule_is_max_speed_m_s_per_sample_apart():
    step = 10.0 * H                                  # the default max_speed_m_s, one sample
    sup, _ = clocked(0)
    sup.offer_references(window(1), 1, 0.0)
    sup.clock(int(3 * H * 1e9), 0.0)
    at_limit = ETA + np.array([0.0, 2 * step, 0, 0, 0, 0])
    beyond = ETA + np.array([0.0, 2 * step * (1 + 1e-6), 0, 0, 0, 0])
    assert sup.offer_odometry(2, beyond, NU, 0.0) == [] and sup.counters["refused_jump"] == 1
    assert sup.offer_odometry(2, at_limit, NU, 0.0) != []   # two samples after sample 0
    # beyond input_timeout_samples + 1 samples the rule does not apply (the gap trips)
    far = clocked(0)[0]
    far.clock(int(10 * H * 1e9), 0.0)
    answer, = far.offer_odometry(5, ETA + 100.0, NU, 0.0)
    assert far.counters["refused_jump"] == 0
    assert answer.kind == FAILSAFE and "odometry stale" in far.failsafe


def test_a_flood_of_future_odometry_neither_evicts_real_samples_nor_locks_out():
    """Probe: 110 odometry stamped far in the future evicted every real sample (failsafe
    after 2 s), `arm` was refused for good and the stop wrench carried the future stamp."""
    sup, _ = clocked(10)
    far = 10_000
    for k in range(110):
        assert sup.offer_odometry(far + k, ETA, NU, 0.0) == []
    assert sup.counters["refused_future"] == 110 and sup.counters["stale"] == 0
    sup.offer_references(window(11), 11, 0.1)
    assert [a.kind for a in sup.offer_odometry(11, ETA, NU, 0.1)] == [CONTROL]
    sup.trip("test")                                 # a stop wrench is stamped next, not far
    assert [(a.n, a.kind) for a in sup.tick(0.2)] == [(12, STOP)]
    sup.clock(int(12 * H * 1e9), 0.2)
    sup.offer_references(window(12), 12, 0.2)
    sup.offer_odometry(12, ETA, NU, 0.2)
    assert sup.arm(0.2) == (True, "armed")


def test_a_future_reference_window_is_refused_and_real_windows_stay_fresh():
    """Probe: one reference window stamped far in the future made every real window stale
    (failsafe, `arm` refused for good)."""
    sup, _ = clocked(10)
    assert sup.offer_references(window(5000), 5000, 0.0) == []
    assert sup.counters["refused_future"] == 1
    sup.offer_references(window(11), 11, 0.0)
    assert sup.counters["stale_windows"] == 0
    assert [a.kind for a in sup.offer_odometry(11, ETA, NU, 0.0)] == [CONTROL]
    assert sup.window_wanted(11) and not sup.window_wanted(12)


def test_without_a_clock_the_look_ahead_is_max_pending_after_the_last_answer():
    sup, _ = make()
    assert sup.horizon() is None
    feed(sup, 0)
    assert sup.horizon() == MAX_PENDING
    assert sup.offer_odometry(MAX_PENDING + 1, ETA, NU, 0.0) == []
    assert sup.counters["refused_future"] == 1


def test_a_repeat_is_answered_at_most_once_per_sample_period():
    """Probe: 5 kHz of duplicate odometry got 7,525 cached wrenches re-sent (75x)."""
    sup, _ = make()
    feed(sup, 0, wall_s=0.0)
    times = [0.001 * k for k in range(1, 201)]      # 1 kHz for 200 ms
    answered = [t for t in times if sup.offer_odometry(0, ETA, NU, t)]
    # one answer per h = 50 ms of wall time, the first at once
    assert len(answered) == 4 and answered[0] == times[0]
    assert all(H <= b - a < H + 0.0011 for a, b in zip(answered, answered[1:]))
    assert sup.counters["repeats"] == 200
    assert not sup.odometry_wanted(0, answered[-1] + H * (1 - 1e-6))
    assert sup.counters["repeats"] == 201
    assert sup.odometry_wanted(0, answered[-1] + H * (1 + 1e-9))


def test_a_gap_drops_the_p_bar_history_and_freezes_the_estimates_over_it():
    path = make_path("paper_mission")
    sup, _ = make(ControllerConfig("DAC").build(H))

    def sample(n):
        ref_n, ref_n1 = path.sample(n * H), path.sample((n + 1) * H)
        answers = sup.offer_references({n: ref_n, n + 1: ref_n1}, n, 0.0)
        return answers + sup.offer_odometry(n, ref_n.eta_r + 0.05, NU, 0.0)

    for n in range(3):
        sample(n)
    assert sup.law.last.adapted
    U = sup.law.U.copy()
    sample(5)                                   # two missing, within input_timeout_samples
    assert sup.counters["gaps"] == 1 and not sup.law.last.adapted
    np.testing.assert_array_equal(sup.law.U, U)
    sample(6)
    assert sup.law.last.adapted and sup.counters["gaps"] == 1 and sup.failsafe is None


def test_more_missing_samples_than_input_timeout_samples_trip_the_failsafe():
    sup, events = make(input_timeout_samples=3)
    feed(sup, 0)
    assert feed(sup, 4)[0].kind == CONTROL      # 3 missing: at the limit
    answer, = feed(sup, 9)                      # 4 missing
    assert answer.kind == FAILSAFE and np.all(answer.tau == 0.0)
    assert "odometry stale" in sup.failsafe and events[-1][0] == "failsafe"
    assert sup.law.steps == [0, 4]


def test_a_window_older_than_reference_timeout_samples_trips_the_failsafe():
    sup, _ = make(reference_timeout_samples=4)
    sup.offer_references(window(0, 12), 0, 0.0)
    for n in range(5):                          # window 4 samples old at n = 4: at the limit
        assert sup.offer_odometry(n, ETA, NU, 0.0)[0].kind == CONTROL
    answer, = sup.offer_odometry(5, ETA, NU, 0.0)
    assert answer.kind == FAILSAFE and "reference stale" in sup.failsafe


def test_a_window_older_than_the_newest_is_stale_and_not_used():
    sup, _ = make()
    sup.offer_references({5: reference(5), 6: reference(6)}, 5, 0.0)
    assert sup.offer_references(window(3), 3, 0.0) == []
    assert sup.counters["stale_windows"] == 1
    assert sup.offer_odometry(3, ETA, NU, 0.0) == []        # t_3 never arrived
    assert [a.n for a in sup.offer_references(window(5), 5, 0.0)] == []
    assert [a.n for a in sup.offer_references(window(3, 3), 3, 0.0)] == []
    assert sup.counters["stale_windows"] == 2


@pytest.mark.parametrize("what", ["position", "velocity"])
def test_odometry_beyond_the_ranges_is_refused_at_the_limit_accepted(what):
    sup, events = make(max_abs_position_m=100.0, max_abs_velocity=10.0)
    eta, nu = ETA.copy(), NU.copy()
    sup.offer_references(window(0), 0, 0.0)
    if what == "position":
        eta[2] = -100.0 * (1 + 1e-12)
    else:
        nu[4] = 10.0 * (1 + 1e-12)
    assert sup.offer_odometry(0, eta, nu, 0.0) == []
    assert sup.counters["refused_range"] == 1 and events[-1][0] == "refused"
    assert sup.arm(0.0) == (False, "not armed: no recent odometry")    # nothing taken
    if what == "position":
        eta[2] = -100.0
    else:
        nu[4] = 10.0
    assert sup.offer_odometry(0, eta, nu, 0.0)[0].kind == CONTROL


def test_a_reference_window_beyond_the_ranges_is_refused_whole():
    sup, _ = make(max_abs_velocity=10.0)
    refs = window(0)
    refs[1].eta_r_dot[5] = -10.5
    assert sup.offer_references(refs, 0, 0.0) == []
    assert sup.counters["refused_range"] == 1
    assert sup.offer_odometry(0, ETA, NU, 0.0) == []        # the window was not taken
    refs[1].eta_r_dot[5] = -10.0
    assert [a.n for a in sup.offer_references(refs, 0, 0.0)] == [0]


def test_refusals_reported_by_the_caller_are_counted_per_rule():
    sup, events = make()
    sup.refuse("frame", "odometry", "map -> base_link")
    sup.refuse("no such rule", "odometry", "?")
    assert sup.counters["refused_frame"] == 1 and sup.counters["refused_structure"] == 1
    assert events == [("refused", "odometry refused (frame): map -> base_link"),
                      ("refused", "odometry refused (structure): ?")]


# --- failsafe and arming ---------------------------------------------------------------------

def test_the_failsafe_latches_until_armed_and_arming_drops_the_history():
    sup, events = make()
    feed(sup, 0)
    sup.trip("test")
    sup.trip("second")                          # latched: the first reason stays
    assert sup.failsafe == "test" and sup.counters["failsafe_trips"] == 1
    assert [e for e in events if e[0] == "failsafe"] == [("failsafe", "test")]
    assert feed(sup, 1)[0].kind == FAILSAFE     # fresh data alone does not resume
    assert sup.law.steps == [0]
    forgotten = sup.law.forgotten
    assert sup.arm(0.0) == (True, "armed")
    assert sup.law.forgotten == forgotten + 1 and sup.counters["arms"] == 1
    assert events[-1] == ("rearmed", "re-armed after failsafe (test)")
    assert feed(sup, 2)[0].kind == CONTROL
    assert sup.arm(0.0) == (True, "armed") and sup.counters["arms"] == 1   # not a re-arm


def test_disarm_stops_commanding_until_armed_and_is_no_fault():
    sup, events = make()
    feed(sup, 0)
    assert sup.disarm() == (True, "disarmed: zero wrench until ~/arm")
    assert sup.disarmed and sup.counters["failsafe_trips"] == 0
    assert ("disarmed", DISARMED) in events
    answer, = feed(sup, 1)
    assert answer.kind == FAILSAFE and np.all(answer.tau == 0.0) and sup.law.steps == [0]
    assert [(a.n, a.kind) for a in sup.tick(0.0)] == [(2, STOP)]
    level, notes, _ = sup.health(0.0)
    assert level == WARN and any("DISARMED" in n for n in notes)
    assert sup.arm(0.0) == (True, "armed") and not sup.disarmed
    assert feed(sup, 2)[0].kind == CONTROL
    sup.trip("fault")                           # a fault's reason is kept by a disarm
    assert sup.disarm()[0] and sup.failsafe == "fault" and not sup.disarmed
    assert sup.health(0.0)[0] == ERROR and sup.counters["disarms"] == 2


def test_arm_needs_fresh_odometry_fresh_reference_and_the_clock():
    sup, _ = make(odometry_timeout_s=2.0, reference_timeout_s=1.0)
    assert sup.arm(0.0) == (False, "not armed: no recent odometry")
    sup.offer_odometry(0, ETA, NU, 0.0)
    assert sup.arm(0.0) == (False, "not armed: no recent reference window")
    sup.offer_references(window(0), 0, 1.0)
    assert sup.arm(2.0)[0]                      # both exactly at their limits
    assert sup.arm(2.0 + 1e-9) == (False, "not armed: no recent odometry")
    sup.offer_odometry(1, ETA, NU, 2.5)
    assert sup.arm(2.0 + 1e-9) == (False, "not armed: no recent reference window")
    assert sup.counters["arm_refusals"] == 4 and sup.counters["arms"] == 0
    waiting = Supervisor(ScriptedLaw(), H, wait_for_clock=True)
    waiting.offer_references(window(0), 0, 0.0)
    waiting.offer_odometry(0, ETA, NU, 0.0)
    assert waiting.arm(0.0) == (False, "not armed: waiting for /clock")


def test_odometry_silence_beyond_odometry_timeout_s_trips_and_stop_wrenches_follow():
    sup, _ = make(odometry_timeout_s=2.0)
    assert sup.tick(100.0) == [] and sup.failsafe is None   # nothing started yet
    feed(sup, 0, wall_s=1.0)
    assert sup.tick(3.0) == [] and sup.failsafe is None     # at the limit
    stop, = sup.tick(3.0 + 1e-9)
    assert "odometry stale" in sup.failsafe and stop.kind == STOP and stop.n == 1
    assert np.all(stop.tau == 0.0)
    assert [(a.n, a.kind) for a in sup.tick(3.1)] == [(1, STOP)]
    # The stop wrench is no answer: odometry 1 is still taken (answered zero, latched).
    assert [(a.n, a.kind) for a in feed(sup, 1, wall_s=3.2)] == [(1, FAILSAFE)]
    assert sup.last_answered == 1


def test_the_end_of_a_run_is_stale_input():
    """No status message switches the silence rule off (the "plant finished" shortcut of
    /diagnostics is gone): silence after the last sample trips the failsafe."""
    sup, _ = make()
    feed(sup, 0)
    assert not hasattr(sup, "plant_finished")
    assert sup.tick(100.0)[-1].kind == STOP and "odometry stale" in sup.failsafe


def test_an_odometry_waiting_beyond_reference_timeout_s_trips_after_the_first_answer():
    sup, _ = make(reference_timeout_s=2.0, odometry_timeout_s=10.0)
    sup.offer_odometry(0, ETA, NU, 0.0)         # start-up: waiting for the first reference
    assert sup.tick(5.0) == [] and sup.failsafe is None
    sup.offer_references(window(0, 2), 0, 5.0)  # answers 0; odometry 1 waits for t_2
    sup.offer_odometry(1, ETA, NU, 5.5)
    sup.offer_odometry(2, ETA, NU, 7.0)         # the oldest has waited since 5.5
    assert sup.tick(7.5) == [] and sup.failsafe is None     # at the limit
    answers = sup.tick(7.5 + 1e-9)
    assert "reference missing: odometry 1" in sup.failsafe
    assert [(a.n, a.kind) for a in answers] == [(1, FAILSAFE), (2, FAILSAFE), (3, STOP)]


def test_with_a_clock_the_reference_wait_counts_mission_time_not_wall_seconds():
    """Lock-step on a loaded machine: the loop stands still while odometry waits for a slow
    reference node, wall seconds pass and no mission time; no failsafe. Mission time passing
    (the plant advanced without a wrench) with the reference still missing trips it."""
    events = []
    sup = Supervisor(ScriptedLaw(), H, SafetyLimits(reference_timeout_s=2.0,
                                                    odometry_timeout_s=1e3,
                                                    clock_timeout_s=1e3),
                     wait_for_clock=True, on_event=lambda *e: events.append(e))
    sup.clock(0, 0.0)
    sup.offer_references(window(0, 2), 0, 0.0, 0)            # answers 0 once odometry 0 comes
    assert [a.n for a in sup.offer_odometry(0, ETA, NU, 0.0, 0)] == [0]
    sup.clock(int(1 * H * 1e9), 0.1)
    sup.offer_odometry(1, ETA, NU, 0.1, int(1 * H * 1e9))     # waits for t_2
    assert sup.tick(600.0) == [] and sup.failsafe is None      # ten loaded minutes, t_1
    for n in range(2, round(1 + 2.0 / H + 1) + 1):           # 2 s + 1 sample of mission time
        sup.clock(int(round(n * H * 1e9)), 601.0)
    sup.tick(601.0)
    assert sup.failsafe is not None and "reference missing: odometry 1" in sup.failsafe
    assert "mission time" in sup.failsafe


def answered_on_clock(**limits):
    """A supervisor with wait_for_clock that answered sample 0 at wall 0 s, clock t_0."""
    sup = Supervisor(ScriptedLaw(), H, SafetyLimits(**limits), wait_for_clock=True)
    sup.clock(0, 0.0)
    sup.offer_references(window(0, 40), 0, 0.0, 0)
    assert [a.n for a in sup.offer_odometry(0, ETA, NU, 0.0, 0)] == [0]
    return sup


def t_ns(n):
    return int(round(n * H * 1e9))


def test_with_a_clock_the_odometry_silence_counts_mission_time_not_wall_seconds():
    """Lock-step on a loaded machine: a sample late by many wall seconds (the clock stands
    still with it) is no silence; mission time passing without odometry is."""
    sup = answered_on_clock(odometry_timeout_s=2.0, clock_timeout_s=1e3)
    assert sup.tick(600.0) == [] and sup.failsafe is None      # ten loaded minutes at t_0
    assert sup.arm(600.0)[0]                                    # and fresh enough to arm
    sup.clock(t_ns(1), 600.1)
    sup.offer_odometry(1, ETA, NU, 600.1, t_ns(1))                # the late sample comes
    for n in range(2, 42):                                      # 2 s of mission time later
        sup.clock(t_ns(n), 601.0)
    assert sup.tick(900.0) == [] and sup.failsafe is None       # at the limit
    sup.clock(t_ns(42), 901.0)
    assert sup.arm(901.0) == (False, "not armed: no recent odometry")
    assert sup.tick(901.0)[-1].kind == STOP
    assert "odometry stale: none for 2.05 s (mission time" in sup.failsafe


def test_with_a_clock_a_stopped_clock_trips_after_clock_timeout_s_wall():
    """A plant that dies in lock-step stops the clock with its odometry: no mission time
    passes, so clock_timeout_s (wall) ends the control; an advancing clock or new odometry
    restarts its count."""
    sup = answered_on_clock(odometry_timeout_s=2.0, clock_timeout_s=30.0)
    assert sup.tick(30.0) == [] and sup.failsafe is None       # at the limit
    sup.clock(t_ns(1), 25.0)                                      # the clock advanced at 25 s
    assert sup.tick(55.0) == [] and sup.failsafe is None
    sup.offer_odometry(1, ETA, NU, 50.0, t_ns(1))                 # new odometry at 50 s
    assert sup.tick(80.0) == [] and sup.failsafe is None
    assert sup.arm(80.0)[0]
    assert sup.arm(80.0 + 1e-6) == (False, "not armed: no recent odometry")
    stop, = sup.tick(80.0 + 1e-6)
    assert stop.kind == STOP and stop.n == 2 and np.all(stop.tau == 0.0)
    assert "/clock still for 30.00 s" in sup.failsafe and "clock_timeout_s" in sup.failsafe


def test_without_a_clock_the_odometry_silence_stays_on_wall_time():
    sup, _ = make(odometry_timeout_s=2.0, clock_timeout_s=1e3)
    feed(sup, 0, wall_s=0.0)
    assert sup.clock_stall_s(500.0) == 0.0
    sup.tick(2.0 + 1e-6)
    assert "odometry stale: none for 2.00 s (wall time" in sup.failsafe


# --- the law's faults --------------------------------------------------------------------------

@pytest.mark.parametrize("error", [GimbalLockError("theta at pi/2"), ValueError("shape"),
                                   FloatingPointError("overflow")])
def test_a_failing_law_trips_and_leaves_the_estimates_as_they_were(error):
    sup, _ = make()
    feed(sup, 0)
    U, forgotten = sup.law.U.copy(), sup.law.forgotten
    sup.law.dU, sup.law.error = np.ones((2, 6, 6)), error
    answer, = feed(sup, 1)
    assert answer.kind == FAILSAFE and np.all(answer.tau == 0.0)
    assert sup.failsafe == f"the law failed: {error} at n = 1"
    assert sup.counters["law_errors"] == 1 and sup.law.forgotten == forgotten + 1
    np.testing.assert_array_equal(sup.law.U, U)


@pytest.mark.parametrize("where", ["tau", "U"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_wrench_or_estimate_trips(where, bad):
    sup, _ = make()
    feed(sup, 0)
    U = sup.law.U.copy()
    if where == "tau":
        sup.law.tau_next = np.array([0.0, 0.0, bad, 0.0, 0.0, 0.0])
    else:
        sup.law.dU = np.zeros((2, 6, 6))
        sup.law.dU[1, 2, 3] = bad
    answer, = feed(sup, 1)
    assert answer.kind == FAILSAFE and "non-finite" in sup.failsafe
    np.testing.assert_array_equal(sup.law.U, U)


def block_step(block, frobenius):
    """dU moving one block by the given Frobenius norm (one entry: the norm is exact)."""
    dU = np.zeros((2, 6, 6))
    dU[block, 0, 0] = frobenius
    return dU


def test_an_estimate_block_beyond_max_estimate_deviation_trips_and_is_undone():
    sup, _ = make(max_estimate_deviation=10.0)
    feed(sup, 0)
    sup.law.dU = block_step(1, 10.0)                        # at the limit
    assert feed(sup, 1)[0].kind == CONTROL
    assert sup.estimate_deviation() == 10.0
    U = sup.law.U.copy()
    sup.law.dU = block_step(1, 1e-6)
    assert feed(sup, 2)[0].kind == FAILSAFE
    assert "estimates diverged" in sup.failsafe and sup.counters["law_errors"] == 1
    np.testing.assert_array_equal(sup.law.U, U)


def test_the_deviation_is_measured_from_the_initial_estimates():
    """U(0) != 0 (as DAAC's U_16(0) = M_lower): moving a block back to zero is a deviation
    of ||U_i(0)||, though ||U|| shrinks; staying at U(0) is none, though ||U|| is large."""
    U0 = np.zeros((2, 6, 6))
    U0[1] = 5.0 * np.eye(6)                     # ||U_2(0)||_F = 12.2
    sup, _ = make(ScriptedLaw(U0), max_estimate_deviation=10.0)
    feed(sup, 0)
    sup.law.dU = block_step(0, 9.0)
    assert feed(sup, 1)[0].kind == CONTROL
    sup.law.dU = -U0
    assert feed(sup, 2)[0].kind == FAILSAFE and "moved 12.2" in sup.failsafe

    sup, _ = make(ScriptedLaw(100.0 * U0), max_estimate_deviation=10.0)
    feed(sup, 0)
    sup.law.dU = block_step(1, 9.0)
    assert feed(sup, 1)[0].kind == CONTROL


# --- saturation ---------------------------------------------------------------------------------

def test_each_component_is_clamped_to_tau_max_and_the_clamped_wrench_is_applied():
    sup, _ = make(tau_max=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0))
    sup.law.tau_next = np.array([10.0, -10.0, 0.5, -4.0, 5.0, -7.0])
    answer, = feed(sup, 0)
    np.testing.assert_array_equal(answer.tau, [1.0, -2.0, 0.5, -4.0, 5.0, -6.0])
    assert answer.saturated and sup.last_saturated and sup.counters["saturated"] == 1
    np.testing.assert_array_equal(sup.law.applied[-1], answer.tau)
    sup.law.tau_next = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0])   # at the limits
    answer, = feed(sup, 1)
    np.testing.assert_array_equal(answer.tau, sup.law.tau_next)
    assert not answer.saturated and not sup.last_saturated
    assert sup.counters["saturated"] == 1 and len(sup.law.applied) == 1


def test_the_clamped_wrench_is_p_bars_tau_n_minus_1():
    """DAC through the supervisor equals a core DAC told the clamped wrench, and differs
    from one that is not told: the feedback changes the estimates."""
    path = make_path("paper_mission")
    sup, _ = make(ControllerConfig("DAC").build(H), tau_max=(5.0,) * 6)
    told, untold = (ControllerConfig("DAC").build(H) for _ in range(2))
    for n in range(6):
        ref_n, ref_n1 = path.sample(n * H), path.sample((n + 1) * H)
        eta = ref_n.eta_r + 0.1
        answer, = sup.offer_references({n: ref_n, n + 1: ref_n1}, n, 0.0) + \
            sup.offer_odometry(n, eta, NU, 0.0)
        assert answer.saturated
        tau = told.step(n * H, eta, NU, ref_n, ref_n1)
        told.set_applied_tau(np.clip(tau, -5.0, 5.0))
        untold.step(n * H, eta, NU, ref_n, ref_n1)
    np.testing.assert_array_equal(sup.law.U, told.U)
    assert not np.allclose(sup.law.U, untold.U, rtol=1e-6, atol=0.0)


# --- overruns, clock, hooks -----------------------------------------------------------------------

def test_a_step_longer_than_h_is_an_overrun():
    readings = iter([0.0, H, 1.0, 1.0 + H * (1 + 1e-9)])   # started, finished; twice
    events = []
    sup = Supervisor(ScriptedLaw(), H, timer=lambda: next(readings),
                     on_event=lambda kind, message: events.append(kind))
    feed(sup, 0)
    assert sup.counters["overruns"] == 0            # exactly h
    feed(sup, 1)
    assert sup.counters["overruns"] == 1 and events == ["overrun"]


def test_nothing_is_answered_before_the_clock_and_a_backward_jump_resets_the_loop():
    sup = Supervisor(ScriptedLaw(), H, wait_for_clock=True)
    assert feed(sup, 0) == []
    level, notes, _ = sup.health(0.0)
    assert level == WARN and "use_sim_time and no /clock yet: waiting for /clock" in notes
    assert [a.n for a in sup.clock(0, 0.0)] == [0]
    for n in range(1, 4):
        sup.clock(int(n * H * 1e9), 0.0)
        sup.law.dU = block_step(0, 1.0)
        feed(sup, n)
    assert sup.clock(int(4 * H * 1e9), 0.0) == [] and sup.failsafe is None   # forward
    assert sup.clock(int(4 * H * 1e9), 0.0) == [] and sup.failsafe is None   # the same
    resets = sup.law.resets
    for _ in range(CLOCK_CONFIRMATIONS):       # a restarted plant's t_0, re-published
        sup.clock(0, 0.0)
    assert "/clock jumped back" in sup.failsafe and sup.counters["clock_jumps"] == 1
    assert sup.law.resets == resets + 1 and sup.last_answered is None
    # The old time line is forgotten: its windows (t_3 .. t_12 were held) and its answers;
    # its samples are beyond the new clock.
    assert sup.offer_odometry(3, ETA, NU, 0.0) == []
    assert sup.counters["refused_future"] == 1
    assert sup.offer_odometry(0, ETA, NU, 0.0) == []        # not stale: it waits
    answers = sup.offer_references(window(0), 0, 0.0)
    assert [(a.n, a.kind) for a in answers] == [(0, FAILSAFE)]
    sup.clock(int(4 * H * 1e9), 0.0)
    assert sup.arm(0.0)[0] and feed(sup, 4)[0].kind == CONTROL


def on_the_clock(n_last=5):
    """A supervisor with wait_for_clock that answered samples 0..n_last, the clock at each."""
    events = []
    sup = Supervisor(ScriptedLaw(), H, SafetyLimits(clock_timeout_s=1e3), wait_for_clock=True,
                     on_event=lambda kind, message: events.append((kind, message)))
    for n in range(n_last + 1):
        sup.clock(t_ns(n), 0.0)
        assert feed(sup, n)[-1].kind == CONTROL
    return sup, events


@pytest.mark.parametrize("forged_n", [-5, 10_000, 5 + 21, 4])
def test_a_single_forged_clock_is_refused_and_changes_nothing(forged_n):
    """A jump back, or forward beyond max(MAX_CLOCK_STEP_S, 2 h) (1 s = 20 samples), is
    refused and counted; the real clock's next message is taken as if none had come: no
    horizon moved, no failsafe, no reset."""
    sup, events = on_the_clock()
    resets = sup.law.resets
    assert sup.clock(t_ns(forged_n), 1.0) == []
    assert sup.clock_ns == t_ns(5) and sup.counters["refused_clock"] == 1
    assert events[-1][0] == "refused" and "jump from 0.250 s" in events[-1][1]
    # the horizon is t_5 + 1 sample (+ EARLY_SAMPLES held, not refused)
    assert sup.offer_odometry(7 + EARLY_SAMPLES, ETA, NU, 1.0) == []
    assert sup.counters["refused_future"] == 1
    sup.clock(t_ns(6), 1.0)
    assert feed(sup, 6)[-1].kind == CONTROL
    assert sup.failsafe is None and sup.law.resets == resets
    assert sup.counters["clock_jumps"] == 0


def test_clock_steps_within_the_bound_are_taken():
    sup, _ = on_the_clock()
    sup.clock(t_ns(5 + 20), 1.0)                            # 1 s forward: the bound
    assert sup.clock_ns == t_ns(25) and sup.counters["refused_clock"] == 0
    sup.clock(t_ns(25), 2.0)                                # the same again (a re-publish)
    assert sup.clock_ns == t_ns(25) and sup.counters["refused_clock"] == 0


def test_a_jump_confirmed_by_the_messages_after_it_is_taken():
    """A real jump persists: CLOCK_CONFIRMATIONS successive messages on the new time line
    (each at or after the previous, within the bound). Forward: the clock moves; back (a
    restarted plant): reset and failsafe. A real message between breaks the chain."""
    sup, _ = on_the_clock()
    sup.clock(t_ns(100), 1.0)
    sup.clock(t_ns(6), 1.0)                                 # the real clock: chain broken
    sup.clock(t_ns(100), 1.0)
    sup.clock(t_ns(101), 1.0)
    assert sup.clock_ns == t_ns(6) and sup.counters["refused_clock"] == 3
    sup.clock(t_ns(102), 1.0)                               # the third in a row
    assert sup.clock_ns == t_ns(102) and sup.failsafe is None
    for k in range(CLOCK_CONFIRMATIONS):
        sup.clock(t_ns(k), 2.0)
        assert (sup.failsafe is None) == (k < CLOCK_CONFIRMATIONS - 1)
    assert "/clock jumped back" in sup.failsafe and sup.counters["clock_jumps"] == 1


def test_a_confirmed_jump_back_forgets_the_old_time_lines_references():
    """After a restarted plant's clock the references held for t_5 .. t_14 of the old run
    are not those of the new one: its odometry 5 waits for a window of its own."""
    sup, _ = on_the_clock(5)
    for _ in range(CLOCK_CONFIRMATIONS):
        sup.clock(0, 1.0)
    for n in range(1, 6):
        sup.clock(t_ns(n), 1.0)
    assert sup.offer_odometry(5, ETA, NU, 1.0) == []
    assert [a.n for a in sup.offer_references(window(5), 5, 1.0)] == [5]


def test_a_jump_back_before_anything_was_answered_trips_nothing():
    """A forged clock before the real one (say, far ahead): the real clock is then a jump
    back, confirmed by its next messages, and nothing was controlled: no failsafe, so no
    forged message locks the controller out at start."""
    sup = Supervisor(ScriptedLaw(), H, wait_for_clock=True)
    sup.clock(t_ns(10_000), 0.0)
    for n in range(CLOCK_CONFIRMATIONS):
        sup.clock(t_ns(n), 0.0)
    assert sup.clock_ns == t_ns(CLOCK_CONFIRMATIONS - 1) and sup.failsafe is None
    n = CLOCK_CONFIRMATIONS - 1
    assert feed(sup, n)[-1].kind == CONTROL


def test_a_refused_clock_does_not_feed_the_stopped_clock_watchdog():
    """Forged clocks that are refused are no advance: clock_timeout_s still trips."""
    sup = Supervisor(ScriptedLaw(), H, SafetyLimits(clock_timeout_s=30.0),
                     wait_for_clock=True)
    sup.clock(0, 0.0)
    feed(sup, 0)
    for wall_s in range(1, 40):
        sup.clock(t_ns(10_000 + 30 * wall_s), float(wall_s))   # far ahead, never chained
    sup.tick(40.0)
    assert sup.failsafe is not None and "/clock still" in sup.failsafe


def test_before_step_runs_at_each_law_step_and_may_swap_the_law():
    calls = []
    other = ScriptedLaw()
    sup = Supervisor(ScriptedLaw(), H, before_step=lambda: calls.append(1))
    feed(sup, 0)
    sup.trip("test")
    feed(sup, 1)                                    # a failsafe answer steps no law
    assert len(calls) == 1
    sup.arm(0.0)

    def swap():
        sup.law = other
    sup._before_step = swap
    feed(sup, 2)
    assert other.steps == [2]


# --- health --------------------------------------------------------------------------------------

def test_health_levels_and_notes():
    sup, _ = make(tau_max=(10.0,) * 6)
    level, notes, _ = sup.health(0.0)
    assert level == WARN and notes == ["no odometry yet (nothing but zero is published)"]
    feed(sup, 0)
    level, notes, items = sup.health(0.0)
    assert (level, notes) == (OK, [])
    assert ("armed", True) in items and ("samples", 1) in items and ("last_sample", 0) in items
    sup.law.tau_next = np.full(6, 11.0)
    feed(sup, 1)
    assert sup.health(0.0)[:2] == (WARN, ["saturated"])
    sup.law.tau_next = np.full(6, 1.0)
    sup.law.dU = block_step(0, ESTIMATE_WARN_NORM)
    feed(sup, 2)
    assert sup.health(0.0)[0] == OK                 # at the warning norm
    sup.law.dU = block_step(0, 1e-6)
    feed(sup, 3)
    assert sup.health(0.0)[:2] == (WARN, ["estimates moved 1e+03 from their initial values"])
    sup.refuse("stamp", "odometry", "off the grid")
    assert "1 inputs refused, the last within 10 s" in sup.health(0.0)[1]
    sup.trip("test")
    level, notes, items = sup.health(0.0)
    assert level == ERROR and notes[0] == "FAILSAFE: test"
    assert ("armed", False) in items and ("failsafe", "test") in items


def test_a_warn_on_refusals_or_overruns_clears_after_the_quiet_window():
    """Levels follow the last RECENT_WINDOW_S, the counters stay lifetime totals."""
    from rov_adaptive_control.health import RECENT_WINDOW_S

    sup, _ = make()
    feed(sup, 0)
    assert sup.health(0.0)[0] == OK
    sup.refuse("stamp", "odometry", "off the grid")
    sup.counters["overruns"] += 1               # as step() counts one
    level, notes, items = sup.health(1.0)
    assert level == WARN and len(notes) == 2
    assert sup.health(1.0 + RECENT_WINDOW_S)[0] == WARN         # at the window's end
    level, notes, items = sup.health(1.0 + RECENT_WINDOW_S + 1e-6)
    assert (level, notes) == (OK, []) and ("refused_stamp", 1) in items
    assert ("overruns", 1) in items
    sup.refuse("range", "odometry", "far")      # a new one warns again
    assert sup.health(20.0)[:2] == (WARN, ["2 inputs refused, the last within 10 s"])


def test_recent_counts_window():
    from rov_adaptive_control.health import RecentCounts

    recent = RecentCounts(5.0).recent
    assert not recent("x", 0, 0.0)
    assert recent("x", 3, 1.0) and recent("x", 3, 6.0) and not recent("x", 3, 6.5)
    assert not recent("x", 0, 7.0)              # a reset counter is no event
    assert recent("x", 1, 8.0)
    with pytest.raises(ValueError, match="window_s"):
        RecentCounts(float("nan"))


# --- the offline simulator runs the same rules ------------------------------------------------------

def test_simulate_saturates_as_the_supervisor_and_counts_it():
    scenario = Scenario(duration_s=5.0, initial_offset=(0.5, -0.3, 0.2, 0.05, -0.05, 0.1))
    free = simulate(scenario, ControllerConfig("DAC").build(H),
                    limits=SafetyLimits(tau_max=(1e9,) * 6))
    clamped = simulate(scenario, ControllerConfig("DAC").build(H),
                       limits=SafetyLimits(tau_max=(100.0,) * 6))
    assert free.metrics["saturated_samples"] == 0 and np.abs(free.tau).max() > 100.0
    assert np.abs(clamped.tau).max() == 100.0
    assert clamped.metrics["saturated_samples"] == int(np.sum(np.any(
        np.abs(clamped.tau) == 100.0, axis=1)))
    assert clamped.failsafe is None and clamped.metrics["bounded"]


def test_a_failsafe_ends_an_offline_run_as_its_divergence():
    scenario = Scenario(duration_s=5.0, initial_offset=(0.5, -0.3, 0.2, 0.05, -0.05, 0.1))
    result = simulate(scenario, ControllerConfig("DAC", gamma=100.0).build(H),
                      limits=SafetyLimits(max_estimate_deviation=1.0))
    assert "estimates diverged" in result.failsafe
    assert not result.metrics["bounded"]
    assert result.metrics["diverged_at_s"] == result.metrics["steps"] * H
    assert 0 < result.metrics["steps"] < scenario.steps


def test_rov_sim_run_takes_tau_max(tmp_path):
    import json

    from rov_adaptive_control.cli.sim import main

    args = ["run", "--duration", "2", "--initial-offset", "0.5", "0", "0", "0", "0", "0",
            "--quiet"]
    assert main(args + ["--tau-max", "100", "--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    clamped, default = (json.loads((tmp_path / d / "metrics.json").read_text())
                        for d in ("a", "b"))
    assert clamped["saturated_samples"] > default["saturated_samples"]
    assert main(args + ["--tau-max", "-1", "--out", str(tmp_path / "c")]) == 2


def test_failsafe_answers_carry_the_samples_tracking_errors_and_frozen_estimates():
    """A zero answer of a sample in failsafe still says where the vehicle is: its errors
    (eqs. (19)-(20) at the law's K_p) with both references held, NaN without them; no cost,
    no branch, the estimates' norms as they were frozen."""
    from rov_adaptive_control.control.internals import BRANCH_CODES, internals, labels
    from rov_adaptive_control.control.tracking import tracking_errors

    law = ControllerConfig(design="DAC").build(H)
    path = make_path("paper_mission")
    sup = Supervisor(law, H)
    refs = {n: path.sample(n * H) for n in range(4)}
    answer = sup.step(0, ETA, NU, refs[0], refs[1])
    assert answer.kind == CONTROL
    vector = internals(answer, H)
    assert len(vector) == len(labels(15)) and vector[0] == 0.0
    assert vector[3] == BRANCH_CODES[answer.step.tau2_branch]
    np.testing.assert_array_equal(vector[8:], answer.step.U_norms)
    sup.trip("test")
    answer = sup.step(1, ETA, NU, refs[1], refs[2])
    assert answer.kind == FAILSAFE and np.all(answer.tau == 0.0)
    expected = tracking_errors(ETA, NU, refs[1], refs[2], law.gains.K_p, H)
    np.testing.assert_array_equal(answer.step.eta_err, expected.eta_err)
    np.testing.assert_array_equal(answer.step.nu_err, expected.nu_err)
    np.testing.assert_array_equal(answer.step.U_norms, law.U_norms)
    v = dict(zip(labels(15), internals(answer, H)))
    assert v["failsafe"] == 1.0 and np.isnan(v["Q"]) and v["tau2_branch"] == 3.0
    assert v["t_s"] == H and np.all(answer.step.tau == 0.0)
    # a sample answered by the watchdog without its references: errors unknown (NaN)
    sup.offer_odometry(3, ETA, NU, 0.0)
    zero = [a for a in sup.tick(0.0) if a.kind == FAILSAFE]
    assert [a.n for a in zero] == [3] and np.all(np.isnan(zero[0].step.eta_err))


# --- re-joining (issue #14) ----------------------------------------------------------------

def test_control_starting_mid_run_rejoins_from_the_measured_pose():
    """A restarted controller (first sample n > 0) hands the law the path plus an offset
    that starts at the measured pose; a run from sample 0 gets the path as it is."""
    start, events = make()
    feed(start, 0, eta=ETA + 3.0)
    assert start.counters["rejoins"] == 0 and start.law.refs[0][0] is not None
    np.testing.assert_array_equal(start.law.refs[0][0].eta_r, reference(0).eta_r)

    sup, events = make()
    far = ETA + np.array([3.0, 0, 0, 0, 0, 0])
    feed(sup, 1200, eta=far)
    assert sup.counters["rejoins"] == 1 and sup.last_rejoin_n == 1200
    assert [k for k, _ in events] == ["rejoin"]
    ref_n, ref_n1 = sup.law.refs[-1]
    np.testing.assert_allclose(pose_error(far, ref_n.eta_r), 0.0, atol=1e-9)  # none at the join
    o0 = (far - reference(1200).eta_r)[0]                           # -9 m in x
    assert 0.0 < (ref_n1.eta_r - reference(1201).eta_r)[0] / o0 < 1.0   # then to the path
    # the offset decays to zero within the bounds (peak speed 1.5 |o| / T, here binding)
    o = np.abs(pose_error(far, reference(1200).eta_r))
    assert sup.rejoin.samples == round(1.5 * o.max() / 0.2 / H)
    n_end = 1200 + sup.rejoin.samples
    for n in range(1201, n_end + 1):
        feed(sup, n, eta=far)
    assert sup.rejoin is None and sup.failsafe is None
    np.testing.assert_array_equal(sup.law.refs[-1][0].eta_r, reference(n_end).eta_r)
    assert sup.counters["rejoins"] == 1


def test_a_rearm_after_a_failsafe_rejoins_and_an_arm_while_armed_does_not():
    sup, _ = make()
    for n in range(3):
        feed(sup, n)
    assert sup.arm(0.0)[0] and sup.counters["rejoins"] == 0        # no failsafe: no re-join
    feed(sup, 3)
    assert sup.counters["rejoins"] == 0
    sup.trip("test")
    feed(sup, 4, eta=ETA + 0.2)                                     # drifted while tripped
    assert sup.arm(0.0)[0]
    feed(sup, 5, eta=ETA + 0.2)
    assert sup.counters["rejoins"] == 1 and sup.last_rejoin_n == 5
    np.testing.assert_allclose(sup.law.refs[-1][0].eta_r[:3], (ETA + 0.2)[:3], atol=1e-12)
    level, notes, items = sup.health(0.0)
    assert any(note.startswith("re-joining the path") for note in notes)
    assert ("rejoins", 1) in items


# --- the applied wrench (p_bar's tau_n) -------------------------------------------------------

def test_the_applied_wrench_of_the_last_answer_is_p_bars_tau_n():
    sup, _ = clocked(10)
    assert sup.offer_applied(10, np.zeros(6))
    np.testing.assert_array_equal(sup.law.applied[-1], np.zeros(6))
    assert not sup.offer_applied(9, np.ones(6))                 # an older sample's: ignored
    assert len(sup.law.applied) == 1


def test_an_applied_wrench_before_a_late_answer_is_held_until_the_law_stepped_it():
    """A late controller: the plant applied zero over sample 11 (its wrench had not come)
    and said so before the controller answered 11. Ignored, p_bar took the commanded
    wrench as tau_11 and the adaptation stepped on a wrench never applied."""
    sup, _ = clocked(10)
    sup.clock(int(round(11 * H * 1e9)), 0.0)
    assert sup.offer_applied(11, np.zeros(6))
    assert not sup.offer_applied(13, np.zeros(6))               # beyond the horizon (12)
    assert sup.law.applied == []
    feed(sup, 11)
    np.testing.assert_array_equal(sup.law.applied[-1], np.zeros(6))
    feed(sup, 12)
    assert len(sup.law.applied) == 1                            # held once, taken once


def test_dac_adapts_on_the_held_applied_wrench_as_on_one_given_in_time():
    path = make_path("paper_mission")
    law_held, law_told, law_unaware = (ControllerConfig().build(H) for _ in range(3))
    held, _ = make(law_held)
    ref = [path.sample(k * H) for k in range(4)]
    eta = np.concatenate([ref[0].eta_r[:3] + 0.05, ref[0].eta_r[3:]])
    nu0, nu1 = np.full(6, 0.02), np.full(6, 0.03)
    held.offer_applied(0, np.zeros(6))                          # before the answer of 0
    held.control(0, eta, nu0, ref[0], ref[1])
    held.control(1, eta + 0.01, nu1, ref[1], ref[2])
    for law in (law_told, law_unaware):
        law.step(0.0, eta, nu0, ref[0], ref[1])
    law_told.set_applied_tau(np.zeros(6))
    for law in (law_told, law_unaware):
        law.step(H, eta + 0.01, nu1, ref[1], ref[2])
    np.testing.assert_array_equal(law_held.U, law_told.U)
    assert np.abs(law_held.U - law_unaware.U).max() > 0.0       # p_bar with tau_0 commanded


# --- odometry that comes before the applied wrench it follows (applied_wrench_wait_s) ---------

def test_odometry_before_the_applied_wrench_of_its_previous_sample_waits_for_it():
    """Lock-step: the plant sends applied n-1 and odometry n together, the executor may take
    odometry first. With the wait, sample n steps only after applied n-1 is p_bar's tau_(n-1),
    as offline; without it, it steps on the commanded wrench and applied n-1 is ignored."""
    for wait_s, expected_applied in ((5.0, [0.5, 0.25]), (0.0, [0.5])):
        sup, _ = make(applied_wrench_wait_s=wait_s)
        feed(sup, 0)
        assert sup.offer_applied(0, np.full(6, 0.5))            # the stream is live
        feed(sup, 1)
        answers = feed(sup, 2, wall_s=0.1)                      # before applied 1
        if wait_s:
            assert answers == [] and sup.law.steps[-1] == 1 and sup.counters["applied_waits"] == 1
            assert sup.offer_applied(1, np.full(6, 0.25))
            assert [a.n for a in sup.answer_waiting(0.2)] == [2]
        else:
            assert [a.n for a in answers] == [2]
            assert not sup.offer_applied(1, np.full(6, 0.25))   # too late: ignored
        assert [float(a[0]) for a in sup.law.applied] == expected_applied, wait_s
        assert sup.law.steps[-1] == 2 and sup.counters["applied_missing"] == 0


def test_the_wait_for_an_applied_wrench_is_bounded_and_then_stops_until_one_comes():
    sup, events = make(applied_wrench_wait_s=0.5)
    feed(sup, 0)
    sup.offer_applied(0, np.zeros(6))
    feed(sup, 1)
    assert feed(sup, 2, wall_s=10.0) == []
    assert sup.tick(10.4) == []                                 # still within 0.5 s
    assert [a.n for a in sup.tick(10.6)] == [2]                 # then with the commanded one
    assert sup.counters["applied_missing"] == 1
    assert any(kind == "applied_missing" for kind, _ in events)
    assert [a.n for a in feed(sup, 3, wall_s=10.7)] == [3]      # no applied stream: no wait
    assert sup.offer_applied(3, np.zeros(6))                    # it is back
    assert [a.n for a in feed(sup, 4, wall_s=10.8)] == [4]      # (applied 3 is in)
    assert feed(sup, 5, wall_s=10.9) == []                      # waits again for applied 4


def test_no_wait_at_the_first_sample_after_a_gap_or_while_tripped():
    sup, _ = make(applied_wrench_wait_s=5.0)
    feed(sup, 0)
    sup.offer_applied(0, np.zeros(6))
    assert [a.n for a in feed(sup, 2)] == [2]                   # a gap: 1 was never stepped
    sup.trip("test")
    assert [a.kind for a in feed(sup, 3)] == ["failsafe"]


# --- the applied wrench's input rule (Supervisor.take_applied, the controller node's verdict) ---
def test_take_applied_ignores_a_wrench_beyond_what_the_thrusters_give():
    """Mutation caught: the bound check dropped (a forged 1e6 N 'applied' wrench in p_bar)."""
    sup, _ = clocked(10)
    bound = np.full(6, 100.0)
    assert sup.take_applied(10, np.full(6, 100.0 * (1 + 1e-10)), bound) == "taken"
    assert sup.take_applied(10, np.r_[0.0, 0.0, -100.001, 0.0, 0.0, 0.0], bound) == "ignored"
    assert len(sup.law.applied) == 1
    assert sup.take_applied(10, np.full(6, 1e6), None) == "taken"     # no bound known


def test_take_applied_takes_the_last_answer_holds_a_later_one_and_ignores_older():
    sup, _ = clocked(10)
    assert sup.take_applied(9, np.ones(6)) == "ignored"             # answered before
    assert sup.take_applied(10, np.zeros(6)) == "taken"
    np.testing.assert_array_equal(sup.law.applied[-1], np.zeros(6))
    sup.clock(int(round(11 * H * 1e9)), 0.0)
    assert sup.take_applied(11, np.full(6, 2.0)) == "ahead"         # held for p_bar
    assert sup.take_applied(13, np.zeros(6)) == "ignored"           # beyond the horizon
    feed(sup, 11)
    np.testing.assert_array_equal(sup.law.applied[-1], np.full(6, 2.0))


def test_take_applied_without_use_applied_wrench_leaves_p_bar_alone():
    """Without use_applied_wrench the applied wrench is only the failure detector's input:
    the last answer's is taken (for the caller), nothing is held or given to p_bar.
    Mutation caught: for_p_bar ignored."""
    sup, _ = clocked(10)
    assert sup.take_applied(10, np.zeros(6), for_p_bar=False) == "taken"
    sup.clock(int(round(11 * H * 1e9)), 0.0)
    assert sup.take_applied(11, np.zeros(6), for_p_bar=False) == "ignored"
    assert sup.law.applied == []
