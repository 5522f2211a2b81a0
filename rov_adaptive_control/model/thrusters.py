"""A vehicle's thrusters: where they push, how hard they can, how fast they follow.

Thruster j at r_j (m, body frame FRD, from the body origin) pushes with force f_j (N) along
its unit direction d_j: the body wrench is tau = T f, with the thruster configuration
matrix T (6, n) whose column j is [d_j; r_j x d_j] (Fossen 2011, eq. 12.248, the columns
of T for fixed thrusters). Each force lies in [f_min_j, f_max_j] (f_min_j <= 0 <= f_max_j,
a thruster may push harder one way than the other) and follows its command through a
first-order lag of time constant time_constant_s.
"""
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.compilation import kernel

# How far a direction's norm may be from 1.
UNIT_TOLERANCE = 1e-6


def capped(limit, wrench_bound=None) -> tuple:
    """limit (6,) with each element at most wrench_bound (6,), the largest |tau_i| the
    thrusters give (ThrusterSet.wrench_bound), N and N m; limit itself without a bound (a
    vehicle without thrusters). The controller's tau_max and the plant's wrench_limit."""
    values = tuple(float(v) for v in limit)
    if wrench_bound is None:
        return values
    return tuple(min(v, float(b)) for v, b in zip(values, wrench_bound))


@dataclass(frozen=True)
class Thruster:
    """One fixed thruster. position_m, direction : (3,) body frame (FRD); f_min_N <= 0 <=
    f_max_N, N; time_constant_s >= 0 (0: the force follows its command at once)."""
    name: str
    position_m: tuple
    direction: tuple
    f_min_N: float
    f_max_N: float
    time_constant_s: float = 0.0


@dataclass(frozen=True, eq=False)
class ThrusterSet:
    """The thrusters of a vehicle, in the order of the force vector f (n,)."""
    thrusters: tuple

    @property
    def names(self) -> tuple:
        return tuple(t.name for t in self.thrusters)

    @property
    def count(self) -> int:
        return len(self.thrusters)

    def configuration_matrix(self) -> np.ndarray:
        """T (6, n): tau = T f; column j = [d_j; r_j x d_j] (N per N; m for the moments)."""
        T = np.zeros((6, self.count))
        for j, t in enumerate(self.thrusters):
            d = np.asarray(t.direction, dtype=float)
            T[:3, j] = d
            T[3:, j] = np.cross(np.asarray(t.position_m, dtype=float), d)
        return T

    @property
    def f_min_N(self) -> np.ndarray:
        return np.array([t.f_min_N for t in self.thrusters], dtype=float)

    @property
    def f_max_N(self) -> np.ndarray:
        return np.array([t.f_max_N for t in self.thrusters], dtype=float)

    @property
    def time_constants_s(self) -> np.ndarray:
        return np.array([t.time_constant_s for t in self.thrusters], dtype=float)

    def wrench_bound(self) -> np.ndarray:
        """tau_max (6,): tau_max_i = max |(T f)_i| over f_min <= f <= f_max, N and N m.

        Per axis a linear program over a box: (T f)_i = sum_j T_ij f_j is largest with each
        f_j at the end of its interval that makes T_ij f_j largest, smallest with the other
        end, so max_i = sum_j max(T_ij f_min_j, T_ij f_max_j), min_i = sum_j min(...), and
        tau_max_i = max(max_i, -min_i). With symmetric limits |f_j| <= F_j this is
        sum_j |T_ij| F_j.
        """
        T = self.configuration_matrix()
        low, high = T * self.f_min_N, T * self.f_max_N
        return np.maximum(np.maximum(low, high).sum(axis=1), -np.minimum(low, high).sum(axis=1))


def lag_over_sample(f_start, f_command, time_constants_s, h_s: float) -> tuple:
    """(mean (n,), end (n,)) of the thruster forces over a sample of h_s seconds: the exact
    first-order response f(t) = c + (f_start - c) exp(-t / tc) to the command c held over
    the sample, its mean over [0, h_s] and its value at h_s, N. f_start, f_command,
    time_constants_s : (n,) float arrays. A time constant tc = 0 is a thruster that follows
    at once (mean = end = c). The plant applies T mean over the sample (sim/plant.py); the
    allocation's failure detection predicts the same (control/allocation.py).
    """
    n = f_start.shape[0]
    mean = np.empty(n)
    end = np.empty(n)
    for j in range(n):
        c = f_command[j]
        tc = time_constants_s[j]
        if tc > 0.0:
            decay = np.exp(-h_s / tc)
            mean[j] = c + (f_start[j] - c) * (tc / h_s * (1.0 - decay))
            end[j] = c + (f_start[j] - c) * decay
        else:
            mean[j] = c
            end[j] = c
    return mean, end


def applied_over_sample(f_command, f_start, f_min, f_max, failed, time_constants_s, h_s: float,
                        T) -> tuple:
    """(wrench (6,), mean (n,), end (n,)): what thrusters that start the sample at the forces
    f_start (n,), N, give over h_s seconds on the commands f_command (n,), N: each command
    clipped to [f_min, f_max] (n,), zero for a failed thruster (failed (n,) bool, whose force
    is zero from the start), the forces through the lag (lag_over_sample), and the wrench
    T mean (T (6, n), N and N m) held over the sample. The plant applies it
    (sim/plant.PlantSimulator.step_forces); the failure detection predicts it
    (control/allocation.FailureDetector)."""
    n = f_command.shape[0]
    c = np.empty(n)
    start = np.empty(n)
    for j in range(n):
        c[j] = 0.0 if failed[j] else min(max(f_command[j], f_min[j]), f_max[j])
        start[j] = 0.0 if failed[j] else f_start[j]
    mean, end = lag_over_sample(start, c, time_constants_s, h_s)
    wrench = np.zeros(6)
    for i in range(6):
        total = 0.0
        for j in range(n):
            total += T[i, j] * mean[j]
        wrench[i] = total
    return wrench, mean, end


lag_over_sample = kernel(lag_over_sample)
applied_over_sample = kernel(applied_over_sample)
