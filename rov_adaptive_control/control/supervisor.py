"""The safety supervisor: the rules between the controller's inputs, its law and its wrench.

It owns the law and everything that decides whether, when and with what the law is stepped,
in plain Python types: sample indices n (t_n = n h), wall-clock seconds of a steady clock
passed in by the caller (the supervisor reads no clock: tests drive time), numpy arrays in
the core's frames (eta NED, nu and tau body FRD). The ROS node `adaptive_controller`
converts its messages and calls it; the offline simulator (sim/closed_loop.py) steps the law
through `Supervisor.step`, so that an offline run saturates exactly as the node does.

Sample rule: odometry n is answered once the supervisor holds it AND the references at t_n
and t_(n+1) (from any window offered); waiting samples are answered in order of n. A repeat
of the last answered sample gets the same answer again (the law steps once per sample), at
most once per REPEAT_PERIOD_SAMPLES h of wall time (a flood of duplicates is not amplified);
older samples are stale (dropped, counted), so no adaptation step runs with dt <= 0. When
the previous stepped sample is not n - 1 the law's p_bar history is dropped
(law.forget_history: no update across the gap, the estimates are frozen over it).

Time rule (stamps against time, not only the grid): the caller's clock `now_ns` (simulated
time from /clock, or the node's system time) bounds what is taken. Odometry n and a
reference window starting at n0 are refused ("future", counted) beyond the horizon: the
sample of the latest clock plus one (in real time the plant publishes odometry n just before
/clock t_n); without any clock, beyond MAX_PENDING samples after the last answer. Odometry
up to EARLY_SAMPLES beyond a horizon of the supervisor's own /clock is not refused but held
aside (counted `early`) until the clock reaches it, then taken as if it came then: /clock
and odometry are two topics, and nothing orders them at the reader (a loaded controller
takes odometry n+1 from its queue before /clock t_n, which the plant sent first); refusing
it lost the sample, and four in a row tripped the failsafe. At most EARLY_SAMPLES are held
(one per index, the first one offered), so a forged stamp reaches no further than that and
evicts nothing. The pending queue holds samples by index: only n in (last answer, horizon],
at most MAX_PENDING of them (the oldest dropped), and a sample whose reference can no longer
come (the newest window starts after it) is dropped as stale; a forged future stamp is
refused at the door and cannot evict real samples, nor make them stale, nor carry a stop
wrench stamped in the future, so arming works again as soon as real data flows.
Motion rule: odometry whose position moved faster than max_speed_m_s from the previous
sample's (|delta p| > max_speed_m_s k h over k samples, k up to input_timeout_samples + 1)
is refused ("jump"): the next sample of a real vehicle is near its last (the stamp of a
forged n + 1 cannot be told from the real one's).

Failsafe (latched): it trips when the odometry skips more than input_timeout_samples
samples, when the newest reference window is older than reference_timeout_samples samples
at t_n, when no new odometry came for odometry_timeout_s or an odometry waited
reference_timeout_s for its reference (wall seconds; with wait_for_clock mission seconds of
the clock, so that a loaded machine slows a lock-step run and never zeroes it; from the
first answer on), with wait_for_clock when neither new odometry nor an advance of the clock
came for clock_timeout_s wall seconds (a stopped plant stops the clock too), when the law
fails or gives a non-finite wrench or estimates, when an estimate block moved more than
max_estimate_deviation from its initial value, or when the clock jumps back (which also
restarts the law from its initial estimates and forgets every sample).

Clock rule: a step of the clock back, or forward by more than MAX_CLOCK_STEP_S, cannot be
a simulator's next message; it is refused and counted (refused_clock) until
CLOCK_CONFIRMATIONS successive messages agree on the new time line, so a single forged
/clock neither moves the horizon nor trips the failsafe, and since the silence rules count
wall time of the clock's advances (clock_timeout_s) none can switch a watchdog off. (Who
may write the clock at all is the node's rule: one writer, single_writer.py.)

While tripped every
answer is a zero wrench, and `tick` adds a zero "stop" wrench stamped with the next sample
for plants that hold the latest wrench. Only `arm` resumes control, and only while the
odometry and the reference are fresh; arming drops the p_bar history. `disarm` stops
commanding on request the same way (latched, zero answers and STOP wrenches), not counted as
a fault; `arm` resumes from it too.

Saturation: each component of the law's wrench is clamped to +-tau_max; the clamped wrench
is what p_bar takes as tau_(n-1) at the next step (law.set_applied_tau). Inputs beyond
+-max_abs_position_m / max_abs_velocity are refused (counted per rule, as the caller's own
refusals reported through `refuse`). A step (law and rules) longer than h, timed by the
caller's `timer`, is an overrun. Why these rules: docs/equations.md, section 7
(safety-relevant choices beyond the bare law).

Re-joining: control that starts mid-run, at the first sample a supervisor steps when that
sample is not 0 (a restarted controller) and at the first after an `arm` that ended a
failsafe, does not hand the law the path but the path plus an offset that starts at the
measured pose and goes to zero within rejoin_speed / rejoin_acceleration
(control/rejoin.py): the deadbeat gains never see the whole error at once. A run that
starts at sample 0 (every offline run) takes the paper's law as it is.

No status message from another node switches a rule off: the end of a run is seen as stale
input (the failsafe's zero wrench, which is what a vehicle whose plant stopped should get).

Where further rules go: those on the inputs (which stamps to trust, how many samples to
hold, how often to answer a repeat) in offer_odometry / offer_references / clock, those on
the law's output in step, those on wall time in tick and arm.
"""
import math
from typing import Callable, NamedTuple, Optional

import numpy as np

from rov_adaptive_control.compilation import kernel
from rov_adaptive_control.health import RECENT_WINDOW_S, RecentCounts
from rov_adaptive_control.control.adaptation import StepDiagnostics
from rov_adaptive_control.control.rejoin import Rejoin
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.control.tracking import tracking_errors
from rov_adaptive_control.model.kinematics import GimbalLockError

