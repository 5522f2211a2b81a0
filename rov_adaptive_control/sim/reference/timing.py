"""Timing laws of the reference paths.

The along-path distance s(t) and the quintic smoothstep S(x) are the ones of
docs/equations.md §3, The paper mission. Times in s, distances in m.
Each law has a scalar form and an array form (..._many) that gives the same numbers.
"""
import numpy as np

from rov_adaptive_control.sim.reference.base import scalar_map


def ramp_distance(t_s: float, U_mps: float, T_r_s: float) -> float:
    """Along-path distance s(t) in m, starting at rest and reaching speed U at T_r (note).

    s = U T_r (x^3 - x^4/2) with x = t/T_r for t < T_r, then U T_r/2 + U (t - T_r).
    Before the start (t <= 0) the vehicle waits at the start: s = 0.
    """
    if t_s <= 0.0:
        return 0.0
    if t_s < T_r_s:
        x = t_s / T_r_s
        return U_mps * T_r_s * (x ** 3 - 0.5 * x ** 4)
    return 0.5 * U_mps * T_r_s + U_mps * (t_s - T_r_s)


def ramp_speed(t_s: float, U_mps: float, T_r_s: float) -> float:
    """ds/dt in m/s of ramp_distance: U (3x^2 - 2x^3) for 0 < t < T_r, 0 before, U after."""
    if t_s <= 0.0:
        return 0.0
    if t_s < T_r_s:
        x = t_s / T_r_s
        return U_mps * (3.0 * x ** 2 - 2.0 * x ** 3)
    return U_mps


def ramp_time_at_distance(s_m: float, U_mps: float, T_r_s: float) -> float:
    """The time in s at which ramp_distance reaches s_m >= 0 (its inverse).

    On the ramp s(t) is strictly increasing, so bisection converges to machine precision.
    """
    if not s_m >= 0.0:
        raise ValueError(f"s_m must be >= 0, got {s_m!r}")
    if s_m >= 0.5 * U_mps * T_r_s:
        return T_r_s + (s_m - 0.5 * U_mps * T_r_s) / U_mps
    lo, hi = 0.0, T_r_s
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ramp_distance(mid, U_mps, T_r_s) < s_m else (lo, mid)
    return 0.5 * (lo + hi)


def _unit_interval(x: float) -> float:
    # min/max on a float: np.clip costs microseconds per scalar, and paths call this per sample.
    return min(max(float(x), 0.0), 1.0)


def smoothstep(x: float) -> float:
    """Quintic smoothstep S(x) = x^3 (10 - 15x + 6x^2) with x clipped to [0, 1] (note, 'Dives').

    S and its first two derivatives are 0 at x = 0 and S' = S'' = 0 at x = 1, so a motion
    timed by S starts and ends at rest with continuous acceleration. Dimensionless.
    """
    x = _unit_interval(x)
    return x ** 3 * (10.0 - 15.0 * x + 6.0 * x ** 2)


def smoothstep_derivative(x: float) -> float:
    """dS/dx = 30 x^2 (1 - x)^2 on [0, 1]; 0 outside, where S is constant."""
    # Clipping is exact here: the polynomial vanishes at both ends of [0, 1].
    x = _unit_interval(x)
    return 30.0 * x ** 2 * (1.0 - x) ** 2


def ramp_distance_many(t_s: np.ndarray, U_mps: float, T_r_s: float) -> np.ndarray:
    """ramp_distance at every time of t_s (N,), m: equal to it element by element.

    After the ramp the formula is +, -, * only, identical in numpy; on it (a few samples)
    the scalar law itself runs, since numpy's power may round x^3 differently from libm.
    """
    t_s = np.asarray(t_s, dtype=float)
    out = 0.5 * U_mps * T_r_s + U_mps * (t_s - T_r_s)
    ramp = t_s < T_r_s
    out[ramp] = [ramp_distance(t, U_mps, T_r_s) for t in t_s[ramp].tolist()]
    return out


def ramp_speed_many(t_s: np.ndarray, U_mps: float, T_r_s: float) -> np.ndarray:
    """ramp_speed at every time of t_s (N,), m/s: equal to it element by element."""
    t_s = np.asarray(t_s, dtype=float)
    out = np.full(t_s.shape, float(U_mps))
    ramp = t_s < T_r_s
    out[ramp] = [ramp_speed(t, U_mps, T_r_s) for t in t_s[ramp].tolist()]
    return out


def _inside_unit_interval(x: np.ndarray) -> np.ndarray:
    # NaN counts as inside, so that the scalar law gives it its NaN.
    return ~((x <= 0.0) | (x >= 1.0))


def smoothstep_many(x: np.ndarray) -> np.ndarray:
    """smoothstep at every element of x (N,): equal to it element by element.

    Clipped, S is exactly 0 below the interval and exactly 1 above it (1 (10 - 15 + 6));
    inside, the scalar law runs (libm's power, see ramp_distance_many).
    """
    x = np.asarray(x, dtype=float)
    out = np.where(x >= 1.0, 1.0, 0.0)
    inside = _inside_unit_interval(x)
    out[inside] = scalar_map(smoothstep, x[inside])
    return out


def smoothstep_derivative_many(x: np.ndarray) -> np.ndarray:
    """smoothstep_derivative at every element of x (N,): exactly 0 outside (0, 1)."""
    x = np.asarray(x, dtype=float)
    out = np.zeros(x.shape)
    inside = _inside_unit_interval(x)
    out[inside] = scalar_map(smoothstep_derivative, x[inside])
    return out
