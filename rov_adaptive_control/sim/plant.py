"""The sampled plant: Fossen's model integrated over each sample with the wrench held (ZOH).

The true state (eta, nu) is only ever changed by `step`; `measure` adds noise to copies.
Each sample runs integrators.rk4_sample (RK4 of model.fossen.state_derivative, or of
state_derivative_quaternion when the attitude is integrated as a unit quaternion) per run of
substeps at one mass configuration, in the ocean current of sim.current (linear in t over
the sample, between its values at t_n and t_(n+1)).
"""
import bisect
import functools

import numpy as np

from rov_adaptive_control import compilation
from rov_adaptive_control.finite import all_finite
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.kinematics import (euler_to_quaternion, gimbal_lock_error,
                                                   quaternion_to_euler, wrap)
from rov_adaptive_control.model.thrusters import applied_over_sample
from rov_adaptive_control.model.vehicle import ATTITUDES, PlantParams
from rov_adaptive_control.sim.current import CurrentParams, OceanCurrent
from rov_adaptive_control.sim.integrators import rk4_sample

# Run as Python (numba disabled) the kernel computes on numpy scalars, which warn where the
# compiled kernel silently gives inf or NaN (a diverging run); both stay silent (compiled, no
# context is entered: None).
_QUIET_FLOATS = (None if compilation.ENABLED else
                 functools.partial(np.errstate, over="ignore", invalid="ignore", divide="ignore"))

# A substep whose start lies within this fraction of h before an event time counts as
# having reached it, so that t = n h rounding cannot move an event by a whole substep.
EVENT_TIME_TOLERANCE = 1e-9


# Exit code of plant_sim (and of rov-mission) when StateLost ends the run.
EXIT_STATE_LOST = 6


class StateLost(ValueError):
    """The plant cannot integrate its state past t_s: a stage's pitch reached the gimbal-lock
    margin of +-90 deg (the Euler-angle kinematics T is singular there) or the state became
    non-finite. The true state is left at the last sample that integrated."""

    def __init__(self, t_s: float, reason: str):
        super().__init__(f"vehicle state lost in the sample from t = {t_s:.3f} s: {reason}")
        self.t_s = t_s