# Health levels, numbered as diagnostic_msgs/DiagnosticStatus numbers them.
OK, WARN, ERROR = 0, 1, 2
# Kinds of answer. CONTROL: the law stepped; REPEAT: the cached answer of a repeated sample;
# FAILSAFE: zero, as the answer of sample n; STOP: zero stamped with the next sample while
# nothing waits, not an answer (that sample is still taken when it comes).
CONTROL, REPEAT, FAILSAFE, STOP = "control", "repeat", "failsafe", "stop"
# Why an input was refused; the counters are refused_<kind>.
REFUSAL_KINDS = ("stamp", "future", "jump", "non_finite", "quaternion", "frame", "range",
                 "structure", "clock")
TAU2_BRANCHES = ("root", "real_part", "vertex", "none")
# Odometry samples kept (by index) while they wait for their reference; also the look-ahead
# past the last answer when no clock bounds the stamps.
MAX_PENDING = 100
# Odometry up to this many samples beyond the horizon of the latest /clock is held until the
# clock reaches it (a reader takes /clock and odometry in no set order), not refused.
EARLY_SAMPLES = 1
# A step of the clock forward by more than max(MAX_CLOCK_STEP_S, MAX_CLOCK_STEP_SAMPLES h),
# or any step back, is a jump: refused until CLOCK_CONFIRMATIONS successive clock messages
# agree on the new time line (each at or after the previous, within the same bound), so that
# no single forged /clock moves the horizon or trips the failsafe. A simulator publishes its
# clock every sample (lock-step: every h, the same t_n again every republish period).
MAX_CLOCK_STEP_S = 1.0
MAX_CLOCK_STEP_SAMPLES = 2
CLOCK_CONFIRMATIONS = 3
# A repeat of the last answered sample is answered at most once per this many periods h of
# wall time (the lock-step plant re-publishes a sample every republish_period_s, 1 s).
REPEAT_PERIOD_SAMPLES = 1
# WARN when an estimate block moved this far (Frobenius) from its initial value: a sign of
# drift (the paper's gains with noise: DAAC's blocks grow past 1e3 before it diverges).
ESTIMATE_WARN_NORM = 1e3
# Relative margin of the one-product bound on the estimate deviation
# (_estimates_surely_within).
_BOUND_MARGIN = 1.0 - 1e-9
LAW_FAILURES = (GimbalLockError, ValueError, FloatingPointError)
# The failsafe's reason while stopped on request (disarm): latched like a trip, not a fault.
DISARMED = "disarmed on request (~/disarm)"


def surely_within(tau, tau_max, U, U_norm2_max: float) -> int:
    """0 when every |tau_i| <= tau_max_i and ||U||_F^2 <= U_norm2_max (both finite), 1 when
    a component of tau is beyond (or NaN), 2 when only U is beyond (or not finite): the one
    check of every sample's output, compiled with the law's kernels when numba is enabled.

    tau, tau_max : (6,) N and N m; U : the estimates (n_blocks, 6, 6) or an empty array."""
    if not np.all(np.abs(tau) <= tau_max):
        return 1
    if not np.sum(U * U) <= U_norm2_max:
        return 2
    return 0


surely_within = kernel(surely_within)
NO_ESTIMATES = np.zeros((0, 6, 6))
NO_TAU = np.zeros(6)


class Answer(NamedTuple):
    """What goes out for sample n: tau (6,) N and N m, FRD, as applied (clamped); kind
    (CONTROL, REPEAT, FAILSAFE, STOP); saturated: tau is the clamped law's wrench; step: the
    law's StepDiagnostics of that step (CONTROL), or of the failsafe's zero answer of a
    sample (FAILSAFE: tau zero, the sample's tracking errors when its references are held,
    else NaN, Q and delta_Q_pred NaN, branch "none", the frozen estimates' norms); None for
    REPEAT and STOP."""
    n: int
    tau: np.ndarray
    kind: str
    saturated: bool = False
    step: object = None


def _no_event(kind: str, message: str) -> None:
    pass


