"""Figures of the experiments (matplotlib, PNG): stability maps, h sweep, distributions."""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rov_adaptive_control.experiments.sweep import ADAPTIVE_DESIGNS, bounded_map  # noqa: E402


def _finish_pair(fig, top, bottom, path: Path) -> Path:
    """Grid both axes, legend on the top one, write the PNG, close the figure."""
    for ax in (top, bottom):
        ax.grid(True, linewidth=0.3)
    top.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def stability_maps(path: Path, summary: list, h_s: float, noise: str, kp_multiples,
                   kv_multiples) -> Path:
    """DAC and DAAC side by side: bounded fraction over K_p = a/h (x) and K_v = b M_lower/h
    (y), with the (42)-(43) boundary a = 2, b = 2 dashed."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), sharey=True)
    for ax, design in zip(axes, ADAPTIVE_DESIGNS):
        values = bounded_map(summary, design, h_s, noise, kp_multiples, kv_multiples)
        image = ax.imshow(values, origin="lower", cmap="RdYlGn", vmin=0.0, vmax=1.0,
                          aspect="auto")
        ax.set_xticks(range(len(kp_multiples)), [f"{a:g}" for a in kp_multiples])
        ax.set_yticks(range(len(kv_multiples)), [f"{b:g}" for b in kv_multiples])
        for (i, j), v in np.ndenumerate(values):
            ax.text(j, i, "" if np.isnan(v) else f"{v:.2g}", ha="center", va="center",
                    fontsize=8)
        # Cell index where the multiple crosses 2, for the (42)-(43) boundary.
        for axis_values, draw in ((kp_multiples, ax.axvline), (kv_multiples, ax.axhline)):
            below = sum(1 for m in axis_values if m < 2.0)
            if 0 < below < len(axis_values):
                draw(below - 0.5, color="k", linestyle="--", linewidth=1.2)
        ax.set_title(f"{design}: bounded fraction")
        ax.set_xlabel("K_p h (multiple of I/h)")
    axes[0].set_ylabel("K_v h (multiple of M_lower/h)")
    fig.colorbar(image, ax=axes, shrink=0.85)
    fig.suptitle(f"Stability regions, h = {h_s:g} s, noise {noise} (dashed: (42)-(43))")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def h_sweep_figure(path: Path, summary: list) -> Path:
    """RMS position error vs h per design and gain choice; bounded fraction below."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for (choice, design, noise) in dict.fromkeys((s["choice"], s["design"], s["noise"])
                                                 for s in summary):
        cells = [s for s in summary
                 if (s["choice"], s["design"], s["noise"]) == (choice, design, noise)]
        h = [s["h_s"] for s in cells]
        label = f"{design} {choice} noise {noise}"
        style = "-" if design == "DAC" else "--"
        top.plot(h, [s["rms_pos_m"] for s in cells], style, marker="o", label=label)
        bottom.plot(h, [s["bounded_fraction"] for s in cells], style, marker="o", label=label)
    top.set_yscale("log")
    top.set_ylabel("RMS position error [m]\n(bounded runs)")
    bottom.set_ylabel("bounded fraction")
    bottom.set_xlabel("h [s]")
    return _finish_pair(fig, top, bottom, path)


