"""Figures of path-tracking runs, the analogues of the paper's Figs. 3 and 4.

Every function takes plain arrays, so that offline runs and recordings share them.
"""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on a vehicle or in CI
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

POSE_LABELS = ("x~ [m]", "y~ [m]", "z~ [m]", "phi~ [rad]", "theta~ [rad]", "psi~ [rad]")
RATE_LABELS = ("u - u_r [m/s]", "v - v_r [m/s]", "w - w_r [m/s]", "p - p_r [rad/s]",
               "q - q_r [rad/s]", "r - r_r [rad/s]")


def _mark_events(ax, event_times_s):
    for k, t in enumerate(event_times_s):
        ax.axvline(t, color="0.4", linestyle="--", linewidth=0.8,
                   label="mass change" if k == 0 else None)


def per_dof_figure(path: Path, title: str, labels, series: dict, event_times_s=()) -> None:
    """Six stacked panels, one per DOF; series maps a legend label to (t (N,), values (N, 6))."""
    fig, axes = plt.subplots(6, 1, sharex=True, figsize=(9, 11))
    for label, (t, values) in series.items():
        for i, ax in enumerate(axes):
            ax.plot(t, values[:, i], linewidth=0.9, label=label)
    t_end = max(float(t[-1]) for t, _ in series.values() if len(t))
    shown_events = [t for t in event_times_s if t <= t_end]
    for i, ax in enumerate(axes):
        ax.set_ylabel(labels[i])
        ax.grid(True, linewidth=0.3)
        _mark_events(ax, shown_events)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def path_error_figures(out_dir: Path, runs: dict, event_times_s=(), prefix: str = "") -> list:
    """Geometric (Fig. 3) and rate (Fig. 4) path errors of one or more runs.

    runs maps a label (e.g. the design) to a dict with t_s (N,), eta_err (N, 6) and
    nu_minus_v_r (N, 6). Returns the written paths.
    """
    written = []
    for name, key, labels, title in (
            ("path_errors.png", "eta_err", POSE_LABELS, "Geometric path errors eta - eta_r"),
            ("rate_errors.png", "nu_minus_v_r", RATE_LABELS, "Rate path errors nu - v_r")):
        target = Path(out_dir) / f"{prefix}{name}"
        per_dof_figure(target, title, labels,
                       {label: (run["t_s"], run[key]) for label, run in runs.items()},
                       event_times_s)
        written.append(target)
    return written


def run_arrays(result) -> dict:
    """The arrays path_error_figures needs, from a SimulationResult."""
    return {"t_s": result.t_s, "eta_err": result.eta_err, "nu_minus_v_r": result.nu - result.v_r}
