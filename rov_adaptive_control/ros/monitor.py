"""The mission monitor of `rov-mission`: the metrics of simulate() from the running nodes.

It records, by sample n, the ground truth, the reference (/rov/reference), the wrench and the
controller state, and turns them into the metrics simulate() computes (true states at t_n,
sim/metrics.py). nu~ needs the controller's K_p: the monitor reads it through the
controller's standard parameter services (get_parameters) before it takes sample 0, and
follows /parameter_events: a K_p set while the mission runs counts from the next sample the
monitor takes (the controller applies it at its next sample; the two are at most a few
samples apart). Of the controller state it uses the sample, tau, the tau2 branch and the
internals written to timeseries.csv (|U_i|, Q, delta_Q_pred, the law's wrench before
saturation).

A sample the controller never answers with its law (no state for it) is given up, in real time
once the controller answered UNANSWERED_LEAD_SAMPLES later ones, in lock-step once it answered
any later one (one writer, reliable: its states arrive in order), in both once wrenches came
for UNANSWERED_LEAD_SAMPLES later samples (a failsafe answers with zeros and no state; the
wrench and the state are two writers, so the wrench of k alone may come before its state),
and after the plant's final status
once STRAGGLER_WAIT_S passed; it is counted in the metrics (tau2 branch "unanswered") with no
wrench. A message the monitor cannot read (a non-finite value, a stamp off the grid, a wrong
frame, a state without its keys) is refused: counted per topic in `refused`, the first
reason kept in `first_refusal`, nothing else changes; rov-mission reports it (exit code 5).
"""
import functools
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterEvent
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python

from rov_adaptive_control.control.tracking import tracking_errors
from rov_adaptive_control.io.run_files import WRENCH_NAMES, write_timeseries_table
from rov_adaptive_control.parameters.common import (GROUND_TRUTH_TOPIC, REFERENCE_TOPIC,
                                                    STATE_TOPIC, WRENCH_TOPIC)
from rov_adaptive_control.parameters.controller import ADAPTIVE_CONTROLLER
from rov_adaptive_control.parameters.reference import REFERENCE_PATH
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.endpoints import subscription
from rov_adaptive_control.ros.parameter_query import ParameterQuery
from rov_adaptive_control.ros.nodes.plant import LATE_CAUSES
from rov_adaptive_control.ros.parameters import DIAGNOSTICS_TOPIC, RUN_READER_QOS
from rov_adaptive_control.sim.metrics import error_norms, is_bounded, summarize
from rov_adaptive_control.sim.scenario import scenario_path, steady_state_start_s

# Give up on an unanswered sample this long (wall) after the plant finished.
STRAGGLER_WAIT_S = 5.0
# Real time: give up on an unanswered sample once the controller answered this many later;
# both modes: once wrenches came for this many later samples.
UNANSWERED_LEAD_SAMPLES = 20
# The controller internals kept per sample beside eta~, nu~, tau and |U_i| (timeseries.csv
# columns): the key of /rov/controller/state (a prefix: a 6-vector), the column names.
INTERNALS = (("Q", ("Q",)), ("delta_Q_pred", ("delta_Q_pred",)),
             ("tau", tuple(f"tau_law_{n}" for n in WRENCH_NAMES)))
START_CHECK_PERIOD_S = 0.02


def _refusing(topic: str):
    """A stream callback that refuses (counts, keeps the first reason) what it cannot
    read instead of raising into the executor."""
    def wrap(callback):
        @functools.wraps(callback)
        def guarded(self, msg):
            try:
                callback(self, msg)
            except (ValueError, KeyError, TypeError, IndexError) as exc:
                name = self.resolve_topic_name(topic)   # relative: in this node's namespace
                self.refused[name] = self.refused.get(name, 0) + 1
                if self.first_refusal is None:
                    self.first_refusal = f"{name}: {exc}"
        return guarded
    return wrap


