"""Hand-picked mutations of the safety supervisor and its limits, for bench/mutations.py.

MUTATIONS: [(id, description, [(relative path, old text, new text), ...]), ...]. Each
`old` occurs exactly once in its file when its edit is applied. The rules of
control/supervisor.py (sample and stamp rules, the latched failsafe and arming, the
watchdogs, law failures, estimate runaway, saturation with the clamped wrench fed back into
p_bar, overruns, the clock, health levels, refusal counters) and of
control/safety_limits.py (the one check of every limit, the defaults): each comparison
flipped at its boundary (> for >=, < for <=), each rule removed, each state it must reset
kept. The pure tests of the supervisor (test/unit/test_supervisor*.py) must catch every one.
"""

SUPERVISOR = "rov_adaptive_control/control/supervisor.py"
LIMITS = "rov_adaptive_control/control/safety_limits.py"

MUTATIONS = [
    ("sup_sample_rule_t_n_1_not_needed", "sample rule: t_(n+1) not needed", [
        (SUPERVISOR, "if n not in refs or n + 1 not in refs:",
         "if n not in refs:"),
    ]),
    ("sup_sample_order_newest_first", "sample order: newest first", [
        (SUPERVISOR, "            n = min(odom)\n",
         "            n = max(odom)\n"),
    ]),
    ("sup_repeat_not_answered", "repeat: not answered", [
        (SUPERVISOR, "return [Answer(last[0], last[1], REPEAT)]",
         "return []"),
    ]),
    ("sup_stale_le_flipped_to_lt", "stale: <= flipped to <", [
        (SUPERVISOR, "        if last is not None and n <= last[0]:\n"
                     "            if n == last[0]:\n",
         "        if last is not None and n < last[0]:\n"
                     "            if n == last[0]:\n"),
    ]),
    ("sup_waiting_repeat_not_detected", "waiting repeat: not detected", [
        (SUPERVISOR, "        if n in self._odom:\n"
                     "            self.counters[\"repeats\"] += 1\n"
                     "            return []\n",
         "        if False:\n"
                     "            self.counters[\"repeats\"] += 1\n"
                     "            return []\n"),
    ]),
    ("sup_pending_newest_evicted", "pending: newest evicted", [
        (SUPERVISOR, "del odom[min(odom)]",
         "del odom[max(odom)]"),
    ]),
    ("sup_pending_no_bound", "pending: no bound", [
        (SUPERVISOR, "while len(odom) > MAX_PENDING:",
         "while len(odom) > 10 * MAX_PENDING:"),
    ]),
    ("sup_gap_not_detected", "gap: not detected", [
        (SUPERVISOR, "n != self._last_stepped + 1:",
         "n > self._last_stepped + 10:"),
    ]),
    ("sup_gap_history_kept", "gap: history kept", [
        (SUPERVISOR, "                self._forget_history()  # freeze",
         "                pass  # freeze"),
    ]),
    ("sup_input_timeout_gt_flipped_to_ge", "input timeout: > flipped to >=", [
        (SUPERVISOR, "n - last[0] > limits.input_timeout_samples + 1",
         "n - last[0] >= limits.input_timeout_samples + 1"),
    ]),
    ("sup_input_timeout_removed", "input timeout: removed", [
        (SUPERVISOR, "n - last[0] > limits.input_timeout_samples + 1",
         "False"),
    ]),
    ("sup_reference_timeout_gt_flipped_to_ge", "reference timeout: > flipped to >=", [
        (SUPERVISOR, "n - self._window_n > limits.reference_timeout_samples",
         "n - self._window_n >= limits.reference_timeout_samples"),
    ]),
    ("sup_reference_timeout_removed", "reference timeout: removed", [
        (SUPERVISOR, "n - self._window_n > limits.reference_timeout_samples",
         "False"),
    ]),
    ("sup_stale_window_lt_flipped_to_le", "stale window: < flipped to <=", [
        (SUPERVISOR, "n0 < self._window_n:",
         "n0 <= self._window_n:"),
    ]),
    ("sup_stale_window_removed", "stale window: removed", [
        (SUPERVISOR, "if self._window_n is not None and n0 < self._window_n:",
         "if False:"),
    ]),
    ("sup_range_position_gt_flipped_to_ge", "range: position > flipped to >=", [
        (SUPERVISOR, "np.abs(position).max() > p_max",
         "np.abs(position).max() >= p_max"),
    ]),
    ("sup_range_position_without_abs", "range: position without abs", [
        (SUPERVISOR, "np.abs(position).max() > p_max",
         "position.max() > p_max"),
    ]),
    ("sup_range_rates_gt_flipped_to_ge", "range: rates > flipped to >=", [
        (SUPERVISOR, "np.abs(rates).max() > v_max",
         "np.abs(rates).max() >= v_max"),
    ]),
    ("sup_range_odometry_not_checked", "range: odometry not checked", [
        (SUPERVISOR, 'bad = self._out_of_range(eta_m[:3], nu_m, "odometry")',
         'bad = ""'),
    ]),
    ("sup_range_references_not_checked", "range: references not checked", [
        (SUPERVISOR, 'bad = self._out_of_range(sample.eta_r[:3], sample.eta_r_dot, "reference")',
         'bad = ""'),
    ]),
    ("sup_failsafe_not_latched", "failsafe: not latched", [
        (SUPERVISOR, "        if self.failsafe is not None:\n"
                     "            return\n"
                     "        self.failsafe = reason",
         "        self.failsafe = reason"),
    ]),
    ("sup_failsafe_answers_not_zero", "failsafe: answers not zero", [
        (SUPERVISOR, "        if self.failsafe is not None:\n"
                     "            return self._answer_zero(n, eta_m, nu_m, ref_n, ref_n1)\n"
                     "        if self._join_next",
         "        if self._join_next"),
    ]),
    ("sup_arm_odometry_age_gt_flipped_to_ge", "arm: odometry age > flipped to >=", [
        (SUPERVISOR, "self.odometry_silence_s(wall_s) > limits.odometry_timeout_s or",
         "self.odometry_silence_s(wall_s) >= limits.odometry_timeout_s or"),
    ]),
    ("sup_arm_reference_age_not_checked", "arm: reference age not checked", [
        (SUPERVISOR, "self._window_age_s(wall_s) > limits.reference_timeout_s:",
         "False:"),
    ]),
    ("sup_silence_on_wall_time_with_clock", "watchdog: silence on wall time with a clock", [
        (SUPERVISOR, "        if not self.wait_for_clock:\n            return 0.0 if "
                     "since_wall_s is None",
         "        if True:\n            return 0.0 if since_wall_s is None"),
    ]),
    ("sup_clock_stall_rule_removed", "watchdog: stopped clock not seen", [
        (SUPERVISOR, "elif stalled > limits.clock_timeout_s:", "elif False:"),
    ]),
    ("sup_clock_jump_taken_at_once", "clock: a jump taken without confirmation", [
        (SUPERVISOR, "            if count < CLOCK_CONFIRMATIONS:", "            if False:"),
    ]),
    ("sup_clock_jump_back_before_answers_trips", "clock: a jump back before any answer "
     "trips", [
        (SUPERVISOR, "        if answered:\n            self.trip(f\"/clock jumped back",
         "        if True:\n            self.trip(f\"/clock jumped back"),
    ]),
    ("sup_arm_clock_not_checked", "arm: clock not checked", [
        (SUPERVISOR, '        if self.waiting_for_clock:\n            return "waiting for /clock"',
         '        if False:\n            return "waiting for /clock"'),
    ]),
    ("sup_arm_history_kept", "arm: history kept", [
        (SUPERVISOR, "        self.failsafe = None\n        self._forget_history()",
         "        self.failsafe = None"),
    ]),
    ("sup_watchdog_silence_gt_flipped_to_ge", "watchdog: silence > flipped to >=", [
        (SUPERVISOR, "if silence > limits.odometry_timeout_s:",
         "if silence >= limits.odometry_timeout_s:"),
    ]),
    ("sup_watchdog_silence_rule_removed", "watchdog: silence rule removed", [
        (SUPERVISOR, "if silence > limits.odometry_timeout_s:",
         "if False:"),
    ]),
    ("sup_future_odometry_accepted", "horizon: odometry stamped beyond the latest clock "
     "plus one sample accepted", [
        (SUPERVISOR, "            self._refuse_future(\"odometry\", n, horizon)\n"
                     "            return []\n",
         "            pass\n"),
    ]),
    ("sup_watchdog_reference_wait_before_the_first_answer",
     "watchdog: reference wait before the first answer", [
        (SUPERVISOR, "elif self._odom and self._last_answer is not None and \\",
         "elif self._odom and \\"),
    ]),
    ("sup_watchdog_reference_wait_gt_flipped_to_ge", "watchdog: reference wait > flipped to >=", [
        (SUPERVISOR, "self._reference_wait_s(wall_s) > limits.reference_timeout_s:",
         "self._reference_wait_s(wall_s) >= limits.reference_timeout_s:"),
    ]),
    ("sup_watchdog_stop_wrench_cached_as_an_answer", "watchdog: stop wrench cached as an answer", [
        (SUPERVISOR, "answers.append(Answer(next_n, np.zeros(6), STOP))",
         "self._last_answer = (next_n, np.zeros(6));"
         " answers.append(Answer(next_n, np.zeros(6), STOP))"),
    ]),
    ("sup_watchdog_waiting_samples_not_answered", "watchdog: waiting samples not answered", [
        (SUPERVISOR, "answers = [self._answer_zero(n, *self._odom[n], refs.get(n), refs.get(n + 1))\n"
                     "                   for n in sorted(self._odom)]",
         "answers = []"),
    ]),
    ("sup_law_failure_estimates_not_restored", "law failure: estimates not restored", [
        (SUPERVISOR, "                law.U = U_before        # estimates untouched",
         "                pass        # estimates untouched"),
    ]),
    ("sup_law_failure_history_kept", "law failure: history kept", [
        (SUPERVISOR, "            self._forget_history()\n"
                     '            self.trip(f"{fault} at n = {n}")',
         '            self.trip(f"{fault} at n = {n}")'),
    ]),
    ("sup_law_failure_not_caught", "law failure: not caught", [
        (SUPERVISOR, "except LAW_FAILURES as exc:",
         "except KeyboardInterrupt as exc:"),
    ]),
    ("sup_non_finite_wrench_not_a_fault", "non-finite wrench: not a fault", [
        (SUPERVISOR, '        if not np.isfinite(tau).all():\n            return "the law gave',
         '        if False:\n            return "the law gave'),
    ]),
    ("sup_non_finite_estimates_not_a_fault", "non-finite estimates: not a fault", [
        (SUPERVISOR, "        if not np.isfinite(law.U).all():\n            return",
         "        if False:\n            return"),
    ]),
    ("sup_runaway_gt_flipped_to_ge", "runaway: > flipped to >=", [
        (SUPERVISOR, "if deviation > limit:",
         "if deviation >= limit:"),
    ]),
    ("sup_runaway_removed", "runaway: removed", [
        (SUPERVISOR, "if deviation > limit:",
         "if False:"),
    ]),
    ("sup_runaway_measured_from_zero", "runaway: measured from zero", [
        (SUPERVISOR, "deviation = (law.U - law.initial_estimates()).reshape",
         "deviation = (law.U).reshape"),
    ]),
    ("sup_runaway_quick_bound_adds_U0_norm", "runaway: quick bound adds ||U(0)||", [
        (SUPERVISOR, "margin = self._limits.max_estimate_deviation - float(",
         "margin = self._limits.max_estimate_deviation + float("),
    ]),
    ("sup_saturation_no_clamp", "saturation: no clamp", [
        (SUPERVISOR, "tau = np.minimum(np.maximum(tau, -tau_max), tau_max)",
         "tau = tau"),
    ]),
    ("sup_saturation_clamped_wrench_not_fed_back", "saturation: clamped wrench not fed back", [
        (SUPERVISOR, "            self._set_applied_tau(tau)  # p_bar",
         "            pass  # p_bar"),
    ]),
    ("sup_saturation_le_flipped_to_lt", "saturation: <= flipped to <", [
        (SUPERVISOR, "if not np.all(np.abs(tau) <= tau_max):",
         "if not np.all(np.abs(tau) < tau_max):"),
    ]),
    ("sup_saturation_tau_max_components_reversed", "saturation: tau_max components reversed", [
        (SUPERVISOR, "        self.tau_max = np.array(limits.tau_max)\n",
         "        self.tau_max = np.array(limits.tau_max[::-1])\n"),
    ]),
    ("sup_saturation_not_counted", "saturation: not counted", [
        (SUPERVISOR, '            counters["saturated"] += 1',
         "            pass"),
    ]),
    ("sup_overrun_gt_flipped_to_ge", "overrun: > flipped to >=", [
        (SUPERVISOR, "if elapsed > self.h_s:",
         "if elapsed >= self.h_s:"),
    ]),
    ("sup_overrun_removed", "overrun: removed", [
        (SUPERVISOR, "if elapsed > self.h_s:",
         "if False:"),
    ]),
    ("sup_clock_answers_before_the_first_clock", "clock: answers before the first /clock", [
        (SUPERVISOR, "        if self.waiting_for_clock:\n            return answers",
         "        if False:\n            return answers"),
    ]),
    ("sup_clock_step_bound_le_flipped_to_lt", "clock: a step at the bound refused", [
        (SUPERVISOR, "if old is not None and not 0 <= ns - old <= self._clock_step_ns:",
         "if old is not None and not 0 <= ns - old < self._clock_step_ns:"),
    ]),
    ("sup_clock_jump_law_not_reset", "clock jump: law not reset", [
        (SUPERVISOR, "        self._law.reset()\n",
         ""),
    ]),
    ("sup_applied_wait_off", "odometry n never waits for the applied wrench of n-1 "
     "(applied_wrench_wait_s ignored)", [
        (SUPERVISOR, "            if self._awaits_applied(n, wall_s):\n                break\n",
         "            self._awaits_applied(n, wall_s)\n"),
    ]),
    ("sup_applied_wait_unbounded", "the wait for an applied wrench never ends", [
        (SUPERVISOR, "        if wall_s - self._awaiting[1] < wait_s:", "        if True:"),
    ]),
    ("sup_clock_jump_references_kept", "clock jump: references kept", [
        (SUPERVISOR, "        self._refs.clear()\n        self._odom.clear()\n        "
                     "self._early.clear()\n",
         "        self._odom.clear()\n        self._early.clear()\n"),
    ]),
    ("sup_clock_jump_last_answer_kept", "clock jump: last answer kept", [
        (SUPERVISOR, "        self._window_n = None\n        self._last_answer = None\n",
         "        self._window_n = None\n"),
    ]),
    ("sup_jump_rule_removed", "motion rule: a position that jumped beyond max_speed_m_s "
     "accepted", [
        (SUPERVISOR, 'bad = self._out_of_range(eta_m[:3], nu_m, "odometry") or '
                     'self._jumped(n, eta_m[:3])',
         'bad = self._out_of_range(eta_m[:3], nu_m, "odometry")'),
    ]),
    ("sup_rearm_without_rejoin", "arm after a failsafe resumes on the path without the "
     "re-join from the measured pose", [
        (SUPERVISOR, "            self._join_next = True      # from wherever the vehicle "
                     "drifted to",
         "            self._join_next = False      # from wherever the vehicle "
                     "drifted to"),
    ]),
    ("sup_before_step_also_in_failsafe", "before_step: also in failsafe", [
        (SUPERVISOR, "        if self.failsafe is None:\n"
                     "            if self._before_step is not None:",
         "        if True:\n            if self._before_step is not None:"),
    ]),
    ("sup_before_step_not_called", "before_step: not called", [
        (SUPERVISOR, "                self._before_step()     # may replace",
         "                pass     # may replace"),
    ]),
    ("sup_health_failsafe_not_error", "health: failsafe not ERROR", [
        (SUPERVISOR, "            level = ERROR\n",
         ""),
    ]),
    ("sup_health_saturation_not_warn", "health: saturation not WARN", [
        (SUPERVISOR, '(self.last_saturated, "saturated")',
         '(False, "saturated")'),
    ]),
    ("sup_health_estimate_warning_gt_flipped_to_ge", "health: estimate warning > flipped to >=", [
        (SUPERVISOR, "(U_dev > ESTIMATE_WARN_NORM,",
         "(U_dev >= ESTIMATE_WARN_NORM,"),
    ]),
    ("sup_health_refusals_not_warn", "health: refusals not WARN", [
        (SUPERVISOR, '((recent("refused", refused, wall_s),',
         '((False,'),
    ]),
    ("sup_health_no_odometry_not_warn", "health: no odometry not WARN", [
        (SUPERVISOR, "        if self._last_input_wall_s is None:\n"
                     "            level = max(level, WARN)",
         "        if self._last_input_wall_s is None:\n            level = level"),
    ]),
    ("sup_refusal_kind_not_counted", "refusal: kind not counted", [
        (SUPERVISOR, '        self.counters[f"refused_{kind}"] += 1\n',
         ""),
    ]),
    ("limits_validate_tau_max_range", "limits: validate tau_max range", [
        (LIMITS, '            _in_range(f"tau_max[{i}]", v, lo, hi)',
         "            pass"),
    ]),
    ("limits_validate_integer_fields", "limits: validate integer fields", [
        (LIMITS, "        if isinstance(value, bool) or not isinstance(value, int):\n"
                 '            raise ValueError(f"{name} must be an integer',
         '        if False:\n            raise ValueError(f"{name} must be an integer'),
    ]),
    ("limits_validate_range_lo_exclusive", "limits: validate range, lo exclusive", [
        (LIMITS, "    if not lo <= value <= hi:",
         "    if not lo < value <= hi:"),
    ]),
    ("limits_default_input_timeout_samples", "limits: default input_timeout_samples", [
        (LIMITS, "    input_timeout_samples: int = 3",
         "    input_timeout_samples: int = 4"),
    ]),
    ("limits_default_tau_max", "limits: default tau_max", [
        (LIMITS, "    tau_max: tuple = (1e4,) * TAU_MAX_LENGTH",
         "    tau_max: tuple = (1e5,) * TAU_MAX_LENGTH"),
    ]),
]

# The supervisor's own tests run first (then the oracle tests, then the rest): they catch
# these mutations, and the laws' oracles would only take time before them.
FIRST_TESTS = ("test/unit/test_supervisor*.py",)
