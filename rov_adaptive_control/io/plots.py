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


WRENCH_LABELS = ("X [N]", "Y [N]", "Z [N]", "K [N m]", "M [N m]", "N [N m]")


def wrench_figure(path: Path, t_s, tau, event_times_s=(), title="Control wrench tau") -> None:
    """The commanded wrench: t_s (N,) s; tau (N, 6) in base_link_frd, N and N m."""
    per_dof_figure(Path(path), title, WRENCH_LABELS, {"tau": (np.asarray(t_s), np.asarray(tau))},
                   event_times_s)


def estimate_norms_figure(path: Path, t_s, U_norms, event_times_s=()) -> None:
    """Frobenius norms |U_i| of the adaptive estimates, one line per block; t_s (N,) s,
    U_norms (N, n_blocks) (15 for DAC, 16 for DAAC). A log scale, since the blocks differ by
    orders of magnitude."""
    t_s, U_norms = np.asarray(t_s), np.asarray(U_norms)
    fig, ax = plt.subplots(figsize=(9, 5))
    for i in range(U_norms.shape[1]):
        ax.plot(t_s, U_norms[:, i], linewidth=0.9, color=plt.cm.tab20(i % 20),
                label=f"|U_{i + 1}|")
    if np.any(U_norms > 0):
        ax.set_yscale("symlog", linthresh=max(1e-6, float(np.min(U_norms[U_norms > 0]))))
    _mark_events(ax, [t for t in event_times_s if len(t_s) and t <= t_s[-1]])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|U_i| (Frobenius)")
    ax.grid(True, linewidth=0.3)
    ax.legend(loc="upper left", fontsize=7, ncol=4)
    ax.set_title("Norms of the adaptive estimates")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def path_3d_figure(path: Path, t_s, eta, eta_r, event_times_s=()) -> None:
    """The vehicle's path against the reference in 3-D, earth frame NED (m; z down, drawn
    down); eta, eta_r (N, 6), positions in columns 0..2. The vehicle's position at each
    mass change (the sample nearest the event time) is marked."""
    t_s, eta, eta_r = np.asarray(t_s), np.asarray(eta), np.asarray(eta_r)
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    # the reference on top: when tracking is tight it would vanish under the vehicle's path
    ax.plot(eta[:, 0], eta[:, 1], eta[:, 2], linewidth=2.0, label="vehicle eta")
    ax.plot(eta_r[:, 0], eta_r[:, 1], eta_r[:, 2], "--", color="0.15", linewidth=0.9,
            label="reference eta_r")
    shown = [t for t in event_times_s if len(t_s) and t <= t_s[-1]]
    for k, t in enumerate(shown):
        i = int(np.argmin(np.abs(t_s - t)))
        ax.scatter(*eta[i, :3], color="red", s=40, depthshade=False,
                   label="mass change" if k == 0 else None)
        ax.text(*eta[i, :3], f" t = {t:g} s", fontsize=8)
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("z (down) [m]")
    ax.invert_zaxis()   # NED: depth grows downwards on the page
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Path in the earth frame (NED)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_figures(out_dir: Path, run: dict, event_times_s=(), label: str = "run") -> list:
    """Every figure of one run, offline or recorded: path and rate errors, wrench, estimate
    norms, 3-D path. run holds t_s (N,), eta, eta_r, eta_err, nu_minus_v_r, tau (N, 6) and
    U_norms (N, n_blocks); returns the written paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = path_error_figures(out_dir, {label: run}, event_times_s)
    for name, draw in (
            ("wrench.png", lambda p: wrench_figure(p, run["t_s"], run["tau"], event_times_s)),
            ("estimate_norms.png",
             lambda p: estimate_norms_figure(p, run["t_s"], run["U_norms"], event_times_s)),
            ("path_3d.png",
             lambda p: path_3d_figure(p, run["t_s"], run["eta"], run["eta_r"], event_times_s))):
        draw(out_dir / name)
        written.append(out_dir / name)
    return written