class MissionMonitor(Node):
    """Records the streams of one mission by sample n and computes its metrics.

    scenario : the Scenario rov-mission handed to the nodes; design : the controller's
    design; mode : the plant's mode ("lockstep" or "realtime"); controller : the name of the
    controller node (its parameters give K_p); reference : the name of the reference node
    (asked once before sample 0). kwargs go to rclpy.node.Node (context).
    """

    def __init__(self, scenario, design: str, mode: str,
                 controller: str = ADAPTIVE_CONTROLLER.node,
                 reference: str = REFERENCE_PATH.node, **kwargs):
        super().__init__("mission_monitor", **kwargs)
        self.scenario = scenario
        self.design = design
        self.mode = mode
        self.h_s = scenario.h_s
        self.ss_start_s = steady_state_start_s(scenario, scenario_path(scenario))
        self.truth, self.refs, self.wrench, self.state = {}, {}, {}, {}
        self.final = None
        self.final_wall_s = None
        self.plant_status = None        # the plant's latest /diagnostics values
        self.diverged_at = None
        self.rows = {k: [] for k in ("eta_err", "nu_err", "nu_vr", "n", "eta", "nu", "eta_r",
                                     "U_norms", "internals")}
        self.newest_truth = -1          # the newest ground-truth sample n received
        self.lost_samples = 0           # samples whose truth or reference never came
        self.refused = {}               # topic -> messages refused
        self.first_refusal = None       # "topic: reason" of the first
        self.branches = []
        self.saturated_samples = 0
        self.k = 0
        self.wall_start = time.perf_counter()
        self.wall_first = None
        self.K_p = None                 # (6, 6) 1/s, the controller's, from its parameter
        self._K_p_next = None           # a K_p set during the run, from the next sample on
        namespace = self.get_namespace().rstrip("/")
        self._controller = f"{namespace}/{controller}"
        # the odometries raw: read from their bytes (conversions.stamped_odometry)
        self.streams = [subscription(self, msg_type, topic.default, callback, RUN_READER_QOS,
                                     raw=raw)
                        for msg_type, topic, callback, raw in (
                            (Odometry, REFERENCE_TOPIC, self._on_reference, True),
                            (WrenchStamped, WRENCH_TOPIC, self._on_wrench, False),
                            (DiagnosticStatus, STATE_TOPIC, self._on_state, False))]
        subscription(self, DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diag, 50)
        subscription(self, ParameterEvent, "/parameter_events", self._on_parameter_event, 100)
        # The parameter clients come after the readers (of this node, and of the taps made
        # before it in the same context): a node that answers a request has received the
        # readers' discovery data before the client's (they arrive in order), so its
        # volatile writers send this node every sample from 0 on. Each query asks again
        # while no answer comes (an answer can be lost at start-up: ros/parameter_query.py).
        self._gains = ParameterQuery(self, self._controller, ["K_p"])
        self._reference = ParameterQuery(self, f"{namespace}/{reference}", ["h_s"])
        # The plant starts when this node reads its ground truth. That reader comes only
        # once the controller (K_p) and the reference (h_s) have answered, and the streams
        # have matched their writers, so that no writer of commands or state (volatile: they
        # keep nothing for a late reader) publishes sample 0 before it knows this node.
        self.start_timer = self.create_timer(START_CHECK_PERIOD_S, self._start_when_ready)

    # --- start ----------------------------------------------------------------------------
    def _start_when_ready(self):
        if self.K_p is None:
            gains = self._gains.poll()
            if gains is not None:
                self.K_p = np.diag(np.asarray(gains[0], dtype=float))
        elif self._reference.poll() is not None \
                and all(s.get_publisher_count() > 0 for s in self.streams):
            subscription(self, Odometry, GROUND_TRUTH_TOPIC.default, self._on_truth,
                         RUN_READER_QOS, raw=True)
            self.destroy_timer(self.start_timer)

    def _on_parameter_event(self, msg: ParameterEvent):
        if msg.node != self._controller:
            return
        for p in list(msg.new_parameters) + list(msg.changed_parameters):
            if p.name == "K_p":
                value = parameter_value_to_python(p.value)
                if value is not None:
                    self._K_p_next = np.diag(np.asarray(value, dtype=float))

    # --- streams --------------------------------------------------------------------------
    @_refusing(GROUND_TRUTH_TOPIC.default)
    def _on_truth(self, msg):
        n, *state = rc.stamped_odometry(msg, self.h_s)     # bytes: the reader is raw
        if self.wall_first is None:
            self.wall_first = time.perf_counter()
        self.truth[n] = tuple(state)
        self.newest_truth = max(self.newest_truth, n)
        self._process()

    @_refusing(REFERENCE_TOPIC.default)
    def _on_reference(self, msg):
        n, sample = rc.odometry_to_reference(msg, self.h_s)
        self.refs[n] = sample
        self._process()

    @_refusing(WRENCH_TOPIC.default)
    def _on_wrench(self, msg):
        n = rc.sample_index(msg.header.stamp, self.h_s)
        # After the last sample the controller's failsafe keeps publishing a zero wrench
        # stamped t_steps (the plant went quiet): not a sample of the run.
        if n < self.scenario.steps:
            self.wrench[n] = rc.wrench_to_tau(msg)

    @_refusing(STATE_TOPIC.default)
    def _on_state(self, msg):
        values = rc.status_values(msg)
        n = int(values["sample"])
        if n < 0:
            raise ValueError(f"sample {n} < 0")
        # read now, so that a state without its keys is refused here, not mid-_process
        values["_tau"] = rc.status_vector(values, "tau", 6)
        values["_U_norms"] = np.array([float(v) for k, v in values.items()
                                       if k.startswith("U_norm[")])
        values["_internals"] = np.concatenate(
            [rc.status_vector(values, key, 6) if len(names) == 6 else [float(values[key])]
             for key, names in INTERNALS])
        self.state[n] = values
        self._process()

    @_refusing(DIAGNOSTICS_TOPIC)
    def _on_diag(self, msg):
        for st in msg.status:
            if st.name == "plant_sim":
                values = rc.status_values(st)
                self.plant_status = values
                if values.get("finished") == "True" and self.final is None:
                    self.final = values
                    self.final_wall_s = time.monotonic()
                    self._process()

    def _skip_lost(self) -> None:
        """Skip sample k when its ground truth or reference will not come: one writer each,
        reliable and in order, so a later one held means k was lost (a writer's history
        overflowed while this process lagged behind on a loaded machine). Counted in
        `lost_samples`; the metrics then cover fewer samples."""
        while self.diverged_at is None and (self.k not in self.truth or self.k not in self.refs):
            k = self.k
            later = [d for d in (self.truth, self.refs) if k not in d]
            if not all(d and max(d) > k + UNANSWERED_LEAD_SAMPLES for d in later):
                return
            self.lost_samples += 1
            for d in (self.truth, self.refs, self.state):
                d.pop(k, None)
            self.k += 1

    def _process(self):
        self._skip_lost()
        while self.diverged_at is None and self.k in self.truth and self.k in self.refs:
            k = self.k
            eta, nu = self.truth[k]
            values = self.state.get(k)
            if values is None:
                # A sample can stay unanswered (real-time mode, or a lock-step timeout): go
                # on without it once later answers or a while after the end show that it
                # will not come.
                lead = UNANSWERED_LEAD_SAMPLES if self.mode == "realtime" else 0
                late = (bool(self.state) and max(self.state) > k + lead) or (
                    # the controller answers without its law (failsafe zeros), well past k
                    bool(self.wrench) and max(self.wrench) > k + UNANSWERED_LEAD_SAMPLES) or (
                    self.final is not None
                    and time.monotonic() - self.final_wall_s > STRAGGLER_WAIT_S)
                if not late or self.K_p is None:
                    break
            if self._K_p_next is not None:
                self.K_p, self._K_p_next = self._K_p_next, None
            # only the errors at t_n are used (not the prediction to t_(n+1))
            err = tracking_errors(eta, nu, self.refs[k], self.refs[k], self.K_p, self.h_s)
            if not (is_bounded(err.eta_err, err.nu_err)
                    and (values is None or np.all(np.isfinite(values["_tau"])))):
                self.diverged_at = k * self.h_s
                break
            self.rows["eta_err"].append(err.eta_err)
            self.rows["nu_err"].append(err.nu_err)
            self.rows["nu_vr"].append(nu - self.refs[k].v_r)
            self.rows["n"].append(k)
            self.rows["eta"].append(eta)
            self.rows["nu"].append(nu)
            self.rows["eta_r"].append(self.refs[k].eta_r)
            self.rows["U_norms"].append(None if values is None else values["_U_norms"])
            self.rows["internals"].append(None if values is None else values["_internals"])
            self.branches.append("unanswered" if values is None else values["tau2_branch"])
            self.saturated_samples += values is not None and values["saturated"] == "True"
            for d in (self.truth, self.state):
                d.pop(k, None)
            self.refs.pop(k, None)
            self.k += 1
            self._skip_lost()

    # --- progress and results -------------------------------------------------------------
    def complete(self) -> bool:
        if self.diverged_at is not None:
            return True
        if self.final is None:
            return False
        self._process()   # a missing sample may be given up now
        if self.k < int(self.final["steps"]):
            return False
        # every wrench recorded, or (a real-time run with unanswered samples) a while after
        # the end for stragglers
        return len(self.wrench) >= int(self.final["steps"]) \
            or time.monotonic() - self.final_wall_s > STRAGGLER_WAIT_S

    def progress(self) -> tuple:
        """What changes while the mission progresses: (newest ground-truth sample, -1 before
        sample 0; samples taken; plant finished)."""
        return self.newest_truth, self.k, self.final is not None

    def refusal_line(self) -> str:
        """'N messages (topic count, ...); first: topic: reason' of the refused messages."""
        counts = ", ".join(f"{t} {c}" for t, c in self.refused.items())
        return (f"{sum(self.refused.values())} message(s) ({counts}); first: "
                f"{self.first_refusal}")

    def sim_time_s(self) -> float:
        return self.k * self.h_s

    def held_line(self) -> str:
        """What the monitor holds beyond sample k, by stream: why k does not advance."""
        held = {"ground truth": self.truth, "reference": self.refs,
                "controller state": self.state, "wrench": self.wrench}
        parts = [f"{name} {len(d)} (from {min(d)})" if d else f"{name} none"
                 for name, d in held.items()]
        final = "plant finished" if self.final is not None else "no final plant status"
        unread = "".join(
            f"; {q.names[0]} not read yet from {q.server}'s parameters ({q.asked} requests)"
            for q in (self._gains, self._reference) if q.values is None)
        return f"sample {self.k} waits; held: {', '.join(parts)}; {final}{unread}"

    def _norms(self):
        arr = {k: np.array(self.rows[k]).reshape(-1, 6) for k in ("eta_err", "nu_err", "nu_vr")}
        return error_norms(arr["eta_err"], arr["nu_err"], arr["nu_vr"])

    def progress_line(self) -> str:
        if self.k == 0:
            return "rov-mission: waiting for the nodes (sample 0)"
        s = summarize(np.array(self.rows["n"], dtype=float) * self.h_s, self._norms(), self.ss_start_s)
        return (f"t = {self.k * self.h_s:8.2f} s / {self.scenario.duration_s:g} s   "
                f"rms |pos err| {s['rms_pos_m']:.4g} m   rms |att err| "
                f"{s['rms_att_rad']:.4g} rad   rms |nu err| {s['rms_nu_err']:.4g}")

    def metrics(self) -> dict:
        """The metrics of the samples taken, with the keys of simulate(...).metrics."""
        t = np.array(self.rows["n"], dtype=float) * self.h_s
        wall = time.perf_counter() - (self.wall_first or self.wall_start)
        return {
            "design": self.design,
            "path": self.scenario.path,
            "h_s": self.h_s,
            "duration_s": self.scenario.duration_s,
            "seed": self.scenario.seed,
            "noise": "on" if self.scenario.noise else "off",
            "noise_scale": self.scenario.noise_scale,
            "mass_events": self.scenario.mass_events,
            "bounded": self.diverged_at is None,
            "diverged_at_s": self.diverged_at,
            "ss_start_s": self.ss_start_s,
            **summarize(t, self._norms(), self.ss_start_s),
            "steps": self.k,
            "wall_time_s": wall,
            "real_time_factor": (self.k * self.h_s / wall) if wall > 0 else float("inf"),
            "saturated_samples": self.saturated_samples,
            "tau2_branch_counts": {b: self.branches.count(b)
                                   for b in sorted(set(self.branches))},
            **self.realtime_figures(),
        }

    def realtime_figures(self) -> dict:
        """Real time: {"realtime": the plant's late count (by cause), the late fraction and
        the wrench latency figures, ms, from its final /diagnostics (its latest one, with
        from_final_status false, when the run ended before the plant finished)}; else {}."""
        plant = self.final or self.plant_status
        if self.mode != "realtime" or plant is None:
            return {}
        steps = int(plant["sample"]) if self.final is None else int(plant["steps"])
        late = int(plant["late_wrenches"])
        out = {"from_final_status": self.final is not None, "late_wrenches": late,
               "plant_steps": steps, "late_fraction": late / steps if steps else 0.0}
        out.update({k: int(plant[k]) for k in LATE_CAUSES if k in plant})
        out["wrench_latency_samples"] = int(plant["wrench_latency_samples"])
        out.update({f"wrench_latency_{q}_ms": float(plant[f"wrench_latency_{q}_ms"])
                    for q in ("p50", "p99", "max")})
        out["wrench_latency_worst"] = plant.get("wrench_latency_worst", "")
        return {"realtime": out}

    def write_timeseries(self, path) -> bool:
        """timeseries.csv of the samples taken, in rov-sim run's layout (io/run_files): the
        true state at t_n, the reference, the errors, the wrench as published (NaN where
        none was recorded) and |U_i|, then the internals columns (INTERNALS: Q, delta_Q_pred,
        the law's wrench before saturation; NaN for an unanswered sample). False (nothing
        written) before the first sample."""
        rows = self.rows
        if not rows["n"]:
            return False
        n_blocks = max((len(u) for u in rows["U_norms"] if u is not None), default=0)
        names = [name for _, group in INTERNALS for name in group]

        def filled(values, width):
            if width == 0:  # no controller state came (e.g. a failsafe before its first)
                return np.empty((len(values), 0))
            return np.array([np.full(width, np.nan) if v is None else v for v in values],
                            dtype=float).reshape(-1, width)

        internals = filled(rows["internals"], len(names))
        no_wrench = np.full(6, np.nan)
        write_timeseries_table(
            path, np.array(rows["n"]) * self.h_s, np.array(rows["eta"]), np.array(rows["nu"]),
            np.array(rows["eta_r"]), np.array(rows["eta_err"]), np.array(rows["nu_err"]),
            np.array(rows["nu_vr"]), np.array([self.wrench.get(n, no_wrench) for n in rows["n"]]),
            filled(rows["U_norms"], n_blocks),
            extra={name: internals[:, i] for i, name in enumerate(names)})
        return True

    def write_wrench_csv(self, path) -> None:
        """n, t_s and tau X..N of every wrench recorded, as published."""
        ns = sorted(self.wrench)
        rows = np.array([[n, n * self.h_s, *self.wrench[n]] for n in ns]).reshape(-1, 8)
        np.savetxt(path, rows, fmt="%.17g", delimiter=",",
                   header="n,t_s,X_N,Y_N,Z_N,K_Nm,M_Nm,N_Nm", comments="")
