"""Explicit Runge-Kutta integration of x_dot = f(t, x)."""
import numpy as np


def rk4_step(f, t_s: float, x: np.ndarray, dt_s: float) -> np.ndarray:
    """One classical 4th-order Runge-Kutta step of x_dot = f(t, x) from t_s over dt_s."""
    k1 = f(t_s, x)
    k2 = f(t_s + 0.5 * dt_s, x + 0.5 * dt_s * k1)
    k3 = f(t_s + 0.5 * dt_s, x + 0.5 * dt_s * k2)
    k4 = f(t_s + dt_s, x + dt_s * k3)
    return x + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
