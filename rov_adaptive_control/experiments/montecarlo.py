"""N seeds of one configuration: the distributions of the path errors over the noise."""
from dataclasses import replace
from pathlib import Path

import numpy as np

from rov_adaptive_control.experiments.runner import RunSpec
from rov_adaptive_control.io.run_files import write_metrics

DISTRIBUTION_KEYS = ("rms_pos_m", "max_pos_m", "rms_att_rad", "max_att_rad", "ss_rms_pos_m")


def montecarlo_specs(scenario, controllers: dict, seeds) -> list:
    """RunSpecs of scenario with each seed, for each controller (label -> config)."""
    return [RunSpec(replace(scenario, seed=int(seed)), config, (("label", label),))
            for label, config in controllers.items() for seed in seeds]


def distributions(rows: list) -> dict:
    """Per label: runs, bounded_fraction and, over bounded runs, p50/p95/max of each
    DISTRIBUTION_KEYS (None when no run is bounded)."""
    out = {}
    for label in dict.fromkeys(r["label"] for r in rows):
        members = [r for r in rows if r["label"] == label]
        bounded = [r for r in members if r["bounded"]]
        stats = {"runs": len(members), "bounded_fraction": len(bounded) / len(members)}
        for key in DISTRIBUTION_KEYS:
            values = np.array([r[key] for r in bounded if r[key] is not None], dtype=float)
            values = values[np.isfinite(values)]
            stats[key] = ({"p50": float(np.percentile(values, 50)),
                           "p95": float(np.percentile(values, 95)),
                           "max": float(values.max())} if values.size else None)
        out[label] = stats
    return out


def distributions_markdown(dist: dict) -> str:
    lines = ["| controller | runs | bounded | " + " | ".join(
        f"{k} p50 / p95 / max" for k in DISTRIBUTION_KEYS) + " |",
        "|" + "---|" * (3 + len(DISTRIBUTION_KEYS))]
    for label, stats in dist.items():
        cells = [label, str(stats["runs"]), f"{stats['bounded_fraction']:.2f}"]
        for key in DISTRIBUTION_KEYS:
            s = stats[key]
            cells.append("-" if s is None else f"{s['p50']:.4g} / {s['p95']:.4g} / {s['max']:.4g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_distributions(out_dir: Path, rows: list) -> dict:
    """montecarlo.json and montecarlo.md in out_dir; returns the distributions."""
    dist = distributions(rows)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_metrics(out_dir / "montecarlo.json", dist)  # NaN-safe JSON writer
    (out_dir / "montecarlo.md").write_text(distributions_markdown(dist))
    return dist
