"""Path-tracking metrics of a run (docs/equations.md §3, Simulation and metrics), on true
states sampled at t_n."""
import numpy as np

# A run is bounded while every value is finite and every error norm stays below this.
BOUNDED_LIMIT = 100.0
ERROR_NAMES = ("pos_m", "att_rad", "nu_err", "nu_vr_err")


def error_norms(eta_err: np.ndarray, nu_err: np.ndarray, nu_minus_v_r: np.ndarray) -> dict:
    """Per-sample norms (N,): |eta~[0:3]| m, |eta~[3:6]| rad, |nu~| and |nu - v_r|.

    eta_err (N, 6) with wrapped angles; nu_err, nu_minus_v_r (N, 6) body frame FRD.
    """
    return {
        "pos_m": np.linalg.norm(eta_err[:, :3], axis=1),
        "att_rad": np.linalg.norm(eta_err[:, 3:], axis=1),
        "nu_err": np.linalg.norm(nu_err, axis=1),
        "nu_vr_err": np.linalg.norm(nu_minus_v_r, axis=1),
    }


def is_bounded(*arrays) -> bool:
    """True when every value is finite and every error norm stays below BOUNDED_LIMIT."""
    return all(bool(np.all(np.isfinite(a))) and bool(np.all(np.abs(a) < BOUNDED_LIMIT))
               for a in arrays)


def bounded_rows(*arrays) -> np.ndarray:
    """(N,) bool: is_bounded of row n of every (N, k) array, for each n."""
    # |NaN| < limit and |inf| < limit are False, so the comparison alone is the test.
    return np.logical_and.reduce([np.all(np.abs(a) < BOUNDED_LIMIT, axis=1) for a in arrays])


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def _max(x: np.ndarray) -> float:
    return float(np.max(x)) if x.size else float("nan")


def summarize(t_s: np.ndarray, norms: dict, ss_start_s: float) -> dict:
    """RMS and max of each norm over the run and, prefixed ss_, over t >= ss_start_s.

    A window with no samples gives NaN (written as null in JSON).
    """
    steady = t_s >= ss_start_s
    out = {}
    for prefix, mask in (("", slice(None)), ("ss_", steady)):
        for name, values in norms.items():
            out[f"{prefix}rms_{name}"] = _rms(values[mask])
            out[f"{prefix}max_{name}"] = _max(values[mask])
    return out