class Supervisor:
    """The safety rules around one law (see the module docstring).

    law : an AdaptiveLaw (or a baseline: n_blocks = 0, no estimates, no p_bar history).
    h_s : sampling period h, s. limits : SafetyLimits (validated).
    wait_for_clock : answer nothing before the first `clock` (simulated time); the reference
        wait (reference_timeout_s) and the odometry silence (odometry_timeout_s) are then
        counted in mission time, the time of the clock: in lock-step the loop stands still
        while a sample is late, so a reference node or a plant slowed by a loaded machine
        delays the run and never trips it (a missing reference: the plant advances without
        a wrench after its own timeout, mission time passes, the rule trips). A plant that
        stops stops the clock as well: clock_timeout_s (wall) sees that.
    timer : optional callable() -> s of a monotonic clock, for the overrun check; None = no
        check (offline, where the step's wall time means nothing).
    on_event : optional callable(kind, message) told of "failsafe" (a trip, message = the
        reason), "rearmed", "refused", "overrun", "clock_jump" (before its trip) and
        "disarmed".
    before_step : optional callable() run at the start of every law step (the node applies
        parameter sets there: it may replace `law` or `limits`).
    """

    def __init__(self, law, h_s: float, limits: SafetyLimits = SafetyLimits(), *,
                 wait_for_clock: bool = False, timer: Optional[Callable[[], float]] = None,
                 on_event: Optional[Callable[[str, str], None]] = None,
                 before_step: Optional[Callable[[], None]] = None):
        if not (math.isfinite(h_s) and h_s > 0.0):
            raise ValueError(f"Supervisor h_s must be finite and > 0 s, got {h_s!r}")
        self.h_s = float(h_s)
        surely_within(NO_TAU, NO_TAU, NO_ESTIMATES, 0.0)   # loaded (compiled) now, not mid-run
        self.limits = limits
        self.law = law
        self.wait_for_clock = bool(wait_for_clock)
        self._timer = timer
        self._event = on_event or _no_event
        self._before_step = before_step
        self.counters = dict(samples=0, repeats=0, stale=0, law_errors=0, gaps=0,
                             saturated=0, overruns=0, failsafe_trips=0, failsafe_answers=0,
                             arms=0, arm_refusals=0, disarms=0, clock_jumps=0,
                             stale_windows=0, rejoins=0, early=0, applied_waits=0,
                             applied_missing=0,
                             **{f"refused_{k}": 0 for k in REFUSAL_KINDS})
        self.branch_counts = dict.fromkeys(TAU2_BRANCHES, 0)
        self.failsafe = None            # the reason (str) while latched; None = armed
        self.clock_ns = None            # newest clock (simulated time), ns
        self._refs = {}                 # n -> reference sample (eta_r, eta_r_dot)
        self._window_n = None           # first sample of the newest window
        self._window_wall_s = None
        self._window_clock_ns = None    # ... on the clock (wait_for_clock)
        self._odom = {}                 # n -> (eta_m, nu_m) waiting for references
        self._early = {}                # n -> (eta_m, nu_m, wall_s) waiting for the clock
        self._applied_ahead = {}        # n -> the plant's applied tau of a sample not answered
        self._applied_n = None          # the last sample whose applied wrench was taken
        self._awaiting = None           # (n, wall_s since) odometry n waits for applied n-1
        self._odom_wall_s = None        # when the oldest waiting odometry started to wait
        self._odom_clock_ns = None      # ... on the clock (wait_for_clock)
        self._last_answer = None        # (n, tau) of the last answer (repeats get it again)
        self._last_stepped = None       # n of the last sample the law stepped
        self._last_input_wall_s = None  # the last new odometry sample, wall s
        self._last_input_clock_ns = None  # ... on the clock (wait_for_clock)
        self._clock_wall_s = None       # when the clock last advanced, wall s
        self._clock_step_ns = int(max(MAX_CLOCK_STEP_S, MAX_CLOCK_STEP_SAMPLES * self.h_s)
                                  * 1e9)
        self._clock_candidate = None    # (ns, count) of a jump's new time line, unconfirmed
        self._last_position = None      # (n, position (3,) m) of the newest odometry taken
        self._repeat_wall_s = -math.inf  # when a repeat was last answered, wall s
        self._repeat_period_s = REPEAT_PERIOD_SAMPLES * self.h_s
        self._join_next = True          # the next law step may start a re-join
        self.rejoin = None              # the Rejoin in progress, if any
        self.last_rejoin_n = None       # the sample the latest re-join started at
        self.last_saturated = False
        self.recent = RecentCounts()    # health levels from the last RECENT_WINDOW_S

    # --- what it owns -----------------------------------------------------------------------
    @property
    def law(self):
        return self._law

    @law.setter
    def law(self, law) -> None:
        """Take another law (e.g. a change of design) from the next step on."""
        self._law = law
        self._has_estimates = getattr(law, "n_blocks", 0) > 0
        self._forget_history = getattr(law, "forget_history", None) or (lambda: None)
        self._set_applied_tau = getattr(law, "set_applied_tau", None) or (lambda tau: None)
        self._U0_gains = None           # _estimates_surely_within's bound, on first use

    @property
    def limits(self) -> SafetyLimits:
        return self._limits

    @limits.setter
    def limits(self, limits: SafetyLimits) -> None:
        """New limits, in effect at once (tau_max from the next step on); ValueError if
        invalid, and nothing changes."""
        limits.validate()
        self._limits = limits
        self.tau_max = np.array(limits.tau_max)
        self._U0_gains = None           # _estimates_surely_within's bound, on first use

    @property
    def last_answered(self) -> Optional[int]:
        """n of the last answer (CONTROL, REPEAT or FAILSAFE), None before the first."""
        return None if self._last_answer is None else self._last_answer[0]

    @property
    def waiting_for_clock(self) -> bool:
        return self.wait_for_clock and self.clock_ns is None

    # --- inputs -----------------------------------------------------------------------------
    def refuse(self, kind: str, what: str, detail: str) -> None:
        """Count an input refused by rule `kind` (REFUSAL_KINDS) and tell on_event; nothing
        else changes. The caller reports its own refusals (e.g. a message's frame) here."""
        if kind not in REFUSAL_KINDS:
            kind = "structure"
        self.counters[f"refused_{kind}"] += 1
        self._event("refused", f"{what} refused ({kind}): {detail}")

    def _out_of_range(self, position, rates, what: str) -> str:
        """'' when position (m) and rates (m/s, rad/s) are within the limits, else why not."""
        p_max, v_max = self._limits.max_abs_position_m, self._limits.max_abs_velocity
        if np.abs(position).max() > p_max or np.abs(rates).max() > v_max:
            return f"{what} beyond +-{p_max:g} m or +-{v_max:g} m/s, rad/s"
        return ""

    def horizon(self, now_ns: Optional[int] = None) -> Optional[int]:
        """The highest sample index taken now: that of the clock now_ns (else the latest
        /clock) plus one; without any clock, MAX_PENDING after the last answer (None before
        the first: only the queue's bound applies)."""
        ns = self.clock_ns if now_ns is None else now_ns
        if ns is not None:
            return int(math.floor(ns * 1e-9 / self.h_s + 1e-6)) + 1
        last = self._last_answer
        return None if last is None else last[0] + MAX_PENDING

    def _refuse_future(self, what: str, n: int, horizon: int) -> None:
        self.refuse("future", what, f"stamped sample {n}, beyond sample {horizon} (the "
                                    "latest clock plus one sample)")

    def _jumped(self, n: int, position) -> str:
        """'' when position (m, NED) of sample n is within max_speed_m_s of the latest
        sample's taken (within input_timeout_samples + 1 samples), else why not."""
        previous = self._last_position
        if previous is None:
            return ""
        k = n - previous[0]
        if k <= 0 or k > self._limits.input_timeout_samples + 1:
            return ""
        step = float(np.sqrt(np.sum((position - previous[1]) ** 2)))
        bound = self._limits.max_speed_m_s * k * self.h_s
        if step > bound:
            return (f"position moved {step:.3g} m in {k} sample(s) since sample "
                    f"{previous[0]} (> max_speed_m_s = {self._limits.max_speed_m_s:g} m/s)")
        return ""

    def offer_odometry(self, n: int, eta_m, nu_m, wall_s: float,
                       now_ns: Optional[int] = None) -> list:
        """Measured state of sample n (eta_m (6,) NED m, rad; nu_m (6,) FRD m/s, rad/s),
        received at wall_s when the caller's clock read now_ns (None: the latest `clock`);
        the answers it completes (a REPEAT of the last answer, or the samples it makes
        answerable, in order)."""
        last = self._last_answer
        if last is not None and n <= last[0]:
            if n == last[0]:
                return self._repeat(last, wall_s)
            self.counters["stale"] += 1
            return []
        if n in self._odom:
            self.counters["repeats"] += 1
            return []
        horizon = self.horizon(now_ns)
        if horizon is not None and n > horizon:
            if self._early_allowed(n, horizon, now_ns):
                self._hold_early(n, eta_m, nu_m, wall_s)
            else:
                self._refuse_future("odometry", n, horizon)
            return []
        bad = self._out_of_range(eta_m[:3], nu_m, "odometry") or self._jumped(n, eta_m[:3])
        if bad:
            self.refuse("jump" if "moved" in bad else "range", "odometry", bad)
            return []
        odom = self._odom
        self._last_input_wall_s = wall_s
        self._last_input_clock_ns = self.clock_ns
        if not odom:
            self._odom_wall_s = wall_s
            self._odom_clock_ns = self.clock_ns
        odom[n] = (eta_m, nu_m)
        while len(odom) > MAX_PENDING:  # the oldest of the time line goes
            del odom[min(odom)]
            self.counters["stale"] += 1
        if self._last_position is None or n > self._last_position[0]:
            self._last_position = (n, eta_m[:3])
        return self._answer_waiting(wall_s)

    def odometry_wanted(self, n: int, wall_s: float, now_ns: Optional[int] = None) -> bool:
        """False when odometry n would be dropped whatever its content (stale, a repeat
        inside its period, a repeat of a waiting sample, beyond the horizon), counted as
        offer_odometry counts it: a caller can skip converting it (a flood stays cheap)."""
        last = self._last_answer
        if last is not None and n <= last[0]:
            if n == last[0] and wall_s - self._repeat_wall_s >= self._repeat_period_s:
                return True
            self.counters["stale" if n < last[0] else "repeats"] += 1
            return False
        if n in self._odom:
            self.counters["repeats"] += 1
            return False
        horizon = self.horizon(now_ns)
        if horizon is not None and n > horizon:
            if not self._early_allowed(n, horizon, now_ns):
                self._refuse_future("odometry", n, horizon)
                return False
            if n in self._early:
                self.counters["repeats"] += 1
                return False
        return True

    def _early_allowed(self, n: int, horizon: int, now_ns: Optional[int]) -> bool:
        """Whether odometry n beyond the horizon is held for the clock: the horizon is the
        supervisor's latest /clock's (not a caller's clock) and n within EARLY_SAMPLES of it."""
        return now_ns is None and self.clock_ns is not None and n <= horizon + EARLY_SAMPLES

    def _hold_early(self, n: int, eta_m, nu_m, wall_s: float) -> None:
        """Keep odometry n until the clock reaches it (the first one offered for n)."""
        if n in self._early:
            self.counters["repeats"] += 1
            return
        self.counters["early"] += 1
        self._early[n] = (eta_m, nu_m, wall_s)

    def _take_early(self) -> list:
        """Offer the held odometry that the latest clock now reaches, in order of n, as if it
        came now (every input rule applies then); the answers it completes."""
        horizon = self.horizon()
        answers = []
        for n in sorted(k for k in self._early if k <= horizon):
            eta_m, nu_m, wall_s = self._early.pop(n)
            answers += self.offer_odometry(n, eta_m, nu_m, wall_s)
        return answers

    def _repeat(self, last, wall_s: float) -> list:
        """The cached answer of the last sample again, at most once per repeat period."""
        self.counters["repeats"] += 1
        if wall_s - self._repeat_wall_s < self._repeat_period_s:
            return []
        self._repeat_wall_s = wall_s
        return [Answer(last[0], last[1], REPEAT)]

    def window_wanted(self, n0: int, now_ns: Optional[int] = None) -> bool:
        """False (refused, counted) for a window starting beyond the horizon: a caller can
        check before converting it."""
        horizon = self.horizon(now_ns)
        if horizon is not None and n0 > horizon:
            self._refuse_future("reference window", n0, horizon)
            return False
        return True

    def offer_references(self, samples: dict, n0: int, wall_s: float,
                         now_ns: Optional[int] = None) -> list:
        """A reference window: samples {n: sample with eta_r, eta_r_dot (6,)} whose first
        sample is n0, received at wall_s (clock now_ns, None: the latest `clock`); the
        answers it makes possible. A window older than the newest one is stale (counted, not
        used); one starting beyond the horizon is refused."""
        if not self.window_wanted(n0, now_ns):
            return []
        for n, sample in samples.items():
            if self._refs.get(n) is not sample:     # not checked with an earlier window
                bad = self._out_of_range(sample.eta_r[:3], sample.eta_r_dot, "reference")
                if bad:
                    self.refuse("range", "reference window", bad)
                    return []
        if self._window_n is not None and n0 < self._window_n:
            self.counters["stale_windows"] += 1
            return []
        self._window_n = n0
        self._window_wall_s = wall_s
        self._window_clock_ns = self.clock_ns
        self._refs.update(samples)
        return self._answer_waiting(wall_s)

    def clock(self, ns: int, wall_s: float) -> list:
        """The newest clock (simulated time, ns). The first one lets waiting samples be
        answered (returned). A step forward within the bound (MAX_CLOCK_STEP_S) is taken; a
        jump (back, or forward beyond the bound) is refused and counted (refused_clock)
        until CLOCK_CONFIRMATIONS successive messages agree on the new time line, so that a
        single forged /clock changes nothing. A confirmed jump forward is taken (the
        odometry's gap rule then applies); a confirmed jump back (a restarted plant, a looped
        bag) restarts the law from its initial estimates, forgets every sample and, once
        anything was answered, trips the failsafe."""
        old = self.clock_ns
        if old is not None and not 0 <= ns - old <= self._clock_step_ns:
            candidate = self._clock_candidate
            count = candidate[1] + 1 if candidate is not None and \
                0 <= ns - candidate[0] <= self._clock_step_ns else 1
            self._clock_candidate = (ns, count)
            if count < CLOCK_CONFIRMATIONS:
                self.refuse("clock", "/clock", f"jump from {old * 1e-9:.3f} s to "
                                               f"{ns * 1e-9:.3f} s ({count} of "
                                               f"{CLOCK_CONFIRMATIONS} messages to take it)")
                return []
            if ns < old:
                self._jump_back(old, ns)
        self._clock_candidate = None
        first = old is None
        if first or ns != old:
            self._clock_wall_s = wall_s
        self.clock_ns = ns
        answers = self._answer_waiting(wall_s) if first else []
        if self._early:
            answers += self._take_early()
        return answers

    def _jump_back(self, old: int, ns: int) -> None:
        """A confirmed backward jump of the clock: the law from its initial estimates, every
        sample forgotten, the failsafe tripped if anything was answered."""
        answered = self._last_answer is not None
        self.counters["clock_jumps"] += 1
        self._law.reset()
        self._refs.clear()
        self._odom.clear()
        self._early.clear()
        self._applied_ahead.clear()
        self._applied_n = self._awaiting = None
        self._window_n = None
        self._last_answer = None
        self._last_stepped = None
        self._last_position = None
        self.rejoin = None
        self._last_input_clock_ns = ns      # the silence counts on the new time line
        self._event("clock_jump", f"clock jumped back from {old * 1e-9:.3f} s to "
                                  f"{ns * 1e-9:.3f} s")
        if answered:
            self.trip(f"/clock jumped back from {old * 1e-9:.3f} s to {ns * 1e-9:.3f} s: "
                      "estimates reset")

    def offer_applied(self, n: int, tau) -> bool:
        """The wrench the plant applied over sample n (tau (6,) N and N m, FRD): p_bar's
        tau_n at the law's next step. Taken for the last answered sample; for a later one up
        to the horizon (the plant applied its stale-policy wrench before this controller's
        late answer came) held until the law has stepped n, then taken (at most MAX_PENDING
        held). False when neither: the caller counts it as ignored."""
        last = self.last_answered
        if last is not None and n == last:
            self._set_applied_tau(tau)
            self._applied_n = n
            return True
        horizon = self.horizon()
        if (last is None or n > last) and (horizon is None or n <= horizon) and \
                (n in self._applied_ahead or len(self._applied_ahead) < MAX_PENDING):
            self._applied_ahead[n] = tau
            return True
        return False

    def take_applied(self, n: int, tau, bound=None, for_p_bar: bool = True) -> str:
        """The input rule for the plant's applied wrench over sample n (tau (6,) N and N m,
        FRD), as the controller node reads it; the verdict, which the caller counts:
          "ignored" : beyond bound ((6,) what the thrusters can give, |tau_i| <= bound_i
                      with a 1e-9 relative margin; None: no bound), or a sample neither
                      answered last nor (for_p_bar) held by offer_applied;
          "taken"   : for the last answered sample; p_bar's tau_n when for_p_bar;
          "ahead"   : (for_p_bar) a later sample's, held by offer_applied.
        for_p_bar: use_applied_wrench (p_bar's tau_n is the applied wrench); without it a
        "taken" wrench only feeds the caller's thruster failure detector."""
        if bound is not None and np.any(np.abs(tau) > np.asarray(bound) * (1.0 + 1e-9)):
            return "ignored"
        if n != self.last_answered:
            return "ahead" if for_p_bar and self.offer_applied(n, tau) else "ignored"
        if for_p_bar:
            self.offer_applied(n, tau)
        return "taken"

    def _take_applied_ahead(self, n: int) -> None:
        """After the law's step of n: the applied wrench held for n becomes p_bar's tau_n;
        the held ones of earlier samples are no longer needed."""
        held = self._applied_ahead
        tau = held.pop(n, None)
        if tau is not None:
            self._set_applied_tau(tau)
            self._applied_n = n
        for old in [k for k in held if k < n]:
            del held[old]

    # --- the sample rule --------------------------------------------------------------------
    def _answer_waiting(self, wall_s: float) -> list:
        """Answer the waiting odometry samples in order, each once its references are held."""
        answers = []
        if self.waiting_for_clock:
            return answers
        odom, refs = self._odom, self._refs
        while odom:
            n = min(odom)
            if n not in refs or n + 1 not in refs:
                if self._window_n is not None and n < self._window_n:
                    del odom[n]         # no window to come holds t_n: it never will be
                    self.counters["stale"] += 1
                    continue
                break
            if self._awaits_applied(n, wall_s):
                break
            eta_m, nu_m = odom.pop(n)
            self._odom_wall_s = wall_s
            self._odom_clock_ns = self.clock_ns
            answers.append(self.step(n, eta_m, nu_m, refs[n], refs[n + 1]))
        return answers

    def answer_waiting(self, wall_s: float) -> list:
        """The answers that became possible without new odometry (after an applied wrench
        that a waiting sample wanted: offer_applied), in order."""
        return self._answer_waiting(wall_s)

    def _awaits_applied(self, n: int, wall_s: float) -> bool:
        """Whether odometry n waits for the applied wrench of sample n-1 (the limit
        applied_wrench_wait_s): while the plant's applied wrenches come (one was taken), the
        law stepped n-1 last and its applied wrench is not in, for at most that long from
        the first look. After that it steps with the commanded wrench, counted
        applied_missing, and no sample waits again until an applied wrench is taken."""
        wait_s = self._limits.applied_wrench_wait_s
        if wait_s <= 0.0 or self._applied_n is None or self._applied_n == n - 1 or \
                self._last_stepped != n - 1 or self.failsafe is not None:
            self._awaiting = None
            return False
        if self._awaiting is None or self._awaiting[0] != n:
            self._awaiting = (n, wall_s)
            self.counters["applied_waits"] += 1
        if wall_s - self._awaiting[1] < wait_s:
            return True
        self.counters["applied_missing"] += 1
        self._event("applied_missing", f"no applied wrench of sample {n - 1} within "
                                       f"applied_wrench_wait_s = {wait_s:g} s: sample {n} "
                                       "steps with the commanded one")
        self._awaiting = self._applied_n = None
        return False

    def step(self, n: int, eta_m, nu_m, ref_n, ref_n1) -> Answer:
        """Sample n with all its inputs, as it comes from messages: the stale-input rules,
        the parameter hook and the gap rule, then `control`, timed for the overrun check.

        eta_m, nu_m : (6,) measured state; ref_n, ref_n1 : references at t_n and t_(n+1).
        """
        self._check_staleness(n)
        if self.failsafe is None:
            if self._before_step is not None:
                self._before_step()     # may replace the law or the limits
            if self._last_stepped is not None and n != self._last_stepped + 1:
                self.counters["gaps"] += 1
                self._forget_history()  # freeze the estimates over the gap (no p_bar jump)
        timer = self._timer
        started = timer() if timer is not None else 0.0
        answer = self.control(n, eta_m, nu_m, ref_n, ref_n1)
        # References before t_n are never needed again (failsafe answers included, so that
        # a long failsafe does not pile them up).
        self._forget_references_before(n)
        if timer is not None and answer.kind == CONTROL:
            elapsed = timer() - started
            if elapsed > self.h_s:
                self.counters["overruns"] += 1
                self._event("overrun", f"overrun: step {n} took {elapsed * 1e3:.1f} ms > h = "
                                       f"{self.h_s * 1e3:g} ms (overruns: "
                                       f"{self.counters['overruns']})")
        return answer

    def control(self, n: int, eta_m, nu_m, ref_n, ref_n1) -> Answer:
        """The law's step of sample n under the output rules: a zero answer while tripped;
        a failed law, a non-finite wrench or estimate, or a runaway estimate trips (the
        estimates are left as they were before the step); the wrench is clamped to
        +-tau_max and the clamped one fed back as p_bar's tau_(n-1). The offline simulator
        calls this at every sample: its samples come in order, once each, with no messages.
        """
        if self.failsafe is not None:
            return self._answer_zero(n, eta_m, nu_m, ref_n, ref_n1)
        if self._join_next or self.rejoin is not None:
            ref_n, ref_n1 = self._joined(n, eta_m, ref_n, ref_n1)
        law = self._law
        counters = self.counters
        # A law's update replaces U, never writes into it (AdaptiveLaw.U): the array held
        # here stays U_n whatever the step does, without a copy per sample.
        U_before = law.U if self._has_estimates else None
        try:
            tau = law.step(n * self.h_s, eta_m, nu_m, ref_n, ref_n1)
            if self._has_estimates:
                if self._U0_gains is not law.gains:
                    self._cache_initial_estimates()
                code = surely_within(tau, self.tau_max, law.U, self._quick_bound2)
            else:
                code = surely_within(tau, self.tau_max, NO_ESTIMATES, 0.0)
            fault = self._law_fault(tau) if code else ""
        except LAW_FAILURES as exc:
            fault = f"the law failed: {exc}"
        if fault:
            counters["law_errors"] += 1
            if U_before is not None:
                law.U = U_before        # estimates untouched by the failed step
            self._forget_history()
            self.trip(f"{fault} at n = {n}")
            return self._answer_zero(n, eta_m, nu_m, ref_n, ref_n1)
        saturated = code == 1
        if saturated:
            tau_max = self.tau_max
            tau = np.minimum(np.maximum(tau, -tau_max), tau_max)
            self._set_applied_tau(tau)  # p_bar's tau_(n-1) is what the thrusters got
            counters["saturated"] += 1
        # (else p_bar's tau_(n-1) is already this wrench)
        if self._applied_ahead:
            self._take_applied_ahead(n)
        self.last_saturated = saturated
        diagnostics = law.last
        branch = diagnostics.tau2_branch
        self.branch_counts[branch] = self.branch_counts.get(branch, 0) + 1
        counters["samples"] += 1
        self._last_stepped = n
        self._last_answer = (n, tau)
        return Answer(n, tau, CONTROL, saturated, diagnostics)

    def _joined(self, n: int, eta_m, ref_n, ref_n1) -> tuple:
        """The references the law gets at sample n: the path's, or during a re-join the
        path's plus the re-join offset (a re-join starts here at the first step after start,
        if n > 0, and after a re-arm)."""
        if self._join_next:
            self._join_next = False
            if n > 0:
                limits = self._limits
                self.rejoin = Rejoin(n, self.h_s, eta_m, ref_n, limits.rejoin_speed,
                                     limits.rejoin_acceleration)
                self.counters["rejoins"] += 1
                self.last_rejoin_n = n
                self._event("rejoin", f"re-joining the path from sample {n} over "
                                          f"{self.rejoin.T_s:.3g} s")
        rejoin = self.rejoin
        if rejoin is None:
            return ref_n, ref_n1
        if rejoin.done(n):
            self.rejoin = None
            return ref_n, ref_n1
        return rejoin.reference(n, ref_n), rejoin.reference(n + 1, ref_n1)

    def _check_staleness(self, n: int) -> None:
        """Trip when sample n comes more than input_timeout_samples after the last answer,
        or when the newest window is more than reference_timeout_samples older than n."""
        limits = self._limits
        last = self._last_answer
        if last is not None and n - last[0] > limits.input_timeout_samples + 1:
            self.trip(f"odometry stale: no sample from {last[0]} to {n} ({n - last[0] - 1} "
                      f"missing > input_timeout_samples = {limits.input_timeout_samples})")
        elif self._window_n is not None and \
                n - self._window_n > limits.reference_timeout_samples:
            self.trip(f"reference stale at sample {n}: newest window is from sample "
                      f"{self._window_n} (> reference_timeout_samples = "
                      f"{limits.reference_timeout_samples} old)")

    def _estimates_surely_within(self) -> bool:
        """True when U is finite and no block can be beyond max_estimate_deviation:
        max_i ||U_i - U_i(0)||_F <= ||U||_F + ||U(0)||_F, one sum per sample instead of a norm
        per block (NaN or inf when U is not finite). False: look closer."""
        law = self._law
        if not self._has_estimates:
            return True
        if self._U0_gains is not law.gains:
            self._cache_initial_estimates()
        return surely_within(NO_TAU, NO_TAU, law.U, self._quick_bound2) == 0

    def _law_fault(self, tau) -> str:
        """'' when the step's wrench tau and the estimates are usable, else why not."""
        if not np.isfinite(tau).all():
            return "the law gave a non-finite wrench or estimates"
        if self._estimates_surely_within():
            return ""
        law = self._law
        if not np.isfinite(law.U).all():
            return "the law gave a non-finite wrench or estimates"
        deviation = self.estimate_deviation()
        limit = self._limits.max_estimate_deviation
        if deviation > limit:
            return (f"estimates diverged: a block moved {deviation:.3g} from its initial "
                    f"value (> max_estimate_deviation = {limit:g})")
        return ""

    def _cache_initial_estimates(self) -> None:
        """||U(0)||_F of the law's current gains (DAAC's U_16(0) = M_lower) and the bound on
        ||U||_F^2 below which no block can be beyond max_estimate_deviation."""
        law = self._law
        margin = self._limits.max_estimate_deviation - float(
            np.linalg.norm(law.initial_estimates()))
        self._quick_bound2 = (margin * _BOUND_MARGIN) ** 2 if margin > 0.0 else -1.0
        self._U0_gains = law.gains

    def estimate_deviation(self) -> float:
        """max_i ||U_i - U_i(0)||_F: how far adaptation has moved the estimates (0 without)."""
        if not self._has_estimates:
            return 0.0
        law = self._law
        deviation = (law.U - law.initial_estimates()).reshape(law.n_blocks, -1)
        return float(np.sqrt(np.max(np.einsum("ki,ki->k", deviation, deviation))))

    def _forget_references_before(self, n: int) -> None:
        refs = self._refs
        if refs:
            for old in [k for k in refs if k < n]:
                del refs[old]

    def _answer_zero(self, n: int, eta_m, nu_m, ref_n=None, ref_n1=None) -> Answer:
        """The failsafe's zero answer of sample n, with its StepDiagnostics (Answer)."""
        self.counters["failsafe_answers"] += 1
        self._last_answer = (n, np.zeros(6))
        return Answer(n, self._last_answer[1], FAILSAFE,
                      step=self._failsafe_diagnostics(n, eta_m, nu_m, ref_n, ref_n1))

    def _failsafe_diagnostics(self, n: int, eta_m, nu_m, ref_n, ref_n1) -> StepDiagnostics:
        """What a plot shows of a failsafe sample: the tracking errors of the law's
        equations (19)-(20) at the current K_p when both references are held (NaN otherwise,
        or at gimbal lock), zero wrench, no cost, no branch, the frozen estimates' norms."""
        law = self._law
        nan6 = np.full(6, np.nan)
        eta_err = nu_err = nan6
        K_p = getattr(law.gains, "K_p", None)
        if ref_n is not None and ref_n1 is not None and K_p is not None:
            try:
                errors = tracking_errors(eta_m, nu_m, ref_n, ref_n1, K_p, self.h_s)
                eta_err, nu_err = errors.eta_err, errors.nu_err
            except LAW_FAILURES:
                pass
        U_norms = getattr(law, "U_norms", np.full(getattr(law, "n_blocks", 0), np.nan))
        return StepDiagnostics(n * self.h_s, eta_err, nu_err, np.zeros(6), math.nan,
                               math.nan, "none", U_norms, False)

    # --- failsafe and arming ----------------------------------------------------------------
    def trip(self, reason: str) -> None:
        """Latch the failsafe: zero wrench from now on until `arm`."""
        if self.failsafe is not None:
            return
        self.failsafe = reason
        self.counters["failsafe_trips"] += 1
        self._event("failsafe", reason)

    def disarm(self) -> tuple:
        """(ok, message): stop commanding on request. Latched as a trip is (zero answers,
        STOP wrenches from `tick`), until `arm`; not a fault: not counted as a trip, health
        WARN. While tripped the failsafe's reason is kept."""
        self.counters["disarms"] += 1
        if self.failsafe is not None:
            return True, f"not commanding already: {self.failsafe}"
        self.failsafe = DISARMED
        self._event("disarmed", DISARMED)
        return True, "disarmed: zero wrench until ~/arm"

    @property
    def disarmed(self) -> bool:
        """Stopped on request (disarm), not by a fault."""
        return self.failsafe == DISARMED

    def tick(self, wall_s: float) -> list:
        """The watchdog, every h: the wall-clock silence rules; while tripped, zero answers
        for every waiting sample, then a STOP wrench stamped with the next sample."""
        limits = self._limits
        if self.failsafe is None and self._last_input_wall_s is not None:
            silence = self.odometry_silence_s(wall_s)
            stalled = self.clock_stall_s(wall_s)
            if silence > limits.odometry_timeout_s:
                self.trip(f"odometry stale: none for {silence:.2f} s "
                          f"({'mission' if self.wait_for_clock else 'wall'} time; "
                          f"odometry_timeout_s = {limits.odometry_timeout_s})")
            elif stalled > limits.clock_timeout_s:
                self.trip(f"odometry stale: no new odometry and /clock still for "
                          f"{stalled:.2f} s (wall time; clock_timeout_s = "
                          f"{limits.clock_timeout_s}): the plant or its clock stopped")
            # Before the first answer the controller is starting up, not failing: waiting
            # for the first reference (slow discovery on a loaded machine) is no fault.
            elif self._odom and self._last_answer is not None and \
                    self._reference_wait_s(wall_s) > limits.reference_timeout_s:
                self.trip(f"reference missing: odometry {min(self._odom)} waited "
                          f"{self._reference_wait_s(wall_s):.2f} s "
                          f"({'mission' if self.wait_for_clock else 'wall'} time) for t_n, "
                          "t_(n+1)")
        if self.failsafe is None:   # a sample that waited long enough for its applied wrench
            return self._answer_waiting(wall_s) if self._awaiting is not None else []
        refs = self._refs
        answers = [self._answer_zero(n, *self._odom[n], refs.get(n), refs.get(n + 1))
                   for n in sorted(self._odom)]
        self._odom.clear()
        if answers:
            self._forget_references_before(answers[-1].n)
        next_n = 0 if self._last_answer is None else self._last_answer[0] + 1
        answers.append(Answer(next_n, np.zeros(6), STOP))
        return answers

    def _age_s(self, wall_s: float, since_wall_s, since_clock_ns) -> float:
        """How long ago something seen at since_wall_s (wall s) when the clock read
        since_clock_ns happened: wall s, or with wait_for_clock mission s of the clock (0
        while either is unknown). In lock-step the clock stands still while a sample is
        late, so a loaded machine slows the run and never trips a rule on this."""
        if not self.wait_for_clock:
            return 0.0 if since_wall_s is None else wall_s - since_wall_s
        if self.clock_ns is None or since_clock_ns is None:
            return 0.0
        return (self.clock_ns - since_clock_ns) * 1e-9

    def odometry_silence_s(self, wall_s: float) -> float:
        """How long no new odometry sample came, s (_age_s: mission time with
        wait_for_clock; a stopped clock is clock_stall_s's)."""
        return self._age_s(wall_s, self._last_input_wall_s, self._last_input_clock_ns)

    def _window_age_s(self, wall_s: float) -> float:
        """How old the newest reference window is, s (_age_s)."""
        return self._age_s(wall_s, self._window_wall_s, self._window_clock_ns)

    def clock_stall_s(self, wall_s: float) -> float:
        """With wait_for_clock: how long neither a new odometry sample nor an advance of the
        clock came, wall s (0 without wait_for_clock or before the first sample)."""
        if not self.wait_for_clock or self._last_input_wall_s is None:
            return 0.0
        since = self._last_input_wall_s if self._clock_wall_s is None else \
            max(self._last_input_wall_s, self._clock_wall_s)
        return wall_s - since

    def _reference_wait_s(self, wall_s: float) -> float:
        """How long the oldest waiting odometry has waited for its reference, s (_age_s;
        see the class docstring)."""
        return self._age_s(wall_s, self._odom_wall_s, self._odom_clock_ns)

    def _inputs_fresh(self, wall_s: float) -> str:
        """'' when odometry and reference are fresh enough to control, else why not."""
        limits = self._limits
        if self._last_input_wall_s is None or \
                self.odometry_silence_s(wall_s) > limits.odometry_timeout_s or \
                self.clock_stall_s(wall_s) > limits.clock_timeout_s:
            return "no recent odometry"
        if self._window_wall_s is None or \
                self._window_age_s(wall_s) > limits.reference_timeout_s:
            return "no recent reference window"
        if self.waiting_for_clock:
            return "waiting for /clock"
        return ""

    def arm(self, wall_s: float) -> tuple:
        """(ok, message): resume control, only while the inputs are fresh; the p_bar history
        is dropped (no p_bar across the failsafe period) and, after a failsafe, the next
        step starts a re-join from the measured pose."""
        not_ready = self._inputs_fresh(wall_s)
        if not_ready:
            self.counters["arm_refusals"] += 1
            return False, f"not armed: {not_ready}"
        if self.failsafe is not None:
            self.counters["arms"] += 1
            self._event("rearmed", f"re-armed after failsafe ({self.failsafe})")
            self._join_next = True      # from wherever the vehicle drifted to
            self.rejoin = None
        self.failsafe = None
        self._forget_history()
        return True, "armed"

    # --- health -----------------------------------------------------------------------------
    def health(self, wall_s: float) -> tuple:
        """(level OK/WARN/ERROR, notes [str], items [(key, value)]) of the rules' state at
        wall_s. Refused inputs and overruns warn while their counters grew within the last
        RECENT_WINDOW_S (rov_adaptive_control.health), the counters in items are lifetime
        totals; failsafe is ERROR until armed, disarmed WARN, saturation WARN while the last
        sample saturated."""
        level, notes = OK, []
        if self.disarmed:
            level = WARN
            notes.append("DISARMED on request: zero wrench until ~/arm")
        elif self.failsafe is not None:
            level = ERROR
            notes.append(f"FAILSAFE: {self.failsafe}")
        if self.waiting_for_clock:
            level = max(level, WARN)
            notes.append("use_sim_time and no /clock yet: waiting for /clock")
        if self.rejoin is not None and self._last_stepped is not None:
            left = self.rejoin.samples - (self._last_stepped - self.rejoin.n0)
            notes.append(f"re-joining the path: {left * self.h_s:.3g} s left")
        if self._last_input_wall_s is None:
            level = max(level, WARN)
            notes.append("no odometry yet (nothing but zero is published)")
        refused = sum(self.counters[f"refused_{k}"] for k in REFUSAL_KINDS)
        overruns = self.counters["overruns"]
        U_dev = self.estimate_deviation()
        recent = self.recent.recent
        lately = f"the last within {RECENT_WINDOW_S:g} s"
        for bad, note in ((recent("refused", refused, wall_s),
                           f"{refused} inputs refused, {lately}"),
                          (recent("overruns", overruns, wall_s),
                           f"{overruns} overruns, {lately}"),
                          (self.last_saturated, "saturated"),
                          (U_dev > ESTIMATE_WARN_NORM, f"estimates moved {U_dev:.3g} from "
                           "their initial values")):
            if bad:
                level = max(level, WARN)
                notes.append(note)
        U_norm_total = float(np.linalg.norm(self._law.U_norms)) if self._has_estimates else 0.0
        items = [("design", self._law.design), ("armed", self.failsafe is None),
                 ("failsafe", self.failsafe or ""),
                 ("last_sample", -1 if self._last_answer is None else self._last_answer[0]),
                 ("U_deviation_max", U_dev), ("U_norm_total", U_norm_total)]
        for key, since in (("odometry_age_s", self._last_input_wall_s),
                           ("reference_age_s", self._window_wall_s)):
            items.append((key, "" if since is None else float(wall_s - since)))
        items += list(self.counters.items())
        items += [(f"tau2_{b}", c) for b, c in self.branch_counts.items()]
        return level, notes, items