def distribution_figure(path: Path, rows: list, key: str = "rms_pos_m") -> Path:
    """Histogram and box plot of key over the bounded runs of each label."""
    labels = list(dict.fromkeys(r["label"] for r in rows))
    data = [np.array([r[key] for r in rows if r["label"] == label and r["bounded"]],
                     dtype=float) for label in labels]
    fig, (hist, box) = plt.subplots(1, 2, figsize=(10, 4))
    for label, values in zip(labels, data):
        if values.size:
            hist.hist(values, bins=15, alpha=0.6, label=label)
    hist.set_xlabel(key)
    hist.set_ylabel("runs")
    hist.legend(fontsize=8)
    box.boxplot([d if d.size else np.array([np.nan]) for d in data])
    box.set_xticks(range(1, len(labels) + 1), labels)
    box.set_ylabel(key)
    for ax in (hist, box):
        ax.grid(True, linewidth=0.3)
    fig.suptitle(f"Distribution over seeds of {key} (bounded runs)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _grouped_bars(path: Path, cells: list, group_key: str, groups, designs, title=None) -> Path:
    """Bars of the mean RMS position error of the bounded runs, one group per value of
    group_key (in the order of groups) and one bar per design; the bounded fraction written
    at the foot of each bar below 1 (a cell without a bounded run has NaN: no bar)."""
    width = 0.8 / len(designs)
    fig, ax = plt.subplots(figsize=(max(8, 2 * len(groups)), 4.2))
    for k, design in enumerate(designs):
        by_group = {s[group_key]: s for s in cells if s["design"] == design}
        x = [i + k * width for i, g in enumerate(groups) if g in by_group]
        shown = [by_group[g] for g in groups if g in by_group]
        ax.bar(x, [s["rms_pos_m"] for s in shown], width, label=design, color=f"C{k}")
        for xi, s in zip(x, shown):
            if s["bounded_fraction"] < 1.0:
                # At the axes' foot: a log axis has no y = 0 for the bar's base.
                ax.text(xi, 0.02, f"{s['bounded_fraction']:.2g} bnd", rotation=90,
                        fontsize=7, va="bottom", ha="center",
                        transform=ax.get_xaxis_transform())
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(groups))], list(groups))
    ax.set_yscale("log")
    ax.set_ylabel("RMS position error [m]\n(mean over bounded runs)")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(True, linewidth=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def study_figure(path: Path, summary: list, study: str) -> Path:
    """Bar chart of the RMS position error per value and design of one study."""
    cells = [s for s in summary if s["study"] == study]
    values = list(dict.fromkeys(s["value"] for s in cells))
    designs = list(dict.fromkeys(s["design"] for s in cells))
    return _grouped_bars(path, cells, "value", values, designs, f"Study: {study}")


def trials_figure(path: Path, table: list, configurations, designs) -> Path:
    """Bars of the mean RMS position error per configuration (groups) and design (bars),
    over the bounded runs; the bounded fraction written on each bar that is below 1."""
    return _grouped_bars(path, table, "configuration", list(configurations), list(designs))


def failure_timeline_figure(path: Path, results: dict, failure_s: float, thruster: str) -> Path:
    """Position error norm (top) and wrench shortfall |tau - tau_applied| of the force part,
    its 1 s moving mean (bottom), over time, one line per design (label -> SimulationResult),
    the failure dashed. The shortfall is what the thrusters did not give: limits, their lag
    and, after the failure, the lost thruster."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for label, result in results.items():
        top.plot(result.t_s, np.linalg.norm(result.eta_err[:, :3], axis=1), label=label,
                 linewidth=0.8)
        shortfall = np.linalg.norm(result.tau[:, :3] - result.tau_applied[:, :3], axis=1)
        h_s = result.t_s[1] - result.t_s[0] if len(result.t_s) > 1 else 1.0
        window = max(1, min(len(shortfall), int(round(1.0 / h_s))))
        bottom.plot(result.t_s[window - 1:],
                    np.convolve(shortfall, np.ones(window) / window, mode="valid"),
                    label=label, linewidth=0.8)
    for ax in (top, bottom):
        ax.axvline(failure_s, color="k", linestyle="--", linewidth=1.0)
        ax.grid(True, linewidth=0.3)
    top.set_ylabel("|position error| [m]")
    top.set_yscale("log")
    bottom.set_ylabel("|tau - tau_applied| (force) [N]\n1 s moving mean")
    bottom.set_xlabel("t [s]")
    top.legend(fontsize=8)
    top.set_title(f"{thruster} fails at {failure_s:g} s (dashed)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def gains_figure(path: Path, gains: list) -> Path:
    """Bounded fraction (top) and mean RMS position error (bottom) over gamma, one line per
    design and gain pair (a_p, a_v): K_p = a_p I/h, K_v = a_v M_lower/h."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for design, a_p, a_v in dict.fromkeys((s["design"], s["a_p"], s["a_v"]) for s in gains):
        cells = [s for s in gains if (s["design"], s["a_p"], s["a_v"]) == (design, a_p, a_v)]
        # gamma = 0 at the left of a log axis: plotted at a tenth of the smallest gamma > 0.
        positive = [s["gamma"] for s in gains if s["gamma"] > 0]
        floor = 0.1 * min(positive) if positive else 1.0
        x = [s["gamma"] if s["gamma"] > 0 else floor for s in cells]
        style = "-" if design == "DAC" else "--"
        label = f"{design}, a_p = {a_p:g}, a_v = {a_v:g}"
        top.plot(x, [s["bounded_fraction"] for s in cells], style, marker="o", label=label)
        bottom.plot(x, [s["rms_pos_m"] for s in cells], style, marker="o", label=label)
    top.set_xscale("log")
    bottom.set_yscale("log")
    top.set_ylabel("bounded fraction")
    bottom.set_ylabel("RMS position error [m]\n(bounded runs)")
    bottom.set_xlabel("gamma (leftmost point: gamma = 0)")
    return _finish_pair(fig, top, bottom, path)