class PlantSimulator:
    """The case study's ROV sampled at h_s.

    eta0, nu0 : (6,) initial true pose (NED, m and rad) and body velocity (FRD).
    seed : seed of numpy.random.default_rng for the measurement noise (and, in its own
    stream, of the ocean current's draws, sim.current).
    current : the ocean current (default none). attitude : how the attitude is integrated,
    "euler" (zyx Euler angles: eta itself, refused at theta = +-pi/2: StateLost)
    or "quaternion" (a unit quaternion q, renormalised after every substep, defined at every
    attitude; eta's angles are then those of q, phi and psi kept continuous from sample to
    sample); None: the vehicle's default_attitude.
    """

    def __init__(self, params: PlantParams, h_s: float, eta0, nu0=None, t0_s: float = 0.0,
                 seed: int = 0, current: CurrentParams = CurrentParams(),
                 attitude: str = None):
        params.validate()
        if not np.isfinite(h_s) or h_s <= 0.0:
            raise ValueError(f"h_s must be finite and > 0, got {h_s!r}")
        attitude = params.vehicle.default_attitude if attitude is None else attitude
        if attitude not in ATTITUDES:
            raise ValueError(f"attitude must be one of {ATTITUDES}, got {attitude!r}")
        self.attitude = attitude
        self.current = OceanCurrent(current, h_s, seed)
        # Without a current the kernels get zeros (writable, as the arrays numba was
        # compiled for) and no per-sample arithmetic on them.
        self._current_on = current.enabled
        self._no_current = np.zeros(3)
        self.params = params
        self.h_s = float(h_s)
        self.t0_s = float(t0_s)
        self._events = sorted(params.mass_events, key=lambda e: e.t_s)
        # Where each event takes effect, for configuration_index's bisection.
        self._event_starts_s = [event.t_s - EVENT_TIME_TOLERANCE * self.h_s
                                for event in self._events]
        self._configurations = self._mass_configurations()
        self._terms = [body.terms for body in self._configurations]
        self._rng = np.random.default_rng(seed)
        self.n = 0
        self.eta = np.array(eta0, dtype=float)
        self.nu = np.zeros(6) if nu0 is None else np.array(nu0, dtype=float)
        # [eta, nu] (12,) of the last Euler-angle step, of which eta and nu are views (the
        # next step starts from it without concatenating them again); None before.
        self._x = None
        # The unit quaternion [w, x, y, z] of the attitude (the integrated state when
        # attitude == "quaternion"; else None).
        self.q = euler_to_quaternion(*self.eta[3:6]) if attitude == "quaternion" else None
        self._applied_events = 0
        # the wrench applied over the last sample, N and N m (FRD)
        self.applied_wrench = np.zeros(6)
        thrusters = params.thrusters
        if thrusters is not None:   # their forces at t_n, N, and what makes them
            self.f = np.zeros(thrusters.count)
            self._T = thrusters.configuration_matrix()
            self._f_min, self._f_max = thrusters.f_min_N, thrusters.f_max_N
            self._time_constants = thrusters.time_constants_s
            self._failures = [(thrusters.names.index(name), t_s)
                              for name, t_s in params.thruster_failures]

    def _mass_configurations(self) -> list:
        vehicle = self.params.vehicle
        M_b = np.asarray(vehicle.M_b, dtype=float)
        M_a = np.asarray(vehicle.M_a, dtype=float)
        configurations = [RigidBody.from_params(vehicle, M_b, M_a)]
        for event in self._events:
            M_b = M_b + np.asarray(event.delta_M_b)
            M_a = M_a + np.asarray(event.delta_M_a)
            if np.any(M_b + M_a <= 0.0):
                raise ValueError(f"mass event {event.name!r} makes M_b + M_a non-positive")
            configurations.append(RigidBody.from_params(vehicle, M_b, M_a))
        return configurations

    @property
    def t_s(self) -> float:
        """Time of the current sample, t_n = t0 + n h, s."""
        return self.t0_s + self.n * self.h_s

    def configuration_index(self, t_s: float) -> int:
        """How many mass events have happened by t_s (0 = nominal masses): those with
        t_s >= event.t_s - EVENT_TIME_TOLERANCE h (events sorted by time)."""
        return bisect.bisect_right(self._event_starts_s, t_s)

    def _substep_runs(self, t_n: float, dt: float, substeps: int) -> list:
        """[(configuration index, number of substeps), ...] over the sample, in order.

        Substep k starts at t_n + k dt and uses the masses in force then. The index is
        monotonic in t, so equal indices at the first and last starts mean one run: the
        usual case, checked with one look-up and the next event's start instead of a look-up
        per substep.
        """
        starts = self._event_starts_s
        first = bisect.bisect_right(starts, t_n)      # configuration_index(t_n)
        if first == len(starts) or t_n + (substeps - 1) * dt < starts[first]:
            return ((first, substeps),)     # no event starts before the last substep's start
        runs = []
        for k in range(substeps):
            index = self.configuration_index(t_n + k * dt)
            if runs and runs[-1][0] == index:
                runs[-1] = (index, runs[-1][1] + 1)
            else:
                runs.append((index, 1))
        return runs

    def rigid_body(self, t_s: float = None) -> RigidBody:
        """The vehicle's matrices in force at t_s (default: now)."""
        return self._configurations[self.configuration_index(self.t_s if t_s is None else t_s)]

    def measure(self) -> tuple:
        """(eta_m, nu_m) (6,) each: the true state plus this sample's noise draws.

        With noise on, draws 6 standard normals for eta, then 6 for nu (docs/equations.md,
        'Simulation and metrics').
        """
        noise = self.params.noise
        if not noise.enabled:
            return self.eta.copy(), self.nu.copy()
        eta_m = self.eta + np.asarray(noise.sigma_eta) * self._rng.standard_normal(6)
        nu_m = self.nu + np.asarray(noise.sigma_nu) * self._rng.standard_normal(6)
        return eta_m, nu_m

    def step(self, tau: np.ndarray) -> list:
        """Integrate from t_n to t_(n+1) with tau (6,) N and N m held, and return the names
        of the mass events that took effect during the sample.

        Each RK4 substep uses the masses in force at its start time (docs/equations.md,
        'Vehicle', after the table). Raises StateLost (the state unchanged) when the sample
        cannot be integrated: gimbal lock at a stage or a non-finite result.
        """
        tau = np.ascontiguousarray(tau, dtype=float)
        if tau.shape != (6,) or not all_finite(tau):
            raise ValueError(f"tau must be a finite (6,) wrench, got {tau!r}")
        self.applied_wrench = tau
        substeps = self.params.substeps
        dt = self.h_s / substeps
        t_n = self.t_s
        quaternion = self.q is not None
        x = self._x
        if quaternion or x is None or self.eta.base is not x or self.nu.base is not x:
            x = np.concatenate([self.eta[:3], self.q, self.nu] if quaternion
                               else [self.eta, self.nu])
        if self._current_on:
            v_c = self.current.value.copy()
            v_c_dot = (self.current.advance() - v_c) / self.h_s
        else:
            v_c = v_c_dot = self._no_current
        before = self._applied_events
        done = 0
        for index, count in self._substep_runs(t_n, dt, substeps):
            self._applied_events = max(self._applied_events, index)
            x_next = np.empty(x.shape[0])
            arguments = (x, tau, v_c + (done * dt) * v_c_dot if done else v_c, v_c_dot,
                         *self._terms[index], dt, count, x_next)
            if _QUIET_FLOATS is None:
                ok = rk4_sample(*arguments)
            else:
                with _QUIET_FLOATS():
                    ok = rk4_sample(*arguments)
            if not ok:
                raise StateLost(t_n, str(gimbal_lock_error(float(x_next[4]))))
            x = x_next
            done += count
        if not all_finite(x):
            raise StateLost(t_n, f"the integrated state is not finite: {x.tolist()}")
        if quaternion:
            self.q, self.nu = x[3:7], x[7:]
            self.eta = np.concatenate([x[:3],
                                       self._continuous_angles(quaternion_to_euler(self.q))])
        else:   # eta and nu are views of the integrated state, the next sample's start
            self._x = x
            self.eta, self.nu = x[:6], x[6:]
        self.n += 1
        return [event.name for event in self._events[before:self._applied_events]]

    def failed_thrusters(self, t_s: float = None) -> np.ndarray:
        """(n,) bool: the thrusters failed by t_s (default: now), PlantParams.thruster_failures."""
        t_s = self.t_s if t_s is None else t_s
        tolerance = EVENT_TIME_TOLERANCE * self.h_s
        failed = np.zeros(self.f.shape[0], dtype=bool)
        for j, t_fail in self._failures:
            failed[j] |= t_s >= t_fail - tolerance
        return failed

    def step_forces(self, f_command) -> list:
        """Integrate from t_n to t_(n+1) with the thruster force commands f_command (n,), N,
        held over the sample; return the mass events as step does.

        Each command is clipped to its thruster's limits (zero for a failed thruster, whose
        force is forced to zero), each force follows its command through the first-order lag
        of its time constant, exactly (model/thrusters.applied_over_sample), and the wrench
        applied over the sample is T times the forces' mean over it (applied_wrench, held
        over the sample as step holds a wrench: the thrust within a sample is held at its
        mean). self.f is then the forces at t_(n+1).
        """
        if self.params.thrusters is None:
            raise ValueError("this plant has no thrusters: give it wrenches (step)")
        c = np.asarray(f_command, dtype=float)
        if c.shape != self.f.shape or not np.all(np.isfinite(c)):
            raise ValueError(f"f_command must be {self.f.shape[0]} finite forces, got {c!r}")
        wrench, _, end = applied_over_sample(c, self.f, self._f_min, self._f_max,
                                             self.failed_thrusters(), self._time_constants,
                                             self.h_s, self._T)
        events = self.step(wrench)
        self.f = end
        return events

    def _continuous_angles(self, angles: np.ndarray) -> np.ndarray:
        """The zyx angles [phi, theta, psi] of q with phi and psi moved by whole turns to lie
        within pi of the previous sample's (continuous, as integrated Euler angles are)."""
        angles = np.array(angles, dtype=float)
        for i in (0, 2):
            previous = float(self.eta[3 + i])
            angles[i] = previous + wrap(float(angles[i]) - previous)
        return angles
